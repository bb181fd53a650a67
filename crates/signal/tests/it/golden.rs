//! Golden values from scipy (`dev/make_golden.py`): Butterworth SOS design, `sosfilt_zi`,
//! `sosfiltfilt` (default padding), the NaN-run policy and `np.gradient`.
//!
//! Tolerance: 1e-10 × the signal scale (max |x|, at least 1). Both sides run the same
//! algorithm in f64, so the differences are rounding only (ULP-level coefficient differences
//! from a different complex division/LU order, amplified by the filter's condition number,
//! which for the most sensitive case here, order 4 at fc/fs = 0.002, is ~1e3); a wrong
//! padding, initial condition or cutoff correction changes the output by ≥ 1e-4.

use armdyn_signal::{Butterworth, LowPass, derivative};
use serde_json::Value;

fn load(name: &str) -> Value {
    armdyn_testkit::read_json(format!(
        "{}/tests/golden/{name}",
        env!("CARGO_MANIFEST_DIR")
    ))
}

fn arr(v: &Value) -> Vec<f64> {
    v.as_array()
        .expect("array")
        .iter()
        .map(|e| e.as_f64().unwrap_or(f64::NAN))
        .collect()
}

fn sos(v: &Value) -> Vec<[f64; 6]> {
    v.as_array()
        .expect("sos array")
        .iter()
        .map(|r| {
            let r = arr(r);
            [r[0], r[1], r[2], r[3], r[4], r[5]]
        })
        .collect()
}

fn scale(x: &[f64]) -> f64 {
    x.iter()
        .filter(|v| v.is_finite())
        .fold(1.0_f64, |m, v| m.max(v.abs()))
}

/// Max |a − b| over samples, NaN positions must agree.
fn max_err(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len());
    let mut e = 0.0_f64;
    for (i, (x, y)) in a.iter().zip(b).enumerate() {
        assert_eq!(x.is_nan(), y.is_nan(), "NaN mismatch at {i}: {x} vs {y}");
        if x.is_finite() {
            e = e.max((x - y).abs());
        }
    }
    e
}

fn lowpass_for(case: &Value) -> LowPass {
    let order = case["order"].as_u64().expect("order") as usize;
    let fc = case["cutoff_hz"].as_f64().expect("fc");
    let fs = case["rate_hz"].as_f64().expect("fs");
    match case["kind"].as_str() {
        Some("winter") => {
            assert_eq!(order, 2);
            LowPass::winter(fc, fs).expect("valid")
        }
        _ => LowPass::butterworth(order, fc, fs).expect("valid"),
    }
}

fn check_filter_file(file: &str) -> f64 {
    let g = load(file);
    let signals = &g["signals"];
    let mut worst = 0.0_f64;
    for case in g["cases"].as_array().expect("cases") {
        let lp = lowpass_for(case);
        let name = format!(
            "{} N={} fc={} fs={}",
            case["kind"], case["order"], case["cutoff_hz"], case["rate_hz"]
        );
        // Design: sections, zi and padlen.
        let want = sos(&case["sos"]);
        assert_eq!(
            lp.sections().len(),
            want.len(),
            "{name}: number of sections"
        );
        for (a, b) in lp.sections().iter().zip(&want) {
            for (x, y) in a.iter().zip(b) {
                assert!(
                    (x - y).abs() <= 1e-14 * (1.0 + y.abs()),
                    "{name}: sos {a:?} vs {b:?}"
                );
            }
        }
        let wn = case["wn_design"].as_f64().expect("wn");
        let design_wn = 2.0 * lp.design_cutoff_hz() / lp.rate_hz();
        assert!(
            (design_wn - wn).abs() < 1e-14,
            "{name}: Wn {design_wn} vs {wn}"
        );
        let zi = sos(&Value::Array(
            case["zi"]
                .as_array()
                .expect("zi")
                .iter()
                .map(|r| {
                    let r = arr(r);
                    serde_json::json!([r[0], r[1], 0, 0, 0, 0])
                })
                .collect(),
        ));
        for (a, b) in lp.zi().iter().zip(&zi) {
            assert!(
                (a[0] - b[0]).abs() < 1e-12 * (1.0 + b[0].abs()),
                "{name}: zi"
            );
            assert!(
                (a[1] - b[1]).abs() < 1e-12 * (1.0 + b[1].abs()),
                "{name}: zi"
            );
        }
        assert_eq!(lp.padlen() as u64, case["padlen"].as_u64().expect("padlen"));
        // Outputs, with our design and with scipy's coefficients.
        let from_scipy = LowPass::from_sections(&want, lp.rate_hz()).expect("scipy sos valid");
        for out in case["outputs"].as_array().expect("outputs") {
            let sig = out["signal"].as_str().expect("signal name");
            let x = arr(&signals[sig]);
            let y = arr(&out["y"]);
            let tol = 1e-10 * scale(&x);
            let e1 = max_err(&lp.filtfilt(&x), &y);
            let e2 = max_err(&from_scipy.filtfilt(&x), &y);
            println!("{file} {name} {sig}: max abs err {e1:.2e} (scipy sos: {e2:.2e})");
            assert!(e1 <= tol, "{name} {sig}: {e1} > {tol}");
            assert!(e2 <= tol, "{name} {sig} (scipy sos): {e2} > {tol}");
            worst = worst.max(e1).max(e2);
        }
    }
    worst
}

#[test]
fn winter_form_matches_scipy_butter2_corrected_sosfiltfilt() {
    let w = check_filter_file("winter.json");
    println!("winter.json worst {w:.2e}");
}

#[test]
fn plain_form_matches_scipy_butter_n_sosfiltfilt() {
    let w = check_filter_file("butter.json");
    println!("butter.json worst {w:.2e}");
}

#[test]
fn nan_runs_match_scipy_per_run_with_reduced_padlen() {
    let g = load("gaps.json");
    let x = arr(&g["x"]);
    for case in g["cases"].as_array().expect("cases") {
        let lp = lowpass_for(case);
        let y = arr(&case["y"]);
        let ours = lp.filtfilt(&x);
        let e = max_err(&ours, &y);
        println!(
            "gaps.json {} N={}: max abs err {e:.2e}",
            case["kind"], case["order"]
        );
        assert!(e <= 1e-10 * scale(&x), "{e}");
    }
}

#[test]
fn design_sections_match_scipy_for_odd_and_even_orders() {
    // Covered per case above; here also check that design() with correction=false equals
    // LowPass::butterworth.
    let b = Butterworth::design(5, 20.0, 100.0, false).expect("valid");
    let lp = LowPass::butterworth(5, 20.0, 100.0).expect("valid");
    assert_eq!(b.sections(), lp.sections());
    assert_eq!(b.sections().len(), 3);
}

#[test]
fn derivative_matches_np_gradient_edge_order_2() {
    let g = load("gradient.json");
    for case in g["cases"].as_array().expect("cases") {
        let x = arr(&g["signals"][case["signal"].as_str().expect("name")]);
        let fs = case["rate_hz"].as_f64().expect("fs");
        let want = arr(&case["d1"]);
        let got = derivative(&x, fs);
        let e = max_err(&got, &want);
        let tol = 1e-12 * scale(&want);
        println!("gradient {}: max abs err {e:.2e}", case["signal"]);
        assert!(e <= tol, "{e} > {tol}");
    }
}

fn long_signal(n: usize, fs: f64) -> Vec<f64> {
    use std::f64::consts::PI;
    (0..n)
        .map(|k| {
            let t = k as f64 / fs;
            1000.0
                + 50.0 * (2.0 * PI * 0.7 * t).sin()
                + 5.0 * (2.0 * PI * 13.0 * t).sin()
                + 0.5 * (2.0 * PI * 37.1 * t).sin()
        })
        .collect()
}

#[test]
fn long_signals_through_the_fast_path_match_scipy() {
    let g = load("long.json");
    for case in g["cases"].as_array().expect("cases") {
        let lp = lowpass_for(case);
        let n = case["n"].as_u64().expect("n") as usize;
        let x = long_signal(n, lp.rate_hz());
        let want = arr(&case["y"]);
        let fast = lp.filtfilt(&x);
        let direct = lp.filtfilt_direct(&x);
        let (ef, ed) = (max_err(&fast, &want), max_err(&direct, &want));
        println!(
            "long.json {} N={} fc={} fs={}: fast {ef:.2e}, direct {ed:.2e} (scale {:.0})",
            case["kind"],
            case["order"],
            case["cutoff_hz"],
            case["rate_hz"],
            scale(&x)
        );
        assert!(ef <= 1e-10 * scale(&x) && ed <= 1e-10 * scale(&x));
    }
}

/// OpenSim's coordinate filter against OpenSim 4.6 itself (`dev/make_golden_opensim.py`:
/// `Storage.pad(size / 2)` and `Storage.lowpassIIR`). The same recursion in f64 on both sides:
/// the differences are rounding (measured ≤ 4e-14 × the signal's scale); a different pad,
/// start-up or coefficient changes the output by ≥ 1e-3.
#[test]
fn opensim_lowpass_is_opensims() {
    let g = load("opensim_iir.json");
    let cases = g["cases"].as_array().expect("cases");
    assert_eq!(cases.len(), 4);
    for c in cases {
        let x = arr(&c["x"]);
        let want = arr(&c["filtered"]);
        let f = armdyn_signal::OpenSimLowPass::new(
            c["cutoff_hz"].as_f64().unwrap(),
            c["rate_hz"].as_f64().unwrap(),
        )
        .unwrap();
        let got = f.filter(&x);
        let e = max_err(&got, &want) / scale(&x);
        eprintln!("{}: {e:.1e}", c["name"]);
        assert!(e < 1e-12, "{}: {e}", c["name"]);
    }
}
