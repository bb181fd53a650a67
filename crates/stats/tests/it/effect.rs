//! The effect of a group difference: largest difference of means, its t-based 95 % CI,
//! Hedges' g (closed forms), and Holm's correction (a hand-computed case).

use armdyn_stats::{dist, effect, effect::hedges_correction, holm, ttest2};

#[test]
fn effect_of_a_hand_computed_case() {
    // Node 1: a = {2, 4} (mean 3), b = {0, 2} (mean 1): difference 2; node 0 differs by 0.5.
    let a = vec![vec![1.0, 2.0], vec![2.0, 4.0]];
    let b = vec![vec![1.0, 0.0], vec![1.0, 2.0]];
    let e = effect(&a, &b).unwrap();
    assert_eq!(e.difference, 2.0);
    assert_eq!(e.max_abs_difference, 2.0);
    assert_eq!(e.at_pct, 100.0);
    // Pooled SD √((2 + 2) / 2) = √2; df = 2; J(2) = Γ(1) / (1 · Γ(1/2)) = 1/√π.
    let sp = 2.0_f64.sqrt();
    let g = 2.0 / sp / std::f64::consts::PI.sqrt();
    assert!((e.hedges_g - g).abs() < 1e-12, "{} vs {g}", e.hedges_g);
    assert!((hedges_correction(2.0) - 1.0 / std::f64::consts::PI.sqrt()).abs() < 1e-12);
    // t(0.975, 2) = 4.302652729749464 (scipy.stats.t.ppf); half-width t · s_p · √(1/2 + 1/2).
    let half = 4.302652729749464 * sp;
    assert!((e.ci95[0] - (2.0 - half)).abs() < 1e-9, "{:?}", e.ci95);
    assert!((e.ci95[1] - (2.0 + half)).abs() < 1e-9, "{:?}", e.ci95);
    // Sign follows a − b.
    let e = effect(&b, &a).unwrap();
    assert_eq!(e.difference, -2.0);
    assert!(e.hedges_g < 0.0 && (e.ci95[1] - (half - 2.0)).abs() < 1e-9);
    assert!(effect(&a[..1], &b).is_err());
}

/// The CI is the t test's: it excludes 0 exactly when |t| at that node exceeds t(0.975, df).
#[test]
fn the_ci_agrees_with_the_t_test_at_its_node() {
    for shift in [0.2, 0.5, 0.8, 1.2, 2.0] {
        let a: Vec<Vec<f64>> = (0..5)
            .map(|k| {
                (0..21)
                    .map(|i| (i as f64 * 0.3 + k as f64).sin() + shift)
                    .collect()
            })
            .collect();
        let b: Vec<Vec<f64>> = (0..6)
            .map(|k| {
                (0..21)
                    .map(|i| (i as f64 * 0.3 + 2.0 * k as f64).cos() * 0.8)
                    .collect()
            })
            .collect();
        let e = effect(&a, &b).unwrap();
        let tt = ttest2(&a, &b).unwrap();
        let node = (e.at_pct / 5.0).round() as usize;
        let t = tt.t()[node];
        let crit = dist::t_ppf(0.975, 9.0);
        let excludes = e.ci95[0] > 0.0 || e.ci95[1] < 0.0;
        assert_eq!(
            excludes,
            t.abs() > crit,
            "shift {shift}: t {t}, CI {:?}",
            e.ci95
        );
        // Hedges' g = t · √(1/n_a + 1/n_b) · J(df).
        let g = t * (1.0 / 5.0 + 1.0 / 6.0_f64).sqrt() * hedges_correction(9.0);
        assert!((e.hedges_g - g).abs() < 1e-9, "{} vs {g}", e.hedges_g);
        // The largest difference of means is at that node.
        let mean = |g: &[Vec<f64>], i: usize| g.iter().map(|c| c[i]).sum::<f64>() / g.len() as f64;
        for i in 0..21 {
            assert!((mean(&a, i) - mean(&b, i)).abs() <= e.max_abs_difference + 1e-12);
        }
    }
}

#[test]
fn holm_by_hand() {
    // m = 4: sorted 0.005, 0.01, 0.03, 0.04 → 4·0.005 = 0.02, 3·0.01 = 0.03,
    // max(0.03, 2·0.03) = 0.06, max(0.06, 1·0.04) = 0.06.
    let adj = holm(&[0.03, 0.005, 0.04, 0.01]);
    let want = [0.06, 0.02, 0.06, 0.03];
    for (x, y) in adj.iter().zip(want) {
        assert!((x - y).abs() < 1e-15, "{adj:?}");
    }
    // Capped at 1; NaN (a test not computed) kept and not counted.
    let adj = holm(&[0.6, f64::NAN, 0.2]);
    assert!((adj[0] - 0.6).abs() < 1e-15 && adj[1].is_nan() && (adj[2] - 0.4).abs() < 1e-15);
    assert_eq!(holm(&[0.7, 0.8]), vec![1.0, 1.0]);
    assert!(holm(&[]).is_empty());
}
