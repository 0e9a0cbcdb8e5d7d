"""Each AT image's camera in a rig project (docs/camera-rigs.md).

Three ways, one per block (:mod:`.project_rig` checks that exactly one is given):
the AT's ``camera`` column (``at.columns.camera``, read as text by
:func:`.at_readers.read_at`), one AT file per camera (``at.files``: :func:`join_files`)
or a regular expression on the image id (``at.camera_pattern``, whole-id match).
:func:`assign` checks every camera against ``cameras`` and sets
``ATRecords.camera``. Every problem is one line naming the file, the line and the key.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from ..errors import InputError
from .at_readers import ATRecords
from .project_rig import camera_ids, has_rig

if TYPE_CHECKING:  # pragma: no cover
    from .project import Block, Project


def join_files(block: Block, parts: list[tuple[str, str, ATRecords]]) -> ATRecords:
    """The records of a block's ``at.files`` as one: ``parts`` are ``(camera, key,
    records)`` of each file, in ``at.files`` order; ``camera`` is set from the file.
    An image id in two files is refused (one line naming both files and lines)."""
    records = [r for _, _, r in parts]
    image_id = np.concatenate([r.image_id for r in records])
    camera = np.concatenate([np.full(len(r.image_id), cam, dtype=object)
                             for cam, _, r in parts]).astype(str)
    line = np.concatenate([r.line for r in records])
    part = np.concatenate([np.full(len(r.image_id), i) for i, r in enumerate(records)])
    order = np.argsort(image_id, kind="stable")
    sorted_ids = image_id[order]
    dup = np.flatnonzero(sorted_ids[1:] == sorted_ids[:-1])
    if dup.size:
        first, second = order[dup[0]], order[dup[0] + 1]
        a, b = int(part[first]), int(part[second])
        raise InputError(records[b].path,
                         f"image {str(image_id[second])!r} is also in {records[a].path} line "
                         f"{int(line[first])} (camera {parts[a][0]!r}); an image belongs to one "
                         f"camera ({parts[b][1]})", line=int(line[second]))
    warnings = [w for r in records for w in r.warnings]
    joined = ATRecords(path=records[0].path, image_id=image_id, line=line,
                       xyz_m=np.concatenate([r.xyz_m for r in records]),
                       opk_rad=np.concatenate([r.opk_rad for r in records]),
                       warnings=warnings, camera=camera, parts=records, part=part)
    return joined


def _where(at: ATRecords, row: int) -> tuple[str, int]:
    """The file and line of a record (a joined record: its own file's)."""
    parts = at.parts
    if parts is None or at.part is None:
        return at.path, int(at.line[row])
    return parts[int(at.part[row])].path, int(at.line[row])


def _from_pattern(at: ATRecords, pattern: str, key: str) -> np.ndarray:
    import re

    compiled = re.compile(pattern)
    ids = at.image_id.tolist()
    found = [m.group("camera") if (m := compiled.fullmatch(i)) is not None else None
             for i in ids]
    missing = [k for k, c in enumerate(found) if c is None]
    if len(missing) == len(ids):
        raise InputError(at.path, f"{key} {pattern!r} matches no image id (e.g. "
                         f"{ids[0]!r}); it must match the whole id (its group camera the "
                         "camera id)")
    if missing:
        row = missing[0]
        path, line = _where(at, row)
        raise InputError(path, f"image {ids[row]!r}: {key} {pattern!r} does not match the "
                         f"whole id ({len(missing)} of {len(ids)} ids not matched); every "
                         "image needs its camera", line=line)
    return np.array(found, dtype=str)


def assign(project: Project, block: Block, at: ATRecords) -> ATRecords:
    """Set ``at.camera`` (a rig project; None otherwise), every camera checked against
    ``cameras``; ``at`` returned."""
    data = project.data
    if not has_rig(data):
        at.camera = None
        return at
    ids = camera_ids(data)
    at_raw = block.raw.get("at") or {}
    pre = f"{block.prefix}at"
    pattern = at_raw.get("camera_pattern")
    if pattern is not None:
        at.camera = _from_pattern(at, pattern, f"{pre}.camera_pattern")
        how = f"{pre}.camera_pattern"
    elif at.camera is not None:  # the column, or the files (join_files)
        how = f"{pre}.files" if at.parts is not None else \
            f"{pre}.columns.camera"
    else:  # one camera listed, no assignment: every image is that camera
        at.camera = np.full(len(at.image_id), ids[0]).astype(str)
        return at
    known = np.isin(at.camera, np.array(ids, dtype=str))
    if not known.all():
        row = int(np.flatnonzero(~known)[0])
        path, line = _where(at, row)
        raise InputError(path, f"image {str(at.image_id[row])!r}: camera "
                         f"{str(at.camera[row])!r} ({how}) is not a camera of cameras "
                         f"(known: {', '.join(ids)})", line=line)
    return at


def camera_counts(camera: np.ndarray | None, ids: list[str]) -> list[tuple[str, int]]:
    """``(id, number of images)`` of every camera in project order (empty: no rig)."""
    if camera is None:
        return []
    return [(cid, int(np.count_nonzero(camera == cid))) for cid in ids]
