//! Joint angles of a trial (docs/conventions.md §3.1): `R_joint = R_proximalᵀ · R_distal` decomposed in the
//! joint's sequence, with gimbal lock flagged per frame and the first and third angles
//! unwrapped over time (no ±180° jumps).

use crate::rotation::{Axis, Sequence};
use nalgebra::Matrix3;

/// Angles of one joint over a trial.
#[derive(Debug, Clone, PartialEq)]
pub struct JointAngles {
    /// The decomposition sequence.
    pub sequence: Sequence,
    /// Per frame, the three angles in sequence order, radians (NaN where a segment is untracked).
    pub angles: Vec<[f64; 3]>,
    /// Per frame, whether the sequence is at or near gimbal lock (the middle angle within
    /// [`NEAR_LOCK_DEG`] of its singular value): the first and third angles are unreliable
    /// there.
    pub gimbal_lock: Vec<bool>,
    /// Per frame, whether the first and third angles were brought back to their principal
    /// values (−180°, 180°] there: near the lock ([`REWRAP_DEG`]) after unwrapping had carried
    /// them a turn away. The angles step by 360° at such a frame.
    pub rewrapped: Vec<bool>,
}

/// Within this of the lock (degrees; three times [`NEAR_LOCK_DEG`], where the two angles
/// still move twice as fast as the orientation), unwrapped first and third
/// angles that have gathered turns return to their principal values. A joint whose path
/// passes near the lock again and again (each tennis serve's shoulder, for a Cardan sequence)
/// would otherwise wind a turn each time (−1 800° after five serves); near the lock the two
/// angles swing together anyway, so that is where the step is put, and it is named.
pub const REWRAP_DEG: f64 = 3.0 * NEAR_LOCK_DEG;

/// A middle angle within this of its singular value (0° or 180° for an Euler sequence such
/// as the ISB shoulder's Y-X-Y, ±90° for a Cardan one), degrees, flags the frame as near
/// gimbal lock: the first and third angles then move by 1/sin(10°) ≈ 5.8× the orientation's
/// own change, so that marker noise makes them swing (Šenk & Chèze 2006, J Biomech
/// 39:2107), and only their sum (or difference) is meaningful.
pub const NEAR_LOCK_DEG: f64 = 10.0;

/// The component names of a sequence's angles, in sequence order. For Cardan sequences each
/// angle is named after its axis (Z `fe`, X `aa`, Y `rot`); for Euler sequences they are
/// positional: `e1`, `e2`, `e3` (for the ISB shoulder Y-X-Y: plane of elevation, elevation,
/// axial rotation).
pub fn component_names(sequence: Sequence) -> [&'static str; 3] {
    if sequence.is_euler() {
        return ["e1", "e2", "e3"];
    }
    sequence.axes().map(|a| match a {
        Axis::Z => "fe",
        Axis::X => "aa",
        Axis::Y => "rot",
    })
}

/// The angles of a joint between two segment orientation series.
pub fn joint_angles(
    proximal: &[Matrix3<f64>],
    distal: &[Matrix3<f64>],
    sequence: Sequence,
) -> JointAngles {
    let n = proximal.len().min(distal.len());
    let mut angles = Vec::with_capacity(n);
    let mut gimbal_lock = Vec::with_capacity(n);
    let mut rewrapped = vec![false; n];
    let mut previous: Option<[f64; 3]> = None;
    let decomposer = sequence.decomposer();
    for k in 0..n {
        let r = proximal[k].transpose() * distal[k];
        if !r.iter().all(|x| x.is_finite()) {
            angles.push([f64::NAN; 3]);
            gimbal_lock.push(false);
            previous = None;
            continue;
        }
        let d = decomposer.decompose(&r);
        let mut a = d.angles;
        // The middle angle within NEAR_LOCK_DEG of 0 or π (Euler, in [0, π]) or of ±π/2
        // (Cardan, in [−π/2, π/2]): plain comparisons, no trigonometry per frame.
        let middle = a[1];
        let within = |deg: f64| {
            let lock = deg.to_radians();
            if sequence.is_euler() {
                middle < lock || middle > std::f64::consts::PI - lock
            } else {
                middle.abs() > std::f64::consts::FRAC_PI_2 - lock
            }
        };
        let near_lock = d.gimbal_lock || within(NEAR_LOCK_DEG);
        if near_lock {
            // Unwrapping through the lock would add turns to the first and third angles
            // (e1 ≈ 630°, e3 ≈ −630°): the principal values are kept, and unwrapping starts
            // afresh after the lock.
            previous = None;
        } else {
            let principal = a;
            if let Some(p) = previous {
                for i in [0, 2] {
                    a[i] += std::f64::consts::TAU * ((p[i] - a[i]) / std::f64::consts::TAU).round();
                }
            }
            if a != principal && within(REWRAP_DEG) {
                a = principal;
                rewrapped[k] = true;
            }
            previous = Some(a);
        }
        angles.push(a);
        gimbal_lock.push(near_lock);
    }
    JointAngles {
        sequence,
        angles,
        gimbal_lock,
        rewrapped,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn joint_angles_recover_the_relative_rotation_and_unwrap() {
        let prox: Vec<Matrix3<f64>> = (0..50)
            .map(|k| Sequence::XYZ.compose([0.01 * k as f64, 0.2, -0.1]))
            .collect();
        // Axial rotation sweeping through ±180°.
        let truth: Vec<[f64; 3]> = (0..50)
            .map(|k| [0.3, -0.2, 2.8 + 0.02 * k as f64])
            .collect();
        let dist: Vec<Matrix3<f64>> = prox
            .iter()
            .zip(&truth)
            .map(|(p, t)| p * Sequence::ZXY.compose(*t))
            .collect();
        let ja = joint_angles(&prox, &dist, Sequence::ZXY);
        for (a, t) in ja.angles.iter().zip(&truth) {
            for i in 0..3 {
                assert!((a[i] - t[i]).abs() < 1e-10, "{a:?} vs {t:?}");
            }
        }
        assert_eq!(component_names(Sequence::ZXY), ["fe", "aa", "rot"]);
        assert_eq!(component_names(Sequence::YXY), ["e1", "e2", "e3"]);
    }

    /// The ISB shoulder Y-X-Y: the arm lowered to 0.05° of elevation and raised again, four
    /// times, in a constant plane (e1 = 30°) with a constant axial rotation (e3 = −20°), and
    /// 0.1° of orientation noise. Near the lock the noise swings e1 and e3 by up to 180°;
    /// unwrapped through it they would gather turns. Here no turn is added, the frames near
    /// the lock are flagged, and elsewhere the angles are the truth.
    #[test]
    fn yxy_is_not_unwrapped_through_gimbal_lock() {
        let n = 800;
        let (e1, e3) = (30f64.to_radians(), -20f64.to_radians());
        let mut seed = 7u64;
        let mut noise = || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5) * 2.0 * 0.1f64.to_radians()
        };
        let elevation: Vec<f64> = (0..n)
            .map(|k| {
                let t = k as f64 / n as f64;
                (20.025 + 19.975 * (8.0 * std::f64::consts::PI * t).cos()).to_radians()
            })
            .collect();
        let dist: Vec<Matrix3<f64>> = elevation
            .iter()
            .map(|&b| {
                Sequence::YXY.compose([e1, b, e3])
                    * Sequence::XYZ.compose([noise(), noise(), noise()])
            })
            .collect();
        let prox = vec![Matrix3::identity(); n];
        let ja = joint_angles(&prox, &dist, Sequence::YXY);
        let mut flagged = 0;
        for (k, a) in ja.angles.iter().enumerate() {
            assert!(
                a[0].abs() <= std::f64::consts::PI && a[2].abs() <= std::f64::consts::PI,
                "frame {k}: {a:?}"
            );
            assert!(
                (Sequence::YXY.compose(*a) - dist[k]).norm() < 1e-9,
                "frame {k}"
            );
            if ja.gimbal_lock[k] {
                flagged += 1;
                assert!(a[1].to_degrees() < NEAR_LOCK_DEG + 0.2, "frame {k}: {a:?}");
            } else {
                // 0.17° (0.003 rad) of noise, amplified by at most 1/sin(10°) = 5.8.
                assert!(
                    (a[0] - e1).abs() < 0.02 && (a[2] - e3).abs() < 0.02,
                    "frame {k}: {a:?}"
                );
            }
        }
        assert!(flagged > 40, "{flagged} frames near the lock");
    }

    /// A Cardan path circling 15° from the lock four times, both outer angles winding
    /// (−4 turns each if unwrapped): they stay principal, each frame's rotation is the same,
    /// and the frames where they step back by a turn are flagged.
    #[test]
    fn cardan_angles_do_not_wind_near_the_lock() {
        let n = 400;
        let turns = |k: usize| -8.0 * std::f64::consts::PI * k as f64 / n as f64;
        let dist: Vec<Matrix3<f64>> = (0..n)
            .map(|k| Sequence::ZXY.compose([turns(k), 75f64.to_radians(), turns(k)]))
            .collect();
        let prox = vec![Matrix3::identity(); n];
        let ja = joint_angles(&prox, &dist, Sequence::ZXY);
        for (k, a) in ja.angles.iter().enumerate() {
            assert!(
                a[0].abs() <= std::f64::consts::PI + 1e-12
                    && a[2].abs() <= std::f64::consts::PI + 1e-12,
                "frame {k}: {a:?}"
            );
            assert!(
                (Sequence::ZXY.compose(*a) - dist[k]).norm() < 1e-9,
                "frame {k}"
            );
        }
        let steps = ja.rewrapped.iter().filter(|r| **r).count();
        assert!((4..=8).contains(&steps), "{steps} steps");
        assert!(
            !ja.gimbal_lock.iter().any(|g| *g),
            "15° from the lock is not flagged"
        );
        // 35° from the lock (outside REWRAP_DEG) the same path unwraps as before.
        let dist: Vec<Matrix3<f64>> = (0..n)
            .map(|k| Sequence::ZXY.compose([turns(k), 55f64.to_radians(), turns(k)]))
            .collect();
        let ja = joint_angles(&prox, &dist, Sequence::ZXY);
        assert!(!ja.rewrapped.iter().any(|r| *r));
        assert!((ja.angles[n - 1][0] - turns(n - 1)).abs() < 1e-9);
    }

    #[test]
    fn untracked_frames_are_nan() {
        let mut d = vec![Matrix3::identity(); 3];
        d[1] = Matrix3::repeat(f64::NAN);
        let ja = joint_angles(&[Matrix3::identity(); 3], &d, Sequence::ZXY);
        assert!(ja.angles[1][0].is_nan() && ja.angles[2][0] == 0.0);
    }
}
