"""Subjects posed from the trials (docs/conventions.md §2.1–§2.2) from Python: presets expanded
as the command line expands them, `armdyn.analyze(subject, None, trials)` against `armdyn
analyze` without `--static` (Theia3D's ROTATION example, Plug-in Gait's tennis serve), the
warnings, and every argument a posed subject refuses. Skipped without ../shared/data."""

from __future__ import annotations

import csv
import json
import subprocess
import warnings

import numpy as np
import pytest

import armdyn
from conftest import DATA

THEIA = DATA / "ezc3d-testfiles" / "C3DRotationExample.c3d"
SERVE = DATA / "kineticstoolkit" / "kinematics_tennis_serve.c3d"
SERVE_NAN = DATA / "kineticstoolkit" / "kinematics_tennis_serve_nan.c3d"

need_theia = pytest.mark.skipif(not THEIA.is_file(), reason=f"{THEIA} not found (../shared/data)")
need_serve = pytest.mark.skipif(
    not (SERVE.is_file() and SERVE_NAN.is_file()), reason=f"{SERVE} not found (../shared/data)"
)

THEIA_TOML = """id = "theia"
mass_kg = 70.0
height_m = 1.75
sex = "female"
sides = ["r", "l"]
preset = "theia3d"
"""

# The measurements of crates/cli/tests/plug_in_gait.rs (those of crates/armdyn/dev/pycgm2_pig).
MEASURED = {
    "marker_diameter_mm": 14.0,
    "r_shoulder_offset_mm": 50.0,
    "l_shoulder_offset_mm": 50.0,
    "r_elbow_width_mm": 75.0,
    "l_elbow_width_mm": 75.0,
    "r_wrist_width_mm": 55.0,
    "l_wrist_width_mm": 55.0,
    "r_hand_thickness_mm": 30.0,
    "l_hand_thickness_mm": 30.0,
}

PIG_TOML = """id = "derrick"
mass_kg = 75.0
height_m = 1.80
sex = "male"
sides = ["r", "l"]
preset = "plug-in-gait-upper"

[plug_in_gait]
""" + "".join(f"{k} = {v}\n" for k, v in MEASURED.items())


def read_csv(path):
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    values = np.array([[float(x) if x != "" else np.nan for x in r] for r in rows[1:]])
    return rows[0], values


def same(a, b):
    return np.array_equal(a, b, equal_nan=True)


def cli_analyze(cli, subject, trials, out, *extra):
    """`armdyn analyze` without --static; its stderr."""
    r = subprocess.run(
        [str(cli), "analyze", "--subject", str(subject), *map(str, trials), "--out", str(out), "--no-report", *extra],
        capture_output=True, text=True,
    )
    assert r.returncode == 0, r.stderr
    return r.stderr


def printed(records):
    """The command line's stderr lines of warning records (`print_warning`: `warning:` or
    `note:` as the record's severity says, then the file, unless the message names it)."""
    return [
        f"{w['severity']}: {w['file']}: {w['message']}" if w.get("file") and w["file"] not in w["message"] else f"{w['severity']}: {w['message']}"
        for w in records
    ]


def equals_the_cli(result, out, stem):
    """Columns, values (to the CSV's float32), JSON summary and the writer's bytes equal the
    command line's outputs."""
    header, values = read_csv(out / f"{stem}.csv")
    assert result.name == stem
    assert result.column_names == header
    assert result.values.shape == values.shape
    assert same(result.time, values[:, 0])
    assert same(result.values.astype(np.float32), values.astype(np.float32))
    with open(out / f"{stem}.json") as f:
        assert result.summary == json.load(f)
    py = out.parent / f"py-{out.name}"
    result.write(py)
    for ext in ("csv", "sto", "json"):
        assert (py / f"{stem}.{ext}").read_bytes() == (out / f"{stem}.{ext}").read_bytes(), ext


# --- presets ----------------------------------------------------------------------------------


def test_presets_expand_as_the_command_line_reads_the_file(tmp_path):
    """From a file, from text and from keyword arguments: the same expanded subject (the Rust
    SubjectFile::from_toml's), with `preset` and `posed` telling the model."""
    for text, kwargs, preset in (
        (THEIA_TOML, dict(id="theia", mass_kg=70.0, height_m=1.75, sex="female", sides=["r", "l"], preset="theia3d"), "theia3d"),
        (PIG_TOML, dict(id="derrick", mass_kg=75.0, height_m=1.80, sex="male", sides=["r", "l"], preset="plug-in-gait-upper", plug_in_gait=MEASURED), "plug-in-gait-upper"),
    ):
        p = tmp_path / f"{preset}.toml"
        p.write_text(text)
        a, b, c = armdyn.Subject.from_file(p), armdyn.Subject.from_toml(text), armdyn.Subject(**kwargs)
        assert a.to_dict() == b.to_dict() == c.to_dict()
        assert (a.preset, a.posed) == (b.preset, b.posed) == (c.preset, c.posed) == (preset, True)
        assert f"preset={preset!r}".replace("'", '"') in repr(a)
        # The expanded file reads back to itself.
        assert armdyn.Subject.from_toml(a.to_toml()).to_dict() == a.to_dict()
    theia = armdyn.Subject.from_toml(THEIA_TOML).to_dict()
    assert theia["poses"] == {
        "axes": "theia3d",
        "thorax": "torso_4X4",
        "r_clavicle": "r_clavicle_4X4",
        "r_upper_arm": "r_uarm_4X4",
        "r_forearm": "r_larm_4X4",
        "r_hand": "r_hand_4X4",
        "l_clavicle": "l_clavicle_4X4",
        "l_upper_arm": "l_uarm_4X4",
        "l_forearm": "l_larm_4X4",
        "l_hand": "l_hand_4X4",
    }, theia["poses"]
    assert "plug_in_gait" not in theia
    # Explicit keys win, key by key; only the analysed sides get names.
    right = armdyn.Subject(id="t", mass_kg=70.0, height_m=1.75, sex="female", preset="theia3d", poses={"r_hand": "RightHand"})
    assert right.to_dict()["poses"]["r_hand"] == "RightHand" and right.to_dict()["poses"]["r_upper_arm"] == "r_uarm_4X4"
    assert "l_upper_arm" not in right.to_dict()["poses"]
    pig = armdyn.Subject.from_toml(PIG_TOML).to_dict()
    assert {k: pig["plug_in_gait"][k] for k in MEASURED} == MEASURED and "poses" not in pig
    # A preset alone still expands its table (empty measurements: the trials' PROCESSING).
    bare = armdyn.Subject(id="d", mass_kg=75.0, height_m=1.8, sex="male", preset="plug-in-gait-upper")
    assert bare.posed and "plug_in_gait" in bare.to_dict()
    # [plug_in_gait] without a preset is posed too; the marker model is not.
    table = armdyn.Subject.from_toml(PIG_TOML.replace('preset = "plug-in-gait-upper"\n', ""))
    assert (table.preset, table.posed) == (None, True) and "posed=True" in repr(table)
    markers = armdyn.Subject(id="m", mass_kg=30, height_m=1.35, sex="male")
    assert (markers.preset, markers.posed) == (None, False) and "preset" not in repr(markers)
    clusters = armdyn.Subject(id="m", mass_kg=30, height_m=1.35, sex="male", preset="isb-clusters")
    assert (clusters.preset, clusters.posed) == ("isb-clusters", False)


BAD_PRESETS = {
    # A value serde refuses: the key is the TOML line (as for any parse error).
    "full-body Plug-in Gait": ('preset = "plug-in-gait"\n', "TOML parse error at line 6"),
    "clusters with poses": ('preset = "isb-clusters"\n[poses]\nr_upper_arm = "a"\nr_forearm = "b"\n', "poses"),
    "theia3d with plug_in_gait": ('preset = "theia3d"\n[plug_in_gait]\nmarker_diameter_mm = 14.0\n', "plug_in_gait"),
    "poses with uncertainty": ('preset = "theia3d"\n[uncertainty]\ndraws = 10\n', "uncertainty.draws"),
    "pig with score": ('preset = "plug-in-gait-upper"\n[processing]\nshoulder_centre = "score"\n', "processing.shoulder_centre"),
}


@need_theia
@pytest.mark.parametrize("case", sorted(BAD_PRESETS))
def test_a_bad_preset_is_refused_with_the_command_lines_message(case, tmp_path, cli):
    extra, key = BAD_PRESETS[case]
    text = 'id = "x"\nmass_kg = 70.0\nheight_m = 1.75\nsex = "male"\nsides = ["r"]\n' + extra
    p = tmp_path / "bad.toml"
    p.write_text(text)
    with pytest.raises(armdyn.ConfigError) as e:
        armdyn.Subject.from_file(p)
    assert e.value.key.startswith(key) and e.value.file == str(p), (e.value.key, str(e.value))
    r = subprocess.run(
        [str(cli), "analyze", "--subject", str(p), str(THEIA), "--out", str(tmp_path / "o")],
        capture_output=True, text=True,
    )
    assert r.returncode == 1 and r.stderr.strip() == f"armdyn: error: {e.value}"
    with pytest.raises(armdyn.ConfigError) as e2:
        armdyn.Subject.from_toml(text)
    assert e2.value.key.startswith(key) and str(e2.value) == str(e.value).replace(str(p), "<string>")


# --- Theia3D's ROTATION example ---------------------------------------------------------------


@pytest.fixture(scope="module")
def theia(tmp_path_factory, cli):
    """The Theia3D subject file, the command line's outputs and their stderr."""
    d = tmp_path_factory.mktemp("theia")
    s = d / "theia.toml"
    s.write_text(THEIA_TOML)
    err = cli_analyze(cli, s, [THEIA], d / "cli")
    return armdyn.Subject.from_file(s), d, err


@need_theia
def test_theia3d_poses_equal_the_command_line(theia):
    subject, d, err = theia
    with warnings.catch_warnings(record=True) as w:
        warnings.simplefilter("always")
        r = armdyn.analyze(subject, None, [THEIA])[0]
    equals_the_cli(r, d / "cli", "C3DRotationExample")
    assert r.frames == 340
    # Both arms, from the poses: the model's note and the trial's gaps reach Python, as the
    # command line prints them, and as Python warnings.
    got = [str(x.message) for x in w if issubclass(x.category, armdyn.ArmdynWarning)]
    assert got == r.warnings
    for side in ("r", "l"):
        assert any(m.startswith(f"{side} segments posed from") for m in r.warnings), r.warnings
        assert np.isfinite(r[f"{side}_elbow_angle_fe_deg"]).sum() > 300
    # The frames without any pose: one warning naming every segment (not one per segment).
    assert any(m.startswith("r thorax, clavicle, upper arm, forearm, hand; l clavicle, upper arm, forearm, hand: poses 'torso_4X4'") and " missing in frame 1 " in m for m in r.trial_warnings), r.trial_warnings
    assert err.splitlines() == printed(r.warning_records)
    # The keyword form is the same call.
    k = armdyn.analyze(subject, trials=str(THEIA), warn=False)[0]
    assert same(k.values, r.values) and k.summary == r.summary


@need_theia
def test_theia3d_crop_and_options_as_the_command_line(theia, cli):
    subject, d, _ = theia
    out = d / "cropped"
    cli_analyze(cli, d / "theia.toml", [THEIA], out, "--frames", "101:250", "--load-axes", "jcs", "--elbow-sequence", "XZY")
    r = armdyn.analyze(subject, None, THEIA, frames=(101, 250), load_axes="jcs", elbow_sequence="XZY")[0]
    assert r.frames == 150 and (r.summary["first_frame"], r.summary["last_frame"]) == (101, 250)
    equals_the_cli(r, out, "C3DRotationExample")


# --- Plug-in Gait's tennis serve --------------------------------------------------------------


@pytest.fixture(scope="module")
def serve(tmp_path_factory, cli):
    """The serve and its _nan variant, by the command line and by Python (the model posed from
    the first trial in both)."""
    d = tmp_path_factory.mktemp("serve")
    s = d / "derrick.toml"
    s.write_text(PIG_TOML)
    err = cli_analyze(cli, s, [SERVE, SERVE_NAN], d / "cli")
    subject = armdyn.Subject.from_file(s)
    with warnings.catch_warnings(record=True) as w:
        warnings.simplefilter("always")
        rs = armdyn.analyze(subject, None, [SERVE, SERVE_NAN])
    issued = [str(x.message) for x in w if issubclass(x.category, armdyn.ArmdynWarning)]
    return subject, d, err, rs, issued


@need_serve
def test_plug_in_gait_serve_equals_the_command_line(serve):
    subject, d, _, (r, nan), _ = serve
    assert subject.preset == "plug-in-gait-upper" and subject.posed
    equals_the_cli(r, d / "cli", "kinematics_tennis_serve")
    equals_the_cli(nan, d / "cli", "kinematics_tennis_serve_nan")
    # The ranges crates/cli/tests/plug_in_gait.rs asserts (right elbow within 24–124°, left
    # 34–134°, the markers low-passed at 6 Hz; pyCGM2 on the same file, unfiltered:
    # 28.5–122.2° and 35.2–131.8°), and the values measured (25.487–122.058°,
    # 35.244–132.225°) to 0.01°.
    for side, lo, hi, bounds in (("r", 25.487, 122.058, (24, 124)), ("l", 35.244, 132.225, (34, 134))):
        e = r[f"{side}_elbow_angle_fe_deg"]
        a, b = np.nanmin(e), np.nanmax(e)
        assert bounds[0] < a and b < bounds[1], (side, a, b)
        assert abs(a - lo) < 0.01 and abs(b - hi) < 0.01, (side, a, b)
        for c in ("fe", "aa", "rot"):
            x = r[f"{side}_shoulder_angle_{c}_deg"]
            assert np.nanmin(x) >= -180 and np.nanmax(x) <= 180, (side, c)
    # The left arm of the _nan trial is untouched by the RSHO gaps.
    assert same(nan["l_elbow_angle_fe_deg"], r["l_elbow_angle_fe_deg"])


@need_serve
def test_plug_in_gait_warnings_reach_python(serve):
    _, _, err, (r, nan), issued = serve
    gap = [m for m in nan.trial_warnings if "r upper arm, forearm, hand: poses 'Plug-in Gait r upper arm (RSHO RELB RWRA RWRB)', 'Plug-in Gait r forearm (RSHO RELB RWRA RWRB)', 'Plug-in Gait r hand (RSHO RELB RWRA RWRB RFIN)' missing in frames 661–702" in m]
    assert gap and "marker Derrick:RSHO missing" in gap[0], nan.trial_warnings
    assert not any("RSHO missing" in m for m in r.warnings)
    assert any("no [sensor]" in m for m in r.warnings)
    assert any("r shoulder: the moment magnitude spikes" in m for m in r.trial_warnings), r.trial_warnings
    # Issued as Python warnings: the model's once, then each trial's own.
    assert issued == r.warnings + nan.trial_warnings
    # The command line prints the same lines.
    own = len(nan.trial_warnings)
    assert err.splitlines() == printed(r.warning_records + nan.warning_records[len(nan.warning_records) - own:])


# --- refusals ---------------------------------------------------------------------------------


@need_serve
def test_a_posed_subject_refuses_what_does_not_apply(serve, lab, subject):
    pig, d, *_ = serve
    path = str(d / "derrick.toml")

    def refused(key, *args, **kwargs):
        with pytest.raises(armdyn.ConfigError) as e:
            armdyn.analyze(*args, **kwargs)
        assert e.value.key == key, (e.value.key, str(e.value))
        return e.value

    e = refused("static", pig, SERVE, [SERVE])
    assert e.file == path and "the subject file has [plug_in_gait]" in str(e) and "pass static=None" in str(e)
    e = refused("trials", pig, [SERVE])
    assert "analyze(subject, None, trials)" in str(e)
    e = refused("static_frames", pig, None, [SERVE], static_frames=(1, 10))
    assert e.file == path and "no static trial to take frames from" in str(e)
    e = refused("functional", pig, None, [SERVE], functional=SERVE)
    assert "drop functional" in str(e)
    e = refused("trials", pig, None, [])
    assert "give at least one trial" in str(e)
    c3d = armdyn.read_c3d(SERVE)
    for memory in (c3d, armdyn.TrialData.from_c3d(c3d, name="serve in memory")):
        e = refused("trials[1]", pig, None, [str(SERVE_NAN), memory])
        assert "trials[1]: '" in str(e) and "is an in-memory trial" in str(e) and "its markers and PROCESSING group" in str(e), str(e)
    # The marker model: a static trial is required, by argument.
    e = refused("static", subject, None, [lab["dynamic"]])
    assert e.file == subject.path and "a static trial is required" in str(e)
    e = refused("trials", subject, lab["static"])
    assert str(e) == "trials: no trials given"


@need_theia
def test_in_memory_theia3d_trials_are_refused(theia):
    subject, *_ = theia
    with pytest.raises(armdyn.ConfigError) as e:
        armdyn.analyze(subject, None, armdyn.read_c3d(THEIA))
    assert e.value.key == "trials[0]" and "its ROTATION group" in str(e.value) and "[poses]" in str(e.value)


@need_theia
def test_a_study_refuses_a_static_trial_for_a_posed_subject(tmp_path):
    """A posed subject in a study is posed from its first trial (as `armdyn analyze` without
    --static): a `static` given for it is refused, naming the study file and the key, and
    nothing is written."""
    for name, text, key in (("theia", THEIA_TOML, "poses"), ("derrick", PIG_TOML, "plug_in_gait")):
        (tmp_path / f"{name}.toml").write_text(text)
        study = tmp_path / f"{name}-study.toml"
        study.write_text(
            f'[[groups]]\nname = "a"\n[[groups.subjects]]\nsubject = "{name}.toml"\n'
            f'static = "{THEIA}"\ntrials = ["{THEIA}"]\n'
        )
        with pytest.raises(armdyn.ConfigError) as e:
            armdyn.study(study, tmp_path / "out")
        assert e.value.key == "groups[0].subjects[0].static" and e.value.file == str(study), (e.value.key, str(e.value))
        assert "there is no static trial to give" in str(e.value) and key in str(e.value), str(e.value)
        assert not (tmp_path / "out").exists()


# --- An OpenSim model as the subject (docs/conventions.md §3.3) -------------------------------

ARM26 = DATA / "opensim-arm26"
need_arm26 = pytest.mark.skipif(
    not (ARM26 / "arm26.osim").is_file(), reason=f"{ARM26} not found (../shared/data)"
)


@need_arm26
def test_an_opensim_model_as_the_subject_equals_the_command_line(tmp_path, cli):
    """arm26's tutorial TRC with `[model] osim = "arm26.osim"`: Python's analysis is the command
    line's (columns with the coordinates and their generalized forces, values, summary)."""
    s = tmp_path / "arm26.toml"
    s.write_text(
        'id = "arm26"\nmass_kg = 70.0\nheight_m = 1.75\nsex = "male"\nsides = ["r"]\n'
        "gravity = [0.0, -9.8066, 0.0]\n"
        f'[model]\nosim = "{(ARM26 / "arm26.osim").as_posix()}"\nthorax = "base"\n'
        'upper_arm = "r_humerus"\nforearm = "r_ulna_radius_hand"\nground_offset_m = [0.0, -0.8, 0.0]\n'
    )
    trc = ARM26 / "arm26_elbow_flex.trc"
    cli_analyze(cli, s, [trc], tmp_path / "cli")
    r = armdyn.analyze(armdyn.Subject.from_file(s), None, [trc], warn=False)[0]
    equals_the_cli(r, tmp_path / "cli", "arm26_elbow_flex")
    assert abs(r["r_elbow_flex_moment_Nm"][-1] - 2.73) < 0.1
    # The model refuses a static trial, as the command line does.
    with pytest.raises(armdyn.ArmdynError, match="no static trial"):
        armdyn.analyze(armdyn.Subject.from_file(s), trc, [trc])
