"""The icons and desktop files of ``resources/`` (issue 18): drawn, found, packaged.

One main window for the file (module fixture); the SVGs, the desktop entry and the
AppStream file are checked as files, and with the freedesktop validators when they
are installed (Debian: desktop-file-utils, appstream, shared-mime-info). The wheel
itself is built and installed by ``bench/check_wheel.py`` (docs/desktop-integration.md).
"""

from __future__ import annotations

import ast
import configparser
import fnmatch
import re
import shutil
import subprocess
import sys
import xml.etree.ElementTree as ET
from importlib import resources as ir
from pathlib import Path

import numpy as np
import pytest
from PySide6.QtGui import QColor, QIcon, QImage, QPainter
from PySide6.QtWidgets import QToolBar

from dgcalib_gui import resource_files as rf
from dgcalib_gui.gui import actions, icons

REPO = Path(__file__).resolve().parents[1]
RESOURCES = REPO / "resources"
SVG = "{http://www.w3.org/2000/svg}"
SIZES = (16, 24, 32)
#: Window colours of light themes (white, Fusion's grey) and dark ones (Breeze, Adwaita).
BACKGROUNDS = ("#ffffff", "#efefef", "#2d2d2d", "#1e1e1e")


@pytest.fixture(scope="module")
def main_window(qapp):
    from dgcalib_gui.gui.main_window import MainWindow

    w = MainWindow(remember_layout=False)
    yield w
    w.runner.abandon()
    w.setWindowModified(False)
    w.close()
    w.deleteLater()


def toolbar_actions(window) -> list:
    bar = window.findChild(QToolBar, "toolbar_main")
    return [a for a in bar.actions() if not a.isSeparator()]


def pixels(image: QImage) -> np.ndarray:
    """(H, W, 4) uint8 B, G, R, A of ``image`` (ARGB32, little-endian)."""
    image = image.convertToFormat(QImage.Format.Format_ARGB32)
    rows = np.frombuffer(image.constBits(), np.uint8).reshape(image.height(), -1)
    return rows[:, :4 * image.width()].reshape(image.height(), image.width(), 4).copy()


def alpha_pixels(icon: QIcon, size: int) -> tuple[QImage, int]:
    image = icon.pixmap(size, size).toImage().convertToFormat(QImage.Format.Format_ARGB32)
    return image, int(np.count_nonzero(pixels(image)[..., 3]))


def test_every_toolbar_action_has_its_drawn_icon(main_window):
    acts = toolbar_actions(main_window)
    by_key = {key: main_window.actions_[key] for key in actions.TOOLBAR if key}
    assert acts == list(by_key.values())  # the toolbar is TOOLBAR, in order
    for key, action in by_key.items():
        assert not action.icon().isNull(), key
        ours = icons.icon(actions.ACTION_ICONS[key])
        for size in SIZES:
            image, opaque = alpha_pixels(action.icon(), size)
            assert image.width() == size and image.height() == size, (key, size)
            # not blank, not a filled square: an outline drawing
            assert 0.04 * size * size < opaque < 0.9 * size * size, (key, size, opaque)
            # the project's SVG, not the platform's stock icon
            assert image == ours.pixmap(size, size).toImage().convertToFormat(
                QImage.Format.Format_ARGB32), (key, size)
    # each toolbar action looks different (no icon drawn twice)
    images = [a.icon().pixmap(24, 24).toImage() for a in acts]
    assert all(images[i] != images[j] for i in range(len(images))
               for j in range(i + 1, len(images)))


def test_every_menu_action_with_an_icon_uses_a_project_svg(main_window):
    names = set(rf.icon_names())
    assert set(actions.ACTION_ICONS.values()) <= names
    assert {"undo", "redo"} <= names  # for the Edit menu's actions
    for key, action in main_window.actions_.items():
        if key in actions.ACTION_ICONS:
            assert not action.icon().isNull(), key


def test_application_and_window_icon(qapp, main_window):
    from dgcalib_gui.gui.app import set_app_icon

    set_app_icon(qapp)
    assert qapp.desktopFileName() == rf.APP_ID
    expected = icons.app_icon().pixmap(32, 32).toImage()
    assert qapp.windowIcon().pixmap(32, 32).toImage() == expected
    assert main_window.windowIcon().pixmap(32, 32).toImage() == expected
    for size in (16, 32, 64, 256):
        image, opaque = alpha_pixels(icons.app_icon(), size)
        assert image.width() == size and opaque > 0.5 * size * size  # a tile


def test_unknown_icon_is_a_clear_error():
    with pytest.raises(icons.UnknownIconError, match=r"no icon 'opne'.*open"):
        icons.icon("opne")
    with pytest.raises(FileNotFoundError, match=r"'icons/sav\.svg'.*save\.svg"):
        rf.resource("icons/sav.svg")


def svg_files() -> list[Path]:
    return sorted(RESOURCES.glob("icons/*.svg")) + sorted(RESOURCES.glob("*.svg"))


def colours(root: ET.Element) -> set[str]:
    """The opaque paint colours of an SVG (fills under 50 % opacity are tints)."""
    found = set()
    for el in root.iter():
        if el.get("stroke", "none") != "none":
            found.add(el.get("stroke").lower())
        if el.get("fill", "none") != "none" and float(el.get("fill-opacity", "1")) >= 0.5:
            found.add(el.get("fill").lower())
    return found


def luminance(rgb) -> np.ndarray:
    """WCAG relative luminance of sRGB values in 0..1 (last axis R, G, B)."""
    v = np.asarray(rgb, float)
    v = np.where(v <= 0.03928, v / 12.92, ((v + 0.055) / 1.055) ** 2.4)
    return v @ np.array([0.2126, 0.7152, 0.0722])


def contrast_of(la, lb) -> np.ndarray:
    """WCAG contrast ratio of two luminances."""
    return (np.maximum(la, lb) + 0.05) / (np.minimum(la, lb) + 0.05)


def contrast(a: str, b: str) -> float:
    """WCAG contrast ratio of two colours."""
    qa, qb = QColor(a), QColor(b)
    return float(contrast_of(luminance([qa.redF(), qa.greenF(), qa.blueF()]),
                             luminance([qb.redF(), qb.greenF(), qb.blueF()])))


def test_contrast_reference():
    assert contrast("#000000", "#ffffff") == pytest.approx(21.0)
    assert contrast("#718096", "#ffffff") == pytest.approx(4.02, abs=0.01)


@pytest.mark.parametrize("path", svg_files(), ids=lambda p: p.name)
def test_svg_parses_with_a_viewbox_and_the_style(path):
    root = ET.parse(path).getroot()
    assert root.tag == f"{SVG}svg"
    box = [float(v) for v in root.get("viewBox").split()]
    assert box[:2] == [0, 0] and box[2] == box[3] > 0
    assert root.find(f"{SVG}title").text.strip()
    if path.parent.name == "icons":
        # the style of the action icons: one grid, one stroke width, round ends
        assert box[2] == 24 and root.get("width") == root.get("height") == "24"
        group = root.find(f"{SVG}g")
        assert group.get("stroke-width") == "2"
        assert group.get("stroke-linecap") == group.get("stroke-linejoin") == "round"
        widths = {el.get("stroke-width") for el in root.iter() if el.get("stroke-width")}
        assert widths == {"2"}, widths
        # every colour reads on light and on dark window backgrounds
        for c in colours(root):
            for bg in BACKGROUNDS:
                assert contrast(c, bg) >= 3.0, (path.name, c, bg)


def test_icons_render_on_dark_and_light_backgrounds(qapp):
    """Drawn on each background, an icon changes enough pixels by a visible amount."""
    for name in rf.icon_names():
        for bg in BACKGROUNDS:
            image = QImage(24, 24, QImage.Format.Format_ARGB32)
            image.fill(QColor(bg))
            p = QPainter(image)
            icons.icon(name).paint(p, 0, 0, 24, 24)
            p.end()
            rgb = pixels(image)[..., 2::-1] / 255.0
            c = contrast_of(luminance(rgb), luminance(QColor(bg).getRgbF()[:3]))
            seen = int(np.count_nonzero(c >= 2.0))
            assert seen >= 20, (name, bg, seen)


def test_icons_come_through_importlib_resources_from_this_tree():
    root = rf.resources()
    assert root == ir.files(rf.PACKAGE)
    assert Path(str(root)).resolve() == RESOURCES  # this checkout, not an installed copy
    assert sys.modules[rf.PACKAGE].__file__ == str(RESOURCES / "__init__.py")
    assert root.joinpath("icons", "open.svg").read_bytes() == \
        (RESOURCES / "icons" / "open.svg").read_bytes()
    assert rf.icon_names() == sorted(p.stem for p in RESOURCES.glob("icons/*.svg"))


def test_another_trees_package_is_replaced(monkeypatch, tmp_path):
    """An editable install of another checkout (its mapping found first) must not win."""
    other = tmp_path / "resources"
    other.mkdir()
    (other / "__init__.py").write_text("")
    import importlib.util

    spec = importlib.util.spec_from_file_location(
        rf.PACKAGE, other / "__init__.py", submodule_search_locations=[str(other)])
    module = importlib.util.module_from_spec(spec)
    monkeypatch.setitem(sys.modules, rf.PACKAGE, module)
    assert Path(str(rf.resources())).resolve() == RESOURCES


def test_resource_files_import_no_qt():
    tree = ast.parse((REPO / "dgcalib_gui" / "resource_files.py").read_text(encoding="utf-8"))
    modules = {n.module for n in ast.walk(tree) if isinstance(n, ast.ImportFrom)}
    modules |= {a.name for n in ast.walk(tree) if isinstance(n, ast.Import) for a in n.names}
    assert not any(m and m.split(".")[0] in ("PySide6", "pyqtgraph") for m in modules)


def pyproject() -> dict:
    tomllib = pytest.importorskip("tomllib")
    return tomllib.loads((REPO / "pyproject.toml").read_text(encoding="utf-8"))


def test_wheel_layout_in_pyproject():
    """The package list is the tree's, and package data covers every resource file."""
    tool = pyproject()["tool"]["setuptools"]
    on_disk = {".".join(p.parent.relative_to(REPO).parts)
               for p in (REPO / "dgcalib_gui").rglob("__init__.py")}
    assert set(tool["packages"]) == on_disk | {rf.PACKAGE}
    assert tool["package-dir"] == {rf.PACKAGE: "resources"}
    globs = tool["package-data"][rf.PACKAGE]
    files = [p.relative_to(RESOURCES).as_posix() for p in RESOURCES.rglob("*")
             if p.is_file() and "__pycache__" not in p.parts]
    data = [f for f in files if not f.endswith((".py", ".md"))]
    assert len(data) >= len(rf.icon_names()) + 4
    for f in data:
        assert any(fnmatch.fnmatchcase(f, g) and f.count("/") == g.count("/")
                   for g in globs), f


def desktop_entry() -> configparser.SectionProxy:
    parser = configparser.ConfigParser(interpolation=None, delimiters=("=",))
    parser.optionxform = str  # keys are case-sensitive
    parser.read(RESOURCES / rf.DESKTOP_FILE, encoding="utf-8")
    return parser["Desktop Entry"]


def test_desktop_entry():
    entry = desktop_entry()
    scripts = pyproject()["project"]["scripts"]
    assert entry["Type"] == "Application"
    assert entry["Name"] == "dgcalib" and entry["Comment"]
    exe, arg = entry["Exec"].split()
    assert exe in scripts and scripts[exe] == "dgcalib_gui.gui.app:main" and arg == "%f"
    assert entry["Icon"] == rf.APP_ID and (RESOURCES / f"{entry['Icon']}.svg").is_file()
    cats = entry["Categories"].split(";")
    assert cats[-1] == "" and {"Science", "Geography"} <= set(cats)
    mime = ET.parse(RESOURCES / rf.MIME_FILE).getroot()
    ns = "{http://www.freedesktop.org/standards/shared-mime-info}"
    types = [m.get("type") for m in mime.iter(f"{ns}mime-type")]
    assert entry["MimeType"] == f"{types[0]};" and len(types) == 1
    assert [g.get("pattern") for g in mime.iter(f"{ns}glob")] == ["*.dgcal"]
    # the magic names what every project file written by dgcalib starts with
    match = next(mime.iter(f"{ns}match"))
    start, end = (int(v) for v in match.get("offset").split(":"))
    for project in REPO.glob("sample_projects/*/project.dgcal"):
        assert match.get("value") in project.read_text(encoding="utf-8")[start:end]


@pytest.mark.skipif(shutil.which("desktop-file-validate") is None,
                    reason="desktop-file-validate not installed (Debian: desktop-file-utils)")
def test_desktop_file_validate():
    out = subprocess.run(["desktop-file-validate", str(RESOURCES / rf.DESKTOP_FILE)],
                         capture_output=True, text=True, timeout=30)
    assert out.returncode == 0 and not out.stdout.strip(), out.stdout + out.stderr


def test_appstream_metainfo():
    root = ET.parse(RESOURCES / rf.METAINFO_FILE).getroot()
    assert root.tag == "component" and root.get("type") == "desktop-application"
    assert root.findtext("id") == rf.APP_ID
    assert root.findtext("name") == desktop_entry()["Name"]
    assert root.findtext("summary") and root.find("description/p").text.strip()
    assert root.findtext("metadata_license") == "CC0-1.0"
    assert root.findtext("project_license") == pyproject()["project"]["license"]["text"]
    launch = root.find("launchable")
    assert launch.get("type") == "desktop-id" and launch.text == rf.DESKTOP_FILE
    image = root.findtext("screenshots/screenshot/image")
    assert re.fullmatch(r"https://\S+/docs/screenshot\.png", image)
    assert (REPO / "docs" / "screenshot.png").is_file()
    binaries = {b.text for b in root.iter("binary")}
    assert binaries == set(pyproject()["project"]["scripts"])
    assert root.findtext("provides/mediatype") == desktop_entry()["MimeType"].rstrip(";")


@pytest.mark.skipif(shutil.which("appstreamcli") is None,
                    reason="appstreamcli not installed (Debian: appstream)")
def test_appstreamcli_validate():
    out = subprocess.run(["appstreamcli", "validate", "--no-net", "--no-color",
                          str(RESOURCES / rf.METAINFO_FILE)],
                         capture_output=True, text=True, timeout=60)
    assert out.returncode == 0, out.stdout + out.stderr


@pytest.mark.skipif(shutil.which("update-mime-database") is None,
                    reason="update-mime-database not installed (Debian: shared-mime-info)")
def test_mime_type_installs(tmp_path):
    (tmp_path / "packages").mkdir()
    shutil.copy(RESOURCES / rf.MIME_FILE, tmp_path / "packages" / f"{rf.APP_ID}.xml")
    subprocess.run(["update-mime-database", str(tmp_path)], capture_output=True, check=True,
                   timeout=60)
    globs = (tmp_path / "globs2").read_text(encoding="utf-8")
    assert "application/x-dgcalib-project:*.dgcal" in globs
