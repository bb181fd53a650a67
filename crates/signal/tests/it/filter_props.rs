//! Closed-form and property tests of the zero-lag filter.

use armdyn_signal::{Butterworth, LowPass, Scratch, SignalError, finite_runs, winter_correction};
use proptest::prelude::*;
use std::f64::consts::PI;

/// Amplitude of the `f_hz` component of `y[start..start + len]` (an integer number of periods).
fn amplitude(y: &[f64], rate: f64, f_hz: f64, start: usize, len: usize) -> f64 {
    let (mut s, mut c) = (0.0, 0.0);
    for (k, v) in y[start..start + len].iter().enumerate() {
        let w = 2.0 * PI * f_hz * (start + k) as f64 / rate;
        s += v * w.sin();
        c += v * w.cos();
    }
    2.0 * (s * s + c * c).sqrt() / len as f64
}

fn sine(n: usize, rate: f64, f_hz: f64) -> Vec<f64> {
    (0..n)
        .map(|k| (2.0 * PI * f_hz * k as f64 / rate).sin())
        .collect()
}

fn random_walk(n: usize, seed: u64) -> Vec<f64> {
    let mut s = seed | 1;
    let mut acc = 0.0;
    (0..n)
        .map(|_| {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            acc += (s >> 11) as f64 / (1u64 << 53) as f64 - 0.5;
            acc
        })
        .collect()
}

#[test]
fn winter_effective_cutoff_is_the_requested_cutoff() {
    for &(fc, rate) in &[
        (6.0, 100.0),
        (6.0, 1000.0),
        (10.0, 100.0),
        (3.0, 50.0),
        (20.0, 60.0),
        (40.0, 100.0),
    ] {
        let lp = LowPass::winter(fc, rate).unwrap();
        let n = (20.0 * rate) as usize;
        let y = lp.filtfilt(&sine(n, rate, fc));
        let a = amplitude(&y, rate, fc, (5.0 * rate) as usize, (10.0 * rate) as usize);
        assert!(
            (a - 1.0 / 2f64.sqrt()).abs() < 1e-3,
            "fc {fc} rate {rate}: {a}"
        );
        // Design cutoff raised (by about 1/0.802 at low fc/fs).
        assert!(lp.design_cutoff_hz() > fc);
    }
    let lp = LowPass::winter(6.0, 1000.0).unwrap();
    assert!((lp.design_cutoff_hz() / 6.0 - 1.0 / 0.802).abs() < 2e-3);
    assert!((winter_correction(2) - 0.802).abs() < 5e-4);
}

#[test]
fn plain_butterworth_is_minus_3db_per_pass_at_fc() {
    // Two passes of an uncorrected design: (1/√2)² = 1/2 at fc.
    for &(order, fc, rate) in &[(2, 6.0, 100.0), (4, 10.0, 200.0), (3, 5.0, 100.0)] {
        let lp = LowPass::butterworth(order, fc, rate).unwrap();
        let n = (20.0 * rate) as usize;
        let y = lp.filtfilt(&sine(n, rate, fc));
        let a = amplitude(&y, rate, fc, (5.0 * rate) as usize, (10.0 * rate) as usize);
        assert!((a - 0.5).abs() < 1e-3, "order {order}: {a}");
    }
}

#[test]
fn dc_gain_is_one_including_the_ends() {
    for lp in [
        LowPass::winter(6.0, 100.0).unwrap(),
        LowPass::butterworth(5, 2.0, 1000.0).unwrap(),
    ] {
        for n in [1, 2, 5, 10, 11, 500, 20_000] {
            let x = vec![3.25; n];
            let y = lp.filtfilt(&x);
            assert_eq!(y.len(), n);
            for v in &y {
                assert!((v - 3.25).abs() < 1e-10, "n {n}: {v}");
            }
        }
    }
}

#[test]
fn zero_phase_symmetric_pulse_stays_symmetric() {
    for n in [2001, 30_001] {
        let c = n / 2;
        let x: Vec<f64> = (0..n)
            .map(|k| (-((k as f64 - c as f64) / 8.0).powi(2)).exp())
            .collect();
        let lp = LowPass::winter(6.0, 100.0).unwrap();
        let y = lp.filtfilt(&x);
        let peak = (0..n).max_by(|&a, &b| y[a].total_cmp(&y[b])).unwrap();
        assert_eq!(peak, c);
        for k in 1..200 {
            assert!((y[c + k] - y[c - k]).abs() < 1e-12, "n {n} k {k}");
        }
        // A causal (one-pass) filter would delay the peak; zero lag keeps it.
        assert!(y[c] < 1.0 && y[c] > 0.5);
    }
}

#[test]
fn attenuates_high_frequencies() {
    let lp = LowPass::winter(6.0, 100.0).unwrap();
    let y = lp.filtfilt(&sine(4000, 100.0, 30.0));
    let a = amplitude(&y, 100.0, 30.0, 1000, 2000);
    // |H| = 1/(1 + (Ω/Ωc)^4) with Ω/Ωc = tan(0.3π)/(tan(0.06π)/C) ≈ 5.8.
    assert!(a < 2e-3, "{a}");
}

#[test]
fn nan_gaps_stay_nan_and_runs_are_filtered_independently() {
    let lp = LowPass::winter(6.0, 100.0).unwrap();
    let mut x = random_walk(3000, 7);
    x[0] = f64::NAN;
    x[1000..1010].fill(f64::NAN);
    x[1500] = f64::INFINITY;
    x[2995..].fill(f64::NAN);
    let y = lp.filtfilt(&x);
    for (i, (a, b)) in x.iter().zip(&y).enumerate() {
        assert_eq!(!a.is_finite(), b.is_nan(), "sample {i}");
    }
    for run in finite_runs(&x) {
        let alone = lp.filtfilt(&x[run.start..run.start + run.len]);
        assert_eq!(&y[run.start..run.start + run.len], &alone[..]);
    }
    let mut out = vec![0.0; x.len()];
    let summary = lp.filtfilt_into(&x, &mut out, &mut Scratch::new());
    assert_eq!(summary.runs, 3);
    assert_eq!(summary.nonfinite_samples, 1 + 10 + 1 + 5);
    assert_eq!(summary.reduced_padding_runs, 0);
}

#[test]
fn short_runs_use_reduced_padding_and_are_reported() {
    let lp = LowPass::winter(6.0, 100.0).unwrap();
    assert_eq!(lp.padlen(), 9);
    let mut x = random_walk(60, 3);
    x[10] = f64::NAN; // run 0..10 (10 samples, full padding)
    x[14] = f64::NAN; // run 11..14 (3 samples, reduced)
    x[16] = f64::NAN; // run 15..16 (1 sample)
    let mut out = vec![0.0; x.len()];
    let s = lp.filtfilt_into(&x, &mut out, &mut Scratch::new());
    assert_eq!(s.runs, 4);
    assert_eq!(s.reduced_padding_runs, 2);
    let short = lp.reduced_padding_runs(&x);
    assert_eq!(short.len(), 2);
    assert_eq!((short[0].start, short[0].len), (11, 3));
    assert!(
        (out[15] - x[15]).abs() < 1e-12,
        "a single sample is its own steady state"
    );
    assert!(
        out.iter()
            .zip(&x)
            .all(|(o, v)| o.is_finite() == v.is_finite())
    );
}

#[test]
fn length_mismatch_does_not_panic() {
    let lp = LowPass::winter(6.0, 100.0).unwrap();
    let x = random_walk(100, 1);
    let mut out = vec![0.0; 120];
    let s = lp.filtfilt_into(&x, &mut out, &mut Scratch::new());
    assert!(s.length_mismatch);
    assert!(out[100..].iter().all(|v| v.is_nan()));
    assert_eq!(&out[..100], &lp.filtfilt(&x)[..]);
    let mut short = vec![0.0; 50];
    let s = lp.filtfilt_into(&x, &mut short, &mut Scratch::new());
    assert!(s.length_mismatch && short.iter().all(|v| v.is_finite()));
}

#[test]
fn chunked_fast_path_agrees_with_direct_form() {
    let filters = [
        LowPass::winter(6.0, 100.0).unwrap(),
        LowPass::winter(6.0, 1000.0).unwrap(),
        LowPass::winter(45.0, 100.0).unwrap(),
        LowPass::butterworth(4, 2.0, 1000.0).unwrap(),
        LowPass::butterworth(3, 10.0, 100.0).unwrap(),
        LowPass::butterworth(8, 30.0, 100.0).unwrap(),
    ];
    let mut x = random_walk(100_000, 11);
    for v in x.iter_mut() {
        *v += 1000.0;
    }
    x[40_000..40_003].fill(f64::NAN);
    let mut scratch = Scratch::new();
    for lp in &filters {
        for len in [2_285, 4_589, 4_590, 5_000, 9_217, 16_389, 40_000, 100_000] {
            let x = &x[..len];
            let direct = lp.filtfilt_direct(x);
            let mut fast = vec![0.0; len];
            lp.filtfilt_into(x, &mut fast, &mut scratch);
            let scale = x
                .iter()
                .filter(|v| v.is_finite())
                .fold(1.0_f64, |m, v| m.max(v.abs()));
            let mut err = 0.0_f64;
            for (a, b) in direct.iter().zip(&fast) {
                assert_eq!(a.is_nan(), b.is_nan());
                if a.is_finite() {
                    err = err.max((a - b).abs());
                }
            }
            println!(
                "{} sections, design {:.3} Hz at {} Hz, len {len}: {:.1e} of scale",
                lp.sections().len(),
                lp.design_cutoff_hz(),
                lp.rate_hz(),
                err / scale
            );
            // Rounding only, amplified by the conditioning of the poles (DC gain of the
            // all-pole part 1/(1 + a1 + a2) ~ 450 at fc/fs = 0.006, a 1000-unit offset):
            // measured ≤ 1.1e-13 of the scale for the Winter filters, ~2e-12 for order 4 at
            // fc/fs = 0.002. A wrong chunk correction is off by ≥ 1e-6.
            let tol = if lp.order() == 2 { 1e-12 } else { 1e-11 };
            assert!(
                err <= tol * scale,
                "{:?} len {len}: {err}",
                lp.sections().len()
            );
        }
    }
}

#[test]
fn empty_and_tiny_inputs_do_not_panic() {
    let lp = LowPass::winter(6.0, 100.0).unwrap();
    assert!(lp.filtfilt(&[]).is_empty());
    assert_eq!(lp.filtfilt(&[f64::NAN]).len(), 1);
    assert!(lp.filtfilt(&[f64::NAN])[0].is_nan());
    let y = lp.filtfilt(&[2.0]);
    assert!((y[0] - 2.0).abs() < 1e-12);
    let y = lp.filtfilt(&[1.0, 2.0]);
    assert!(y.iter().all(|v| v.is_finite()));
}

#[test]
fn invalid_parameters_are_errors() {
    assert!(matches!(
        LowPass::winter(50.0, 100.0),
        Err(SignalError::CutoffAboveNyquist { .. })
    ));
    assert!(matches!(
        LowPass::winter(60.0, 100.0),
        Err(SignalError::CutoffAboveNyquist { .. })
    ));
    assert!(matches!(
        LowPass::winter(0.0, 100.0),
        Err(SignalError::InvalidCutoff(_))
    ));
    assert!(matches!(
        LowPass::winter(-1.0, 100.0),
        Err(SignalError::InvalidCutoff(_))
    ));
    assert!(matches!(
        LowPass::winter(f64::NAN, 100.0),
        Err(SignalError::InvalidCutoff(_))
    ));
    assert!(matches!(
        LowPass::winter(6.0, 0.0),
        Err(SignalError::InvalidRate(_))
    ));
    assert!(matches!(
        LowPass::winter(6.0, f64::INFINITY),
        Err(SignalError::InvalidRate(_))
    ));
    assert!(matches!(
        LowPass::butterworth(0, 6.0, 100.0),
        Err(SignalError::InvalidOrder { .. })
    ));
    assert!(matches!(
        LowPass::butterworth(17, 6.0, 100.0),
        Err(SignalError::InvalidOrder { .. })
    ));
    assert!(Butterworth::design(16, 6.0, 100.0, true).is_ok());
    assert!(LowPass::from_sections(&[], 100.0).is_err());
    assert!(LowPass::from_sections(&[[1.0, 0.0, 0.0, 2.0, 0.0, 0.0]], 100.0).is_err());
    assert!(LowPass::from_sections(&[[1.0, 0.0, 0.0, 1.0, -2.0, 1.0]], 100.0).is_err());
    assert!(LowPass::from_sections(&[[f64::NAN, 0.0, 0.0, 1.0, 0.0, 0.0]], 100.0).is_err());
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn finite_in_finite_out_same_length(
        x in prop::collection::vec(-1e6f64..1e6, 0..2000),
        fc in 0.5f64..45.0,
        order in 1usize..7,
    ) {
        let rate = 100.0;
        for lp in [LowPass::winter(fc, rate).unwrap(), LowPass::butterworth(order, fc, rate).unwrap()] {
            let y = lp.filtfilt(&x);
            prop_assert_eq!(y.len(), x.len());
            prop_assert!(y.iter().all(|v| v.is_finite()));
        }
    }

    #[test]
    fn nan_positions_are_preserved(
        x in prop::collection::vec(prop_oneof![9 => -1e3f64..1e3, 1 => Just(f64::NAN)], 0..600),
    ) {
        let lp = LowPass::winter(6.0, 100.0).unwrap();
        let y = lp.filtfilt(&x);
        prop_assert_eq!(y.len(), x.len());
        for (a, b) in x.iter().zip(&y) {
            prop_assert_eq!(a.is_nan(), b.is_nan());
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(8))]

    #[test]
    fn fast_path_finite_and_close_to_direct(
        x in prop::collection::vec(-1e3f64..1e3, 9200..12000),
        fc in 1.0f64..45.0,
    ) {
        let lp = LowPass::winter(fc, 100.0).unwrap();
        let y = lp.filtfilt(&x);
        let d = lp.filtfilt_direct(&x);
        prop_assert_eq!(y.len(), x.len());
        for (a, b) in y.iter().zip(&d) {
            prop_assert!(a.is_finite());
            prop_assert!((a - b).abs() <= 1e-9);
        }
    }
}
