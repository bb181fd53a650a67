//! Random field theory (RFT) for 1-D Student's t fields.
//!
//! For a smooth 1-D t field with ν degrees of freedom sampled on a search region whose resel
//! counts are `R = [R0, R1]` (R0 = 1 for an unbroken field, R1 = (Q − 1)/FWHM for Q nodes),
//! the expected Euler characteristic of the excursion set above `u` is
//! (Worsley et al. 1996, Hum Brain Mapp 4:58–73, Table 2; Worsley et al. 2004)
//!
//! ```text
//! E[EC] = R0·EC0(u) + R1·EC1(u),
//! EC0(u) = P(T > u),   EC1(u) = √(4 ln 2)/(2π) · (1 + u²/ν)^(−(ν−1)/2).
//! ```
//!
//! Following SPM's `spm_P_RF` and its 1-D specialisation by Pataky (2016), each density is
//! floored at machine epsilon and the Poisson clumping heuristic (Friston et al. 1994, Hum
//! Brain Mapp 1:210–220) turns expectations into probabilities:
//!
//! * height: `P(max > u) = 1 − exp(−E[EC])`; the result is then replaced by the Bonferroni
//!   bound `Q·P(T > u)` when that is smaller (very rough fields) and is never smaller than the
//!   0-D probability `P(T > u)`;
//! * cluster extent: with `Ek = EC0/EC1` the expected resels per cluster,
//!   `P(extent ≥ k) = exp(−β k²)`, `β = (Γ(3/2)/Ek)²`, and the corrected cluster p is
//!   `1 − exp(−E[EC]·P(extent ≥ k))`.
//!
//! These are exactly the quantities spm1d reports (verified against its output in
//! `tests/it/golden.rs`); the formulas are implemented here from the cited papers.

use crate::dist::{bisect_decreasing, t_sf};
use crate::error::StatsError;

const EPS: f64 = f64::EPSILON;
const SQRT_4LN2: f64 = 1.665_109_222_315_395_5; // √(4 ln 2)
const GAMMA_3_2: f64 = 0.886_226_925_452_758; // Γ(3/2) = √π / 2

/// Euler characteristic densities `[EC0, EC1]` of a 1-D t field at height `u` (unfloored).
pub fn ec_density_t(u: f64, df: f64) -> [f64; 2] {
    let ec0 = t_sf(u, df);
    let ec1 = SQRT_4LN2 / (2.0 * std::f64::consts::PI) * (1.0 + u * u / df).powf(-0.5 * (df - 1.0));
    [ec0, ec1]
}

/// Expected Euler characteristic (number of upcrossings) and expected resels per upcrossing.
fn expectations(u: f64, df: f64, resels: [f64; 2]) -> (f64, f64) {
    let r1 = if resels[1] == 0.0 { EPS } else { resels[1] };
    let [e0, e1] = ec_density_t(u, df);
    let (e0, e1) = (e0.max(EPS), e1.max(EPS));
    let ec = resels[0] * e0 + r1 * e1;
    let ek = (e0 * r1) / (r1 * e1);
    (ec, ek)
}

/// Corrected probability that the maximum of a 1-D t field exceeds `u` (one tail).
///
/// `nodes`: the number of field nodes Q for the Bonferroni comparison (spm1d's default
/// `withBonf=True`); `None` skips it.
pub fn p_max(u: f64, df: f64, resels: [f64; 2], nodes: Option<usize>) -> f64 {
    let (ec, _) = expectations(u, df, resels);
    let mut p = -(-(ec + EPS)).exp_m1();
    let p0 = t_sf(u, df);
    if let Some(q) = nodes {
        p = p.min((q as f64 * p0).min(1.0));
    }
    p.max(p0.min(1.0))
}

/// Corrected p of one suprathreshold cluster (one tail) of extent `extent_resels` (in resels)
/// for a field thresholded at height `u` (spm1d passes the cluster's minimum height, which
/// is the threshold for an interpolated cluster).
pub fn p_cluster(extent_resels: f64, u: f64, df: f64, resels: [f64; 2]) -> f64 {
    let (ec, ek) = expectations(u, df, resels);
    let pk = if extent_resels == 0.0 {
        1.0
    } else {
        let beta = (GAMMA_3_2 / ek).powi(2);
        (-beta * extent_resels * extent_resels).exp()
    };
    if pk == 0.0 {
        return 0.0;
    }
    let mut p = -(-(ec + EPS) * pk).exp_m1();
    if extent_resels == 0.0 {
        p = p.max(t_sf(u, df));
    }
    p
}

/// Critical threshold `u*` with `p_max(u*) = alpha_tail` (pass α/2 for a two-tailed test).
pub fn critical_threshold(
    alpha_tail: f64,
    df: f64,
    resels: [f64; 2],
    nodes: Option<usize>,
) -> Result<f64, StatsError> {
    if !(alpha_tail > 0.0 && alpha_tail <= 0.5) {
        return Err(StatsError::InvalidAlpha(alpha_tail));
    }
    if df.is_nan() || df <= 0.0 || !resels.iter().all(|r| r.is_finite() && *r >= 0.0) {
        return Err(StatsError::InvalidArgument(format!(
            "degrees of freedom {df} or resels {resels:?} out of range"
        )));
    }
    // p_max ≥ P(T > u) and α ≤ ½, so the root is at u ≥ 0, where p_max is decreasing.
    let f = |u: f64| p_max(u, df, resels, nodes) - alpha_tail;
    let lo = 0.0;
    let mut hi = 1.0;
    while f(hi) > 0.0 {
        hi *= 2.0;
        if hi > 1e15 {
            return Err(StatsError::InvalidArgument(format!(
                "no finite critical threshold for alpha {alpha_tail}"
            )));
        }
    }
    Ok(bisect_decreasing(f, lo, hi))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn threshold_inverts_p_max() {
        let r = [1.0, 100.0 / 15.0];
        let u = critical_threshold(0.025, 10.0, r, Some(101)).unwrap();
        assert!((p_max(u, 10.0, r, Some(101)) - 0.025).abs() < 1e-12);
        // More resels (rougher field) need a higher threshold.
        let u2 = critical_threshold(0.025, 10.0, [1.0, 20.0], Some(101)).unwrap();
        assert!(u2 > u);
        // Never below the uncorrected 0-D threshold.
        assert!(u > crate::dist::t_isf(0.025, 10.0));
    }

    #[test]
    fn bonferroni_caps_rough_fields() {
        // With R1 = 60 for 61 nodes, RFT would exceed Bonferroni: the threshold is Bonferroni's.
        let u = critical_threshold(0.025, 10.0, [1.0, 60.0], Some(61)).unwrap();
        let bonf = crate::dist::t_isf(0.025 / 61.0, 10.0);
        assert!((u - bonf).abs() < 1e-9, "{u} vs {bonf}");
    }

    #[test]
    fn cluster_p_decreases_with_extent() {
        let r = [1.0, 7.0];
        let p1 = p_cluster(0.1, 3.5, 8.0, r);
        let p2 = p_cluster(0.5, 3.5, 8.0, r);
        assert!(p1 > p2 && p2 > 0.0 && p1 < 1.0);
    }

    #[test]
    fn bad_alpha_is_an_error() {
        assert!(critical_threshold(0.0, 5.0, [1.0, 5.0], None).is_err());
        assert!(critical_threshold(0.7, 5.0, [1.0, 5.0], None).is_err());
        assert!(critical_threshold(f64::NAN, 5.0, [1.0, 5.0], None).is_err());
    }
}
