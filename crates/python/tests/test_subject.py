"""`armdyn.Subject` from a file, TOML text or keyword arguments, validated with the command
line's messages; `armdyn.bsp`."""

from __future__ import annotations

import json
import subprocess

import pytest

import armdyn

GOOD = """id = "S01"
mass_kg = 30
height_m = 1.35
sex = "male"
"""

BAD = {
    "negative mass": ("id = 'S'\nmass_kg = -3\nheight_m = 1.3\nsex = 'male'\n", "mass_kg"),
    "tall": ("id = 'S'\nmass_kg = 30\nheight_m = 13\nsex = 'male'\n", "height_m"),
    "no side": ("id = 'S'\nmass_kg = 30\nheight_m = 1.3\nsex = 'male'\nsides = []\n", "sides"),
    "typo": ("id = 'S'\nmass_kg = 30\nheight_m = 1.3\nsex = 'male'\nmas_kg = 3\n", "TOML parse error at line 5"),
}


def test_three_ways_give_the_same_subject(tmp_path):
    p = tmp_path / "s.toml"
    p.write_text(GOOD)
    a = armdyn.Subject.from_file(p)
    b = armdyn.Subject.from_toml(GOOD)
    c = armdyn.Subject(id="S01", mass_kg=30, height_m=1.35, sex="male")
    assert a.to_dict() == b.to_dict() == c.to_dict()
    assert (a.id, a.mass_kg, a.height_m, a.sex, a.sides, a.bsp) == ("S01", 30.0, 1.35, "male", ["r"], "de-leva")
    assert a.path == str(p) and b.path == "<string>" and c.path == "<keyword arguments>"
    assert armdyn.Subject.from_toml(a.to_toml()).to_dict() == a.to_dict()
    d = armdyn.Subject(id="S02", mass_kg=30.0, height_m=1.35, sex="female", sides=["l"], processing={"lowpass_hz": 4.0, "load_axes": "jcs"}, labels={"IJ": "CLAV"})
    assert d.sides == ["l"] and d.to_dict()["processing"]["load_axes"] == "jcs"
    assert "S02" in repr(d)


@pytest.mark.parametrize("case", sorted(BAD))
def test_a_bad_subject_raises_config_error_with_the_key_and_the_cli_message(case, tmp_path, cli, lab):
    text, key = BAD[case]
    p = tmp_path / "bad.toml"
    p.write_text(text)
    with pytest.raises(armdyn.ConfigError) as e:
        armdyn.Subject.from_file(p)
    assert e.value.key.startswith(key), e.value.key
    assert e.value.file == str(p)
    assert isinstance(e.value, ValueError) and isinstance(e.value, armdyn.ArmdynError)
    r = subprocess.run(
        [str(cli), "analyze", "--subject", str(p), "--static", lab["static"], lab["dynamic"], "--out", str(tmp_path / "o")],
        capture_output=True, text=True,
    )
    assert r.returncode == 1
    assert r.stderr.strip() == f"armdyn: error: {e.value}"
    # The same from text and from keyword arguments (the key is named the same way).
    with pytest.raises(armdyn.ConfigError) as e2:
        armdyn.Subject.from_toml(text)
    assert e2.value.key == e.value.key and e2.value.file == "<string>"


def test_keyword_errors_name_the_key():
    with pytest.raises(armdyn.ConfigError) as e:
        armdyn.Subject(id="S", mass_kg=-3, height_m=1.3, sex="male")
    assert e.value.key == "mass_kg" and str(e.value) == "<keyword arguments>: mass_kg: -3 must be a finite positive number"
    with pytest.raises(armdyn.ConfigError) as e:
        armdyn.Subject(id="S", mass_kg=30, height_m=1.3, sex="robot")
    assert e.value.key == "sex" and str(e.value).startswith("<keyword arguments>: sex: unknown variant `robot`")
    with pytest.raises(armdyn.ConfigError) as e:
        armdyn.Subject(id="S", mass_kg=30, height_m=1.3, sex="male", wingspan_m=1.0)
    assert "wingspan_m" in str(e.value)
    with pytest.raises(armdyn.ConfigError) as e:
        armdyn.Subject(id="S", mass_kg=30, height_m=1.3, sex="male", processing={"lowpass_hz": "fast"})
    assert e.value.key == "processing.lowpass_hz", e.value.key
    with pytest.raises(TypeError):
        armdyn.Subject(id=object())


def test_bsp_equals_the_command_line(cli):
    for table in ("de-leva", "dumas-2007"):
        want = json.loads(subprocess.run([str(cli), "bsp", "--mass", "70", "--height", "1.75", "--sex", "female", "--table", table, "--json"], check=True, capture_output=True, text=True).stdout)
        assert armdyn.bsp(70, 1.75, "female", table=table) == want
    b = armdyn.bsp(30, 1.35, "male")
    assert set(b) >= {"table", "upper_arm", "forearm", "hand", "thorax", "warnings"}
    with pytest.raises(armdyn.ConfigError) as e:
        armdyn.bsp(30, 1.35, "male", table="nope")
    assert e.value.key == "table"
    with pytest.raises(armdyn.ConfigError) as e:
        armdyn.bsp(-30, 1.35, "male")
    assert e.value.key == "mass_kg"
    with pytest.raises(armdyn.ConfigError) as e:
        armdyn.bsp(30, 1.35, "other")
    assert e.value.key == "sex"
