"""Interpolation of a sampled trajectory at event times (numpy only).

Every function works on whole arrays: the events are located in the sample
times with one :func:`numpy.searchsorted`, never in a Python loop.

Choices and their errors
------------------------
- **Position, with velocities** (SBET): cubic Hermite in time between the two
  neighbouring samples, with the samples' velocities as tangents
  (:func:`hermite`). The error is ``h**4 / 384 * max|x''''|``; at 200 Hz
  (``h = 5 ms``) that is below 1e-9 m for any aircraft motion, and what is
  left is the velocity noise of the trajectory times ``h / 8`` (0.01 m/s of
  velocity noise gives 6e-6 m).
- **Position, without velocities** (text trajectories): linear
  (:func:`linear`). The error is at most ``h**2 / 8 * max|x''|``: 3e-5 m at
  200 Hz and 1 g, 1.2 cm at 10 Hz and 1 g, 1.2 m at 1 Hz and 1 g (straight
  photo lines in light turbulence are nearer 0.1 g: a tenth of that).
- **Attitude**: the body-to-NED rotations of the two neighbours are slerped
  (``R0 exp(u log(R0^T R1))``, :func:`dgcalib_gui.core.rotations.slerp`);
  angles are never interpolated, so the 0/360 heading wrap and the roll/heading
  coupling at high pitch need no special case. The error is ``h**2 / 8`` times
  the angular acceleration: 2e-6 degrees at 200 Hz and 60 deg/s^2. The NED
  frame turns with the aircraft's position (transport rate, about
  ``v / R = 1e-5 rad/s``); between two 200 Hz samples that is 5e-8 rad and is
  neglected.
- **Events outside the trajectory** (before the first or after the last sample)
  and **in a gap** (the two neighbours further apart than ``max_gap_s``, by
  default :data:`GAP_FACTOR` times the median sample interval) are flagged and
  never extrapolated.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from .rotations import slerp
from .stats import median_columns

#: A gap is a sample interval longer than this many median intervals.
GAP_FACTOR = 5.0

#: Status codes of :class:`Bracket`.
INSIDE, BEFORE, AFTER, IN_GAP = 0, 1, 2, 3
STATUS_TEXT = {INSIDE: "inside", BEFORE: "before the trajectory start",
               AFTER: "after the trajectory end", IN_GAP: "in a trajectory gap"}


@dataclass
class Bracket:
    """Where each event falls in the sample times.

    Attributes
    ----------
    i0 : (N,) ndarray of int
        Index of the sample at or before the event (clipped to ``0 .. M - 2``);
        the other neighbour is ``i0 + 1``.
    u : (N,) ndarray
        Fraction ``(t - t[i0]) / (t[i0 + 1] - t[i0])`` in [0, 1] for events inside.
    h : (N,) ndarray
        The neighbours' interval ``t[i0 + 1] - t[i0]`` in seconds.
    status : (N,) ndarray of int8
        :data:`INSIDE`, :data:`BEFORE`, :data:`AFTER` or :data:`IN_GAP`.
    """

    i0: np.ndarray
    u: np.ndarray
    h: np.ndarray
    status: np.ndarray

    @property
    def inside(self) -> np.ndarray:
        """Boolean mask of the events that can be interpolated."""
        return self.status == INSIDE


def median_interval(times: np.ndarray) -> float:
    """Median sample interval in seconds (``nan`` for fewer than two samples)."""
    times = np.asarray(times, dtype=float)
    if times.shape[0] < 2:
        return float("nan")
    return float(median_columns(np.diff(times)))


def first_not_increasing(times: np.ndarray) -> int | None:
    """Index of the first sample whose time is not after the previous one, or None."""
    bad = np.flatnonzero(np.diff(np.asarray(times, dtype=float)) <= 0.0)
    return None if bad.size == 0 else int(bad[0]) + 1


def bracket(times: ArrayLike, t: ArrayLike, max_gap_s: float | None = None) -> Bracket:
    """Locate events ``t`` in strictly increasing sample ``times``.

    Parameters
    ----------
    times : (M,) array_like
        Sample times, strictly increasing, ``M >= 2``.
    t : (N,) array_like
        Event times.
    max_gap_s : float, optional
        Longest sample interval an event may fall in; default
        ``GAP_FACTOR * median interval``.

    Returns
    -------
    Bracket
    """
    times = np.ascontiguousarray(times, dtype=float)
    t = np.asarray(t, dtype=float)
    m = times.shape[0]
    if m < 2:
        raise ValueError("a trajectory needs at least two samples")
    if max_gap_s is None:
        max_gap_s = GAP_FACTOR * median_interval(times)
    i0 = np.clip(np.searchsorted(times, t, side="right") - 1, 0, m - 2)
    t0 = times[i0]
    t1 = times[i0 + 1]
    h = t1 - t0
    u = (t - t0) / h
    status = np.zeros(t.shape, dtype=np.int8)
    status[(h > max_gap_s) & (t > t0) & (t < t1)] = IN_GAP  # an event on a sample is fine
    status[t < times[0]] = BEFORE
    status[t > times[-1]] = AFTER
    u = np.where(status == INSIDE, np.clip(u, 0.0, 1.0), np.nan)
    return Bracket(i0=i0, u=u, h=h, status=status)


def linear(x0: ArrayLike, x1: ArrayLike, u: ArrayLike) -> np.ndarray:
    """``x0 + u (x1 - x0)`` row by row; ``x`` is ``(N, K)``, ``u`` is ``(N,)``."""
    x0 = np.asarray(x0, dtype=float)
    x1 = np.asarray(x1, dtype=float)
    u = np.asarray(u, dtype=float)[..., None]
    return x0 + u * (x1 - x0)


def hermite(x0: ArrayLike, x1: ArrayLike, v0: ArrayLike, v1: ArrayLike, h: ArrayLike,
            u: ArrayLike) -> np.ndarray:
    """Cubic Hermite interpolation with end derivatives.

    Parameters
    ----------
    x0, x1 : (N, K) array_like
        Values at the two neighbours.
    v0, v1 : (N, K) array_like
        Their time derivatives (units of ``x`` per second).
    h : (N,) array_like
        Interval between the neighbours in seconds.
    u : (N,) array_like
        Fraction of the interval, in [0, 1].

    Returns
    -------
    (N, K) ndarray
    """
    u = np.asarray(u, dtype=float)[..., None]
    h = np.asarray(h, dtype=float)[..., None]
    u2 = u * u
    u3 = u2 * u
    h00 = 2.0 * u3 - 3.0 * u2 + 1.0
    h10 = u3 - 2.0 * u2 + u
    h01 = -2.0 * u3 + 3.0 * u2
    h11 = u3 - u2
    return (h00 * np.asarray(x0, float) + h01 * np.asarray(x1, float)
            + h * (h10 * np.asarray(v0, float) + h11 * np.asarray(v1, float)))


def slerp_rotations(R0: np.ndarray, R1: np.ndarray, u: ArrayLike) -> np.ndarray:
    """Slerp between ``(N, 3, 3)`` rotations (``u`` in [0, 1]); see the module notes."""
    return slerp(np.asarray(R0, dtype=float), np.asarray(R1, dtype=float), u)


def wrap_pi(a: ArrayLike) -> np.ndarray:
    """Angles wrapped to ``[-pi, pi)``."""
    return np.mod(np.asarray(a, dtype=float) + np.pi, 2.0 * np.pi) - np.pi
