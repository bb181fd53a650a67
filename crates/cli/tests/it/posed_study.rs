//! Studies with posed subjects (subject files with `[poses]` or Plug-in Gait: no static
//! trial, the model posed from each subject's first trial), run with the real binary:
//!
//! - kineticstoolkit's tennis serve (Plug-in Gait upper body, the measurements of
//!   tests/it/plug_in_gait.rs) and its `_nan` variant as two subjects, their right arms one group
//!   and two virtual-lab marker subjects the other: `armdyn study` writes the curves, the SPM
//!   of both tests,
//!   the report with its 3-D view; a subject's curve is the mean of its repetitions cut from
//!   the single-trial `armdyn analyze` output of the same trial (to the CSV's f32 rounding),
//!   and a group's curve the mean of its subjects';
//! - the refusals: a `static` for a posed subject, none for a marker subject, the study's
//!   `uncertainty` with a posed subject (`study` and `analyze --study`), each naming the study
//!   file and the key, nothing written;
//! - `analyze --study` applies the study's `uncertainty` per trial (virtual-lab marker
//!   subjects): its bands are those of `armdyn analyze --uncertainty N --uncertainty-seed S`
//!   on the same trial, byte for byte.
//!
//! The real-data tests are skipped, with a message, without the shared data.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use crate::common::{analyze_lab, armdyn, assert_user_error, synth};
use armdyn_testkit::{data, s, stderr, stdout};

/// The tennis serve's subject file as `armdyn init` proposes it, the measurements filled in.
fn pig_subject(id: &str) -> String {
    format!(
        "id = \"{id}\"\nmass_kg = 75.0\nheight_m = 1.8\nsex = \"male\"\nsides = [\"r\", \"l\"]\n\
         preset = \"plug-in-gait-upper\"\n[plug_in_gait]\nmarker_diameter_mm = 14.0\n\
         r_shoulder_offset_mm = 50.0\nr_elbow_width_mm = 75.0\nr_wrist_width_mm = 55.0\n\
         r_hand_thickness_mm = 30.0\nl_shoulder_offset_mm = 50.0\nl_elbow_width_mm = 75.0\n\
         l_wrist_width_mm = 55.0\nl_hand_thickness_mm = 30.0\n"
    )
}

/// One study entry.
fn entry(subject: &str, static_trial: Option<&str>, side: &str, trial: &Path) -> String {
    format!(
        "[[groups.subjects]]\nsubject = \"{subject}\"\n{}side = \"{side}\"\ntrials = [\"{}\"]\n",
        static_trial.map_or(String::new(), |st| format!("static = \"{st}\"\n")),
        trial.display()
    )
}

/// A virtual-lab marker subject `d/<id>/` (static and dynamic trials, subject.toml): its right
/// shoulder flexes 0–80° with a period of 1.5 s, one complete repetition in 3.2 s.
fn virtual_lab(d: &Path, id: &str) -> PathBuf {
    let cfg = d.join(format!("{id}.synth.toml"));
    std::fs::write(
        &cfg,
        format!(
            "duration_s = 3.2\n[subject]\nid = \"{id}\"\nmass_kg = 30\nheight_m = 1.35\n\
             sex = \"male\"\nsides = [\"r\"]\n[shoulder]\n\
             fe = {{ kind = \"sine\", offset_deg = 40, amplitude_deg = 40, period_s = 1.5 }}\n"
        ),
    )
    .unwrap();
    let lab = d.join(id);
    synth(&cfg, &lab);
    lab
}

/// A CSV as its header and rows of cells.
fn read_csv(p: &Path) -> (Vec<String>, Vec<Vec<String>>) {
    let mut r = csv::Reader::from_path(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
    let h = r.headers().unwrap().iter().map(String::from).collect();
    let rows = r
        .records()
        .map(|x| x.unwrap().iter().map(String::from).collect())
        .collect();
    (h, rows)
}

fn num(s: &str) -> f64 {
    s.parse().unwrap_or(f64::NAN)
}

/// Linear time normalisation to 101 nodes (armdyn_stats::time_normalise).
fn normalise(x: &[f64]) -> Vec<f64> {
    let last = (x.len() - 1) as f64;
    (0..101)
        .map(|i| {
            let pos = i as f64 * last / 100.0;
            let lo = pos.floor() as usize;
            let f = pos - lo as f64;
            if f == 0.0 || lo == x.len() - 1 {
                x[lo]
            } else {
                x[lo] + f * (x[lo + 1] - x[lo])
            }
        })
        .collect()
}

/// `(group, subject, variable)` → the 101 node means of subject_curves.csv, or
/// `(group, "", variable)` of group_curves.csv.
fn curves(out: &Path) -> HashMap<(String, String, String), Vec<f64>> {
    let mut m: HashMap<(String, String, String), Vec<f64>> = HashMap::new();
    let (_, rows) = read_csv(&out.join("subject_curves.csv"));
    for r in rows {
        m.entry((r[0].clone(), r[1].clone(), r[2].clone()))
            .or_default()
            .push(num(&r[4]));
    }
    let (_, rows) = read_csv(&out.join("group_curves.csv"));
    for r in rows {
        m.entry((r[0].clone(), String::new(), r[1].clone()))
            .or_default()
            .push(num(&r[3]));
    }
    m
}

#[test]
fn a_study_of_plug_in_gait_subjects() {
    let (Some(serve), Some(nan)) = (
        data("kineticstoolkit/kinematics_tennis_serve.c3d"),
        data("kineticstoolkit/kinematics_tennis_serve_nan.c3d"),
    ) else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::write(d.join("d1.toml"), pig_subject("D1")).unwrap();
    std::fs::write(d.join("d2.toml"), pig_subject("D2")).unwrap();
    // The serves' left arms have no complete flexion repetition (the shoulder angle winds
    // through ±180°): the serves are compared with two virtual-lab marker subjects.
    let (m1, m2) = (virtual_lab(d, "M1"), virtual_lab(d, "M2"));
    let study = d.join("study.toml");
    std::fs::write(
        &study,
        format!(
            "title = \"serves\"\n[[groups]]\nname = \"lab\"\n{}{}[[groups]]\nname = \"serves\"\n{}{}",
            entry("M1/subject.toml", Some("M1/static.c3d"), "r", &m1.join("dynamic.c3d")),
            entry("M2/subject.toml", Some("M2/static.c3d"), "r", &m2.join("dynamic.c3d")),
            entry("d1.toml", None, "r", &serve),
            entry("d2.toml", None, "r", &nan),
        ),
    )
    .unwrap();
    let out = d.join("out");
    let o = armdyn(&["study", s(&study), "--out", s(&out)]);
    assert!(o.status.success(), "{}", stderr(&o));
    let err = stderr(&o);
    // The models are posed (the warnings say from what, merged over the subjects they concern).
    assert!(
        err.contains("r segments posed from Plug-in Gait")
            && err.contains("subjects or trials: D1, D2)"),
        "{err}"
    );
    for f in [
        "report.html",
        "group_curves.csv",
        "subject_curves.csv",
        "peaks.csv",
        "peak_summary.csv",
        "spm.json",
    ] {
        assert!(out.join(f).is_file(), "{f}");
    }
    // Both tests of every compared variable are computed (2 vs 2 subjects).
    let spm: serde_json::Value = armdyn_testkit::read_json(out.join("spm.json"));
    assert_eq!(spm["contrast"], "serves minus lab");
    let tests = spm["tests"].as_array().unwrap();
    assert_eq!(tests.len(), 9);
    for t in tests {
        assert!(
            t["rft"].is_object() && t["permutation"].is_object() && t["error"].is_null(),
            "{t}"
        );
    }
    // The 3-D view: the first subject of each group.
    let html = std::fs::read_to_string(out.join("report.html")).unwrap();
    assert!(
        html.contains("lab: M1 (right arm, dynamic)")
            && html.contains("serves: D1 (right arm, kinematics_tennis_serve)"),
        "the 3-D view's captions"
    );
    // D1's right arm: its curves are the mean of its repetitions (peaks.csv gives their
    // times) cut from the single-trial analysis of the same trial.
    let (_, peaks) = read_csv(&out.join("peaks.csv"));
    let reps: Vec<(f64, f64)> = peaks
        .iter()
        .filter(|r| r[0] == "serves" && r[1] == "D1" && r[6] == "shoulder_angle_fe_deg")
        .map(|r| (num(&r[4]), num(&r[5])))
        .collect();
    assert_eq!(reps.len(), 4, "the four serves: {reps:?}");
    let single = d.join("single");
    let o = armdyn(&[
        "analyze",
        "--subject",
        s(&d.join("d1.toml")),
        s(&serve),
        "--out",
        s(&single),
        "--no-report",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let (h, rows) = read_csv(&single.join("kinematics_tennis_serve.csv"));
    let col = |name: &str| -> Vec<f64> {
        let i = h.iter().position(|c| c == name).unwrap();
        rows.iter().map(|r| num(&r[i])).collect()
    };
    let time = col("time_s");
    let c = curves(&out);
    let mut worst: f64 = 0.0;
    for var in [
        "shoulder_angle_fe_deg",
        "shoulder_moment_fe_Nm",
        "elbow_force_fe_N",
    ] {
        let x = col(&format!("r_{var}"));
        let mut mean = vec![0.0; 101];
        for &(t0, t1) in &reps {
            let seg: Vec<f64> = time
                .iter()
                .zip(&x)
                .filter(|(t, _)| **t >= t0 - 1e-9 && **t <= t1 + 1e-9)
                .map(|(_, v)| *v)
                .collect();
            for (m, v) in mean.iter_mut().zip(normalise(&seg)) {
                *m += v / reps.len() as f64;
            }
        }
        let study = &c[&("serves".into(), "D1".into(), var.into())];
        let scale = mean.iter().fold(1.0_f64, |a, v| a.max(v.abs()));
        for (a, b) in study.iter().zip(&mean) {
            let e = (a - b).abs() / scale;
            worst = worst.max(e);
            assert!(e < 1e-6, "{var}: study {a}, single trial {b}");
        }
        // The group's curve is its two subjects' mean.
        let (d1, d2) = (
            &c[&("serves".into(), "D1".into(), var.into())],
            &c[&("serves".into(), "D2".into(), var.into())],
        );
        let g = &c[&("serves".into(), String::new(), var.into())];
        for i in 0..101 {
            let want = (d1[i] + d2[i]) / 2.0;
            assert!(
                (g[i] - want).abs() <= 1e-12 * scale,
                "{var} node {i}: {} vs {want}",
                g[i]
            );
        }
    }
    // f32 cells of the trial CSV: measured 6e-8 of the curve's range.
    eprintln!("largest relative difference to the single-trial analysis: {worst:.1e}");
    // The same study file through `analyze --study`: every subject's trials, posed too.
    let batch = d.join("batch");
    let o = armdyn(&["analyze", "--study", s(&study), "--out", s(&batch)]);
    assert!(o.status.success(), "{}", stderr(&o));
    for f in [
        "D1/kinematics_tennis_serve.csv",
        "D1/kinematics_tennis_serve.html",
        "D2/kinematics_tennis_serve_nan.json",
    ] {
        assert!(batch.join(f).is_file(), "{f}");
    }
    assert_eq!(
        std::fs::read(batch.join("D1/kinematics_tennis_serve.csv")).unwrap(),
        std::fs::read(single.join("kinematics_tennis_serve.csv")).unwrap(),
        "analyze --study writes what analyze writes"
    );
}

/// A `static` for a posed subject, none for a marker subject, and the study's Monte Carlo
/// draws with a posed subject: each refused before anything is written, naming the study
/// file and the key.
#[test]
fn posed_and_marker_subjects_are_refused_what_they_cannot_have() {
    let Some(serve) = data("kineticstoolkit/kinematics_tennis_serve.c3d") else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::write(d.join("d1.toml"), pig_subject("D1")).unwrap();
    let lab = virtual_lab(d, "M1");
    let out = d.join("out");
    let run = |name: &str, head: &str, entries: &str| {
        let f = d.join(name);
        std::fs::write(&f, format!("{head}[[groups]]\nname = \"a\"\n{entries}")).unwrap();
        (
            armdyn(&["study", s(&f), "--out", s(&out)]),
            armdyn(&["analyze", "--study", s(&f), "--out", s(&out)]),
        )
    };
    let (a, b) = run(
        "given.toml",
        "",
        &entry("d1.toml", Some("M1/static.c3d"), "r", &serve),
    );
    for o in [&a, &b] {
        assert_user_error(
            o,
            &[
                "given.toml",
                "groups[0].subjects[0].static",
                "d1.toml has [plug_in_gait]",
                "no static trial to give",
            ],
        );
    }
    let (a, b) = run(
        "missing.toml",
        "",
        &entry("M1/subject.toml", None, "r", &lab.join("dynamic.c3d")),
    );
    for o in [&a, &b] {
        assert_user_error(
            o,
            &[
                "missing.toml",
                "groups[0].subjects[0].static",
                "missing",
                "neither [poses] nor [plug_in_gait]",
            ],
        );
    }
    // A marker subject beside a posed one: the draws are refused for the posed one.
    let both = format!(
        "{}{}",
        entry(
            "M1/subject.toml",
            Some("M1/static.c3d"),
            "r",
            &lab.join("dynamic.c3d")
        ),
        entry("d1.toml", None, "r", &serve)
    );
    let (a, b) = run("mc.toml", "uncertainty = 5\n", &both);
    for o in [&a, &b] {
        assert_user_error(
            o,
            &[
                "mc.toml",
                "uncertainty",
                "groups[0].subjects[1]",
                "d1.toml",
                "static calibration",
            ],
        );
    }
    assert!(!out.exists(), "nothing written");
    // Without the draws the same cohort runs (one group: described).
    let (a, b) = run("ok.toml", "", &both);
    assert!(b.status.success(), "{}", stderr(&b));
    // The virtual lab's trial has its repetitions; the serve's right arm too.
    assert!(a.status.success(), "{}", stderr(&a));
}

/// `analyze --study` with the study file's `uncertainty`: every trial gets the bands of
/// `armdyn analyze --uncertainty N --uncertainty-seed S`, byte for byte; `draws = 0` with
/// draws per source alone, which have no per-trial meaning alone, is refused.
#[test]
fn analyze_study_applies_the_study_uncertainty_per_trial() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let lab = virtual_lab(d, "M1");
    let study = d.join("study.toml");
    let body = "[[groups]]\nname = \"a\"\n[[groups.subjects]]\nsubject = \"M1/subject.toml\"\n\
                static = \"M1/static.c3d\"\ntrials = [\"M1/dynamic.c3d\"]\n";
    std::fs::write(
        &study,
        format!("[uncertainty]\ndraws = 3\nseed = 7\n{body}"),
    )
    .unwrap();
    let out = d.join("out");
    let o = armdyn(&[
        "analyze",
        "--study",
        s(&study),
        "--out",
        s(&out),
        "--no-report",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = stdout(&o);
    assert!(
        text.contains("3 Monte Carlo draws (seed 7, 20 per source alone)"),
        "{text}"
    );
    let single = d.join("single");
    let o = analyze_lab(
        &lab,
        &single,
        &[
            "--no-report",
            "--uncertainty",
            "3",
            "--uncertainty-seed",
            "7",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    for f in ["dynamic_mc.csv", "dynamic_mc.json"] {
        let a: PathBuf = out.join("M1").join(f);
        assert_eq!(
            std::fs::read(&a).unwrap(),
            std::fs::read(single.join(f)).unwrap(),
            "{f}"
        );
    }
    // Only the listed sources vary: the BSP alone.
    std::fs::write(
        &study,
        format!("[uncertainty]\ndraws = 3\nsources = [\"bsp\"]\n{body}"),
    )
    .unwrap();
    let out2 = d.join("out2");
    let o = armdyn(&[
        "analyze",
        "--study",
        s(&study),
        "--out",
        s(&out2),
        "--no-report",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let j: serde_json::Value = armdyn_testkit::read_json(out2.join("M1/dynamic_mc.json"));
    let j = j.to_string();
    assert!(
        j.contains("\"bsp\"") && !j.contains("\"marker-noise\""),
        "{j}"
    );
    std::fs::write(
        &study,
        format!("[uncertainty]\ndraws = 0\nsource_draws = 5\n{body}"),
    )
    .unwrap();
    let out3 = d.join("out3");
    let o = armdyn(&["analyze", "--study", s(&study), "--out", s(&out3)]);
    assert_user_error(&o, &["study.toml", "uncertainty.draws", "draws > 0"]);
    assert!(!out3.exists());
}
