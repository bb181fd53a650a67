//! Gaps and glitches never make a spike: the virtual lab's noisy trial with one defect at a
//! time in one upper-arm cluster marker, during the fastest movement, against the same trial
//! without the defect.
//!
//! Defects: gaps of 12, 40 and 150 frames; the marker flickering (missing every other frame)
//! for 60 frames; a 30 mm glitch for 5 frames. The measure, per joint and per quantity (force,
//! moment): the RMS over the trial of the error against the truth, as a fraction of the peak
//! true magnitude. A defect may cost at most 0.3 % of the peak beyond the clean trial (the
//! issue's budget), and its largest frame-to-frame change of the load may not exceed the
//! clean trial's (the noise) by more than 10 %.

use armdyn::analyze::{StaticTrial, TrialOptions, analyze_data, calibrate_subject};
use armdyn::kinematics::markers::MarkerData;
use armdyn::model::{ArmLoads, Joint};
use armdyn::synth::{SynthConfig, VirtualLab, virtual_lab};
use armdyn::warning::WarningKind;
use nalgebra::Vector3;
use std::path::Path;

/// The smooth movement of the virtual-lab test, with 0.3 mm marker noise.
fn config() -> SynthConfig {
    toml::from_str(
        r#"
iro_deg = 30
duration_s = 6.0
marker_noise_mm = 0.3
seed = 11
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

/// The frame where the upper arm turns fastest.
fn fastest_frame(lab: &VirtualLab) -> usize {
    let w = &lab.trial.trajectory.kinematics.upper_arm.angular_velocity;
    (0..w.len())
        .max_by(|&a, &b| w[a].norm().total_cmp(&w[b].norm()))
        .unwrap()
}

/// Per joint and quantity: (RMS error / peak, largest frame-to-frame change, N or N·m).
fn errors(ours: &ArmLoads, truth: &ArmLoads, skip: usize) -> Vec<(String, f64, f64)> {
    let mut out = Vec::new();
    for joint in [Joint::Shoulder, Joint::Elbow, Joint::Wrist] {
        let (o, t) = (ours.joint(joint).unwrap(), truth.joint(joint).unwrap());
        for (q, a, b) in [
            ("force", &o.force, &t.force),
            ("moment", &o.moment, &t.moment),
        ] {
            let n = b.len();
            let peak = b.iter().fold(0.0f64, |m, v| m.max(v.norm()));
            let range = skip..n - skip;
            let sq: f64 = range.clone().map(|k| (a[k] - b[k]).norm_squared()).sum();
            let rms = (sq / range.len() as f64).sqrt() / peak;
            let jump = (skip..n - skip - 1)
                .map(|k| (a[k + 1] - a[k]).norm())
                .fold(0.0f64, f64::max);
            out.push((format!("{} {q}", joint.name()), rms, jump));
        }
    }
    out
}

fn analyse(lab: &VirtualLab, dynamic: &MarkerData) -> armdyn::analyze::TrialResult {
    let model = calibrate_subject(
        &lab.subject,
        Path::new("subject.toml"),
        &StaticTrial::data(&lab.static_markers),
    )
    .unwrap();
    analyze_data(&model, dynamic, &lab.analogs, &TrialOptions::default()).unwrap()
}

#[test]
fn gaps_and_glitches_cost_at_most_0_3_percent_of_the_peak() {
    let lab = virtual_lab(&config(), Path::new("<test>")).unwrap();
    let centre = fastest_frame(&lab);
    let marker = lab
        .dynamic_markers
        .find("RUA2", &Default::default())
        .unwrap();
    let clean = analyse(&lab, &lab.dynamic_markers);
    let truth = &lab.trial.loads;
    let skip = 4;
    let base = errors(&clean.arms[0].loads, truth, skip);
    eprintln!("fastest upper-arm rotation at frame index {centre}");
    let nan = Vector3::repeat(f64::NAN);
    let glitch = Vector3::new(0.6, -0.5, 0.62).normalize() * 0.030;
    type Defect = (
        &'static str,
        Box<dyn Fn(&mut Vec<Vector3<f64>>)>,
        WarningKind,
    );
    let defects: Vec<Defect> = vec![
        (
            "gap of 12 frames",
            Box::new(move |p| p[centre - 6..centre + 6].fill(nan)),
            WarningKind::GapRigidFilled,
        ),
        (
            "gap of 40 frames",
            Box::new(move |p| p[centre - 20..centre + 20].fill(nan)),
            WarningKind::GapRigidFilled,
        ),
        (
            "gap of 150 frames",
            Box::new(move |p| p[centre - 75..centre + 75].fill(nan)),
            WarningKind::GapRigidFilled,
        ),
        (
            "flicker every other frame for 60 frames",
            Box::new(move |p| {
                for k in (centre - 30..centre + 30).step_by(2) {
                    p[k] = nan;
                }
            }),
            WarningKind::GapRigidFilled,
        ),
        (
            "30 mm glitch for 5 frames",
            Box::new(move |p| {
                for v in &mut p[centre - 2..centre + 3] {
                    *v += glitch;
                }
            }),
            WarningKind::MarkerOutlier,
        ),
    ];
    for (what, apply, kind) in defects {
        let mut dynamic = lab.dynamic_markers.clone();
        apply(&mut dynamic.positions[marker]);
        let r = analyse(&lab, &dynamic);
        // The defect is reported, with the marker and the frames.
        let w = r
            .warnings
            .iter()
            .find(|w| w.kind == kind && w.markers == ["RUA2"])
            .unwrap_or_else(|| panic!("{what}: no {kind:?} warning in {:?}", r.warnings));
        let span = w.frames.unwrap();
        assert!(
            span.first <= centre + 1 && span.last + 1 >= centre,
            "{what}: {span}"
        );
        eprintln!("{what}: {}", w.message);
        for ((q, rms0, jump0), (_, rms, jump)) in
            base.iter().zip(errors(&r.arms[0].loads, truth, skip))
        {
            let cost = rms - rms0;
            eprintln!(
                "  {q}: RMS error {:.3} % of peak (clean {:.3} %, cost {:+.4} %), largest step {jump:.4} (clean {jump0:.4})",
                100.0 * rms,
                100.0 * rms0,
                100.0 * cost
            );
            assert!(
                cost <= 0.003,
                "{what}: {q} costs {:.3} % of the peak",
                100.0 * cost
            );
            assert!(
                jump <= 1.1 * jump0,
                "{what}: {q} jumps {jump} between frames (clean {jump0})"
            );
        }
    }
}

/// Without the rigid-body fill (a cluster of 3 markers, one gone for longer than
/// `max_gap_frames`), the frames are left empty and each gap is reported as such.
#[test]
fn a_gap_no_fill_can_bridge_is_left_empty_and_named() {
    let lab = virtual_lab(&config(), Path::new("<test>")).unwrap();
    let centre = fastest_frame(&lab);
    let i = lab
        .dynamic_markers
        .find("RFA2", &Default::default())
        .unwrap();
    let mut dynamic = lab.dynamic_markers.clone();
    dynamic.positions[i][centre - 20..centre + 20].fill(Vector3::repeat(f64::NAN));
    let r = analyse(&lab, &dynamic);
    let w = r
        .warnings
        .iter()
        .find(|w| w.kind == WarningKind::GapLeftEmpty)
        .expect("a gap left empty is reported");
    let span = w.frames.unwrap();
    assert_eq!((span.first, span.last), (centre - 20 + 1, centre + 19 + 1));
    assert!(
        w.message.contains("RFA2") && w.message.contains("forearm"),
        "{w}"
    );
    assert!(
        (span.start_s - (centre - 20) as f64 / dynamic.rate_hz).abs() < 1e-9,
        "{span:?}"
    );
    let untracked = r
        .warnings
        .iter()
        .find(|w| w.kind == WarningKind::Untracked)
        .expect("untracked frames are reported");
    assert_eq!(untracked.frames.unwrap().first, span.first);
    let e = &r.arms[0].elbow.angles;
    assert!(e[centre][0].is_nan() && e[centre - 30][0].is_finite());
}
