//! The real recordings of the newcomer trial, run as a user would: a subject file, then
//! `armdyn analyze` on the files in `shared/data` (nobody here wrote them). Each gives
//! physiological results with no spike, or a clear error or warning that names the cause,
//! on stderr and in the JSON. Skipped, with a message, where the data are absent.

use std::path::{Path, PathBuf};
use std::process::Output;

mod common;
use common::{PYOMECA, armdyn, data, stderr};

/// `armdyn analyze --subject S --static T [EXTRA…] T --out OUT`: a trial as its own static
/// trial.
fn analyze(subject: &Path, trial: &Path, extra: &[&str], out: &Path) -> Output {
    let t = trial.to_str().unwrap();
    let mut args = vec![
        "analyze",
        "--subject",
        subject.to_str().unwrap(),
        "--static",
        t,
    ];
    args.extend_from_slice(extra);
    args.extend_from_slice(&[t, "--out", out.to_str().unwrap()]);
    armdyn(&args)
}

fn write_subject(dir: &Path, text: &str) -> PathBuf {
    let p = dir.join("subject.toml");
    std::fs::write(&p, text).unwrap();
    p
}

/// A column of `<trial>.csv`, NaN for empty cells.
fn column(csv: &Path, name: &str) -> Vec<f64> {
    let mut r = csv::Reader::from_path(csv).unwrap();
    let i = r
        .headers()
        .unwrap()
        .iter()
        .position(|c| c == name)
        .unwrap_or_else(|| panic!("no column {name}"));
    r.records()
        .map(|rec| rec.unwrap()[i].parse().unwrap_or(f64::NAN))
        .collect()
}

/// The largest change between consecutive finite values.
fn largest_step(v: &[f64]) -> f64 {
    v.windows(2)
        .filter(|w| w[0].is_finite() && w[1].is_finite())
        .map(|w| (w[1] - w[0]).abs())
        .fold(0.0, f64::max)
}

fn warnings_of(json: &Path) -> Vec<serde_json::Value> {
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(json).unwrap()).unwrap();
    v["warnings"].as_array().unwrap().clone()
}

/// pyomeca with its own movement trial as the static trial: refused by default (it moves),
/// naming the stillest window, the marker and the keys; with a stated window, analysed.
#[test]
fn pyomeca_with_its_own_trial_as_static_is_refused_or_windowed() {
    let Some(trial) = data("pyomeca/markers_analogs.c3d") else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let subject = write_subject(dir.path(), PYOMECA);
    let out = dir.path().join("out");
    let o = analyze(&subject, &trial, &[], &out);
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{e}");
    assert!(
        e.contains("the static trial is not still")
            && e.contains("max_movement_mm")
            && e.contains("--static-frames"),
        "{e}"
    );
    assert!(!out.join("markers_analogs.csv").exists());
    // The stillest 0.2 s, stated: analysed, with physiological elbow flexion.
    let subject = write_subject(
        dir.path(),
        &PYOMECA.replace(
            "sex = \"female\"",
            "sex = \"female\"\n[static]\nwindow_s = 0.2",
        ),
    );
    let o = analyze(&subject, &trial, &[], &out);
    assert!(o.status.success(), "{}", stderr(&o));
    let elbow = column(&out.join("markers_analogs.csv"), "r_elbow_angle_fe_deg");
    let (lo, hi) = elbow
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
            (a.min(v), b.max(v))
        });
    assert!(
        lo > -10.0 && hi < 160.0 && hi - lo > 20.0,
        "elbow {lo}..{hi}"
    );
}

/// pyomeca with a still static window: no wrist jump. The wrist flexion changes by less than
/// 8° between frames (measured: 4.9°, 490°/s; it went −8 → 2 → 34 → 34 → 1° over 1.68–1.72 s
/// where markers flickered), no angle jump is warned, and every gap and outlier is named once on stderr
/// with its marker, side and frames.
#[test]
fn pyomeca_with_a_still_static_window_has_no_wrist_jump() {
    let Some(trial) = data("pyomeca/markers_analogs.c3d") else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let subject = write_subject(dir.path(), PYOMECA);
    let out = dir.path().join("out");
    // The stillest 0.2 s of the trial (as the window search finds it), given as frames.
    let o = analyze(
        &subject,
        &trial,
        &["--verbose", "--static-frames", "1:20"],
        &out,
    );
    let e = stderr(&o);
    assert!(o.status.success(), "{e}");
    // --verbose: the static window, and the markers of each segment with their labels.
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(
        stdout.contains("static: frames 1–20 (0.000–0.190 s)")
            && stdout.contains("r hand: calibrated with RMH2 ('INDEX'), RMH5 ('LASTC')")
            && stdout
                .contains("r hand: tracked with RMH2, RMH5, RHA1, RHA2, RHA3 in 580 of 580 frames"),
        "{stdout}"
    );
    let csv = out.join("markers_analogs.csv");
    let wrist = column(&csv, "r_wrist_angle_fe_deg");
    let step = largest_step(&wrist);
    eprintln!("largest wrist flexion step: {step:.2}°");
    assert!(step < 8.0, "wrist flexion jumps {step}° between frames");
    let warnings = warnings_of(&out.join("markers_analogs.json"));
    assert!(
        !warnings.iter().any(|w| w["kind"] == "angle-jump"),
        "{warnings:#?}"
    );
    // Each warning once on stderr, with the side and the frames.
    let lines: Vec<&str> = e.lines().filter(|l| l.starts_with("warning: ")).collect();
    let mut unique = lines.clone();
    unique.sort();
    unique.dedup();
    assert_eq!(unique.len(), lines.len(), "a warning printed twice: {e}");
    let gap = lines
        .iter()
        .find(|l| l.contains("marker RHA3 is missing"))
        .unwrap_or_else(|| panic!("{e}"));
    assert!(
        gap.contains("r hand") && gap.contains("frames 138–169 (1.370–1.680 s)"),
        "{gap}"
    );
    // The same warnings in the JSON, typed.
    let w = warnings
        .iter()
        .find(|w| w["kind"] == "gap-rigid-filled" && w["markers"][0] == "RHA3")
        .unwrap();
    assert_eq!(w["side"], "r");
    assert_eq!(w["frames"]["first"], 138);
}

/// kineticstoolkit's racing trial (OptiTrack, Y-up) with the default gravity (−Z): it has no
/// thorax, but its markers would lie below the lab's floor; refused, naming `gravity` and the
/// axis that fits. With `gravity = [0, -9.81, 0]` it runs.
#[test]
fn the_racing_trial_with_the_default_gravity_is_refused() {
    let Some(trial) = data("kineticstoolkit/kinematics_racing_full.c3d") else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let text = r#"
id = "R"
mass_kg = 65
height_m = 1.75
sex = "male"
[static]
window_s = 0.2
max_movement_mm = 50
[labels]
RGH = "AcromionR"
REL = "LateralEpicondyleR"
REM = "MedialEpicondyleR"
RRS = "RadialStyloidR"
RUS = "UlnarStyloidR"
RUA1 = "ArmR1"
RUA2 = "ArmR2"
RUA3 = "ArmR3"
RFA1 = "ForearmR1"
RFA2 = "ForearmR2"
RFA3 = "ForearmR3"
"#;
    let subject = write_subject(dir.path(), text);
    let out = dir.path().join("out");
    let o = analyze(&subject, &trial, &[], &out);
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{e}");
    assert!(
        e.contains("subject.toml: gravity")
            && e.contains("below the lab's floor")
            && e.contains("+Y"),
        "{e}"
    );
    let subject = write_subject(
        dir.path(),
        &text.replace(
            "sex = \"male\"",
            "sex = \"male\"\ngravity = [0.0, -9.81, 0.0]",
        ),
    );
    let o = analyze(&subject, &trial, &[], &out);
    assert!(o.status.success(), "{}", stderr(&o));
    let elbow = column(
        &out.join("kinematics_racing_full.csv"),
        "r_elbow_angle_fe_deg",
    );
    assert!(
        elbow.iter().all(|v| (-10.0..160.0).contains(v)),
        "elbow out of range"
    );
}

/// The wheelchair TRC (Motion Analysis, Y-up, mm): its styloid markers lie 10.6° off the
/// forearm's long axis, so the forearm's rotation is ill-defined: warned, with the pair and
/// the angle, on stderr and in the JSON.
#[test]
fn the_wheelchair_forearm_is_warned() {
    let Some(trial) = data("fei-nta-wheelchair-propulsion/trial-03/wc3.trc") else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let text = r#"
id = "W"
mass_kg = 70
height_m = 1.75
sex = "male"
gravity = [0.0, -9.81, 0.0]
# No still static trial: ten frames of the propulsion, whose wrist moves 10.6 mm there.
[static]
max_movement_mm = 15
[labels]
RGH = "RAC"
RUA1 = "RAS"
RUA2 = "RPS"
RUA3 = "RAI"
RUA4 = "RPI"
REL = "RLE"
REM = "RME"
RMH2 = "R3M"
RMH5 = "R5M"
"#;
    let subject = write_subject(dir.path(), text);
    let out = dir.path().join("out");
    let o = analyze(
        &subject,
        &trial,
        &["--static-frames", "484:493", "--frames", "484:1079"],
        &out,
    );
    let e = stderr(&o);
    assert!(o.status.success(), "{e}");
    let line = e
        .lines()
        .find(|l| l.contains("RRS–RUS"))
        .unwrap_or_else(|| panic!("{e}"));
    assert!(
        line.starts_with("warning: ") && line.contains("r forearm") && line.contains("10.6°"),
        "{line}"
    );
    let warnings = warnings_of(&out.join("wc3.json"));
    let w = warnings
        .iter()
        .find(|w| w["kind"] == "ill-conditioned-axis")
        .unwrap_or_else(|| panic!("{warnings:#?}"));
    assert_eq!(w["segment"], "forearm");
    assert_eq!(w["markers"], serde_json::json!(["RRS", "RUS"]));
}
