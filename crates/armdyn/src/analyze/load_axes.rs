//! Load-axes stage: the anatomical components of the joint loads, computed by the dynamics in
//! the distal segment's axes, re-expressed in the axes `[processing] load_axes` chooses.

use super::trial::AngleSequences;
use crate::kinematics::rates::segment_kinematics;
use crate::kinematics::tracking::{SegmentTrack, TrialPoses};
use crate::model::{
    Anatomical, ArmKinematics, ArmLoads, BodyScale, JointLoads, anatomical_components,
};
use crate::rotation::{Axis, Sequence, elementary};
use crate::subject::{LoadAxes, SubjectFile};
use nalgebra::{Matrix3, Vector3};

/// Re-expresses the anatomical components of the loads (computed by the dynamics in the
/// distal segment's axes) in the axes chosen by `[processing] load_axes` (docs/conventions.md §5 default:
/// distal), `jcs-projection` with each joint's angle sequence. Runs in the arm's
/// right-equivalent space, before lab components are reflected back.
pub(crate) fn express_loads(
    loads: &mut ArmLoads,
    poses: &TrialPoses,
    hand: &SegmentTrack,
    axes: LoadAxes,
    sequences: &AngleSequences,
) {
    loads.axes = axes;
    if axes == LoadAxes::Distal {
        return;
    }
    let nan = Matrix3::repeat(f64::NAN);
    let untracked;
    let thorax: &[Matrix3<f64>] = match &poses.thorax {
        Some(t) => &t.rotation,
        None => {
            untracked = vec![nan; poses.frame_count];
            &untracked
        }
    };
    let joints = [
        (
            &mut loads.shoulder,
            thorax,
            &poses.upper_arm.rotation[..],
            sequences.shoulder,
        ),
        (
            &mut loads.elbow,
            &poses.upper_arm.rotation[..],
            &poses.forearm.rotation[..],
            sequences.elbow,
        ),
        (
            &mut loads.wrist,
            &poses.forearm.rotation[..],
            &hand.rotation[..],
            sequences.wrist,
        ),
    ];
    for (j, prox, dist, sequence) in joints {
        express_joint(j, prox, dist, axes, sequence);
    }
}

/// The optional outputs of `[processing]` derived from the loads: the body scale of
/// `normalise`, and for `power` the joint powers from the rates stage's angular velocities
/// (the thorax's differentiated here). Where the thorax is not tracked the shoulder power is
/// NaN; where the hand is not tracked (a hand rigid with the forearm is assumed for its
/// loads) the wrist power is NaN: the wrist's motion is unknown, not still.
pub(crate) fn derived_loads(
    loads: &mut ArmLoads,
    subject: &SubjectFile,
    poses: &TrialPoses,
    kin: &ArmKinematics,
) -> Result<(), crate::dynamics::DynamicsError> {
    let p = &subject.processing;
    loads.normalise = p
        .normalise
        .then(|| BodyScale::new(subject.mass_kg, subject.height_m, &subject.gravity));
    if p.power {
        let thorax_omega = match &poses.thorax {
            Some(t) => segment_kinematics(t, &Vector3::zeros(), poses.rate_hz).angular_velocity,
            None => vec![Vector3::repeat(f64::NAN); poses.frame_count],
        };
        crate::dynamics::arm_joint_power(loads, kin, &thorax_omega)?;
        if poses.hand.is_none() {
            loads.wrist.power_w.fill(f64::NAN);
        }
    }
    Ok(())
}

/// Sets a joint's anatomical components (`anatomical`) from its
/// lab components, in `axes`, given the proximal and distal segment orientations (anatomical
/// → lab) per frame; `sequence` is the joint's angle sequence (used by
/// [`LoadAxes::JcsProjection`]). Frames beyond the shorter orientation series are left alone.
pub fn express_joint(
    joint: &mut JointLoads,
    proximal: &[Matrix3<f64>],
    distal: &[Matrix3<f64>],
    axes: LoadAxes,
    sequence: Sequence,
) {
    let frames = joint.lab.force.len().min(proximal.len()).min(distal.len());
    for k in 0..frames {
        let (p, d) = (&proximal[k], &distal[k]);
        let (f, m) = (&joint.lab.force[k], &joint.lab.moment[k]);
        let (fa, ma) = match axes {
            LoadAxes::Distal => (anatomical_components(d, f), anatomical_components(d, m)),
            LoadAxes::Proximal => (anatomical_components(p, f), anatomical_components(p, m)),
            LoadAxes::Jcs => (jcs_components(p, d, f), jcs_components(p, d, m)),
            LoadAxes::JcsProjection => {
                let e = rotation_axes(p, d, sequence);
                (
                    sequence_components(sequence, e.map(|e| e.dot(f))),
                    sequence_components(sequence, e.map(|e| e.dot(m))),
                )
            }
        };
        joint.anatomical.force[k] = fa;
        joint.anatomical.moment[k] = ma;
    }
}

/// The rotation axes, in the lab, of the joint rotation `R_pᵀ·R_d = R_a1(θ1)·R_a2(θ2)·R_a3(θ3)`
/// in `sequence`: `e1 = R_p·a1` (fixed in the proximal segment), `e2 = R_p·R_a1(θ1)·a2` (the
/// floating axis, ⊥ e1 and e3), `e3 = R_d·a3` (fixed in the distal segment), so that the
/// relative angular velocity is `ω_d − ω_p = θ̇1·e1 + θ̇2·e2 + θ̇3·e3 = G·θ̇` (see
/// [`crate::forward`]). Unit vectors; orthogonal only when θ2 = 0 (Cardan) or θ2 = 90°
/// (Euler). All NaN when either orientation is not finite.
pub fn rotation_axes(
    proximal: &Matrix3<f64>,
    distal: &Matrix3<f64>,
    sequence: Sequence,
) -> [Vector3<f64>; 3] {
    if !(proximal.iter().chain(distal.iter()).all(|x| x.is_finite())) {
        // One segment untracked: the joint, and so all three axes, unknown.
        return [Vector3::repeat(f64::NAN); 3];
    }
    let [a1, a2, a3] = sequence.axes();
    let theta1 = sequence.decompose(&proximal.tr_mul(distal)).angles[0];
    [
        proximal * a1.unit(),
        proximal * (elementary(a1, theta1) * a2.unit()),
        distal * a3.unit(),
    ]
}

/// Projections `[e1·v, e2·v, e3·v] = Gᵀ·v` of lab vector `v` on the rotation axes of the
/// joint `proximal → distal` in `sequence` ([`rotation_axes`]), in the order of the joint's
/// angle columns ([`sequence_components`]). For the net moment these are the generalized
/// forces of the joint's three rotational coordinates (the virtual power `Σ τi·θ̇i = v·(ω_d −
/// ω_p)`; OpenSim's inverse dynamics for a CustomJoint with these axes), as opposed to
/// [`jcs_components`], the non-orthogonal decomposition `G⁻¹·v` (Desroches, Chèze & Dumas
/// 2010, J Biomech Eng 132:114503). Finite at gimbal lock too, where `G` is singular, but
/// `e2` then follows the decomposition's split (third angle 0) and is as arbitrary as it.
pub fn jcs_projection(
    proximal: &Matrix3<f64>,
    distal: &Matrix3<f64>,
    sequence: Sequence,
    v: &Vector3<f64>,
) -> Anatomical {
    sequence_components(
        sequence,
        rotation_axes(proximal, distal, sequence).map(|e| e.dot(v)),
    )
}

/// Three per-angle values of `sequence` (in sequence order) placed as the joint's angle
/// columns are written: for a Cardan sequence each in the column of its axis (Z `fe`, X `aa`,
/// Y `rot`); for an Euler sequence in sequence order (`e1 e2 e3` → `fe aa rot`).
pub fn sequence_components(sequence: Sequence, c: [f64; 3]) -> Anatomical {
    if sequence.is_euler() {
        return Anatomical {
            fe: c[0],
            aa: c[1],
            rot: c[2],
        };
    }
    let mut out = Anatomical::NAN;
    for (axis, v) in sequence.axes().into_iter().zip(c) {
        match axis {
            Axis::Z => out.fe = v,
            Axis::X => out.aa = v,
            Axis::Y => out.rot = v,
        }
    }
    out
}

/// Components `[fe, aa, rot]` of `v` on the joint coordinate system of Grood & Suntay (1983):
/// e1 = the proximal Z (flexion) axis, e3 = the distal Y (long) axis, e2 = e3 × e1 (floating),
/// as the non-orthogonal decomposition `v = c1·e1 + c2·e2 + c3·e3` (so the components sum to
/// the vector; Desroches, Chèze & Dumas 2010, J Biomech Eng 132:114503). NaN at gimbal lock (e1 ∥ e3).
pub fn jcs_components(
    proximal: &Matrix3<f64>,
    distal: &Matrix3<f64>,
    v: &Vector3<f64>,
) -> Anatomical {
    let e1 = proximal.column(2).into_owned();
    let e3 = distal.column(1).into_owned();
    let e2 = e3.cross(&e1);
    let n = e2.norm();
    if n.is_nan() || n <= 1e-9 {
        return Anatomical::NAN;
    }
    let basis = Matrix3::from_columns(&[e1, e2 / n, e3]);
    match basis.try_inverse() {
        Some(inv) => {
            let c = inv * v;
            Anatomical {
                fe: c.x,
                aa: c.y,
                rot: c.z,
            }
        }
        None => Anatomical::NAN,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    #[test]
    fn jcs_components_sum_to_the_vector() {
        let p = Sequence::ZXY.compose([0.3, -0.2, 0.4]);
        let joint = Sequence::ZXY.compose([1.1, 0.3, -0.7]);
        let d = p * joint;
        let v = Vector3::new(3.0, -1.0, 2.0);
        let c = jcs_components(&p, &d, &v);
        // c = [fe, aa, rot] on [e1, e2, e3].
        let (e1, e3) = (p.column(2).into_owned(), d.column(1).into_owned());
        let e2 = e3.cross(&e1).normalize();
        assert!((c.fe * e1 + c.aa * e2 + c.rot * e3 - v).norm() < 1e-12);
        // With no joint rotation the JCS is the segment frame.
        let c0 = jcs_components(&p, &p, &v);
        assert!((c0 - crate::model::anatomical_components(&p, &v)).norm() < 1e-12);
        // At gimbal lock (aa = 90°) the floating axis is undefined.
        let lock = p * Sequence::ZXY.compose([0.2, std::f64::consts::FRAC_PI_2, 0.1]);
        assert!(jcs_components(&p, &lock, &v).fe.is_nan());
    }

    /// G = [e1 e2 e3] of a joint, lab columns.
    fn g_matrix(p: &Matrix3<f64>, d: &Matrix3<f64>, seq: Sequence) -> Matrix3<f64> {
        Matrix3::from_columns(&rotation_axes(p, d, seq))
    }

    #[test]
    fn both_jcs_forms_coincide_when_the_axes_are_orthogonal() {
        // Z-X-Y with θ2 = 0: e1 = e3 × e2 ⊥ e3, G is a rotation, G⁻¹ = Gᵀ.
        let p = Sequence::ZXY.compose([0.3, -0.2, 0.4]);
        let d = p * Sequence::ZXY.compose([1.1, 0.0, -0.7]);
        let v = Vector3::new(3.0, -1.0, 2.0);
        let a = jcs_components(&p, &d, &v);
        let b = jcs_projection(&p, &d, Sequence::ZXY, &v);
        assert!((a - b).norm() < 1e-12, "{a:?} vs {b:?}");
    }

    #[test]
    fn the_projection_of_a_moment_about_e1_has_sin_theta2_on_e3() {
        // Z-X-Y with θ2 = 40°: e1·e3 = sin θ2, e1·e2 = e2·e3 = 0. A moment along e1 is all
        // flexion in the decomposition (G⁻¹·M = [1, 0, 0]) but also loads the axial-rotation
        // coordinate in the projection (Gᵀ·M = [1, 0, sin θ2]); one along e3 the reverse.
        let t2 = 40f64.to_radians();
        let p = Sequence::XYZ.compose([0.2, 0.5, -0.3]);
        let d = p * Sequence::ZXY.compose([0.6, t2, -0.4]);
        let [e1, _, e3] = rotation_axes(&p, &d, Sequence::ZXY);
        let m = 7.0;
        let dec = jcs_components(&p, &d, &(m * e1));
        let proj = jcs_projection(&p, &d, Sequence::ZXY, &(m * e1));
        let close = |a: Anatomical, b: [f64; 3]| {
            (a - Anatomical {
                fe: b[0],
                aa: b[1],
                rot: b[2],
            })
            .norm()
                < 1e-12
        };
        assert!(close(dec, [m, 0.0, 0.0]), "{dec:?}");
        assert!(close(proj, [m, 0.0, m * t2.sin()]), "{proj:?}");
        let dec = jcs_components(&p, &d, &(m * e3));
        let proj = jcs_projection(&p, &d, Sequence::ZXY, &(m * e3));
        assert!(close(dec, [0.0, 0.0, m]), "{dec:?}");
        assert!(close(proj, [m * t2.sin(), 0.0, m]), "{proj:?}");
    }

    #[test]
    fn projections_are_placed_like_the_angle_columns() {
        // X-Z-Y (Cardan): e1 about X → aa, e2 about Z → fe, e3 about Y → rot.
        let c = sequence_components(
            Sequence::new(Axis::X, Axis::Z, Axis::Y).unwrap(),
            [1.0, 2.0, 3.0],
        );
        assert_eq!(c.to_array(), [2.0, 1.0, 3.0]);
        // Y-X-Y (Euler): in sequence order, as the e1 e2 e3 angle columns.
        let c = sequence_components(Sequence::YXY, [1.0, 2.0, 3.0]);
        assert_eq!(c.to_array(), [1.0, 2.0, 3.0]);
        // At gimbal lock G is singular but the projections exist.
        let p = Matrix3::identity();
        let d = Sequence::ZXY.compose([0.2, std::f64::consts::FRAC_PI_2, 0.0]);
        let v = Vector3::new(1.0, 2.0, 3.0);
        assert!(jcs_projection(&p, &d, Sequence::ZXY, &v).norm().is_finite());
        assert!(
            jcs_projection(&p, &(d * f64::NAN), Sequence::ZXY, &v)
                .fe
                .is_nan()
        );
    }

    use proptest::prelude::*;

    fn sequence() -> impl Strategy<Value = Sequence> {
        (0usize..12).prop_map(|i| Sequence::all()[i])
    }

    /// Joint angles away from gimbal lock: θ2 within 75° of 0 (Cardan) or of 90° (Euler).
    fn joint(seq: Sequence, a: [f64; 3]) -> [f64; 3] {
        let mid = if seq.is_euler() {
            std::f64::consts::FRAC_PI_2
        } else {
            0.0
        };
        [a[0], mid + a[1].clamp(-1.3, 1.3), a[2]]
    }

    proptest! {
        #[test]
        fn projection_is_g_transpose_and_does_the_virtual_power(
            seq in sequence(),
            pa in prop::array::uniform3(-3.0f64..3.0),
            ja in prop::array::uniform3(-3.0f64..3.0),
            rates in prop::array::uniform3(-5.0f64..5.0),
            v in prop::array::uniform3(-50.0f64..50.0),
        ) {
            let p = Sequence::ZXY.compose(pa);
            let q = joint(seq, ja);
            let d = p * seq.compose(q);
            let v = Vector3::from(v);
            let g = g_matrix(&p, &d, seq);
            let tau = g.tr_mul(&v);
            // The columns come back as the angle columns place them.
            let proj = jcs_projection(&p, &d, seq, &v);
            prop_assert!((proj - sequence_components(seq, [tau.x, tau.y, tau.z])).norm() < 1e-12);
            // The axes are the rotation axes: ω_rel = G·θ̇, with ω_rel from the rotation's
            // central difference (independent of rotation_axes), so Σ τi·θ̇i = v·ω_rel.
            let h = 1e-6;
            let at = |s: f64| p * seq.compose([q[0] + s * rates[0], q[1] + s * rates[1], q[2] + s * rates[2]]);
            let rdot = (at(h) - at(-h)) / (2.0 * h);
            let w = rdot * d.transpose();
            let omega = Vector3::new(w[(2, 1)] - w[(1, 2)], w[(0, 2)] - w[(2, 0)], w[(1, 0)] - w[(0, 1)]) * 0.5;
            let power = tau.dot(&Vector3::from(rates));
            prop_assert!((power - v.dot(&omega)).abs() < 1e-6 * (1.0 + v.norm() * omega.norm()),
                "{power} vs {}", v.dot(&omega));
            // Z-X-Y, the sequence of `jcs`: the two forms are related by Gᵀ·v = GᵀG·(G⁻¹·v).
            if seq == Sequence::ZXY {
                let c = jcs_components(&p, &d, &v);
                let c = Vector3::new(c.fe, c.aa, c.rot);
                prop_assert!((g.tr_mul(&g) * c - tau).norm() < 1e-9 * (1.0 + v.norm()));
            }
        }
    }
}
