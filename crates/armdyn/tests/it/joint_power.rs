//! Joint power (`[processing] power`) and normalised loads (`[processing] normalise`).
//!
//! The power is checked against the energy balance of the arm, which the Newton–Euler
//! recursion does not use: with the thorax and the shoulder centre still, the power of the net
//! joint moments and of the external load equals the rate of change of the arm's mechanical
//! energy, `Σ P_joint + F_ext·v_ext + M_ext·ω_hand = Σ_seg [m v_c·(a_c − g) + ω·(I α + ω×Iω)]`
//! (each segment's `dE/dt`; the joint forces do no net work, adjacent segments sharing the
//! joint centre's velocity). Velocities come from the chain's joint centres and angular
//! velocities, not from the dynamics.

use armdyn::analyze::{TrialOptions, table};
use armdyn::dynamics::{arm_joint_power, inverse_dynamics};
use armdyn::forward::{ChainGeometry, JointMotion, simulate_chain};
use armdyn::model::{ArmParameters, ExternalWrench, InertialParameters, SegmentKinematics};
use armdyn::profile::Profile;
use armdyn::rotation::Sequence;
use armdyn::synth::{SynthConfig, virtual_lab};
use nalgebra::{Matrix3, Vector3};
use std::path::Path;

use crate::common::{analysed, analysed_on};

fn segment(m: f64, l: f64) -> InertialParameters {
    InertialParameters {
        mass_kg: m,
        com_m: Vector3::new(0.01 * l, -0.43 * l, -0.02 * l),
        inertia_kgm2: Matrix3::new(
            0.02 * m * l * l,
            1e-4,
            -5e-5,
            1e-4,
            0.006 * m * l * l,
            2e-5,
            -5e-5,
            2e-5,
            0.019 * m * l * l,
        ),
    }
}

fn sine(offset_deg: f64, amplitude_deg: f64, period_s: f64, phase_deg: f64) -> Profile {
    Profile::Sine {
        offset_deg,
        amplitude_deg,
        period_s,
        phase_deg,
    }
}

fn motion(seq: Sequence, p: [Profile; 3]) -> JointMotion {
    JointMotion {
        sequence: seq,
        angles: p.map(|p| p.prepare().unwrap()),
    }
}

/// `Σ P_joint + P_ext = dE/dt` frame by frame on an exact 3-D motion of all three joints with
/// an external wrench on the hand, to 1e-12 of the largest power term (measured 5e-16).
#[test]
fn joint_powers_balance_the_arms_energy() {
    let params = ArmParameters {
        upper_arm: segment(2.0, 0.3),
        forearm: segment(1.2, 0.27),
        hand: segment(0.45, 0.1),
    };
    let geometry = ChainGeometry {
        thorax_rotation: Sequence::XYZ.compose([0.1, -0.3, 0.05]),
        shoulder_centre: Vector3::new(0.1, 1.3, -0.2),
        upper_arm_m: 0.3,
        forearm_m: 0.27,
        hand_m: 0.1,
    };
    let shoulder = motion(
        Sequence::YXY,
        [
            sine(30.0, 40.0, 1.5, 0.0),
            sine(70.0, 35.0, 1.2, 40.0),
            sine(-20.0, 40.0, 1.0, 70.0),
        ],
    );
    let elbow = motion(
        Sequence::ZXY,
        [
            sine(60.0, 45.0, 1.4, 20.0),
            sine(5.0, 4.0, 0.9, 0.0),
            sine(20.0, 40.0, 1.7, 90.0),
        ],
    );
    let wrist = motion(
        Sequence::ZXY,
        [
            sine(0.0, 30.0, 0.8, 45.0),
            sine(-5.0, 15.0, 1.2, 10.0),
            sine(0.0, 5.0, 1.5, 0.0),
        ],
    );
    let times: Vec<f64> = (0..301).map(|k| k as f64 / 100.0).collect();
    let n = times.len();
    let tr = simulate_chain(&geometry, &params, &shoulder, &elbow, &wrist, &times);
    let g = Vector3::new(0.0, -9.81, 0.0);
    let ext = ExternalWrench {
        force: (0..n)
            .map(|k| Vector3::new(4.0, -3.0 + times[k], 6.0))
            .collect(),
        moment: vec![Vector3::new(0.1, 0.2, -0.05); n],
        point: tr.hand_end.clone(),
    };
    let mut loads = inverse_dynamics(&params, &tr.kinematics, &ext, &g).unwrap();
    arm_joint_power(&mut loads, &tr.kinematics, &vec![Vector3::zeros(); n]).unwrap();
    let k = &tr.kinematics;
    let segs: [(&SegmentKinematics, &InertialParameters); 3] = [
        (&k.upper_arm, &params.upper_arm),
        (&k.forearm, &params.forearm),
        (&k.hand, &params.hand),
    ];
    let mut worst: f64 = 0.0;
    let mut scale: f64 = 0.0;
    for f in 0..n {
        // Joint-centre velocities down the chain (the shoulder's is 0).
        let v_elbow =
            k.upper_arm.angular_velocity[f].cross(&(k.forearm.origin[f] - k.upper_arm.origin[f]));
        let v_wrist = v_elbow
            + k.forearm.angular_velocity[f].cross(&(k.hand.origin[f] - k.forearm.origin[f]));
        let origin_v = [Vector3::zeros(), v_elbow, v_wrist];
        let mut de_dt = 0.0;
        for ((s, p), vo) in segs.iter().zip(origin_v) {
            let (r, w, a) = (
                s.rotation[f],
                s.angular_velocity[f],
                s.angular_acceleration[f],
            );
            let v_c = vo + w.cross(&(r * p.com_m));
            let i = r * p.inertia_kgm2 * r.transpose();
            de_dt += p.mass_kg * v_c.dot(&(s.com_acceleration[f] - g))
                + w.dot(&(i * a + w.cross(&(i * w))));
        }
        let w_h = k.hand.angular_velocity[f];
        let v_end = v_wrist + w_h.cross(&(tr.hand_end[f] - k.hand.origin[f]));
        let p_ext = ext.force[f].dot(&v_end) + ext.moment[f].dot(&w_h);
        let p_joints = [&loads.shoulder, &loads.elbow, &loads.wrist].map(|j| j.power_w[f]);
        let sum: f64 = p_joints.iter().sum::<f64>() + p_ext;
        worst = worst.max((sum - de_dt).abs());
        scale = p_joints
            .iter()
            .chain([&p_ext, &de_dt])
            .fold(scale, |m, x| m.max(x.abs()));
    }
    eprintln!(
        "energy balance: {:.1e} of the largest term {scale:.3} W",
        worst / scale
    );
    assert!(scale > 1.0, "the motion does real work: {scale} W");
    assert!(worst <= 1e-12 * scale, "{worst} W of {scale} W");
}

/// A still arm, or one rotating rigidly with the thorax, has no joint power; a forearm
/// lowered by gravity at the elbow absorbs power (negative), raised generates it.
#[test]
fn power_sign_and_zero_cases() {
    let params = ArmParameters {
        upper_arm: segment(2.0, 0.3),
        forearm: segment(1.2, 0.27),
        hand: segment(0.45, 0.1),
    };
    let geometry = ChainGeometry {
        thorax_rotation: Matrix3::identity(),
        shoulder_centre: Vector3::zeros(),
        upper_arm_m: 0.3,
        forearm_m: 0.27,
        hand_m: 0.1,
    };
    let c = |v: f64| Profile::Constant { value_deg: v };
    // Slow elbow flexion 0 → 120° → 0 (cosine over 8 s: quasi-static), arm hanging.
    let elbow = motion(
        Sequence::ZXY,
        [
            Profile::Cosine {
                from_deg: 0.0,
                to_deg: 120.0,
                period_s: 8.0,
                start_s: 0.0,
            },
            c(0.0),
            c(0.0),
        ],
    );
    let still = || motion(Sequence::ZXY, [c(0.0), c(0.0), c(0.0)]);
    let times: Vec<f64> = (1..80).map(|k| k as f64 / 10.0).collect();
    let tr = simulate_chain(&geometry, &params, &still(), &elbow, &still(), &times);
    let g = Vector3::new(0.0, -9.81, 0.0);
    let n = times.len();
    let mut loads =
        inverse_dynamics(&params, &tr.kinematics, &ExternalWrench::none(n), &g).unwrap();
    arm_joint_power(&mut loads, &tr.kinematics, &vec![Vector3::zeros(); n]).unwrap();
    for (f, t) in times.iter().enumerate() {
        assert_eq!(loads.shoulder.power_w[f], 0.0);
        assert_eq!(loads.wrist.power_w[f], 0.0);
        let p = loads.elbow.power_w[f];
        if (0.5..3.5).contains(t) {
            assert!(
                p > 0.0,
                "raising the forearm generates power: {p} W at {t} s"
            );
        } else if (4.5..7.5).contains(t) {
            assert!(p < 0.0, "lowering it absorbs power: {p} W at {t} s");
        }
    }
}

/// A virtual-lab trial of all three joints, thorax still, with a sensor load on the hand.
fn still_thorax() -> SynthConfig {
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
[thorax]
tilt_deg = [5.0, -3.0, 20.0]
[sensor]
rest_s = 0.0
bias = [0, 0, 0, 0, 0, 0]
force = { kind = "constant", force_N = [4.0, -3.0, 6.0], moment_Nm = [0.1, 0.2, -0.05] }
"#,
    )
    .unwrap()
}

/// Through `analyze` (virtual lab, exact markers, no filter): the power and normalised
/// columns are written and agree with the truth's loads and kinematics (thorax still): the
/// power to 1e-6 of its peak (measured ≤ 1.4e-7: the rates stage's five-point differences
/// of the sampled poses).
#[test]
fn analyze_writes_power_and_normalised_columns() {
    let cfg = still_thorax();
    let lab = virtual_lab(&cfg, Path::new("<test>")).unwrap();
    let mut subject = lab.subject.clone();
    subject.processing.lowpass_hz = 0.0;
    subject.processing.normalise = true;
    subject.processing.power = true;
    let r = analysed(&lab, &subject, &TrialOptions::default());
    let (cols, rows) = table(&r);
    let col = |name: &str| {
        cols.iter()
            .position(|c| c == name)
            .unwrap_or_else(|| panic!("no column {name} in {cols:?}"))
    };
    // Truth power from the truth's loads and kinematics.
    let truth = &lab.trial;
    let n = truth.loads.elbow.lab.moment.len();
    let mut tl = truth.loads.clone();
    arm_joint_power(
        &mut tl,
        &truth.trajectory.kinematics,
        &vec![Vector3::zeros(); n],
    )
    .unwrap();
    let weight = subject.mass_kg * 9.81;
    for (j, joint) in [
        (&tl.shoulder, "shoulder"),
        (&tl.elbow, "elbow"),
        (&tl.wrist, "wrist"),
    ] {
        let p = col(&format!("r_{joint}_power_net_W"));
        let peak = j.power_w.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        assert!(peak > 0.01, "{joint}: {peak} W");
        let worst = rows[4..n - 4]
            .iter()
            .zip(&j.power_w[4..n - 4])
            .fold(0.0f64, |m, (row, truth)| m.max((row[p] - truth).abs()));
        eprintln!(
            "{joint} power: {:.1e} of the peak {peak:.3} W",
            worst / peak
        );
        assert!(worst <= 1e-6 * peak, "{joint}: {worst} W of {peak} W");
        // Normalised columns are the loads over m·g and m·g·h, in %.
        for c in ["x", "y", "z", "fe", "aa", "rot"] {
            let (f, fbw) = (
                col(&format!("r_{joint}_force_{c}_N")),
                col(&format!("r_{joint}_force_{c}_pctBW")),
            );
            let (m, mbwh) = (
                col(&format!("r_{joint}_moment_{c}_Nm")),
                col(&format!("r_{joint}_moment_{c}_pctBWh")),
            );
            for row in rows.iter().step_by(37) {
                assert!(
                    (row[fbw] - 100.0 * row[f] / weight).abs() <= 1e-12 * row[f].abs().max(1.0)
                );
                let want = 100.0 * row[m] / (weight * subject.height_m);
                assert!((row[mbwh] - want).abs() <= 1e-12 * want.abs().max(1.0));
            }
        }
    }
    // Off by default: no extra columns.
    let mut plain = subject.clone();
    plain.processing.normalise = false;
    plain.processing.power = false;
    let r = analysed(&lab, &plain, &TrialOptions::default());
    let (plain_cols, _) = table(&r);
    assert_eq!(plain_cols.len() + 36 + 3, cols.len());
    assert!(
        !plain_cols
            .iter()
            .any(|c| c.ends_with("_W") || c.contains("pctBW"))
    );
}

/// `normalise` with no gravity has nothing to normalise by: the subject file is refused,
/// naming the key.
#[test]
fn normalise_without_gravity_is_refused() {
    let text = r#"
id = "S"
mass_kg = 30.0
height_m = 1.35
sex = "male"
gravity = [0.0, 0.0, 0.0]
[processing]
normalise = true
"#;
    let s: armdyn::subject::SubjectFile = toml::from_str(text).unwrap();
    let e = s.validate(Path::new("s.toml")).unwrap_err().to_string();
    assert!(
        e.contains("processing.normalise") && e.contains("gravity"),
        "{e}"
    );
}

/// Without hand markers the wrist's loads assume a hand rigid with the forearm, but its motion
/// is unknown: the wrist power is empty, not 0; the others are computed.
#[test]
fn wrist_power_is_empty_without_a_tracked_hand() {
    let lab = virtual_lab(&still_thorax(), Path::new("<test>")).unwrap();
    let mut subject = lab.subject.clone();
    subject.processing.lowpass_hz = 0.0;
    subject.processing.power = true;
    let drop_hand = |m: &armdyn::kinematics::markers::MarkerData| {
        let mut m = m.clone();
        let keep: Vec<bool> = m
            .labels
            .iter()
            .map(|l| {
                !["MH2", "MH5", "HA1", "HA2", "HA3"]
                    .iter()
                    .any(|h| l.ends_with(h))
            })
            .collect();
        assert!(keep.iter().filter(|k| !**k).count() >= 3, "{:?}", m.labels);
        let mut it = keep.iter();
        m.labels.retain(|_| *it.next().unwrap());
        let mut it = keep.iter();
        m.positions.retain(|_| *it.next().unwrap());
        m
    };
    let r = analysed_on(
        &lab,
        &subject,
        &drop_hand(&lab.static_markers),
        &drop_hand(&lab.dynamic_markers),
        &TrialOptions::default(),
    );
    let l = &r.arms[0].loads;
    assert!(r.arms[0].wrist.is_none());
    assert!(l.wrist.power_w.iter().all(|p| p.is_nan()));
    assert!(l.wrist.lab.moment.iter().all(|m| m.x.is_finite()));
    assert!(
        l.elbow.power_w[10..l.elbow.power_w.len() - 10]
            .iter()
            .all(|p| p.is_finite())
    );
    assert!(
        l.shoulder.power_w[10..l.shoulder.power_w.len() - 10]
            .iter()
            .all(|p| p.is_finite())
    );
}
