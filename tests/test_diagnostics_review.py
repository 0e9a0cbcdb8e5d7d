"""Cases a review found: a lever-arm error is no time offset, the AT's feet are the AT's,
a geoid on a low flight is no foot, and the two 1-km errors (horizontal, vertical)."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from test_diagnostics import C1, observations, raised, settings, simulate, within_3_sigma

from dgcalib_gui.core.calibration import calibrate
from dgcalib_gui.core.geometry import FrameSettings
from dgcalib_gui.errors import InputError
from dgcalib_gui.io.project import Project


@pytest.fixture(scope="module")
def sim():
    return simulate(C1)


def test_lever_arm_6_m_off_is_a_warning_not_a_time_offset_error(sim):
    """A GNSS lever arm 6 m off along body x (a sign mistake on 3 m) moves every centre
    6 m along the track: the boresight stands, and the warning names the lever arm (a
    fraction of a second worth under 10 m is no reason to stop)."""
    s = settings()
    s.lever_gnss_m = tuple(np.add(C1.lever_gnss_m, (6.0, 0.0, 0.0)))
    res = calibrate(observations(sim), s)
    within_3_sigma(res)
    text = " ".join(res.warnings)
    assert "lever arm 6.0 m off along the body x axis" in text


def test_at_heights_in_feet_is_one_error_naming_the_at(sim):
    """The best feet hypothesis is named, not the first: AT Z in feet is the AT's."""
    obs = observations(sim)
    obs.at_xyz_m[:, 2] /= 0.3048  # AT Z in feet, read as metres (grid frame)
    d = raised(obs, settings())
    assert d.code == "height-unit" and "the AT heights in feet (x 0.3048)" in d.message
    assert "at.height_unit" in d.check


def test_geoid_offset_on_a_low_flight_is_not_called_feet():
    """Heights above the geoid (N = -30 m) on a drone flying ~45 m up: 'navigation
    heights in feet' would fit too, so nothing stops the run; the geoid is named."""
    low = replace(C1, terrain_h_m=-751.0)
    obs = observations(simulate(low))
    assert 0.0 < np.median(obs.nav_llh[:, 2]) < 30.0
    obs.nav_llh[:, 2] += 30.0
    res = calibrate(obs, settings(low))
    within_3_sigma(res)
    assert "geoid" in " ".join(res.warnings)


def test_wrong_utm_zone_is_an_error_not_a_warning(sim):
    """EPSG:32633 for 32632: the AT some 340 km away."""
    s = replace(settings(), frame=FrameSettings("grid", "EPSG:32633"))
    d = raised(observations(sim), s)
    assert d.code == "positions-apart" and "far more than any GNSS error" in d.message


def test_heights_a_kilometre_off_are_an_error(sim):
    obs = observations(sim)
    obs.nav_llh[:, 2] += 3000.0
    d = raised(obs, settings())
    assert d.code == "positions-apart"


def test_blocks_message_names_the_key(tmp_path):
    d = {"dgcalib_project": 1, "crs": "EPSG:32632", "navigation": {"path": "n.txt"},
         "blocks": [{"id": "a", "at": {"path": "a"}, "navigation": {"path": "n"}}]}
    with pytest.raises(InputError) as info:
        Project(d, tmp_path / "p.dgcal").validate()
    assert "{key}" not in str(info.value) and "blocks[].navigation" in str(info.value)
