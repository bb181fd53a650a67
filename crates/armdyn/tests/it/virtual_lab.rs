//! The virtual lab round trip: synth → analyze recovers the truth.
//!
//! Tolerances: in memory (f64 marker positions, no filter) the angles are recovered to
//! 1e-9° (measured ≤ 2.7e-12°), limited only by floating-point rounding. Through C3D files the positions are
//! stored as float32 millimetres (ulp ≈ 1.2e-4 mm at 1.5 m), which on clusters ~50 mm wide
//! bounds the angle error near 1e-3°. With 0.3 mm marker noise and the default 6 Hz filter the
//! issue's budget is 0.5° RMS per joint.

use armdyn::analyze::{StaticTrial, TrialOptions, analyze_data, analyze_trial, calibrate_subject};
use armdyn::model::Side;
use armdyn::synth::{SynthConfig, virtual_lab};
use std::path::Path;

use crate::common::analysed;

/// Worst absolute and RMS angle error (degrees) per joint [shoulder, elbow, wrist].
fn angle_errors(cfg: &SynthConfig, lowpass: f64, through_files: bool) -> [(f64, f64); 3] {
    let lab = virtual_lab(cfg, Path::new("<test>")).unwrap();
    let mut subject = lab.subject.clone();
    subject.processing.lowpass_hz = lowpass;
    let result = if through_files {
        let dir = armdyn_testkit::temp_path(&format!("vl-{}", cfg.seed));
        let out = armdyn::synth::run(cfg, Path::new("<test>"), &dir).unwrap();
        let model = calibrate_subject(
            &subject,
            &out.subject_toml,
            &StaticTrial::file(&out.static_c3d),
        )
        .unwrap();
        let r = analyze_trial(&model, &out.dynamic_c3d, &TrialOptions::default()).unwrap();
        std::fs::remove_dir_all(&dir).unwrap();
        r
    } else {
        analysed(&lab, &subject, &TrialOptions::default())
    };
    let arm = &result.arms[0];
    let truth = &lab.trial.trajectory.angles;
    let mut out = [(0.0f64, 0.0f64); 3];
    for (j, ours) in [
        arm.shoulder.as_ref().unwrap(),
        &arm.elbow,
        arm.wrist.as_ref().unwrap(),
    ]
    .into_iter()
    .enumerate()
    {
        let (mut worst, mut sq, mut n) = (0.0f64, 0.0, 0usize);
        for (k, t) in truth.iter().enumerate() {
            let t = [t.shoulder, t.elbow, t.wrist][j];
            for (c, tc) in t.iter().enumerate() {
                let e = (ours.angles[k][c] - tc.angle).to_degrees();
                assert!(e.is_finite(), "joint {j} frame {k}: no angle");
                worst = worst.max(e.abs());
                sq += e * e;
                n += 1;
            }
        }
        out[j] = (worst, (sq / n as f64).sqrt());
    }
    out
}

/// A movement whose accelerations are continuous (minimum-jerk transitions, sinusoidal
/// sway), so that sampled data can be differentiated to the truth. (The seed's cosine profile
/// starts with a jump in acceleration, which no finite difference reproduces at that frame.)
fn smooth() -> SynthConfig {
    toml::from_str(
        r#"
iro_deg = 30
duration_s = 6.0
[shoulder]
fe = { kind = "minimum-jerk", from_deg = 0, to_deg = 150, duration_s = 2, start_s = 1, return_s = 3.5 }
aa = { kind = "minimum-jerk", from_deg = 0, to_deg = -20, duration_s = 2, start_s = 1.2 }
[elbow]
fe = { kind = "minimum-jerk", from_deg = 10, to_deg = 90, duration_s = 1.5, start_s = 1, return_s = 3 }
rot = { kind = "minimum-jerk", from_deg = 0, to_deg = 60, duration_s = 2, start_s = 1 }
[wrist]
fe = { kind = "minimum-jerk", from_deg = 0, to_deg = 30, duration_s = 1, start_s = 2, return_s = 3.5 }
aa = { kind = "constant", value_deg = 10 }
[thorax]
tilt_deg = [5.0, -3.0, 20.0]
sway_deg = [3.0, 2.0, 4.0]
"#,
    )
    .unwrap()
}

/// A movement smooth everywhere (sinusoids and one full cosine period sampled from its start),
/// with the sensor exact (no bias, no noise, no rest): the truth the loads must reproduce.
fn analytic() -> SynthConfig {
    toml::from_str(
        r#"
iro_deg = 30
duration_s = 4.0
[shoulder]
fe = { kind = "cosine", from_deg = 0, to_deg = 150, period_s = 4 }
aa = { kind = "sine", offset_deg = -10, amplitude_deg = 10, period_s = 3 }
[elbow]
fe = { kind = "sine", offset_deg = 50, amplitude_deg = 40, period_s = 2.5 }
rot = { kind = "sine", offset_deg = 20, amplitude_deg = 30, period_s = 4 }
[wrist]
fe = { kind = "sine", offset_deg = 10, amplitude_deg = 20, period_s = 2, phase_deg = 45 }
aa = { kind = "constant", value_deg = 10 }
[thorax]
tilt_deg = [5.0, -3.0, 20.0]
sway_deg = [3.0, 2.0, 4.0]
[sensor]
rest_s = 0.0
bias = [0, 0, 0, 0, 0, 0]
force = { kind = "constant", force_N = [4.0, -3.0, 6.0], moment_Nm = [0.1, 0.2, -0.05] }
"#,
    )
    .unwrap()
}

fn moving() -> SynthConfig {
    toml::from_str(
        r#"
iro_deg = 30
marker_noise_mm = 0.0
[elbow]
fe = { kind = "cosine", from_deg = 10, to_deg = 80, period_s = 4, start_s = 1 }
rot = { kind = "constant", value_deg = 20 }
[wrist]
fe = { kind = "cosine", from_deg = 0, to_deg = 30, period_s = 2, start_s = 1 }
aa = { kind = "constant", value_deg = 10 }
[thorax]
tilt_deg = [5.0, -3.0, 20.0]
sway_deg = [3.0, 2.0, 4.0]
"#,
    )
    .unwrap()
}

#[test]
fn noise_free_angles_are_exact_in_memory() {
    for side in [Side::Right, Side::Left] {
        let cfg = SynthConfig { side, ..moving() };
        let e = angle_errors(&cfg, 0.0, false);
        eprintln!("{side:?} in memory, worst/RMS deg: {e:?}");
        for (worst, _) in e {
            assert!(worst < 1e-9, "{e:?}");
        }
    }
}

#[test]
fn noise_free_angles_through_c3d_files() {
    let cfg = SynthConfig {
        label_prefix: "Child01:".into(),
        ..moving()
    };
    let e = angle_errors(&cfg, 0.0, true);
    eprintln!("through C3D (float32 mm), worst/RMS deg: {e:?}");
    for (worst, _) in e {
        assert!(worst < 1e-3, "{e:?}");
    }
}

#[test]
fn noisy_markers_with_the_default_filter_stay_within_half_a_degree() {
    let cfg = SynthConfig {
        marker_noise_mm: 0.3,
        seed: 7,
        ..moving()
    };
    let e = angle_errors(&cfg, 6.0, false);
    eprintln!("0.3 mm noise, 6 Hz filter, worst/RMS deg: {e:?}");
    // Winter's residual analysis suggests a cutoff of the usual order for this movement.
    let lab = virtual_lab(&cfg, Path::new("<test>")).unwrap();
    let r = analysed(&lab, &lab.subject, &TrialOptions::default());
    let fc = r.arms[0].suggested_lowpass_hz.unwrap();
    eprintln!("residual analysis suggests {fc} Hz");
    assert!((1.0..=15.0).contains(&fc), "suggested cutoff {fc} Hz");
    for (_, rms) in e {
        assert!(rms < 0.5, "{e:?}");
    }
}

/// Worst error of every load quantity (lab and anatomical components), relative to the peak
/// magnitude of that quantity at that joint (as in the arm-chain reference test), leaving out
/// `skip` frames at each end of the trial.
fn load_errors_skip(cfg: &SynthConfig, lowpass: f64, skip: usize) -> Vec<(String, f64)> {
    let lab = virtual_lab(cfg, Path::new("<test>")).unwrap();
    let mut subject = lab.subject.clone();
    subject.processing.lowpass_hz = lowpass;
    let r = analysed(&lab, &subject, &TrialOptions::default());
    compare_loads(&r.arms[0].loads, &lab.trial.loads, skip)
}

/// As [`load_errors_skip`], through the files `synth` writes (C3D trials with the sensor's
/// analog channels, the subject file) and `analyze_trial` reads.
fn load_errors_through_files(cfg: &SynthConfig, name: &str, skip: usize) -> Vec<(String, f64)> {
    let dir = armdyn_testkit::temp_path(&format!("vl-{name}"));
    let out = armdyn::synth::run(cfg, Path::new("<test>"), &dir).unwrap();
    let subject = armdyn::subject::SubjectFile::read(&out.subject_toml).unwrap();
    let model = calibrate_subject(
        &subject,
        &out.subject_toml,
        &StaticTrial::file(&out.static_c3d),
    )
    .unwrap();
    let r = analyze_trial(&model, &out.dynamic_c3d, &TrialOptions::default()).unwrap();
    let truth = virtual_lab(cfg, Path::new("<test>")).unwrap().trial.loads;
    std::fs::remove_dir_all(&dir).unwrap();
    compare_loads(&r.arms[0].loads, &truth, skip)
}

fn compare_loads(
    ours: &armdyn::model::ArmLoads,
    truth: &armdyn::model::ArmLoads,
    skip: usize,
) -> Vec<(String, f64)> {
    use armdyn::model::Joint;
    let mut out = Vec::new();
    for joint in [Joint::Shoulder, Joint::Elbow, Joint::Wrist] {
        let (o, t) = (ours.joint(joint).unwrap(), truth.joint(joint).unwrap());
        for (q, a, b, aa, ba) in [
            (
                "force",
                &o.lab.force,
                &t.lab.force,
                &o.anatomical.force,
                &t.anatomical.force,
            ),
            (
                "moment",
                &o.lab.moment,
                &t.lab.moment,
                &o.anatomical.moment,
                &t.anatomical.moment,
            ),
        ] {
            let scale = b.iter().fold(0.0f64, |m, v| m.max(v.norm()));
            let worst = (skip..b.len() - skip)
                .map(|k| (a[k] - b[k]).norm().max((aa[k] - ba[k]).norm()) / scale)
                .fold(0.0f64, f64::max);
            out.push((format!("{} {q}", joint.name()), worst));
        }
    }
    out
}

/// Without noise and with the sensor exact, the loads match the truth to 1e-6 relative (the
/// issue's bound; measured ≤ 1e-7). The four frames at each end are left out: there the
/// five-point stencils fall back to second-order one-sided differences.
#[test]
fn noise_free_loads_match_the_truth() {
    for side in [Side::Right, Side::Left] {
        let cfg = SynthConfig { side, ..analytic() };
        let e = load_errors_skip(&cfg, 0.0, 4);
        eprintln!("{side:?} loads, worst relative error: {e:?}");
        for (what, err) in &e {
            assert!(*err < 1e-6, "{what}: {err:e}");
        }
    }
}

/// A sensor fixed to the hand and tracked by three markers on it (it turns with the hand, so its
/// channels change with the hand's orientation even under a constant lab load): without noise
/// the loads match the truth to 1e-6 relative, left and right, with a mounting rotation.
#[test]
fn sensor_tracked_by_markers_matches_the_truth() {
    for side in [Side::Right, Side::Left] {
        let mut cfg = SynthConfig { side, ..analytic() };
        let s = cfg.sensor.as_mut().unwrap();
        s.tracked = true;
        let m = armdyn::rotation::Sequence::ZXY.compose([0.4, -0.3, 1.2]);
        s.rotation = std::array::from_fn(|i| std::array::from_fn(|j| m[(i, j)]));
        let e = load_errors_skip(&cfg, 0.0, 4);
        eprintln!("{side:?} loads (tracked sensor), worst relative error: {e:?}");
        for (what, err) in &e {
            assert!(*err < 1e-6, "{what}: {err:e}");
        }
    }
    // The channels are not the fixed-rotation ones: the sensor frame follows the hand.
    let mut cfg = analytic();
    cfg.sensor.as_mut().unwrap().tracked = true;
    let tracked = virtual_lab(&cfg, Path::new("<test>")).unwrap();
    let fixed = virtual_lab(&analytic(), Path::new("<test>")).unwrap();
    let spread = |a: &[f64]| {
        a.iter().fold(f64::NEG_INFINITY, |m, v| m.max(*v))
            - a.iter().fold(f64::INFINITY, |m, v| m.min(*v))
    };
    assert!(
        spread(fixed.analogs.channel(0)) < 1e-9,
        "a constant lab load in a fixed sensor"
    );
    assert!(
        spread(tracked.analogs.channel(0)) > 0.5,
        "the tracked sensor turns"
    );
    // A sensor marker missing from the trial is a named error.
    let mut subject = tracked.subject.clone();
    subject.sensor.as_mut().unwrap().markers = Some(["RFT1", "RFT2", "NOPE"].map(String::from));
    let model = calibrate_subject(
        &subject,
        Path::new("subject.toml"),
        &StaticTrial::data(&tracked.static_markers),
    )
    .unwrap();
    let e = analyze_data(
        &model,
        &tracked.dynamic_markers,
        &tracked.analogs,
        &TrialOptions::default(),
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("sensor marker 'NOPE'"), "{e}");
}

/// What the 0.3 mm noise and the 6 Hz filter cost in the loads, measured on the smooth
/// movement (the figure the closing note reports); armdyn itself adds < 1e-7 (above).
#[test]
fn noise_and_filter_cost_in_the_loads() {
    let clean = load_errors_skip(&smooth(), 6.0, 4);
    let noisy = load_errors_skip(
        &SynthConfig {
            marker_noise_mm: 0.3,
            seed: 3,
            ..smooth()
        },
        6.0,
        4,
    );
    eprintln!("6 Hz filter, no noise: {clean:?}");
    eprintln!("6 Hz filter, 0.3 mm noise: {noisy:?}");
    for ((what, c), (_, n)) in clean.iter().zip(&noisy) {
        assert!(*c < 0.02, "{what}: the filter alone costs {c}");
        assert!(*n < 0.08, "{what}: noise + filter cost {n}");
    }
}

/// The whole virtual lab through files, as a user runs it: 0.3 mm marker noise, marker gaps
/// (filled), sensor bias (removed over the rest) and sensor noise, Vicon label prefixes, a
/// tilted and swaying thorax, left and right arms, C3D files in float32 millimetres. armdyn
/// adds no error beyond what the noise and the 6 Hz filter cost on the same trial in memory
/// without these complications: the worst error per quantity stays within 10 % (relative) +
/// 0.2 % of the peak of that budget.
#[test]
fn the_whole_virtual_lab_costs_no_more_than_noise_and_filter() {
    for side in [Side::Right, Side::Left] {
        let letter = if side == Side::Right { "R" } else { "L" };
        let plain = SynthConfig {
            side,
            marker_noise_mm: 0.3,
            seed: 11,
            ..smooth()
        };
        let mut full = plain.clone();
        full.label_prefix = "Child01:".into();
        let gap = |marker: &str, start_frame: usize, frames: usize| armdyn::synth::GapSpec {
            marker: format!("{letter}{marker}"),
            start_frame,
            frames,
        };
        full.gaps = vec![gap("UA2", 150, 8), gap("FA1", 320, 10)];
        let s = full.sensor.as_mut().unwrap();
        s.force_noise_n = 0.05;
        s.moment_noise_nm = 0.002;
        let budget = load_errors_skip(&plain, 6.0, 4);
        let got = load_errors_through_files(&full, &format!("full-{letter}"), 4);
        eprintln!("{side:?}: noise + filter {budget:?}");
        eprintln!("{side:?}: the whole lab {got:?}");
        for ((what, b), (_, g)) in budget.iter().zip(&got) {
            assert!(
                *g <= 1.1 * b + 0.002,
                "{side:?} {what}: {g} against the budget {b}"
            );
        }
    }
}

/// `[processing] load_axes = "proximal"` expresses the same loads in the proximal segment:
/// at the elbow, the truth's lab force in the upper-arm axes.
#[test]
fn loads_in_proximal_and_jcs_axes() {
    use armdyn::model::anatomical_components;
    use armdyn::subject::LoadAxes;
    let cfg = analytic();
    let lab = virtual_lab(&cfg, Path::new("<test>")).unwrap();
    let truth = &lab.trial;
    let mut subject = lab.subject.clone();
    subject.processing.lowpass_hz = 0.0;
    let mut by_axes = Vec::new();
    for axes in [
        LoadAxes::Distal,
        LoadAxes::Proximal,
        LoadAxes::Jcs,
        LoadAxes::JcsProjection,
    ] {
        subject.processing.load_axes = axes;
        let r = analysed(&lab, &subject, &TrialOptions::default());
        by_axes.push(r.arms[0].loads.clone());
    }
    let n = truth.loads.elbow.lab.force.len();
    let peak = truth
        .loads
        .elbow
        .lab
        .force
        .iter()
        .fold(0.0f64, |m, f| m.max(f.norm()));
    let moment_peak = truth
        .loads
        .elbow
        .lab
        .moment
        .iter()
        .fold(0.0f64, |m, v| m.max(v.norm()));
    for k in 4..n - 4 {
        let ua = truth.trajectory.kinematics.upper_arm.rotation[k];
        let want = anatomical_components(&ua, &truth.loads.elbow.lab.force[k]);
        assert!(
            (by_axes[1].elbow.anatomical.force[k] - want).norm() < 1e-6 * peak,
            "frame {k}"
        );
        // Lab components do not depend on the choice.
        assert!((by_axes[2].elbow.lab.force[k] - by_axes[0].elbow.lab.force[k]).norm() < 1e-12);
        // JCS flexion component is on the proximal Z axis: its share along e1.
        assert!(by_axes[2].elbow.anatomical.moment[k].fe.is_finite());
        // The projections on the elbow's Z-X-Y rotation axes of the truth's moment.
        let fa = truth.trajectory.kinematics.forearm.rotation[k];
        let want = armdyn::analyze::jcs_projection(
            &ua,
            &fa,
            armdyn::rotation::Sequence::ZXY,
            &truth.loads.elbow.lab.moment[k],
        );
        assert!(
            (by_axes[3].elbow.anatomical.moment[k] - want).norm() < 1e-6 * moment_peak,
            "frame {k}"
        );
    }
}

/// SCoRE finds the glenohumeral centre from a movement trial, without the GH landmark: exact
/// data within 0.01 mm; 0.3 mm marker noise within 5 mm (Ehrig et al. 2006 report ~1–5 mm).
#[test]
fn score_finds_the_shoulder_centre() {
    use armdyn::kinematics::calibration::ShoulderCentre;
    let star: SynthConfig = toml::from_str(
        r#"
duration_s = 6.0
[shoulder]
fe = { kind = "sine", offset_deg = 40, amplitude_deg = 40, period_s = 3 }
aa = { kind = "sine", offset_deg = -20, amplitude_deg = 20, period_s = 2 }
rot = { kind = "sine", amplitude_deg = 30, period_s = 5 }
[thorax]
sway_deg = [2.0, 2.0, 3.0]
"#,
    )
    .unwrap();
    for (noise, tol_mm) in [(0.0, 0.01), (0.3, 5.0)] {
        let cfg = SynthConfig {
            marker_noise_mm: noise,
            seed: 11,
            ..star.clone()
        };
        let lab = virtual_lab(&cfg, Path::new("<test>")).unwrap();
        // The true centre: the GH landmark of the static trial (which SCoRE must not use).
        let gh_idx = lab.static_markers.find("RGH", &Default::default()).unwrap();
        let truth = lab.static_markers.mean(gh_idx).unwrap();
        let mut static_markers = lab.static_markers.clone();
        for l in ["RGH", "RSHA", "RSHP"] {
            let i = static_markers.find(l, &Default::default()).unwrap();
            static_markers.labels[i] = format!("hidden_{l}");
        }
        let mut subject = lab.subject.clone();
        subject.processing.shoulder_centre = ShoulderCentre::Score;
        let model = calibrate_subject(
            &subject,
            Path::new("s.toml"),
            &StaticTrial::data(&static_markers).functional(&lab.dynamic_markers),
        )
        .unwrap();
        let found = model.calibrations[0].upper_arm.static_frame.origin;
        let err_mm = (found - truth).norm() * 1000.0;
        eprintln!("SCoRE, noise {noise} mm: GH error {err_mm:.4} mm");
        assert!(err_mm < tol_mm, "GH error {err_mm} mm");
        assert!(model.warnings.iter().any(|w| w.message.contains("SCoRE")));
    }
    // Without a functional trial the subject file's key is named.
    let lab = virtual_lab(&star, Path::new("<test>")).unwrap();
    let mut subject = lab.subject.clone();
    subject.processing.shoulder_centre = ShoulderCentre::Score;
    let e = calibrate_subject(
        &subject,
        Path::new("s.toml"),
        &StaticTrial::data(&lab.static_markers),
    )
    .unwrap_err();
    assert!(e.to_string().contains("processing.functional_trial"), "{e}");
}

/// A malformed sensor force table is a named error, not a panic.
#[test]
fn bad_sensor_force_table_is_named() {
    let cfg: SynthConfig = toml::from_str(
        "[sensor]\nforce = { kind = \"table\", time_s = [0, 1], force_N = [[1, 2, 3]] }",
    )
    .unwrap();
    let e = virtual_lab(&cfg, Path::new("lab.toml"))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("lab.toml") && e.contains("sensor.force.force_N"),
        "{e}"
    );
    let cfg: SynthConfig =
        toml::from_str("[sensor]\nforce = { kind = \"table\", time_s = [], force_N = [] }")
            .unwrap();
    assert!(virtual_lab(&cfg, Path::new("lab.toml")).is_err());
}

/// Per-channel scale and a 6×6 calibration matrix act on the raw channels as documented:
/// halving the channels and scaling or calibrating by 2 gives the same loads.
#[test]
fn sensor_scale_and_calibration() {
    // The default sensor (a load-free rest, then the load; channel offsets), with and without
    // the 6 Hz filter: scaling or calibrating the channels (a coupled 6×6 matrix) after the
    // filter and the bias removal must give what the channels in physical units give.
    let cfg = smooth();
    let lab = virtual_lab(&cfg, Path::new("<test>")).unwrap();
    let run = |subject: &armdyn::subject::SubjectFile,
               analogs: &armdyn::analyze::AnalogChannels| {
        let model = calibrate_subject(
            subject,
            Path::new("s.toml"),
            &StaticTrial::data(&lab.static_markers),
        )
        .unwrap();
        analyze_data(
            &model,
            &lab.dynamic_markers,
            analogs,
            &TrialOptions::default(),
        )
        .unwrap()
        .arms[0]
            .loads
            .clone()
    };
    let m = nalgebra::Matrix6::from_fn(|i, j| {
        if i == j {
            2.0
        } else {
            0.05 * ((i * 7 + j * 3) % 5) as f64 - 0.1
        }
    });
    let m_inv = m.try_inverse().unwrap();
    let mut halved = lab.analogs.clone();
    halved.data.iter_mut().for_each(|x| *x *= 0.5);
    let mut raw = lab.analogs.clone();
    for s in 0..raw.samples {
        let y = m_inv * nalgebra::Vector6::from_fn(|c, _| lab.analogs.channel(c)[s]);
        for c in 0..6 {
            raw.channel_mut(c)[s] = y[c];
        }
    }
    for lowpass in [0.0, 6.0] {
        let mut subject = lab.subject.clone();
        subject.processing.lowpass_hz = lowpass;
        let reference = run(&subject, &lab.analogs);
        let mut scaled = subject.clone();
        scaled.sensor.as_mut().unwrap().scale = Some([2.0; 6]);
        let mut calibrated = subject.clone();
        calibrated.sensor.as_mut().unwrap().calibration =
            Some(std::array::from_fn(|i| std::array::from_fn(|j| m[(i, j)])));
        for (what, other) in [
            ("scale", run(&scaled, &halved)),
            ("calibration", run(&calibrated, &raw)),
        ] {
            for k in 0..reference.shoulder.lab.force.len() {
                assert!(
                    (other.shoulder.lab.moment[k] - reference.shoulder.lab.moment[k]).norm() < 1e-9,
                    "{what}, {lowpass} Hz, frame {k}"
                );
            }
        }
    }
}

/// RMS angle error per joint and component (degrees; [shoulder, elbow, wrist] × [fe, aa, rot])
/// and RMS load error per joint (shoulder, elbow; moment in anatomical axes, % of its peak) of
/// an in-memory virtual-lab run at the given cutoff.
fn soft_tissue_errors(cfg: &SynthConfig, lowpass: f64) -> ([[f64; 3]; 3], [f64; 2]) {
    let lab = virtual_lab(cfg, Path::new("<test>")).unwrap();
    let mut subject = lab.subject.clone();
    subject.processing.lowpass_hz = lowpass;
    let r = analysed(&lab, &subject, &TrialOptions::default());
    crate::common::truth_errors(&lab, &r)
}

/// The virtual lab's soft-tissue artefact (`[soft_tissue] amplitude_mm`): absent or zero it
/// changes nothing; at 10 mm it reaches the angles and the loads of the segment-wise tracking
/// (`[kinematics] solver = "segments"`), by the amounts measured here, and the static trial
/// stays exact.
#[test]
fn soft_tissue_artefact_reaches_the_angles_and_loads() {
    let base = smooth();
    let with = |mm: f64| {
        let mut c = base.clone();
        c.soft_tissue = Some(armdyn::synth::SoftTissue { amplitude_mm: mm });
        c
    };
    let plain = virtual_lab(&base, Path::new("<test>")).unwrap();
    let zero = virtual_lab(&with(0.0), Path::new("<test>")).unwrap();
    assert_eq!(
        plain.dynamic_markers.positions,
        zero.dynamic_markers.positions
    );
    let sta = virtual_lab(&with(10.0), Path::new("<test>")).unwrap();
    assert_eq!(plain.static_markers.positions, sta.static_markers.positions);
    // Every cluster marker of the arm slides, by at most √3 × the amplitude; the thorax
    // cluster does not.
    let mut moved = Vec::new();
    for (i, label) in sta.dynamic_markers.labels.iter().enumerate() {
        let d = plain.dynamic_markers.positions[i]
            .iter()
            .zip(&sta.dynamic_markers.positions[i])
            .map(|(a, b)| (a - b).norm())
            .fold(0.0f64, f64::max);
        assert!(d <= 10e-3 * 3f64.sqrt() + 1e-12, "{label}: {d}");
        // The thorax's markers carry no side letter; the clavicle's cluster is `RCL…`.
        if !label.starts_with('R') || label.starts_with("RCL") {
            assert_eq!(d, 0.0, "{label}");
        } else {
            assert!(d > 1e-3, "{label} moved only {d} m");
        }
        moved.push(format!("{label} {:.1} mm", d * 1e3));
    }
    eprintln!("largest displacement per marker: {moved:?}");
    let names = ["shoulder", "elbow", "wrist"];
    for lowpass in [0.0, 6.0] {
        let (a0, l0) = soft_tissue_errors(&base, lowpass);
        let (a10, l10) = soft_tissue_errors(&with(10.0), lowpass);
        for j in 0..3 {
            eprintln!(
                "lowpass {lowpass} Hz, {} fe/aa/rot RMS error: {:.3?}° without, {:.3?}° with 10 mm",
                names[j], a0[j], a10[j]
            );
        }
        eprintln!(
            "lowpass {lowpass} Hz, shoulder/elbow moment RMS error: {l0:.3?} % of peak without, {l10:.3?} % with 10 mm"
        );
        // Without the artefact: exact (no filter) or the filter's own error.
        let clean = if lowpass == 0.0 { 1e-6 } else { 0.6 };
        assert!(a0.iter().flatten().all(|e| *e < clean), "{a0:?}");
        // The artefact's own error: at least 0.3° in every component of the elbow and the
        // shoulder, and within 15° (a 10 mm slide over a 25–60 mm cluster; measured up to 10.9°,
        // the elbow's axial rotation).
        for j in 0..2 {
            for c in 0..3 {
                assert!(
                    a10[j][c] > a0[j][c] + 0.3 && a10[j][c] < 15.0,
                    "{} {c}: {:?}",
                    names[j],
                    a10[j]
                );
            }
        }
        assert!(l10[0] > l0[0] && l10[1] > l0[1], "{l0:?} {l10:?}");
    }
    // An amplitude no skin has is refused, naming the key; the largest accepted is not.
    let e = virtual_lab(&with(80.0), Path::new("synth.toml"))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("soft_tissue.amplitude_mm") && e.contains("80 mm"),
        "{e}"
    );
    assert!(
        virtual_lab(
            &with(armdyn::synth::MAX_SOFT_TISSUE_MM),
            Path::new("synth.toml")
        )
        .is_ok()
    );
}

/// The hand load the result exposes (`ArmResult::hand_load`, which the trial page plots) is
/// the sensor's load as the dynamics applied it, in the physical lab: without noise, filter or
/// bias it is the virtual lab's true external force and moment, right and left (a left arm's
/// reflected back from its right-equivalent space); the applied point follows the hand.
#[test]
fn the_hand_load_is_the_true_external_load_in_the_physical_lab() {
    for side in [Side::Right, Side::Left] {
        let cfg = SynthConfig { side, ..analytic() };
        let lab = virtual_lab(&cfg, Path::new("<test>")).unwrap();
        let mut subject = lab.subject.clone();
        subject.processing.lowpass_hz = 0.0;
        let r = analysed(
            &lab,
            &subject,
            &TrialOptions {
                keep_poses: true,
                ..TrialOptions::default()
            },
        );
        let h = r.arms[0].hand_load.as_ref().expect("a sensor on this arm");
        assert_eq!(h.lowpass_hz, 0.0);
        let n = lab.trial.external_force.len();
        assert_eq!(h.force_n.len(), n);
        let scale = lab
            .trial
            .external_force
            .iter()
            .fold(0.0f64, |m, v| m.max(v.norm()));
        assert!(scale > 1.0, "the virtual sensor pushes: {scale} N");
        for k in 0..n {
            let (f, m) = (&lab.trial.external_force[k], &lab.trial.external_moment[k]);
            assert!(
                (h.force_n[k] - f).norm() < 1e-6 * scale,
                "{side:?} F at {k}"
            );
            assert!(
                (h.moment_nm[k] - m).norm() < 1e-6 * scale.max(1.0),
                "{side:?} M at {k}"
            );
        }
        // The applied point is at the hand: an arm's length from the shoulder centre (both in
        // the physical lab).
        let gh = r.arms[0].poses.as_ref().unwrap().upper_arm.origin[0];
        let gh = r.arms[0].mirror.map_or(gh, |m| m.apply(&gh));
        let dist = (h.point_m[0] - gh).norm();
        assert!(
            dist < 1.0 && dist > 0.2,
            "{side:?}: point {dist} m from the shoulder"
        );
    }
    // No sensor, no hand load.
    let mut cfg = analytic();
    cfg.sensor = None;
    let lab = virtual_lab(&cfg, Path::new("<test>")).unwrap();
    let r = analysed(&lab, &lab.subject, &TrialOptions::default());
    assert!(r.arms[0].hand_load.is_none());
}
