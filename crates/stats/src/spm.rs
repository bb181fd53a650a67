//! Two-sample SPM{t}: t curve, residual smoothness, RFT inference and suprathreshold clusters.

use serde::Serialize;

use crate::error::{Group, StatsError};
use crate::rft;

const EPS: f64 = f64::EPSILON;

/// A fitted two-sample (equal variance) t test over 1-D curves, ready for inference.
///
/// Built by [`ttest2`]. Holds the t curve, the degrees of freedom, the residual smoothness
/// and the pooled data (for permutation inference).
#[derive(Debug, Clone)]
pub struct TTest2 {
    pub(crate) t: Vec<f64>,
    pub(crate) df: f64,
    pub(crate) fwhm: f64,
    pub(crate) resels: [f64; 2],
    pub(crate) n_a: usize,
    pub(crate) n_b: usize,
    pub(crate) nodes: usize,
    /// Pooled curves, row-major (n_a + n_b) × nodes; group A first.
    pub(crate) data: Vec<f64>,
    /// Residuals from the group means, same layout as `data`.
    pub(crate) residuals: Vec<f64>,
}

/// One suprathreshold cluster of an SPM{t}.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Cluster {
    /// Start, in node units (0 … nodes − 1), linearly interpolated to where |t| crosses the
    /// threshold (or the first node if the cluster touches the start of the field).
    pub start: f64,
    /// End, in node units, interpolated like `start`.
    pub end: f64,
    /// `end − start` in node units (spm1d's convention: 1 if that is zero).
    pub extent: f64,
    /// Extent in resels (`extent / fwhm`).
    pub extent_resels: f64,
    /// The largest |t| inside the cluster, with its sign.
    pub peak_t: f64,
    /// Integral of `|t| − threshold` over the cluster (trapezoids, interpolated ends).
    pub integral: f64,
    /// Cluster p-value (RFT cluster-size distribution, or permutation distribution).
    pub p: f64,
    /// +1 for a cluster above `+t*`, −1 below `−t*`.
    pub sign: i8,
}

/// Result of RFT inference on a two-sample SPM{t} (what a report plots).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SpmT {
    /// t statistic per node (mean of group A minus mean of group B).
    pub t: Vec<f64>,
    /// Degrees of freedom, n_a + n_b − 2.
    pub df: f64,
    /// Estimated field smoothness (full width at half maximum, in nodes).
    pub fwhm: f64,
    /// Resel counts `[R0, R1]` = `[1, (nodes − 1)/fwhm]`.
    pub resels: [f64; 2],
    /// Type I error rate of the whole test.
    pub alpha: f64,
    /// Whether both tails were tested (α/2 per tail).
    pub two_tailed: bool,
    /// Critical threshold t*: the null hypothesis is rejected where t > t* (or |t| > t*).
    pub t_critical: f64,
    /// Suprathreshold clusters, left to right.
    pub clusters: Vec<Cluster>,
}

/// A suprathreshold cluster before inference.
#[derive(Debug, Clone)]
pub(crate) struct RawCluster {
    pub start: f64,
    pub end: f64,
    pub extent: f64,
    pub height: f64,
    pub peak: f64,
    pub integral: f64,
    pub sign: i8,
}

/// Refuses a group of fewer than two curves, a curve of another length than `expected`, or a
/// non-finite value, naming the group, curve and node.
pub(crate) fn check_group(
    curves: &[Vec<f64>],
    group: Group,
    expected: usize,
) -> Result<(), StatsError> {
    if curves.len() < 2 {
        return Err(StatsError::TooFewCurves {
            group,
            n: curves.len(),
        });
    }
    for (i, c) in curves.iter().enumerate() {
        if c.len() != expected {
            return Err(StatsError::UnequalLength {
                group,
                curve: i,
                len: c.len(),
                expected,
            });
        }
        if let Some((node, &value)) = c.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(StatsError::NonFinite {
                group,
                curve: i,
                node,
                value,
            });
        }
    }
    Ok(())
}

/// Per-node work buffers of [`t_curve`].
pub(crate) struct Scratch {
    pub mean_a: Vec<f64>,
    pub mean_b: Vec<f64>,
    pub ss: Vec<f64>,
}

impl Scratch {
    pub(crate) fn new(q: usize) -> Self {
        Scratch {
            mean_a: vec![0.0; q],
            mean_b: vec![0.0; q],
            ss: vec![0.0; q],
        }
    }
}

/// Two-sample t statistic per node for the labelling `a_rows` / `b_rows` of `data`
/// (row-major, `q` columns), written into `out`. Returns the first node with zero pooled
/// variance, if any (its t is ±∞, or 0 if the two means are also equal).
pub(crate) fn t_curve(
    data: &[f64],
    q: usize,
    a_rows: &[usize],
    b_rows: &[usize],
    scratch: &mut Scratch,
    out: &mut [f64],
) -> Option<usize> {
    let (na, nb) = (a_rows.len() as f64, b_rows.len() as f64);
    let Scratch { mean_a, mean_b, ss } = scratch;
    mean_a.fill(0.0);
    mean_b.fill(0.0);
    ss.fill(0.0);
    for &r in a_rows {
        for (m, &y) in mean_a.iter_mut().zip(&data[r * q..(r + 1) * q]) {
            *m += y;
        }
    }
    for &r in b_rows {
        for (m, &y) in mean_b.iter_mut().zip(&data[r * q..(r + 1) * q]) {
            *m += y;
        }
    }
    mean_a.iter_mut().for_each(|m| *m /= na);
    mean_b.iter_mut().for_each(|m| *m /= nb);
    for (rows, mean) in [(a_rows, &*mean_a), (b_rows, &*mean_b)] {
        for &r in rows {
            for ((s, &y), &m) in ss.iter_mut().zip(&data[r * q..(r + 1) * q]).zip(mean) {
                *s += (y - m) * (y - m);
            }
        }
    }
    let df = na + nb - 2.0;
    let c = 1.0 / na + 1.0 / nb;
    let mut zero = None;
    for i in 0..q {
        let diff = mean_a[i] - mean_b[i];
        if ss[i] == 0.0 {
            zero.get_or_insert(i);
            out[i] = if diff == 0.0 {
                0.0
            } else {
                diff.signum() * f64::INFINITY
            };
        } else {
            out[i] = diff / (ss[i] / df * c).sqrt();
        }
    }
    zero
}

/// Field smoothness (FWHM, in nodes) from residuals, row-major `n × q`.
///
/// Kiebel et al. (1999, NeuroImage 10:756) as specialised to 1-D by Pataky (2016): at each
/// node the residual gradients (central differences inside, one-sided at the two ends) are
/// normalised by the residual sum of squares, `v = Σ_j (∂r_j)² / Σ_j r_j²`; the resels per
/// node are `√(v / 4 ln 2)` and the FWHM is the reciprocal of their mean over nodes.
pub fn estimate_fwhm(residuals: &[f64], n: usize, q: usize) -> f64 {
    if q < 2 || n == 0 || residuals.len() != n * q {
        return f64::NAN;
    }
    let four_ln2 = 4.0 * std::f64::consts::LN_2;
    let mut sum = 0.0;
    let mut count = 0usize;
    for i in 0..q {
        let mut ssq = 0.0;
        let mut g2 = 0.0;
        for j in 0..n {
            let r = &residuals[j * q..(j + 1) * q];
            ssq += r[i] * r[i];
            let g = if i == 0 {
                r[1] - r[0]
            } else if i == q - 1 {
                r[q - 1] - r[q - 2]
            } else {
                0.5 * (r[i + 1] - r[i - 1])
            };
            g2 += g * g;
        }
        let v = g2 / (ssq + EPS);
        if v.is_finite() {
            sum += (v / four_ln2).sqrt();
            count += 1;
        }
    }
    if count == 0 {
        return f64::NAN;
    }
    1.0 / (sum / count as f64)
}

/// Two-sample t test (equal variances) between groups of curves `a` and `b`, node by node
/// (as `spm1d.stats.ttest2(a, b, equal_var=True)`): t = (ȳ_a − ȳ_b) / (s √(1/n_a + 1/n_b)).
///
/// Every curve must have the same number of nodes (≥ 2), each group at least 2 curves, every
/// value finite and the pooled variance positive at every node.
///
/// ```
/// let a: Vec<Vec<f64>> = (0..5).map(|i| (0..30).map(|k| ((k + i) as f64 * 0.3).sin()).collect()).collect();
/// let b: Vec<Vec<f64>> = a.iter().map(|c| c.iter().map(|v| v + 0.5).collect()).collect();
/// let tt = armdyn_stats::ttest2(&a, &b).unwrap();
/// assert_eq!(tt.df(), 8.0);
/// assert!(tt.t().iter().all(|&t| t < 0.0));
/// ```
pub fn ttest2(a: &[Vec<f64>], b: &[Vec<f64>]) -> Result<TTest2, StatsError> {
    let q = a.first().map_or(0, Vec::len);
    check_group(a, Group::A, q)?;
    check_group(b, Group::B, q)?;
    if q < 2 {
        return Err(StatsError::TooFewNodes { nodes: q });
    }
    let (n_a, n_b) = (a.len(), b.len());
    let n = n_a + n_b;
    let mut data = Vec::with_capacity(n * q);
    for c in a.iter().chain(b) {
        data.extend_from_slice(c);
    }
    let a_rows: Vec<usize> = (0..n_a).collect();
    let b_rows: Vec<usize> = (n_a..n).collect();
    let mut scratch = Scratch::new(q);
    let mut t = vec![0.0; q];
    if let Some(node) = t_curve(&data, q, &a_rows, &b_rows, &mut scratch, &mut t) {
        return Err(StatsError::ZeroVariance { node });
    }
    let mut residuals = data.clone();
    for (j, row) in residuals.chunks_exact_mut(q).enumerate() {
        let m = if j < n_a {
            &scratch.mean_a
        } else {
            &scratch.mean_b
        };
        row.iter_mut().zip(m).for_each(|(r, m)| *r -= m);
    }
    let fwhm = estimate_fwhm(&residuals, n, q);
    let resels = [1.0, (q as f64 - 1.0) / fwhm];
    Ok(TTest2 {
        t,
        df: (n - 2) as f64,
        fwhm,
        resels,
        n_a,
        n_b,
        nodes: q,
        data,
        residuals,
    })
}

impl TTest2 {
    /// t statistic per node (group A minus group B).
    pub fn t(&self) -> &[f64] {
        &self.t
    }
    /// Degrees of freedom, n_a + n_b − 2.
    pub fn df(&self) -> f64 {
        self.df
    }
    /// Estimated smoothness (FWHM, in nodes) of the residuals.
    pub fn fwhm(&self) -> f64 {
        self.fwhm
    }
    /// Resel counts `[1, (nodes − 1)/fwhm]`.
    pub fn resels(&self) -> [f64; 2] {
        self.resels
    }
    /// Number of curves in groups A and B.
    pub fn group_sizes(&self) -> (usize, usize) {
        (self.n_a, self.n_b)
    }
    /// Number of nodes per curve.
    pub fn nodes(&self) -> usize {
        self.nodes
    }
    /// Residual curves (each curve minus its group mean), group A first.
    pub fn residuals(&self) -> Vec<Vec<f64>> {
        self.residuals
            .chunks_exact(self.nodes)
            .map(<[f64]>::to_vec)
            .collect()
    }

    /// Parametric inference by random field theory (as spm1d's `SPM_T.inference` with
    /// `interp=True, circular=False` and its Bonferroni comparison).
    ///
    /// `alpha` in (0, 0.5]; two-tailed tests use α/2 per tail and double cluster p-values
    /// (capped at 1).
    pub fn inference_rft(&self, alpha: f64, two_tailed: bool) -> Result<SpmT, StatsError> {
        if !(alpha > 0.0 && alpha <= 0.5) {
            return Err(StatsError::InvalidAlpha(alpha));
        }
        let a = if two_tailed { 0.5 * alpha } else { alpha };
        let u = rft::critical_threshold(a, self.df, self.resels, Some(self.nodes))?;
        let clusters = find_clusters(&self.t, u, two_tailed)
            .into_iter()
            .map(|c| {
                let k = c.extent / self.fwhm;
                let mut p = rft::p_cluster(k, c.height, self.df, self.resels);
                if two_tailed {
                    p = (2.0 * p).min(1.0);
                }
                c.into_cluster(self.fwhm, p)
            })
            .collect();
        Ok(SpmT {
            t: self.t.clone(),
            df: self.df,
            fwhm: self.fwhm,
            resels: self.resels,
            alpha,
            two_tailed,
            t_critical: u,
            clusters,
        })
    }
}

impl RawCluster {
    pub(crate) fn into_cluster(self, fwhm: f64, p: f64) -> Cluster {
        Cluster {
            start: self.start,
            end: self.end,
            extent: self.extent,
            extent_resels: self.extent / fwhm,
            peak_t: self.peak,
            integral: self.integral,
            p,
            sign: self.sign,
        }
    }
}

/// Suprathreshold clusters of `z` at threshold `u` (nodes with `z ≥ u`; also `−z ≥ u` when
/// `two_tailed`), with ends interpolated linearly to the crossing, sorted left to right.
pub(crate) fn find_clusters(z: &[f64], u: f64, two_tailed: bool) -> Vec<RawCluster> {
    let mut out = Vec::new();
    let signs: &[i8] = if two_tailed { &[1, -1] } else { &[1] };
    let q = z.len();
    for &sign in signs {
        let s = f64::from(sign);
        let mut i = 0;
        while i < q {
            if s * z[i] < u || z[i].is_nan() {
                i += 1;
                continue;
            }
            let first = i;
            while i < q && s * z[i] >= u {
                i += 1;
            }
            let last = i - 1;
            // Points (x, s·z) of the cluster, with interpolated threshold crossings.
            let mut pts: Vec<(f64, f64)> = Vec::with_capacity(last - first + 3);
            if first > 0 {
                let (z0, z1) = (s * z[first - 1], s * z[first]);
                pts.push((first as f64 - (z1 - u) / (z1 - z0), u));
            }
            pts.extend((first..=last).map(|k| (k as f64, s * z[k])));
            if last < q - 1 {
                let (z0, z1) = (s * z[last], s * z[last + 1]);
                pts.push((last as f64 + (z0 - u) / (z0 - z1), u));
            }
            let start = pts[0].0;
            let end = pts[pts.len() - 1].0;
            let mut extent = end - start;
            if extent == 0.0 {
                extent = 1.0;
            }
            let height = pts.iter().map(|p| p.1).fold(f64::INFINITY, f64::min);
            let peak = pts.iter().map(|p| p.1).fold(f64::NEG_INFINITY, f64::max);
            let integral = if pts.len() == 1 {
                pts[0].1 - u
            } else {
                pts.windows(2)
                    .map(|w| 0.5 * (w[1].0 - w[0].0) * (w[0].1 + w[1].1 - 2.0 * u))
                    .sum()
            };
            out.push(RawCluster {
                start,
                end,
                extent,
                height,
                peak: s * peak,
                integral,
                sign,
            });
        }
    }
    out.sort_by(|a, b| a.start.total_cmp(&b.start));
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn clusters_interpolate_and_touch_edges() {
        let z = [0.0, 1.0, 3.0, 3.0, 1.0, -4.0, -4.0];
        let c = find_clusters(&z, 2.0, true);
        assert_eq!(c.len(), 2);
        assert!((c[0].start - 1.5).abs() < 1e-15 && (c[0].end - 3.5).abs() < 1e-15);
        assert_eq!(c[0].sign, 1);
        assert!((c[0].extent - 2.0).abs() < 1e-15);
        // 0.5·0.5·1 + 1·1 + 0.5·0.5·1 triangles/rectangle above 2.
        assert!((c[0].integral - 1.5).abs() < 1e-15);
        assert_eq!(c[1].sign, -1);
        assert!((c[1].start - 4.6).abs() < 1e-12 && c[1].end == 6.0);
        assert_eq!(c[1].peak, -4.0);
        assert!(find_clusters(&z, 2.0, false).len() == 1);
    }

    #[test]
    fn fwhm_of_constant_residual_shape_is_infinite() {
        // Residuals constant along the curve: zero gradient, infinitely smooth.
        let r = [1.0, 1.0, 1.0, -1.0, -1.0, -1.0];
        assert_eq!(estimate_fwhm(&r, 2, 3), f64::INFINITY);
        assert!(estimate_fwhm(&r, 2, 4).is_nan());
    }
}
