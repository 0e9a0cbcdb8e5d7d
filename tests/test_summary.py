"""The CLI summary: the outliers named with their worst value, labelled drifts, aligned
columns for long strip ids."""

from __future__ import annotations

import re
from dataclasses import replace

import pytest
from conftest import SAMPLES

from dgcalib_gui.core.calibration import calibrate
from dgcalib_gui.io.loader import load_project_data
from dgcalib_gui.io.project import Project
from dgcalib_gui.io.summary import summary_lines

TWO = SAMPLES / "oeepe_c1_two_heights" / "project.dgcal"
#: The gross errors planted in the sample (its README): image, value, planted error
#: (deg or m; an AT or position error keeps its sign, an IMU angle error flips it).
PLANTED = {"03013": ("dN", -1.3858), "04011": ("ey", 0.0584), "05014": ("ey", 0.0720),
           "14009": ("ex", -0.0747), "17008": ("ey", -0.0544)}


@pytest.fixture(scope="module")
def two_heights():
    project = Project.load(TWO)
    data = load_project_data(project)
    return calibrate(data.obs, project.settings())


def test_the_outliers_are_named_worst_first_with_their_value(two_heights):
    lines = summary_lines(two_heights)
    head = next(i for i, line in enumerate(lines) if line.startswith("outliers ("))
    rows = lines[head + 1 : head + 1 + len(PLANTED)]
    found = {}
    sigmas = []
    for row in rows:
        m = re.match(r"  (\d+) \(strip [^)]+\): (\w+) ([+-][\d.]+) (deg|m) \(([\d.]+) sigma\), "
                     r"left out$", row)
        assert m, row
        found[m[1]] = (m[2], float(m[3]))
        sigmas.append(float(m[5]))
    assert set(found) == set(PLANTED)
    assert sigmas == sorted(sigmas, reverse=True)
    for image, (value, error) in PLANTED.items():
        got_value, offset = found[image]
        assert got_value == value, image
        # the offset from the strip's median is the planted error plus the noise
        tolerance = 0.15 if value.startswith("d") else 0.015
        assert offset == pytest.approx(error, abs=tolerance), image


def test_drift_rows_name_their_angles(two_heights):
    drift = [line for line in summary_lines(two_heights) if "boresight drift" in line]
    assert len(drift) == 2
    for line in drift:
        assert re.search(r"ex [+-][\d.]+ \+- [\d.]+, ey [+-][\d.]+ \+- [\d.]+, ez ", line)


def test_long_strip_ids_keep_the_columns_aligned(two_heights):
    long = replace(two_heights, strips=[replace(s, id=f"a-rather-long-strip-name-{s.id}")
                                        for s in two_heights.strips])
    lines = summary_lines(long)
    head = next(line for line in lines if line.lstrip().startswith("strip "))
    rows = [line for line in lines if line.lstrip().startswith("a-rather-long")]
    ex_end = head.index(" ex") + 3
    assert rows and all(len(r.split()[0]) > 8 for r in rows)
    for r in rows:  # every row's ex value ends under the header's "ex"
        assert r[ex_end - 1].isdigit() and r[ex_end] == " "
