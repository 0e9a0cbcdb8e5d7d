"""The speed-only paths give the bytes of the plain paths they replace (np.loadtxt,
json.dumps), end to end, as `bench_calibrate.py --plain` compares their speed."""

from __future__ import annotations

import os
import subprocess
import sys

from conftest import REPO, SAMPLES


def _calibrate(tmp_path, name: str, **env) -> bytes:
    out = tmp_path / f"{name}.json"
    subprocess.run([sys.executable, "-m", "dgcalib_gui.cli", "calibrate",
                    str(SAMPLES / "oeepe_c1_two_heights" / "project.dgcal"), "-o", str(out)],
                   check=True, capture_output=True, cwd=REPO, env={**os.environ, **env})
    return b"\n".join(line for line in out.read_bytes().splitlines()
                      if b'"created"' not in line)


def test_plain_readers_and_plain_json_write_the_same_file(tmp_path):
    fast = _calibrate(tmp_path, "fast")
    plain = _calibrate(tmp_path, "plain", DGCALIB_PLAIN_READERS="1", DGCALIB_PLAIN_JSON="1")
    assert fast == plain and len(fast) > 40_000  # 191 images, one a line
