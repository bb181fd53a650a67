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
//!
//! And the outlier check blames the marker that moved (below: a displaced marker of a 4- or
//! 5-marker cluster is the one left out; a 3-marker cluster says it cannot tell).

use armdyn::analyze::{TrialOptions, TrialResult};
use armdyn::kinematics::markers::MarkerData;
use armdyn::model::{ArmLoads, Joint};
use armdyn::synth::{SynthConfig, VirtualLab, virtual_lab};
use armdyn::warning::WarningKind;
use nalgebra::Vector3;
use std::path::Path;

use crate::common::{analysed_on, analysed_trial};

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

/// The frame where the upper arm (or, with `forearm`, the forearm) turns fastest.
fn fastest_frame(lab: &VirtualLab, forearm: bool) -> usize {
    let k = &lab.trial.trajectory.kinematics;
    let w = if forearm {
        &k.forearm.angular_velocity
    } else {
        &k.upper_arm.angular_velocity
    };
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
            ("force", &o.lab.force, &t.lab.force),
            ("moment", &o.lab.moment, &t.lab.moment),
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

#[test]
fn gaps_and_glitches_cost_at_most_0_3_percent_of_the_peak() {
    let lab = virtual_lab(&config(), Path::new("<test>")).unwrap();
    let centre = fastest_frame(&lab, false);
    let marker = lab
        .dynamic_markers
        .find("RUA2", &Default::default())
        .unwrap();
    let clean = analysed_trial(&lab, &lab.dynamic_markers);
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
        let r = analysed_trial(&lab, &dynamic);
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
    let centre = fastest_frame(&lab, false);
    let i = lab
        .dynamic_markers
        .find("RFA2", &Default::default())
        .unwrap();
    let mut dynamic = lab.dynamic_markers.clone();
    dynamic.positions[i][centre - 20..centre + 20].fill(Vector3::repeat(f64::NAN));
    let r = analysed_trial(&lab, &dynamic);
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

// The outlier check blames the marker that moved (issue 22): one marker of a 4- or 5-marker
// cluster displaced by 10–40 mm for 1–10 frames during the fastest movement is the one named
// and left out, and the angles and loads stay those of the clean run (1°, 2 % of the peak).
// A 3-marker cluster cannot tell which marker moved: it says so and leaves the pose out.

/// Appends `name` to both trials, rigidly attached to the cluster: the affine combination
/// `weights` (summing to 1) of the markers `of`.
fn append(stat: &mut MarkerData, dynamic: &mut MarkerData, name: &str, of: &[&str], w: &[f64]) {
    for data in [stat, dynamic] {
        let idx: Vec<usize> = of
            .iter()
            .map(|m| data.find(m, &Default::default()).unwrap())
            .collect();
        let n = data.positions[idx[0]].len();
        let p: Vec<Vector3<f64>> = (0..n)
            .map(|k| {
                idx.iter()
                    .zip(w)
                    .map(|(&i, &w)| data.positions[i][k] * w)
                    .sum()
            })
            .collect();
        data.labels.push(name.to_string());
        data.positions.push(p);
    }
}

/// Largest angle difference (degrees) and load difference (fraction of the clean peak) over
/// the frames both runs have, `skip` frames from either end.
fn differences(a: &TrialResult, b: &TrialResult, skip: usize) -> (f64, f64) {
    let (a, b) = (&a.arms[0], &b.arms[0]);
    let mut angle = 0.0f64;
    let pairs = [
        (a.shoulder.as_ref(), b.shoulder.as_ref()),
        (Some(&a.elbow), Some(&b.elbow)),
        (a.wrist.as_ref(), b.wrist.as_ref()),
    ];
    for (x, y) in pairs {
        let (Some(x), Some(y)) = (x, y) else { continue };
        let n = x.angles.len();
        for k in skip..n - skip {
            for c in 0..3 {
                let d = (x.angles[k][c] - y.angles[k][c]).to_degrees().abs();
                if d.is_nan() {
                    // One run has the frame, the other not.
                    if x.angles[k][c].is_nan() != y.angles[k][c].is_nan() {
                        angle = f64::INFINITY;
                    }
                } else {
                    angle = angle.max(d);
                }
            }
        }
    }
    let mut load = 0.0f64;
    for joint in [Joint::Shoulder, Joint::Elbow, Joint::Wrist] {
        let (x, y) = (a.loads.joint(joint).unwrap(), b.loads.joint(joint).unwrap());
        for (p, q) in [(&x.lab.force, &y.lab.force), (&x.lab.moment, &y.lab.moment)] {
            let peak = q.iter().fold(0.0f64, |m, v| m.max(v.norm()));
            let n = q.len();
            for k in skip..n - skip {
                let d = (p[k] - q[k]).norm() / peak;
                if d.is_nan() {
                    if p[k].x.is_nan() != q[k].x.is_nan() {
                        load = f64::INFINITY;
                    }
                } else {
                    load = load.max(d);
                }
            }
        }
    }
    (angle, load)
}

/// Displaces each marker of a cluster in turn and checks the blame and the cost. With
/// `lab_directions`, in fixed lab directions (which the rotating cluster sees change, some
/// frames across the cluster where distances cannot see them): only the blame is checked.
fn each_marker_in_turn(
    cluster: &[&str],
    stat: &MarkerData,
    dynamic: &MarkerData,
    lab: &VirtualLab,
    lab_directions: bool,
) {
    let centre = fastest_frame(lab, false);
    let clean = analysed_on(lab, &lab.subject, stat, dynamic, &TrialOptions::default());
    assert!(
        !clean
            .warnings
            .iter()
            .any(|w| w.kind == WarningKind::MarkerOutlier),
        "{:?}",
        clean.warnings
    );
    let directions = [
        Vector3::new(0.6, -0.5, 0.62),
        Vector3::new(-0.3, 0.9, 0.2),
        Vector3::new(0.1, 0.2, -1.0),
        Vector3::new(-0.7, -0.4, -0.5),
    ];
    // (mm, frames)
    let cases: &[(f64, usize)] = if lab_directions {
        &[(30.0, 3), (30.0, 5), (40.0, 10)]
    } else {
        &[(15.0, 1), (15.0, 5), (20.0, 5), (30.0, 3), (40.0, 10)]
    };
    let mut worst = (0.0f64, 0.0f64);
    let mut failures = Vec::new();
    for (m, name) in cluster.iter().enumerate() {
        let i = dynamic.find(name, &Default::default()).unwrap();
        for (c, &(mm, frames)) in cases.iter().enumerate() {
            // Away from the cluster's centre (which changes the marker's distances to its
            // neighbours), tilted by one of the lab directions.
            let centroid: Vector3<f64> = cluster
                .iter()
                .map(|n| dynamic.positions[dynamic.find(n, &Default::default()).unwrap()][centre])
                .sum::<Vector3<f64>>()
                / cluster.len() as f64;
            let radial: Vector3<f64> = (dynamic.positions[i][centre] - centroid).normalize();
            let tilt = directions[(m + c) % directions.len()].normalize();
            let dir: Vector3<f64> = if lab_directions {
                tilt
            } else {
                (radial + tilt * 0.5).normalize()
            };
            let mut d = dynamic.clone();
            let a = centre - frames / 2;
            for v in &mut d.positions[i][a..a + frames] {
                *v += dir * mm / 1000.0;
            }
            let r = analysed_on(lab, &lab.subject, stat, &d, &TrialOptions::default());
            let named: Vec<&armdyn::warning::Warning> = r
                .warnings
                .iter()
                .filter(|w| w.kind == WarningKind::MarkerOutlier)
                .collect();
            let (angle, load) = differences(&r, &clean, 4);
            eprintln!(
                "{name} {mm} mm × {frames} frames: named {:?}; angles within {angle:.3}°, loads within {:.3} % of peak",
                named.iter().map(|w| w.message.clone()).collect::<Vec<_>>(),
                100.0 * load
            );
            worst = (worst.0.max(angle), worst.1.max(load));
            let displaced = d.labels[i].clone();
            let ok_name = named.len() == 1 && named[0].markers == [displaced.as_str()];
            let ok_span = named
                .first()
                .and_then(|w| w.frames)
                .is_some_and(|span| span.first <= a + 1 && span.last + 1 >= a + frames - 1);
            let ok_cost = angle <= 1.0 && load <= 0.02;
            // In lab directions, frames where the displacement lies across the cluster change
            // no distance by half the tolerance: not seen, but never blamed on a neighbour.
            let only_it = named.iter().all(|w| w.markers == [displaced.as_str()]);
            let ok = if lab_directions {
                only_it
            } else {
                ok_name && ok_span && ok_cost
            };
            if !ok {
                failures.push(format!(
                    "{name} {mm} mm × {frames}: named {:?}, angles {angle:.3}°, loads {:.3} %",
                    named
                        .iter()
                        .map(|w| w.markers.join(","))
                        .collect::<Vec<_>>(),
                    100.0 * load
                ));
            }
        }
    }
    eprintln!(
        "worst: angles {:.3}°, loads {:.3} % of peak",
        worst.0,
        100.0 * worst.1
    );
    assert!(failures.is_empty(), "{failures:#?}");
}

#[test]
fn a_displaced_marker_of_a_4_marker_cluster_is_the_one_left_out() {
    let lab = virtual_lab(&config(), Path::new("<test>")).unwrap();
    each_marker_in_turn(
        &["RUA1", "RUA2", "RUA3", "RUA4"],
        &lab.static_markers,
        &lab.dynamic_markers,
        &lab,
        false,
    );
}

#[test]
fn a_displaced_marker_of_a_5_marker_cluster_is_the_one_left_out() {
    let lab = virtual_lab(&config(), Path::new("<test>")).unwrap();
    let (mut stat, mut dynamic) = (lab.static_markers.clone(), lab.dynamic_markers.clone());
    append(
        &mut stat,
        &mut dynamic,
        "RUA5",
        &["RUA1", "RUA2", "RUA3", "RUA4"],
        &[1.5, 0.5, -0.5, -0.5],
    );
    each_marker_in_turn(
        &["RUA1", "RUA2", "RUA3", "RUA4", "RUA5"],
        &stat,
        &dynamic,
        &lab,
        false,
    );
}

/// The issue's defect: a marker displaced by 30–40 mm in a fixed lab direction had a
/// neighbour blamed (RUA2 40 mm × 10 frames: RUA4 left out, angles 205° off; RUA4 30 mm × 3:
/// RUA1, 16.5° and 72 % of the peak load). Now only the displaced marker is ever named (in
/// the frames where its distances show it).
#[test]
fn a_neighbour_is_never_blamed() {
    let lab = virtual_lab(&config(), Path::new("<test>")).unwrap();
    each_marker_in_turn(
        &["RUA1", "RUA2", "RUA3", "RUA4"],
        &lab.static_markers,
        &lab.dynamic_markers,
        &lab,
        true,
    );
    let (mut stat, mut dynamic) = (lab.static_markers.clone(), lab.dynamic_markers.clone());
    append(
        &mut stat,
        &mut dynamic,
        "RUA5",
        &["RUA1", "RUA2", "RUA3", "RUA4"],
        &[1.5, 0.5, -0.5, -0.5],
    );
    each_marker_in_turn(
        &["RUA1", "RUA2", "RUA3", "RUA4", "RUA5"],
        &stat,
        &dynamic,
        &lab,
        true,
    );
}

/// Three markers: the displaced one cannot be told from its neighbours. A named warning with
/// the segment, its markers and the frames; the pose is left out there and bridged as a gap.
#[test]
fn a_3_marker_cluster_says_it_cannot_tell_and_leaves_the_pose_out() {
    let lab = virtual_lab(&config(), Path::new("<test>")).unwrap();
    let centre = fastest_frame(&lab, true);
    let clean = analysed_trial(&lab, &lab.dynamic_markers);
    let i = lab
        .dynamic_markers
        .find("RFA2", &Default::default())
        .unwrap();
    let mut d = lab.dynamic_markers.clone();
    let (a, frames) = (centre - 2, 5);
    for v in &mut d.positions[i][a..a + frames] {
        *v += Vector3::new(0.6, -0.5, 0.62).normalize() * 0.025;
    }
    let r = analysed_trial(&lab, &d);
    let w = r
        .warnings
        .iter()
        .find(|w| w.kind == WarningKind::ClusterAmbiguous)
        .unwrap_or_else(|| panic!("no cluster-ambiguous warning in {:?}", r.warnings));
    eprintln!("{}", w.message);
    assert_eq!(w.markers, ["RFA1", "RFA2", "RFA3"]);
    assert!(w.message.contains("forearm"), "{w}");
    let span = w.frames.unwrap();
    assert_eq!((span.first, span.last), (a + 1, a + frames), "{span}");
    assert!(
        (span.start_s - a as f64 / d.rate_hz).abs() < 1e-9,
        "{span:?}"
    );
    // No one marker is blamed.
    assert!(
        !r.warnings
            .iter()
            .any(|w| w.kind == WarningKind::MarkerOutlier),
        "{:?}",
        r.warnings
    );
    // The gap is bridged as gaps are (5 frames: a cubic), each marker named.
    for m in ["RFA1", "RFA2", "RFA3"] {
        assert!(
            r.warnings
                .iter()
                .any(|w| w.kind == WarningKind::GapCubicFilled && w.markers == [m]),
            "{m}: {:?}",
            r.warnings
        );
    }
    let (angle, load) = differences(&r, &clean, 4);
    eprintln!(
        "3 markers, 25 mm × 5 frames, pose bridged: angles within {angle:.3}°, loads within {:.3} % of peak",
        100.0 * load
    );
    assert!(angle.is_finite() && load.is_finite());
    assert!(r.arms[0].elbow.angles[centre][0].is_finite());
    // Those frames are marked as reconstructed in the quality (and the JSON).
    let q = |r: &TrialResult| {
        r.arms[0]
            .quality
            .iter()
            .find(|q| q.segment == "r forearm")
            .unwrap()
            .reconstructed_frames
    };
    assert_eq!((q(&clean), q(&r)), (0, frames));
    // An angle jump or load spike there says the pose was reconstructed.
    for w in r
        .warnings
        .iter()
        .filter(|w| matches!(w.kind, WarningKind::AngleJump | WarningKind::LoadSpike))
    {
        eprintln!("{w}");
        let span = w.frames.unwrap();
        if span.first <= a + frames && span.last > a {
            assert!(w.message.contains("reconstructed pose"), "{w}");
        }
    }
}

/// A displacement across the cluster's plane keeps the marker's distances to its neighbours
/// (to first order): the distances cannot see it. What it costs (not an outlier by the rule).
#[test]
fn a_displacement_the_distances_cannot_see_costs_little() {
    let lab = virtual_lab(&config(), Path::new("<test>")).unwrap();
    let centre = fastest_frame(&lab, false);
    let clean = analysed_trial(&lab, &lab.dynamic_markers);
    let i = lab
        .dynamic_markers
        .find("RUA1", &Default::default())
        .unwrap();
    let mut d = lab.dynamic_markers.clone();
    d.positions[i][centre] += Vector3::new(0.6, -0.5, 0.62).normalize() * 0.012;
    let r = analysed_trial(&lab, &d);
    let (angle, load) = differences(&r, &clean, 4);
    eprintln!(
        "RUA1 12 mm × 1 frame across the cluster: angles within {angle:.3}°, loads within {:.3} % of peak",
        100.0 * load
    );
    assert!(angle < 2.0 && load < 0.06, "{angle}° {load}");
}
