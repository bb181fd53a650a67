//! The real recordings of the newcomer trial, run as a user would: a subject file, then
//! `armdyn analyze` on the files in `shared/data` (nobody here wrote them). Each gives
//! physiological results with no spike, or a clear error or warning that names the cause,
//! on stderr and in the JSON. Skipped, with a message, where the data are absent.

use std::path::{Path, PathBuf};
use std::process::Output;

use crate::common;
use armdyn_testkit::{csv_column, data, labels, largest_step, stderr, stdout};
use common::{armdyn, pyomeca_subject};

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

fn warnings_of(json: &Path) -> Vec<serde_json::Value> {
    let v: serde_json::Value = armdyn_testkit::read_json(json);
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
    let subject = write_subject(dir.path(), &pyomeca_subject());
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
        &pyomeca_subject().replace(
            "sex = \"female\"",
            "sex = \"female\"\n[static]\nwindow_s = 0.2",
        ),
    );
    let o = analyze(&subject, &trial, &[], &out);
    assert!(o.status.success(), "{}", stderr(&o));
    let elbow = csv_column(&out.join("markers_analogs.csv"), "r_elbow_angle_fe_deg");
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
    let subject = write_subject(dir.path(), &pyomeca_subject());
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
    let stdout = stdout(&o);
    assert!(
        stdout.contains("static: frames 1–20 (0.000–0.190 s)")
            && stdout.contains("r hand: calibrated with RMH2 ('INDEX'), RMH5 ('LASTC')")
            && stdout
                .contains("r hand: tracked with RMH2, RMH5, RHA1, RHA2, RHA3 in 580 of 580 frames"),
        "{stdout}"
    );
    let csv = out.join("markers_analogs.csv");
    let wrist = csv_column(&csv, "r_wrist_angle_fe_deg");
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
        gap.contains("r hand") && gap.contains("frames 138–175 (1.370–1.740 s)"),
        "{gap}"
    );
    // The same warnings in the JSON, typed.
    let w = warnings
        .iter()
        .find(|w| w["kind"] == "gap-rigid-filled" && w["markers"][0] == "RHA3")
        .unwrap();
    assert_eq!(w["side"], "r");
    // From frame 52: RHA3 (WRIST, on the wrist) departs from INDEX by 12–17 mm and from LATH
    // by 10–14 mm while the other hand pairs stay within 4 mm; the others rigid without it,
    // it is left out (issue 22) and filled from them.
    assert_eq!(w["frames"]["first"], 52);
    for l in lines.iter().filter(|l| l.contains("RHA3")) {
        eprintln!("{l}");
    }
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
    let text = format!(
        "id = \"R\"\nmass_kg = 65\nheight_m = 1.75\nsex = \"male\"\n\
         [static]\nwindow_s = 0.2\nmax_movement_mm = 50\n{}",
        labels::toml(&labels::RACING)
    );
    let subject = write_subject(dir.path(), &text);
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
    let elbow = csv_column(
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
    let text = format!(
        "id = \"W\"\nmass_kg = 70\nheight_m = 1.75\nsex = \"male\"\ngravity = [0.0, -9.81, 0.0]\n\
         # No still static trial: ten frames of the propulsion, whose wrist moves 10.6 mm there.\n\
         [static]\nmax_movement_mm = 15\n{}",
        labels::toml(&labels::WHEELCHAIR)
    );
    let subject = write_subject(dir.path(), &text);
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

/// The racing set of kineticstoolkit's data folder with probed landmarks, as a user runs it:
/// the static trial has only clusters and the lateral epicondyle's marker; the acromion
/// (standing in for GH, as in kineticstoolkit's tutorial), the medial epicondyle and both
/// styloids come from the probing trials (`[probing]`); then the full trial. The data hold
/// no thorax and no hand landmarks: elbow angles only, and the calibration says so.
fn racing_probing_subject(dir: &Path, data: &Path, extra: &str, probing: &str) -> PathBuf {
    write_subject(
        dir,
        &include_str!("../../../armdyn/dev/ktk_probing/racing.toml")
            .replace("DATA_DIR", &data.display().to_string())
            .replace("#PROCESSING", extra)
            .replace("#PROBING", probing),
    )
}

fn racing_probing_run(extra: &str, probing: &str) -> Option<(tempfile::TempDir, PathBuf, String)> {
    let st = data("kineticstoolkit/kinematics_racing_static.c3d")?;
    let full = data("kineticstoolkit/kinematics_racing_full.c3d")?;
    let dir = tempfile::tempdir().unwrap();
    let subject = racing_probing_subject(dir.path(), st.parent().unwrap(), extra, probing);
    let out = dir.path().join("out");
    let o = armdyn(&[
        "analyze",
        "--subject",
        subject.to_str().unwrap(),
        "--static",
        st.to_str().unwrap(),
        full.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    let e = stderr(&o);
    assert!(o.status.success(), "{e}");
    Some((dir, out, e))
}

/// Physiological elbow angles with no spike, and the warnings the data deserve: one note per
/// probed landmark (its still part and fits), none of the probing warnings (the tips rest
/// within 1.5 mm, the fits within 0.3 mm), and the missing thorax and hand named.
#[test]
fn racing_with_probed_landmarks_gives_elbow_angles() {
    let Some((_dir, out, e)) = racing_probing_run("", "") else {
        return;
    };
    let csv = out.join("kinematics_racing_full.csv");
    let fe = csv_column(&csv, "r_elbow_angle_fe_deg");
    let rot = csv_column(&csv, "r_elbow_angle_rot_deg");
    assert_eq!(fe.len(), 700);
    assert!(fe.iter().chain(&rot).all(|v| v.is_finite()));
    let range = |v: &[f64]| {
        (
            v.iter().copied().fold(f64::INFINITY, f64::min),
            v.iter().copied().fold(f64::NEG_INFINITY, f64::max),
        )
    };
    // Flexion: measured 7.6–109.2° (pushes from near extension to 110°); physiological
    // 0–150°.
    let (lo, hi) = range(&fe);
    assert!(
        lo > 0.0 && hi < 150.0 && hi - lo > 90.0,
        "flexion {lo}–{hi}"
    );
    // Forearm rotation, ISB zero at full supination (conventions §2): measured 108–182°,
    // the pronated push of racing; physiological 0–180°, 190° allowed for the landmarks'
    // error.
    let (lo, hi) = range(&rot);
    assert!(lo > 90.0 && hi < 190.0, "rotation {lo}–{hi}");
    // No spike: the largest step between frames (70 Hz) is 14.5° (flexion, 1 000°/s in the
    // push), below the 3 000°/s of an angle jump.
    assert!(largest_step(&fe) < 20.0 && largest_step(&rot) < 20.0);
    // Informational notes are printed as `note:` (issue 23/24: this run printed 12 lines as
    // `warning:`); the only warnings are the data's own flags (the carrying angle beyond
    // ±30°, one wrist-moment spike), none of the probing's, calibration's or sensor's notes.
    for name in ["RGH", "REM", "RRS", "RUS"] {
        assert!(e.contains(&format!("note: {name} probed in")), "{e}");
    }
    for note in [
        "no [sensor]",
        "no thorax landmarks",
        "no SC/AC landmarks",
        "no MH2/MH5 landmarks",
        "hand length from stature",
        "cannot be checked against the subject's posture",
    ] {
        assert!(
            e.lines()
                .any(|l| l.starts_with("note: ") && l.contains(note)),
            "{note}: {e}"
        );
    }
    let warned: Vec<&str> = e.lines().filter(|l| l.starts_with("warning: ")).collect();
    assert!(
        warned.len() == 2
            && warned[0].contains("r elbow: the carrying angle")
            && warned[1].contains("r wrist: the moment magnitude spikes"),
        "{e}"
    );
    assert!(
        e.contains("RRS probed in") && e.contains("frames 15–76"),
        "the radial styloid's still part: {e}"
    );
    assert!(e.contains("no thorax landmarks") && e.contains("no MH2/MH5 landmarks"));
    let warnings = warnings_of(&out.join("kinematics_racing_full.json"));
    for kind in [
        "probe-tip-motion",
        "probe-fit-residual",
        "angle-jump",
        "gimbal-lock",
        "tracking-residual",
        "calibration-residual",
    ] {
        assert!(
            warnings.iter().all(|w| w["kind"] != kind),
            "{kind}: {warnings:#?}"
        );
    }
    let note = warnings
        .iter()
        .find(|w| w["kind"] == "calibration" && w["markers"][0] == "RRS")
        .unwrap();
    assert_eq!(note["frames"]["first"], 15);
    assert_eq!(note["frames"]["last"], 76);
    // Stricter thresholds: the tips' motion and the forearm cluster's fit (0.27–0.30 mm) are
    // warned, typed, with the still part's frames. (The still part grows only while the tip
    // stays within the threshold, so it shrinks with it: the warning says that even the
    // stillest window moves more.)
    let Some((_dir, out, _)) =
        racing_probing_run("", "max_tip_motion_mm = 0.3\nmax_fit_residual_mm = 0.2")
    else {
        return;
    };
    let warnings = warnings_of(&out.join("kinematics_racing_full.json"));
    let motion: Vec<&serde_json::Value> = warnings
        .iter()
        .filter(|w| w["kind"] == "probe-tip-motion")
        .collect();
    // The radial styloid's tip moves up to 0.4 mm over its stillest 0.5 s.
    assert!(
        motion
            .iter()
            .any(|w| w["markers"][0] == "RRS" && w["frames"]["first"].is_u64()),
        "{warnings:#?}"
    );
    assert!(
        warnings
            .iter()
            .any(|w| w["kind"] == "probe-fit-residual" && w["segment"] == "forearm")
    );
}

/// RMS and mean of the differences a − b (degrees, wrapped to ±180°) over frames where both
/// are finite.
fn rms_mean_deg(a: &[f64], b: &[serde_json::Value]) -> (f64, f64) {
    let d: Vec<f64> = a
        .iter()
        .zip(b)
        .filter_map(|(x, y)| {
            y.as_f64()
                .map(|y| (x - y + 180.0).rem_euclid(360.0) - 180.0)
        })
        .filter(|d| d.is_finite())
        .collect();
    let n = d.len() as f64;
    (
        (d.iter().map(|x| x * x).sum::<f64>() / n).sqrt(),
        d.iter().sum::<f64>() / n,
    )
}

/// The racing elbow angles (unfiltered, as kineticstoolkit computes them) against the golden
/// output of `crates/armdyn/dev/ktk_probing/ktk_probing.py`:
/// - armdyn's method (each segment rigid with its cluster, landmarks calibrated in the static
///   trial) computed with kineticstoolkit's own functions: the same angles to 0.17–0.21° RMS
///   (two static windows: armdyn's stillest second, ktk's whole trial);
/// - kineticstoolkit's tutorial: flexion 6.1° RMS, pronation 14.5° RMS (9.4° mean) apart.
///   The tutorial builds both frames from the landmarks of each frame: the lateral
///   epicondyle is its skin marker, which slides 12 mm RMS (25 mm at most) on the upper arm's
///   cluster during the pushes, its upper-arm cluster includes that marker (moving its
///   acromion by 16 mm and its medial epicondyle by 34 mm), and its forearm's long axis
///   runs from the ulnar styloid (ISB), armdyn's from the styloids' midpoint.
#[test]
fn racing_elbow_angles_against_kineticstoolkit() {
    let Some((_dir, out, _)) = racing_probing_run("[processing]\nlowpass_hz = 0", "") else {
        return;
    };
    let golden: serde_json::Value = armdyn_testkit::read_json(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../armdyn/dev/ktk_probing/ktk_probing.json"
    ));
    let g = &golden["elbow"];
    let csv = out.join("kinematics_racing_full.csv");
    let fe = csv_column(&csv, "r_elbow_angle_fe_deg");
    let aa = csv_column(&csv, "r_elbow_angle_aa_deg");
    let rot = csv_column(&csv, "r_elbow_angle_rot_deg");
    let arr = |k: &str| g[k].as_array().unwrap().clone();
    for (ours, key, limit) in [
        (&fe, "flexion_deg_rigid_segments", 0.25),
        (&aa, "carrying_deg_rigid_segments", 0.3),
        (&rot, "pronation_deg_rigid_segments", 0.25),
    ] {
        let (rms, _) = rms_mean_deg(ours, &arr(key));
        eprintln!("{key}: {rms:.3}° RMS");
        assert!(rms < limit, "{key}: {rms:.3}° RMS");
    }
    let (rms, mean) = rms_mean_deg(&fe, &arr("flexion_deg_ktk_probed"));
    eprintln!("flexion against the tutorial: {rms:.2}° RMS, {mean:.2}° mean");
    assert!(
        (5.0..7.5).contains(&rms) && mean.abs() < 1.5,
        "{rms} {mean}"
    );
    let (rms, mean) = rms_mean_deg(&rot, &arr("pronation_deg_ktk_probed"));
    eprintln!("pronation against the tutorial: {rms:.2}° RMS, {mean:.2}° mean");
    assert!(
        (12.0..17.0).contains(&rms) && (7.0..12.0).contains(&mean),
        "{rms} {mean}"
    );
    // The tutorial with its own probed landmarks and with the file's agree (1.1° and 1.0°
    // RMS): the gap above is the method's, not the landmarks'.
    let file: Vec<f64> = arr("flexion_deg_file_landmarks")
        .iter()
        .map(|v| v.as_f64().unwrap_or(f64::NAN))
        .collect();
    let (rms, _) = rms_mean_deg(&file, &arr("flexion_deg_ktk_probed"));
    assert!(rms < 1.5, "{rms}");
}
