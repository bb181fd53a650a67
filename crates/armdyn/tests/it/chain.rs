//! The chain solver (`[kinematics] solver = "chain"`) against the virtual lab's truth.
//!
//! Tolerances: on exact markers (no noise, no filter) the chain's joints are the lab's own
//! (ball shoulder, 2-DoF elbow and wrist with the other angle at its static value), so the
//! angles are recovered to rounding: measured ≤ 1.9e-12°, tolerance 1e-10°; the loads equal
//! the segment-wise fit's to 7e-13 of their peak, tolerance 1e-11.

use armdyn::analyze::{TrialOptions, TrialResult, analyze_data};
use armdyn::config::Solver;
use armdyn::subject::SubjectFile;
use armdyn::synth::{SynthConfig, VirtualLab, virtual_lab};
use std::path::Path;

fn analysed(lab: &VirtualLab, subject: &SubjectFile) -> TrialResult {
    crate::common::analysed(lab, subject, &TrialOptions::default())
}

/// The virtual lab's smooth movement (every joint moves; the elbow's carrying angle and the
/// wrist's axial rotation stay put, as the chain's default joints assume).
fn movement(noise_mm: f64, soft_tissue_mm: f64) -> SynthConfig {
    let mut c: SynthConfig = toml::from_str(&format!(
        r#"
iro_deg = 30
duration_s = 6.0
marker_noise_mm = {noise_mm}
[shoulder]
fe = {{ kind = "minimum-jerk", from_deg = 0, to_deg = 150, duration_s = 2, start_s = 1, return_s = 3.5 }}
aa = {{ kind = "minimum-jerk", from_deg = 0, to_deg = -20, duration_s = 2, start_s = 1.2 }}
[elbow]
fe = {{ kind = "minimum-jerk", from_deg = 10, to_deg = 90, duration_s = 1.5, start_s = 1, return_s = 3 }}
rot = {{ kind = "minimum-jerk", from_deg = 0, to_deg = 60, duration_s = 2, start_s = 1 }}
[wrist]
fe = {{ kind = "minimum-jerk", from_deg = 0, to_deg = 30, duration_s = 1, start_s = 2, return_s = 3.5 }}
aa = {{ kind = "constant", value_deg = 10 }}
[thorax]
tilt_deg = [5.0, -3.0, 20.0]
sway_deg = [3.0, 2.0, 4.0]
"#
    ))
    .unwrap();
    if soft_tissue_mm > 0.0 {
        c.soft_tissue = Some(armdyn::synth::SoftTissue {
            amplitude_mm: soft_tissue_mm,
        });
    }
    c
}

fn subject(lab: &VirtualLab, solver: Solver, lowpass_hz: f64) -> SubjectFile {
    let mut s = lab.subject.clone();
    s.processing.lowpass_hz = lowpass_hz;
    s.kinematics.solver = solver;
    s
}

#[test]
fn the_chain_recovers_exact_markers() {
    let lab = virtual_lab(&movement(0.0, 0.0), Path::new("<test>")).unwrap();
    let r = analysed(&lab, &subject(&lab, Solver::Chain, 0.0));
    let (a, _) = crate::common::truth_errors(&lab, &r);
    eprintln!("chain on exact markers: angles {a:?}°");
    assert!(a.iter().flatten().all(|e| *e < 1e-10), "{a:?}");
    // The loads are the segment-wise fit's (both exact; the sensor's noise is in both).
    let seg = analysed(&lab, &subject(&lab, Solver::Segments, 0.0));
    for joint in armdyn::model::Joint::LOADED {
        let (c, s) = (
            r.arms[0].loads.joint(joint).unwrap(),
            seg.arms[0].loads.joint(joint).unwrap(),
        );
        let peak = s.lab.moment.iter().fold(0.0f64, |m, v| m.max(v.norm()));
        let worst = c
            .lab
            .moment
            .iter()
            .zip(&s.lab.moment)
            .map(|(a, b)| (a - b).norm())
            .fold(0.0f64, f64::max);
        eprintln!(
            "{joint:?}: chain vs segments moment {:.1e} of peak",
            worst / peak
        );
        // Measured 5.2e-13, 9.2e-13, 1.9e-12 (wrist, elbow, shoulder): the solver's last
        // step is a fresh Gauss–Newton one, quadratic on exact markers.
        assert!(worst < 1e-11 * peak, "{joint:?}: {worst} of {peak}");
    }
}

#[test]
fn the_chain_against_skin_motion() {
    let lab = virtual_lab(&movement(0.0, 10.0), Path::new("<test>")).unwrap();
    let names = ["shoulder", "elbow", "wrist"];
    let mut rows = Vec::new();
    for solver in [Solver::Segments, Solver::Chain] {
        let r = analysed(&lab, &subject(&lab, solver, 6.0));
        let (a, l) = crate::common::truth_errors(&lab, &r);
        for j in 0..3 {
            eprintln!(
                "{solver:?}, 10 mm skin motion, {} fe/aa/rot RMS error {:.2?}°",
                names[j], a[j]
            );
        }
        eprintln!("{solver:?}: shoulder/elbow moment RMS error {l:.2?} % of peak");
        rows.push((a, l, r));
    }
    let (seg, chain) = (&rows[0], &rows[1]);
    // The chain's carrying angle is its static value in every frame, by construction.
    let aa: Vec<f64> = chain.2.arms[0].elbow.angles.iter().map(|a| a[1]).collect();
    let spread =
        aa.iter().fold(f64::MIN, |m, v| m.max(*v)) - aa.iter().fold(f64::MAX, |m, v| m.min(*v));
    assert!(spread.to_degrees() < 1e-9, "carrying angle spread {spread}");
    // The joint gaps of the quality summary: none in the chain, the skin's in the segments'.
    let gaps = |r: &TrialResult| -> Vec<(String, f64)> {
        r.arms[0]
            .quality
            .iter()
            .filter_map(|q| q.joint_gap.as_ref().map(|g| (g.joint.clone(), g.max_mm)))
            .collect()
    };
    eprintln!(
        "joint gaps, max mm: segments {:?}, chain {:?}",
        gaps(&seg.2),
        gaps(&chain.2)
    );
    assert_eq!(gaps(&chain.2).len(), 3);
    assert!(gaps(&chain.2).iter().all(|(_, g)| *g < 1e-9));
    assert!(gaps(&seg.2).iter().any(|(j, g)| j == "elbow" && *g > 1.0));
    // Every marker has its residual.
    for q in &chain.2.arms[0].quality {
        assert_eq!(q.marker_residuals.len(), q.markers.len(), "{}", q.segment);
    }
    // The joint models keep the skin's slide out of the elbow's carrying angle and pronation.
    assert!(
        chain.0[1][1] < seg.0[1][1],
        "{:?} {:?}",
        chain.0[1],
        seg.0[1]
    );
}

#[test]
fn the_chains_settings_are_checked() {
    let lab = virtual_lab(&movement(0.0, 0.0), Path::new("<test>")).unwrap();
    let base = toml::to_string(&lab.subject).unwrap();
    let read = |extra: &str| {
        SubjectFile::from_toml(&format!("{base}\n{extra}"), Path::new("s.toml"))
            .map(|_| ())
            .map_err(|e| e.to_string())
    };
    assert!(read("[kinematics]\nsolver = \"chain\"\nhuber_mm = 0").is_ok());
    for (extra, key, what) in [
        (
            "[kinematics]\nhuber_mm = 5",
            "kinematics.solver",
            "solver = \"chain\"",
        ),
        (
            "[kinematics]\nsolver = \"chain\"\nhuber_mm = -1",
            "kinematics.huber_mm",
            "-1 mm",
        ),
        (
            "[kinematics]\nsolver = \"chain\"\n[kinematics.joints]\nelbow = [\"fe\", \"fe\"]",
            "kinematics.joints.elbow",
            "listed twice",
        ),
        (
            "[kinematics]\nsolver = \"chain\"\n[kinematics.weights]\nREL = -2",
            "kinematics.weights.REL",
            "≥ 0",
        ),
        (
            "[kinematics]\nsolver = \"kalman\"",
            "kalman",
            "`segments` or `chain`",
        ),
    ] {
        let e = read(extra).unwrap_err();
        assert!(e.contains(key) && e.contains(what), "{extra}: {e}");
    }
}

#[test]
fn a_joint_without_equations_is_named() {
    // A hand with one marker in the trial and a 3-DoF wrist: the rotation about the line
    // from the wrist centre to that marker has no equation.
    let lab = virtual_lab(&movement(0.0, 0.0), Path::new("<test>")).unwrap();
    let mut s = subject(&lab, Solver::Chain, 0.0);
    s.kinematics.joints.wrist = vec![
        armdyn::config::Dof::Fe,
        armdyn::config::Dof::Aa,
        armdyn::config::Dof::Rot,
    ];
    let mut dynamic = lab.dynamic_markers.clone();
    // Keep one hand marker: the hand's three rotations have 3 equations, one of them (about
    // the line from the wrist centre to that marker) none.
    let model = crate::common::calibrated(&s, &lab.static_markers).unwrap();
    let hand = model.calibrations[0].hand.as_ref().unwrap();
    let keep = hand
        .markers
        .iter()
        .find(|m| m.starts_with("RHA"))
        .unwrap()
        .clone();
    for name in &hand.markers {
        if *name == keep {
            continue;
        }
        if let Some(i) = dynamic.find(name, &s.labels) {
            dynamic.labels[i] = format!("unused{i}");
        }
    }
    let e = analyze_data(&model, &dynamic, &lab.analogs, &TrialOptions::default())
        .map(|_| ())
        .unwrap_err()
        .to_string();
    eprintln!("{e}");
    assert!(
        e.contains("leave 1 degree of freedom without an equation, in: wrist rotation"),
        "{e}"
    );
}

/// The virtual-lab case of the OpenSim comparison (`dev/opensim_ik/virtual_lab/`): 2 s of
/// the movement with 0.5 mm marker noise and 5 mm skin motion, so that no pose fits exactly
/// and both solvers must find the same minimiser.
fn opensim_case() -> VirtualLab {
    let mut cfg = movement(0.5, 5.0);
    cfg.duration_s = 2.0;
    virtual_lab(&cfg, Path::new("<test>")).unwrap()
}

fn opensim_dir() -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("dev/opensim_ik/virtual_lab")
}

/// Writes the OpenSim comparison's inputs: `chain.json` (armdyn's chain of the virtual lab's
/// calibration, least squares), `markers.trc` and `weights.json`. Run with
/// `cargo test -p armdyn --test it chain::export_the_virtual_lab_chain -- --ignored`, then
/// `dev/opensim_ik/chain_to_osim.py` and `dev/opensim_ik/opensim_ik.py virtual_lab`.
#[test]
#[ignore = "writes the dev inputs of the OpenSim comparison"]
fn export_the_virtual_lab_chain() {
    let lab = opensim_case();
    let mut s = subject(&lab, Solver::Chain, 0.0);
    s.kinematics.huber_mm = 0.0;
    let model = crate::common::calibrated(&s, &lab.static_markers).unwrap();
    let (chain, state) = armdyn::kinematics::tracking::calibrated_chain(
        &model.calibrations[0],
        &lab.static_markers,
        &s.kinematics,
    );
    let dir = opensim_dir();
    std::fs::create_dir_all(&dir).unwrap();
    let mut json = chain.to_json();
    json["state"] = serde_json::json!({
        "q": state.q,
        "balls_zxy": state.balls.iter().map(|b| {
            armdyn::rotation::Sequence::ZXY.decompose(&b.to_rotation_matrix().into_inner()).angles
        }).collect::<Vec<_>>(),
    });
    std::fs::write(
        dir.join("chain.json"),
        serde_json::to_string_pretty(&json).unwrap(),
    )
    .unwrap();
    // The landmarks of the static trial are not in the dynamic one: the model keeps them,
    // the trial file has the others.
    let (used, labels): (Vec<usize>, Vec<String>) = chain
        .markers
        .iter()
        .filter_map(|m| {
            Some((
                lab.dynamic_markers.find(&m.name, &s.labels)?,
                m.name.clone(),
            ))
        })
        .unzip();
    let positions: Vec<Vec<nalgebra::Vector3<f64>>> = used
        .iter()
        .map(|&i| lab.dynamic_markers.positions[i].clone())
        .collect();
    let trc = dir.join("markers.trc");
    armdyn_testkit::write_trc(&trc, lab.dynamic_markers.rate_hz, &labels, &positions);
    // OpenSim's TRC reader wants the three Orig… keys of the header too.
    let text = std::fs::read_to_string(&trc).unwrap();
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    let n = positions[0].len();
    lines[1] += "\tOrigDataRate\tOrigDataStartFrame\tOrigNumFrames";
    lines[2] += &format!("\t{}\t1\t{n}", lab.dynamic_markers.rate_hz);
    std::fs::write(&trc, lines.join("\n") + "\n").unwrap();
    let weights: serde_json::Map<String, serde_json::Value> = labels
        .iter()
        .map(|l| (l.clone(), serde_json::json!(1.0)))
        .collect();
    std::fs::write(
        dir.join("weights.json"),
        serde_json::to_string_pretty(&weights).unwrap(),
    )
    .unwrap();
}

/// armdyn's chain against OpenSim 4.6's inverse kinematics on the same model (armdyn's chain
/// of the virtual lab, built in OpenSim by `dev/opensim_ik/chain_to_osim.py`), the same markers
/// (`markers.trc`, read here by armdyn's TRC reader) and the same weights, both least squares:
/// both minimise the same cost, so the segments' poses agree to the solvers' tolerances
/// (OpenSim's accuracy 1e-8: the script's gradient check finds its solutions within ~2e-7 of
/// the minimiser). Measured over the 201 frames: orientations 1.0–2.1e-5° RMS, at most
/// 2.5e-4°; origins at most 4e-4 mm.
#[test]
fn the_chain_is_opensims_inverse_kinematics() {
    let dir = opensim_dir();
    let golden: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("ik.json")).unwrap()).unwrap();
    let lab = opensim_case();
    let mut s = subject(&lab, Solver::Chain, 0.0);
    s.kinematics.huber_mm = 0.0;
    let model = crate::common::calibrated(&s, &lab.static_markers).unwrap();
    let markers =
        armdyn::kinematics::markers::MarkerData::read(&dir.join("markers.trc"), None).unwrap();
    let opts = TrialOptions {
        keep_poses: true,
        ..Default::default()
    };
    let r = analyze_data(&model, &markers, &lab.analogs, &opts).unwrap();
    let poses = r.arms[0].poses.as_ref().unwrap();
    let frames = golden["frames"].as_array().unwrap();
    assert_eq!(frames.len(), poses.frame_count);
    let m3 = |v: &serde_json::Value| nalgebra::Matrix3::from_fn(|i, j| v[i][j].as_f64().unwrap());
    let v3 = |v: &serde_json::Value| nalgebra::Vector3::from_fn(|i, _| v[i].as_f64().unwrap());
    let mut worst = Vec::new();
    for (name, t) in [
        ("thorax", poses.thorax.as_ref().unwrap()),
        ("upper_arm", &poses.upper_arm),
        ("forearm", &poses.forearm),
        ("hand", poses.hand.as_ref().unwrap()),
    ] {
        let (mut sq, mut max_deg, mut max_mm) = (0.0, 0.0f64, 0.0f64);
        for (k, f) in frames.iter().enumerate() {
            let b = &f["bodies"][name];
            let d = t.rotation[k].transpose() * m3(&b["rotation"]);
            let angle = ((d.trace() - 1.0) / 2.0)
                .clamp(-1.0, 1.0)
                .acos()
                .to_degrees();
            sq += angle * angle;
            max_deg = max_deg.max(angle);
            max_mm = max_mm.max(1000.0 * (t.origin[k] - v3(&b["origin"])).norm());
        }
        let rms = (sq / frames.len() as f64).sqrt();
        eprintln!(
            "{name}: orientation vs OpenSim RMS {rms:.2e}°, max {max_deg:.2e}°; origin max {max_mm:.2e} mm"
        );
        worst.push((name, rms, max_mm));
    }
    for (name, rms, mm) in worst {
        // Measured: ≤ 2.1e-5° RMS (the issue asks ≤ 0.05°), origins ≤ 4e-4 mm.
        assert!(rms < 1e-4 && mm < 1e-3, "{name}: {rms}° RMS, {mm} mm");
    }
}
