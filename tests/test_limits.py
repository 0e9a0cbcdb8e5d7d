"""Non-finite and absurd numbers in every numeric column of every text reader.

NaN, infinities and literals beyond the float range (``1e400``, a 1 followed by
400 zeros) are refused as ``FILE:LINE:COLUMN: ROLE is not finite``; finite values
beyond the limits of the table of formats (no Earth position, height, angle or
time has them) as ``FILE:LINE:COLUMN: ROLE ... is beyond +-LIMIT``; on both
reading paths. Through the CLI: exit 2, one line, no calibration written.
"""

from __future__ import annotations

import json

import pytest
from test_formats import TEXT_CASES, VALUES, read

from dgcalib_gui import cli
from dgcalib_gui.errors import InputError
from dgcalib_gui.io import formats
from dgcalib_gui.io import text_table as tt

NON_FINITE = ["nan", "NaN", "inf", "-inf", "+Infinity", "1e400", "-1e400", "1" + "0" * 400]


def write(tmp_path, name, variant, role, literal):
    fmt = formats.get(name)
    roles = fmt.layout(variant)
    head = " ".join(formats.ROLES[r].headers[0] for r in roles)
    rows = [[VALUES[r][min(k, 1)] for r in roles] for k in range(3)]
    if "time" in roles:
        rows[2][roles.index("time")] = "300002.5"
    if "image_id" in roles:
        rows[2][roles.index("image_id")] = "IMG_3"
    rows[1][roles.index(role)] = literal
    path = tmp_path / f"{name}_{variant}_{role}.txt"
    path.write_text(head + "\n" + "\n".join(" ".join(r) for r in rows) + "\n")
    return path, roles.index(role) + 1


@pytest.mark.parametrize("bulk", [True, False])
@pytest.mark.parametrize(("name", "variant"), TEXT_CASES)
def test_non_finite_and_beyond_the_limit(tmp_path, monkeypatch, name, variant, bulk):
    monkeypatch.setattr(tt, "BULK", bulk)
    fmt = formats.get(name)
    numeric = [r for r in fmt.layout(variant) if formats.ROLES[r].limit is not None]
    assert numeric
    for role in numeric:
        for literal in NON_FINITE:
            path, col = write(tmp_path, name, variant, role, literal)
            with pytest.raises(InputError) as exc:
                read(name, variant, path)
            assert str(exc.value).startswith(f"{path}:3:{col}: {role} is not finite"), literal
        limit = formats.ROLES[role].limit
        for value in (limit * 1.01, -limit * 1.01, 1e308):
            path, col = write(tmp_path, name, variant, role, repr(value))
            with pytest.raises(InputError) as exc:
                read(name, variant, path)
            text = str(exc.value)
            assert text.startswith(f"{path}:3:{col}: {role}"), text
            assert "beyond" in text or "not in degrees" in text, text  # (lat/lon: degrees)
        path, _ = write(tmp_path, name, variant, role, repr(limit * 0.99 if role != "time"
                                                            else 300001.75))
        read(name, variant, path)  # just inside: read


def _project(tmp_path, at_rows, nav_rows) -> str:
    (tmp_path / "at.txt").write_text("id X Y Z omega phi kappa\n" + "\n".join(at_rows) + "\n")
    (tmp_path / "nav.txt").write_text("id time X Y Z roll pitch heading\n"
                                      + "\n".join(nav_rows) + "\n")
    p = tmp_path / "p.dgcal"
    p.write_text(json.dumps({"dgcalib_project": 1, "crs": "EPSG:32632",
                             "at": {"path": "at.txt"}, "navigation": {"path": "nav.txt"}}))
    return str(p)


AT_ROWS = [f"{i} {500000 + 100 * i} 6600000 900 0.1 0.2 90" for i in range(1, 5)]
NAV_ROWS = [f"{i} {100 + i} {500000 + 100 * i} 6600000 902 0.1 0.2 90" for i in range(1, 5)]


def test_cli_at_x_of_1e308(tmp_path, capsys):
    rows = list(AT_ROWS)
    rows[2] = rows[2].replace("500300", "1e308")
    p = _project(tmp_path, rows, NAV_ROWS)
    assert cli.main(["calibrate", p]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [f"error: {tmp_path / 'at.txt'}:4:2: x 1e+308 is beyond +-1e+09 (CRS unit "
                   "(grid) or m (ltp)): no real file has it; check the column order and the unit"]
    assert not (tmp_path / "p.calibration.json").exists()


def test_cli_navigation_position_the_crs_cannot_take(tmp_path, capsys):
    """Easting 5e8 m is within the limit but no position of UTM zone 32 (pyproj: inf)."""
    rows = list(NAV_ROWS)
    rows[1] = rows[1].replace("500200", "500000000")
    p = _project(tmp_path, AT_ROWS, rows)
    assert cli.main(["info", p]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [f"error: {tmp_path / 'nav.txt'}:3: easting, northing 5e+08, 6.6e+06 is no "
                   "position of EPSG:32632 (the transformation gives no latitude and longitude)"
                   "; check the CRS and the column order"]


def test_cli_at_position_the_grid_cannot_take(tmp_path, capsys):
    """Easting 1e8 m is within the limit but no position of UTM zone 32 (before: the
    image was used with pc_residual_m [null, null, null] and numpy warnings)."""
    rows = [f"{i} {500000 + 100 * i} 6600000 900 0.1 0.2 90" for i in range(1, 9)]
    nav = [f"{i} {100 + i} {500000 + 100 * i} 6600000 902 0.1 0.2 90" for i in range(1, 9)]
    rows[3] = rows[3].replace("500400", "100000000")
    p = _project(tmp_path, rows, nav)
    assert cli.main(["calibrate", p]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [f"error: {tmp_path / 'at.txt'}:5: X, Y 1e+08, 6.6e+06 is no position of "
                   "EPSG:32632 (the projection gives no latitude and longitude); check the CRS "
                   "and the column order"]
    assert not (tmp_path / "p.calibration.json").exists()
