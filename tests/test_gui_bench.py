"""Smoke test: the GUI benchmark script runs on a tiny block and prints its table row."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def test_bench_gui_runs_on_a_tiny_block(tmp_path):
    env = dict(os.environ, QT_QPA_PLATFORM="offscreen", BENCH_GUI_TIMEOUT_S="60")
    proc = subprocess.run(
        [sys.executable, str(ROOT / "bench" / "bench_gui.py"), "--images", "600",
         "--toggles", "1", "--cache", str(tmp_path), "--json", "--stalls"],
        capture_output=True, text=True, timeout=240, env=env, cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert "Traceback" not in proc.stderr and "Error" not in proc.stderr  # (--stalls' timers)
    lines = proc.stdout.splitlines()
    assert lines[0].startswith("| case | open + calibrate (s) | longest stall (ms)")
    assert lines[2].startswith("| GUI 600 images |")
    assert '"toggle_replot_ms"' in lines[3]
    assert not any(p.name.endswith(".recovery") for p in tmp_path.rglob("*"))
