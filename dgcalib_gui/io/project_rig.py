"""A project's camera rig: the ``cameras`` keys and how each image gets its camera.

A rig is several heads on one IMU (docs/camera-rigs.md). The project lists them in
``cameras: [{"id", "mounting", "lever_arm_m", "focal_length_mm"}, ...]``; each block's
``at`` section gives each image's camera in one of three ways:

- ``at.columns.camera``: a column of the AT file (text, compared as written);
- ``at.files: [{"camera", "path"}, ...]``: one AT file per camera, instead of
  ``at.path`` (all read with the section's other keys);
- ``at.camera_pattern``: a regular expression with the named group ``camera``
  that must match the whole image id (:func:`re.fullmatch`).

With ``cameras`` the top-level ``mounting``, ``lever_arm.camera_m`` and
``camera.focal_length_mm`` are refused (each camera has its own); a project without
``cameras`` is one camera, read as before. The key types are :mod:`.schema`'s; this
module checks the rules that join keys (:func:`validate_rig`) and builds the
settings (:func:`camera_settings`). The per-image assignment is :mod:`.rig_assign`.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING, Any

import numpy as np

from ..core.rotations import is_rotation, rounding_hint

if TYPE_CHECKING:  # pragma: no cover
    from .project import Block, Project

#: The ways of giving each image's camera, as the keys of a block's ``at`` section.
ASSIGNMENTS = ("columns.camera", "files", "camera_pattern")


def has_rig(data: dict) -> bool:
    """True when the project lists ``cameras`` (a rig, or one named camera)."""
    return isinstance(data.get("cameras"), list)


def assignment_of(at_raw: dict) -> str | None:
    """Which of :data:`ASSIGNMENTS` a block's raw ``at`` section uses (the first when
    several: :func:`validate_rig` refuses that), None for none."""
    given = assignments_given(at_raw)
    return given[0] if given else None


def assignments_given(at_raw: dict) -> list[str]:
    columns = at_raw.get("columns")
    out = []
    if isinstance(columns, dict) and "camera" in columns:
        out.append("columns.camera")
    if at_raw.get("files") is not None:
        out.append("files")
    if at_raw.get("camera_pattern") is not None:
        out.append("camera_pattern")
    return out


def camera_ids(data: dict) -> list[str]:
    """The ids of ``cameras``, in project order (empty without a rig)."""
    return [c["id"] for c in data.get("cameras") or [] if isinstance(c, dict)]


def _known(ids: list[str]) -> str:
    return ", ".join(ids)


def validate_rig(project: Project, fail: Callable[[str], Exception]) -> None:
    """The rules of ``cameras``, ``reference_camera`` and the blocks' camera
    assignment that join several keys (the types are checked by the schema)."""
    d = project.data
    blocks = project.blocks
    if not has_rig(d):
        if d.get("reference_camera") is not None:
            raise fail("reference_camera: only used with cameras (the rig's heads, "
                       "docs/camera-rigs.md)")
        for block in blocks:
            at_raw = block.raw.get("at") or {}
            given = assignments_given(at_raw)
            if given:
                raise fail(f"{block.prefix}at.{given[0]}: a camera per image needs cameras "
                           "(the rig's heads: [{\"id\", \"mounting\", ...}], "
                           "docs/camera-rigs.md)")
        return
    cameras = d["cameras"]
    if not cameras:
        raise fail("cameras: expected at least one camera (or leave the key out: one camera)")
    for key, where in (("mounting", "cameras[].mounting"),
                       ("lever_arm.camera_m", "cameras[].lever_arm_m"),
                       ("camera.focal_length_mm", "cameras[].focal_length_mm")):
        section, _, sub = key.partition(".")
        present = section in d if not sub else (isinstance(d.get(section), dict)
                                                and sub in d[section])
        if present:
            raise fail(f"{key}: not used when cameras is given; give each camera's own "
                       f"({where})")
    seen: dict[str, int] = {}
    for i, cam in enumerate(cameras):
        cid = cam["id"]
        if "/" in cid:
            raise fail(f"cameras[{i}].id: {cid!r}: a camera id cannot hold '/'")
        if cid in seen:
            raise fail(f"cameras[{i}].id: camera {cid!r} is listed twice (also "
                       f"cameras[{seen[cid]}]); give each camera once")
        seen[cid] = i
        mounting = np.array(cam["mounting"], dtype=float)
        if not is_rotation(mounting, tol=1e-6):
            raise fail(f"cameras[{i}].mounting: camera {cid!r}: not a rotation (rows must be "
                       f"orthonormal with determinant +1): {mounting.tolist()}"
                       + rounding_hint(mounting))
    ids = list(seen)
    ref = d.get("reference_camera")
    if ref is not None and ref not in seen:
        raise fail(f"reference_camera: {ref!r} is not a camera of cameras (known: "
                   f"{_known(ids)})")
    for block in blocks:
        _validate_block_assignment(block, ids, fail)


def _validate_block_assignment(block: Block, ids: list[str],
                               fail: Callable[[str], Exception]) -> None:
    at_raw = block.raw.get("at") or {}
    pre = f"{block.prefix}at"
    given = assignments_given(at_raw)
    if len(given) > 1:
        raise fail(f"{pre}.{given[1]}: not used with {pre}.{given[0]}; give each image's "
                   "camera one way (docs/camera-rigs.md)")
    if not given and len(ids) > 1:
        raise fail(f"{pre}: a rig of {len(ids)} cameras needs each image's camera: "
                   f"{pre}.columns.camera, {pre}.files or {pre}.camera_pattern "
                   "(docs/camera-rigs.md)")
    for i, entry in enumerate(at_raw.get("files") or []):
        if entry["camera"] not in ids:
            raise fail(f"{pre}.files[{i}].camera: {entry['camera']!r} is not a camera of "
                       f"cameras (known: {_known(ids)})")


def camera_settings(data: dict) -> tuple[list, str | None]:
    """``CalibrationSettings.cameras`` (:class:`~dgcalib_gui.core.rig.CameraSettings`,
    project order) and ``reference_camera`` of a validated project; ``([], None)``
    without ``cameras``."""
    if not has_rig(data):
        return [], None
    from ..core.rig import CameraSettings

    out = []
    for cam in data["cameras"]:
        lever = cam.get("lever_arm_m", [0.0, 0.0, 0.0])
        focal = cam.get("focal_length_mm")
        out.append(CameraSettings(
            id=str(cam["id"]), mounting=np.array(cam["mounting"], dtype=float),
            lever_camera_m=tuple(float(v) for v in lever),
            focal_length_mm=None if focal is None else float(focal)))
    ref = data.get("reference_camera")
    return out, None if ref is None else str(ref)


def apply_rig(settings: Any, data: dict) -> Any:
    """Put a rig's cameras into ``settings`` (a ``CalibrationSettings``): ``cameras``,
    ``reference_camera``, and the reference camera's mounting, lever arm and camera
    constant as the top-level ones (what code reading those gets for a rig)."""
    cameras, ref = camera_settings(data)
    if not cameras:
        return settings
    settings.cameras = cameras
    settings.reference_camera = ref
    settings.disabled_cameras = [str(c["id"]) for c in data["cameras"]
                                 if c.get("enabled", True) is False]
    head = next((c for c in cameras if c.id == ref), cameras[0])
    settings.mounting = np.array(head.mounting, dtype=float)
    settings.lever_camera_m = tuple(head.lever_camera_m)
    settings.system.focal_length_mm = head.focal_length_mm
    return settings


def at_files(block: Block) -> list[tuple[str | None, str, str]]:
    """``(camera or None, path text, key)`` of each AT file of a block: ``at.path``, or
    each of ``at.files`` (``blocks[1].at.files[2].path``)."""
    raw = block.raw.get("at") or {}
    pre = f"{block.prefix}at"
    files = raw.get("files")
    if files is None:
        return [(None, raw.get("path"), f"{pre}.path")]
    return [(e.get("camera"), e.get("path"), f"{pre}.files[{i}].path")
            for i, e in enumerate(files) if isinstance(e, dict)]


def set_camera_enabled(data: dict, camera_id: str, enabled: bool) -> bool:
    """Switch a rig's camera on or off (``cameras[].enabled``; on: the key is dropped,
    its default); True when the project changed. KeyError for an unknown camera."""
    for cam in data.get("cameras") or []:
        if isinstance(cam, dict) and cam.get("id") == camera_id:
            before = cam.get("enabled", True)
            if enabled:
                cam.pop("enabled", None)
            else:
                cam["enabled"] = False
            return before is not bool(enabled)
    raise KeyError(f"no camera {camera_id!r} in cameras")
