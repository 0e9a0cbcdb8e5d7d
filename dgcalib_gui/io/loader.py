"""From a project to matched observations: read both files, match ids, convert.

Ids are matched as exact strings. Ids found in only one file are counted and
listed (``LoadReport.at_only``, ``navigation_only``), never silently dropped.

Heights are converted to metres when read (:func:`height_unit_of`):
``at.height_unit`` / ``navigation.height_unit`` when the project states one,
else the unit of the CRS's vertical axis (3D or compound CRS), else, for a
projected CRS, its horizontal unit; metres for a geographic CRS without a height
axis, the tangent plane (``at.frame: "ltp"``) and an SBET. Easting and northing
stay in the CRS unit (pyproj converts them). :meth:`LoadReport.lines` names
every unit that is not the metre.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..core import parallel
from ..core.frames import (
    Ellipsoid,
    GridFrame,
    crs_height_unit,
    navigation_to_geodetic,
    parse_crs,
)
from ..core.geometry import Observations
from ..errors import InputError
from . import formats, rig_assign
from .at_readers import ATRecords, read_at
from .checks import input_warnings
from .formats import TRAJECTORY_FORMATS, HeightUnit
from .input_files import MAX_TEXT_BYTES, regular_file
from .navigation_readers import NavigationRecords, read_navigation
from .project import Block, Project
from .project_rig import camera_ids
from .text_columns import id_keys
from .trajectory import TrajectoryFacts, load_trajectory_navigation

#: Navigation formats whose path is a folder or glob of images (io/dji_images.py).
IMAGE_FORMATS = ("dji-images",)


@dataclass
class LoadReport:
    """What was read and matched."""

    at_path: Path
    navigation_path: Path
    n_at: int
    n_navigation: int
    n_matched: int
    at_only: list[str]
    navigation_only: list[str]
    navigation_geographic: bool
    time_range_s: tuple[float, float] | None
    warnings: list[str] = field(default_factory=list)
    trajectory: TrajectoryFacts | None = None
    blocks: list[tuple[str, LoadReport]] = field(default_factory=list)
    #: (what, unit, why) of every file whose heights are not in metres.
    height_units: list[tuple[str, HeightUnit, str]] = field(default_factory=list)
    #: What the navigation reader found and assumed (DJI images: sources, zone, RTK).
    notes: list[str] = field(default_factory=list)
    #: A rig's cameras and their matched images, project order (empty: one camera).
    cameras: list[tuple[str, int]] = field(default_factory=list)
    #: A rig's ``at.files``: (camera, file, records) of each (empty: one AT file).
    at_files: list[tuple[str, Path, int]] = field(default_factory=list)

    def lines(self) -> list[str]:
        """Human-readable summary lines (the CLI's ``info`` and the GUI's log)."""
        if self.blocks:
            out = [f"{len(self.blocks)} blocks: {self.n_matched} images matched in all"]
            out += self._camera_lines()
            for bid, rep in self.blocks:
                out += [f"block {bid}:"] + [f"  {line}" for line in rep.lines()]
            return out
        kind = "geographic" if self.navigation_geographic else "projected"
        traj = self.trajectory
        if traj is None:
            navigation = (f"navigation: {self.navigation_path} ({self.n_navigation} records, "
                          f"{kind})")
        else:  # the per-image navigation is the trajectory interpolated at the events
            navigation = (f"navigation: {traj.format} trajectory {traj.path} interpolated at "
                          f"the events of {traj.events_path} ({self.n_navigation} images, "
                          f"{kind})")
        at = f"AT: {self.at_path} ({self.n_at} images)" if not self.at_files else (
            f"AT: {len(self.at_files)} files ({self.n_at} images): " + ", ".join(
                f"camera {cam} {path} ({n})" for cam, path, n in self.at_files))
        out = [
            at,
            navigation,
            f"matched: {self.n_matched} images; AT only: {len(self.at_only)}; "
            f"navigation only: {len(self.navigation_only)}",
        ]
        if self.time_range_s is not None:
            t0, t1 = self.time_range_s
            out.append(f"time: {t0:.3f} .. {t1:.3f} s ({t1 - t0:.1f} s)")
        if self.trajectory is not None:
            out.extend(self.trajectory.lines())
        for what, unit, why in self.height_units:
            out.append(f"{what} heights: {unit.name} ({unit.metres:.12g} m; {why}), "
                       "converted to metres")
        out += [f"navigation: {note}" for note in self.notes]
        return out + self._camera_lines()

    def _camera_lines(self) -> list[str]:
        """``cameras: 5 (N 120 images, F 118 images, ...)`` of a rig."""
        if not self.cameras:
            return []
        return [f"cameras: {len(self.cameras)} (" + ", ".join(
            f"{cid} {n} images" for cid, n in self.cameras) + ")"]


@dataclass
class ProjectData:
    """Matched observations with the records they came from."""

    obs: Observations
    report: LoadReport
    at: ATRecords
    navigation: NavigationRecords


def height_unit_of(section: dict, key: str, crs_text: str | None) -> tuple[HeightUnit, str]:
    """The unit of a file's heights and where it comes from (see the module notes).

    Parameters
    ----------
    section : dict
        The ``at`` or ``navigation`` section (its ``height_unit``: a key of
        :data:`~dgcalib_gui.io.formats.HEIGHT_UNITS`, or None to follow the CRS).
    key : str
        The section's key path (``"at"``, ``"blocks[1].navigation"``).
    crs_text : str or None
        The CRS of the positions; None: the tangent plane (metres).
    """
    stated = section.get("height_unit")
    if stated is not None:
        try:
            return formats.height_unit(stated), f"{key}.height_unit"
        except ValueError as exc:
            raise InputError(None, f"{key}.height_unit: {exc}") from None
    if crs_text is None:
        return formats.METRE, "the tangent plane is in metres"
    name, metres, why = crs_height_unit(crs_text)
    for unit in formats.HEIGHT_UNITS.values():
        if abs(unit.metres - metres) <= 1e-12:
            return unit, why
    return HeightUnit(name, name, metres), why


def _at_height_unit(project: Project, block: Block) -> tuple[HeightUnit, str]:
    at = block.at
    return height_unit_of(at, f"{block.prefix}at", None if at["frame"] == "ltp" else project.crs)


def _navigation_height_unit(block: Block) -> tuple[HeightUnit, str]:
    nav = block.navigation
    key = f"{block.prefix}navigation"
    if nav["format"] == "sbet":
        unit, why = height_unit_of(nav, key, None)
        return unit, "an SBET's heights are metres" if unit.metres == 1.0 else why
    return height_unit_of(nav, key, nav["crs"])


def _regular(path: Path, key: str, project: Project, binary: bool = False) -> None:
    """An input named by ``key`` must be a regular file of a size the readers hold
    (io/input_files.py); a binary trajectory is memory-mapped, so any size."""
    regular_file(path, "file", None if binary else MAX_TEXT_BYTES, f"{key} in {project.path}")


def read_project_at(project: Project, block: Block | None = None) -> ATRecords:
    """The AT file of a block (default: the first), heights in metres; a rig's
    ``at.files`` read as one; each image's camera set (io/rig_assign.py)."""
    block = project.blocks[0] if block is None else block
    files = block.at_paths
    if files[0][0] is None:
        records = _read_at_file(project, block, block.at_path, f"{block.prefix}at.path")
    else:
        records = rig_assign.join_files(block, [
            (cam, key.rsplit(".", 1)[0], _read_at_file(project, block, path, key))
            for cam, path, key in files])
    return rig_assign.assign(project, block, records)


def _read_at_file(project: Project, block: Block, path: Path, path_key: str) -> ATRecords:
    """One AT file of a block (``path_key``: its key, ``at.path``, ``at.files[1].path``)."""
    at = block.at
    _regular(path, path_key, project)
    if formats.get(at["format"]).fixed:  # JSON files of drone tools (docs/drone-projects.md)
        records = formats.reader(at["format"])(
            path, frame=at["frame"], crs=project.crs,
            reference_lla=at["reference_lla"], key=f"{block.prefix}at")
        if at["frame"] == "grid":
            _check_grid(records, project.crs)
        return records
    unit, why = _at_height_unit(project, block)
    records = read_at(path, format=at["format"], angle_unit=at["angle_unit"],
                      columns=at["columns"], height_unit=unit, height_why=why,
                      key=f"{block.prefix}at")
    if at["frame"] == "grid":
        _check_grid(records, project.crs)
    return records


def _check_grid(at: ATRecords, crs_text: str) -> None:
    """Refuse AT positions the grid does not take to a latitude and longitude.

    Only the extreme positions (of E, N, E + N, E - N: at most 8) are transformed:
    a position no projection inverts lies far out, where these are (cheap on every
    run; the geometry transforms them all later).
    """
    en = at.xyz_m[:, :2]
    if not len(en):
        return
    sums = (en[:, 0] + en[:, 1], en[:, 0] - en[:, 1])
    rows = np.unique([f(c) for c in (en[:, 0], en[:, 1], *sums) for f in (np.argmin, np.argmax)])
    try:
        grid = GridFrame(crs_text)
    except ValueError:
        return  # (not projected: the project validation says so)
    lat, lon = grid.to_geodetic(en[rows])
    bad = ~(np.isfinite(lat) & np.isfinite(lon))
    if bad.any():
        r = int(rows[np.flatnonzero(bad)[0]])
        raise InputError(at.path, f"X, Y {en[r, 0]:.6g}, {en[r, 1]:.6g} is no position of "
                         f"{crs_text} (the projection gives no latitude and longitude); check "
                         "the CRS and the column order", line=int(at.line[r]))


def read_project_files(project: Project,
                       block: Block | None = None) -> tuple[ATRecords, NavigationRecords]:
    """Read the AT and navigation files of a block (default: the project's first).

    Raises :class:`InputError` on bad input.
    """
    block = project.blocks[0] if block is None else block
    for key, path in ([(k, p) for _, p, k in block.at_paths]
                      + [(f"{block.prefix}navigation.path", block.navigation_path)]):
        if key.endswith("navigation.path") and block.navigation["format"] in IMAGE_FORMATS:
            continue  # a folder or a glob of images, each read on its own
        _regular(path, key, project, binary=block.navigation["format"] == "sbet"
                 and key.endswith("navigation.path"))
    # The two files side by side (numpy releases the GIL); an error of the AT file is
    # raised before one of the navigation file, as when read one after the other.
    at_records, nav_records = parallel.run(
        lambda: read_project_at(project, block),
        lambda: read_project_navigation(project, block),
    )
    return at_records, nav_records


def read_project_navigation(project: Project, block: Block | None = None,
                            time_delay_s: float = 0.0) -> NavigationRecords:
    """The per-image navigation of a block: read, or interpolated at the events.

    ``time_delay_s``: an estimated time delay ``dt`` to apply (``--apply-time-delay``),
    added to ``navigation.time_offset_s`` (a positive ``dt``: the exposure happened
    ``dt`` after the logged time); only for trajectory formats (the caller moves
    per-image navigation, :mod:`.apply_time_delay`).
    """
    block = project.blocks[0] if block is None else block
    nav = block.navigation
    strips = project.strips
    strip_column = strips["column"] if strips["mode"] == "column" else None
    key = f"{block.prefix}navigation"
    if nav["format"] in IMAGE_FORMATS:
        from .dji_images import read_dji_images

        return read_dji_images(block.navigation_path, attitude=nav["attitude"],
                               height_system=nav["height_system"], time_zone=nav["time_zone"],
                               image_names=nav["image_names"], key=key)
    _regular(block.navigation_path, f"{block.prefix}navigation.path", project,
             binary=nav["format"] == "sbet")
    nav_crs = parse_crs(nav["crs"])
    unit, why = _navigation_height_unit(block)
    if nav["format"] == "metashape-reference":
        from .metashape_reference import read_metashape_reference

        given = isinstance(block.raw.get("navigation"), dict) and \
            block.raw["navigation"].get("crs") is not None
        return read_metashape_reference(
            block.navigation_path, geographic=nav_crs.is_geographic, crs=nav["crs"],
            crs_from=f"{key}.crs" if given else f"the project's crs; {key}.crs not given",
            angle_unit=nav["angle_unit"], height_unit=unit, key=key)
    if nav["format"] in TRAJECTORY_FORMATS:
        events = block.events_path
        _regular(events, f"{block.prefix}navigation.events", project)
        return load_trajectory_navigation(
            block.navigation_path, events, format=nav["format"],
            angle_unit=nav["angle_unit"], columns=nav["columns"],
            geographic=nav_crs.is_geographic,
            time_offset_s=float(nav["time_offset_s"]) + float(time_delay_s),
            time_system=nav["time_system"], strip_column=strip_column,
            ellipsoid=Ellipsoid.of_crs(nav_crs), height_unit=unit, height_why=why, key=key,
            crs=nav["crs"],
        )
    if formats.get(nav["format"]).fixed:
        return formats.reader(nav["format"])(block.navigation_path, key=key,
                                             strip_column=strip_column, crs=nav["crs"])
    return read_navigation(
        block.navigation_path, format=nav["format"], angle_unit=nav["angle_unit"],
        columns=nav["columns"], geographic=nav_crs.is_geographic, strip_column=strip_column,
        height_unit=unit, height_why=why, key=key, crs=nav["crs"],
    )


def match(at: ATRecords, nav: NavigationRecords) -> tuple[np.ndarray, np.ndarray, list, list]:
    """Indices into ``at`` and ``nav`` of the common ids (in AT file order), and the rest."""
    ka, kn = id_keys(at.image_id), id_keys(nav.image_id)
    if ka is None or kn is None:  # (the keys, when both have them, are faster to sort)
        ka, kn = at.image_id, nav.image_id
    _, ia, inav = np.intersect1d(ka, kn, assume_unique=True, return_indices=True)
    order = np.argsort(ia, kind="stable")
    ia, inav = ia[order], inav[order]
    at_only_mask = np.ones(at.image_id.shape[0], bool)
    at_only_mask[ia] = False
    nav_only_mask = np.ones(nav.image_id.shape[0], bool)
    nav_only_mask[inav] = False
    return ia, inav, at.image_id[at_only_mask].tolist(), nav.image_id[nav_only_mask].tolist()


def _load_block(project: Project, block: Block):
    at, nav = read_project_files(project, block)

    def matched():
        ia, inav, at_only, nav_only = match(at, nav)
        llh = None
        if ia.size:
            llh = navigation_to_geodetic(nav.position[inav], block.navigation["crs"],
                                         project.crs)
            _check_projected(nav, inav, llh, block.navigation["crs"])
        return ia, inav, at_only, nav_only, llh

    # The plausibility checks (io/checks.py) beside the match and the conversion; errors
    # come in the order of the steps one after the other (checks, no match, conversion).
    checked, (ia, inav, at_only, nav_only, llh) = parallel.run(
        lambda: input_warnings(block, at, nav), matched)
    warnings = list(at.warnings) + list(nav.warnings) + checked
    if ia.size == 0:
        raise InputError(project.path, f"no image id is in both {at.path} and {nav.path} "
                         f"(e.g. AT {at.image_id[:1].tolist()}, navigation "
                         f"{nav.image_id[:1].tolist()})")
    if at_only:
        warnings.append(f"{len(at_only)} AT image(s) have no navigation record: "
                        + ", ".join(at_only[:10]) + (" ..." if len(at_only) > 10 else ""))
    if nav_only:
        warnings.append(f"{len(nav_only)} navigation record(s) have no AT image: "
                        + ", ".join(nav_only[:10]) + (" ..." if len(nav_only) > 10 else ""))
    time_s = (nav.time_s[inav] if nav.time_s is not None
              else np.full(ia.size, np.nan))
    obs = Observations(
        image_id=at.image_id[ia],
        time_s=np.asarray(time_s, dtype=float),
        at_xyz_m=at.xyz_m[ia],
        at_opk_rad=at.opk_rad[ia],
        nav_llh=llh,
        nav_rph_rad=nav.rph_rad[inav],
        strip_column=None if nav.strip is None else nav.strip[inav],
        renavigate=_renavigate(nav, inav, block.navigation["crs"], project.crs),
        nav_sigma_enu_m=(None if getattr(nav, "sigma_enu_m", None) is None
                         else nav.sigma_enu_m[inav]),
        reorient=_reorient(nav, inav),
    )
    if at.camera is not None:  # a rig (io/rig_assign.py)
        obs.camera = at.camera[ia]
    finite_t = obs.time_s[np.isfinite(obs.time_s)]
    heights = []
    for what, (unit, why) in (("AT", _at_height_unit(project, block)),
                              ("navigation", _navigation_height_unit(block))):
        if unit.metres != 1.0:
            heights.append((what, unit, why))
    report = LoadReport(
        at_path=Path(at.path), navigation_path=Path(nav.path), n_at=int(at.image_id.shape[0]),
        n_navigation=int(nav.image_id.shape[0]), n_matched=int(ia.size), at_only=at_only,
        navigation_only=nav_only, navigation_geographic=nav.geographic,
        time_range_s=(float(finite_t.min()), float(finite_t.max())) if finite_t.size else None,
        warnings=warnings, trajectory=getattr(nav, "facts", None), height_units=heights,
        notes=list(getattr(nav, "notes", [])),
        cameras=rig_assign.camera_counts(obs.camera, camera_ids(project.data)),
        at_files=[(cam, Path(p.path), len(p.image_id)) for (cam, _, _), p in
                  zip(block.at_paths, at.parts or [])],
    )
    return obs, report, at, nav


def _check_projected(nav: NavigationRecords, inav: np.ndarray, llh: np.ndarray,
                     crs_text: str) -> None:
    """Refuse navigation positions that the CRS does not take to a latitude and longitude."""
    finite = np.isfinite(llh)
    if finite.all():
        return
    j = int(np.flatnonzero(~finite.all(axis=1))[0])
    a, b = nav.position[inav[j], :2]
    names = ("latitude, longitude" if nav.geographic else "easting, northing")
    raise InputError(nav.path, f"{names} {a:.6g}, {b:.6g} is no position of {crs_text} "
                     "(the transformation gives no latitude and longitude); check the CRS and "
                     "the column order", line=int(nav.line[inav[j]]))


class _Renavigate:
    """``Observations.renavigate`` of a trajectory's records: the positions at moved
    times, on the project's datum as ``nav_llh`` (a plain object: loaded data pickles)."""

    def __init__(self, moved, inav: np.ndarray, nav_crs: str, project_crs: str) -> None:
        self.moved, self.inav, self.nav_crs, self.project_crs = moved, inav, nav_crs, \
            project_crs

    def __call__(self, shift_s: float, rows: np.ndarray) -> np.ndarray:
        return navigation_to_geodetic(self.moved(shift_s, self.inav[rows]), self.nav_crs,
                                      self.project_crs)


class _Reorient:
    """``Observations.reorient`` of a trajectory's records (attitude at moved times)."""

    def __init__(self, moved, inav: np.ndarray) -> None:
        self.moved, self.inav = moved, inav

    def __call__(self, shift_s: float, rows: np.ndarray) -> np.ndarray:
        return self.moved(shift_s, self.inav[rows])


def _renavigate(nav: NavigationRecords, inav: np.ndarray, nav_crs: str, project_crs: str):
    """``Observations.renavigate`` of a trajectory's records (None for per-image files)."""
    moved = getattr(nav, "renavigate", None)
    return None if moved is None else _Renavigate(moved, inav, nav_crs, project_crs)


def _reorient(nav: NavigationRecords, inav: np.ndarray):
    """``Observations.reorient`` of a trajectory's records (None for per-image files)."""
    moved = getattr(nav, "reorient", None)
    return None if moved is None else _Reorient(moved, inav)


def load_project_data(project: Project) -> ProjectData:
    """Read, match and convert a project's inputs into :class:`Observations`.

    In a project of several blocks every block is read and matched on its own;
    image ids found in more than one block are prefixed with their block id
    (``"1:10000/01001"``) so that every image has one id in the project.
    """
    blocks = project.blocks
    loaded = [_load_block(project, b) for b in blocks]
    if len(loaded) == 1:
        obs, report, at, nav = loaded[0]
        obs.block = np.full(len(obs), blocks[0].id)
        return ProjectData(obs, report, at, nav)
    ids = [b.id for b in blocks]
    all_ids = np.concatenate([o.image_id for o, *_ in loaded])
    uniq, counts = np.unique(all_ids, return_counts=True)
    shared = uniq[counts > 1]
    warnings: list[str] = []
    if shared.size:
        for (obs, *_), bid in zip(loaded, ids):
            clash = np.isin(obs.image_id, shared)
            obs.image_id = np.where(clash, np.char.add(f"{bid}/", obs.image_id), obs.image_id)
        warnings.append(f"{shared.size} image id(s) occur in more than one block and are "
                        f"named BLOCK/ID (e.g. {ids[0]}/{shared[0]})")
    obs = Observations.concatenate([o for o, *_ in loaded], ids)
    reports = [r for _, r, _, _ in loaded]
    times = [r.time_range_s for r in reports if r.time_range_s is not None]
    report = LoadReport(
        at_path=reports[0].at_path, navigation_path=reports[0].navigation_path,
        n_at=sum(r.n_at for r in reports), n_navigation=sum(r.n_navigation for r in reports),
        n_matched=sum(r.n_matched for r in reports),
        at_only=[a for r in reports for a in r.at_only],
        navigation_only=[a for r in reports for a in r.navigation_only],
        navigation_geographic=reports[0].navigation_geographic,
        time_range_s=(min(t[0] for t in times), max(t[1] for t in times)) if times else None,
        warnings=warnings + [w for r in reports for w in r.warnings],
        trajectory=reports[0].trajectory,
        blocks=list(zip(ids, reports)),
        cameras=rig_assign.camera_counts(obs.camera, camera_ids(project.data)),
    )
    return ProjectData(obs, report, loaded[0][2], loaded[0][3])
