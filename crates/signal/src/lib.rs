//! Signal processing for motion-capture trajectories and analog channels: zero-lag
//! Butterworth low-pass filtering, finite-difference derivatives, gap detection and cubic gap
//! filling, Winter's residual analysis, and resampling — all on plain `&[f64]`, NaN-aware,
//! and without panics on any input.
//!
//! # Zero-lag Butterworth, as biomechanics uses it
//! docs/conventions.md §9 `[processing] lowpass_hz` means Winter's filter ([`LowPass::winter`]): a
//! **2nd-order** Butterworth section, designed by the bilinear transform with pre-warping,
//! run forward and then backward (4th order overall, zero phase lag), with the design cutoff
//! raised by Winter's correction `1/C`, `C = (2^(1/2) − 1)^(1/4) = 0.80225` (Winter rounds it
//! to 0.802), so that the **effective** −3 dB cutoff of the two passes is `lowpass_hz`.
//! The correction is applied to the pre-warped frequency, `Ωc = tan(π fc/fs) / C`, which
//! makes the effective cutoff exact at every sampling rate (checked in the tests to 1e-3 in
//! amplitude at `fc`).
//!
//! Beware the ambiguity of "4th-order zero-lag Butterworth": scipy's
//! `sosfiltfilt(butter(4, fc))` is an 8th-order filter whose two-pass −3 dB point lies below
//! `fc`. That form is available as [`LowPass::butterworth`] (no correction), matching scipy
//! exactly; the lower-level design is [`Butterworth::design`]`(order, cutoff, rate,
//! correction)` as second-order sections.
//!
//! ## End handling
//! Exactly scipy `sosfiltfilt`'s default: the signal is extended at both ends by an **odd
//! extension** (`2·x[0] − x[k]`) of `padlen = 3·(2·n_sections + 1 − min(#b2==0, #a2==0))`
//! samples (9 for the Winter filter), each pass starts from `sosfilt_zi` (the steady state for
//! a unit step) scaled by the first sample it sees, and the padding is dropped.
//!
//! ## Agreement with scipy (measured, `tests/it/golden.rs`)
//! * Design: SOS coefficients within 1e-14 (relative), `sosfilt_zi` within 1e-12, same pad
//!   length, for orders 1–6, 8, 11 and 16 (scipy's `zpk2sos` pairing and section order are
//!   reproduced).
//! * Runs shorter than 4608 padded samples are filtered sample by sample in scipy's exact
//!   operation order: max abs error 2.1e-14 (Winter form) and 3.4e-12 (plain form, worst case
//!   order 4 at 2 Hz / 1000 Hz) on 500-sample signals of scale ≤ 13.
//! * Longer runs take a chunked fast path (below): on 6000-sample signals of scale 1055 the
//!   max abs difference to scipy is 3.3e-12 (Winter 6 Hz @ 100 Hz), 8.6e-11 (Winter 6 Hz @
//!   1000 Hz) and 2.8e-9 (order 4, 2 Hz @ 1000 Hz) — the same order as scipy's own rounding
//!   error against an 80-bit long-double evaluation of the same filter (4.4e-11 and 1.1e-9 for
//!   the last two; ours 4.7e-11 and 1.9e-9; `dev/check_longdouble.py`).
//!
//! ## Fast path
//! For runs of ≥ 4608 padded samples each section pass runs the first 512-sample chunk
//! sample by sample with the exact state; the other chunks run as zero-state recursions, 8
//! chunks in lockstep (independent dependency chains, vectorised across lanes), and are then
//! corrected chunk by chunk with the section's homogeneous response to the true state at the
//! end of the previous chunk (linearity; terms below 1e-18 of the signal are dropped). The
//! run's first sample is subtracted before and added back after (exact: DC gain 1). Same
//! result up to rounding, 4× faster than the direct form in the benchmark (51 ms vs 203 ms).
//! [`LowPass::filtfilt_direct`] keeps the direct form as the reference.
//!
//! ## Performance (measured on the shared 2-core development machine, one core)
//! `cargo bench -p armdyn-signal` (`benches/filter.rs`) against `dev/bench_scipy.py` (scipy
//! 1.17.1 `sosfiltfilt` along time on a C-contiguous array), Winter filter 6 Hz @ 100 Hz,
//! 100 000 frames, best of 15, alternating runs: 60 rows 16.5 ms vs 97.0 ms (5.9×), 180 rows
//! (60 markers × 3 coordinates, 18 M samples) 50.7 ms vs 292.0 ms (5.8×). The machine is
//! shared with other builds, so single runs vary by up to 2× (both sides).
//!
//! ## Gaps (NaN)
//! Non-finite samples are gaps. Each maximal run of finite samples is filtered on its own as
//! if it were a separate signal, and gaps stay NaN. A run of `len ≤ padlen` samples is filtered
//! with the reduced pad length `len − 1` (scipy's largest allowed) and counted in
//! [`FilterSummary::reduced_padding_runs`] (see also [`LowPass::reduced_padding_runs`]) so the
//! caller can warn; fill short gaps first ([`fill_gaps_cubic`]) to avoid short runs.
//!
//! # Other tools
//! * [`derivative`], [`second_derivative`] (second-order central differences, `np.gradient`'s
//!   one-sided second-order formulas at run ends), [`derivative_5pt`].
//! * [`find_gaps`], [`fill_gaps_cubic`] (cubic through two samples on each side; end gaps and
//!   long gaps stay NaN and are reported).
//! * [`residual_analysis`] (Winter 2009 §3.4.4.3) to suggest a cutoff.
//! * [`OpenSimLowPass`]: OpenSim's Inverse Dynamics Tool's coordinate filter (its padding and
//!   3rd-order IIR run both ways), within 3e-13 of OpenSim 4.6.
//! * [`resample_linear`], [`decimate_to`] (analog 1000 Hz → marker 100 Hz, docs/conventions.md §6).
//!
//! # Example
//! ```
//! use armdyn_signal::{LowPass, derivative};
//!
//! let rate = 100.0;
//! // 1 Hz sine plus a 30 Hz ripple, with a two-sample gap.
//! let mut x: Vec<f64> = (0..500)
//!     .map(|k| {
//!         let t = k as f64 / rate;
//!         (2.0 * std::f64::consts::PI * t).sin() + 0.05 * (2.0 * std::f64::consts::PI * 30.0 * t).sin()
//!     })
//!     .collect();
//! x[200] = f64::NAN;
//! x[201] = f64::NAN;
//!
//! let lp = LowPass::winter(6.0, rate)?;
//! let y = lp.filtfilt(&x);
//! assert!(y[200].is_nan() && y[201].is_nan());
//! // The ripple is gone (30 Hz is attenuated ~ 1/(1 + 5^4)); the 1 Hz sine is kept.
//! let t = 100.0 / rate;
//! assert!((y[100] - (2.0 * std::f64::consts::PI * t).sin()).abs() < 2e-3);
//! let v = derivative(&y, rate);
//! assert!(v[199].is_finite() && v[200].is_nan());
//! # Ok::<(), armdyn_signal::SignalError>(())
//! ```
//!
//! # Why written here
//! The Butterworth design and forward–backward filter are ~300 lines and scipy is the oracle
//! (golden values from `dev/make_golden.py`, committed with its outputs). `sci-rs` 0.4 offers
//! the same but brings a second `nalgebra` and `ndarray` into the build and panics on bad
//! input; this crate returns [`SignalError`] instead.
//!
//! # References
//! * D. A. Winter (2009), *Biomechanics and Motor Control of Human Movement*, 4th ed., Wiley,
//!   §3.4 (digital filtering, cutoff correction for multiple passes, residual analysis).
//! * D. G. E. Robertson, J. J. Dowling (2003), Design and responses of Butterworth and
//!   critically damped digital filters, *J. Electromyogr. Kinesiol.* 13, 569–573.
//! * F. Gustafsson (1996), Determining the initial states in forward-backward filtering,
//!   *IEEE Trans. Signal Process.* 44, 988–992 (the basis of scipy's `filtfilt` defaults).
//! * SciPy `scipy.signal.butter`, `sosfilt_zi`, `sosfiltfilt` (the oracle).

mod butter;
mod deriv;
mod error;
mod filter;
mod gaps;
mod opensim;
mod resample;
mod residual;

pub use butter::{Butterworth, MAX_ORDER, winter_correction};
pub use deriv::{derivative, derivative_5pt, second_derivative};
pub use error::SignalError;
pub use filter::{FilterSummary, LowPass, Scratch};
pub use gaps::{FillReport, Gap, UnfilledGap, UnfilledReason, fill_gaps_cubic, find_gaps};
pub use opensim::OpenSimLowPass;
pub use resample::{decimate_to, resample_linear};
pub use residual::{ResidualAnalyser, ResidualAnalysis, residual_analysis};

/// A maximal run of finite samples: `x[start..start + len]`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Run {
    /// Index of the first sample.
    pub start: usize,
    /// Number of samples (≥ 1).
    pub len: usize,
}

/// True when every sample of `x` is finite (no NaN, no ±∞): `x.iter().all(|v| v.is_finite())`
/// without the early exit, so that it vectorises (the common case, a clean signal, reads
/// every sample anyway). `v · 0` is ±0 for a finite sample and NaN otherwise; eight running
/// sums of those stay 0 only when all are finite.
pub fn all_finite(x: &[f64]) -> bool {
    const LANES: usize = 8;
    let mut acc = [0.0f64; LANES];
    let mut chunks = x.chunks_exact(LANES);
    for c in &mut chunks {
        for l in 0..LANES {
            acc[l] += c[l] * 0.0;
        }
    }
    acc.iter().all(|a| *a == 0.0) && chunks.remainder().iter().all(|v| v.is_finite())
}

/// The maximal runs of finite samples of `x`, in order (the complement of [`find_gaps`]).
pub fn finite_runs(x: &[f64]) -> Vec<Run> {
    let mut runs = Vec::new();
    let mut i = 0;
    while i < x.len() {
        if !x[i].is_finite() {
            i += 1;
            continue;
        }
        let start = i;
        while i < x.len() && x[i].is_finite() {
            i += 1;
        }
        runs.push(Run {
            start,
            len: i - start,
        });
    }
    runs
}
