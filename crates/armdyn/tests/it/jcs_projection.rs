//! `load_axes = "jcs-projection"` against OpenSim 4.6's inverse dynamics.
//!
//! `dev/jcs_projection/opensim_id.py` built, in OpenSim, the arm chain armdyn's forward model
//! describes (the same masses, centres of mass, inertia tensors, lengths, static thorax and
//! gravity), with CustomJoints whose rotation axes are those of the joints' angle sequences,
//! prescribed it a motion of sine profiles, and recorded in `opensim_id.json` what OpenSim's
//! `InverseDynamicsSolver` reports with the exact kinematics (the generalized force of each
//! coordinate, OpenSim's rotation axes, and the joint reaction force projected on them), and
//! in `<case>_id.sto` what its `InverseDynamicsTool` writes from the sampled coordinates. These
//! tests run the same motion through armdyn (no Python needed) and compare.
//!
//! OpenSim's generalized forces are the load the parent side exerts on the child; armdyn's
//! loads are the distal chain's on the proximal segment (SPEC §5): armdyn's projections are
//! OpenSim's negated.

use armdyn::analyze::{express_joint, jcs_components, rotation_axes, sequence_components};
use armdyn::dynamics::inverse_dynamics;
use armdyn::forward::{ChainGeometry, ChainTrajectory, JointMotion, simulate_chain};
use armdyn::model::{
    Anatomical, ArmLoads, ArmParameters, ExternalWrench, InertialParameters, JointLoads,
};
use armdyn::profile::Profile;
use armdyn::rotation::Sequence;
use armdyn::subject::LoadAxes;
use nalgebra::{Matrix3, Vector3};
use serde_json::Value;
use std::path::PathBuf;

/// A segment's orientations over the trial.
type Rotations = [Matrix3<f64>];

const JOINTS: [&str; 3] = ["shoulder", "elbow", "wrist"];

fn dev(name: &str) -> PathBuf {
    PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/dev/jcs_projection")).join(name)
}

fn golden() -> Value {
    armdyn_testkit::read_json(dev("opensim_id.json"))
}

fn f(v: &Value) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("not a number: {v}"))
}

fn v3(v: &Value) -> Vector3<f64> {
    Vector3::new(f(&v[0]), f(&v[1]), f(&v[2]))
}

fn segment(v: &Value) -> InertialParameters {
    let i: Vec<f64> = v["inertia"].as_array().unwrap().iter().map(f).collect();
    // OpenSim's Inertia(xx, yy, zz, xy, xz, yz), about the centre of mass, body axes.
    InertialParameters {
        mass_kg: f(&v["mass_kg"]),
        com_m: v3(&v["com_m"]),
        inertia_kgm2: Matrix3::new(i[0], i[3], i[4], i[3], i[1], i[5], i[4], i[5], i[2]),
    }
}

/// One case of the golden file run through armdyn: its sequences, the trajectory and the
/// loads, with the anatomical components in `axes`.
struct Run {
    sequences: [Sequence; 3],
    trajectory: ChainTrajectory,
    loads: ArmLoads,
}

fn run(g: &Value, case: &str, axes: LoadAxes) -> Run {
    let c = &g["cases"][case];
    let s = &g["segments"];
    let params = ArmParameters {
        upper_arm: segment(&s["upper_arm"]),
        forearm: segment(&s["forearm"]),
        hand: segment(&s["hand"]),
    };
    let l = &g["lengths_m"];
    let t = &g["thorax_xyz_rad"];
    let geometry = ChainGeometry {
        thorax_rotation: Sequence::XYZ.compose([f(&t[0]), f(&t[1]), f(&t[2])]),
        shoulder_centre: Vector3::zeros(),
        upper_arm_m: f(&l["upper_arm"]),
        forearm_m: f(&l["forearm"]),
        hand_m: f(&l["hand"]),
    };
    let sequences = JOINTS.map(|j| {
        c["sequences"][j]
            .as_str()
            .unwrap()
            .parse::<Sequence>()
            .unwrap()
    });
    let motion = |i: usize| {
        let p = |a: &Value| {
            Profile::Sine {
                offset_deg: f(&a["offset_deg"]),
                amplitude_deg: f(&a["amplitude_deg"]),
                period_s: f(&a["period_s"]),
                phase_deg: f(&a["phase_deg"]),
            }
            .prepare()
            .unwrap()
        };
        let m = &c["motion"][JOINTS[i]];
        JointMotion {
            sequence: sequences[i],
            angles: [p(&m[0]), p(&m[1]), p(&m[2])],
        }
    };
    let times: Vec<f64> = c["times_s"].as_array().unwrap().iter().map(f).collect();
    let trajectory = simulate_chain(
        &geometry,
        &params,
        &motion(0),
        &motion(1),
        &motion(2),
        &times,
    );
    let gravity = v3(&g["gravity"]);
    let mut loads = inverse_dynamics(
        &params,
        &trajectory.kinematics,
        &ExternalWrench::none(times.len()),
        &gravity,
    )
    .unwrap();
    let k = &trajectory.kinematics;
    let joints: [(&mut JointLoads, &Rotations, &Rotations); 3] = [
        (
            &mut loads.shoulder,
            &trajectory.thorax_rotation,
            &k.upper_arm.rotation,
        ),
        (&mut loads.elbow, &k.upper_arm.rotation, &k.forearm.rotation),
        (&mut loads.wrist, &k.forearm.rotation, &k.hand.rotation),
    ];
    for ((j, p, d), seq) in joints.into_iter().zip(sequences) {
        express_joint(j, p, d, axes, seq);
    }
    Run {
        sequences,
        trajectory,
        loads,
    }
}

fn joint(loads: &ArmLoads, i: usize) -> &JointLoads {
    [&loads.shoulder, &loads.elbow, &loads.wrist][i]
}

fn series(v: &Value) -> Vec<f64> {
    v.as_array().unwrap().iter().map(f).collect()
}

/// OpenSim's generalized forces of a joint's rotations, negated (armdyn's sign) and placed as
/// armdyn's columns.
fn opensim_moments(c: &Value, joint: &str, seq: Sequence) -> Vec<Anatomical> {
    let q = [1, 2, 3].map(|i| series(&c["tau"][format!("{joint}_q{i}")]));
    (0..q[0].len())
        .map(|k| sequence_components(seq, [-q[0][k], -q[1][k], -q[2][k]]))
        .collect()
}

fn peak(v: &[Anatomical]) -> f64 {
    v.iter()
        .flat_map(|a| a.to_array())
        .fold(0.0, |m, x| m.max(x.abs()))
}

fn worst(a: &[Anatomical], b: &[Anatomical]) -> f64 {
    a.iter()
        .zip(b)
        .flat_map(|(x, y)| (*x - *y).to_array())
        .fold(0.0, |m, x| m.max(x.abs()))
}

/// The moments are OpenSim's generalized forces (negated) to 1e-9 of their peak, and the
/// forces OpenSim's joint reaction projected on the same axes: the axes, the dynamics and the
/// projection all agree. Measured: ≤ 2e-15 of the peak (rounding), in both cases.
#[test]
fn projection_is_opensims_generalized_forces() {
    let g = golden();
    assert_eq!(g["opensim"], "4.6");
    for case in ["zxy", "yxy_xzy"] {
        let c = &g["cases"][case];
        let r = run(&g, case, LoadAxes::JcsProjection);
        for (i, name) in JOINTS.iter().enumerate() {
            let seq = r.sequences[i];
            let j = joint(&r.loads, i);
            let want = opensim_moments(c, name, seq);
            let p = peak(&want);
            assert!(p > 0.05, "{case} {name}: peak {p} N·m is a real load");
            let e = worst(&j.anatomical.moment, &want);
            eprintln!("{case} {name} moment: {:.1e} of the peak {p:.3} N·m", e / p);
            assert!(e <= 1e-9 * p, "{case} {name} moment: {e:e} N·m of {p}");
            let fp = &c["force_projection"][*name];
            let want: Vec<Anatomical> = fp
                .as_array()
                .unwrap()
                .iter()
                .map(|v| sequence_components(seq, [-f(&v[0]), -f(&v[1]), -f(&v[2])]))
                .collect();
            let p = peak(&want);
            let e = worst(&j.anatomical.force, &want);
            eprintln!("{case} {name} force: {:.1e} of the peak {p:.3} N", e / p);
            assert!(e <= 1e-9 * p, "{case} {name} force: {e:e} N of {p}");
        }
    }
}

/// armdyn's rotation axes are OpenSim's (its coordinate's relative angular velocity at unit
/// speed), to rounding.
#[test]
fn rotation_axes_are_opensims() {
    let g = golden();
    let every = g["axes_every"].as_u64().unwrap() as usize;
    for case in ["zxy", "yxy_xzy"] {
        let c = &g["cases"][case];
        let r = run(&g, case, LoadAxes::Distal);
        let k = &r.trajectory.kinematics;
        let pairs = [
            (&r.trajectory.thorax_rotation, &k.upper_arm.rotation),
            (&k.upper_arm.rotation, &k.forearm.rotation),
            (&k.forearm.rotation, &k.hand.rotation),
        ];
        for (i, (p, d)) in pairs.into_iter().enumerate() {
            for q in 0..3 {
                let recorded = c["rotation_axes"][format!("{}_q{}", JOINTS[i], q + 1)]
                    .as_array()
                    .unwrap();
                for (n, axis) in recorded.iter().enumerate() {
                    let frame = n * every;
                    let e = rotation_axes(&p[frame], &d[frame], r.sequences[i])[q];
                    assert!(
                        (e - v3(axis)).norm() < 1e-12,
                        "{case} {} e{}: frame {frame}: {e:?} vs {axis}",
                        JOINTS[i],
                        q + 1
                    );
                }
            }
        }
    }
}

/// What OpenSim's InverseDynamicsTool writes (splines fitted to the sampled coordinates,
/// differentiated) agrees with armdyn over the middle 80 % of the trial to the splines' error:
/// measured ≤ 6e-8 of the joint's peak (the STO's 8 decimals add 5e-9 N·m; the script
/// measured ≤ 6e-7 of each coordinate's own, smaller, peak); the splines' free ends are up to
/// 3 % off and not compared.
#[test]
fn inverse_dynamics_tool_output_agrees_in_the_middle() {
    let g = golden();
    for case in ["zxy", "yxy_xzy"] {
        let c = &g["cases"][case];
        let measured = f(&c["tool"]["max_relative_to_solver_middle_80pct"]);
        assert!(
            measured < 1e-6,
            "{case}: the tool is {measured:e} from the solver"
        );
        let text = std::fs::read_to_string(dev(&format!("{case}_id.sto"))).unwrap();
        let mut lines = text.lines().skip_while(|l| *l != "endheader").skip(1);
        let labels: Vec<&str> = lines.next().unwrap().split('\t').collect();
        let rows: Vec<Vec<f64>> = lines
            .map(|l| l.split_whitespace().map(|x| x.parse().unwrap()).collect())
            .collect();
        let r = run(&g, case, LoadAxes::JcsProjection);
        let n = rows.len();
        assert_eq!(n, r.trajectory.time_s.len());
        for (i, name) in JOINTS.iter().enumerate() {
            let seq = r.sequences[i];
            let col = |q: usize| {
                let label = format!("{name}_q{q}_moment");
                let at = labels.iter().position(|l| *l == label).unwrap();
                rows.iter().map(|row| -row[at]).collect::<Vec<f64>>()
            };
            let q = [col(1), col(2), col(3)];
            let tool: Vec<Anatomical> = (0..n)
                .map(|k| sequence_components(seq, [q[0][k], q[1][k], q[2][k]]))
                .collect();
            let ours = &joint(&r.loads, i).anatomical.moment;
            let p = peak(ours);
            let middle = n / 10..n - n / 10;
            let e = worst(&ours[middle.clone()], &tool[middle]);
            eprintln!("{case} {name} tool: {:.1e} of the peak", e / p);
            assert!(e <= 2e-7 * p, "{case} {name}: {e:e} N·m of {p}");
        }
    }
}

/// On this motion the two JCS forms differ by a sizeable share of the load (so the choice
/// matters and the tests above could tell them apart), and the decomposition is not OpenSim's.
#[test]
fn the_two_jcs_forms_differ_on_this_motion() {
    let g = golden();
    let c = &g["cases"]["zxy"];
    let r = run(&g, "zxy", LoadAxes::JcsProjection);
    let k = &r.trajectory.kinematics;
    let dec: Vec<Anatomical> = (0..r.trajectory.time_s.len())
        .map(|f| {
            jcs_components(
                &r.trajectory.thorax_rotation[f],
                &k.upper_arm.rotation[f],
                &r.loads.shoulder.lab.moment[f],
            )
        })
        .collect();
    let want = opensim_moments(c, "shoulder", Sequence::ZXY);
    let p = peak(&want);
    let gap = worst(&dec, &want);
    eprintln!("shoulder: jcs − jcs-projection up to {gap:.3} N·m of {p:.3}");
    assert!(gap > 0.1 * p, "jcs vs OpenSim: {gap} N·m of {p}");
}
