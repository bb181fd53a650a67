//! Derivatives, gaps, residual analysis and resampling.

use armdyn_signal::{
    LowPass, ResidualAnalyser, SignalError, UnfilledReason, all_finite, decimate_to, derivative,
    derivative_5pt, fill_gaps_cubic, find_gaps, resample_linear, residual_analysis,
    second_derivative,
};
use proptest::prelude::*;
use std::f64::consts::PI;

fn poly(c: &[f64], t: f64) -> f64 {
    c.iter().rev().fold(0.0, |acc, &k| acc * t + k)
}

#[test]
fn derivatives_of_polynomials_are_exact() {
    let rate = 50.0;
    let n = 40;
    let t = |k: usize| k as f64 / rate;
    // Quadratic: first derivative exact everywhere (central and one-sided formulas).
    let q = [1.5, -2.0, 3.0];
    let x: Vec<f64> = (0..n).map(|k| poly(&q, t(k))).collect();
    let d = derivative(&x, rate);
    for (k, v) in d.iter().enumerate() {
        assert!((v - (q[1] + 2.0 * q[2] * t(k))).abs() < 1e-11, "k {k}");
    }
    // Cubic: second derivative exact everywhere (4-point one-sided at the ends).
    let c = [0.5, 1.0, -2.0, 4.0];
    let x: Vec<f64> = (0..n).map(|k| poly(&c, t(k))).collect();
    let a = second_derivative(&x, rate);
    for (k, v) in a.iter().enumerate() {
        assert!(
            (v - (2.0 * c[2] + 6.0 * c[3] * t(k))).abs() < 1e-8,
            "k {k}: {v}"
        );
    }
    // Quartic: 5-point first derivative exact in the interior.
    let p = [0.1, -1.0, 0.5, 2.0, -3.0];
    let x: Vec<f64> = (0..n).map(|k| poly(&p, t(k))).collect();
    let d5 = derivative_5pt(&x, rate);
    let dp = |t: f64| p[1] + 2.0 * p[2] * t + 3.0 * p[3] * t * t + 4.0 * p[4] * t.powi(3);
    for (k, v) in d5.iter().enumerate().take(n - 2).skip(2) {
        assert!((v - dp(t(k))).abs() < 1e-11, "k {k}");
    }
    // ... where the 3-point formula is not exact.
    let d3 = derivative(&x, rate);
    assert!((d3[10] - dp(t(10))).abs() > 1e-6);
}

#[test]
fn derivatives_respect_gaps() {
    let rate = 10.0;
    let mut x: Vec<f64> = (0..20).map(|k| 2.0 * k as f64 / rate).collect();
    x[5] = f64::NAN; // runs 0..5, 6..7 (1 sample), 8..20
    x[7] = f64::NAN;
    let d = derivative(&x, rate);
    let a = second_derivative(&x, rate);
    for k in [0, 1, 4, 8, 9, 19] {
        assert!((d[k] - 2.0).abs() < 1e-12, "k {k}: {}", d[k]);
        assert!(a[k].abs() < 1e-9, "k {k}: {}", a[k]);
    }
    assert!(d[5].is_nan() && d[7].is_nan());
    assert!(d[6].is_nan(), "a 1-sample run has no derivative");
    assert!(a[6].is_nan());
    // 2-sample run: first differences; second derivative NaN.
    let y = [f64::NAN, 1.0, 3.0, f64::NAN];
    assert_eq!(derivative(&y, 1.0)[1..3], [2.0, 2.0]);
    assert!(second_derivative(&y, 1.0).iter().all(|v| v.is_nan()));
    // Empty, 1-sample, bad rate.
    assert!(derivative(&[], 100.0).is_empty());
    assert!(derivative(&[1.0], 100.0)[0].is_nan());
    assert!(derivative(&[1.0, 2.0, 3.0], 0.0).iter().all(|v| v.is_nan()));
    assert!(
        derivative_5pt(&[1.0, 2.0, 3.0], -1.0)
            .iter()
            .all(|v| v.is_nan())
    );
}

#[test]
fn gaps_are_found() {
    let n = f64::NAN;
    let x = [n, 1.0, 2.0, n, n, 3.0, f64::INFINITY, 4.0, n];
    let g = find_gaps(&x);
    let got: Vec<(usize, usize)> = g.iter().map(|g| (g.start, g.len)).collect();
    assert_eq!(got, vec![(0, 1), (3, 2), (6, 1), (8, 1)]);
    assert!(find_gaps(&[]).is_empty());
    assert!(find_gaps(&[1.0, 2.0]).is_empty());
}

#[test]
fn cubic_gap_fill_reproduces_a_cubic_and_reports_the_rest() {
    let c = [3.0, -1.0, 0.25, 0.02];
    let truth: Vec<f64> = (0..60).map(|k| poly(&c, k as f64 * 0.1)).collect();
    let mut x = truth.clone();
    x[0..2].fill(f64::NAN); // start: never extrapolated
    x[10..13].fill(f64::NAN); // filled
    x[20] = f64::NAN; // filled
    x[30..45].fill(f64::NAN); // too long for max 10
    x[50] = f64::NAN; // isolated sample at 51 between two gaps
    x[52..54].fill(f64::NAN);
    x[58..].fill(f64::NAN); // end
    let r = fill_gaps_cubic(&mut x, 10);
    let filled: Vec<(usize, usize)> = r.filled.iter().map(|g| (g.start, g.len)).collect();
    assert_eq!(filled, vec![(10, 3), (20, 1)]);
    for k in (10..13).chain([20]) {
        assert!((x[k] - truth[k]).abs() < 1e-12, "k {k}");
    }
    let left: Vec<(usize, usize, UnfilledReason)> = r
        .unfilled
        .iter()
        .map(|u| (u.gap.start, u.gap.len, u.reason))
        .collect();
    assert_eq!(
        left,
        vec![
            (0, 2, UnfilledReason::AtStart),
            (30, 15, UnfilledReason::TooLong),
            (50, 1, UnfilledReason::TooFewNeighbours),
            (52, 2, UnfilledReason::TooFewNeighbours),
            (58, 2, UnfilledReason::AtEnd),
        ]
    );
    assert_eq!(r.filled_samples(), 4);
    assert_eq!(r.unfilled_samples(), 2 + 15 + 1 + 2 + 2);
    for g in &r.unfilled {
        assert!(
            x[g.gap.start..g.gap.start + g.gap.len]
                .iter()
                .all(|v| v.is_nan())
        );
    }
    assert!(!x.contains(&0.0), "never zeros");
    // Nothing to do / degenerate inputs.
    assert_eq!(fill_gaps_cubic(&mut [], 5), Default::default());
    let mut one = [f64::NAN];
    assert_eq!(
        fill_gaps_cubic(&mut one, 5).unfilled[0].reason,
        UnfilledReason::AtStart
    );
    let mut inf = [1.0, 2.0, f64::INFINITY, 4.0, 5.0];
    fill_gaps_cubic(&mut inf, 0);
    assert!(inf[2].is_nan(), "±inf becomes NaN when left");
}

fn noisy_sine(n: usize, rate: f64, seed: u64) -> Vec<f64> {
    let mut s = seed | 1;
    (0..n)
        .map(|k| {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            let u = (s >> 11) as f64 / (1u64 << 53) as f64 - 0.5; // uniform, sd 0.289
            (2.0 * PI * 1.5 * k as f64 / rate).sin() + 0.1 * u
        })
        .collect()
}

#[test]
fn residual_analysis_finds_the_noise_floor() {
    let rate = 100.0;
    let x = noisy_sine(3000, rate, 5);
    let cutoffs: Vec<f64> = (1..=40).map(|k| k as f64).collect();
    let r = residual_analysis(&x, rate, &cutoffs).unwrap();
    assert_eq!(r.residuals.len(), 40);
    assert_eq!(r.cutoffs_hz, cutoffs);
    // The residual falls with the cutoff.
    assert!(r.residuals.windows(2).all(|w| w[1] <= w[0] + 1e-12));
    // The intercept estimates the noise RMS (0.1 · 0.2887 ≈ 0.0289).
    assert!(
        (r.fit_intercept - 0.0289).abs() < 0.004,
        "{}",
        r.fit_intercept
    );
    assert_eq!(r.fit_from_hz, 21.0);
    let fc = r.suggested_cutoff_hz.unwrap();
    println!(
        "intercept {:.5} slope {:.2e} suggested {fc:.3} Hz",
        r.fit_intercept, r.fit_slope
    );
    assert!(fc > 2.0 && fc < 8.0, "{fc}");
    // A gap does not break it.
    let mut y = x.clone();
    y[100..110].fill(f64::NAN);
    assert!(
        residual_analysis(&y, rate, &cutoffs)
            .unwrap()
            .suggested_cutoff_hz
            .is_some()
    );
}

#[test]
fn one_analyser_equals_filtering_at_each_cutoff() {
    // The residuals are exactly (bit for bit) those of filtering the signal at each cutoff
    // with `LowPass::filtfilt` and summing in sample order — for the lockstep path (gap-free
    // signals below the chunked path's length), and the per-filter path (gaps, long signals),
    // with the filters and buffers reused across signals of other lengths; 39 cutoffs leave a
    // short last group of lanes.
    let rate = 100.0;
    let cutoffs: Vec<f64> = (2..=40).rev().map(|k| k as f64 * 0.5).collect();
    let mut sorted = cutoffs.clone();
    sorted.sort_by(f64::total_cmp);
    let mut analyser = ResidualAnalyser::new(rate, &cutoffs).unwrap();
    let long = noisy_sine(6000, rate, 5);
    let mut gappy = noisy_sine(400, rate, 9);
    gappy[50..60].fill(f64::NAN);
    let signals = [
        long[..3000].to_vec(),
        gappy,
        long.clone(),
        long[..4589].to_vec(),
        long[..4590].to_vec(),
        long[..7].to_vec(),
        long[..1].to_vec(),
        long[..1000].iter().map(|v| 1e3 + 250.0 * v).collect(),
    ];
    for x in &signals {
        let finite = x.iter().filter(|v| v.is_finite()).count() as f64;
        let expected: Vec<f64> = sorted
            .iter()
            .map(|&fc| {
                let y = LowPass::winter(fc, rate).unwrap().filtfilt(x);
                let ss: f64 = x
                    .iter()
                    .zip(&y)
                    .filter(|(a, _)| a.is_finite())
                    .map(|(a, b)| (a - b) * (a - b))
                    .sum();
                (ss / finite).sqrt()
            })
            .collect();
        let r = analyser.analyse(x).unwrap();
        assert_eq!(r.residuals, expected, "{} samples", x.len());
        assert_eq!(r, residual_analysis(x, rate, &cutoffs).unwrap());
    }
    assert!(matches!(
        analyser.analyse(&[f64::NAN; 10]),
        Err(SignalError::NoFiniteSamples)
    ));
    assert!(matches!(
        ResidualAnalyser::new(rate, &[1.0, 2.0, 2.0, 3.0]),
        Err(SignalError::TooFewCutoffs { needed: 4, got: 3 })
    ));
}

#[test]
fn residual_analysis_errors() {
    let x = noisy_sine(500, 100.0, 1);
    assert!(matches!(
        residual_analysis(&x, 100.0, &[1.0, 2.0, 3.0]),
        Err(SignalError::TooFewCutoffs { .. })
    ));
    assert!(residual_analysis(&x, 100.0, &[1.0, 2.0, 3.0, 50.0]).is_err());
    assert!(matches!(
        residual_analysis(&[f64::NAN; 10], 100.0, &[1.0, 2.0, 3.0, 4.0]),
        Err(SignalError::NoFiniteSamples)
    ));
    assert!(residual_analysis(&[], 100.0, &[1.0, 2.0, 3.0, 4.0]).is_err());
}

#[test]
fn resample_linear_is_exact_for_lines_and_nan_outside() {
    let x: Vec<f64> = (0..11).map(|k| 1.0 + 0.5 * k as f64).collect(); // 10 Hz
    let t = [0.0, 0.05, 0.333, 1.0, -0.01, 1.01, f64::NAN];
    let y = resample_linear(&x, 10.0, &t);
    for k in 0..4 {
        assert!((y[k] - (1.0 + 5.0 * t[k])).abs() < 1e-12);
    }
    assert!(y[4].is_nan() && y[5].is_nan() && y[6].is_nan());
    let mut g = x.clone();
    g[3] = f64::NAN;
    let y = resample_linear(&g, 10.0, &[0.25, 0.35, 0.2]);
    assert!(y[0].is_nan() && y[1].is_nan());
    assert!((y[2] - 2.0).abs() < 1e-12);
    assert!(resample_linear(&[], 10.0, &[0.0])[0].is_nan());
    assert!(resample_linear(&x, 0.0, &[0.0])[0].is_nan());
}

#[test]
fn decimate_analog_1000_to_marker_100() {
    let (fa, fm) = (1000.0, 100.0);
    let n = 10_000; // 10 s, 1000 frames
    let x: Vec<f64> = (0..n)
        .map(|k| {
            let t = k as f64 / fa;
            5.0 + (2.0 * PI * 1.0 * t).sin() + 0.2 * (2.0 * PI * 150.0 * t).sin()
        })
        .collect();
    let y = decimate_to(&x, fa, fm, 6.0).unwrap();
    assert_eq!(y.len(), 1000);
    // Frame k is at k / 100 s; the 150 Hz component (which would alias to 50 Hz) is gone and
    // the 1 Hz component passes with |H(1 Hz)| = 1/(1 + (1/6)^4) ≈ 0.99923.
    for (k, v) in y.iter().enumerate().take(900).skip(100) {
        let t = k as f64 / fm;
        let want = 5.0 + (2.0 * PI * t).sin() / (1.0 + (1.0f64 / 6.0).powi(4));
        assert!((v - want).abs() < 2e-3, "frame {k}: {v} vs {want}");
    }
    // Equals filtering at the analog rate then taking every 10th sample.
    let f = LowPass::winter(6.0, fa).unwrap().filtfilt(&x);
    assert_eq!(y[123], f[1230]);
    assert_eq!(decimate_to(&x[..9_995], fa, fm, 6.0).unwrap().len(), 1000);
    assert!(matches!(
        decimate_to(&x, 1000.0, 300.0, 6.0),
        Err(SignalError::NonIntegerRatio { .. })
    ));
    assert!(matches!(
        decimate_to(&x, 100.0, 1000.0, 6.0),
        Err(SignalError::NonIntegerRatio { .. })
    ));
    assert!(matches!(
        decimate_to(&x, 1000.0, 100.0, 50.0),
        Err(SignalError::CutoffAboveNyquist { .. })
    ));
    assert!(matches!(
        decimate_to(&x, 1000.0, 0.0, 6.0),
        Err(SignalError::InvalidRate(_))
    ));
    assert!(decimate_to(&x, 1000.0 * (1.0 + 1e-13), 100.0, 6.0).is_ok());
    assert!(decimate_to(&[], 1000.0, 100.0, 6.0).unwrap().is_empty());
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn all_finite_is_the_plain_check(
        x in proptest::collection::vec(-1e308f64..1e308, 0..40),
        bad in proptest::collection::vec((0usize..40, 0usize..3), 0..3),
    ) {
        // Any length (chunks of 8 and the remainder), NaN, +∞ or −∞ anywhere, −0 and huge
        // values that are finite.
        let mut x = x;
        for (i, kind) in bad {
            if i < x.len() {
                x[i] = [f64::NAN, f64::INFINITY, f64::NEG_INFINITY][kind];
            }
        }
        prop_assert_eq!(all_finite(&x), x.iter().all(|v| v.is_finite()));
    }

    #[test]
    fn tools_never_panic_and_keep_lengths(
        x in prop::collection::vec(prop_oneof![8 => -1e3f64..1e3, 1 => Just(f64::NAN), 1 => Just(f64::INFINITY)], 0..300),
        max_gap in 0usize..20,
        rate in prop_oneof![Just(100.0), Just(0.0), Just(-5.0), Just(f64::NAN)],
    ) {
        prop_assert_eq!(derivative(&x, rate).len(), x.len());
        prop_assert_eq!(second_derivative(&x, rate).len(), x.len());
        prop_assert_eq!(derivative_5pt(&x, rate).len(), x.len());
        let mut y = x.clone();
        let r = fill_gaps_cubic(&mut y, max_gap);
        prop_assert_eq!(r.filled_samples() + r.unfilled_samples(),
            x.iter().filter(|v| !v.is_finite()).count());
        for (a, b) in x.iter().zip(&y) {
            if a.is_finite() { prop_assert_eq!(a, b); }
        }
        prop_assert!(y.iter().all(|v| v.is_finite() || v.is_nan()));
        let _ = residual_analysis(&x, rate, &[1.0, 2.0, 5.0, 10.0]);
        let _ = decimate_to(&x, rate, 10.0, 2.0);
        prop_assert_eq!(resample_linear(&x, rate, &[0.0, 0.5]).len(), 2);
    }
}
