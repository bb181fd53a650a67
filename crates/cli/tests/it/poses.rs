//! The markerless recording (Theia3D, `ezc3d-testfiles/C3DRotationExample.c3d`: no markers,
//! 4×4 segment poses in its ROTATION group) run as a user would: the subject file of
//! docs/guide.md §7 (its `[poses]` table), then `armdyn analyze` without a static trial. Skipped, with a message,
//! where the data are absent.
//!
//! Checked:
//! - the joint angles equal, to 5e-5°, those computed independently from the relative
//!   rotation matrices by `crates/armdyn/dev/theia_poses/angles.py` (ezc3d, the conventions
//!   of docs/conventions.md §2.1, no filter); measured: 1.0e-5° at most (f32 poses refitted);
//! - Theia3D's joints have two degrees of freedom at the elbow (flexion, pronation) and at the
//!   wrist (flexion, deviation): the elbow's ISB adduction and the wrist's axial rotation are
//!   then zero (within 3° and 0.5°; measured 2.4° and 0.1°);
//! - physiological ranges (below), no angle spike on the right arm; on the left, the input's
//!   own flips of the upper arm pose (38–54° between two frames, found by the dev script) are
//!   named as load spikes, each within 12 frames of one, and nothing else is;
//! - the warnings the data deserve: no sensor (loads of gravity and inertia only), the frames
//!   without a pose at the trial's edges left empty;
//! - gravity alone in the mean: with nothing on the hands, each joint's mean force is the
//!   weight of the segments below it (de Leva 1996 male fractions of 75 kg), within 2 %
//!   (measured ≤ 1.2 %, the right wrist: the mean acceleration over 4 s is not quite zero).

use std::path::{Path, PathBuf};

use crate::common;
use armdyn_testkit::{column, data, read_csv, stderr, stdout};
use common::armdyn;

const FILE: &str = "ezc3d-testfiles/C3DRotationExample.c3d";
const GOLDEN: &str = include_str!("../../../armdyn/dev/theia_poses/angles.json");

use common::guide_poses_subject as subject_file;

fn run(dir: &Path, subject: &str, extra: &[&str]) -> (std::process::Output, PathBuf) {
    let trial = data(FILE).unwrap();
    let s = dir.join("subject.toml");
    std::fs::write(&s, subject).unwrap();
    let out = dir.join("out");
    let mut args = vec![
        "analyze",
        "--subject",
        s.to_str().unwrap(),
        trial.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--no-report",
    ];
    args.extend_from_slice(extra);
    let o = armdyn(&args);
    (o, out.join("C3DRotationExample"))
}

fn warnings(stem: &Path) -> Vec<serde_json::Value> {
    let v: serde_json::Value = armdyn_testkit::read_json(stem.with_extension("json"));
    v["warnings"].as_array().unwrap().clone()
}

fn finite(v: &[f64]) -> impl Iterator<Item = f64> + '_ {
    v.iter().copied().filter(|x| x.is_finite())
}

#[test]
fn angles_equal_the_independent_computation_from_the_poses() {
    if data(FILE).is_none() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let raw = subject_file().replace("[poses]", "[processing]\nlowpass_hz = 0.0\n\n[poses]");
    let (o, stem) = run(dir.path(), &raw, &[]);
    assert!(o.status.success(), "{}", stderr(&o));
    let (h, rows) = read_csv(&stem.with_extension("csv"));
    let g: serde_json::Value = serde_json::from_str(GOLDEN).unwrap();
    let mut worst: f64 = 0.0;
    let mut compared = 0;
    for (name, want) in g["angles"].as_object().unwrap() {
        let got = column(&h, &rows, name);
        let want = want.as_array().unwrap();
        assert_eq!(got.len(), want.len(), "{name}");
        for (k, (a, b)) in got.iter().zip(want).enumerate() {
            match b.as_f64() {
                None => assert!(a.is_nan(), "{name} frame {k}: {a}, no pose there"),
                Some(b) => {
                    let d = ((a - b + 180.0).rem_euclid(360.0) - 180.0).abs();
                    assert!(d <= 5e-5, "{name} frame {k}: {a} vs {b}");
                    worst = worst.max(d);
                    compared += 1;
                }
            }
        }
    }
    assert_eq!(compared, 24 * 337);
    eprintln!("largest angle difference from the dev script: {worst:.2e}°");
    // The lengths the model took are the dev script's.
    let e = stderr(&o);
    for (side, key) in [("r", "r_upper_arm"), ("l", "l_upper_arm")] {
        let l = g["lengths_m"][key].as_f64().unwrap();
        assert!(
            e.contains(&format!("{side} segments posed"))
                && e.contains(&format!("upper arm {l:.3} m")),
            "{key} {l}: {e}"
        );
    }
}

#[test]
fn the_markerless_trial_gives_physiological_angles_and_gravity_loads() {
    if data(FILE).is_none() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let (o, stem) = run(dir.path(), &subject_file(), &[]);
    let e = stderr(&o);
    assert!(o.status.success(), "{e}");
    let (h, rows) = read_csv(&stem.with_extension("csv"));
    assert_eq!(rows.len(), 340);
    // Physiological ranges, degrees (ZXY for the glenohumeral, elbow and wrist joints, YXZ
    // for the sternoclavicular; docs/conventions.md §4), both arms, every posed frame.
    let ranges: [(&str, f64, f64); 12] = [
        ("sc_angle_fe", -30.0, 30.0),
        ("sc_angle_aa", -10.0, 45.0),
        ("sc_angle_rot", -45.0, 45.0),
        ("shoulder_angle_fe", -60.0, 180.0),
        ("shoulder_angle_aa", -120.0, 30.0),
        ("shoulder_angle_rot", -90.0, 110.0),
        ("elbow_angle_fe", -10.0, 150.0),
        ("elbow_angle_aa", -3.0, 3.0),
        ("elbow_angle_rot", -10.0, 180.0),
        ("wrist_angle_fe", -80.0, 80.0),
        ("wrist_angle_aa", -40.0, 30.0),
        ("wrist_angle_rot", -0.5, 0.5),
    ];
    for side in ["r", "l"] {
        for (name, lo, hi) in ranges {
            let c = column(&h, &rows, &format!("{side}_{name}_deg"));
            assert_eq!(
                finite(&c).count(),
                337,
                "{side}_{name}: 3 frames have no pose"
            );
            let (min, max) =
                finite(&c).fold((f64::MAX, f64::MIN), |(a, b), x| (a.min(x), b.max(x)));
            eprintln!("{side}_{name}: {min:.1} … {max:.1}°");
            assert!(
                lo <= min && max <= hi,
                "{side}_{name}: {min:.1} … {max:.1}° outside {lo} … {hi}"
            );
        }
    }
    // No spike on the right: at most 4° between frames (340°/s at 85 Hz) once filtered.
    for (name, _, _) in ranges {
        let c = column(&h, &rows, &format!("r_{name}_deg"));
        let step = c
            .windows(2)
            .filter(|w| w[0].is_finite() && w[1].is_finite())
            .map(|w| (w[1] - w[0]).abs())
            .fold(0.0, f64::max);
        assert!(step < 4.0, "r_{name}: a step of {step:.2}°");
    }
    let w = warnings(&stem);
    let kinds: Vec<&str> = w.iter().map(|w| w["kind"].as_str().unwrap()).collect();
    // No sensor: said, once.
    assert_eq!(
        kinds.iter().filter(|k| **k == "sensor").count(),
        1,
        "{kinds:?}"
    );
    assert!(
        e.contains("gravity and of the segments' own inertia only"),
        "{e}"
    );
    // The frames without a pose (first and last two): one warning each, naming the nine
    // segments and poses (they were 18 warnings, one per segment, the thorax once).
    let empty: Vec<&serde_json::Value> =
        w.iter().filter(|w| w["kind"] == "gap-left-empty").collect();
    assert_eq!(empty.len(), 2, "{empty:?}");
    for g in &empty {
        assert_eq!(g["markers"].as_array().unwrap().len(), 9, "{g}");
        let m = g["message"].as_str().unwrap();
        assert!(
            m.starts_with("r thorax, clavicle, upper arm, forearm, hand; l clavicle, upper arm, forearm, hand: poses 'torso_4X4'"),
            "{m}"
        );
    }
    assert!(empty.iter().all(|w| {
        let f = &w["frames"];
        (f["first"] == 1 && f["last"] == 1) || (f["first"] == 339 && f["last"] == 340)
    }));
    // Nothing else but the model's notes and the left arm's spikes.
    let jumps: Vec<usize> =
        serde_json::from_str::<serde_json::Value>(GOLDEN).unwrap()["l_upper_arm_jumps_over_30_deg"]
            .as_array()
            .unwrap()
            .iter()
            .map(|j| j["frame_0based"].as_u64().unwrap() as usize + 1)
            .collect();
    assert_eq!(jumps.len(), 4);
    for x in &w {
        match x["kind"].as_str().unwrap() {
            "sensor" | "gap-left-empty" | "calibration" => {}
            "load-spike" => {
                assert_eq!(x["side"], "l", "{x}");
                // Every frame the message names is near a flip of the input.
                let m = x["message"].as_str().unwrap();
                let frames: Vec<usize> = m
                    .split(['—', ';'])
                    .filter_map(|p| {
                        let p = p.trim();
                        let rest = p.strip_prefix("frames ").or(p.strip_prefix("frame "))?;
                        rest.split(|c: char| !c.is_ascii_digit())
                            .next()?
                            .parse()
                            .ok()
                    })
                    .collect();
                assert!(!frames.is_empty(), "{m}");
                for f in frames {
                    assert!(
                        jumps.iter().any(|j| f.abs_diff(*j) <= 12),
                        "spike at frame {f} far from the input's flips {jumps:?}: {m}"
                    );
                }
            }
            other => panic!("unexpected warning {other}: {x}"),
        }
    }
    assert!(
        kinds.contains(&"load-spike"),
        "the left arm's flips are named: {kinds:?}"
    );
    // Gravity alone, in the mean: the weight of the segments below each joint.
    let g = 9.81;
    let below = [
        ("shoulder", 0.0271 + 0.0162 + 0.0061),
        ("elbow", 0.0162 + 0.0061),
        ("wrist", 0.0061),
    ];
    for side in ["r", "l"] {
        for (joint, fraction) in below {
            let mean: Vec<f64> = ["x", "y", "z"]
                .iter()
                .map(|a| {
                    let c = column(&h, &rows, &format!("{side}_{joint}_force_{a}_N"));
                    finite(&c).sum::<f64>() / finite(&c).count() as f64
                })
                .collect();
            let weight = fraction * 75.0 * g;
            let got = mean.iter().map(|v| v * v).sum::<f64>().sqrt();
            assert!(
                (got - weight).abs() <= 0.02 * weight,
                "{side} {joint}: mean force {got:.3} N, weight below {weight:.3} N"
            );
            // And vertical.
            assert!(mean[2].abs() >= 0.99 * got, "{side} {joint}: {mean:?}");
        }
    }
}

#[test]
fn a_subject_without_poses_needs_a_static_trial_and_a_wrong_label_is_named() {
    if data(FILE).is_none() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let bad = subject_file().replace("\"r_larm_4X4\"", "\"r_forearm_4X4\"");
    let (o, _) = run(dir.path(), &bad, &[]);
    let e = stderr(&o);
    assert!(!o.status.success());
    assert!(
        e.contains("poses.r_forearm")
            && e.contains("no ROTATION signal is labelled 'r_forearm_4X4'")
            && e.contains("r_larm_4X4"),
        "{e}"
    );
    // The wrong axis convention is refused: the elbow is not along the upper arm's −Y.
    let isb = subject_file().replace("axes = \"theia3d\"", "axes = \"isb\"");
    let (o, _) = run(dir.path(), &isb, &[]);
    let e = stderr(&o);
    assert!(!o.status.success());
    assert!(
        e.contains("is not along the long axis") && e.contains("axes = \"isb\""),
        "{e}"
    );
    // Without [poses], --static is needed.
    let markers = subject_file().split("[poses]").next().unwrap().to_string();
    let (o, _) = run(dir.path(), &markers, &[]);
    assert!(!o.status.success());
    assert!(
        stderr(&o).contains("--static: a static trial is required"),
        "{}",
        stderr(&o)
    );
    // With [poses], --static is refused.
    let t = data(FILE).unwrap();
    let (o, _) = run(
        dir.path(),
        &subject_file(),
        &["--static", t.to_str().unwrap()],
    );
    assert!(!o.status.success());
    assert!(stderr(&o).contains("drop --static"), "{}", stderr(&o));
    // Nor does it take frames of a static trial (it used to ignore --static-frames).
    let (o, _) = run(dir.path(), &subject_file(), &["--static-frames", "1:10"]);
    assert!(!o.status.success());
    assert!(
        stderr(&o).contains("--static-frames: ")
            && stderr(&o).contains("no static trial to take frames from"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn the_c3d_summary_lists_the_rotation_segments() {
    let Some(t) = data(FILE) else { return };
    let o = armdyn(&["c3d", t.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let s = stdout(&o);
    assert!(s.contains("Rotations: 21 segments"), "{s}");
    for label in ["torso_4X4", "r_uarm_4X4", "l_hand_4X4", "r_clavicle_4X4"] {
        assert!(s.contains(label), "{label}: {s}");
    }
    let o = armdyn(&["c3d", t.to_str().unwrap(), "--json"]);
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["rotations"]["count"], 21);
    assert_eq!(v["rotations"]["segments"][16]["label"], "r_uarm_4X4");
    assert_eq!(v["rotations"]["segments"][16]["valid_frames"], 337);
}
