//! SCoRE, the symmetrical centre of rotation estimation (Ehrig et al. 2006, J Biomech
//! 39:2798–2809): the point fixed in both segments' frames that moves least, by linear least
//! squares over the frames of a movement trial,
//! `R_p,k · c_p + t_p,k ≈ R_d,k · c_d + t_d,k` for the unknowns `c_p`, `c_d`.

use super::tracking::SegmentTrack;
use nalgebra::{Matrix3, Matrix6, Vector3, Vector6};

/// A joint centre found by SCoRE.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ScoreFit {
    /// The centre in the proximal segment's frame, m.
    pub centre_proximal: Vector3<f64>,
    /// The centre in the distal segment's frame, m.
    pub centre_distal: Vector3<f64>,
    /// RMS distance between the two estimates of the centre over the frames, m.
    pub rms_m: f64,
    /// Frames used.
    pub frames: usize,
}

/// Why SCoRE failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ScoreError {
    /// Too few frames with both segments tracked.
    #[error("only {0} frames with both segments tracked")]
    TooFewFrames(usize),
    /// The movement does not determine the centre (rotation about one axis only, or none).
    #[error("the movement does not determine the centre (rotate the joint in at least two planes)")]
    Underdetermined,
}

/// SCoRE over the frames where both segments are tracked.
pub fn score(proximal: &SegmentTrack, distal: &SegmentTrack) -> Result<ScoreFit, ScoreError> {
    let mut ata = Matrix6::zeros();
    let mut atb = Vector6::zeros();
    let mut used = Vec::new();
    let i3 = Matrix3::identity();
    for k in 0..proximal.origin.len().min(distal.origin.len()) {
        if !(proximal.tracked(k) && distal.tracked(k)) {
            continue;
        }
        let (rp, rd) = (&proximal.rotation[k], &distal.rotation[k]);
        let b = distal.origin[k] - proximal.origin[k];
        let cross = -(rp.transpose() * rd);
        // A = [R_p, −R_d]; AᵀA = [[I, −R_pᵀR_d], [−R_dᵀR_p, I]], Aᵀb = [R_pᵀ b; −R_dᵀ b].
        {
            let mut v = ata.fixed_view_mut::<3, 3>(0, 0);
            v += i3;
        }
        {
            let mut v = ata.fixed_view_mut::<3, 3>(3, 3);
            v += i3;
        }
        {
            let mut v = ata.fixed_view_mut::<3, 3>(0, 3);
            v += cross;
        }
        {
            let mut v = ata.fixed_view_mut::<3, 3>(3, 0);
            v += cross.transpose();
        }
        let up = rp.transpose() * b;
        let down = -(rd.transpose() * b);
        {
            let mut v = atb.fixed_rows_mut::<3>(0);
            v += up;
        }
        {
            let mut v = atb.fixed_rows_mut::<3>(3);
            v += down;
        }
        used.push(k);
    }
    if used.len() < 10 {
        return Err(ScoreError::TooFewFrames(used.len()));
    }
    // The system is singular along motions that leave the centre undetermined: demand a
    // clearly positive smallest eigenvalue (relative to the frame count).
    let ev = ata.symmetric_eigenvalues();
    let min = ev.iter().copied().fold(f64::INFINITY, f64::min);
    if !(min.is_finite() && min > 1e-4 * used.len() as f64) {
        return Err(ScoreError::Underdetermined);
    }
    let x = ata
        .cholesky()
        .ok_or(ScoreError::Underdetermined)?
        .solve(&atb);
    let (cp, cd) = (
        Vector3::new(x[0], x[1], x[2]),
        Vector3::new(x[3], x[4], x[5]),
    );
    let sq: f64 = used
        .iter()
        .map(|&k| {
            let a = proximal.rotation[k] * cp + proximal.origin[k];
            let b = distal.rotation[k] * cd + distal.origin[k];
            (a - b).norm_squared()
        })
        .sum();
    Ok(ScoreFit {
        centre_proximal: cp,
        centre_distal: cd,
        rms_m: (sq / used.len() as f64).sqrt(),
        frames: used.len(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kinematics::SegmentKind;
    use crate::rotation::Sequence;

    fn track(rot: Vec<Matrix3<f64>>, origin: Vec<Vector3<f64>>) -> SegmentTrack {
        let n = rot.len();
        SegmentTrack {
            kind: SegmentKind::UpperArm,
            rotation: rot,
            origin,
            rms_m: vec![0.0; n],
            markers: Vec::new(),
            marker_residual_m: Vec::new(),
            reconstructed: Vec::new(),
        }
    }

    #[test]
    fn finds_a_ball_joint_and_refuses_a_hinge() {
        // Proximal segment swaying; distal rotating about a centre c_p (proximal frame) that
        // sits at c_d in the distal frame.
        let (cp, cd) = (
            Vector3::new(0.02, -0.05, 0.17),
            Vector3::new(0.0, 0.01, -0.002),
        );
        let mut pr = Vec::new();
        let mut po = Vec::new();
        let mut dr = Vec::new();
        let mut dor = Vec::new();
        for k in 0..200 {
            let t = k as f64 * 0.01;
            let rp = Sequence::ZXY.compose([0.1 * t.sin(), 0.05 * (2.0 * t).cos(), 0.2 * t]);
            let op = Vector3::new(0.1 * t, 0.0, 1.2);
            let rd = rp
                * Sequence::ZXY.compose([
                    1.0 * (1.3 * t).sin(),
                    0.4 * (0.7 * t).cos(),
                    0.5 * t.sin(),
                ]);
            let c = rp * cp + op;
            pr.push(rp);
            po.push(op);
            dor.push(c - rd * cd);
            dr.push(rd);
        }
        let fit = score(&track(pr.clone(), po.clone()), &track(dr, dor)).unwrap();
        assert!((fit.centre_proximal - cp).norm() < 1e-9 && (fit.centre_distal - cd).norm() < 1e-9);
        assert!(fit.rms_m < 1e-9);
        // A hinge (rotation about one fixed axis): the centre slides along the axis.
        let hinge: Vec<Matrix3<f64>> = (0..200)
            .map(|k| Sequence::ZXY.compose([0.01 * k as f64, 0.0, 0.0]))
            .collect();
        let ident = vec![Matrix3::identity(); 200];
        let zero = vec![Vector3::zeros(); 200];
        assert_eq!(
            score(&track(ident, zero.clone()), &track(hinge, zero)),
            Err(ScoreError::Underdetermined)
        );
    }
}
