//! Closed-form and statistical checks of the permutation test (and a null check of RFT).

use armdyn_stats::{ClusterMetric, ttest2};

/// Small deterministic Gaussian generator for the tests (SplitMix64 + Box–Muller).
struct Rng(u64);
impl Rng {
    fn uniform(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    }
    fn normal(&mut self) -> f64 {
        let u1 = self.uniform().max(1e-300);
        let u2 = self.uniform();
        (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
    }
    /// A smooth Gaussian field: white noise convolved with a Gaussian kernel of `fwhm` nodes.
    fn field(&mut self, q: usize, fwhm: f64) -> Vec<f64> {
        let sigma = fwhm / (8.0 * std::f64::consts::LN_2).sqrt();
        let pad = (4.0 * sigma).ceil() as usize;
        let noise: Vec<f64> = (0..q + 2 * pad).map(|_| self.normal()).collect();
        let kernel: Vec<f64> = (0..=2 * pad)
            .map(|i| (-0.5 * ((i as f64 - pad as f64) / sigma).powi(2)).exp())
            .collect();
        let norm = kernel.iter().map(|k| k * k).sum::<f64>().sqrt();
        (0..q)
            .map(|i| (0..=2 * pad).map(|j| kernel[j] * noise[i + j]).sum::<f64>() / norm)
            .collect()
    }
    fn group(&mut self, n: usize, q: usize, fwhm: f64) -> Vec<Vec<f64>> {
        (0..n).map(|_| self.field(q, fwhm)).collect()
    }
}

#[test]
fn four_vs_four_has_seventy_relabelings_and_min_p() {
    let mut rng = Rng(1);
    let a = rng.group(4, 101, 15.0);
    // A huge effect: the observed labelling is the most extreme one.
    let b: Vec<Vec<f64>> = rng
        .group(4, 101, 15.0)
        .iter()
        .map(|c| c.iter().map(|v| v + 50.0).collect())
        .collect();
    let tt = ttest2(&a, &b).unwrap();
    let one = tt.inference_permutation(0.05, false, 10_000, 0).unwrap();
    assert!(one.exact && one.seed.is_none());
    assert_eq!((one.n_relabelings, one.n_permutations), (70, 70));
    assert_eq!(one.min_p, 1.0 / 70.0);
    // t = A − B is very negative: one-tailed (A > B) nothing, p_max = 1.
    assert!(one.clusters.is_empty());
    assert_eq!(one.p_max, 1.0);
    let two = tt.inference_permutation(0.05, true, 10_000, 0).unwrap();
    assert_eq!((two.n_relabelings, two.n_permutations), (70, 35));
    assert_eq!(two.min_p, 1.0 / 35.0);
    assert_eq!(two.p_max, two.min_p);
    assert_eq!(two.clusters.len(), 1);
    let c = &two.clusters[0];
    assert_eq!((c.start, c.end, c.sign), (0.0, 100.0, -1));
    assert_eq!(c.p, 1.0 / 35.0);
    let swapped = ttest2(&b, &a)
        .unwrap()
        .inference_permutation(0.05, false, 10_000, 0)
        .unwrap();
    assert_eq!(swapped.p_max, 1.0 / 70.0);
}

#[test]
fn exchangeable_order_within_groups_does_not_matter() {
    let mut rng = Rng(2);
    let a = rng.group(5, 51, 8.0);
    let b = rng.group(4, 51, 8.0);
    let r0 = ttest2(&a, &b)
        .unwrap()
        .inference_permutation(0.05, true, 1000, 0)
        .unwrap();
    let mut a2 = a.clone();
    a2.reverse();
    let mut b2 = b.clone();
    b2.rotate_left(1);
    let r1 = ttest2(&a2, &b2)
        .unwrap()
        .inference_permutation(0.05, true, 1000, 0)
        .unwrap();
    assert!(r0.exact && r0.n_permutations == 126);
    assert!((r0.t_critical - r1.t_critical).abs() < 1e-12);
    assert_eq!(r0.p_max, r1.p_max);
    // Swapping the groups (unequal sizes: all 126 relabellings) gives the same two-tailed test.
    let r2 = ttest2(&b, &a)
        .unwrap()
        .inference_permutation(0.05, true, 1000, 0)
        .unwrap();
    assert!((r0.t_critical - r2.t_critical).abs() < 1e-12);
    assert_eq!(r0.p_max, r2.p_max);
}

#[test]
fn random_subset_is_seeded_and_close_to_exact() {
    let mut rng = Rng(3);
    let a = rng.group(7, 61, 10.0);
    let b: Vec<Vec<f64>> = rng
        .group(7, 61, 10.0)
        .iter()
        .map(|c| {
            c.iter()
                .enumerate()
                .map(|(i, v)| v + if (25..35).contains(&i) { 2.0 } else { 0.0 })
                .collect()
        })
        .collect();
    let tt = ttest2(&a, &b).unwrap();
    let exact = tt.inference_permutation(0.05, true, 100_000, 0).unwrap();
    assert!(exact.exact && exact.n_permutations == 1716);
    let r1 = tt.inference_permutation(0.05, true, 800, 11).unwrap();
    let r2 = tt.inference_permutation(0.05, true, 800, 11).unwrap();
    let r3 = tt.inference_permutation(0.05, true, 800, 12).unwrap();
    assert!(!r1.exact && r1.seed == Some(11) && r1.n_permutations == 800);
    assert_eq!(r1, r2, "same seed, same result");
    assert_ne!(
        r1.t_critical, r3.t_critical,
        "different seeds draw different subsets"
    );
    assert_eq!(r1.min_p, 1.0 / 800.0);
    for r in [&r1, &r3] {
        assert!(
            (r.t_critical - exact.t_critical).abs() < 0.1 * exact.t_critical,
            "{} vs {}",
            r.t_critical,
            exact.t_critical
        );
        assert!(r.p_max >= r.min_p);
    }
    // Both metrics find the same clusters; p-values are valid probabilities.
    let integral = tt
        .inference_permutation_metric(0.05, true, 100_000, 0, ClusterMetric::Integral)
        .unwrap();
    assert_eq!(integral.clusters.len(), exact.clusters.len());
    for c in exact.clusters.iter().chain(&integral.clusters) {
        assert!(c.p >= exact.min_p && c.p <= 1.0);
    }
}

#[test]
fn permutation_p_is_uniform_under_the_null() {
    // Exact one-tailed test, 5 vs 5 (252 relabellings): P(p_max ≤ k/252) = k/252 exactly.
    let mut rng = Rng(4);
    let n = 400;
    let mut ps = Vec::with_capacity(n);
    for _ in 0..n {
        let a = rng.group(5, 31, 6.0);
        let b = rng.group(5, 31, 6.0);
        let r = ttest2(&a, &b)
            .unwrap()
            .inference_permutation(0.05, false, 1000, 0)
            .unwrap();
        assert!(r.exact && r.n_permutations == 252);
        ps.push(r.p_max);
    }
    ps.sort_by(f64::total_cmp);
    // Kolmogorov–Smirnov distance to U(0, 1); the 0.1 % critical value for n = 400 is ≈ 0.098.
    let d = ps
        .iter()
        .enumerate()
        .map(|(i, &p)| {
            ((i + 1) as f64 / n as f64 - p)
                .abs()
                .max((p - i as f64 / n as f64).abs())
        })
        .fold(0.0, f64::max);
    let rejected = ps.iter().filter(|&&p| p <= 0.05).count() as f64 / n as f64;
    eprintln!("null permutation p: KS distance {d:.3}, P(p ≤ 0.05) = {rejected:.3}");
    assert!(d < 0.098, "KS distance {d}");
    // 12/252 = 0.048; binomial SD over 400 datasets ≈ 0.011.
    assert!(
        (rejected - 12.0 / 252.0).abs() < 0.045,
        "rejection rate {rejected}"
    );
}

#[test]
fn rft_false_positive_rate_under_the_null() {
    // Smooth Gaussian null fields (FWHM 20 of 101 nodes), 8 vs 8: RFT controls the FWER.
    let mut rng = Rng(5);
    let n = 400;
    let mut hits = 0;
    let mut fwhm = 0.0;
    for _ in 0..n {
        let a = rng.group(8, 101, 20.0);
        let b = rng.group(8, 101, 20.0);
        let tt = ttest2(&a, &b).unwrap();
        fwhm += tt.fwhm() / n as f64;
        if !tt.inference_rft(0.05, true).unwrap().clusters.is_empty() {
            hits += 1;
        }
    }
    let rate = hits as f64 / n as f64;
    eprintln!("RFT null: mean FWHM estimate {fwhm:.2} (true 20), FWER {rate:.3}");
    assert!((fwhm - 20.0).abs() < 2.0, "FWHM estimate {fwhm}");
    // Nominal 0.05; binomial SD ≈ 0.011.
    assert!(rate > 0.01 && rate < 0.095, "false positive rate {rate}");
}

/// The permutation bomb: 15 vs 15 subjects have C(30, 15) = 155 117 520 relabellings (77.6 M
/// pairs). They are never stored: asking for more than fit in the null distribution's memory
/// is refused before anything is allocated, and a large random subset runs in bounded memory.
#[test]
fn relabelings_are_never_stored_and_the_bomb_is_refused() {
    let curve = |k: usize, shift: f64| -> Vec<f64> {
        (0..21)
            .map(|i| shift + ((i * 7 + k * 13) % 11) as f64 * 0.1 + (i as f64 * 0.3).sin())
            .collect()
    };
    let a: Vec<Vec<f64>> = (0..15).map(|k| curve(k, 0.0)).collect();
    let b: Vec<Vec<f64>> = (0..15).map(|k| curve(k + 15, 0.4)).collect();
    let tt = ttest2(&a, &b).unwrap();
    let e = tt
        .inference_permutation(0.05, false, 200_000_000, 0)
        .unwrap_err();
    let text = e.to_string();
    assert!(
        text.contains("155117520 relabelings would need 1.2 GB")
            && text.contains("max_permutations"),
        "{text}"
    );
    let r = tt.inference_permutation(0.05, true, 20_000, 3).unwrap();
    assert!(!r.exact && r.n_permutations == 20_000);
    assert_eq!(r.n_relabelings, 155_117_520);
}

/// The progress of a long permutation test (15 vs 15 curves, random relabellings): the
/// reported evaluations add up to `permutation_work`, arrive in steps, and the result is the
/// one without progress; an exact test (4 vs 4, halved) reports its 2 × 35.
#[test]
fn permutation_progress_adds_up_to_the_work() {
    use std::sync::Mutex;
    let mut rng = Rng(7);
    let a = rng.group(15, 101, 15.0);
    let b = rng.group(15, 101, 15.0);
    let tt = ttest2(&a, &b).unwrap();
    let calls = Mutex::new(Vec::new());
    let n = 50_000;
    let with = tt
        .inference_permutation_progress(0.05, true, n, 3, ClusterMetric::Integral, &|k| {
            calls.lock().unwrap().push(k)
        })
        .unwrap();
    let calls = calls.into_inner().unwrap();
    assert_eq!(tt.permutation_work(true, n), 2 * n as u64);
    assert_eq!(calls.iter().sum::<u64>(), 2 * n as u64);
    assert!(calls.len() >= 6, "{} calls", calls.len());
    assert!(
        calls[..calls.len() - 1]
            .iter()
            .all(|&k| k == armdyn_stats::perm::PROGRESS_STEP)
    );
    assert_eq!(with, tt.inference_permutation(0.05, true, n, 3).unwrap());
    let small = ttest2(&rng.group(4, 101, 15.0), &rng.group(4, 101, 15.0)).unwrap();
    let total = std::sync::atomic::AtomicU64::new(0);
    let r = small
        .inference_permutation_progress(0.05, true, 10_000, 0, ClusterMetric::Integral, &|k| {
            total.fetch_add(k, std::sync::atomic::Ordering::Relaxed);
        })
        .unwrap();
    assert_eq!(r.n_permutations, 35);
    assert_eq!(total.into_inner(), 70);
    assert_eq!(small.permutation_work(true, 10_000), 70);
    assert_eq!(small.permutation_work(false, 10_000), 140);
}

/// How long 10^6 random relabellings of 15 vs 15 curves of 101 nodes take (the study's
/// largest max_permutations is 10^7 per variable): run by hand,
/// `cargo test -p armdyn-stats --release --test permutation -- --ignored --nocapture`.
#[test]
#[ignore]
fn time_a_million_relabellings_of_15_vs_15() {
    let mut rng = Rng(9);
    let tt = ttest2(&rng.group(15, 101, 15.0), &rng.group(15, 101, 15.0)).unwrap();
    let t = std::time::Instant::now();
    let r = tt.inference_permutation(0.05, true, 1_000_000, 1).unwrap();
    eprintln!(
        "{} relabellings: {:.2} s",
        r.n_permutations,
        t.elapsed().as_secs_f64()
    );
}
