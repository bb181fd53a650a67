//! OpenSim's coordinate filter ([`OpenSimLowPass`](crate::OpenSimLowPass)).

use crate::butter::normalised_cutoff;
use crate::{SignalError, finite_runs};

/// OpenSim's coordinate filter: what OpenSim's Inverse Dynamics Tool does to the coordinates
/// it reads before differentiating them, when `lowpass_cutoff_frequency_for_coordinates` is
/// set (OpenSim 4.x, `InverseDynamicsTool::run`: `Storage::pad(size/2)`, then
/// `Storage::lowpassIIR(fc)`, i.e. `Signal::LowpassIIR`).
///
/// * **Padding**: `N/2` samples (integer division) at each end, the signal reflected through
///   its end point (`2·x[0] − x[k]`, `2·x[N−1] − x[N−1−k]`), so that value and slope carry on.
/// * **Filter**: a **3rd-order** Butterworth low-pass by the bilinear transform with
///   pre-warping (`Ωc = tan(π fc/fs)`), run forward and then backward: 6th order overall,
///   zero lag, −6 dB at `fc` (no cutoff correction for the two passes, unlike
///   [`LowPass::winter`](crate::LowPass::winter)). Each pass starts with its first three
///   outputs equal to its inputs, as OpenSim's does.
///
/// Where OpenSim differs from this and why it does not matter: OpenSim resamples a storage
/// whose time steps are not uniform to 1 ulp (a `.mot` written to 8 decimals is not) at its
/// smallest step before filtering; that changes the sampling rate by ~1e-7 relative. OpenSim
/// clamps a cutoff at or above Nyquist to 0.49·fs with a log line; this refuses it.
///
/// Measured against OpenSim 4.6 itself (`dev/make_golden_opensim.py`, `tests/it/golden.rs`):
/// within 3e-13 (relative to the signal's scale) of `Storage.pad` + `Storage.lowpassIIR` on
/// four signals at 60–1000 Hz.
///
/// Written here because no crate reproduces OpenSim's start-up of each pass, which sets the
/// edges of the result.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OpenSimLowPass {
    /// Numerator `a[0..4]` and denominator `b[1..4]` (`b[0] = 1`), OpenSim's names.
    a: [f64; 4],
    b: [f64; 4],
    cutoff_hz: f64,
    rate_hz: f64,
}

impl OpenSimLowPass {
    /// The filter at `cutoff_hz` (the −6 dB point of the two passes) for samples at `rate_hz`.
    ///
    /// # Errors
    /// A rate or cutoff that is not positive and finite, or a cutoff at or above Nyquist.
    pub fn new(cutoff_hz: f64, rate_hz: f64) -> Result<Self, SignalError> {
        normalised_cutoff(cutoff_hz, rate_hz)?;
        // Bilinear transform of the 3rd-order Butterworth prototype with pre-warping.
        let wa = (std::f64::consts::PI * cutoff_hz / rate_hz).tan();
        let (wa2, wa3) = (wa * wa, wa * wa * wa);
        let denom = (wa + 1.0) * (wa2 + wa + 1.0);
        let a = [
            wa3 / denom,
            3.0 * wa3 / denom,
            3.0 * wa3 / denom,
            wa3 / denom,
        ];
        let b = [
            1.0,
            (3.0 * wa3 + 2.0 * wa2 - 2.0 * wa - 3.0) / denom,
            (3.0 * wa3 - 2.0 * wa2 - 2.0 * wa + 3.0) / denom,
            (wa - 1.0) * (wa2 - wa + 1.0) / denom,
        ];
        Ok(Self {
            a,
            b,
            cutoff_hz,
            rate_hz,
        })
    }

    /// The cutoff, Hz.
    pub fn cutoff_hz(&self) -> f64 {
        self.cutoff_hz
    }

    /// The sampling rate, Hz.
    pub fn rate_hz(&self) -> f64 {
        self.rate_hz
    }

    /// `x` filtered. Each maximal run of finite samples is padded and filtered on its own;
    /// gaps stay NaN. A run of fewer than 4 samples (3 once padded cannot start a pass) is
    /// left as it is.
    pub fn filter(&self, x: &[f64]) -> Vec<f64> {
        let mut out = vec![f64::NAN; x.len()];
        let mut padded = Vec::new();
        let mut pass = Vec::new();
        for run in finite_runs(x) {
            let s = &x[run.start..run.start + run.len];
            let o = &mut out[run.start..run.start + run.len];
            if run.len < 4 {
                o.copy_from_slice(s);
                continue;
            }
            pad(s, run.len / 2, &mut padded);
            self.pass(&padded, &mut pass);
            padded.clear();
            padded.extend(pass.iter().rev());
            self.pass(&padded, &mut pass);
            let p = run.len / 2;
            // `pass` is the backward pass of the reversed signal: reverse it back.
            let m = pass.len();
            for (k, v) in o.iter_mut().enumerate() {
                *v = pass[m - 1 - (p + k)];
            }
        }
        out
    }

    /// One forward pass of the recursion, its first three outputs its inputs
    /// (`Signal::LowpassIIR`).
    fn pass(&self, x: &[f64], y: &mut Vec<f64>) {
        let (a, b) = (&self.a, &self.b);
        y.clear();
        y.extend_from_slice(&x[..3]);
        for i in 3..x.len() {
            let v = a[0] * x[i] + a[1] * x[i - 1] + a[2] * x[i - 2] + a[3] * x[i - 3]
                - b[1] * y[i - 1]
                - b[2] * y[i - 2]
                - b[3] * y[i - 3];
            y.push(v);
        }
    }
}

/// `s` with `p` samples reflected through each end point before and after it
/// (`Signal::Pad`), into `out`.
fn pad(s: &[f64], p: usize, out: &mut Vec<f64>) {
    let n = s.len();
    out.clear();
    out.extend((0..p).map(|i| 2.0 * s[0] - s[p - i]));
    out.extend_from_slice(s);
    out.extend((0..p).map(|i| 2.0 * s[n - 1] - s[n - 2 - i]));
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_constant_and_a_line_pass_unchanged() {
        let f = OpenSimLowPass::new(6.0, 120.0).unwrap();
        let c = vec![2.5; 50];
        for v in f.filter(&c) {
            assert!((v - 2.5).abs() < 1e-12);
        }
        // The reflection through the end points carries a line on: it passes, but for what
        // is left of each pass's start-up 30 samples into the padding (the recursion starts from
        // its inputs, not from a ramp's steady state): what OpenSim's filter does too.
        let line: Vec<f64> = (0..61).map(|k| 0.1 * k as f64 - 1.0).collect();
        let y = f.filter(&line);
        let worst =
            |r: std::ops::Range<usize>| r.map(|k| (y[k] - line[k]).abs()).fold(0.0f64, f64::max);
        // Measured: 8.1e-3 at the ends, 2.8e-4 over the middle third (a step is 0.1).
        assert!(worst(0..61) < 0.01, "{}", worst(0..61));
        assert!(worst(20..41) < 4e-4, "{}", worst(20..41));
    }

    #[test]
    fn the_gain_at_the_cutoff_is_one_quarter_in_power() {
        // Two passes of a 3rd-order Butterworth: |H(fc)|² = 1/2 per pass, so the amplitude
        // of a sine at fc is halved. Measured in the middle of a long signal.
        let (fs, fc) = (120.0, 6.0);
        let f = OpenSimLowPass::new(fc, fs).unwrap();
        let w = 2.0 * std::f64::consts::PI * fc / fs;
        let x: Vec<f64> = (0..4000).map(|k| (w * k as f64).sin()).collect();
        let y = f.filter(&x);
        let amp = y[1500..2500].iter().fold(0.0f64, |m, v| m.max(v.abs()));
        assert!((amp - 0.5).abs() < 2e-3, "{amp}");
    }

    #[test]
    fn gaps_stay_and_runs_are_filtered_apart() {
        let f = OpenSimLowPass::new(6.0, 120.0).unwrap();
        let mut x: Vec<f64> = (0..40).map(|k| (k as f64 * 0.1).sin()).collect();
        x[20] = f64::NAN;
        let y = f.filter(&x);
        assert!(y[20].is_nan());
        assert_eq!(&f.filter(&x[..20])[..], &y[..20]);
        assert!(y.iter().enumerate().all(|(k, v)| k == 20 || v.is_finite()));
        // Short runs are left as they are.
        assert_eq!(f.filter(&[1.0, 2.0, 3.0]), vec![1.0, 2.0, 3.0]);
        assert!(OpenSimLowPass::new(60.0, 120.0).is_err());
    }
}
