//! Least-squares rigid fit of a marker cluster (Horn 1987, "Closed-form solution of absolute
//! orientation using unit quaternions", J Opt Soc Am A 4:629).
//!
//! The rotation is the eigenvector of the largest eigenvalue of Horn's 4×4 symmetric matrix,
//! found by Newton's method on its characteristic polynomial (Theobald 2005), with nalgebra's
//! symmetric eigen-decomposition as the fallback for close eigenvalues. Unlike a fixed-size 3×3 SVD (which in
//! nalgebra goes through the eigenvectors of MᵀM and squares the condition number — it lost
//! 0.77 rad on a nearly collinear cluster, nalgebra issue #1172), this stays accurate for
//! clusters that are close to collinear.

use nalgebra::{Matrix3, Matrix4, Vector3};

/// The pose that best maps a cluster's local marker coordinates onto their observed positions:
/// `observed ≈ rotation · local + translation`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RigidFit {
    /// Rotation local → lab.
    pub rotation: Matrix3<f64>,
    /// Translation (the local origin in the lab), m.
    pub translation: Vector3<f64>,
    /// Root-mean-square distance between the fitted and observed markers, m.
    pub rms_m: f64,
}

/// Why a cluster could not be fitted.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum FitError {
    /// Fewer than three markers.
    #[error("fewer than 3 markers ({0})")]
    TooFewMarkers(usize),
    /// The markers are (nearly) collinear, so the rotation about their line is undefined.
    #[error("the markers are collinear")]
    Collinear,
    /// A non-finite coordinate.
    #[error("a coordinate is not finite")]
    NonFinite,
}

/// The smallest ratio of the cluster's second to first principal spread (√λ2/√λ1) accepted:
/// below it the rotation about the cluster's line is not determined by the data.
pub const MIN_SPREAD_RATIO: f64 = 1e-6;

/// Fits `observed[i] ≈ R · local[i] + t` in the least-squares sense (equal weights).
///
/// Written on plain arrays (no intermediate nalgebra matrices): it runs once per segment and
/// frame, so it is the innermost loop of tracking.
#[inline]
pub fn fit_rigid(local: &[Vector3<f64>], observed: &[Vector3<f64>]) -> Result<RigidFit, FitError> {
    let n = local.len().min(observed.len());
    if n < 3 {
        return Err(FitError::TooFewMarkers(n));
    }
    let (local, observed) = (&local[..n], &observed[..n]);
    if local
        .iter()
        .chain(observed)
        .any(|p| !(p.x.is_finite() && p.y.is_finite() && p.z.is_finite()))
    {
        return Err(FitError::NonFinite);
    }
    let inv = 1.0 / n as f64;
    let ca: Vector3<f64> = local.iter().sum::<Vector3<f64>>() * inv;
    let cb: Vector3<f64> = observed.iter().sum::<Vector3<f64>>() * inv;
    // S = Σ a' b'ᵀ, the local spread Σ a' a'ᵀ (upper triangle) and Σ|b'|².
    let mut s = [[0.0f64; 3]; 3];
    let mut sp = [0.0f64; 6];
    let mut gb = 0.0;
    for (a, b) in local.iter().zip(observed) {
        let (a, b) = (a - ca, b - cb);
        for r in 0..3 {
            for c in 0..3 {
                s[r][c] += a[r] * b[c];
            }
        }
        sp[0] += a.x * a.x;
        sp[1] += a.x * a.y;
        sp[2] += a.x * a.z;
        sp[3] += a.y * a.y;
        sp[4] += a.y * a.z;
        sp[5] += a.z * a.z;
        gb += b.norm_squared();
    }
    // Collinearity: for the spread's eigenvalues l1 ≥ l2 ≥ l3, the second invariant
    // I2 = l1·l2 + l1·l3 + l2·l3 ≥ l1·l2, and l1 ≤ tr; so I2 < r²·tr² flags l2 < r²·l1-ish.
    let tr = sp[0] + sp[3] + sp[5];
    let i2 = sp[0] * sp[3] + sp[0] * sp[5] + sp[3] * sp[5]
        - sp[1] * sp[1]
        - sp[2] * sp[2]
        - sp[4] * sp[4];
    // (Written to refuse NaN too: an overflow in the sums must not pass as a spread cluster.)
    if !(tr.is_finite() && tr > 0.0 && i2 >= MIN_SPREAD_RATIO * MIN_SPREAD_RATIO * tr * tr) {
        return Err(FitError::Collinear);
    }
    let [[sxx, sxy, sxz], [syx, syy, syz], [szx, szy, szz]] = s;
    // Horn's symmetric matrix N (his eq. 4.3's layout, quaternion order w, x, y, z).
    let horn = [
        [sxx + syy + szz, syz - szy, szx - sxz, sxy - syx],
        [syz - szy, sxx - syy - szz, sxy + syx, szx + sxz],
        [szx - sxz, sxy + syx, -sxx + syy - szz, syz + szy],
        [sxy - syx, szx + sxz, syz + szy, -sxx - syy + szz],
    ];
    let q = largest_eigenvector(&horn, s, 0.5 * (tr + gb));
    let rotation = rotation_from_quaternion(q);
    let translation = cb - rotation * ca;
    let sq: f64 = local
        .iter()
        .zip(observed)
        .map(|(a, b)| (rotation * a + translation - b).norm_squared())
        .sum();
    Ok(RigidFit {
        rotation,
        translation,
        rms_m: (sq * inv).sqrt(),
    })
}

/// The rotation matrix of the quaternion `q = (w, x, y, z)`, normalised first.
fn rotation_from_quaternion(q: [f64; 4]) -> Matrix3<f64> {
    let norm2 = q.iter().map(|c| c * c).sum::<f64>();
    let k = 2.0 / norm2;
    let [w, x, y, z] = q;
    #[rustfmt::skip]
    let r = Matrix3::new(
        1.0 - k * (y * y + z * z), k * (x * y - w * z),       k * (x * z + w * y),
        k * (x * y + w * z),       1.0 - k * (x * x + z * z), k * (y * z - w * x),
        k * (x * z - w * y),       k * (y * z + w * x),       1.0 - k * (x * x + y * y),
    );
    r
}

/// Determinant of the 3×3 minor of `m` on rows `r` and columns `c`.
#[inline(always)]
fn minor3(m: &[[f64; 4]; 4], r: [usize; 3], c: [usize; 3]) -> f64 {
    m[r[0]][c[0]] * (m[r[1]][c[1]] * m[r[2]][c[2]] - m[r[1]][c[2]] * m[r[2]][c[1]])
        - m[r[0]][c[1]] * (m[r[1]][c[0]] * m[r[2]][c[2]] - m[r[1]][c[2]] * m[r[2]][c[0]])
        + m[r[0]][c[2]] * (m[r[1]][c[0]] * m[r[2]][c[1]] - m[r[1]][c[1]] * m[r[2]][c[0]])
}

/// The indices other than `i` in 0..4.
#[inline(always)]
fn others(i: usize) -> [usize; 3] {
    [[1, 2, 3], [0, 2, 3], [0, 1, 3], [0, 1, 2]][i]
}

/// Cofactor (r, c) of `m`.
#[inline(always)]
fn cofactor(m: &[[f64; 4]; 4], r: usize, c: usize) -> f64 {
    let d = minor3(m, others(r), others(c));
    if (r + c).is_multiple_of(2) { d } else { -d }
}

/// Determinant of a 4×4 matrix by the Laplace expansion in 2×2 minors.
fn det4(a: &[[f64; 4]; 4]) -> f64 {
    let s0 = a[0][0] * a[1][1] - a[1][0] * a[0][1];
    let s1 = a[0][0] * a[1][2] - a[1][0] * a[0][2];
    let s2 = a[0][0] * a[1][3] - a[1][0] * a[0][3];
    let s3 = a[0][1] * a[1][2] - a[1][1] * a[0][2];
    let s4 = a[0][1] * a[1][3] - a[1][1] * a[0][3];
    let s5 = a[0][2] * a[1][3] - a[1][2] * a[0][3];
    let c5 = a[2][2] * a[3][3] - a[3][2] * a[2][3];
    let c4 = a[2][1] * a[3][3] - a[3][1] * a[2][3];
    let c3 = a[2][1] * a[3][2] - a[3][1] * a[2][2];
    let c2 = a[2][0] * a[3][3] - a[3][0] * a[2][3];
    let c1 = a[2][0] * a[3][2] - a[3][0] * a[2][2];
    let c0 = a[2][0] * a[3][1] - a[3][0] * a[2][1];
    s0 * c5 - s1 * c4 + s2 * c3 + s3 * c2 - s4 * c1 + s5 * c0
}

/// The unit eigenvector of the largest eigenvalue of Horn's traceless symmetric matrix `n`
/// (built from the correlation matrix `s`), whose largest eigenvalue is at most `upper`
/// (Horn's bound (Σ|a'|² + Σ|b'|²)/2).
///
/// Fast path (after Theobald 2005, "Rapid calculation of RMSDs using a quaternion-based
/// characteristic polynomial", Acta Cryst A61:478): Newton's method on the characteristic
/// polynomial `λ⁴ + c2·λ² + c1·λ + c0` (c2 = −2‖S‖², c1 = −8·det S, c0 = det N) from the upper
/// bound, then the eigenvector as the largest row of the adjugate of `N − λI`. When the two
/// largest eigenvalues nearly coincide (the adjugate vanishes) or Newton does not settle, it
/// falls back to nalgebra's full symmetric eigen-decomposition.
fn largest_eigenvector(n: &[[f64; 4]; 4], s: [[f64; 3]; 3], upper: f64) -> [f64; 4] {
    let c2 = -2.0 * s.iter().flatten().map(|v| v * v).sum::<f64>();
    let det_s = s[0][0] * (s[1][1] * s[2][2] - s[1][2] * s[2][1])
        - s[0][1] * (s[1][0] * s[2][2] - s[1][2] * s[2][0])
        + s[0][2] * (s[1][0] * s[2][1] - s[1][1] * s[2][0]);
    let c1 = -8.0 * det_s;
    let c0 = det4(n);
    let mut lambda = upper.max(1e-300);
    let mut converged = false;
    for _ in 0..60 {
        let l2 = lambda * lambda;
        let b = (l2 + c2) * lambda;
        let a = b + c1;
        let p = a * lambda + c0;
        let dp = 2.0 * l2 * lambda + b + a;
        if dp == 0.0 || !dp.is_finite() {
            break;
        }
        let step = p / dp;
        lambda -= step;
        if step.abs() <= 1e-14 * lambda.abs().max(1e-300) {
            converged = true;
            break;
        }
    }
    if converged {
        let mut m = *n;
        for (i, row) in m.iter_mut().enumerate() {
            row[i] -= lambda;
        }
        let (mut best, mut best_abs) = (0, 0.0);
        for i in 0..4 {
            let a = cofactor(&m, i, i).abs();
            if a > best_abs {
                best = i;
                best_abs = a;
            }
        }
        let scale = lambda.abs().max(upper);
        // A small adjugate means close eigenvalues, where the full decomposition is more precise.
        if best_abs > 1e-4 * scale * scale * scale
            && let Some(v) = adjugate_row(&m, best)
        {
            // The polynomial's root is only as precise as ε·λ²/gap, so the adjugate's vector
            // errs by ε·(λ/gap)² (2e-9 at gap/λ = 2e-4). Where the gap is under 1 % (the
            // adjugate measures it: best_abs/scale³ ≈ gap/λ), one Rayleigh quotient λ = vᵀNv
            // (error quadratic in the vector's) and a second adjugate bring it to ε·λ/gap;
            // above, the error is under 1e-12 already.
            if best_abs > 1e-2 * scale * scale * scale {
                return v;
            }
            let rayleigh: f64 = (0..4)
                .map(|r| v[r] * (0..4).map(|c| n[r][c] * v[c]).sum::<f64>())
                .sum();
            let mut m = *n;
            for (i, row) in m.iter_mut().enumerate() {
                row[i] -= rayleigh;
            }
            return adjugate_row(&m, best).unwrap_or(v);
        }
    }
    let eig = Matrix4::from_fn(|r, c| n[r][c]).symmetric_eigen();
    let imax = (0..4)
        .max_by(|&i, &j| eig.eigenvalues[i].total_cmp(&eig.eigenvalues[j]))
        .unwrap_or(0);
    std::array::from_fn(|j| eig.eigenvectors[(j, imax)])
}

/// Row `row` of the adjugate of the singular `m` (an eigenvector of the matrix `m` was shifted
/// from), normalised; `None` when it vanishes.
fn adjugate_row(m: &[[f64; 4]; 4], row: usize) -> Option<[f64; 4]> {
    let v: [f64; 4] = std::array::from_fn(|j| cofactor(m, row, j));
    let norm = v.iter().map(|c| c * c).sum::<f64>().sqrt();
    (norm.is_finite() && norm > 0.0).then(|| v.map(|c| c / norm))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rotation::Sequence;
    use proptest::prelude::*;

    fn apply(r: &Matrix3<f64>, t: &Vector3<f64>, pts: &[Vector3<f64>]) -> Vec<Vector3<f64>> {
        pts.iter().map(|p| r * p + t).collect()
    }

    #[test]
    fn too_few_and_collinear_are_refused() {
        let p = [Vector3::new(0.0, 0.0, 0.0), Vector3::new(1.0, 0.0, 0.0)];
        assert_eq!(fit_rigid(&p, &p), Err(FitError::TooFewMarkers(2)));
        let line = [
            Vector3::new(0.0, 0.0, 0.0),
            Vector3::new(0.1, 0.0, 0.0),
            Vector3::new(0.2, 0.0, 0.0),
        ];
        assert_eq!(fit_rigid(&line, &line), Err(FitError::Collinear));
        let mut bad = line;
        bad[0].x = f64::NAN;
        assert_eq!(fit_rigid(&bad, &line), Err(FitError::NonFinite));
        // Finite coordinates whose squares overflow are refused, not fitted to NaN.
        let huge = [
            Vector3::new(1e200, 0.0, 0.0),
            Vector3::new(0.0, 1e200, 0.0),
            Vector3::new(0.0, 0.0, -1e200),
        ];
        assert!(fit_rigid(&huge, &huge).is_err());
    }

    #[test]
    fn nearly_collinear_cluster_keeps_its_accuracy() {
        // Four markers 0.1 mm off a 10 cm line: the case that cost a 3×3 SVD 0.77 rad.
        let local = [
            Vector3::new(0.0, 0.0, 0.0),
            Vector3::new(0.03, 0.0001, 0.0),
            Vector3::new(0.06, 0.0, 0.0001),
            Vector3::new(0.10, -0.0001, 0.0),
        ];
        let r = Sequence::ZXY.compose([1.0, -0.7, 2.5]);
        let t = Vector3::new(0.3, 1.2, -0.4);
        let fit = fit_rigid(&local, &apply(&r, &t, &local)).unwrap();
        let angle = (((fit.rotation.transpose() * r).trace() - 1.0) / 2.0)
            .clamp(-1.0, 1.0)
            .acos();
        assert!(angle < 1e-6, "rotation error {angle} rad");
        assert!(fit.rms_m < 1e-12, "rms {} angle {angle}", fit.rms_m);
    }

    #[test]
    fn determinant_and_cofactors_match_nalgebra() {
        let a = [
            [0.3, -1.2, 0.7, 2.0],
            [-1.2, 0.5, 0.1, -0.4],
            [0.7, 0.1, -2.2, 0.9],
            [2.0, -0.4, 0.9, 1.4],
        ];
        let m = Matrix4::from_fn(|r, c| a[r][c]);
        assert!((det4(&a) - m.determinant()).abs() < 1e-12);
        let adj = m.try_inverse().unwrap() * m.determinant();
        for r in 0..4 {
            for c in 0..4 {
                // adj = cofactorᵀ.
                assert!((cofactor(&a, r, c) - adj[(c, r)]).abs() < 1e-12);
            }
        }
    }

    proptest! {
        /// The Newton eigenvector is the full decomposition's (up to sign), and the fit is
        /// optimal: no nearby rotation has a smaller residual.
        #[test]
        fn newton_eigenvector_is_the_largest(
            pts in proptest::collection::vec(proptest::array::uniform3(-0.1f64..0.1), 3..7),
            noise in proptest::collection::vec(proptest::array::uniform3(-0.01f64..0.01), 7),
            angles in proptest::array::uniform3(-3.1f64..3.1),
        ) {
            let local: Vec<Vector3<f64>> = pts.iter().map(|p| Vector3::from(*p)).collect();
            let r = Sequence::ZXY.compose(angles);
            let obs: Vec<Vector3<f64>> = local.iter().zip(&noise).map(|(p, e)| r * p + Vector3::from(*e)).collect();
            if let Ok(fit) = fit_rigid(&local, &obs) {
                let ca: Vector3<f64> = local.iter().sum::<Vector3<f64>>() / local.len() as f64;
                let cb: Vector3<f64> = obs.iter().sum::<Vector3<f64>>() / obs.len() as f64;
                let mut s = Matrix3::zeros();
                for (a, b) in local.iter().zip(&obs) {
                    s += (a - ca) * (b - cb).transpose();
                }
                let (sxx, sxy, sxz) = (s[(0, 0)], s[(0, 1)], s[(0, 2)]);
                let (syx, syy, syz) = (s[(1, 0)], s[(1, 1)], s[(1, 2)]);
                let (szx, szy, szz) = (s[(2, 0)], s[(2, 1)], s[(2, 2)]);
                #[rustfmt::skip]
                let horn = Matrix4::new(
                    sxx + syy + szz, syz - szy,        szx - sxz,        sxy - syx,
                    syz - szy,       sxx - syy - szz,  sxy + syx,        szx + sxz,
                    szx - sxz,       sxy + syx,        -sxx + syy - szz, syz + szy,
                    sxy - syx,       szx + sxz,        syz + szy,        -sxx - syy + szz,
                );
                let eig = horn.symmetric_eigen();
                let mut order = [0usize, 1, 2, 3];
                order.sort_by(|&i, &j| eig.eigenvalues[j].total_cmp(&eig.eigenvalues[i]));
                let gap = eig.eigenvalues[order[0]] - eig.eigenvalues[order[1]];
                let v = eig.eigenvectors.column(order[0]);
                let q = nalgebra::UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(v[0], v[1], v[2], v[3]));
                let reference = q.to_rotation_matrix().into_inner();
                // The eigenvector's error scales with 1/gap (Davis–Kahan): compare only where the
                // problem is well conditioned.
                if gap > 1e-6 * eig.eigenvalues[order[0]].abs() {
                    prop_assert!((fit.rotation - reference).norm() < 1e-9, "gap {gap}: {} vs {}", fit.rotation, reference);
                }
                let mut best = f64::INFINITY;
                // Any rotation's residual is ≥ the optimum: perturbing the fit must not lower it.
                for d in [1e-4, -1e-4] {
                    for axis in 0..3 {
                        let mut a = [0.0; 3];
                        a[axis] = d;
                        let rp = fit.rotation * Sequence::XYZ.compose(a);
                        let t = cb - rp * ca;
                        let sq: f64 = local.iter().zip(&obs).map(|(p, o)| (rp * p + t - o).norm_squared()).sum();
                        best = best.min((sq / local.len() as f64).sqrt());
                    }
                }
                prop_assert!(fit.rms_m <= best + 1e-15, "fit {} vs perturbed {}", fit.rms_m, best);
            }
        }

        #[test]
        fn recovers_random_rigid_motions(
            angles in proptest::array::uniform3(-3.1f64..3.1),
            t in proptest::array::uniform3(-2.0f64..2.0),
            pts in proptest::collection::vec(proptest::array::uniform3(-0.1f64..0.1), 3..8),
        ) {
            let local: Vec<Vector3<f64>> = pts.iter().map(|p| Vector3::from(*p)).collect();
            let r = Sequence::XYZ.compose(angles);
            let t = Vector3::from(t);
            match fit_rigid(&local, &apply(&r, &t, &local)) {
                Ok(fit) => {
                    // Exact data: the residual is zero and the markers are reproduced.
                    prop_assert!(fit.rms_m < 1e-9);
                    prop_assert!((fit.rotation.transpose() * fit.rotation - Matrix3::identity()).norm() < 1e-12);
                    prop_assert!((fit.rotation.determinant() - 1.0).abs() < 1e-12);
                    // Unless the cluster is poorly spread, the pose itself is recovered.
                    let spread: f64 = local.iter().map(|p| (p - local[0]).norm()).fold(0.0, f64::max);
                    if spread > 0.02 {
                        prop_assert!((fit.rotation - r).norm() < 1e-6, "{} vs {}", fit.rotation, r);
                    }
                }
                Err(FitError::Collinear) => {}
                Err(e) => prop_assert!(false, "{e}"),
            }
        }

        #[test]
        fn noise_gives_a_residual_of_its_size(seed in 0u64..1000) {
            let local = [
                Vector3::new(0.05, 0.0, 0.0), Vector3::new(0.0, 0.06, 0.0),
                Vector3::new(0.0, 0.0, 0.07), Vector3::new(0.04, 0.04, 0.04),
            ];
            let mut obs = local.to_vec();
            let mut x = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            for p in obs.iter_mut() {
                for c in p.iter_mut() {
                    x ^= x << 13; x ^= x >> 7; x ^= x << 17;
                    *c += ((x % 2001) as f64 / 1000.0 - 1.0) * 1e-3;
                }
            }
            let fit = fit_rigid(&local, &obs).unwrap();
            prop_assert!(fit.rms_m < 2e-3);
        }
    }
}
