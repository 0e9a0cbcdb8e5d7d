"""What a rig's calibration file may hold: ``cameras[]``, ``rig``, ``images[].camera``.

Part of :mod:`.calibration_schema` (which builds its schema with :func:`build`, from
its own value types, and runs :func:`check_rig` after the key walk); the layout is
:mod:`.calibration_rig`'s. Checked across keys: camera ids unique, the rig's
reference and every relative rotation's camera and every image's camera a camera of
``cameras[]``.
"""

from __future__ import annotations

from types import ModuleType
from typing import Any

from .schema_nodes import Boolean, Invalid, Key, ListOf, Matrix3, Nullable, Section, shown


def build(cs: ModuleType) -> tuple[Key, Key]:
    """The ``cameras`` and ``rig`` keys, from the calibration schema's value types
    (``cs``: :mod:`.calibration_schema`, with its nodes defined)."""
    angle = cs._ANGLE
    strip = Section({
        "id": cs._req(cs._TEXT), "enabled": Key(Boolean()),
        "n_images": cs._req(cs._COUNT), "n_used": cs._req(cs._COUNT),
        "ex_deg": cs._num("deg", **angle), "ey_deg": cs._num("deg", **angle),
        "ez_deg": cs._num("deg", **angle), "sigma_deg": cs._triple("deg", 0.0),
        "gross": Key(Boolean()), "forced": Key(Boolean()),
        "off_deg": cs._num("deg", minimum=0.0, maximum=180.0),
    }, extra=cs._forced_is_gross)
    # a head without an estimate (no image, or switched off before any) has null angles
    boresight = Section({
        "ex_deg": Key(Nullable(cs.Number(unit="deg", **angle)), required=True),
        "ey_deg": Key(Nullable(cs.Number(unit="deg", **angle)), required=True),
        "ez_deg": Key(Nullable(cs.Number(unit="deg", **angle)), required=True),
        "sigma_deg": cs._triple("deg", 0.0),
        "n_images": cs._COUNT_N,
    })
    camera = Section({
        "id": cs._req(cs._TEXT), "enabled": Key(Boolean()),
        "mounting": cs._req(cs.Rotation("a 3x3 rotation matrix (three rows of three "
                                        "numbers)")),
        "lever_arm": Key(Section({"camera_m": cs._triple("m", nullable_items=False)})),
        "focal_length_mm": cs._num("mm", minimum=0.0, exclusive_minimum=True),
        "boresight": cs._req(boresight),
        "n_images": cs._req(cs._COUNT), "n_used": cs._req(cs._COUNT),
        "outliers": Key(Section({
            "threshold": cs._num(minimum=0.0), "scale_deg": cs._triple("deg", 0.0),
            "scale_m": cs._triple("m", 0.0), "n_flagged": cs._COUNT_N})),
        "lever_arm_correction_m": Key(cs.PARAMETER3),
        "strips": Key(ListOf(strip)),
        "notes": cs._IDS,
    })
    matrix = Nullable(Matrix3())
    relative = Section({
        "camera": cs._req(cs._TEXT), "enabled": Key(Boolean()),
        "nominal": Key(matrix), "rotation": Key(matrix),
        "angles_deg": cs._triple("deg", required=True),
        "sigma_deg": cs._triple("deg", 0.0, required=True),
        "n_pairs": cs._COUNT_N,
    })
    rig = Section({
        "reference": cs._req(cs._TEXT), "definition": cs._TEXT_N,
        "relative": cs._req(ListOf(relative)), "notes": cs._IDS,
    })
    return Key(ListOf(camera)), Key(rig)


def check_rig(data: dict[str, Any]) -> None:
    """The rules across keys of a rig's file (after the key walk); :class:`Invalid`."""
    cameras = data.get("cameras")
    if cameras is None:
        for key in ("rig",):
            if key in data:
                raise Invalid(f"{key}: only written with cameras (a rig's heads)")
        return
    ids: dict[str, int] = {}
    for i, cam in enumerate(cameras):
        if cam["id"] in ids:
            raise Invalid(f"cameras[{i}].id: camera {shown(cam['id'])} is listed twice (also "
                          f"cameras[{ids[cam['id']]}])")
        ids[cam["id"]] = i
    known = ", ".join(ids)
    rig = data.get("rig")
    if rig is not None:
        if rig["reference"] not in ids:
            raise Invalid(f"rig.reference: {shown(rig['reference'])} is not a camera of "
                          f"cameras ({known})")
        for i, rel in enumerate(rig["relative"]):
            if rel["camera"] not in ids:
                raise Invalid(f"rig.relative[{i}].camera: {shown(rel['camera'])} is not a "
                              f"camera of cameras ({known})")
    images = data.get("images")
    if isinstance(images, list):
        for i, im in enumerate(images):
            cam = im.get("camera")
            if cam is not None and cam not in ids:
                raise Invalid(f"images[{i}].camera: {shown(cam)} is not a camera of cameras "
                              f"({known})")
