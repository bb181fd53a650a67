//! Segment rates for inverse dynamics from sampled poses: angular velocity from
//! `ω = vee(Ṙ·Rᵀ)`, angular acceleration `α = ω̇`, and the centre-of-mass acceleration `c̈`,
//! all by the fourth-order five-point central differences of
//! [`armdyn_signal::derivative_5pt`] (accelerations as the five-point derivative of the
//! five-point velocity); the two samples next to each end of a run fall back to second-order
//! formulas (see that crate). At 100 Hz a 0.25 Hz movement is then differentiated to ~1e-8
//! relative, so exact synthetic data reproduce the loads; with real data the low-pass filter,
//! not the stencil, sets the error.

use super::tracking::SegmentTrack;
use crate::model::SegmentKinematics;
use armdyn_signal::derivative_5pt as derivative;
use nalgebra::{Matrix3, Vector3};

/// Angular velocity, angular acceleration and COM acceleration of a tracked segment.
/// `com_local` is the centre of mass in the segment's anatomical frame.
pub fn segment_kinematics(
    track: &SegmentTrack,
    com_local: &Vector3<f64>,
    rate_hz: f64,
) -> SegmentKinematics {
    segment_kinematics_scaled(track, com_local, None, rate_hz)
}

/// As [`segment_kinematics`], the COM of frame k at `com_local · scale[k]` (a segment whose
/// length varies from frame to frame, as Plug-in Gait's; `None`: rigid).
pub fn segment_kinematics_scaled(
    track: &SegmentTrack,
    com_local: &Vector3<f64>,
    scale: Option<&[f64]>,
    rate_hz: f64,
) -> SegmentKinematics {
    let n = track.origin.len();
    let series = |f: &dyn Fn(usize) -> f64| (0..n).map(f).collect::<Vec<f64>>();
    // Ṙ element by element.
    let rdot: Vec<Vec<f64>> = (0..9)
        .map(|e| derivative(&series(&|k| track.rotation[k][(e / 3, e % 3)]), rate_hz))
        .collect();
    let omega: Vec<Vector3<f64>> = (0..n)
        .map(|k| {
            let rd = Matrix3::from_fn(|i, j| rdot[i * 3 + j][k]);
            let w = rd * track.rotation[k].transpose();
            Vector3::new(
                w[(2, 1)] - w[(1, 2)],
                w[(0, 2)] - w[(2, 0)],
                w[(1, 0)] - w[(0, 1)],
            ) * 0.5
        })
        .collect();
    let alpha_c: Vec<Vec<f64>> = (0..3)
        .map(|c| derivative(&series(&|k| omega[k][c]), rate_hz))
        .collect();
    let com: Vec<Vector3<f64>> = (0..n)
        .map(|k| track.origin[k] + track.rotation[k] * (com_local * scale.map_or(1.0, |s| s[k])))
        .collect();
    let acc_c: Vec<Vec<f64>> = (0..3)
        .map(|c| derivative(&derivative(&series(&|k| com[k][c]), rate_hz), rate_hz))
        .collect();
    let mut out = SegmentKinematics {
        origin: track.origin.clone(),
        rotation: track.rotation.clone(),
        angular_velocity: omega,
        angular_acceleration: (0..n)
            .map(|k| Vector3::new(alpha_c[0][k], alpha_c[1][k], alpha_c[2][k]))
            .collect(),
        com_acceleration: (0..n)
            .map(|k| Vector3::new(acc_c[0][k], acc_c[1][k], acc_c[2][k]))
            .collect(),
    };
    // A tracked run shorter than five frames cannot be differentiated twice: its rates are
    // unknown (empty cells), not zero.
    let nan = Vector3::repeat(f64::NAN);
    let x: Vec<f64> = track.origin.iter().map(|o| o.x).collect();
    for run in armdyn_signal::finite_runs(&x) {
        if run.len < MIN_RUN {
            for k in run.start..run.start + run.len {
                out.angular_velocity[k] = nan;
                out.angular_acceleration[k] = nan;
                out.com_acceleration[k] = nan;
            }
        }
    }
    out
}

/// The shortest tracked run whose rates are computed, frames.
pub const MIN_RUN: usize = 5;

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kinematics::SegmentKind;
    use crate::rotation::Sequence;

    #[test]
    fn short_runs_have_no_rates() {
        let n = 20;
        let mut origin: Vec<Vector3<f64>> = (0..n)
            .map(|k| Vector3::new(0.0, 0.0, -4.905 * (k as f64 * 0.01).powi(2)))
            .collect();
        for (k, o) in origin.iter_mut().enumerate() {
            if !(3..5).contains(&k) && k < 10 {
                *o = Vector3::repeat(f64::NAN);
            }
        }
        let rotation = origin
            .iter()
            .map(|o| {
                if o.x.is_nan() {
                    Matrix3::repeat(f64::NAN)
                } else {
                    Matrix3::identity()
                }
            })
            .collect();
        let track = SegmentTrack {
            kind: SegmentKind::Hand,
            origin,
            rms_m: vec![0.0; n],
            markers: Vec::new(),
            marker_residual_m: Vec::new(),
            reconstructed: Vec::new(),
            rotation,
        };
        let k = segment_kinematics(&track, &Vector3::zeros(), 100.0);
        assert!(
            k.com_acceleration[3].x.is_nan() && k.com_acceleration[4].z.is_nan(),
            "2-frame run"
        );
        assert!(
            (k.com_acceleration[15].z + 9.81).abs() < 1e-9,
            "{}",
            k.com_acceleration[15]
        );
    }

    #[test]
    fn rates_of_a_uniform_spin_are_exact_in_the_interior() {
        // Spin about a fixed axis at 2 rad/s and a COM on a circle: ω constant, α = 0,
        // a = −ω² r (the centripetal acceleration). The five-point differences are exact for
        // this motion up to rounding, which differencing amplifies by the rate (ω) and its
        // square (α, a): measured 1.2e-12 rad/s, 1.2e-10 rad/s², 2.7e-11 m/s²; the bounds are
        // about 100× those.
        let rate = 1000.0;
        let n = 200;
        let axis = Vector3::new(1.0, 2.0, 2.0) / 3.0;
        let rotation: Vec<Matrix3<f64>> = (0..n)
            .map(|k| {
                nalgebra::Rotation3::from_axis_angle(
                    &nalgebra::Unit::new_normalize(axis),
                    2.0 * k as f64 / rate,
                )
                .into_inner()
                    * Sequence::ZXY.compose([0.1, 0.2, 0.3])
            })
            .collect();
        let track = SegmentTrack {
            kind: SegmentKind::Forearm,
            origin: vec![Vector3::zeros(); n],
            rms_m: vec![0.0; n],
            markers: Vec::new(),
            marker_residual_m: Vec::new(),
            reconstructed: Vec::new(),
            rotation,
        };
        let com = Vector3::new(0.0, -0.1, 0.0);
        let k = segment_kinematics(&track, &com, rate);
        for f in 5..n - 5 {
            assert!(
                (k.angular_velocity[f] - 2.0 * axis).norm() < 1e-10,
                "{}",
                k.angular_velocity[f]
            );
            assert!(k.angular_acceleration[f].norm() < 1e-8);
            let r = track.rotation[f] * com;
            let r_perp = r - axis * axis.dot(&r);
            assert!((k.com_acceleration[f] + 4.0 * r_perp).norm() < 3e-9);
        }
    }
}
