"""The real DJI Phantom 4 RTK set (../shared/data/dji_p4rtk_oblique), end to end.

The data README: gimbal attitudes against the SfM omega-phi-kappa (UTM 51N) with
the mounting [[0,0,-1],[1,0,0],[0,-1,0]] show a real misalignment of a few
tenths of a degree with a scatter of about half a degree; RTK-fixed positions
agree with the SfM projection centres to centimetres.
"""

import json

import numpy as np

from dgcalib_gui.core.calibration import calibrate
from dgcalib_gui.io.loader import load_project_data
from dgcalib_gui.io.project import Project

IDS = ["100_0005_0018", "100_0005_0136", "100_0005_0140", "100_0005_0142"]
XMP_COLUMNS = {"image_id": "image", "latitude": "GpsLatitude", "longitude": "GpsLongtitude",
               "height": "AbsoluteAltitude", "roll": "GimbalRollDegree",
               "pitch": "GimbalPitchDegree", "heading": "GimbalYawDegree"}


def dji_project(tmp_path, shared_data):
    d = shared_data / "dji_p4rtk_oblique"
    p = tmp_path / "dji.dgcal"
    p.write_text(json.dumps({
        "dgcalib_project": 1, "crs": "EPSG:32651",
        "at": {"path": str(d / "odm_xyz_opk.csv"), "format": "opk", "frame": "grid"},
        "navigation": {"path": str(d / "dji_xmp.csv"), "crs": "EPSG:4326",
                       "columns": XMP_COLUMNS},
        "mounting": [[0, 0, -1], [1, 0, 0], [0, -1, 0]],
        "strips": {"mode": "explicit", "list": [{"id": "all", "images": IDS}]},
    }))
    return Project.load(p)


def test_dji_gimbal_against_sfm(tmp_path, shared_data):
    project = dji_project(tmp_path, shared_data)
    data = load_project_data(project)
    assert data.report.n_matched == 4 and not data.report.at_only
    res = calibrate(data.obs, project.settings())
    per_image = np.degrees(res.angles_rad)
    # a few tenths of a degree, scatter about half a degree (gimbal quantised to 0.1 deg)
    assert np.all(np.abs(per_image) < 1.5)
    assert 0.1 < np.abs(np.degrees(res.block_angles_rad)).max() < 1.0
    scatter = per_image.std(axis=0, ddof=1)
    assert np.all((scatter > 0.1) & (scatter < 1.0))
    np.testing.assert_allclose(np.degrees(res.block_sigma_rad), scatter / 2, rtol=1e-9)
    # RTK-fixed antenna vs SfM centre: centimetres (no lever arm given)
    assert np.abs(res.pc_residual_m).max() < 0.1
    # a real, small, noisy misalignment: no diagnostic, no hypothesis tried
    assert res.diagnostics == [] and res.warnings == []


def test_dji_wrong_mounting_is_visible(tmp_path, shared_data):
    """With the aerial mount instead of the gimbal mount the misalignment is tens of degrees."""
    project = dji_project(tmp_path, shared_data)
    right = calibrate(load_project_data(project).obs, project.settings())
    project.data["mounting"] = [[1, 0, 0], [0, -1, 0], [0, 0, -1]]
    res = calibrate(load_project_data(project).obs, project.settings())
    assert np.abs(np.degrees(res.angles_rad)).max() > 20
    # ... and the diagnostics name the gimbal's mounting, with the angles it gives
    assert [d.code for d in res.diagnostics] == ["gimbal-lock", "large-misalignment"]
    e = np.degrees(right.block_angles_rad)
    assert (f"with mounting [[0, 0, -1], [1, 0, 0], [0, -1, 0]] it is 0.78 deg (ex, ey, ez = "
            f"{e[0]:.3f}, {e[1]:.3f}, {e[2]:.3f} deg)") in res.diagnostics[1].message
