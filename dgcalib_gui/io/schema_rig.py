"""The project schema's keys of a camera rig (docs/camera-rigs.md), for :mod:`.schema`.

``cameras[]`` and ``reference_camera`` at the top level; ``files`` (one AT file per
camera, instead of ``path``) and ``camera_pattern`` in an ``at`` section (the AT's
``camera`` column is a role of the formats table, :mod:`.formats`). The checks across
keys of the ``at`` section (:func:`at_checks`) are here; those joining several
sections are :mod:`.project_rig`'s.
"""

from __future__ import annotations

from collections.abc import Callable

from .schema_nodes import (
    Boolean,
    Context,
    Key,
    ListOf,
    Matrix3,
    Nullable,
    Number,
    Section,
    Text,
    shown,
)

CAMERA_ID = Text(what="a camera id (text)")


def at_keys() -> dict[str, Key]:
    """``files`` and ``camera_pattern`` of an ``at`` section."""
    at_file = Section({
        "camera": Key(CAMERA_ID, "the camera (`cameras[].id`) of every image of the file",
                      required=True),
        "path": Key(Text(what="a file path", is_path=True), "the AT file of that camera, "
                    "relative to the project file", required=True),
    }, "object {camera, path}")
    return {
        "files": Key(Nullable(ListOf(at_file, what="list of {camera, path}")),
                     "a rig: one AT file per camera instead of `path`, all read with this "
                     "section's keys (docs/camera-rigs.md)", None),
        "camera_pattern": Key(Nullable(Text(what="a regular expression with a group "
                                            "(?P<camera>...)")),
                              "a rig: each image's camera from its id: a Python regular "
                              "expression matching the whole id, its group `camera` the "
                              "camera id (docs/camera-rigs.md)", None),
    }


def top_keys(vector3: Callable[[str], ListOf]) -> dict[str, Key]:
    """``cameras`` and ``reference_camera`` of the project."""
    camera_entry = Section({
        "id": Key(CAMERA_ID, "the camera's id (text without '/', unique)", required=True),
        "mounting": Key(Matrix3(), "its nominal mounting `M` (a rotation, as `mounting`)",
                        required=True),
        "lever_arm_m": Key(vector3("m"), "IMU centre to its projection centre, body frame",
                           [0.0, 0.0, 0.0]),
        "focal_length_mm": Key(Nullable(Number(minimum=0.0, exclusive_minimum=True,
                                               unit="mm")),
                               "the camera constant `c` the AT used for it", None),
        "enabled": Key(Boolean(), "false: its images are left out of what the heads share "
                       "(shifts, the rig's reference); its own estimate is still shown",
                       True),
    }, "object {id, mounting, lever_arm_m, focal_length_mm, enabled}")
    return {
        "cameras": Key(ListOf(camera_entry, what="list of cameras {id, mounting, "
                              "lever_arm_m, focal_length_mm}"),
                       "a rig: the heads on the one IMU, each with its nominal mounting, lever "
                       "arm and camera constant (then no top-level `mounting`, "
                       "`lever_arm.camera_m`, `camera`); absent: one camera "
                       "(docs/camera-rigs.md)", None),
        "reference_camera": Key(Nullable(CAMERA_ID), "a rig: the head the others' relative "
                                "rotations are given to; null: the first of `cameras`", None),
    }


def at_checks(columns_fit_format: Callable[[dict, str, Context], None]
              ) -> Callable[[dict, str, Context], None]:
    """The AT section's checks across keys: ``path`` or ``files`` (one of them), then
    the columns against the format; ``camera_pattern`` with its group ``camera``."""

    def check(value: dict, path: str, ctx: Context) -> None:
        where = f"{path}." if path else ""
        if "path" not in value and value.get("files") is None:
            raise ctx.fail(f"{where}path: missing (AT exterior orientation file, relative to "
                           "the project file; or files, one per camera)")
        if "path" in value and value.get("files") is not None:
            raise ctx.fail(f"{where}files: not used with {where}path; give the AT either as "
                           "one file (path) or as one file per camera (files)")
        pattern = value.get("camera_pattern")
        if pattern is not None:
            import re  # (only for a rig's pattern)

            try:
                compiled = re.compile(pattern)
            except re.error as exc:
                raise ctx.fail(f"{where}camera_pattern: not a regular expression: "
                               f"{exc}") from None
            if "camera" not in compiled.groupindex:
                raise ctx.fail(f"{where}camera_pattern: {shown(pattern)} has no named group "
                               "camera; write it as (?P<camera>...) around the camera id")
        columns_fit_format(value, path, ctx)

    return check
