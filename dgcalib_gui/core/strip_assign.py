"""Strips and blocks of the images: the labels the calibration groups them by.

:func:`assign_strips` (``strips.mode`` auto / column / explicit, per block in a
project of several blocks), :func:`block_indices`, and the unwrapping of the
per-image angles about their strip for the outlier rule. Moved out of
:mod:`.calibration` (which imports them back), unchanged.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from . import boresight, diagnostics, strips
from .geometry import Observations
from .rotations import matrix_to_xyz

if TYPE_CHECKING:
    from .calibration import StripSettings

STRIP_MODES = ("auto", "column", "explicit")


def block_indices(block: np.ndarray | None, n: int) -> tuple[list[str], np.ndarray]:
    """Block ids in the order they first appear (``["1"]`` without blocks) and the
    index into them of each of the ``n`` images."""
    if block is None or n == 0:
        return ["1"], np.zeros(n, np.intp)
    if np.all(block == block[0]):  # one block: no sort of the images' block ids
        return [str(block[0])], np.zeros(n, np.intp)
    block_ids = list(dict.fromkeys(block.tolist()))
    uniq, inv = np.unique(block, return_inverse=True)
    position = {b: i for i, b in enumerate(block_ids)}
    return block_ids, np.array([position[str(u)] for u in uniq], dtype=np.intp)[inv]


def _unwrapped_by_strip(angles: np.ndarray, R_i: np.ndarray, candidate: np.ndarray,
                        group: np.ndarray, n_groups: int) -> np.ndarray:
    """Per-image angles for the outlier rule, unwrapped about their strip's mean.

    A strip turned round (ex or ez near 180 deg) has angles on both sides of
    +-180 deg; moved to within half a turn of the strip's chordal mean, the rule
    sees them as one cluster. Nothing straddles +-180 deg when every angle is
    within +-90 deg: then (any normal block) ``angles`` itself is returned and the
    strip means are not computed.
    """
    if angles.size == 0 or max(angles.max(), -angles.min()) <= np.pi / 2:
        return angles
    sums, count = strips.rotation_sums(R_i, candidate, group, n_groups)
    ref = matrix_to_xyz(boresight.chordal_of_sums(sums, count))
    return diagnostics.unwrap_about(angles, ref[group])


def assign_strips(obs: Observations, settings: StripSettings, warnings: list[str]):
    """Strip label per image and the strip ids in order.

    In a project of several blocks, automatic and column strips are found per
    block and their ids prefixed with the block id (``"1:5000/3"``) so they are
    unique in the project; explicit strips keep their ids.
    """
    blocks = [] if obs.block is None else block_indices(obs.block, len(obs))[0]
    if len(blocks) > 1 and settings.mode in ("auto", "column"):
        labels = np.empty(len(obs), dtype=object)
        ids: list[str] = []
        for b in blocks:
            m = obs.block == b
            lab, sub = _assign_strips_one(obs.take(m), settings, warnings)
            labels[m] = np.char.add(f"{b}/", lab.astype(str))
            ids += [f"{b}/{i}" for i in sub]
        return labels.astype(str), ids
    return _assign_strips_one(obs, settings, warnings)


def _assign_strips_one(obs: Observations, settings: StripSettings, warnings: list[str]):
    heading = strips.defined_heading(obs.nav_rph_rad)
    if settings.mode == "auto":
        if not np.all(np.isfinite(obs.time_s)):
            raise ValueError("strips mode 'auto' needs exposure times in the navigation file")
        return strips.detect_strips(obs.time_s, heading, settings.max_gap_s,
                                    settings.max_turn_deg, nav_llh=obs.nav_llh,
                                    warnings=warnings)
    if settings.mode == "column":
        if obs.strip_column is None:
            raise ValueError("strips mode 'column' needs a strip column in the navigation file")
        return strips.strips_from_column(obs.strip_column, obs.time_s)
    if settings.mode == "explicit":
        labels, ids, unknown, duplicated = strips.strips_from_list(obs.image_id,
                                                                   settings.strip_list)
        if duplicated:
            raise ValueError("images in more than one strip: " + ", ".join(duplicated[:10]))
        if unknown:
            warnings.append(f"{len(unknown)} image(s) of the strip list are not in the data: "
                            + ", ".join(unknown[:10]))
        n_none = int(np.sum(labels == strips.UNASSIGNED))
        if n_none:
            warnings.append(f"{n_none} image(s) are in no strip of the list and are not used")
        return labels, ids
    raise ValueError(f"unknown strips mode {settings.mode!r}; use one of {', '.join(STRIP_MODES)}")
