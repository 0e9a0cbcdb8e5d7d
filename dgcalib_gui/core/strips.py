"""Strips: automatic detection, a strip column, or an explicit list.

Each function returns a strip label per image (strings) and the strip ids in
their order. Images without a strip get the label ``""``.
"""

from __future__ import annotations

import numpy as np

from .rotations import wrap_rad

UNASSIGNED = ""


def detect_strips(
    time_s: np.ndarray, heading_rad: np.ndarray, max_gap_s: float = 30.0,
    max_turn_deg: float = 30.0,
) -> tuple[np.ndarray, list[str]]:
    """Strips from time order: a new strip at a gap or a turn.

    A new strip starts between two consecutive images (in time order) when the
    time gap exceeds ``max_gap_s`` or the heading changes by more than
    ``max_turn_deg`` (the shorter way round). Strips are numbered ``"1"``,
    ``"2"``, ... in time order.

    Parameters
    ----------
    time_s : (N,) ndarray
    heading_rad : (N,) ndarray

    Returns
    -------
    labels : (N,) ndarray of str
    ids : list of str
    """
    time_s = np.asarray(time_s, dtype=float)
    n = time_s.shape[0]
    if n == 0:
        return np.array([], dtype=str), []
    order = np.argsort(time_s, kind="stable")
    t = time_s[order]
    h = np.asarray(heading_rad, dtype=float)[order]
    turn = np.abs(wrap_rad(h[1:] - h[:-1]))
    new = (np.diff(t) > max_gap_s) | (turn > np.radians(max_turn_deg))
    number = np.concatenate([[1], 1 + np.cumsum(new)])
    ids = [str(i) for i in range(1, int(number[-1]) + 1)]
    id_text = np.array(ids, dtype=str)
    labels = np.empty(n, dtype=id_text.dtype)
    labels[order] = id_text[number - 1]  # (not number.astype(str): 1M images 0.4 s)
    return labels, ids


def strips_from_column(values: np.ndarray, time_s: np.ndarray | None = None):
    """Strip labels read from a column; ids ordered by first time (or first row)."""
    values = np.asarray(values).astype(str)
    uniq, first, inverse = np.unique(values, return_index=True, return_inverse=True)
    if time_s is not None and np.all(np.isfinite(time_s)):
        start = np.full(uniq.shape[0], np.inf)
        np.minimum.at(start, inverse, np.asarray(time_s, dtype=float))
        order = np.lexsort((first, start))
    else:
        order = np.argsort(first)
    return values, [str(u) for u in uniq[order]]


def strips_from_list(image_id: np.ndarray, strip_list: list[dict]):
    """Strip labels from ``[{"id": ..., "images": [...]}, ...]``.

    Returns
    -------
    labels : (N,) ndarray of str
        ``""`` for images in no strip.
    ids : list of str
    unknown : list of str
        Listed image ids that are not among ``image_id``.
    duplicated : list of str
        Image ids listed in more than one strip.
    """
    image_id = np.asarray(image_id).astype(str)
    ids = [str(s["id"]) for s in strip_list]
    listed = [str(i) for s in strip_list for i in s.get("images", [])]
    owner = [str(s["id"]) for s in strip_list for _ in s.get("images", [])]
    listed_arr = np.array(listed, dtype=str)
    owner_arr = np.array(owner, dtype=str)
    uniq, counts = np.unique(listed_arr, return_counts=True)
    duplicated = [str(u) for u in uniq[counts > 1]]
    labels = np.full(image_id.shape[0], UNASSIGNED, dtype=object)
    sorter = np.argsort(image_id)
    pos = np.searchsorted(image_id, listed_arr, sorter=sorter)
    pos = np.clip(pos, 0, max(image_id.shape[0] - 1, 0))
    found = image_id.shape[0] > 0
    hit = (image_id[sorter[pos]] == listed_arr) if found else np.zeros(len(listed), bool)
    if found:
        labels[sorter[pos[hit]]] = owner_arr[hit]
    unknown = [str(x) for x in listed_arr[~hit]]
    return labels.astype(str), ids, unknown, duplicated


def mean_heading_deg(heading_rad: np.ndarray, group: np.ndarray, n_groups: int) -> np.ndarray:
    """Circular mean heading per group in degrees [0, 360); NaN when empty."""
    s = np.bincount(group, np.sin(heading_rad), n_groups)
    c = np.bincount(group, np.cos(heading_rad), n_groups)
    count = np.bincount(group, minlength=n_groups)
    out = np.mod(np.degrees(np.arctan2(s, c)), 360.0)
    out[count == 0] = np.nan
    return out


_COMPASS = ("N", "NE", "E", "SE", "S", "SW", "W", "NW")


def compass(heading_deg: float) -> str:
    """Eight-point compass name of a heading in degrees ("" for NaN)."""
    if not np.isfinite(heading_deg):
        return ""
    return _COMPASS[int(np.floor((heading_deg % 360.0) / 45.0 + 0.5)) % 8]
