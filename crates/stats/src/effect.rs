//! The size of a group difference, beside its p-value: where the two group means differ
//! most, by how much (with a 95 % confidence interval), and in units of the pooled SD
//! (Hedges' g).
//!
//! A p-value says whether a difference is unlikely under the null hypothesis, not whether it
//! matters: with smooth curves a 0.1° difference can be "significant" at one node. An
//! [`Effect`] is what a report needs to judge that.
//!
//! * The node is the one with the largest |ȳ_a − ȳ_b| (first such node on ties).
//! * The confidence interval is **t-based** at that node: `(ȳ_a − ȳ_b) ± t(0.975, df) ·
//!   s_p √(1/n_a + 1/n_b)`, with the pooled (equal-variance) SD `s_p` and `df = n_a + n_b − 2`
//!   — the interval of the same t test the SPM runs node by node. It is a pointwise interval:
//!   it does not account for the node having been chosen as the largest difference (which
//!   biases |difference| upwards, most with few subjects).
//! * Hedges' g is Cohen's d at that node, `(ȳ_a − ȳ_b) / s_p`, times the exact small-sample
//!   correction `J(df) = Γ(df/2) / (√(df/2) Γ((df − 1)/2))` (Hedges 1981; ≈ 1 − 3/(4 df − 1)).
//!
//! Hedges LV (1981) Distribution theory for Glass's estimator of effect size and related
//! estimators. *J Educ Stat* 6:107–128.

use serde::Serialize;

use crate::dist::{ln_gamma, t_ppf};
use crate::error::{Group, StatsError};

/// How [`Effect::ci95`] is computed (the only method: t-based, pooled SD, at the node).
pub const CI_METHOD: &str = "t-based (pooled SD) at the node of the largest difference";

/// The largest difference of two groups' mean curves.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Effect {
    /// |ȳ_a − ȳ_b| at [`Effect::at_pct`], in the curves' unit.
    pub max_abs_difference: f64,
    /// ȳ_a − ȳ_b there, with its sign.
    pub difference: f64,
    /// Where, in % of the curve (node index · 100 / (nodes − 1)).
    pub at_pct: f64,
    /// 95 % confidence interval of `difference` (t-based, see the [module docs](self)).
    pub ci95: [f64; 2],
    /// Hedges' g at that node (sign of `difference`); ±∞ where the pooled SD is 0.
    pub hedges_g: f64,
}

/// Hedges' exact small-sample correction J(df) = Γ(df/2) / (√(df/2) Γ((df − 1)/2)), df > 1.
pub fn hedges_correction(df: f64) -> f64 {
    (ln_gamma(df / 2.0) - ln_gamma((df - 1.0) / 2.0)).exp() / (df / 2.0).sqrt()
}

/// The largest difference of the mean curves of `a` and `b` (curves of equal length, at
/// least two per group, finite values), with its 95 % CI and Hedges' g.
///
/// ```
/// let a = vec![vec![0.0, 1.0, 2.0], vec![0.0, 3.0, 2.0]];
/// let b = vec![vec![0.0, 0.0, 2.0], vec![0.0, 2.0, 2.0]];
/// let e = armdyn_stats::effect(&a, &b).unwrap();
/// assert_eq!((e.difference, e.at_pct), (1.0, 50.0));
/// assert!(e.ci95[0] < 1.0 && e.ci95[1] > 1.0);
/// ```
pub fn effect(a: &[Vec<f64>], b: &[Vec<f64>]) -> Result<Effect, StatsError> {
    let q = a.first().map_or(0, Vec::len);
    crate::spm::check_group(a, Group::A, q)?;
    crate::spm::check_group(b, Group::B, q)?;
    if q < 1 {
        return Err(StatsError::TooFewNodes { nodes: q });
    }
    let mean = |g: &[Vec<f64>], i: usize| g.iter().map(|c| c[i]).sum::<f64>() / g.len() as f64;
    let mut best = (0usize, f64::NEG_INFINITY);
    for i in 0..q {
        let d = (mean(a, i) - mean(b, i)).abs();
        if d > best.1 {
            best = (i, d);
        }
    }
    let i = best.0;
    let (ma, mb) = (mean(a, i), mean(b, i));
    let ss = |g: &[Vec<f64>], m: f64| g.iter().map(|c| (c[i] - m).powi(2)).sum::<f64>();
    let (na, nb) = (a.len() as f64, b.len() as f64);
    let df = na + nb - 2.0;
    let sp = ((ss(a, ma) + ss(b, mb)) / df).sqrt();
    let diff = ma - mb;
    let half = t_ppf(0.975, df) * sp * (1.0 / na + 1.0 / nb).sqrt();
    let hedges_g = if sp > 0.0 {
        diff / sp * hedges_correction(df)
    } else if diff == 0.0 {
        0.0
    } else {
        diff.signum() * f64::INFINITY
    };
    Ok(Effect {
        max_abs_difference: diff.abs(),
        difference: diff,
        at_pct: if q > 1 {
            i as f64 * 100.0 / (q - 1) as f64
        } else {
            0.0
        },
        ci95: [diff - half, diff + half],
        hedges_g,
    })
}

/// Holm's step-down adjustment of the p-values `p` (Holm 1979, *Scand J Stat* 6:65–70):
/// sorted ascending, the i-th smallest (1-based) becomes `max_{j ≤ i} min(1, (m − j + 1) p_(j))`.
/// Returned in the input order. NaN p-values are kept as NaN and not counted in `m`.
///
/// ```
/// let adj = armdyn_stats::holm(&[0.01, 0.04, 0.03]);
/// let want = [0.03, 0.06, 0.06]; // 3 · 0.01, 2 · 0.03, max(2 · 0.03, 1 · 0.04)
/// assert!(adj.iter().zip(want).all(|(x, y)| (x - y).abs() < 1e-15));
/// ```
pub fn holm(p: &[f64]) -> Vec<f64> {
    let mut order: Vec<usize> = (0..p.len()).filter(|&i| !p[i].is_nan()).collect();
    order.sort_by(|&x, &y| p[x].total_cmp(&p[y]));
    let m = order.len();
    let mut out = vec![f64::NAN; p.len()];
    let mut running = 0.0_f64;
    for (j, &i) in order.iter().enumerate() {
        running = running.max(((m - j) as f64 * p[i]).min(1.0));
        out[i] = running;
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hedges_correction_matches_its_gamma_form_and_approximation() {
        // df = 6: Γ(3) / (√3 Γ(5/2)) = 2 / (√3 · 3√π/4) = 8 / (3 √(3π)).
        let exact = 8.0 / (3.0 * (3.0 * std::f64::consts::PI).sqrt());
        assert!((hedges_correction(6.0) - exact).abs() < 1e-12);
        for df in [6.0, 10.0, 30.0, 100.0] {
            let approx = 1.0 - 3.0 / (4.0 * df - 1.0);
            assert!(
                (hedges_correction(df) - approx).abs() < 0.05 / (df * df),
                "{df}"
            );
        }
    }
}
