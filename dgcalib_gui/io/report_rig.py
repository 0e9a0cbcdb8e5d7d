"""The report's sections of a rig (docs/camera-rigs.md): one per head and the rig table.

``<section id="cameras">`` holds a ``<div class="camera" id="camera-ID">`` per head
(project order): its mounting, boresight with sigmas, images, lever arm and its
correction, and its boresight per strip (the paper's Fig. 5 per head);
``<section id="rig">`` the rig table (``rig-table``): each head's deviation from its
nominal rotation relative to the reference head, with sigmas. From the calibration
file's ``cameras[]`` and ``rig`` (so the numbers are the file's); nothing for one
camera.
"""

from __future__ import annotations

from html import escape

from .report import _n, _param_cell, _section, _table

#: The sections a rig's report adds after ``boresight``.
RIG_SECTIONS = ("cameras", "rig")


def _slug(text: str) -> str:
    return "".join(ch if ch.isalnum() or ch in "-_" else "_" for ch in text)


def _camera(cam: dict, reference: str | None) -> str:
    b = cam["boresight"]
    s = b.get("sigma_deg") or [None] * 3
    head = f"Camera {escape(cam['id'])}" + (" (reference)" if cam["id"] == reference else "") \
        + ("" if cam.get("enabled", True) else " (switched off)")
    m = cam["mounting"]
    mounting = "[" + ", ".join("[" + ", ".join(f"{v:g}" for v in row) + "]" for row in m) + "]"
    lever = (cam.get("lever_arm") or {}).get("camera_m")
    corr = cam.get("lever_arm_correction_m")
    rows = [[escape(cam["id"]), str(cam["n_images"]), str(cam["n_used"]), _n(b.get("ex_deg")),
             _n(b.get("ey_deg")), _n(b.get("ez_deg")), _n(s[0]), _n(s[1]), _n(s[2])]]
    out = [f"<h3>{head}</h3>",
           f"<p class='small'>Mounting M {escape(mounting)}; lever arm (body, m) "
           f"{escape(str(lever))}" + (f"; camera constant {cam['focal_length_mm']:g} mm"
                                     if cam.get("focal_length_mm") is not None else "")
           + ".</p>",
           _table(["camera", "images", "used", "ex deg", "ey deg", "ez deg", "&sigma; ex",
                   "&sigma; ey", "&sigma; ez"], rows, f"camera-{_slug(cam['id'])}-table")]
    if corr is not None:
        out.append("<p class='small'>Lever-arm correction dl (given - true): " + ", ".join(
            f"{n} {_param_cell(corr, j, 'm')}" for j, n in enumerate("xyz")) + ".</p>")
    strips = []
    for st in cam.get("strips") or []:
        sg = st.get("sigma_deg") or [None] * 3
        strips.append([escape(str(st["id"])), str(st["n_images"]), str(st["n_used"]),
                       _n(st.get("ex_deg")), _n(st.get("ey_deg")), _n(st.get("ez_deg")),
                       _n(sg[0]), _n(sg[1]), _n(sg[2])])
    if strips:
        out.append(_table(["strip", "n", "used", "ex", "ey", "ez", "&sigma;ex", "&sigma;ey",
                           "&sigma;ez"], strips, f"camera-{_slug(cam['id'])}-strips"))
    out += [f"<p class='small nd'>{escape(n)}</p>" for n in cam.get("notes") or []]
    return f'<div class="camera keep" id="camera-{_slug(cam["id"])}">' + "\n".join(out) + \
        "</div>"


def _rig(rig: dict) -> str:
    rows = []
    for h in rig["relative"]:
        a, s = h["angles_deg"], h["sigma_deg"]
        rows.append([escape(h["camera"]) + (" (reference)" if h["camera"] == rig["reference"]
                                            else ""),
                     _n(a[0]), _n(a[1]), _n(a[2]), _n(s[0]), _n(s[1]), _n(s[2]),
                     str(h.get("n_pairs") or 0)])
    return (_table(["camera", "a deg", "b deg", "c deg", "&sigma; a", "&sigma; b", "&sigma; c",
                    "exposures paired"], rows, "rig-table")
            + f"<p class='small'>Relative to camera {escape(rig['reference'])}: "
            + escape(rig.get("definition") or "") + ".</p>"
            + "".join(f"<p class='small nd'>{escape(n)}</p>" for n in rig.get("notes") or []))


def rig_sections(calib: dict) -> list[str]:
    """The ``cameras`` and ``rig`` sections of a rig's report (none for one camera)."""
    cameras = calib.get("cameras")
    if not cameras:
        return []
    rig = calib.get("rig")
    reference = rig["reference"] if rig else None
    intro = (f"<p class='small'>{len(cameras)} cameras: "
             + ", ".join(escape(c["id"]) for c in cameras)
             + (f". The report's other sections are camera {escape(reference)}'s, the "
                "reference." if reference else ".") + "</p>")
    out = [_section("cameras", "Cameras", intro + "\n".join(
        _camera(c, reference) for c in cameras))]
    if rig:
        out.append(_section("rig", "Rig check: relative rotations", _rig(rig)))
    return out
