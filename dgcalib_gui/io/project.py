"""The project file (``*.dgcal``, JSON): load, validate, edit, save atomically.

Every key is known (:mod:`.schema`): an unknown key is refused, naming the
nearest known one; free text goes into ``notes``. The raw JSON dictionary is
kept as it was read, and defaults are applied when the settings are read
(:meth:`Project.settings`), not written into the file.
"""

from __future__ import annotations

import copy
import hashlib
import os
from pathlib import Path
from typing import Any

import numpy as np

from ..core.calibration import CalibrationSettings, StripSettings
from ..core.diagnostics import InputDescription
from ..core.frames import parse_crs
from ..core.geometry import FrameSettings
from ..core.rotations import is_rotation, rounding_hint
from ..core.system import SystemSettings
from ..errors import InputError
from . import formats, json_layout, schema, strict_json, units
from .atomic import atomic_write_text
from .input_files import decode_utf8, read_bytes
from .project_drone import drone_keys, implied_mounting
from .project_rig import apply_rig, at_files, set_camera_enabled, validate_rig
from .schema_nodes import got

FORMAT_VERSION = 1
PROJECT_SUFFIX = ".dgcal"
#: Values of ``at.format`` and ``navigation.format``, and the navigation formats that
#: are trajectories sampled in time, read with an events file: the table of formats'.
AT_FORMATS = formats.AT_FORMATS
NAV_FORMATS = formats.NAVIGATION_FORMATS
TRAJECTORY_FORMATS = formats.TRAJECTORY_FORMATS
TIME_SYSTEMS = schema.TIME_SYSTEMS
#: The CRS of an SBET trajectory when navigation.crs is not given.
SBET_DEFAULT_CRS = "EPSG:4979"
#: The navigation formats whose positions are WGS 84 latitude, longitude and
#: ellipsoidal height unless navigation.crs says otherwise.
GEOGRAPHIC_DEFAULT_FORMATS = ("sbet", "dji-images")
ANGLE_UNITS = units.ANGLE_UNITS

#: The default of every key (sections as dicts), from the schema.
DEFAULTS: dict[str, Any] = schema.defaults(schema.project_schema())
#: The block id of a single-block project (the ``at``/``navigation`` shorthand).
SINGLE_BLOCK_ID = "1"


def _section(data: dict, name: str) -> dict:
    value = data.get(name, {})
    return value if isinstance(value, dict) else {}


class Block:
    """One block of a project: its AT and navigation sections, defaults applied.

    A project holds either ``"blocks": [{"id", "at", "navigation",
    "terrain_height_m"}, ...]`` or, as shorthand for one block, top-level
    ``"at"`` and ``"navigation"`` (and ``"terrain_height_m"``).
    """

    def __init__(self, project: Project, raw: dict, block_id: str, prefix: str) -> None:
        self.project = project
        self.raw = raw
        self.id = block_id
        self.prefix = prefix  # "" or "blocks[1]." for messages

    def _merged(self, name: str) -> dict:
        merged = dict(DEFAULTS[name])
        merged.update(_section(self.raw, name))
        return merged

    @property
    def at(self) -> dict:
        at = self._merged("at")
        if at["format"] == "opensfm" and at["frame"] == "ltp" and at["ltp_origin"] is None:
            from .opensfm import project_origin

            raw = _section(self.raw, "at")
            path = raw.get("path")
            if isinstance(path, str) and path:
                origin, _ = project_origin(self.project.resolve(path), at["reference_lla"])
                at["ltp_origin"] = list(origin) if origin is not None else None
        return at

    @property
    def navigation(self) -> dict:
        nav = self._merged("navigation")
        if nav["crs"] is None:
            nav["crs"] = (SBET_DEFAULT_CRS if nav["format"] in GEOGRAPHIC_DEFAULT_FORMATS
                          else self.project.crs)
        return nav

    @property
    def terrain_height_m(self) -> float | None:
        v = self.raw.get("terrain_height_m")
        return float(v) if _is_number(v) else None

    @property
    def at_path(self) -> Path:
        """The AT file (a rig's ``at.files``: the first; :attr:`at_paths` has them all)."""
        return self.at_paths[0][1]

    @property
    def at_paths(self) -> list[tuple[str | None, Path, str]]:
        """``(camera or None, path, key)`` of every AT file (``at.files`` of a rig)."""
        return [(cam, self.project.resolve(p), key) for cam, p, key in at_files(self)]

    @property
    def navigation_path(self) -> Path:
        return self.project.resolve(self.raw["navigation"]["path"])

    @property
    def events_path(self) -> Path | None:
        """The exposure events file of a trajectory block, None for per-image navigation."""
        events = self.navigation["events"]
        return self.project.resolve(events) if isinstance(events, str) and events else None


class Project:
    """A calibration project: the JSON dictionary and where it lives.

    Parameters
    ----------
    data : dict
        The project dictionary (validated by :meth:`validate`).
    path : str or Path, optional
        The project file; relative input paths are resolved against its folder.
    """

    def __init__(self, data: dict, path: str | os.PathLike | None = None) -> None:
        self.data = data
        self.path = None if path is None else Path(path)
        #: SHA-256 of the file as last read or written (None: not from a file); the
        #: recovery copy records it to see whether the file changed since
        self.source_sha256: str | None = None

    # ---- loading and saving -------------------------------------------------
    @staticmethod
    def warm_up() -> None:
        """Do once what the first :meth:`load` would do cold (8 ms): PROJ opens its
        database for the first CRS (3 ms in the calling thread), and the checks of a
        project import their modules. (The window calls it at start-up, so that
        opening a project does not freeze it.)"""
        from . import odm  # noqa: F401  (the fixed formats' key checks)

        parse_crs("EPSG:4326")
        "\ufeff".encode().decode("utf-8-sig")  # its codec

    @classmethod
    def load(cls, path: str | os.PathLike) -> Project:
        """Read and validate a project file; :class:`InputError` on any problem."""
        path = Path(path)
        raw = read_bytes(path, "project file")
        project = cls.from_json(decode_utf8(path, raw), path)
        project.source_sha256 = hashlib.sha256(raw).hexdigest()
        return project

    @classmethod
    def from_json(cls, text: str, path: str | os.PathLike | None = None) -> Project:
        data = strict_json.loads(text, path)
        project = cls(data, path)
        project.validate()
        return project

    def to_json(self) -> str:
        """The file's text: two-space JSON, short number lists and matrix rows on one
        line (:mod:`.json_layout`)."""
        return json_layout.dumps(self.data) + "\n"

    def save(self, path: str | os.PathLike | None = None) -> None:
        """Write the project atomically (to ``path``, or where it was read)."""
        target = Path(path) if path is not None else self.path
        if target is None:
            raise ValueError("no path to save the project to")
        if self.path is not None and target.resolve().parent != self.path.resolve().parent:
            self._rebase_paths(target)
        text = self.to_json()
        atomic_write_text(target, text, allow=self.path)
        self.path = target
        self.source_sha256 = hashlib.sha256(text.encode("utf-8")).hexdigest()

    def _rebase_paths(self, target: Path) -> None:
        """Keep relative input paths pointing at the same files after Save As."""
        for section in self._input_sections():
            for key in ("path", "events"):
                p = section.get(key)
                if isinstance(p, str) and p and not os.path.isabs(p):
                    absolute = (self.folder / p).resolve()
                    try:
                        section[key] = os.path.relpath(absolute, target.resolve().parent)
                    except ValueError:  # another drive
                        section[key] = str(absolute)

    def input_files(self) -> list[tuple[Path, str]]:
        """Every file the project reads, with a description: the project file, each
        block's AT, navigation and events file (what outputs may not replace)."""
        name = self.path.name if self.path is not None else "the project"
        out: list[tuple[Path, str]] = []
        if self.path is not None:
            out.append((self.path, "the project file"))
        for block in self.blocks:
            raw = block.raw
            out += [(path, f"{key} of {name}") for cam, path, key in block.at_paths
                    if cam is not None]
            for section, key in (("at", "path"), ("navigation", "path"),
                                 ("navigation", "events")):
                value = raw.get(section, {}).get(key) if isinstance(raw.get(section),
                                                                    dict) else None
                if isinstance(value, str) and value:
                    out.append((self.resolve(value),
                                f"{block.prefix}{section}.{key} of {name}"))
                    if section == "navigation" and key == "path" and \
                            block.navigation["format"] == "dji-images":
                        out += self._images_of(self.resolve(value), block.prefix, name)
                    if section == "at" and key == "path" and \
                            block.at["format"] in ("opensfm", "odm-shots"):
                        out += self._task_files_of(self.resolve(value), block.prefix, name)
        return out

    @staticmethod
    def _task_files_of(path: Path, prefix: str, name: str) -> list[tuple[Path, str]]:
        """The files an OpenSfM / OpenDroneMap AT reads beside it: ``reference_lla.json``
        and the task's ``odm_georeferencing/proj.txt``, ``coords.txt``."""
        from .opensfm import reference_candidates

        task = path.resolve().parent.parent
        found = reference_candidates(path) + [task / "odm_georeferencing" / f
                                              for f in ("proj.txt", "coords.txt")]
        return [(f, f"{f.name}, read with {prefix}at.path of {name}") for f in found
                if f.is_file()]

    @staticmethod
    def _images_of(path: Path, prefix: str, name: str) -> list[tuple[Path, str]]:
        """The images of a ``dji-images`` folder or glob (inputs an output may not replace)."""
        from .dji_images import image_files

        try:
            files = image_files(path)
        except InputError:
            return []  # (the reader says so)
        return [(f, f"an image of {prefix}navigation.path of {name}") for f in files]

    def _input_sections(self) -> list[dict]:
        files = [f for b in self.blocks if isinstance(b.raw.get("at"), dict)
                 for f in b.raw["at"].get("files") or []]
        return [s for b in self.blocks for s in (b.raw.get("at"), b.raw.get("navigation"))
                if isinstance(s, dict)] + [f for f in files if isinstance(f, dict)]

    def copy(self) -> Project:
        other = Project(copy.deepcopy(self.data), self.path)
        other.source_sha256 = self.source_sha256
        return other

    # ---- validation ----------------------------------------------------------
    def _fail(self, message: str) -> InputError:
        return InputError(self.path, message)

    def validate(self) -> None:
        """Check the dictionary; raise :class:`InputError` naming the key at fault.

        Every key and value against the schema (:mod:`.schema`), then the rules
        that join several keys.
        """
        d = self.data
        if not isinstance(d, dict):
            raise self._fail("a project file must hold a JSON object")
        version = d.get("dgcalib_project")
        if version is None:
            if "dgcalib_calibration" in d:
                raise self._fail("this is a dgcalib calibration file, not a project file")
            typo = next((k for k in d if schema.nearest(k, ["dgcalib_project"])), None)
            if typo is not None:
                raise self._fail(f"{typo}: unknown key; did you mean dgcalib_project?")
            raise self._fail("not a dgcalib project: key 'dgcalib_project' is missing")
        if not isinstance(version, int) or isinstance(version, bool) or version < 1:
            raise self._fail(f"dgcalib_project: expected the format version, an integer >= 1, "
                             f"got {got(version)}")
        if version > FORMAT_VERSION:
            raise self._fail(f"project format version {version} is newer than this "
                             f"software reads (up to {FORMAT_VERSION}); update dgcalib")
        schema.check(schema.project_schema(), d, self._fail)
        crs = self._crs(d["crs"], "crs")
        blocks_raw = d.get("blocks")
        if blocks_raw is not None:
            if not blocks_raw:
                raise self._fail("blocks: expected at least one block (or leave the key out "
                                 "and give at and navigation)")
            for key in ("at", "navigation", "terrain_height_m"):
                if key in d:
                    raise self._fail(f"{key}: not used when blocks is given; move it into "
                                     f"each block (blocks[].{key})")
            ids = [b["id"] for b in blocks_raw]
            for i, bid in enumerate(ids):
                if "/" in bid:
                    raise self._fail(f"blocks[{i}].id: {bid!r}: a block id cannot hold '/'")
            dup = sorted({b for b in ids if ids.count(b) > 1})
            if dup:
                raise self._fail("blocks: duplicate block id(s): " + ", ".join(dup))
        else:
            for key in ("at", "navigation"):
                if key not in d:
                    raise self._fail(f"{key}: missing section (or give blocks[])")
        blocks = self.blocks
        for block in blocks:
            self._validate_block(block, crs, d["crs"])
        first = blocks[0].at
        for block in blocks[1:]:
            at = block.at
            if at["frame"] != first["frame"] or at["ltp_origin"] != first["ltp_origin"]:
                raise self._fail(f"{block.prefix}at.frame: every block must use the same AT "
                                 f"frame and origin ({first['frame']} "
                                 f"{first['ltp_origin'] or ''})".rstrip() + ")")
        mounting = self.mounting()
        if not is_rotation(mounting, tol=1e-6):
            raise self._fail("mounting: not a rotation (rows must be orthonormal with "
                             f"determinant +1): {mounting.tolist()}"
                             + rounding_hint(mounting))
        self._validate_strips_and_images()
        validate_rig(self, self._fail)

    def _validate_strips_and_images(self) -> None:
        strips = self.strips
        raw = _section(self.data, "strips")
        mode = strips["mode"]
        if mode == "column" and strips["column"] is None:
            raise self._fail("strips.column: mode 'column' needs the column (header name "
                             "or 0-based index) of the strip in the navigation file")
        if mode != "column" and raw.get("column") is not None:
            raise self._fail(f"strips.column: only used with mode 'column' (mode is "
                             f"'{mode}')")
        if mode == "explicit":
            if not strips["list"]:
                raise self._fail("strips.list: mode 'explicit' needs a list of "
                                 "{\"id\": ..., \"images\": [...]} objects")
        elif raw.get("list"):
            raise self._fail(f"strips.list: only used with mode 'explicit' (mode is "
                             f"'{mode}')")
        seen: dict[str, int] = {}
        owner: dict[str, str] = {}
        for i, entry in enumerate(strips["list"]):
            sid = entry["id"]
            if sid in seen:
                raise self._fail(f"strips.list[{i}].id: strip {sid!r} is listed twice "
                                 f"(also strips.list[{seen[sid]}]); give each strip once")
            seen[sid] = i
            for j, image in enumerate(entry["images"]):
                if image in owner:
                    where = ("twice in this strip" if owner[image] == sid
                             else f"also in strip {owner[image]!r}")
                    raise self._fail(f"strips.list[{i}].images[{j}]: image {image!r} is "
                                     f"{where}; an image belongs to one strip")
                owner[image] = sid
        both = sorted(set(strips["disabled"]) & set(strips["include"]))
        if both:
            raise self._fail(f"strips.include: strip(s) {', '.join(both)} also in "
                             "strips.disabled; a strip is either left out or forced in")
        images = self.images
        both = sorted(set(images["exclude"]) & set(images["include"]))
        if both:
            raise self._fail(f"images.include: image(s) {', '.join(both[:10])} also in "
                             "images.exclude; an image is either forced out or forced in")

    def _validate_block(self, block: Block, crs, crs_text: str) -> None:
        """The rules of one block's AT and navigation sections that join several keys."""
        pre = block.prefix
        at = block.at
        nav = block.navigation
        nav_crs = self._crs(nav["crs"], f"{pre}navigation.crs")
        if not (nav_crs.is_geographic or nav_crs.is_projected):
            raise self._fail(f"{pre}navigation.crs: {nav['crs']} is neither geographic nor "
                             "projected")
        self._validate_trajectory(block, nav, nav_crs, pre)
        if at["frame"] == "grid" and not crs.is_projected:
            raise self._fail(f"crs: frame 'grid' needs a projected CRS; {crs_text} is "
                             f"{'geographic' if crs.is_geographic else 'not projected'}")
        self._validate_fixed_formats(block, pre)
        if at["frame"] == "ltp" and at["ltp_origin"] is None and at["format"] != "opensfm":
            raise self._fail(f"{pre}at.ltp_origin: frame 'ltp' needs an origin "
                             "[latitude_deg, longitude_deg, height_m]")

    def _validate_fixed_formats(self, block: Block, pre: str) -> None:
        """The keys of the formats whose layout and units are their own (JSON files)."""
        from .odm import check_fixed_format_keys

        check_fixed_format_keys(block.raw, block.at, block.navigation, pre, self._fail,
                                lambda text, key: self._crs(text, key))

    def _validate_trajectory(self, block: Block, nav: dict, nav_crs, pre: str = "") -> None:
        """The keys of trajectory navigation (``sbet``, ``trajectory-text``)."""
        fmt = nav["format"]
        raw = block.raw["navigation"]
        if fmt in TRAJECTORY_FORMATS:
            if nav["events"] is None:
                raise self._fail(f"{pre}navigation.events: format '{fmt}' needs the exposure "
                                 "events file (rows 'image_id time')")
        else:
            for key in ("events", "time_system"):
                if raw.get(key) is not None:
                    raise self._fail(f"{pre}navigation.{key}: only used with format 'sbet' "
                                     f"or 'trajectory-text', not '{fmt}'")
            if raw.get("time_offset_s", 0) != 0:
                raise self._fail(f"{pre}navigation.time_offset_s: only used with format "
                                 f"'sbet' or 'trajectory-text' (events), not '{fmt}'; per-"
                                 "image navigation is not interpolated in time")
        drone_keys(raw, fmt, nav, nav_crs, pre, self._fail)
        if fmt == "sbet":
            if not nav_crs.is_geographic:
                raise self._fail(f"{pre}navigation.crs: an SBET gives latitude and longitude; "
                                 f"use a geographic CRS such as {SBET_DEFAULT_CRS}, not "
                                 f"{nav['crs']}")
            if raw.get("angle_unit") is not None:  # (columns: the schema refuses them)
                raise self._fail(f"{pre}navigation.angle_unit: not used with format 'sbet' "
                                 "(its angles are radians)")

    def mounting(self) -> np.ndarray:
        """The nominal mounting: the project's; else the one the navigation's angles
        define when every block's navigation defines the same (DJI gimbal angles:
        :data:`GIMBAL_MOUNTING`; a Metashape reference: :data:`METASHAPE_MOUNTING`);
        else the aerial default ``diag(1, -1, -1)``."""
        d = self.data
        if "mounting" in d:
            return np.array(d["mounting"], dtype=float)
        implied = [implied_mounting(b.navigation) for b in self.blocks]
        first = implied[0] if implied else None
        if any(m != first for m in implied):
            raise self._fail("mounting: the blocks' navigations define different mountings "
                             "(DJI gimbal angles [[0, 0, -1], [1, 0, 0], [0, -1, 0]], a "
                             "Metashape reference [[0, 1, 0], [1, 0, 0], [0, 0, -1]], other "
                             "files none); give the mounting")
        return np.array(first if first is not None else DEFAULTS["mounting"], dtype=float)

    def _crs(self, text: Any, key: str):
        if not isinstance(text, str):
            raise self._fail(f"{key}: expected a CRS such as \"EPSG:32632\", got {text!r}")
        try:
            return parse_crs(text)
        except Exception:  # pyproj.exceptions.CRSError and friends
            raise self._fail(f"{key}: unknown CRS {schema.shown(text)}") from None

    # ---- reading settings with defaults ------------------------------------
    def _merged(self, name: str) -> dict:
        merged = dict(DEFAULTS[name])
        merged.update(_section(self.data, name))
        return merged

    @property
    def name(self) -> str:
        value = self.data.get("name")
        if isinstance(value, str) and value:
            return value
        return self.path.stem if self.path is not None else "untitled"

    @property
    def crs(self) -> str:
        return self.data["crs"]

    @property
    def blocks(self) -> list[Block]:
        """The blocks: ``blocks[]``, or the single block of the shorthand form."""
        raw = self.data.get("blocks")
        if isinstance(raw, list) and raw:
            return [Block(self, b, str(b.get("id")), f"blocks[{i}].")
                    for i, b in enumerate(raw) if isinstance(b, dict)]
        return [Block(self, self.data, SINGLE_BLOCK_ID, "")]

    @property
    def is_multi_block(self) -> bool:
        return isinstance(self.data.get("blocks"), list) and len(self.data["blocks"]) > 1

    @property
    def at(self) -> dict:
        """The AT section (of the first block), defaults applied."""
        return self.blocks[0].at

    @property
    def navigation(self) -> dict:
        """The navigation section (of the first block), defaults applied."""
        return self.blocks[0].navigation

    @property
    def strips(self) -> dict:
        return self._merged("strips")

    @property
    def images(self) -> dict:
        return self._merged("images")

    @property
    def folder(self) -> Path:
        return self.path.parent if self.path is not None else Path.cwd()

    def resolve(self, relative: str) -> Path:
        p = Path(relative)
        return p if p.is_absolute() else self.folder / p

    @property
    def at_path(self) -> Path:
        return self.blocks[0].at_path

    @property
    def navigation_path(self) -> Path:
        return self.blocks[0].navigation_path

    @property
    def events_path(self) -> Path | None:
        """The exposure events file of a trajectory project, None for per-image navigation."""
        return self.blocks[0].events_path

    def settings(self) -> CalibrationSettings:
        """The computation settings, defaults applied."""
        d = self.data
        at = self.at
        origin = at["ltp_origin"]
        if origin is not None:
            origin = (float(origin[0]), float(origin[1]),
                      float(origin[2]) if len(origin) > 2 else 0.0)
        lever = self._merged("lever_arm")
        strips = self.strips
        images = self.images
        system = self._merged("system")
        camera = self._merged("camera")
        return apply_rig(CalibrationSettings(
            frame=FrameSettings(at["frame"], self.crs, origin),
            mounting=self.mounting(),
            lever_gnss_m=tuple(float(v) for v in lever["gnss_antenna_m"]),
            lever_camera_m=tuple(float(v) for v in lever["camera_m"]),
            method=d.get("method", DEFAULTS["method"]),
            k=float(self._merged("outliers")["k"]),
            strips=StripSettings(
                mode=strips["mode"], max_gap_s=float(strips["max_gap_s"]),
                max_turn_deg=float(strips["max_turn_deg"]),
                strip_list=list(strips["list"]), disabled=[str(s) for s in strips["disabled"]],
                include=[str(s) for s in strips["include"]],
            ),
            exclude=[str(i) for i in images["exclude"]],
            include=[str(i) for i in images["include"]],
            system=SystemSettings(
                shift=system["shift"], lever_arm=system["lever_arm"], dc=system["dc"],
                boresight_drift=system["boresight_drift"],
                time_delay={False: "off", True: "one"}.get(system["time_delay"], "block"),
                focal_length_mm=(float(camera["focal_length_mm"])
                                 if camera["focal_length_mm"] is not None else None)),
            terrain_height_m={b.id: b.terrain_height_m for b in self.blocks
                              if b.terrain_height_m is not None},
            inputs=self.input_description(),
        ), d)

    def input_description(self) -> InputDescription:
        """What the project claims about each block's inputs (for the diagnostics)."""
        return InputDescription.of_blocks(self.blocks)

    # ---- edits (the GUI's checkboxes) ---------------------------------------
    def set_strip_enabled(self, strip_id: str, enabled: bool) -> bool:
        """Enable or disable a strip; True when the project changed."""
        strips = self.data.setdefault("strips", {})
        disabled = [str(s) for s in strips.get("disabled", [])]
        before = list(disabled)
        if enabled:
            disabled = [s for s in disabled if s != strip_id]
        elif strip_id not in disabled:
            disabled.append(strip_id)
        strips["disabled"] = disabled
        return disabled != before

    def set_camera_enabled(self, camera_id: str, enabled: bool) -> bool:
        """Switch a rig's camera on or off (``cameras[].enabled``); True when changed."""
        return set_camera_enabled(self.data, camera_id, enabled)

    def image_override(self, image_id: str) -> str | None:
        """``"include"``, ``"exclude"`` or None for an image."""
        images = self.images
        if image_id in map(str, images["exclude"]):
            return "exclude"
        if image_id in map(str, images["include"]):
            return "include"
        return None

    def set_image_override(self, image_id: str, override: str | None) -> bool:
        """Force an image in (``"include"``), out (``"exclude"``) or clear (None)."""
        if override not in (None, "include", "exclude"):
            raise ValueError(f"bad override {override!r}")
        images = self.data.setdefault("images", {})
        changed = False
        for key in ("include", "exclude"):
            ids = [str(i) for i in images.get(key, [])]
            want = override == key
            has = image_id in ids
            if want and not has:
                ids.append(image_id)
                changed = True
            elif has and not want:
                ids = [i for i in ids if i != image_id]
                changed = True
            images[key] = ids
        return changed


def _is_number(v: Any) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and np.isfinite(v)
