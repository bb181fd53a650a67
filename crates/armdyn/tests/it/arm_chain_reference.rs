//! The three-segment arm of `shared/reference/arm-chain/`, solved independently by pinocchio:
//! fed the exact kinematics, armdyn's loads must match to 1e-9 relative (the reference's
//! stated agreement; its CSVs carry 12 significant digits).

use armdyn::dynamics::inverse_dynamics;
use armdyn::model::*;
use armdyn_testkit::{column, read_csv, read_json, shared_required as shared};
use nalgebra::{Matrix3, Vector3};
use serde_json::Value;

const CASES: [&str; 3] = ["ir0", "ir30", "ir30_elbow90"];

fn vec3(v: &Value) -> Vector3<f64> {
    Vector3::new(
        v[0].as_f64().unwrap(),
        v[1].as_f64().unwrap(),
        v[2].as_f64().unwrap(),
    )
}

fn mat3(v: &Value) -> Matrix3<f64> {
    Matrix3::from_fn(|i, j| v[i][j].as_f64().unwrap())
}

fn meta(case: &str) -> Value {
    let p = shared().join(format!("reference/arm-chain/meta_{case}.json"));
    read_json(p)
}

fn parameters(meta: &Value) -> ArmParameters {
    let seg = |name: &str| {
        let s = &meta["segments"][name];
        InertialParameters {
            mass_kg: s["mass_kg"].as_f64().unwrap(),
            com_m: vec3(&s["com_local_m"]),
            inertia_kgm2: mat3(&s["inertia_about_com_local_kgm2"]),
        }
    };
    ArmParameters {
        upper_arm: seg("upper_arm"),
        forearm: seg("forearm"),
        hand: seg("hand"),
    }
}

/// Compare every load column of the reference with ours. The error is relative to the peak
/// magnitude of that quantity (force or moment) at that joint over the trial: a component that
/// stays near zero (e.g. the axial moment, ~1e-3 N·m) is compared on the scale of the load it
/// belongs to, since the reference's 12-digit inputs carry ~1e-12 absolute rounding.
fn compare_loads(case: &str, loads: &ArmLoads, tol: f64) {
    let (h, rows) = read_csv(&shared().join(format!("reference/arm-chain/loads_{case}.csv")));
    for joint in [Joint::Shoulder, Joint::Elbow, Joint::Wrist] {
        let jl = loads.joint(joint).unwrap();
        for (q, lab, anat, unit) in [
            ("force", &jl.lab.force, &jl.anatomical.force, "N"),
            ("moment", &jl.lab.moment, &jl.anatomical.moment, "Nm"),
        ] {
            let scale = lab.iter().fold(0.0f64, |m, v| m.max(v.norm()));
            for (ci, comp) in ["x", "y", "z"].iter().enumerate() {
                check(
                    case,
                    &h,
                    &rows,
                    &format!("r_{}_{q}_{comp}_{unit}", joint.name()),
                    |k| lab[k][ci],
                    scale,
                    tol,
                );
            }
            for (ci, comp) in ["fe", "aa", "rot"].iter().enumerate() {
                check(
                    case,
                    &h,
                    &rows,
                    &format!("r_{}_{q}_{comp}_{unit}", joint.name()),
                    |k| anat[k][ci],
                    scale,
                    tol,
                );
            }
        }
    }
    assert_eq!(
        rows.len(),
        loads.shoulder.lab.force.len(),
        "{case}: frame count"
    );
}

fn check(
    case: &str,
    h: &[String],
    rows: &[Vec<f64>],
    name: &str,
    ours: impl Fn(usize) -> f64,
    peak: f64,
    tol: f64,
) {
    let want = column(h, rows, name);
    let worst = want
        .iter()
        .enumerate()
        .map(|(k, w)| ((ours(k) - w).abs() / peak, k))
        .fold((0.0, 0), |a, b| if b.0 > a.0 { b } else { a });
    assert!(
        worst.0 <= tol,
        "{case} {name}: relative error {:.3e} at frame {} (ours {}, reference {})",
        worst.0,
        worst.1,
        ours(worst.1),
        want[worst.1]
    );
}

#[test]
fn loads_from_exact_kinematics_match_pinocchio() {
    for case in CASES {
        let meta = meta(case);
        let params = parameters(&meta);
        let (h, rows) =
            read_csv(&shared().join(format!("reference/arm-chain/kinematics_{case}.csv")));
        let n = rows.len();
        let seg_kin = |name: &str| {
            let col = |c: &str| column(&h, &rows, &format!("{name}_{c}"));
            let v = |p: &str| {
                let (x, y, z) = (
                    col(&format!("{p}x")),
                    col(&format!("{p}y")),
                    col(&format!("{p}z")),
                );
                (0..n)
                    .map(|k| Vector3::new(x[k], y[k], z[k]))
                    .collect::<Vec<_>>()
            };
            let r: Vec<Vec<f64>> = (0..9)
                .map(|e| col(&format!("R{}{}", e / 3, e % 3)))
                .collect();
            SegmentKinematics {
                origin: v("O"),
                rotation: (0..n)
                    .map(|k| Matrix3::from_fn(|i, j| r[i * 3 + j][k]))
                    .collect(),
                angular_velocity: v("w"),
                angular_acceleration: v("dw"),
                com_acceleration: v("aCOM"),
            }
        };
        let kin = ArmKinematics {
            upper_arm: seg_kin("upper_arm"),
            forearm: seg_kin("forearm"),
            hand: seg_kin("hand"),
        };
        // The external force acts at the hand's end point, (0, -L_hand, 0) in the hand frame.
        let tip = vec3(&meta["segments"]["hand"]["distal_local_m"]);
        let f = vec3(&meta["external_force"]["force_world_N"]);
        let ext = ExternalWrench {
            force: vec![f; n],
            moment: vec![Vector3::zeros(); n],
            point: (0..n)
                .map(|k| kin.hand.origin[k] + kin.hand.rotation[k] * tip)
                .collect(),
        };
        let g = vec3(&meta["gravity"]);
        let loads = inverse_dynamics(&params, &kin, &ext, &g).unwrap();
        compare_loads(case, &loads, 1e-9);
    }
}

#[test]
fn hand_check_at_t0() {
    // The reference README's hand check: wrist force (9.098, -24.41, 5) N at t = 0 (ir0).
    let (h, rows) = read_csv(&shared().join("reference/arm-chain/loads_ir0.csv"));
    let fx = column(&h, &rows, "r_wrist_force_x_N")[0];
    assert!((fx - 9.098).abs() < 1e-3);
}

#[test]
fn loads_from_the_motion_law_match_pinocchio() {
    // The same cases driven by armdyn's own forward kinematics (analytic derivatives of the
    // motion law θ = 75°(1 − cos(2πt/4)), ψ, φ in the reference's meta files).
    use armdyn::forward::*;
    use armdyn::profile::Profile;
    use armdyn::rotation::Sequence;
    for case in CASES {
        let meta = meta(case);
        let params = parameters(&meta);
        let m = &meta["motion"];
        let psi = m["psi_internal_rotation_deg"].as_f64().unwrap();
        let phi = m["phi_elbow_flexion_deg"].as_f64().unwrap();
        let c = |v: f64| Profile::Constant { value_deg: v }.prepare().unwrap();
        let flex = Profile::Cosine {
            from_deg: 0.0,
            to_deg: 150.0,
            period_s: 4.0,
            start_s: 0.0,
        }
        .prepare()
        .unwrap();
        let shoulder = JointMotion {
            sequence: Sequence::ZXY,
            angles: [flex, c(0.0), c(psi)],
        };
        let elbow = JointMotion {
            sequence: Sequence::ZXY,
            angles: [c(phi), c(0.0), c(0.0)],
        };
        let wrist = JointMotion {
            sequence: Sequence::ZXY,
            angles: [c(0.0), c(0.0), c(0.0)],
        };
        let len = |s: &str| meta["segments"][s]["length_m"].as_f64().unwrap();
        let geometry = ChainGeometry {
            thorax_rotation: Matrix3::identity(),
            shoulder_centre: Vector3::zeros(),
            upper_arm_m: len("upper_arm"),
            forearm_m: len("forearm"),
            hand_m: len("hand"),
        };
        let n = meta["n_samples"].as_u64().unwrap() as usize;
        let rate = meta["sample_rate_hz"].as_f64().unwrap();
        let times: Vec<f64> = (0..n).map(|k| k as f64 / rate).collect();
        let tr = simulate_chain(&geometry, &params, &shoulder, &elbow, &wrist, &times);
        let f = vec3(&meta["external_force"]["force_world_N"]);
        let ext = ExternalWrench {
            force: vec![f; n],
            moment: vec![Vector3::zeros(); n],
            point: tr.hand_end.clone(),
        };
        let loads =
            inverse_dynamics(&params, &tr.kinematics, &ext, &vec3(&meta["gravity"])).unwrap();
        compare_loads(case, &loads, 1e-9);
    }
}
