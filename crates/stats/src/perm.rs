//! Non-parametric permutation inference for the two-sample SPM{t} (Nichols & Holmes 2002,
//! Hum Brain Mapp 15:1–25).
//!
//! Under the null hypothesis the group labels are exchangeable. Every relabelling of the
//! pooled curves into groups of the original sizes gives a t curve; its maximum (max |t| when
//! two-tailed) forms the null distribution of the field maximum, whose 100(1 − α) percentile
//! (linear interpolation, as numpy's default and spm1d) is the critical threshold. Clusters of
//! each relabelled t curve above that threshold give the null distribution of the largest
//! cluster metric (integral by default, or extent or height), from which each observed cluster gets a FWER-corrected
//! p-value `#{metric_perm ≥ metric_obs} / n_perm`.
//!
//! * **Exact** when the number of relabellings is at most `max_permutations`: all
//!   C(n_a + n_b, n_a) are enumerated. For a two-tailed test with equal group sizes a
//!   relabelling and its complement give t → −t, the same max |t| and the same clusters, so
//!   only one of each pair is evaluated (C/2; this is also what spm1d does). With 4 vs 4 curves
//!   there are 70 relabellings: the smallest attainable p is 1/70 ≈ 0.014 one-tailed and
//!   2/70 = 1/35 ≈ 0.029 two-tailed (the observed labelling and its complement tie).
//! * **Random** otherwise: the observed labelling plus `max_permutations − 1` relabellings drawn
//!   uniformly (with replacement) by a SplitMix64 generator from `seed`, so the result is
//!   deterministic for a given seed. The smallest attainable p is then 1/max_permutations.

use serde::Serialize;

use crate::error::StatsError;
use crate::spm::{Cluster, Scratch, TTest2, find_clusters, t_curve};

/// The cluster statistic whose permutation distribution gives cluster p-values.
///
/// The default is the integral, as spm1d's `cluster_metric='MaxClusterIntegral'`: the extent
/// cannot tell apart two clusters that both cover the whole domain (they tie, whatever their
/// heights), the integral can. Serialised (and read from a study file) in lower case:
/// `"extent"`, `"integral"`, `"height"`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, serde::Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum ClusterMetric {
    /// Cluster extent (node units, interpolated ends).
    Extent,
    /// Integral of |t| − t* over the cluster (trapezoids, interpolated ends; the default).
    #[default]
    Integral,
    /// The cluster's peak |t|.
    Height,
}

impl ClusterMetric {
    /// `extent`, `integral` or `height`.
    pub fn name(self) -> &'static str {
        match self {
            ClusterMetric::Extent => "extent",
            ClusterMetric::Integral => "integral",
            ClusterMetric::Height => "height",
        }
    }
}

/// Result of permutation inference on a two-sample SPM{t} (what a report plots).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PermutationSpmT {
    /// t statistic per node (group A minus group B).
    pub t: Vec<f64>,
    /// Degrees of freedom, n_a + n_b − 2 (descriptive only: the test does not use it).
    pub df: f64,
    /// Type I error rate of the whole test.
    pub alpha: f64,
    /// Whether the statistic was max |t| (two-tailed) or max t (one-tailed).
    pub two_tailed: bool,
    /// Critical threshold: 100(1 − α) percentile of the permutation distribution of the maximum.
    pub t_critical: f64,
    /// Suprathreshold clusters with permutation p-values, left to right.
    pub clusters: Vec<Cluster>,
    /// Cluster metric used for cluster p-values.
    pub metric: ClusterMetric,
    /// FWER-corrected p of the observed field maximum (max |t| or max t).
    pub p_max: f64,
    /// Number of relabellings evaluated (including the observed one).
    pub n_permutations: usize,
    /// Number of distinct relabellings, C(n_a + n_b, n_a) (saturates at `u64::MAX`).
    pub n_relabelings: u64,
    /// True if every relabelling (or every complementary pair) was evaluated.
    pub exact: bool,
    /// Seed of the random relabellings (`None` when exact).
    pub seed: Option<u64>,
    /// Smallest attainable p-value with these relabellings. If it exceeds `alpha` nothing can
    /// be significant, whatever the data.
    pub min_p: f64,
}

/// Binomial coefficient C(n, k), saturating at `u64::MAX`.
pub fn binomial(n: u64, k: u64) -> u64 {
    if k > n {
        return 0;
    }
    let k = k.min(n - k);
    let mut c: u128 = 1;
    for i in 0..k {
        c = c * u128::from(n - i) / u128::from(i + 1);
        if c > u128::from(u64::MAX) {
            return u64::MAX;
        }
    }
    c as u64
}

/// SplitMix64 (Steele, Lea & Flood 2014): small, fast, deterministic.
struct SplitMix64(u64);

impl SplitMix64 {
    fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    /// Uniform integer in 0..n (Lemire's nearly divisionless method with rejection).
    fn below(&mut self, n: usize) -> usize {
        let n = n as u64;
        loop {
            let m = u128::from(self.next_u64()) * u128::from(n);
            let lo = m as u64;
            if lo >= n.wrapping_neg() % n {
                return (m >> 64) as usize;
            }
        }
    }
}

/// Advance `c` (strictly increasing indices in `lo..n`) to the next combination in
/// lexicographic order; false when exhausted.
fn next_combination(c: &mut [usize], n: usize) -> bool {
    let k = c.len();
    let mut i = k;
    while i > 0 {
        i -= 1;
        if c[i] < n - k + i {
            c[i] += 1;
            for j in i + 1..k {
                c[j] = c[j - 1] + 1;
            }
            return true;
        }
    }
    false
}

/// How many relabelling evaluations [`TTest2::inference_permutation_progress`] does between
/// two calls of its `progress`.
pub const PROGRESS_STEP: u64 = 1 << 14;

/// The most memory the null distribution of a permutation test may take: 800 MB, that is
/// 10^8 relabellings (8 bytes each). Relabellings themselves are generated, never stored.
pub const MAX_NULL_BYTES: u64 = 800_000_000;

/// The relabellings of a test, as the sorted rows of group A, one at a time: every
/// combination (or, halved, every one containing row 0) in lexicographic order when exact;
/// otherwise the observed labelling then `max_permutations − 1` random ones from `seed`.
struct Relabelings {
    mode: Mode,
    rows: Vec<usize>,
    started: bool,
}

enum Mode {
    /// All combinations of `n_a` of `n` rows.
    All { n: usize },
    /// The combinations containing row 0 (`rest` are rows 1..n).
    Halved { n: usize, rest: Vec<usize> },
    /// Random subsets by a partial Fisher–Yates shuffle.
    Random {
        rng: SplitMix64,
        idx: Vec<usize>,
        left: usize,
    },
}

impl Relabelings {
    fn new(
        n_a: usize,
        n: usize,
        exact: bool,
        halve: bool,
        max_permutations: usize,
        seed: u64,
    ) -> Self {
        let mode = match (exact, halve) {
            (true, true) => Mode::Halved {
                n,
                rest: (1..n_a).collect(),
            },
            (true, false) => Mode::All { n },
            (false, _) => Mode::Random {
                rng: SplitMix64(seed),
                idx: (0..n).collect(),
                left: max_permutations.saturating_sub(1),
            },
        };
        Relabelings {
            mode,
            rows: (0..n_a).collect(),
            started: false,
        }
    }

    /// The next relabelling, `None` when all were given.
    fn next_rows(&mut self) -> Option<&[usize]> {
        if !self.started {
            // Every mode starts with the observed labelling, rows 0..n_a.
            self.started = true;
            return Some(&self.rows);
        }
        let n_a = self.rows.len();
        match &mut self.mode {
            Mode::All { n } => {
                if !next_combination(&mut self.rows, *n) {
                    return None;
                }
            }
            Mode::Halved { n, rest } => {
                if !next_combination_from(rest, 1, *n) {
                    return None;
                }
                self.rows.clear();
                self.rows.push(0);
                self.rows.extend_from_slice(rest);
            }
            Mode::Random { rng, idx, left } => {
                if *left == 0 {
                    return None;
                }
                *left -= 1;
                let n = idx.len();
                // Partial Fisher–Yates: the first n_a positions are a uniform random subset.
                for i in 0..n_a {
                    let j = i + rng.below(n - i);
                    idx.swap(i, j);
                }
                self.rows.clear();
                self.rows.extend_from_slice(&idx[..n_a]);
                self.rows.sort_unstable();
            }
        }
        Some(&self.rows)
    }
}

/// numpy's default ("linear") percentile of sorted data, `q` in [0, 1].
fn percentile_sorted(x: &[f64], q: f64) -> f64 {
    let h = (x.len() - 1) as f64 * q;
    let lo = h.floor() as usize;
    let hi = (lo + 1).min(x.len() - 1);
    if x[lo] == x[hi] {
        return x[lo];
    }
    x[lo] + (h - lo as f64) * (x[hi] - x[lo])
}

struct Workspace {
    scratch: Scratch,
    t: Vec<f64>,
    b_rows: Vec<usize>,
    in_a: Vec<bool>,
}

impl TTest2 {
    /// Permutation inference with the default metric ([`ClusterMetric::Integral`]) for
    /// cluster p-values; see
    /// [`TTest2::inference_permutation_metric`].
    pub fn inference_permutation(
        &self,
        alpha: f64,
        two_tailed: bool,
        max_permutations: usize,
        seed: u64,
    ) -> Result<PermutationSpmT, StatsError> {
        self.inference_permutation_metric(
            alpha,
            two_tailed,
            max_permutations,
            seed,
            ClusterMetric::default(),
        )
    }

    /// Non-parametric permutation inference (see the [module docs](crate::perm)).
    ///
    /// Exact when the relabellings to evaluate number at most `max_permutations`, otherwise
    /// `max_permutations` relabellings (the observed one first, then random ones from `seed`).
    /// `alpha` in (0, 0.5]; `max_permutations` ≥ 2.
    pub fn inference_permutation_metric(
        &self,
        alpha: f64,
        two_tailed: bool,
        max_permutations: usize,
        seed: u64,
        metric: ClusterMetric,
    ) -> Result<PermutationSpmT, StatsError> {
        self.inference_permutation_progress(
            alpha,
            two_tailed,
            max_permutations,
            seed,
            metric,
            &|_| {},
        )
    }

    /// The relabelling evaluations [`TTest2::inference_permutation_progress`] reports for
    /// these groups: every relabelling it uses ([`PermutationSpmT::n_permutations`]: all, or
    /// half of them, when they number at most `max_permutations`, else `max_permutations`)
    /// twice, once per pass.
    pub fn permutation_work(&self, two_tailed: bool, max_permutations: usize) -> u64 {
        let total = binomial((self.n_a + self.n_b) as u64, self.n_a as u64);
        let exact_count = if two_tailed && self.n_a == self.n_b {
            total / 2
        } else {
            total
        };
        2 * exact_count.min(max_permutations as u64)
    }

    /// As [`TTest2::inference_permutation_metric`], calling `progress(k)` as it goes with the
    /// `k` relabelling evaluations done since the previous call (every [`PROGRESS_STEP`],
    /// and the rest at the end): the calls add up to
    /// [`TTest2::permutation_work`]. 10^7 relabellings of 15 vs 15 curves take minutes; a
    /// front end shows how far they are.
    pub fn inference_permutation_progress(
        &self,
        alpha: f64,
        two_tailed: bool,
        max_permutations: usize,
        seed: u64,
        metric: ClusterMetric,
        progress: &(dyn Fn(u64) + Sync),
    ) -> Result<PermutationSpmT, StatsError> {
        if !(alpha > 0.0 && alpha <= 0.5) {
            return Err(StatsError::InvalidAlpha(alpha));
        }
        if max_permutations < 2 {
            return Err(StatsError::InvalidArgument(format!(
                "max_permutations must be at least 2, got {max_permutations}"
            )));
        }
        let (n_a, n_b, q) = (self.n_a, self.n_b, self.nodes);
        let n = n_a + n_b;
        let total = binomial(n as u64, n_a as u64);
        let halve = two_tailed && n_a == n_b;
        let exact_count = if halve { total / 2 } else { total };
        let exact = exact_count <= max_permutations as u64;

        // Relabellings as the rows of group A, generated one at a time (twice: the second
        // pass replays the same sequence), never stored: memory is 8 bytes per relabelling
        // for the null distribution of the maximum, whatever the group sizes.
        let n_perm = if exact {
            exact_count as usize
        } else {
            max_permutations
        };
        let needed = n_perm as f64 * 8.0;
        if needed > MAX_NULL_BYTES as f64 {
            return Err(StatsError::InvalidArgument(format!(
                "{n_perm} relabelings would need {:.1} GB for the null distribution (8 bytes each); \
                 at most {} relabelings ({} GB) are allowed: lower max_permutations",
                needed / 1e9,
                MAX_NULL_BYTES / 8,
                MAX_NULL_BYTES as f64 / 1e9
            )));
        }
        let relabelings = || Relabelings::new(n_a, n, exact, halve, max_permutations, seed);

        let mut ws = Workspace {
            scratch: Scratch::new(q),
            t: vec![0.0; q],
            b_rows: Vec::with_capacity(n_b),
            in_a: vec![false; n],
        };
        // First pass: the null distribution of the maximum.
        let mut maxima = Vec::with_capacity(n_perm);
        let mut labellings = relabelings();
        let mut unreported = 0u64;
        let tick = |unreported: &mut u64| {
            *unreported += 1;
            if *unreported == PROGRESS_STEP {
                progress(PROGRESS_STEP);
                *unreported = 0;
            }
        };
        while let Some(a) = labellings.next_rows() {
            tick(&mut unreported);
            self.relabelled_t(a, &mut ws);
            let m = if two_tailed {
                ws.t.iter().fold(f64::NEG_INFINITY, |m, v| m.max(v.abs()))
            } else {
                ws.t.iter().fold(f64::NEG_INFINITY, |m, &v| m.max(v))
            };
            maxima.push(m);
        }
        // The observed labelling (rows 0..n_a) is the first one in every mode.
        let observed_max = maxima[0];
        let n_perm = maxima.len();
        let p_max = maxima.iter().filter(|&&v| v >= observed_max).count() as f64 / n_perm as f64;
        let mut sorted = maxima;
        sorted.sort_by(f64::total_cmp);
        let u = percentile_sorted(&sorted, 1.0 - alpha);
        drop(sorted);

        // Second pass (t recomputed rather than stored): the null distribution of the
        // largest cluster metric at threshold u, counted against each observed cluster (the
        // observed labelling comes first) instead of stored.
        let metric_of = |c: &crate::spm::RawCluster| match metric {
            ClusterMetric::Extent => c.extent,
            ClusterMetric::Integral => c.integral,
            ClusterMetric::Height => c.peak.abs(),
        };
        let mut observed = Vec::new();
        let mut observed_metric = Vec::new();
        let mut count_ge = Vec::new();
        let mut labellings = relabelings();
        let mut i = 0usize;
        while let Some(a) = labellings.next_rows() {
            tick(&mut unreported);
            self.relabelled_t(a, &mut ws);
            let cl = find_clusters(&ws.t, u, two_tailed);
            let largest = cl.iter().map(metric_of).fold(0.0, f64::max);
            if i == 0 {
                observed_metric = cl.iter().map(metric_of).collect();
                count_ge = vec![0usize; cl.len()];
                observed = cl;
            }
            for (c, &m) in count_ge.iter_mut().zip(&observed_metric) {
                if largest >= m {
                    *c += 1;
                }
            }
            i += 1;
        }
        if unreported > 0 {
            progress(unreported);
        }
        let clusters = observed
            .into_iter()
            .zip(count_ge)
            .map(|(c, k)| c.into_cluster(self.fwhm, k as f64 / n_perm as f64))
            .collect();
        Ok(PermutationSpmT {
            t: self.t.clone(),
            df: self.df,
            alpha,
            two_tailed,
            t_critical: u,
            clusters,
            metric,
            p_max,
            n_permutations: n_perm,
            n_relabelings: total,
            exact,
            seed: if exact { None } else { Some(seed) },
            min_p: 1.0 / n_perm as f64,
        })
    }

    fn relabelled_t(&self, a_rows: &[usize], ws: &mut Workspace) {
        ws.in_a.fill(false);
        for &r in a_rows {
            ws.in_a[r] = true;
        }
        ws.b_rows.clear();
        ws.b_rows
            .extend((0..ws.in_a.len()).filter(|&r| !ws.in_a[r]));
        // A relabelling may have zero pooled variance at a node (tied data): t is then ±∞
        // (or 0), which is the correct ordering for a maximum statistic.
        let _ = t_curve(
            &self.data,
            self.nodes,
            a_rows,
            &ws.b_rows,
            &mut ws.scratch,
            &mut ws.t,
        );
    }
}

/// [`next_combination`] over indices `lo..n`.
fn next_combination_from(c: &mut [usize], lo: usize, n: usize) -> bool {
    if c.is_empty() {
        return false;
    }
    c.iter_mut().for_each(|v| *v -= lo);
    let more = next_combination(c, n - lo);
    c.iter_mut().for_each(|v| *v += lo);
    more
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn binomials() {
        assert_eq!(binomial(8, 4), 70);
        assert_eq!(binomial(12, 6), 924);
        assert_eq!(binomial(20, 10), 184_756);
        assert_eq!(binomial(3, 5), 0);
        assert_eq!(binomial(200, 100), u64::MAX);
    }

    #[test]
    fn combinations_enumerate_all() {
        let mut c = vec![0, 1, 2];
        let mut count = 1;
        while next_combination(&mut c, 7) {
            count += 1;
        }
        assert_eq!(count, 35);
        let mut c = vec![1, 2];
        let mut count = 1;
        while next_combination_from(&mut c, 1, 6) {
            count += 1;
        }
        assert_eq!(count, binomial(5, 2));
    }

    #[test]
    fn percentile_matches_numpy() {
        // numpy.percentile([1, 2, 3, 4, 10], 95) == 8.8
        let x = [1.0, 2.0, 3.0, 4.0, 10.0];
        assert!((percentile_sorted(&x, 0.95) - 8.8).abs() < 1e-12);
        assert_eq!(percentile_sorted(&x, 0.0), 1.0);
        assert_eq!(percentile_sorted(&x, 1.0), 10.0);
    }

    #[test]
    fn rng_below_is_in_range_and_deterministic() {
        let mut a = SplitMix64(42);
        let mut b = SplitMix64(42);
        for n in 1..200 {
            let x = a.below(n);
            assert!(x < n);
            assert_eq!(x, b.below(n));
        }
    }
}
