"""Events a whole offset off the trajectory (18 s of leap seconds): named, with the value
to set, also when the offset is longer than a strip (the trajectory is taken at the
moved times)."""

from __future__ import annotations

import json
import re
import shutil

import numpy as np
import pytest
from conftest import SAMPLES

from dgcalib_gui.cli import EXIT_INPUT, EXIT_OK, main
from dgcalib_gui.core.diagnostics import ImplausibleInput
from dgcalib_gui.core.geometry import Observations
from dgcalib_gui.io.loader import load_project_data
from dgcalib_gui.io.project import Project


@pytest.fixture
def sbet(tmp_path):
    dst = tmp_path / "S"
    shutil.copytree(SAMPLES / "oeepe_sbet", dst)
    return dst / "project.dgcal"


def _offset(path, seconds):
    d = json.loads(path.read_text())
    d["navigation"]["time_offset_s"] = seconds
    path.write_text(json.dumps(d))


@pytest.mark.parametrize("offset, moved", [(0.0025 + 18, "-18"), (0.0025 - 18, "+18"),
                                           (0.0025 + 13, None)])
def test_leap_seconds_are_named_with_the_value_to_set(sbet, tmp_path, capsys, offset, moved):
    _offset(sbet, offset)
    out = tmp_path / "c.json"
    assert main(["calibrate", str(sbet), "-o", str(out)]) == EXIT_INPUT
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith(f"error: {sbet}: ")
    if moved is not None:  # longer than the along-track fit reaches: the trajectory moved
        assert f"with the events moved by {moved} s along the trajectory they agree to" in err
    else:  # 13 s: the along-track fit names it first
        late = re.search(r"the exposure times are ([\d.]+) \+- [\d.]+ s late", err)
        assert late and abs(float(late[1]) - 13.0) < 0.3
    assert "GPS-UTC leap seconds" in err
    assert "navigation.time_offset_s: set it to 0.0025" in err
    assert not out.exists()
    _offset(sbet, 0.0025)  # as told: then it calibrates, with no diagnostic
    assert main(["calibrate", str(sbet), "-o", str(out)]) == EXIT_OK
    assert json.loads(out.read_text())["diagnostics"] == []


def test_renavigate_moves_the_events_along_the_trajectory(sbet):
    data = load_project_data(Project.load(sbet))
    obs = data.obs
    rows = np.arange(len(obs))
    same = obs.renavigate(0.0, rows)
    np.testing.assert_allclose(same, obs.nav_llh, rtol=0, atol=1e-12)
    later = obs.renavigate(1.0, rows)  # a second later: about the speed, along the track
    step_m = np.hypot((later[:, 0] - same[:, 0]) * 6.37e6,
                      (later[:, 1] - same[:, 1]) * 6.37e6 * np.cos(same[:, 0]))
    assert 30.0 < np.median(step_m) < 150.0
    # a subset and a concatenation keep the rows they stand for
    sub = obs.take(rows[5:9])
    np.testing.assert_allclose(sub.renavigate(1.0, np.arange(4)), later[5:9], atol=1e-12)
    both = Observations.concatenate([obs.take(rows[:3]), obs.take(rows[3:6])], ["A", "B"])
    np.testing.assert_allclose(both.renavigate(1.0, np.array([4, 0])), later[[4, 0]],
                               atol=1e-12)
    far = obs.renavigate(1e6, rows[:2])  # off the trajectory: unknown
    assert np.isnan(far).all()


def test_per_image_navigation_has_no_trajectory_to_move():
    data = load_project_data(Project.load(SAMPLES / "oeepe_c1_5000" / "project.dgcal"))
    assert data.obs.renavigate is None
    assert issubclass(ImplausibleInput, ValueError)
