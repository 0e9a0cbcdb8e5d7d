"""compare says why a quantity is not tested, per file."""

from __future__ import annotations

import pytest
from conftest import SAMPLES

from dgcalib_gui.core.calibration import calibrate
from dgcalib_gui.io.calibration_file import calibration_to_dict
from dgcalib_gui.io.compare import compare
from dgcalib_gui.io.loader import load_project_data
from dgcalib_gui.io.project import Project


def _calib(name: str) -> dict:
    project = Project.load(SAMPLES / name / "project.dgcal")
    data = load_project_data(project)
    result = calibrate(data.obs, project.settings())
    d = calibration_to_dict(result, project.settings(), project.name)
    d["images"] = d["images"].to_list()
    return d


@pytest.fixture(scope="module")
def files():
    return _calib("oeepe_c1_two_heights"), _calib("oeepe_c1_5000")


def _row(result, name):
    return next(r for r in result.rows if r.name == name)


def test_dc_estimated_in_one_file_only(files):
    two, one = files
    row = _row(compare(two, one), "dc")
    assert row.significant is None and row.note == "not estimated in B"
    row = _row(compare(one, two), "dc")
    assert row.note == "not estimated in A"


def test_lever_arms_given_in_both_files_say_so(files):
    _, one = files
    row = _row(compare(one, one), "lever arm x")
    assert row.significant is None and row.note == "lever arm given, not estimated, in both files"
    two, _ = files
    row = _row(compare(two, two), "lever arm x")  # estimated in both: tested
    assert row.significant is False and row.note == ""
