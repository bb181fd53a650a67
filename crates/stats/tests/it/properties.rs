//! Invariances of the two-sample t curve and its smoothness (proptest).

use armdyn_stats::ttest2;
use proptest::prelude::*;

fn groups() -> impl Strategy<Value = (Vec<Vec<f64>>, Vec<Vec<f64>>)> {
    (2usize..7, 2usize..7, 3usize..30).prop_flat_map(|(na, nb, q)| {
        let curve = prop::collection::vec(-100.0f64..100.0, q);
        (
            prop::collection::vec(curve.clone(), na),
            prop::collection::vec(curve, nb),
        )
    })
}

fn map(c: &[Vec<f64>], f: impl Fn(f64) -> f64) -> Vec<Vec<f64>> {
    c.iter()
        .map(|v| v.iter().map(|&x| f(x)).collect())
        .collect()
}

fn close(a: &[f64], b: &[f64], tol: f64) -> bool {
    a.iter()
        .zip(b)
        .all(|(x, y)| (x - y).abs() <= tol * (1.0 + x.abs().max(y.abs())))
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn t_is_invariant_under_a_common_shift((a, b) in groups(), c in -1e3f64..1e3) {
        let t0 = ttest2(&a, &b).unwrap();
        let t1 = ttest2(&map(&a, |x| x + c), &map(&b, |x| x + c)).unwrap();
        prop_assert!(close(t0.t(), t1.t(), 1e-8));
        prop_assert!((t0.fwhm() - t1.fwhm()).abs() <= 1e-8 * t0.fwhm());
    }

    #[test]
    fn t_changes_sign_when_groups_swap((a, b) in groups()) {
        let t0 = ttest2(&a, &b).unwrap();
        let t1 = ttest2(&b, &a).unwrap();
        let neg: Vec<f64> = t1.t().iter().map(|v| -v).collect();
        prop_assert!(close(t0.t(), &neg, 1e-10));
        prop_assert!((t0.fwhm() - t1.fwhm()).abs() <= 1e-10 * t0.fwhm());
        prop_assert_eq!(t0.df(), t1.df());
    }

    #[test]
    fn t_is_invariant_under_positive_scaling((a, b) in groups(), k in 1e-3f64..1e3) {
        let t0 = ttest2(&a, &b).unwrap();
        let t1 = ttest2(&map(&a, |x| k * x), &map(&b, |x| k * x)).unwrap();
        prop_assert!(close(t0.t(), t1.t(), 1e-10));
        prop_assert!((t0.fwhm() - t1.fwhm()).abs() <= 1e-9 * t0.fwhm());
        // A negative scale flips the sign of t.
        let t2 = ttest2(&map(&a, |x| -k * x), &map(&b, |x| -k * x)).unwrap();
        let neg: Vec<f64> = t2.t().iter().map(|v| -v).collect();
        prop_assert!(close(t0.t(), &neg, 1e-10));
    }

    #[test]
    fn rft_threshold_exceeds_uncorrected_and_clusters_are_suprathreshold(
        (a, b) in groups(), two_tailed in any::<bool>()
    ) {
        let tt = ttest2(&a, &b).unwrap();
        let spm = tt.inference_rft(0.05, two_tailed).unwrap();
        let tail = if two_tailed { 0.025 } else { 0.05 };
        prop_assert!(spm.t_critical >= armdyn_stats::dist::t_isf(tail, tt.df()) - 1e-9);
        for c in &spm.clusters {
            prop_assert!(c.start <= c.end && c.extent > 0.0);
            prop_assert!(f64::from(c.sign) * c.peak_t >= spm.t_critical);
            prop_assert!((0.0..=1.0).contains(&c.p));
            if !two_tailed {
                prop_assert_eq!(c.sign, 1);
            }
        }
        // Nodes above threshold are inside some cluster.
        for (i, &t) in spm.t.iter().enumerate() {
            let supra = if two_tailed { t.abs() >= spm.t_critical } else { t >= spm.t_critical };
            if supra {
                let x = i as f64;
                prop_assert!(spm.clusters.iter().any(|c| c.start <= x && x <= c.end));
            }
        }
    }
}
