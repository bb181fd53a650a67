//! Resampling: linear interpolation at arbitrary times, and analog → marker-rate decimation.

use crate::{LowPass, SignalError};

/// Linear interpolation of `x` (sample `k` at time `k / from_rate_hz`, seconds) at `times_s`.
///
/// A time outside `[0, (len − 1)/rate]` (with a tolerance of 1e-9 sample) gives NaN (no
/// extrapolation); a time between a finite and a NaN sample gives NaN, except exactly on a
/// finite sample. An invalid rate gives all NaN.
pub fn resample_linear(x: &[f64], from_rate_hz: f64, times_s: &[f64]) -> Vec<f64> {
    let n = x.len();
    if n == 0 || !(from_rate_hz.is_finite() && from_rate_hz > 0.0) {
        return vec![f64::NAN; times_s.len()];
    }
    let last = (n - 1) as f64;
    times_s
        .iter()
        .map(|&t| {
            let u = t * from_rate_hz;
            if !u.is_finite() || u < -1e-9 || u > last + 1e-9 {
                return f64::NAN;
            }
            let u = u.clamp(0.0, last);
            let i = u.floor() as usize;
            let frac = u - i as f64;
            if frac == 0.0 || i + 1 >= n {
                if x[i].is_finite() { x[i] } else { f64::NAN }
            } else {
                let v = (1.0 - frac) * x[i] + frac * x[i + 1];
                if v.is_finite() { v } else { f64::NAN }
            }
        })
        .collect()
}

/// Brings an analog channel at `from_rate_hz` to marker frames at `to_rate_hz` (docs/conventions.md §6):
/// low-pass with [`LowPass::winter`] at `cutoff_hz` (the marker cutoff) at the analog rate,
/// then takes the analog sample at each marker frame time `k / to_rate_hz`, i.e. every
/// `r`-th sample with `r = from_rate_hz / to_rate_hz` (C3D stores `r` analog samples per
/// frame, the first at the frame time). The output has `ceil(len / r)` frames. NaN gaps are
/// handled as by [`LowPass::filtfilt`].
///
/// This integer-ratio method needs `r` to be an integer within 1e-9; otherwise filter with
/// [`LowPass::filtfilt`] and use [`resample_linear`].
///
/// # Errors
/// Invalid rates, a non-integer ratio ([`SignalError::NonIntegerRatio`], also when
/// `to_rate_hz > from_rate_hz`), or a cutoff that is not positive or not below the
/// **target** Nyquist frequency `to_rate_hz / 2` (it would alias).
pub fn decimate_to(
    x: &[f64],
    from_rate_hz: f64,
    to_rate_hz: f64,
    cutoff_hz: f64,
) -> Result<Vec<f64>, SignalError> {
    for r in [from_rate_hz, to_rate_hz] {
        if !(r.is_finite() && r > 0.0) {
            return Err(SignalError::InvalidRate(r));
        }
    }
    let ratio = from_rate_hz / to_rate_hz;
    let r = ratio.round();
    if r < 1.0 || (ratio - r).abs() > 1e-9 {
        return Err(SignalError::NonIntegerRatio {
            from_hz: from_rate_hz,
            to_hz: to_rate_hz,
        });
    }
    if !(cutoff_hz.is_finite() && cutoff_hz > 0.0) {
        return Err(SignalError::InvalidCutoff(cutoff_hz));
    }
    if cutoff_hz >= to_rate_hz / 2.0 {
        return Err(SignalError::CutoffAboveNyquist {
            cutoff_hz,
            nyquist_hz: to_rate_hz / 2.0,
        });
    }
    let lp = LowPass::winter(cutoff_hz, from_rate_hz)?;
    let y = lp.filtfilt(x);
    let step = r as usize;
    Ok(y.iter().step_by(step).copied().collect())
}
