//! Newton–Euler inverse dynamics of the arm chain, hand → forearm → upper arm (docs/conventions.md §5).
//!
//! For each segment, given the wrench its distal neighbour (or the environment, for the hand)
//! exerts on it, the net wrench at its proximal joint follows from the Newton–Euler equations
//! (e.g. Winter 2009, *Biomechanics and Motor Control of Human Movement*, §7.2; Dumas et al.
//! 2004, J Biomech 37:1285):
//!
//! ```text
//! F_p = F_d + m·g − m·a_c
//! M_p = M_d + (p_d − p_p)×F_d + (c − p_p)×(m·g − m·a_c) − (I·α + ω×I·ω)
//! ```
//!
//! `F_p, M_p` is the load the distal chain exerts on the proximal segment at the proximal
//! joint centre `p_p` (the sign of docs/conventions.md §5), `c` the centre of mass and `I = R·I_b·Rᵀ` the
//! inertia tensor about it in the lab. The Euler term is evaluated in the segment frame
//! (`R·(I_b·α_b + ω_b × I_b·ω_b)` with `ω_b = Rᵀω`), which avoids forming `R·I_b·Rᵀ`.

use crate::model::{
    ArmKinematics, ArmLoads, ArmParameters, ExternalWrench, InertialParameters, JointLoads, Mirror,
    SegmentKinematics, anatomical_components,
};
use nalgebra::{Matrix3, Vector3};

/// A force and a moment about a stated point, lab frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Wrench {
    /// Force, N.
    pub force: Vector3<f64>,
    /// Moment about `point`, N·m.
    pub moment: Vector3<f64>,
    /// The reduction point of the moment, m.
    pub point: Vector3<f64>,
}

/// The state of one segment at one instant (lab frame).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SegmentState {
    /// The proximal joint centre (origin of the anatomical frame), m.
    pub origin: Vector3<f64>,
    /// Anatomical frame → lab.
    pub rotation: Matrix3<f64>,
    /// Angular velocity, rad/s.
    pub angular_velocity: Vector3<f64>,
    /// Angular acceleration, rad/s².
    pub angular_acceleration: Vector3<f64>,
    /// Centre-of-mass acceleration, m/s².
    pub com_acceleration: Vector3<f64>,
}

impl SegmentKinematics {
    /// The state at frame `k` (panics if out of range; callers iterate `0..frames()`).
    #[inline]
    pub fn state(&self, k: usize) -> SegmentState {
        SegmentState {
            origin: self.origin[k],
            rotation: self.rotation[k],
            angular_velocity: self.angular_velocity[k],
            angular_acceleration: self.angular_acceleration[k],
            com_acceleration: self.com_acceleration[k],
        }
    }
}

/// The net wrench at a segment's proximal joint centre exerted by everything distal to it
/// (docs/conventions.md §5), given the wrench `distal` that acts on the segment from its distal side
/// (the external load for the hand, the distal joint's net load otherwise).
#[inline]
pub fn net_joint_wrench(
    segment: &InertialParameters,
    state: &SegmentState,
    gravity: &Vector3<f64>,
    distal: &Wrench,
) -> Wrench {
    let r = &state.rotation;
    let p = state.origin;
    let c = p + r * segment.com_m;
    // Weight minus inertial force of the segment.
    let net_body_force = segment.mass_kg * (gravity - state.com_acceleration);
    let force = distal.force + net_body_force;
    // Rate of change of angular momentum about the COM, in the segment frame, then the lab.
    let w_b = r.tr_mul(&state.angular_velocity);
    let dw_b = r.tr_mul(&state.angular_acceleration);
    let i = &segment.inertia_kgm2;
    let dh_b = i * dw_b + w_b.cross(&(i * w_b));
    let moment =
        distal.moment + (distal.point - p).cross(&distal.force) + (c - p).cross(&net_body_force)
            - r * dh_b;
    Wrench {
        force,
        moment,
        point: p,
    }
}

/// Why inverse dynamics could not run.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum DynamicsError {
    /// Input arrays of different lengths.
    #[error("inverse dynamics: {what} has {got} frames but the trial has {expected}")]
    FrameCount {
        /// Which input.
        what: &'static str,
        /// Its length.
        got: usize,
        /// The trial's frame count (upper-arm origins).
        expected: usize,
    },
}

/// Net wrist, elbow and shoulder loads over a trial (docs/conventions.md §5), lab and distal anatomical axes.
///
/// ```
/// use armdyn::dynamics::inverse_dynamics;
/// use armdyn::model::*;
/// use nalgebra::{Matrix3, Vector3};
/// // A hanging arm at rest: the shoulder carries the weight of the whole arm.
/// let seg = |m: f64, l: f64| InertialParameters {
///     mass_kg: m, com_m: Vector3::new(0.0, -0.45 * l, 0.0),
///     inertia_kgm2: Matrix3::from_diagonal(&Vector3::new(1e-3, 1e-4, 1e-3)),
/// };
/// let params = ArmParameters { upper_arm: seg(2.0, 0.3), forearm: seg(1.2, 0.27), hand: seg(0.45, 0.1) };
/// let still = |y: f64| SegmentKinematics {
///     origin: vec![Vector3::new(0.0, 0.0, y)], rotation: vec![Matrix3::identity()],
///     angular_velocity: vec![Vector3::zeros()], angular_acceleration: vec![Vector3::zeros()],
///     com_acceleration: vec![Vector3::zeros()],
/// };
/// let kin = ArmKinematics { upper_arm: still(0.0), forearm: still(-0.3), hand: still(-0.57) };
/// let g = Vector3::new(0.0, 0.0, -9.81);
/// let loads = inverse_dynamics(&params, &kin, &ExternalWrench::none(1), &g).unwrap();
/// assert!((loads.shoulder.lab.force[0].z + 3.65 * 9.81).abs() < 1e-12);
/// ```
pub fn inverse_dynamics(
    params: &ArmParameters,
    kinematics: &ArmKinematics,
    external: &ExternalWrench,
    gravity: &Vector3<f64>,
) -> Result<ArmLoads, DynamicsError> {
    inverse_dynamics_scaled(params, kinematics, None, external, gravity)
}

/// An arm's loads in the space its dynamics ran in: the lab for a right arm; for a left arm the
/// lab reflected through the static thorax's sagittal plane, where it is a right-equivalent arm
/// (docs/conventions.md §2). The anatomical components are the right-equivalent arm's either
/// way (ISB signs for both sides); the lab components are reflected back into the physical lab
/// only by [`ArmSpaceLoads::into_lab`], so no caller holds a left arm's mirrored lab vectors.
#[derive(Debug, Clone, PartialEq)]
pub struct ArmSpaceLoads {
    loads: ArmLoads,
    mirror: Option<Mirror>,
}

impl ArmSpaceLoads {
    /// The loads with their lab components still in the arm's space: for the stages that work
    /// with the arm's (mirrored) poses before the loads leave the dynamics (the load axes'
    /// projection, the joint power).
    pub fn in_arm_space(&mut self) -> &mut ArmLoads {
        &mut self.loads
    }

    /// The loads, lab components in the physical lab (forces reflected as polar vectors,
    /// moments as axial ones; the reflection is its own inverse).
    pub fn into_lab(self) -> ArmLoads {
        let mut loads = self.loads;
        if let Some(m) = self.mirror {
            for j in [&mut loads.shoulder, &mut loads.elbow, &mut loads.wrist] {
                j.lab.force.iter_mut().for_each(|f| *f = m.polar(f));
                j.lab.moment.iter_mut().for_each(|v| *v = m.axial(v));
            }
        }
        loads
    }
}

/// Newton–Euler for one arm whose kinematics are in its arm space (a left arm's reflected by
/// `mirror`, as calibration and tracking leave them), with the hand's external wrench and
/// gravity in the physical lab: both are reflected into the arm's space here
/// ([`inverse_dynamics_scaled`] then runs there). Simulation, the virtual lab and the analysis
/// all call this, so that a left arm is mirrored in one place.
pub fn arm_inverse_dynamics(
    params: &ArmParameters,
    kinematics: &ArmKinematics,
    scales: Option<&[Vec<f64>; 3]>,
    external: &ExternalWrench,
    gravity: &Vector3<f64>,
    mirror: Option<&Mirror>,
) -> Result<ArmSpaceLoads, DynamicsError> {
    let loads = match mirror {
        None => inverse_dynamics_scaled(params, kinematics, scales, external, gravity)?,
        Some(m) => {
            let mirrored = ExternalWrench {
                force: external.force.iter().map(|f| m.polar(f)).collect(),
                moment: external.moment.iter().map(|v| m.axial(v)).collect(),
                point: external.point.iter().map(|p| m.apply(p)).collect(),
            };
            inverse_dynamics_scaled(params, kinematics, scales, &mirrored, &m.polar(gravity))?
        }
    };
    Ok(ArmSpaceLoads {
        loads,
        mirror: mirror.copied(),
    })
}

fn check_len(what: &'static str, got: usize, expected: usize) -> Result<(), DynamicsError> {
    if got == expected {
        Ok(())
    } else {
        Err(DynamicsError::FrameCount {
            what,
            got,
            expected,
        })
    }
}

fn check_segment(what: &'static str, s: &SegmentKinematics, n: usize) -> Result<(), DynamicsError> {
    check_len(what, s.origin.len(), n)?;
    check_len(what, s.rotation.len(), n)?;
    check_len(what, s.angular_velocity.len(), n)?;
    check_len(what, s.angular_acceleration.len(), n)?;
    check_len(what, s.com_acceleration.len(), n)
}

/// As [`inverse_dynamics`], writing into preallocated output arrays (resized to the trial
/// length only if they differ), so repeated calls allocate nothing.
pub fn inverse_dynamics_into(
    params: &ArmParameters,
    kinematics: &ArmKinematics,
    external: &ExternalWrench,
    gravity: &Vector3<f64>,
    out: &mut ArmLoads,
) -> Result<(), DynamicsError> {
    inverse_dynamics_scaled_into(params, kinematics, None, external, gravity, out)
}

/// As [`inverse_dynamics`], for segments whose length varies from frame to frame (Plug-in
/// Gait's): in frame k each segment's COM is at `com_m · s` and its inertia `inertia_kgm2 · s²`,
/// with `s = scales[segment][k]` (upper arm, forearm, hand), its mass unchanged. The
/// kinematics must have been computed with the same scales
/// ([`crate::kinematics::rates::segment_kinematics_scaled`]).
pub fn inverse_dynamics_scaled(
    params: &ArmParameters,
    kinematics: &ArmKinematics,
    scales: Option<&[Vec<f64>; 3]>,
    external: &ExternalWrench,
    gravity: &Vector3<f64>,
) -> Result<ArmLoads, DynamicsError> {
    let n = kinematics.upper_arm.origin.len();
    let mut loads = ArmLoads {
        wrist: JointLoads::zeros(n),
        elbow: JointLoads::zeros(n),
        shoulder: JointLoads::zeros(n),
        axes: crate::vocabulary::LoadAxes::Distal,
        normalise: None,
    };
    inverse_dynamics_scaled_into(params, kinematics, scales, external, gravity, &mut loads)?;
    Ok(loads)
}

fn inverse_dynamics_scaled_into(
    params: &ArmParameters,
    kinematics: &ArmKinematics,
    scales: Option<&[Vec<f64>; 3]>,
    external: &ExternalWrench,
    gravity: &Vector3<f64>,
    out: &mut ArmLoads,
) -> Result<(), DynamicsError> {
    let n = kinematics.upper_arm.origin.len();
    if let Some(s) = scales {
        check_len("upper-arm length scale", s[0].len(), n)?;
        check_len("forearm length scale", s[1].len(), n)?;
        check_len("hand length scale", s[2].len(), n)?;
    }
    check_segment("upper-arm kinematics", &kinematics.upper_arm, n)?;
    check_segment("forearm kinematics", &kinematics.forearm, n)?;
    check_segment("hand kinematics", &kinematics.hand, n)?;
    check_len("external force", external.force.len(), n)?;
    check_len("external moment", external.moment.len(), n)?;
    check_len("external point", external.point.len(), n)?;
    for j in [&mut out.wrist, &mut out.elbow, &mut out.shoulder] {
        for v in [&mut j.lab.force, &mut j.lab.moment] {
            v.resize(n, Vector3::zeros());
        }
        for v in [&mut j.anatomical.force, &mut j.anatomical.moment] {
            v.resize(n, Default::default());
        }
    }
    // Slices of exactly `n` frames let the compiler drop the per-access bounds checks.
    let segs = [&kinematics.hand, &kinematics.forearm, &kinematics.upper_arm];
    let inertial = [&params.hand, &params.forearm, &params.upper_arm];
    let (ef, em, ep) = (
        &external.force[..n],
        &external.moment[..n],
        &external.point[..n],
    );
    let [wrist, elbow, shoulder] = [&mut out.wrist, &mut out.elbow, &mut out.shoulder];
    let outs = [wrist, elbow, shoulder];
    for k in 0..n {
        let mut distal = Wrench {
            force: ef[k],
            moment: em[k],
            point: ep[k],
        };
        for s in 0..3 {
            let state = segs[s].state(k);
            let w = match scales {
                None => net_joint_wrench(inertial[s], &state, gravity, &distal),
                Some(sc) => {
                    // hand, forearm, upper arm here; scales are upper arm, forearm, hand.
                    let f = sc[2 - s][k];
                    let p = InertialParameters {
                        mass_kg: inertial[s].mass_kg,
                        com_m: inertial[s].com_m * f,
                        inertia_kgm2: inertial[s].inertia_kgm2 * (f * f),
                    };
                    net_joint_wrench(&p, &state, gravity, &distal)
                }
            };
            let joint = &mut *outs[s];
            joint.lab.force[k] = w.force;
            joint.lab.moment[k] = w.moment;
            joint.anatomical.force[k] = anatomical_components(&state.rotation, &w.force);
            joint.anatomical.moment[k] = anatomical_components(&state.rotation, &w.moment);
            distal = w;
        }
    }
    Ok(())
}

/// Net joint power, W: the power of the net moment the proximal side exerts on the distal
/// segment, `M_d·(ω_d − ω_p)` (Winter 2009, §7.3; Visual3D's and OpenCap's joint power).
/// With docs/conventions.md §5's moment `M` (by the distal chain on the proximal segment, `M_d = −M`):
/// `P = −M·(ω_d − ω_p)`, positive when the joint generates energy (a concentric net moment).
/// The joint force does no net work at a ball joint: both segments share the centre's
/// velocity.
#[inline]
pub fn joint_power(
    moment: &Vector3<f64>,
    omega_proximal: &Vector3<f64>,
    omega_distal: &Vector3<f64>,
) -> f64 {
    -moment.dot(&(omega_distal - omega_proximal))
}

/// Fills `power_w` of the three joints from the segments' angular velocities (lab, rad/s)
/// and the thorax's (NaN where the thorax is not tracked: the shoulder power is then
/// unknown).
pub fn arm_joint_power(
    loads: &mut ArmLoads,
    kinematics: &ArmKinematics,
    thorax_omega: &[Vector3<f64>],
) -> Result<(), DynamicsError> {
    let n = loads.shoulder.lab.moment.len();
    check_len("thorax angular velocity", thorax_omega.len(), n)?;
    check_segment("upper-arm kinematics", &kinematics.upper_arm, n)?;
    check_segment("forearm kinematics", &kinematics.forearm, n)?;
    check_segment("hand kinematics", &kinematics.hand, n)?;
    let (u, f, h) = (
        &kinematics.upper_arm.angular_velocity[..n],
        &kinematics.forearm.angular_velocity[..n],
        &kinematics.hand.angular_velocity[..n],
    );
    for (joint, prox, dist) in [
        (&mut loads.shoulder, thorax_omega, u),
        (&mut loads.elbow, u, f),
        (&mut loads.wrist, f, h),
    ] {
        check_len("joint moment", joint.lab.moment.len(), n)?;
        joint.power_w.clear();
        joint.power_w.extend(
            joint.lab.moment[..n]
                .iter()
                .zip(prox)
                .zip(dist)
                .map(|((m, p), d)| joint_power(m, p, d)),
        );
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rotation::Sequence;
    use approx::assert_relative_eq;
    use proptest::prelude::*;

    fn segment(m: f64, l: f64) -> InertialParameters {
        InertialParameters {
            mass_kg: m,
            com_m: Vector3::new(0.01, -0.43 * l, -0.005),
            inertia_kgm2: Matrix3::new(
                0.02 * m * l * l,
                0.001,
                -0.0005,
                0.001,
                0.006 * m * l * l,
                0.0002,
                -0.0005,
                0.0002,
                0.019 * m * l * l,
            ),
        }
    }

    fn one_frame(
        origin: Vector3<f64>,
        rotation: Matrix3<f64>,
        w: Vector3<f64>,
        dw: Vector3<f64>,
        a: Vector3<f64>,
    ) -> SegmentKinematics {
        SegmentKinematics {
            origin: vec![origin],
            rotation: vec![rotation],
            angular_velocity: vec![w],
            angular_acceleration: vec![dw],
            com_acceleration: vec![a],
        }
    }

    #[test]
    fn hanging_arm_at_rest_carries_its_weight() {
        let params = ArmParameters {
            upper_arm: segment(2.1, 0.3),
            forearm: segment(1.2, 0.27),
            hand: segment(0.45, 0.1),
        };
        let z = Vector3::zeros();
        let kin = ArmKinematics {
            upper_arm: one_frame(z, Matrix3::identity(), z, z, z),
            forearm: one_frame(Vector3::new(0.0, -0.3, 0.0), Matrix3::identity(), z, z, z),
            hand: one_frame(Vector3::new(0.0, -0.57, 0.0), Matrix3::identity(), z, z, z),
        };
        let g = Vector3::new(0.0, -9.81, 0.0);
        let loads = inverse_dynamics(&params, &kin, &ExternalWrench::none(1), &g).unwrap();
        assert_relative_eq!(loads.shoulder.lab.force[0], 3.75 * g, epsilon = 1e-12);
        assert_relative_eq!(loads.elbow.lab.force[0], 1.65 * g, epsilon = 1e-12);
        assert_relative_eq!(loads.wrist.lab.force[0], 0.45 * g, epsilon = 1e-12);
        // Moment about the shoulder: Σ (c_i × m_i g).
        let c = |s: &InertialParameters, o: Vector3<f64>| o + s.com_m;
        let expect = c(&params.upper_arm, z).cross(&(2.1 * g))
            + c(&params.forearm, Vector3::new(0.0, -0.3, 0.0)).cross(&(1.2 * g))
            + c(&params.hand, Vector3::new(0.0, -0.57, 0.0)).cross(&(0.45 * g));
        assert_relative_eq!(loads.shoulder.lab.moment[0], expect, epsilon = 1e-12);
    }

    /// A segment at `s` times its length (Plug-in Gait's `per_frame_lengths`) is the rigid
    /// segment with COM × s and inertia × s², mass unchanged; wrong-length scales are an error.
    #[test]
    fn scaled_segments_are_the_rigid_ones_with_scaled_parameters() {
        let params = ArmParameters {
            upper_arm: segment(2.1, 0.3),
            forearm: segment(1.2, 0.27),
            hand: segment(0.45, 0.1),
        };
        let r = Sequence::ZXY.compose([0.4, 0.1, -0.3]);
        let (w, dw, a) = (
            Vector3::new(1.0, -2.0, 0.5),
            Vector3::new(-3.0, 0.2, 4.0),
            Vector3::new(0.5, 1.5, -2.0),
        );
        let kin = ArmKinematics {
            upper_arm: one_frame(Vector3::new(0.1, 0.2, 1.4), r, w, dw, a),
            forearm: one_frame(Vector3::new(0.2, 0.0, 1.2), r, w, dw, a),
            hand: one_frame(Vector3::new(0.3, -0.1, 1.0), r, w, dw, a),
        };
        let g = Vector3::new(0.0, 0.0, -9.81);
        let ext = ExternalWrench::none(1);
        let s = [1.03, 0.98, 1.06];
        let scaled =
            inverse_dynamics_scaled(&params, &kin, Some(&s.map(|v| vec![v])), &ext, &g).unwrap();
        let by = |p: &InertialParameters, f: f64| InertialParameters {
            mass_kg: p.mass_kg,
            com_m: p.com_m * f,
            inertia_kgm2: p.inertia_kgm2 * (f * f),
        };
        let rigid = ArmParameters {
            upper_arm: by(&params.upper_arm, s[0]),
            forearm: by(&params.forearm, s[1]),
            hand: by(&params.hand, s[2]),
        };
        let want = inverse_dynamics(&rigid, &kin, &ext, &g).unwrap();
        for (a, b) in [
            (&scaled.wrist, &want.wrist),
            (&scaled.elbow, &want.elbow),
            (&scaled.shoulder, &want.shoulder),
        ] {
            assert_relative_eq!(a.lab.force[0], b.lab.force[0], epsilon = 1e-12);
            assert_relative_eq!(a.lab.moment[0], b.lab.moment[0], epsilon = 1e-12);
        }
        let ones = inverse_dynamics_scaled(
            &params,
            &kin,
            Some(&[vec![1.0], vec![1.0], vec![1.0]]),
            &ext,
            &g,
        )
        .unwrap();
        let plain = inverse_dynamics(&params, &kin, &ext, &g).unwrap();
        assert_eq!(ones.shoulder.lab.moment, plain.shoulder.lab.moment);
        let short = [vec![1.0], vec![], vec![1.0]];
        assert!(inverse_dynamics_scaled(&params, &kin, Some(&short), &ext, &g).is_err());
    }

    #[test]
    fn massless_chain_transmits_the_external_load() {
        let m = InertialParameters::massless();
        let params = ArmParameters {
            upper_arm: m,
            forearm: m,
            hand: m,
        };
        let r = Sequence::ZXY.compose([0.4, 0.1, -0.3]);
        let w = Vector3::new(1.0, -2.0, 0.5);
        let origins = [
            Vector3::new(0.1, 0.2, 1.4),
            Vector3::new(0.2, 0.0, 1.2),
            Vector3::new(0.3, -0.1, 1.0),
        ];
        let kin = ArmKinematics {
            upper_arm: one_frame(origins[0], r, w, w, w),
            forearm: one_frame(origins[1], r, w, w, w),
            hand: one_frame(origins[2], r, w, w, w),
        };
        let ext = ExternalWrench {
            force: vec![Vector3::new(10.0, -20.0, 5.0)],
            moment: vec![Vector3::new(0.3, 0.0, -0.1)],
            point: vec![Vector3::new(0.35, -0.15, 0.95)],
        };
        let loads = inverse_dynamics(&params, &kin, &ext, &Vector3::new(0.0, 0.0, -9.81)).unwrap();
        for (joint, o) in [
            (&loads.hand_first()[0], origins[2]),
            (&loads.hand_first()[1], origins[1]),
            (&loads.hand_first()[2], origins[0]),
        ] {
            assert_relative_eq!(joint.lab.force[0], ext.force[0], epsilon = 1e-12);
            let m = ext.moment[0] + (ext.point[0] - o).cross(&ext.force[0]);
            assert_relative_eq!(joint.lab.moment[0], m, epsilon = 1e-12);
        }
    }

    impl ArmLoads {
        fn hand_first(&self) -> [&JointLoads; 3] {
            [&self.wrist, &self.elbow, &self.shoulder]
        }
    }

    #[test]
    fn frame_count_mismatch_is_an_error() {
        let m = InertialParameters::massless();
        let params = ArmParameters {
            upper_arm: m,
            forearm: m,
            hand: m,
        };
        let z = Vector3::zeros();
        let k = one_frame(z, Matrix3::identity(), z, z, z);
        let kin = ArmKinematics {
            upper_arm: k.clone(),
            forearm: k.clone(),
            hand: k,
        };
        let err = inverse_dynamics(&params, &kin, &ExternalWrench::none(2), &z).unwrap_err();
        assert!(
            err.to_string().contains("external force has 2 frames"),
            "{err}"
        );
    }

    fn vec3() -> impl Strategy<Value = Vector3<f64>> {
        (-5.0f64..5.0, -5.0f64..5.0, -5.0f64..5.0).prop_map(|(x, y, z)| Vector3::new(x, y, z))
    }

    proptest! {
        /// Newton's third law and the segment equations of motion, checked in another form:
        /// for each segment, the action of its distal neighbour (+F_d, +M_d) and the reaction
        /// of its proximal neighbour (−F_p, −M_p), with gravity, must equal the rate of change
        /// of its linear and angular momentum about its centre of mass, the latter written
        /// with the lab-frame tensor R·I·Rᵀ.
        #[test]
        fn every_segment_obeys_newton_euler(
            angles in proptest::array::uniform9(-3.0f64..3.0),
            ws in proptest::array::uniform3(vec3()),
            dws in proptest::array::uniform3(vec3()),
            accs in proptest::array::uniform3(vec3()),
            f_ext in vec3(), m_ext in vec3(), p_ext in vec3(),
        ) {
            let params = [segment(2.1, 0.3), segment(1.2, 0.27), segment(0.45, 0.1)];
            let rots: Vec<Matrix3<f64>> = (0..3)
                .map(|s| Sequence::ZXY.compose([angles[3 * s], angles[3 * s + 1], angles[3 * s + 2]]))
                .collect();
            let origins = [Vector3::zeros(), rots[0] * Vector3::new(0.0, -0.3, 0.0)];
            let origins = [origins[0], origins[1], origins[1] + rots[1] * Vector3::new(0.0, -0.27, 0.0)];
            let kin = ArmKinematics {
                upper_arm: one_frame(origins[0], rots[0], ws[0], dws[0], accs[0]),
                forearm: one_frame(origins[1], rots[1], ws[1], dws[1], accs[1]),
                hand: one_frame(origins[2], rots[2], ws[2], dws[2], accs[2]),
            };
            let arm = ArmParameters { upper_arm: params[0], forearm: params[1], hand: params[2] };
            let g = Vector3::new(0.0, 0.0, -9.81);
            let ext = ExternalWrench { force: vec![f_ext], moment: vec![m_ext], point: vec![p_ext] };
            let loads = inverse_dynamics(&arm, &kin, &ext, &g).unwrap();
            // (segment index, proximal joint loads, distal wrench acting on it)
            let distal_of = [
                (loads.elbow.lab.force[0], loads.elbow.lab.moment[0], origins[1]),
                (loads.wrist.lab.force[0], loads.wrist.lab.moment[0], origins[2]),
                (f_ext, m_ext, p_ext),
            ];
            let prox = [&loads.shoulder, &loads.elbow, &loads.wrist];
            for s in 0..3 {
                let (fd, md, pd) = distal_of[s];
                let (fp, mp) = (prox[s].lab.force[0], prox[s].lab.moment[0]);
                let c = origins[s] + rots[s] * params[s].com_m;
                let m = params[s].mass_kg;
                let lin = fd - fp + m * g - m * accs[s];
                prop_assert!(lin.norm() < 1e-9 * (1.0 + fp.norm()));
                let i_lab = rots[s] * params[s].inertia_kgm2 * rots[s].transpose();
                let dh = i_lab * dws[s] + ws[s].cross(&(i_lab * ws[s]));
                // Moments about the COM: distal wrench at pd, proximal reaction at origin.
                let sum = md + (pd - c).cross(&fd) - mp - (origins[s] - c).cross(&fp);
                prop_assert!((sum - dh).norm() < 1e-9 * (1.0 + mp.norm()), "segment {s}: {sum} vs {dh}");
            }
        }
    }
}
