"""The settings dialog of a camera rig: each head's mounting and lever arm are its own.

With ``cameras`` the project refuses the top-level ``mounting``,
``lever_arm.camera_m`` and ``camera.focal_length_mm`` (io/project_rig.py): each
head has its own in ``cameras[]``. The dialog (:mod:`.settings_dialog`) shows those
fields disabled, with a tooltip saying where they are, and
:func:`without_camera_keys` leaves them out of the project it writes (the GNSS
antenna's lever arm stays: one antenna for the rig).
"""

from __future__ import annotations

from ..io.project_rig import has_rig

#: The tooltip of the dialog's per-camera fields for a rig.
PER_CAMERA = ("a rig: each camera has its own mounting, lever arm and camera constant "
              "(cameras[].mounting, cameras[].lever_arm_m, cameras[].focal_length_mm in the "
              "project file; docs/camera-rigs.md)")


def disable_camera_widgets(dialog) -> None:
    """For a rig: the mounting, camera lever arm and camera constant fields disabled."""
    if not has_rig(dialog.project.data):
        return
    widgets = [dialog.preset, *[b for row in dialog.matrix for b in row], *dialog.lever_cam,
               dialog.focal]
    for widget in widgets:
        widget.setEnabled(False)
        widget.setToolTip(PER_CAMERA)


def without_camera_keys(d: dict) -> dict:
    """The dialog's project dictionary without the top-level camera keys of a rig."""
    if not has_rig(d):
        return d
    d.pop("mounting", None)
    lever = d.get("lever_arm")
    if isinstance(lever, dict):
        lever.pop("camera_m", None)
    camera = d.get("camera")
    if isinstance(camera, dict):
        camera.pop("focal_length_mm", None)
        if not camera:
            d.pop("camera")
    return d
