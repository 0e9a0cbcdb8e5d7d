"""Implausible SBET trajectories are refused naming the record (0-based) and its time.

Records built here from the analytic flight of ``simulate_trajectory`` (a steady
turn, heading through 0/360, a slowly drifting wander angle), then spoiled: NaN
or infinity in a record the interpolation uses (before: ``SVD did not
converge``), a latitude or longitude out of range, a wander-angle jump that makes
the true heading jump. A jump of the frame that the platform heading (and the
wander-frame velocities) make too is harmless and gives the same navigation.
"""

from __future__ import annotations

import numpy as np
import pytest
from conftest import SHARED_DATA

from dgcalib_gui.errors import InputError
from dgcalib_gui.io.sbet import (
    ned_to_wander_velocity,
    platform_heading,
    true_heading,
    wander_to_ned_velocity,
    write_sbet,
)
from dgcalib_gui.io.trajectory import load_trajectory_navigation, read_sbet_trajectory
from dgcalib_gui.simulation.trajectory import synthetic_sbet_records, write_events_file

RATE = 50.0
N = 3000  # 60 s
T0 = 300000.0
EVENT_RECORDS = np.array([500, 1200, 2000, 2600])  # each event half-way after these records


def records(rate=RATE, n=N, turn_period_s=600.0) -> np.ndarray:
    return synthetic_sbet_records(T0 + np.arange(n) / rate, turn_period_s=turn_period_s)


def load(tmp_path, rec, rate=RATE, name="t.sbet"):
    path = tmp_path / name
    write_sbet(path, rec)
    events = tmp_path / "events.txt"
    ids = np.array([f"IMG_{k}" for k in EVENT_RECORDS])
    write_events_file(events, ids, T0 + (EVENT_RECORDS + 0.5) / rate)
    return load_trajectory_navigation(path, events, format="sbet")


def error(tmp_path, rec, **kw) -> str:
    with pytest.raises(InputError) as exc:
        load(tmp_path, rec, **kw)
    text = str(exc.value)
    assert "\n" not in text
    return text


def reset_frame(rec: np.ndarray, k: int, jump_rad: float, platform_too: bool) -> np.ndarray:
    """Turn the wander frame by ``jump_rad`` from record ``k`` on (the flight unchanged when
    the platform heading and the velocities are turned with it)."""
    rec = rec.copy()
    tail = rec[k:]
    v_ned = wander_to_ned_velocity(tail["x_velocity"], tail["y_velocity"], tail["z_velocity"],
                                   tail["wander_angle"])
    heading = true_heading(tail["platform_heading"], tail["wander_angle"])
    wander = np.mod(tail["wander_angle"] + jump_rad + np.pi, 2 * np.pi) - np.pi
    rec["wander_angle"][k:] = wander
    if platform_too:
        rec["platform_heading"][k:] = platform_heading(heading, wander)
        v = ned_to_wander_velocity(v_ned, wander)
        rec["x_velocity"][k:], rec["y_velocity"][k:], rec["z_velocity"][k:] = v.T
    return rec


def test_clean_trajectory_loads(tmp_path):
    nav = load(tmp_path, records())
    assert nav.image_id.size == EVENT_RECORDS.size and np.isfinite(nav.position).all()


@pytest.mark.parametrize("field", ["altitude", "roll", "latitude", "x_velocity",
                                   "platform_heading", "wander_angle"])
@pytest.mark.parametrize("value", [np.nan, np.inf])
@pytest.mark.parametrize("side", [0, 1])  # the record before or after the event
def test_non_finite_value_in_a_used_record(tmp_path, field, value, side):
    rec = records()
    k = int(EVENT_RECORDS[2]) + side
    rec[field][k] = value
    t = T0 + k / RATE
    assert error(tmp_path, rec) == (
        f"{tmp_path / 't.sbet'}: record {k} (0-based, time {t:.6f} s): {field} is "
        f"{float(value)!r}, not a finite number; the record is next to an event and needed "
        "for its interpolation")


def test_non_finite_value_in_a_record_no_event_uses(tmp_path):
    clean = load(tmp_path, records(), name="clean.sbet")
    rec = records()
    rec["altitude"][100] = np.nan
    rec["roll"][2900] = np.inf
    got = load(tmp_path, rec)
    np.testing.assert_array_equal(got.position, clean.position)
    np.testing.assert_array_equal(got.rph_rad, clean.rph_rad)


def test_non_finite_time_names_the_record(tmp_path):
    rec = records()
    rec["time"][7] = np.nan
    assert "record 7 (0-based): time is not a finite number" in error(tmp_path, rec)


@pytest.mark.parametrize(("field", "value", "text"), [
    ("latitude", np.radians(91.0), "latitude 1.58825 rad (91.0000 deg) is beyond +-pi/2 "
                                   "(90 deg)"),
    ("latitude", -np.radians(90.01), "latitude -1.57097 rad (-90.0100 deg) is beyond +-pi/2"),
    ("longitude", np.radians(361.0), "longitude 6.30064 rad (361.0000 deg) is beyond +-2 pi"),
    ("latitude", 59.25, "latitude 59.25 rad (3394.7749 deg) is beyond"),  # degrees, not rad
])
def test_position_out_of_range(tmp_path, field, value, text):
    rec = records()
    rec[field][1700] = value  # no event uses it: the whole file is checked
    got = error(tmp_path, rec)
    assert got.startswith(f"{tmp_path / 't.sbet'}: record 1700 (0-based, time "
                          f"{T0 + 1700 / RATE:.6f} s): {text}")


@pytest.mark.parametrize("jump_deg", [180.0, -90.0, 5.0])
def test_wander_jump_that_makes_the_true_heading_jump(tmp_path, jump_deg):
    rec = reset_frame(records(), 1500, np.radians(jump_deg), platform_too=False)
    got = error(tmp_path, rec)
    assert got.startswith(f"{tmp_path / 't.sbet'}: record 1500 (0-based, time "
                          f"{T0 + 30.0:.6f} s): the wander angle jumps by ")
    assert "the true heading (platform heading - wander angle) jumps with it" in got
    shown = float(got.split("jumps by ")[1].split(" deg")[0])
    assert abs(abs(shown) - abs(jump_deg)) < 1e-3


def test_wander_spike_of_one_record(tmp_path):
    rec = records()
    rec["wander_angle"][900] += np.radians(30.0)
    assert "record 900 (0-based" in error(tmp_path, rec)


@pytest.mark.parametrize("jump_deg", [180.0, 90.0, -37.5])
def test_frame_reset_with_the_platform_heading_is_harmless(tmp_path, jump_deg):
    clean = load(tmp_path, records(), name="clean.sbet")
    got = load(tmp_path, reset_frame(records(), 1500, np.radians(jump_deg), platform_too=True))
    np.testing.assert_allclose(got.position, clean.position, rtol=0, atol=1e-9)
    np.testing.assert_allclose(got.rph_rad, clean.rph_rad, rtol=0, atol=1e-12)


def test_wander_through_plus_minus_180_is_no_jump(tmp_path):
    rec = records()
    drift = np.radians(0.02) * np.arange(N) / RATE  # 1.2 degrees over the minute
    wander = np.mod(np.pi - np.radians(0.6) + drift + np.pi, 2 * np.pi) - np.pi
    assert wander.max() > 3.14 and wander.min() < -3.14  # it wraps
    heading = true_heading(rec["platform_heading"], rec["wander_angle"])
    v_ned = wander_to_ned_velocity(rec["x_velocity"], rec["y_velocity"], rec["z_velocity"],
                                   rec["wander_angle"])
    rec["wander_angle"] = wander
    rec["platform_heading"] = platform_heading(heading, wander)
    rec["x_velocity"], rec["y_velocity"], rec["z_velocity"] = ned_to_wander_velocity(
        v_ned, wander).T
    assert load(tmp_path, rec).image_id.size == EVENT_RECORDS.size


def test_slow_records_and_fast_turns_are_no_jump(tmp_path):
    """1 Hz records of a 6 deg/s turn, the frame reset by 90 deg with the platform."""
    rec = reset_frame(records(rate=1.0, n=60, turn_period_s=60.0), 30, np.pi / 2, True)
    path = tmp_path / "slow.sbet"
    write_sbet(path, rec)
    assert read_sbet_trajectory(path).n_records == 60
    rec = reset_frame(records(rate=1.0, n=60, turn_period_s=60.0), 30, np.pi / 2, False)
    write_sbet(path, rec)
    with pytest.raises(InputError, match="record 30 .* the wander angle jumps by 90.0"):
        read_sbet_trajectory(path)


@pytest.mark.parametrize("name", ["2-points.sbet", "leeward-200hz-1s.sbet"])
def test_real_sbets_pass_the_checks(name):
    path = SHARED_DATA / "sbet" / name
    if not path.is_file():
        pytest.skip("../shared/data is not here")
    traj = read_sbet_trajectory(path)
    assert traj.n_records in (2, 200)
