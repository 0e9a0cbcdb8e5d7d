"""Build the wheel, install it in a fresh venv and load the icons from the installed package.

``python bench/check_wheel.py [--editable] [--screenshot OUT.png] [--keep]``

1. ``pip wheel --no-deps`` of the repository (setuptools in an isolated build
   environment, as ``python -m build`` would; ``--no-build-isolation`` to use the
   installed setuptools, which needs the ``wheel`` package before setuptools 70.1);
2. ``python -m venv --system-site-packages`` in a temporary folder (the dependencies,
   PySide6 among them, come from the interpreter running this script) and
   ``pip install --no-deps --no-index`` of the wheel;
3. from that folder (not the checkout), without ``PYTHONPATH``, the venv's Python
   imports ``dgcalib_gui`` and checks that it and ``dgcalib_gui.resources`` are the
   installed copies, that every icon and the application icon render (alpha not all
   zero at 16/24/32 px), that the toolbar of a main window shows them, and that the
   desktop entry and the AppStream file are there;
4. ``--editable``: the same in a second venv with ``pip install --no-deps -e .`` (what
   ``.ci/run`` does), where the files must come from the checkout's ``resources/``;
5. ``--screenshot OUT.png``: the installed ``dgcalib-gui`` renders the sample project.

Not part of the test suite (some 20-40 s); docs/desktop-integration.md has the command.
Exit status 0 when every check passed.
"""

from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
SAMPLE = REPO / "sample_projects" / "oeepe_c1_5000" / "project.dgcal"

#: Run by the venv's Python; argv[1] is the folder the package must come from.
CHECK = r'''
import sys
from pathlib import Path

expected = Path(sys.argv[1]).resolve()
import dgcalib_gui
import dgcalib_gui.resources as plain   # the package as setuptools installed/mapped it

from dgcalib_gui import resource_files as rf

where = Path(dgcalib_gui.__file__).resolve().parent
root = Path(str(rf.resources())).resolve()
print(f"dgcalib_gui from {where}")
print(f"dgcalib_gui.resources (plain import) from {Path(plain.__file__).resolve().parent}")
print(f"resources() = {root}")
assert root == expected, (root, expected)
assert Path(plain.__file__).resolve().parent == expected, plain.__file__
for name in (rf.DESKTOP_FILE, rf.METAINFO_FILE, rf.MIME_FILE, rf.APP_ICON_FILE):
    assert rf.resource(name).is_file(), name

from PySide6.QtGui import QImage
from PySide6.QtWidgets import QApplication, QToolBar

app = QApplication([])
from dgcalib_gui.gui import icons
from dgcalib_gui.gui.app import set_app_icon


def opaque(icon, size):
    image = icon.pixmap(size, size).toImage().convertToFormat(QImage.Format.Format_ARGB32)
    return sum(image.pixelColor(x, y).alpha() > 0
               for y in range(image.height()) for x in range(image.width()))


names = rf.icon_names()
for name in names:
    for size in (16, 24, 32):
        assert opaque(icons.icon(name), size) > 0, (name, size)
set_app_icon(app)
assert opaque(app.windowIcon(), 32) > 0
from dgcalib_gui.gui.main_window import MainWindow

w = MainWindow(remember_layout=False)
bar = w.findChild(QToolBar, "toolbar_main")
shown = [a for a in bar.actions() if not a.isSeparator()]
assert shown and all(opaque(a.icon(), 24) > 0 for a in shown)
print(f"{len(names)} icons and the application icon render; toolbar: "
      + ", ".join(a.iconText() for a in shown))
w.runner.abandon()
w.close()
print("OK")
'''


def run(cmd: list[str], quiet: bool = False, **kw) -> subprocess.CompletedProcess:
    shown = ["<check script>" if c == CHECK else str(c) for c in cmd]
    print("$", " ".join(shown), flush=True)
    out = subprocess.run([str(c) for c in cmd], text=True, capture_output=True, **kw)
    if out.stdout.strip() and not quiet:
        print(out.stdout.rstrip())
    if out.returncode != 0:
        print(out.stderr.rstrip(), file=sys.stderr)
        raise SystemExit(f"failed ({out.returncode}): {' '.join(str(c) for c in cmd)}")
    return out


def clean_env() -> dict[str, str]:
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "VIRTUAL_ENV")}
    env["QT_QPA_PLATFORM"] = "offscreen"
    env["PIP_DISABLE_PIP_VERSION_CHECK"] = "1"
    env["DGCALIB_SETTINGS_DIR"] = tempfile.mkdtemp(prefix="dgcalib-wheel-settings-")
    return env


def venv(folder: Path, env: dict[str, str]) -> Path:
    run([sys.executable, "-m", "venv", "--system-site-packages", folder], env=env)
    return folder / ("Scripts" if os.name == "nt" else "bin")


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--editable", action="store_true", help="check `pip install -e .` too")
    p.add_argument("--no-build-isolation", action="store_true",
                   help="build with the installed setuptools (offline)")
    p.add_argument("--screenshot", metavar="OUT.png",
                   help="render the sample project with the installed dgcalib-gui")
    p.add_argument("--keep", action="store_true", help="keep the temporary folder")
    args = p.parse_args(argv)
    env = clean_env()
    tmp = Path(tempfile.mkdtemp(prefix="dgcalib-wheel-"))
    times: dict[str, float] = {}
    try:
        t = time.perf_counter()
        build = [sys.executable, "-m", "pip", "wheel", "-q", "--no-deps", "-w", tmp / "dist"]
        if args.no_build_isolation:
            build.append("--no-build-isolation")
        # a copy of the tracked files: the build leaves build/ and *.egg-info behind
        src = tmp / "src"
        files = run(["git", "-C", REPO, "ls-files", "-z"], quiet=True, env=env).stdout.split("\0")
        for f in filter(None, files):
            if (REPO / f).is_file():
                (src / f).parent.mkdir(parents=True, exist_ok=True)
                shutil.copy2(REPO / f, src / f)
        run(build + [src], env=env, cwd=tmp)
        wheel = next((tmp / "dist").glob("dgcalib_gui-*.whl"))
        times["build the wheel"] = time.perf_counter() - t
        import zipfile

        names = zipfile.ZipFile(wheel).namelist()
        svgs = [n for n in names if n.startswith("dgcalib_gui/resources/") and n.endswith(".svg")]
        print(f"{wheel.name}: {len(names)} files, {len(svgs)} SVGs in dgcalib_gui/resources/")

        t = time.perf_counter()
        bin_ = venv(tmp / "venv", env)
        run([bin_ / "python", "-m", "pip", "install", "-q", "--no-deps", "--no-index", wheel],
            env=env, cwd=tmp)
        times["venv + install"] = time.perf_counter() - t
        t = time.perf_counter()
        site = run([bin_ / "python", "-c", "import sysconfig; print(sysconfig.get_paths()"
                    "['purelib'])"], env=env, cwd=tmp).stdout.strip()
        run([bin_ / "python", "-c", CHECK, Path(site) / "dgcalib_gui" / "resources"],
            env=env, cwd=tmp)
        times["check the installed wheel"] = time.perf_counter() - t
        if args.screenshot:
            t = time.perf_counter()
            run([bin_ / "dgcalib-gui", SAMPLE, "--run", "--screenshot",
                 Path(args.screenshot).resolve()], env=env, cwd=tmp)
            times["screenshot (installed dgcalib-gui)"] = time.perf_counter() - t

        if args.editable:
            t = time.perf_counter()
            bin_e = venv(tmp / "venv-editable", env)
            cmd = [bin_e / "python", "-m", "pip", "install", "-q", "--no-deps", "-e", src]
            if args.no_build_isolation:
                cmd.append("--no-build-isolation")
            run(cmd, env=env, cwd=tmp)
            run([bin_e / "python", "-c", CHECK, src / "resources"], env=env, cwd=tmp)
            times["editable install + check"] = time.perf_counter() - t
    finally:
        if args.keep:
            print(f"kept: {tmp}")
        else:
            shutil.rmtree(tmp, ignore_errors=True)
        shutil.rmtree(env["DGCALIB_SETTINGS_DIR"], ignore_errors=True)
    print()
    print("| step | seconds |")
    print("|---|---|")
    for step, s in times.items():
        print(f"| {step} | {s:.1f} |")
    print(f"| total | {sum(times.values()):.1f} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
