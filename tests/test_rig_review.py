"""Review of issue 19 as a new user: small regressions found by trying the rig."""

from __future__ import annotations

import json
import re
import warnings
from pathlib import Path

import numpy as np
import pytest

from dgcalib_gui.core.calibration import CalibrationSettings, calibrate
from dgcalib_gui.core.geometry import FrameSettings
from dgcalib_gui.core.rig import CameraSettings
from dgcalib_gui.core.rotations import is_rotation
from dgcalib_gui.core.system import SystemSettings
from dgcalib_gui.simulation.block import SimConfig
from dgcalib_gui.simulation.rig import RigConfig, rig_observations, simulate_rig

ROOT = Path(__file__).resolve().parents[1]
CFG = RigConfig(SimConfig(n_strips=3, images_per_strip=8, n_cross_strips=0, n_gross=0, seed=7))


@pytest.fixture(scope="module")
def sim():
    return simulate_rig(CFG)


def test_a_camera_without_images_is_warned_once(sim):
    cams = [CameraSettings(h.id, h.mounting, h.lever_cam_m) for h in sim.heads]
    cams.append(CameraSettings("X", sim.heads[0].mounting))  # listed, but no image
    st = CalibrationSettings(frame=FrameSettings("grid", CFG.block.crs),
                             lever_gnss_m=CFG.block.lever_gnss_m, cameras=cams,
                             system=SystemSettings(shift="strip", lever_arm=True, dc=False))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        res = calibrate(rig_observations(sim), st)
    hits = [w for w in res.warnings if "camera X" in w and "no image" in w]
    assert len(hits) == 1, res.warnings


def test_the_docs_rig_example_is_a_valid_project_whose_forward_head_is_ry45_nadir():
    text = (ROOT / "docs" / "camera-rigs.md").read_text(encoding="utf-8")
    block = re.search(r"## The project\s+```json\n(.*?)```", text, re.S).group(1)
    cams = {c["id"]: np.array(c["mounting"], float) for c in json.loads(block)["cameras"]}
    for cid, M in cams.items():
        assert is_rotation(M), cid  # a user copying the example must not be refused
    t = np.radians(45.0)
    ry = np.array([[np.cos(t), 0, np.sin(t)], [0, 1, 0], [-np.sin(t), 0, np.cos(t)]])
    np.testing.assert_allclose(cams["F"], ry @ cams["N"], atol=1e-6)  # as the text says
