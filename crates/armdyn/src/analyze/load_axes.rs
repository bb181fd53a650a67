//! Load-axes stage: the anatomical components of the joint loads, computed by the dynamics in
//! the distal segment's axes, re-expressed in the axes `[processing] load_axes` chooses.

use crate::kinematics::tracking::{SegmentTrack, TrialPoses};
use crate::model::{Anatomical, ArmLoads};
use crate::subject::LoadAxes;
use nalgebra::{Matrix3, Vector3};

/// Re-expresses the anatomical components of the loads (computed by the dynamics in the
/// distal segment's axes) in the axes chosen by `[processing] load_axes` (SPEC §5 default:
/// distal). Runs in the arm's right-equivalent space, before lab components are reflected back.
pub(crate) fn express_loads(
    loads: &mut ArmLoads,
    poses: &TrialPoses,
    hand: &SegmentTrack,
    axes: LoadAxes,
) {
    use crate::model::anatomical_components;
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
        (&mut loads.shoulder, thorax, &poses.upper_arm.rotation[..]),
        (
            &mut loads.elbow,
            &poses.upper_arm.rotation[..],
            &poses.forearm.rotation[..],
        ),
        (
            &mut loads.wrist,
            &poses.forearm.rotation[..],
            &hand.rotation[..],
        ),
    ];
    match axes {
        LoadAxes::Distal => {}
        LoadAxes::Proximal => {
            for (j, prox, _) in joints {
                for (k, r) in prox.iter().enumerate().take(j.force.len()) {
                    j.force_anatomical[k] = anatomical_components(r, &j.force[k]);
                    j.moment_anatomical[k] = anatomical_components(r, &j.moment[k]);
                }
            }
        }
        LoadAxes::Jcs => {
            for (j, prox, dist) in joints {
                for (k, (p, d)) in prox.iter().zip(dist.iter()).enumerate().take(j.force.len()) {
                    j.force_anatomical[k] = jcs_components(p, d, &j.force[k]);
                    j.moment_anatomical[k] = jcs_components(p, d, &j.moment[k]);
                }
            }
        }
    }
}

/// Components `[fe, aa, rot]` of `v` on the joint coordinate system of Grood & Suntay (1983):
/// e1 = the proximal Z (flexion) axis, e3 = the distal Y (long) axis, e2 = e3 × e1 (floating),
/// as the non-orthogonal decomposition `v = c1·e1 + c2·e2 + c3·e3` (so the components sum to
/// the vector; Desroches et al. 2010, J Biomech 43:2677). NaN at gimbal lock (e1 ∥ e3).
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
    use crate::rotation::Sequence;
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
}
