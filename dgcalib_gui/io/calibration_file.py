"""The calibration file (JSON): what a calibration run found, per block, strip, image.

Written as strict JSON: an unknown value (a sigma from one image, a per-image
residual that came out NaN, an infinite time) is ``null``, never ``NaN`` or
``Infinity``. Read back (as an input of georef, report, compare) through
:func:`read_calibration`, which checks every key (:mod:`.calibration_schema`).
"""

from __future__ import annotations

import datetime as _dt
import json
import math
import os
from collections.abc import Iterator, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from .. import SOFTWARE
from ..core import parallel
from ..core.calibration import CalibrationResult, CalibrationSettings
from ..core.system import ALPHA as ALPHA_LEVEL
from ..errors import InputError
from . import json_text, strict_json
from .atomic import atomic_write_chunks
from .calibration_rig import with_rig
from .calibration_schema import DEFINITION, FORMAT_VERSION, validate_calibration


def _num(x: float | None, digits: int | None = None) -> float | None:
    """JSON number or null (None, NaN, infinities)."""
    if x is None:
        return None
    x = float(x)
    if not math.isfinite(x):
        return None
    return round(x, digits) if digits is not None else x


def _deg(v: np.ndarray) -> list:
    return [_num(a, 9) for a in np.degrees(np.asarray(v, dtype=float))]


def _m(v: np.ndarray) -> list:
    return [_num(a, 6) for a in np.asarray(v, dtype=float)]


def calibration_to_dict(result: CalibrationResult, settings: CalibrationSettings,
                        project_name: str, unmatched: tuple[list, list] = ([], []),
                        extra: dict | None = None) -> dict[str, Any]:
    """The calibration file's content (angles in degrees, lengths in metres).

    ``"images"`` is an :class:`ImageRecords`: a sequence of the per-image dicts,
    kept as columns (``to_list()`` for a plain list, e.g. for ``json.dumps``).
    """
    b = np.degrees(result.block_angles_rad)
    origin = settings.frame.ltp_origin_deg
    out: dict[str, Any] = {
        "dgcalib_calibration": FORMAT_VERSION,
        "project": project_name,
        "software": SOFTWARE,
        "created": _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds"),
        "method": result.method,
        "frame": result.frame,
        "crs": settings.frame.crs,
        "ltp_origin": [_num(v) for v in origin] if origin is not None else None,
        "definition": DEFINITION,
        "mounting": [[_num(v) for v in row]
                     for row in np.asarray(settings.mounting, dtype=float).tolist()],
        "lever_arm": {"gnss_antenna_m": [_num(v) for v in settings.lever_gnss_m],
                      "camera_m": [_num(v) for v in settings.lever_camera_m]},
        "boresight": {
            "ex_deg": _num(b[0], 9), "ey_deg": _num(b[1], 9), "ez_deg": _num(b[2], 9),
            "sigma_deg": _deg(result.block_sigma_rad), "n_images": result.block_n_used,
        },
        "outliers": {
            "k": _num(result.k), "threshold": _num(result.outlier_threshold, 4),
            "rule": "any of ex, ey, ez, dE, dN, dU minus the median of the other "
                    "images of its strip, over the block's robust scale (1.4826 MAD, then "
                    "truncation-corrected RMS), > threshold (Sidak-adjusted k)",
            "scale_deg": _deg(result.outlier_scale[:3]),
            "scale_m": _m(result.outlier_scale[3:]),
            "n_flagged": result.n_outliers,
        },
        "strips": [
            {
                "id": s.id, "enabled": s.enabled, "n_images": s.n_images, "n_used": s.n_used,
                "ex_deg": _num(np.degrees(s.angles_rad[0]), 9),
                "ey_deg": _num(np.degrees(s.angles_rad[1]), 9),
                "ez_deg": _num(np.degrees(s.angles_rad[2]), 9),
                "sigma_deg": _deg(s.sigma_rad), "pc_mean_m": _m(s.pc_mean_m),
                "pc_std_m": _m(s.pc_std_m), "heading_deg": _num(s.heading_deg, 3),
                "block": s.block,
                # far off the other strips: left out of the block estimate, or forced in
                # by strips.include; off_deg null when unknown (no image used)
                "gross": bool(s.gross), "forced": bool(s.forced),
                "off_deg": _num(s.off_deg, 6),
                # direction of flight (azimuth from north, local ENU) and ground speed
                "track_deg": _num(np.degrees(s.track_rad), 3),
                "speed_m_s": _num(s.speed_m_s, 3),
            }
            for s in result.strips
        ],
        "blocks": [
            {"id": b.id, "n_images": b.n_images, "n_used": b.n_used,
             "ex_deg": _num(np.degrees(b.angles_rad[0]), 9),
             "ey_deg": _num(np.degrees(b.angles_rad[1]), 9),
             "ez_deg": _num(np.degrees(b.angles_rad[2]), 9),
             "sigma_deg": _deg(b.sigma_rad), "terrain_height_m": _num(b.terrain_height_m),
             "mean_height_above_ground_m": _num(b.mean_height_above_ground_m, 3)
             if b.mean_height_above_ground_m is not None else None}
            for b in result.blocks
        ],
        "images": ImageRecords(result),
        "unmatched": {"at_only": list(unmatched[0]), "navigation_only": list(unmatched[1])},
        "warnings": list(result.warnings),
        "diagnostics": [{"code": d.code, "message": d.message, "check": d.check,
                         "severity": d.severity}
                        for d in getattr(result, "diagnostics", None) or []],
    }
    focal = getattr(settings.system, "focal_length_mm", None)
    if focal is not None:  # the camera the AT used (georef compares it with its project's)
        out = _insert_after(out, "lever_arm", "camera", {"focal_length_mm": _num(focal)})
    if result.system is not None:
        out["system"] = system_to_dict(result.system, time_offsets_of_settings(settings))
    out = with_rig(out, result)  # a rig's cameras[] and rig (io/calibration_rig.py)
    if extra:
        out.update(extra)
    return out


def _insert_after(d: dict, after: str, key: str, value: Any) -> dict:
    out: dict[str, Any] = {}
    for k, v in d.items():
        out[k] = v
        if k == after:
            out[key] = value
    return out


def _param_list(params) -> dict:
    return {
        "value": [p.value for p in params], "sigma": [p.sigma for p in params],
        "determinable": [p.determinable for p in params],
        "reason": [p.reason for p in params],
    }


def time_offsets_of_settings(settings: CalibrationSettings) -> list[dict] | None:
    """``navigation.time_offset_s`` of every block the calibration read (``settings.inputs``,
    what the project claims per block); None when the settings do not say (then the
    calibration file records no offsets: unknown)."""
    inputs = getattr(settings, "inputs", None)
    if inputs is None or not inputs.blocks:
        return None
    return [{"block": str(bid), "time_offset_s": _num(b.time_offset_s, 9)}
            for bid, b in inputs.blocks.items()]


def system_to_dict(system, time_offsets: list[dict] | None = None) -> dict[str, Any]:
    """The ``system`` section: lever arm, shifts, dc, drift, strip consistency.

    ``time_offsets``: the blocks' ``navigation.time_offset_s`` the time delay was
    estimated with (:func:`time_offsets_of_settings`), recorded with it."""
    lever = None
    if system.lever_arm:
        lever = _param_list(system.lever_arm)
        lever["value"] = [_num(v, 6) for v in lever["value"]]
        lever["sigma"] = [_num(v, 6) for v in lever["sigma"]]
        # a value that came out unknown is not determinable, whatever the flag said
        lever["determinable"] = [bool(d) and v is not None
                                 for d, v in zip(lever["determinable"], lever["value"])]
    dc = None
    if system.dc_mm is not None:
        value = _num(system.dc_mm.value, 6)
        dc = {"value": value, "sigma": _num(system.dc_mm.sigma, 6),
              "determinable": bool(system.dc_mm.determinable) and value is not None,
              "reason": system.dc_mm.reason}
    sc = system.strip_consistency
    return {
        "shift_model": system.shift_model,
        "lever_arm_correction_m": lever,
        "shifts": [
            {"id": s.id, "value_m": _m(s.value_m), "sigma_m": _m(s.sigma_m),
             "drift_m_per_h": None if s.drift_m_per_h is None else _m(s.drift_m_per_h),
             "drift_sigma_m_per_h": (None if s.drift_sigma_m_per_h is None
                                     else _m(s.drift_sigma_m_per_h))}
            for s in system.shifts
        ],
        "dc_mm": dc,
        "sigma0": _num(system.sigma0, 4),
        "n_images": system.n_images,
        "boresight_drift": [
            {"block": d.block, "value_deg_per_h": [_num(v, 7) for v in d.value_deg_per_h],
             "sigma_deg_per_h": [_num(v, 7) for v in d.sigma_deg_per_h],
             "significant": [bool(v) for v in d.significant], "level": ALPHA_LEVEL,
             "duration_h": _num(d.duration_h, 4)}
            for d in system.boresight_drift
        ],
        "strip_consistency": None if sc is None else {
            "chi2": _num(sc.chi2, 4), "dof": sc.dof, "p_value": _num(sc.p_value, 6),
            "worst_strips": sc.worst_strips, "deviating_strips": sc.deviating_strips,
        },
        "notes": list(system.notes),
        "weighting": system.weighting,
        **({} if system.time_delay is None else
           {"time_delay_s": time_delay_to_dict(system.time_delay, time_offsets)}),
    }


#: The sign convention of ``system.time_delay_s``, written with it.
TIME_DELAY_CONVENTION = ("dt > 0: the exposure happened dt seconds after the logged time; "
                         "adding dt to navigation.time_offset_s removes it")


def _delay(d) -> dict[str, Any]:
    value = _num(d.value_s, 9)
    return {"value": value, "sigma": _num(d.sigma_s, 9),
            "determinable": bool(d.determinable) and value is not None, "reason": d.reason}


def time_delay_to_dict(td, time_offsets: list[dict] | None = None) -> dict[str, Any]:
    """``system.time_delay_s``: ``{value, sigma, determinable, reason}`` (seconds) of the
    one ``dt``, or (``"block"``) null with ``blocks[]``; how it was found; and
    ``time_offsets[]`` {``block``, ``time_offset_s``}: the ``navigation.time_offset_s``
    each block's ``dt`` was estimated with (``null`` when not known), so that applying
    ``dt`` later adds only what the project's offset does not hold already
    (:mod:`.apply_time_delay`)."""
    out = _delay(td) if td.mode == "one" else {
        "value": None, "sigma": None, "determinable": False, "reason": td.reason}
    if td.mode == "block":
        out["blocks"] = [{"block": d.block, **_delay(d)} for d in td.delays]
    change = td.boresight_change_rad
    out.update({
        "convention": TIME_DELAY_CONVENTION,
        "velocity_source": td.velocity_source or None,
        "n_one_sided": int(td.n_one_sided), "n_left_out": int(td.n_left_out),
        "attitude_reinterpolated": bool(td.attitude_reinterpolated),
        "boresight_change_deg": None if change is None else _deg(change),
        "time_offsets": None if time_offsets is None else [dict(o) for o in time_offsets],
    })
    return out


def _null_rows(values: np.ndarray) -> list[list]:
    """``values.tolist()`` with None for NaN and infinities (only checked per row when
    some value is not finite)."""
    rows = values.tolist()
    bad = ~np.isfinite(values)
    if bad.any():
        for i in np.flatnonzero(bad.any(axis=1)).tolist():
            rows[i] = [v if math.isfinite(v) else None for v in rows[i]]
    return rows


def _nulls(value: Any) -> Any:
    """``value`` with every NaN or infinite float replaced by None (lists, dicts)."""
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, dict):
        return {k: _nulls(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_nulls(v) for v in value]
    return value


def _leaf(value: Any) -> str:
    """Strict JSON of a leaf value (unknown numbers as null, never NaN or Infinity)."""
    try:
        return json.dumps(value, ensure_ascii=False, allow_nan=False)
    except ValueError:  # a NaN or infinity slipped through: unknown, i.e. null
        return json.dumps(_nulls(value), ensure_ascii=False, allow_nan=False)


class ImageRecords(Sequence):
    """The per-image records of the calibration file, kept as columns.

    A read-only sequence of ``{"id", "strip", "time", "used", "outlier",
    "angles_deg", "pc_residual_m"}`` dicts (angles rounded to 1e-9 deg, residuals
    to 1e-6 m, non-finite time as None), built when they are first read
    (iterating builds them all once and keeps them, as a list would).
    :func:`write_calibration` writes their JSON text, one record per line, in
    blocks of images with whole-column numpy operations (:mod:`.json_text`), the
    same bytes as ``json.dumps`` of each dict: a million dicts would take about
    a gigabyte and the pure-Python encoder tens of seconds.
    """

    #: Images per block of text written.
    BLOCK = 65536

    def __init__(self, result: CalibrationResult) -> None:
        self.image_id = np.asarray(result.image_id, dtype=str)
        self.strip = np.asarray(result.strip, dtype=str)
        self.time_s = np.asarray(result.time_s, dtype=float)
        self.used = np.asarray(result.used, dtype=bool)
        self.outlier = np.asarray(result.outlier, dtype=bool)
        self.angles_rad = np.asarray(result.angles_rad, dtype=float).reshape(-1, 3)
        self.pc_residual_m = np.asarray(result.pc_residual_m, dtype=float).reshape(-1, 3)
        camera = getattr(result, "camera", None) if getattr(result, "cameras", None) else None
        #: a rig's camera of each image (a ``"camera"`` after ``"strip"``); None: one camera
        self.camera = None if camera is None else np.asarray(camera, dtype=str)
        self._list: list[dict] | None = None

    def __len__(self) -> int:
        return int(self.image_id.shape[0])

    def __iter__(self):
        # a reader of every record (georef, report) gets them built once, like a list
        return iter(self._all())

    def __getitem__(self, index):
        if self._list is not None:
            return self._list[index]
        if isinstance(index, slice):
            return self._records(*index.indices(len(self)))
        i = range(len(self))[index]  # IndexError, negative indices
        return self._records(i, i + 1)[0]

    def _all(self) -> list[dict]:
        if self._list is None:
            self._list = self._records(0, len(self))
        return self._list

    def __eq__(self, other) -> bool:
        if isinstance(other, (ImageRecords, list, tuple)):
            return self.to_list() == list(other)
        return NotImplemented

    def to_list(self) -> list[dict]:
        return list(self._all())

    def _columns(self, a: int, b: int, step: int = 1):
        s = slice(a, b, step)
        return (np.round(np.degrees(self.angles_rad[s]), 9),
                np.round(self.pc_residual_m[s], 6))

    def _records(self, a: int, b: int, step: int = 1) -> list[dict]:
        s = slice(a, b, step)
        ang, pc = self._columns(a, b, step)
        t = [None if not math.isfinite(v) else v for v in self.time_s[s].tolist()]
        ang_l, pc_l = _null_rows(ang), _null_rows(pc)
        if self.camera is not None:
            return [
                {"id": i, "strip": st, "camera": cam, "time": tt, "used": u, "outlier": o,
                 "angles_deg": aa, "pc_residual_m": p}
                for i, st, cam, tt, u, o, aa, p in zip(
                    self.image_id[s].tolist(), self.strip[s].tolist(),
                    self.camera[s].tolist(), t, self.used[s].tolist(),
                    self.outlier[s].tolist(), ang_l, pc_l)
            ]
        return [
            {"id": i, "strip": st, "time": tt, "used": u, "outlier": o, "angles_deg": aa,
             "pc_residual_m": p}
            for i, st, tt, u, o, aa, p in zip(self.image_id[s].tolist(), self.strip[s].tolist(),
                                              t, self.used[s].tolist(),
                                              self.outlier[s].tolist(), ang_l, pc_l)
        ]

    def json_blocks(self, indent: int = 1) -> Iterator[bytes]:
        """The UTF-8 text of the list, one record per line, in blocks.

        The same bytes as :func:`_dump` of the list of dicts (``json.dumps`` of
        each record on its own line), built column-wise.
        """
        n = len(self)
        if n == 0:
            yield b"[]"
            return
        i1, i2 = " " * indent, " " * (2 * indent)
        yield b"[\n"
        for a in range(0, n, self.BLOCK):
            b = min(n, a + self.BLOCK)
            m = b - a
            ang, pc = self._columns(a, b)

            def c(text: str, m: int = m):
                return json_text.constant(text, m)

            # the columns' text side by side on the cores (core/parallel.py)
            ids, strips, times, a0, a1, a2, p0, p1, p2 = parallel.run(
                lambda s=slice(a, b): json_text.string_block(self.image_id[s]),
                lambda s=slice(a, b): json_text.string_block(self.strip[s]),
                lambda s=slice(a, b): json_text.float_block(self.time_s[s], "null"),
                *(lambda col=col: json_text.float_block(col, "null") for col in ang.T),
                *(lambda col=col: json_text.float_block(col, "null") for col in pc.T))
            cams = [] if self.camera is None else [
                c(', "camera": '), json_text.string_block(self.camera[a:b])]
            blocks = [
                c(f'{i2}{{"id": '), ids, c(', "strip": '), strips, *cams, c(', "time": '),
                times,
                c(', "used": '), json_text.choice_block(self.used[a:b], "true", "false"),
                c(', "outlier": '),
                json_text.choice_block(self.outlier[a:b], "true", "false"),
                c(', "angles_deg": ['), a0, c(", "), a1, c(", "), a2,
                c('], "pc_residual_m": ['), p0, c(", "), p1, c(", "), p2,
                c("]},\n"),
            ]
            half = m // 2
            text = b"".join(parallel.run(
                lambda blocks=blocks, h=half: json_text.join_rows([x[:h] for x in blocks]),
                lambda blocks=blocks, h=half: json_text.join_rows([x[h:] for x in blocks])))
            yield text[:-2] if b == n else text  # no comma after the last record
        yield f"\n{i1}]".encode()


def _dump(value: Any, level: int, indent: int) -> str:
    """JSON text of ``value`` at nesting ``level``: objects one key a line, lists of
    objects one object a line, everything else (numbers, strings, lists of numbers)
    inline. Leaves go through ``json.dumps`` without indent, i.e. its C encoder;
    the indented pure-Python encoder would take seconds on thousands of strips."""
    pad, inner = " " * (indent * level), " " * (indent * (level + 1))
    if isinstance(value, dict):
        if not value:
            return "{}"
        rows = [f"{inner}{json.dumps(str(k), ensure_ascii=False)}: {_dump(v, level + 1, indent)}"
                for k, v in value.items()]
        return "{\n" + ",\n".join(rows) + f"\n{pad}}}"
    if isinstance(value, (list, tuple)) and value and all(isinstance(v, dict) for v in value):
        return "[\n" + ",\n".join(inner + _leaf(v) for v in value) + f"\n{pad}]"
    return _leaf(value)


#: ``DGCALIB_PLAIN_JSON=1``: the images written by ``json.dumps`` of each record's dict
#: (the same bytes, slower), for ``bench_calibrate.py --plain json``.
PLAIN_JSON = os.environ.get("DGCALIB_PLAIN_JSON", "") == "1"


def _json_chunks(content: dict, indent: int = 1) -> Iterator[bytes]:
    """The calibration file as UTF-8 blocks (see :func:`_dump` for the layout); an
    :class:`ImageRecords` value of ``"images"`` is written column-wise, one image a
    line, the same bytes as a list of its dicts."""
    images = content.get("images")
    if not isinstance(images, ImageRecords):
        yield (_dump(content, 0, indent) + "\n").encode("utf-8")
        return
    if PLAIN_JSON:  # the plain path: json.dumps of each image's dict
        yield (_dump({**content, "images": images.to_list()}, 0, indent) + "\n").encode()
        return
    keys = list(content)
    pad = " " * indent
    yield b"{\n"
    for i, key in enumerate(keys):
        sep = ",\n" if i < len(keys) - 1 else "\n"
        yield f"{pad}{json.dumps(str(key), ensure_ascii=False)}: ".encode("utf-8")
        if key == "images":
            yield from images.json_blocks(indent)
            yield sep.encode()
        else:
            yield (_dump(content[key], 1, indent) + sep).encode("utf-8")
    yield b"}\n"


def write_calibration(path: str | os.PathLike, content: dict) -> None:
    """Write the calibration file atomically (JSON, one-space indent, one image a line)."""
    atomic_write_chunks(path, _json_chunks(content))


def read_calibration(path: str | os.PathLike) -> dict:
    """Read and check a calibration file given as an input (written by
    :func:`write_calibration` or typed in: :mod:`.calibration_schema` gives what it may
    hold, the minimal one is the boresight).

    Raises
    ------
    InputError
        One line naming the file and the key path (or the line) of the problem.
    """
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise InputError(path, "calibration file not found") from None
    except (OSError, UnicodeDecodeError, ValueError) as exc:
        raise InputError(path, f"cannot read: {exc}") from None
    return validate_calibration(strict_json.loads(text, path), path)
