"""The table of input formats: every reader, check, help text and document reads it.

One :class:`Format` per format: its name, kind (:data:`AT`, :data:`NAVIGATION`,
:data:`TRAJECTORY`, :data:`EVENTS`), its column roles in default order (per
variant: ``projected`` or ``geographic`` positions for navigation), the roles a
``columns`` mapping may add or leave out, units, the reader, a one-line
description and a short example. Each role (:data:`ROLES`) lists the header
names it accepts (compared case-insensitively, blanks, ``_``, ``-``, ``.`` and
a trailing unit such as ``_deg`` or ``(m)`` ignored) and the largest magnitude
a value may have. A format added here gets the header check, the limits, the
project's ``columns`` roles, the CLI help, ``docs/formats.md`` (``python -m
dgcalib_gui.io.formats > docs/formats.md``) and the New Project dialog.

Plain Python, no numpy or pyproj: the CLI imports this for its help.

Header rule (applied by :func:`dgcalib_gui.io.text_columns.check_header`): a
header name at a role's column that the table knows as the name of *another*
role (``Yaw`` at omega, ``longitude`` at x, ``lon`` where the layout reads
latitude) is refused; names the table does not know are fine. In an explicit
``columns`` mapping one-letter names are not refused (``h`` may be a height or
a heading): the user named that column.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from functools import lru_cache
from typing import NamedTuple

AT = "at"
NAVIGATION = "navigation"
TRAJECTORY = "trajectory"
EVENTS = "events"
KINDS = (AT, NAVIGATION, TRAJECTORY, EVENTS)
PROJECTED = "projected"
GEOGRAPHIC = "geographic"

#: The time scales of a trajectory and its events (``navigation.time_system``), with
#: the largest time each allows (s): GPS seconds of the week, of the day, UTC of the day.
TIME_SYSTEMS: dict[str, float] = {"gps-sow": 604800.0, "gps-sod": 86400.0, "utc-sod": 86400.0}


class HeightUnit(NamedTuple):
    """A unit of heights: its project key, its name and metres per unit."""

    key: str
    name: str
    metres: float


#: The values of ``at.height_unit`` and ``navigation.height_unit`` (absent or null:
#: the vertical unit of the CRS, see :func:`dgcalib_gui.core.frames.crs_height_unit`).
HEIGHT_UNITS: dict[str, HeightUnit] = {
    "m": HeightUnit("m", "metre", 1.0),
    "ft": HeightUnit("ft", "foot", 0.3048),
    "us-ft": HeightUnit("us-ft", "US survey foot", 1200.0 / 3937.0),
}
METRE = HEIGHT_UNITS["m"]


def height_unit(value: str | HeightUnit | None) -> HeightUnit:
    """A :class:`HeightUnit` from a key of :data:`HEIGHT_UNITS` (None: metres)."""
    if value is None:
        return METRE
    if isinstance(value, HeightUnit):
        return value
    try:
        return HEIGHT_UNITS[value]
    except (KeyError, TypeError):
        raise ValueError(f"unknown height unit {value!r}; known units: "
                         f"{', '.join(HEIGHT_UNITS)}") from None


@dataclass(frozen=True)
class Role:
    """A column role: accepted header names, unit, group, largest plausible magnitude."""

    name: str
    headers: tuple[str, ...]
    unit: str
    what: str
    group: str
    limit: float | None = None


_X = ("x", "easting", "x/easting", "e", "east", "xc", "x0", "easting/x")
_Y = ("y", "northing", "y/northing", "n", "north", "yc", "y0", "northing/y")
_Z = ("z", "height", "altitude", "z/altitude", "h", "alt", "elevation", "elev", "hgt",
      "ellipsoidal height", "ellipsoid height", "h_ell", "hell", "ellh", "z/height", "zc", "z0",
      "absolutealtitude", "absolute altitude", "height/z")
_LAT = ("latitude", "lat", "gpslatitude", "gps latitude", "y/latitude", "latitude/y", "phi",
        "x", "y")
_LON = ("longitude", "lon", "long", "lng", "gpslongitude", "gpslongtitude", "gps longitude",
        "x/longitude", "longitude/x", "lambda", "x", "y")
_COORD = 1e9
_HEIGHT = 1e6
_ANGLE = 1e6

ROLES: dict[str, Role] = {r.name: r for r in (
    Role("image_id", ("image_id", "id", "image", "image name", "imagename", "name", "label",
                      "photoid", "photo", "photo id", "photo name", "filename", "file", "file name",
                      "img", "image id", "frame", "frame id", "camera id", "event", "event id"),
         "", "image id (text, compared exactly)", "id"),
    Role("time", ("time", "t", "gps time", "gpstime", "gps_sow", "sow", "tow", "seconds",
                  "timestamp", "utc", "utc time", "gps seconds", "event time", "time tag"),
         "s", "time", "time", 1e10),
    Role("x", _X, "CRS unit (grid) or m (ltp)", "projection centre X / easting", PROJECTED,
         _COORD),
    Role("y", _Y, "CRS unit (grid) or m (ltp)", "projection centre Y / northing", PROJECTED,
         _COORD),
    Role("z", _Z, "height unit", "projection centre height", "height", _HEIGHT),
    Role("omega", ("omega", "o", "\u03c9"), "at.angle_unit", "omega", "opk", _ANGLE),
    Role("phi", ("phi", "p", "\u03c6"), "at.angle_unit", "phi", "opk", _ANGLE),
    Role("kappa", ("kappa", "k", "\u03ba"), "at.angle_unit", "kappa", "opk", _ANGLE),
    Role("easting", _X, "CRS unit", "easting", PROJECTED, _COORD),
    Role("northing", _Y, "CRS unit", "northing", PROJECTED, _COORD),
    Role("latitude", _LAT, "deg", "latitude", GEOGRAPHIC, 90.0),
    Role("longitude", _LON, "deg", "longitude", GEOGRAPHIC, 360.0),
    Role("height", _Z, "height unit", "ellipsoidal height", "height", _HEIGHT),
    Role("roll", ("roll", "r", "gimbalrolldegree", "flightrolldegree", "gimbal roll",
                  "flight roll", "bank"), "navigation.angle_unit", "roll", "attitude", _ANGLE),
    Role("pitch", ("pitch", "p", "gimbalpitchdegree", "flightpitchdegree", "gimbal pitch",
                   "flight pitch"), "navigation.angle_unit", "pitch", "attitude", _ANGLE),
    Role("heading", ("heading", "yaw", "h", "azimuth", "hdg", "true heading", "gimbalyawdegree",
                     "flightyawdegree", "gimbal yaw", "flight yaw"),
         "navigation.angle_unit", "true heading (0..360 or -180..180)", "attitude", _ANGLE),
    Role("strip", ("strip", "strip id", "line", "flight line", "flightline", "run"), "",
         "strip (text)", "strip"),
    # (not "camera": exports name the camera model so, e.g. OpenDroneMap's odm_lla_rpy.csv)
    Role("camera", ("head", "camera head", "sensor head"), "",
         "camera (head) id of a rig, text compared with cameras[].id as written", "camera"),
)}

#: Header names that are no role of any format but say what a column is not.
OTHER_NAMES: dict[str, str] = {
    "relativealtitude": "height above the take-off point, not an ellipsoidal height",
    "relative altitude": "height above the take-off point, not an ellipsoidal height",
    "agl": "height above ground, not an ellipsoidal height",
    "height agl": "height above ground, not an ellipsoidal height",
}

@dataclass(frozen=True)
class Lookalike:
    """An export that is no format of ours but is recognised by its header names.

    ``signature``: normalised names that appear in this order in the header.
    """

    name: str
    kinds: tuple[str, ...]
    signature: tuple[tuple[str, ...], ...]
    looks: str
    advice: str


LOOKALIKES: tuple[Lookalike, ...] = (
    Lookalike("Metashape reference export", (AT,),
              (("label",), ("x/easting", "x/longitude"), ("yaw",), ("pitch",), ("roll",)),
              "this is a Metashape reference export (yaw/pitch/roll of the camera), not "
              "omega/phi/kappa",
              "it is a navigation: read it as navigation.format 'metashape-reference'; for the "
              "AT export the cameras with Metashape's File > Export > Export Cameras as "
              "'Omega Phi Kappa' and read that file as at.format 'metashape-opk'"),
    Lookalike("Metashape reference export", (NAVIGATION,),
              (("label",), ("x/easting", "x/longitude"), ("yaw",), ("pitch",), ("roll",)),
              "this is a Metashape reference export (label, X, Y, Z, yaw, pitch, roll)",
              "read it as navigation.format 'metashape-reference'"),
    Lookalike("Pix4D WGS84 export", (AT,),
              (("imagename",), ("longitude",), ("latitude",), ("altitude",), ("omega",)),
              "this is Pix4D's _wgs84 external camera parameters export (longitude, latitude "
              "in degrees), not projected X, Y; it is not read: Pix4D documents no frame for "
              "its omega, phi, kappa (the grid of the output CRS and east-north-up at each "
              "camera differ by the meridian convergence, as large as a boresight)",
              "read Pix4D's projected calibrated_external_camera_parameters.txt (the file "
              "without _wgs84) as at.format 'pix4d'"),
)


@dataclass(frozen=True)
class Format:
    """One input format (see the module docstring)."""

    name: str
    kind: str
    description: str
    reader: str
    layouts: dict[str, tuple[str, ...]]
    units: str
    example: str
    optional: tuple[str, ...] = ()
    aliases: dict[str, dict[str, str]] = field(default_factory=dict)
    header_in_comment: bool = False
    binary: tuple[tuple[str, str], ...] = ()
    #: metadata tags read from each image (formats that read images, not a table)
    tags: tuple[tuple[str, str], ...] = ()
    #: a JSON file's fields (name, meaning): its layout and units are fixed, no
    #: ``columns``, ``angle_unit`` or ``height_unit``
    json_fields: tuple[tuple[str, str], ...] = ()

    @property
    def fixed(self) -> bool:
        """The layout and units are the format's (binary or JSON): no columns or units."""
        return bool(self.binary or self.json_fields)

    @property
    def variants(self) -> tuple[str, ...]:
        return tuple(self.layouts)

    def layout(self, variant: str | None = None) -> tuple[str, ...]:
        """The roles in default column order (``variant``: projected/geographic)."""
        if not self.layouts:
            return ()
        if variant in self.layouts:
            return self.layouts[variant]
        return next(iter(self.layouts.values()))

    def variant_of(self, geographic: bool) -> str:
        """``'geographic'``/``'projected'`` when the format has both, else ``''``."""
        wanted = GEOGRAPHIC if geographic else PROJECTED
        return wanted if wanted in self.layouts else next(iter(self.layouts), "")

    def required(self, variant: str | None = None) -> tuple[str, ...]:
        return tuple(r for r in self.layout(variant) if r not in self.optional)

    def alias_map(self, variant: str | None = None) -> dict[str, str]:
        if variant in self.aliases:
            return dict(self.aliases[variant])
        return dict(next(iter(self.aliases.values()), {}))


def _nav_aliases() -> dict[str, dict[str, str]]:
    return {PROJECTED: {"x": "easting", "y": "northing", "z": "height"},
            GEOGRAPHIC: {"x": "latitude", "y": "longitude", "z": "height"}}


_AT_ROLES = ("image_id", "x", "y", "z", "omega", "phi", "kappa")
#: The AT's optional column: the camera of each image of a rig (``at.columns.camera``;
#: docs/camera-rigs.md), given alone or with every other role.
_AT_OPTIONAL = ("camera",)
_AT_UNITS = ("X, Y in the CRS unit (frame grid) or metres (frame ltp); Z in the height unit "
             "(see Heights); omega, phi, kappa in at.angle_unit")
_NAV_UNITS = ("easting, northing in the CRS unit, or latitude, longitude in degrees; height in "
              "the height unit (see Heights); roll, pitch, heading in navigation.angle_unit; "
              "time in seconds")
_ATT = ("roll", "pitch", "heading")

FORMATS: dict[str, Format] = {f.name: f for f in (
    Format("opk", AT, "AT exterior orientations 'image_id X Y Z omega phi kappa', any separator, "
           "optional header, extra columns ignored", "dgcalib_gui.io.at_readers:read_at",
           {"": _AT_ROLES}, _AT_UNITS,
           "image_id X Y Z omega phi kappa\n01001 608218.188 6567101.731 870.812 0.7519 -0.3700 "
           "-2.7945\n01002 608678.975 6567101.280 869.184 0.4827 -0.2633 -2.8716",
           optional=_AT_OPTIONAL),
    Format("metashape-opk", AT, "Agisoft Metashape camera export 'Omega Phi Kappa' (File > "
           "Export Cameras): '# PhotoID, X, Y, Z, Omega, Phi, Kappa, r11 ... r33', tab "
           "separated", "dgcalib_gui.io.at_readers:read_at", {"": _AT_ROLES}, _AT_UNITS,
           "# Cameras (2)\n# PhotoID, X, Y, Z, Omega, Phi, Kappa, r11, r12, r13, r21, r22, r23, "
           "r31, r32, r33\nIMG_0001\t9.0\t51.0\t100\t0\t0\t0\t1\t0\t0\t0\t1\t0\t0\t0\t1",
           optional=_AT_OPTIONAL, header_in_comment=True),
    Format("pix4d", AT, "Pix4D calibrated_external_camera_parameters.txt: 'imageName X Y Z "
           "Omega Phi Kappa' (projected, degrees; not the _wgs84 file)",
           "dgcalib_gui.io.at_readers:read_at", {"": _AT_ROLES}, _AT_UNITS,
           "imageName X Y Z Omega Phi Kappa\nDSC_0157.JPG 332081.126000 3488911.819856 "
           "4093.688402 -2.946680 3.053212 119.804001", optional=_AT_OPTIONAL),
    Format("opensfm", AT, "OpenSfM reconstruction.json (OpenDroneMap's opensfm/ folder): every "
           "reconstruction's shots, angle-axis world-to-camera rotations, camera x right, y "
           "down, z forward; frame 'ltp' at reference_lla (OpenSfM's topocentric frame) or "
           "'grid' (OpenDroneMap's geocoords reconstruction: UTM axes minus coords.txt's "
           "offset)", "dgcalib_gui.io.opensfm:read_opensfm", {},
           "metres; rotations as angle-axis vectors in radians (fixed by the format); "
           "at.frame must be stated (docs/drone-projects.md)",
           '[{"shots": {"DJI_0001.JPG": {"rotation": [2.63, 0.04, -0.01], "translation": '
           '[-74.05, -17.72, 222.56], "gps_position": [80.0, -119.07, 186.43], '
           '"capture_time": 1554980828.0, "camera": "v2 dji fc6310r ..."}}, '
           '"reference_lla": {"latitude": 24.68, "longitude": 120.95, "altitude": 0.0}}]',
           json_fields=(("shots.NAME.rotation", "angle-axis of the world-to-camera rotation "
                         "R (rad), camera x right, y down, z forward"),
                        ("shots.NAME.translation", "t of x_cam = R X + t (m); centre -R^T t"),
                        ("shots.NAME.gps_position", "the image's GPS in the same world frame "
                         "as OpenSfM read it (checks the frame)"),
                        ("reference_lla", "origin of the topocentric frame (or "
                         "reference_lla.json beside the file)"))),
    Format("odm-shots", AT, "OpenDroneMap odm_report/shots.geojson: per image the camera "
           "centre in the UTM zone of odm_georeferencing/proj.txt (or coords.txt) and the "
           "angle-axis world-to-camera rotation in UTM axes; frame 'grid'",
           "dgcalib_gui.io.odm:read_odm_shots", {},
           "metres (grid); rotations as angle-axis vectors in radians (fixed by the format)",
           '{"type": "FeatureCollection", "features": [{"type": "Feature", "properties": '
           '{"filename": "DJI_0001.JPG", "translation": [292710.2, 2731048.8, 186.4], '
           '"rotation": [2.63, 0.04, -0.01], "capture_time": 1554980828.0}, "geometry": '
           '{"type": "Point", "coordinates": [120.9513, 24.6798, 186.4]}}]}',
           json_fields=(("properties.filename", "the image name"),
                        ("properties.translation", "the camera centre E, N, h in the task's "
                         "UTM CRS (not OpenSfM's t)"),
                        ("properties.rotation", "angle-axis of the world-to-camera rotation "
                         "(rad) in UTM axes, camera x right, y down, z forward"),
                        ("geometry.coordinates", "the centre as longitude, latitude, h "
                         "(checks the CRS)"))),
    Format("text", NAVIGATION, "per-image GNSS/IMU navigation 'image_id time X Y Z roll pitch "
           "heading' (X, Y: latitude, longitude with a geographic navigation.crs, else "
           "easting, northing)", "dgcalib_gui.io.navigation_readers:read_navigation",
           {PROJECTED: ("image_id", "time", "easting", "northing", "height", *_ATT),
            GEOGRAPHIC: ("image_id", "time", "latitude", "longitude", "height", *_ATT)},
           _NAV_UNITS,
           "image_id time X Y Z roll pitch heading\n01001 300000.0000 608218.048 6567101.427 "
           "872.507 0.6782 0.3451 94.3768", optional=("time", "strip"), aliases=_nav_aliases()),
    Format("dji-images", NAVIGATION, "a folder (or a glob) of DJI drone JPEGs: per image the "
           "XMP drone-dji: gimbal or flight angles, position and RTK sigmas and the EXIF GPS "
           "and capture time, read from the metadata segments only",
           "dgcalib_gui.io.dji_images:read_dji_images", {},
           "degrees and metres (fixed by DJI); latitude, longitude on WGS 84; AbsoluteAltitude "
           "as navigation.height_system (ellipsoidal, egm96, egm2008); times in "
           "navigation.time_zone (null: OffsetTimeOriginal, else UTC), as seconds since 1970 "
           "UTC; image ids: file names (navigation.image_names)",
           '"navigation": {"path": "images/", "format": "dji-images", "attitude": "gimbal",\n'
           '               "height_system": "ellipsoidal", "time_zone": "+08:00"}',
           tags=(("drone-dji:GimbalRollDegree, GimbalPitchDegree, GimbalYawDegree",
                  "roll, pitch, heading with attitude 'gimbal' (default; absolute: yaw from "
                  "true north, pitch from the horizon, -90 = nadir; mounting default "
                  "[[0,0,-1],[1,0,0],[0,-1,0]])"),
                 ("drone-dji:FlightRollDegree, FlightPitchDegree, FlightYawDegree",
                  "roll, pitch, heading with attitude 'flight' (the airframe); FlightYaw is the "
                  "heading with 'gimbal-flight-yaw'"),
                 ("drone-dji:GpsLatitude, GpsLongitude (or DJI's GpsLongtitude), "
                  "AbsoluteAltitude", "position (deg, deg, m); else EXIF GPSLatitude, "
                  "GPSLongitude, GPSAltitude"),
                 ("drone-dji:RtkStdLon, RtkStdLat, RtkStdHgt, RtkFlag",
                  "a-priori sigmas east, north, up (m) of the position; the RTK status is "
                  "reported"),
                 ("drone-dji:RelativeAltitude", "reported only: height above take-off, never "
                  "used as a height"),
                 ("EXIF DateTimeOriginal, SubSecTimeOriginal, OffsetTimeOriginal",
                  "capture time"),
                 ("EXIF Make, Model", "camera model (several models in one folder are "
                  "named, with counts)"))),
    Format("metashape-reference", NAVIGATION, "Agisoft Metashape reference export (Reference "
           "pane > Export): '#Label X/Easting Y/Northing Z/Altitude Yaw Pitch Roll' with its "
           "accuracy columns, columns found by name; the '# CoordinateSystem:' line must name "
           "navigation.crs", "dgcalib_gui.io.metashape_reference:read_metashape_reference", {},
           "X, Y in the CRS unit (X/Longitude, Y/Latitude in degrees with a geographic "
           "navigation.crs); Z in the height unit; yaw, pitch, roll in navigation.angle_unit "
           "(Metashape: degrees) in Metashape's convention, R_c^ENU = Rz(-yaw) Rx(pitch) "
           "Ry(roll), read as heading, pitch, roll with the mounting default "
           "[[0,1,0],[1,0,0],[0,0,-1]]; accuracies in metres",
           "# CoordinateSystem: WGS 84 / UTM zone 51N (EPSG::32651)\n"
           "#Label,X/Easting,Y/Northing,Z/Altitude,Yaw,Pitch,Roll,X_accuracy,Y_accuracy,"
           "Z_accuracy\n"
           "DJI_0018.JPG,295137.412,2730802.958,186.570,92.900,30.000,0.000,0.010,0.009,0.024",
           tags=(("Label", "image id"),
                 ("X/Easting, Y/Northing (X/East, Y/North; X/Longitude, Y/Latitude), "
                  "Z/Altitude", "the reference position (the *_est columns, Metashape's "
                  "estimates, are not read)"),
                 ("Yaw, Pitch, Roll", "heading, pitch, roll (0, 0, 0: looking down, image "
                  "top north; pitch 90: at the horizon)"),
                 ("X_accuracy, Y_accuracy, Z_accuracy (or one Accuracy)",
                  "a-priori sigmas east, north, up (m)"),
                 ("# CoordinateSystem:", "checked against navigation.crs; a geoid height "
                  "system is refused"))),
    Format("sbet", TRAJECTORY, "Applanix SBET trajectory: binary, 17 little-endian float64 per "
           "record; with navigation.events", "dgcalib_gui.io.trajectory:read_sbet_trajectory",
           {}, "radians, metres, seconds (fixed by the format); heading = platform heading - "
           "wander angle", "(binary: 136-byte records, no header)",
           binary=(("time", "s (GPS seconds of the week)"), ("latitude", "rad"),
                   ("longitude", "rad"), ("altitude", "m (ellipsoidal)"), ("x_velocity", "m/s"),
                   ("y_velocity", "m/s"), ("z_velocity", "m/s"), ("roll", "rad"),
                   ("pitch", "rad"), ("platform_heading", "rad"), ("wander_angle", "rad"),
                   ("x_acceleration", "m/s^2"), ("y_acceleration", "m/s^2"),
                   ("z_acceleration", "m/s^2"), ("x_angular_rate", "rad/s"),
                   ("y_angular_rate", "rad/s"), ("z_angular_rate", "rad/s"))),
    Format("trajectory-text", TRAJECTORY, "text trajectory 'time X Y Z roll pitch heading' in "
           "increasing time order (CRS rules as 'text'); with navigation.events",
           "dgcalib_gui.io.trajectory:read_trajectory_text",
           {PROJECTED: ("time", "easting", "northing", "height", *_ATT),
            GEOGRAPHIC: ("time", "latitude", "longitude", "height", *_ATT)}, _NAV_UNITS,
           "time latitude longitude height roll pitch heading\n300000.000 59.2254082 10.9002324 "
           "866.083 0.1972 -0.7559 105.4298\n300000.005 59.2254085 10.9002340 866.084 0.1975 "
           "-0.7561 105.4301", aliases=_nav_aliases()),
    Format("events", EVENTS, "exposure events 'image_id time' (mid-exposure) of a trajectory; "
           "navigation.time_offset_s is added", "dgcalib_gui.io.trajectory:read_events",
           {"": ("image_id", "time")}, "time in seconds, on the trajectory's time scale",
           "image_id time\n01001 300000.0000\n01002 300006.5714", optional=("strip",)),
    Format("odm-images-json", NAVIGATION, "OpenDroneMap images.json (the task folder): "
           "per image the EXIF/XMP position and angles ODM read (opendm/photo.py): "
           "latitude, longitude, altitude, DJI gimbal pitch + 90, gimbal roll and the "
           "airframe (flight) yaw; capture time utc_time in ms",
           "dgcalib_gui.io.odm:read_images_json", {},
           "degrees, metres, milliseconds (fixed by the format); navigation.crs geographic",
           '[{"filename": "DJI_0001.JPG", "latitude": 24.6798, "longitude": 120.9513, '
           '"altitude": 186.44, "yaw": 2.9, "pitch": 30.0, "roll": 0.0, '
           '"utc_time": 1554980828000.0, "camera_make": "DJI", "camera_model": "FC6310R"}]',
           json_fields=(("filename", "the image name"),
                        ("latitude, longitude, altitude", "EXIF GPS (deg, m)"),
                        ("yaw", "DJI: XMP FlightYawDegree (the airframe's, not the gimbal's)"),
                        ("pitch", "DJI, Hasselblad: XMP GimbalPitchDegree + 90 (0 nadir)"),
                        ("roll", "DJI: XMP GimbalRollDegree"),
                        ("utc_time", "EXIF DateTimeOriginal + SubSecTime, ms since 1970 UTC"))),
)}


def names_of(*kinds: str) -> tuple[str, ...]:
    """The format names of these kinds, in table order."""
    return tuple(f.name for f in FORMATS.values() if f.kind in kinds)


#: Values of ``at.format``.
AT_FORMATS = names_of(AT)
#: Per-image navigation formats (``navigation.format`` without events).
PER_IMAGE_NAVIGATION_FORMATS = names_of(NAVIGATION)
#: Trajectories sampled in time, read with ``navigation.events``.
TRAJECTORY_FORMATS = names_of(TRAJECTORY)
#: Values of ``navigation.format``.
NAVIGATION_FORMATS = names_of(NAVIGATION, TRAJECTORY)
#: The format of ``navigation.events`` files.
EVENTS_FORMATS = names_of(EVENTS)


def get(name: str) -> Format:
    """The format called ``name``; KeyError naming the known ones."""
    try:
        return FORMATS[name]
    except (KeyError, TypeError):
        raise KeyError(f"unknown format {name!r}; known formats: {', '.join(FORMATS)}") from None


def description(name: str) -> str:
    """The one-line description of a format (CLI help, GUI, docs)."""
    return get(name).description


def column_roles(name: str) -> tuple[str, ...]:
    """Every key a ``columns`` mapping of this format may use (roles of all variants,
    optional roles and aliases); empty for a format without columns (sbet)."""
    fmt = get(name)
    out: list[str] = []
    for roles in fmt.layouts.values():
        out += [r for r in roles if r not in out]
    out += [r for r in fmt.optional if r not in out]
    for aliases in fmt.aliases.values():
        out += [a for a in aliases if a not in out]
    return tuple(out)


def required_roles(name: str, geographic: bool = False) -> tuple[str, ...]:
    """The roles a ``columns`` mapping of this format must give."""
    fmt = get(name)
    return fmt.required(fmt.variant_of(geographic))


def reader(name: str):
    """The reader function of a format (imported when asked for)."""
    import importlib

    module, _, function = get(name).reader.partition(":")
    return getattr(importlib.import_module(module), function)


# --------------------------------------------------------------- header names

_UNIT_TOKENS = {
    "deg": "deg", "degree": "deg", "degrees": "deg", "°": "deg", "rad": "rad", "radian": "rad",
    "radians": "rad", "gon": "gon", "grad": "gon", "grads": "gon", "m": "m", "metre": "m",
    "metres": "m", "meter": "m", "meters": "m", "ft": "ft", "feet": "ft", "foot": "ft",
    "usft": "us-ft", "us-ft": "us-ft", "ftus": "us-ft", "us ft": "us-ft", "sft": "us-ft",
    "s": "s", "sec": "s",
}
_BRACKETED = re.compile(r"^(.*?)\s*[(\[{]\s*([^)\]}]*?)\s*[)\]}]\s*$")
_SUFFIX = re.compile(r"^(.+?)[\s_\-]+(" + "|".join(
    sorted((re.escape(t) for t in _UNIT_TOKENS), key=len, reverse=True)) + r")$")
_FILLER = re.compile(r"[\s_\-.]+")


def normalise(name: str) -> tuple[str, str | None]:
    """``(base, unit)`` of a header name: ``'Omega_(deg)'`` -> ``('omega', 'deg')``.

    Case folded; quotes, a leading ``#``, blanks, ``_``, ``-`` and ``.`` dropped; a
    trailing unit (``_deg``, `` (m)``, ``[ft]``) split off when it is one the
    table knows (:data:`HEIGHT_UNITS`, angle units, seconds).
    """
    text = name.strip().strip("\"'").lstrip("#").strip().casefold()
    unit = None
    m = _BRACKETED.match(text)
    if m and m.group(2) in _UNIT_TOKENS:
        text, unit = m.group(1), _UNIT_TOKENS[m.group(2)]
    elif m and m.group(1):
        text = m.group(1)
    else:
        m = _SUFFIX.match(text)
        if m:
            text, unit = m.group(1), _UNIT_TOKENS[m.group(2)]
    return _FILLER.sub("", text), unit


@lru_cache(maxsize=1)
def _vocabulary() -> dict[str, frozenset[str]]:
    names: dict[str, set[str]] = {}
    for role in ROLES.values():
        for h in role.headers:
            names.setdefault(normalise(h)[0], set()).add(role.name)
    for h in OTHER_NAMES:
        names.setdefault(normalise(h)[0], set())
    return {k: frozenset(v) for k, v in names.items()}


def roles_named(name: str) -> frozenset[str] | None:
    """The roles whose header names include ``name`` (normalised); None when unknown.

    An empty set: a name the table knows as no role (:data:`OTHER_NAMES`).
    """
    return _vocabulary().get(normalise(name)[0])


def other_name_text(name: str) -> str | None:
    """What :data:`OTHER_NAMES` says of ``name``, or None."""
    base = normalise(name)[0]
    for h, text in OTHER_NAMES.items():
        if normalise(h)[0] == base:
            return text
    return None


# ------------------------------------------------------------------ the document


def markdown() -> str:
    """``docs/formats.md``: the table as a document (generated, do not edit)."""
    out = ["# Input formats", "",
           "<!-- generated by `python -m dgcalib_gui.io.formats > docs/formats.md`; "
           "do not edit -->", "",
           "Every format below is one entry of `dgcalib_gui/io/formats.py`; the readers, the "
           "header check, the project validation, the CLI help and the New Project dialog "
           "read that table.", ""]
    out += ["| format | kind | description |", "|---|---|---|"]
    out += [f"| `{f.name}` | {f.kind} | {f.description} |" for f in FORMATS.values()]
    for f in FORMATS.values():
        out += ["", f"## `{f.name}` ({f.kind})", "", f.description + ".", ""]
        if f.binary:
            out += ["Record fields, in order:", ""]
            out += [f"{i}. `{n}` ({u})" for i, (n, u) in enumerate(f.binary)]
        if f.tags:
            out += ["Read by name:", ""]
            out += [f"- `{n}`: {u}" for n, u in f.tags]
            out.append("")
        if f.json_fields:
            out += ["JSON fields read (docs/drone-projects.md has the conventions and their "
                    "sources):", ""]
            out += [f"- `{n}`: {u}" for n, u in f.json_fields]
            out.append("")
        for variant, roles in f.layouts.items():
            label = f" ({variant} CRS)" if variant else ""
            out.append(f"Default columns{label}: " + ", ".join(
                f"{i}: `{r}`" + (" (optional)" if r in f.optional else "")
                for i, r in enumerate(roles)) + ".")
            out.append("")
        extra = [r for r in f.optional if not any(r in v for v in f.layouts.values())]
        if extra:
            out += ["Optional columns (by `columns` mapping or project key): "
                    + ", ".join(f"`{r}`" for r in extra) + ".", ""]
        if f.layouts:
            out += ["`columns` roles: " + ", ".join(f"`{r}`" for r in column_roles(f.name))
                    + ".", ""]
        out += [f"Units: {f.units}.", "", f"Reader: `{f.reader}`.", "", "Example:", "", "```"]
        out += f.example.splitlines() + ["```"]
    out += ["", "## Column roles", "",
            "Header names are compared ignoring case, blanks, `_`, `-`, `.` and a trailing "
            "unit (`_deg`, `(m)`). A header name the table knows for another role than the "
            "column's is refused (`FILE:LINE: ...`, naming what the file looks like and what "
            "reads it); unknown names are fine. One-letter names are not refused in an "
            "explicit `columns` mapping. Values beyond the limit are refused with file, line "
            "and column.", "",
            "| role | unit | limit (abs, file units) | accepted header names |",
            "|---|---|---|---|"]
    for r in ROLES.values():
        limit = f"{r.limit:g}" if r.limit is not None else ""
        out.append(f"| `{r.name}` | {r.unit} | {limit} | {', '.join(r.headers)} |")
    out += ["", "Names that are no role (refused at any role column): "
            + "; ".join(f"`{n}`: {t}" for n, t in OTHER_NAMES.items()) + ".", "",
            "Recognised exports that are not formats:", ""]
    out += [f"- {lk.name}: {lk.looks}; {lk.advice}." for lk in LOOKALIKES]
    out += ["", "## Heights", "",
            "Heights are converted to metres when read. `at.height_unit` and "
            "`navigation.height_unit` (" + ", ".join(f"`{k}`: {u.name}" for k, u in
                                                    HEIGHT_UNITS.items())
            + ") state the unit; absent or null, it follows the CRS of the positions: a "
            "projected CRS's vertical axis unit when it is 3D or compound, else its horizontal "
            "unit (US practice: heights in the grid's feet); a geographic CRS: metres (or the "
            "unit of its ellipsoidal-height axis); the tangent plane (`at.frame: \"ltp\"`): "
            "metres; an SBET: metres. `dgcalib info` names the unit of every file not in "
            "metres.", ""]
    return "\n".join(out)


if __name__ == "__main__":
    import sys

    sys.stdout.write(markdown())
