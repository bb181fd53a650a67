//! Zero-lag (forward–backward) low-pass filtering, NaN-aware.

use crate::butter::Butterworth;
use crate::{Run, SignalError, finite_runs};

/// A zero-lag low-pass filter: Butterworth second-order sections run forward then backward,
/// with scipy `sosfiltfilt`'s end handling (see the [crate docs](crate#end-handling)).
///
/// Build it once and reuse it: [`LowPass::filtfilt_into`] does not allocate once its
/// [`Scratch`] has grown to the longest signal.
#[derive(Debug, Clone, PartialEq)]
pub struct LowPass {
    sections: Vec<[f64; 6]>,
    zi: Vec<[f64; 2]>,
    /// Per section: homogeneous responses to `y[-1] = y[-2] = 1` and to `y[-2] = 1` over one
    /// chunk, truncated where they fall below 1e-18, for the chunked fast path.
    homogeneous: Vec<(Vec<f64>, Vec<f64>)>,
    padlen: usize,
    order: usize,
    cutoff_hz: f64,
    design_cutoff_hz: f64,
    rate_hz: f64,
}

/// Reusable working memory for [`LowPass::filtfilt_into`].
#[derive(Debug, Clone, Default)]
pub struct Scratch {
    buf: Vec<f64>,
    tmp: Vec<f64>,
}

impl Scratch {
    /// Empty scratch space; it grows on first use.
    pub fn new() -> Self {
        Self::default()
    }
    /// Scratch space for signals (finite runs) up to `len` samples without reallocation.
    pub fn with_capacity(len: usize) -> Self {
        let cap = len + 2 * 3 * (2 * crate::butter::MAX_ORDER + 1);
        Self {
            buf: Vec::with_capacity(cap),
            tmp: Vec::with_capacity(cap),
        }
    }
}

/// What [`LowPass::filtfilt_into`] did with one signal.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct FilterSummary {
    /// Number of finite runs filtered.
    pub runs: usize,
    /// Number of runs of at most [`LowPass::padlen`] samples, filtered with the reduced pad
    /// length `len − 1` (what scipy's `sosfiltfilt(..., padlen=len-1)` does). Their ends are
    /// less well conditioned: report them.
    pub reduced_padding_runs: usize,
    /// Number of non-finite input samples (NaN or ±∞), written as NaN.
    pub nonfinite_samples: usize,
    /// `true` when `out.len() != x.len()`: only the common prefix was filtered and the rest of
    /// `out` was set to NaN.
    pub length_mismatch: bool,
}

impl LowPass {
    /// The biomechanics filter (Winter 2009 §3.4): a **2nd-order** Butterworth run forward and
    /// backward (4th-order, zero lag), design cutoff raised by Winter's correction
    /// (`1/0.802`, see [`winter_correction`](crate::winter_correction)) so that the **effective** −3 dB cutoff of the
    /// whole forward–backward filter is `cutoff_hz`. This is docs/conventions.md §9 `[processing] lowpass_hz`.
    ///
    /// # Errors
    /// Non-positive or non-finite rate/cutoff, or a cutoff at or above Nyquist.
    pub fn winter(cutoff_hz: f64, rate_hz: f64) -> Result<LowPass, SignalError> {
        Ok(Self::from_design(&Butterworth::design(
            2, cutoff_hz, rate_hz, true,
        )?))
    }

    /// A plain `order`-th order Butterworth run forward and backward **without** correction:
    /// identical to scipy `sosfiltfilt(butter(order, cutoff_hz, fs=rate_hz, output='sos'), x)`
    /// (the effective order is `2·order` and the two-pass −3 dB point lies below `cutoff_hz`).
    ///
    /// # Errors
    /// As [`LowPass::winter`], plus an order outside `1..=16`.
    pub fn butterworth(order: usize, cutoff_hz: f64, rate_hz: f64) -> Result<LowPass, SignalError> {
        Ok(Self::from_design(&Butterworth::design(
            order, cutoff_hz, rate_hz, false,
        )?))
    }

    /// Wraps a [`Butterworth`] design (corrected or not).
    pub fn from_design(design: &Butterworth) -> LowPass {
        // Sections of a Butterworth design are always valid.
        let sections = design.sections().to_vec();
        let (zi, padlen) = zi_and_padlen(&sections).unwrap_or((vec![[0.0; 2]; sections.len()], 0));
        let homogeneous = sections.iter().map(homogeneous_tables).collect();
        LowPass {
            sections,
            zi,
            homogeneous,
            padlen,
            order: design.order(),
            cutoff_hz: design.cutoff_hz(),
            design_cutoff_hz: design.design_cutoff_hz(),
            rate_hz: design.rate_hz(),
        }
    }

    /// A forward–backward filter from arbitrary second-order sections `[b0, b1, b2, 1, a1, a2]`
    /// (e.g. scipy's `sos` array), with the same end handling as scipy `sosfiltfilt`.
    /// `rate_hz` is only recorded; `order` and cutoffs are reported as 0.
    ///
    /// # Errors
    /// [`SignalError::InvalidSections`] when empty, non-finite, `a0 != 1`, or when a section
    /// has `1 + a1 + a2 == 0` (no steady state, so no initial conditions).
    pub fn from_sections(sections: &[[f64; 6]], rate_hz: f64) -> Result<LowPass, SignalError> {
        if sections.is_empty() {
            return Err(SignalError::InvalidSections("no sections"));
        }
        if sections.iter().flatten().any(|v| !v.is_finite()) {
            return Err(SignalError::InvalidSections("non-finite coefficient"));
        }
        if sections.iter().any(|s| s[3] != 1.0) {
            return Err(SignalError::InvalidSections("a0 must be 1"));
        }
        let (zi, padlen) = zi_and_padlen(sections)?;
        Ok(LowPass {
            sections: sections.to_vec(),
            zi,
            homogeneous: sections.iter().map(homogeneous_tables).collect(),
            padlen,
            order: 0,
            cutoff_hz: 0.0,
            design_cutoff_hz: 0.0,
            rate_hz,
        })
    }

    /// The second-order sections used (scipy layout and order).
    pub fn sections(&self) -> &[[f64; 6]] {
        &self.sections
    }
    /// scipy `sosfilt_zi(sos)`: per-section steady-state initial conditions for a unit step.
    pub fn zi(&self) -> &[[f64; 2]] {
        &self.zi
    }
    /// The default pad length at each end: scipy `sosfiltfilt`'s
    /// `3 * (2*n_sections + 1 − min(#(b2 == 0), #(a2 == 0)))`; 9 for [`LowPass::winter`].
    pub fn padlen(&self) -> usize {
        self.padlen
    }
    /// Order of one pass (0 for [`LowPass::from_sections`]).
    pub fn order(&self) -> usize {
        self.order
    }
    /// Requested cutoff in Hz (the effective two-pass −3 dB point for [`LowPass::winter`]).
    pub fn cutoff_hz(&self) -> f64 {
        self.cutoff_hz
    }
    /// Cutoff used in the design in Hz (raised by Winter's correction for
    /// [`LowPass::winter`]).
    pub fn design_cutoff_hz(&self) -> f64 {
        self.design_cutoff_hz
    }
    /// Sampling rate in Hz.
    pub fn rate_hz(&self) -> f64 {
        self.rate_hz
    }

    /// Filters `x` forward and backward; see [`LowPass::filtfilt_into`].
    pub fn filtfilt(&self, x: &[f64]) -> Vec<f64> {
        let mut out = vec![f64::NAN; x.len()];
        let mut scratch = Scratch::new();
        self.filtfilt_into(x, &mut out, &mut scratch);
        out
    }

    /// Filters `x` forward and backward into `out`, NaN-aware and without allocation once
    /// `scratch` is large enough.
    ///
    /// Non-finite samples (NaN, ±∞) are gaps: `out` is NaN there, and every maximal run of
    /// finite samples is filtered on its own, as a separate signal, with scipy `sosfiltfilt`'s
    /// end handling (odd extension of [`LowPass::padlen`] samples, initial conditions
    /// `sosfilt_zi` scaled by the first sample of each pass). A run of `len ≤ padlen` samples is
    /// filtered with the reduced pad length `len − 1` (scipy's largest allowed), and counted in
    /// [`FilterSummary::reduced_padding_runs`]; a 1-sample run is returned unchanged up to
    /// rounding (the steady state of a constant).
    ///
    /// If `out.len() != x.len()`, only the common prefix is filtered and any remaining `out`
    /// samples are set to NaN ([`FilterSummary::length_mismatch`]). Finite input gives finite
    /// output unless values are so large (≳ 1e306) that the odd extension overflows.
    pub fn filtfilt_into(
        &self,
        x: &[f64],
        out: &mut [f64],
        scratch: &mut Scratch,
    ) -> FilterSummary {
        let n = x.len().min(out.len());
        let mut summary = FilterSummary {
            length_mismatch: x.len() != out.len(),
            ..FilterSummary::default()
        };
        let (x, rest) = (&x[..n], &mut out[n..]);
        rest.fill(f64::NAN);
        let out = &mut out[..n];
        let mut i = 0;
        while i < n {
            if !x[i].is_finite() {
                out[i] = f64::NAN;
                summary.nonfinite_samples += 1;
                i += 1;
                continue;
            }
            let start = i;
            // Scan the run and copy it behind room for the left pad in one sweep.
            let buf = &mut scratch.buf;
            buf.clear();
            buf.resize(self.padlen, 0.0);
            i = scan_copy(x, i, x[start], buf);
            summary.runs += 1;
            if i - start <= self.padlen {
                summary.reduced_padding_runs += 1;
            }
            self.filter_run(&x[start..i], &mut out[start..i], scratch);
        }
        summary
    }

    /// The finite runs of `x` that [`LowPass::filtfilt_into`] filters with reduced padding
    /// (`len ≤ padlen`), for warnings that name the frames.
    pub fn reduced_padding_runs(&self, x: &[f64]) -> Vec<Run> {
        finite_runs(x)
            .into_iter()
            .filter(|r| r.len <= self.padlen)
            .collect()
    }

    /// The same filter computed strictly sample by sample in scipy's operation order
    /// (transposed direct form II, section by section), without the chunked fast path that
    /// [`LowPass::filtfilt_into`] uses for runs of 4608 padded samples or more. Slower; kept as
    /// the reference the fast path is tested against (they agree to ≤ 1.4e-13 of the signal
    /// scale for the Winter filters and ~3e-12 for ill-conditioned designs such as order 4 at
    /// fc/fs = 0.002: rounding, of the same order as scipy's own).
    pub fn filtfilt_direct(&self, x: &[f64]) -> Vec<f64> {
        let mut out = vec![f64::NAN; x.len()];
        let mut scratch = Scratch::new();
        for run in finite_runs(x) {
            let r = &x[run.start..run.start + run.len];
            let o = &mut out[run.start..run.start + run.len];
            self.filter_run_direct(r, o, &mut scratch);
        }
        out
    }

    /// Builds the odd extension of `r` into `scratch.buf`; returns the pad length.
    fn extend(&self, r: &[f64], scratch: &mut Scratch) -> usize {
        odd_extension(r, self.padlen, &mut scratch.buf)
    }

    /// One finite run (`r` non-empty, all finite), already copied into `scratch.buf` after
    /// `padlen` placeholder samples.
    fn filter_run(&self, r: &[f64], o: &mut [f64], scratch: &mut Scratch) {
        let m = r.len();
        if m <= self.padlen || m + 2 * self.padlen < FAST_MIN {
            return self.filter_run_direct(r, o, scratch);
        }
        let pad = self.padlen;
        let offset = r[0];
        let Scratch { buf, tmp } = scratch;
        // `buf[pad..pad + m]` holds `r − offset` (see `scan_copy`).
        let (first, last) = (buf[pad], buf[pad + m - 1]);
        for i in 0..pad {
            buf[i] = 2.0 * first - buf[2 * pad - i];
        }
        for j in 0..pad {
            let v = 2.0 * last - buf[pad + m - 2 - j];
            buf.push(v);
        }
        let len = buf.len();
        if tmp.len() < len {
            tmp.resize(len, 0.0);
        }
        let (mut src, mut dst) = (&mut buf[..], &mut tmp[..len]);
        let x0 = src[0];
        for ((s, zi), h) in self.sections.iter().zip(&self.zi).zip(&self.homogeneous) {
            pass_chunked::<false>(s, h, [zi[0] * x0, zi[1] * x0], src, dst);
            std::mem::swap(&mut src, &mut dst);
        }
        let y0 = src[len - 1];
        for (k, ((s, zi), h)) in self
            .sections
            .iter()
            .zip(&self.zi)
            .zip(&self.homogeneous)
            .enumerate()
        {
            let z = [zi[0] * y0, zi[1] * y0];
            if k == 0 {
                pass_chunked::<true>(s, h, z, src, dst);
            } else {
                pass_chunked::<false>(s, h, z, src, dst);
            }
            std::mem::swap(&mut src, &mut dst);
        }
        for (v, w) in o.iter_mut().zip(src[..len - pad].iter().rev()) {
            *v = *w + offset;
        }
        debug_assert_eq!(o.len(), m);
    }

    /// One finite run, sample by sample in scipy's order.
    fn filter_run_direct(&self, r: &[f64], o: &mut [f64], scratch: &mut Scratch) {
        let m = r.len();
        let pad = self.extend(r, scratch);
        let buf = &mut scratch.buf;
        let x0 = buf[0];
        for (s, zi) in self.sections.iter().zip(&self.zi) {
            pass_forward(s, [zi[0] * x0, zi[1] * x0], buf);
        }
        let y0 = buf[buf.len() - 1];
        for (s, zi) in self.sections.iter().zip(&self.zi) {
            pass_backward(s, [zi[0] * y0, zi[1] * y0], buf);
        }
        o.copy_from_slice(&buf[pad..pad + m]);
    }
}

/// scipy's odd extension of the non-empty run `r` by `padlen` samples at each end (fewer for
/// a run of `padlen` samples or less), written into `buf`; returns the pad length used.
fn odd_extension(r: &[f64], padlen: usize, buf: &mut Vec<f64>) -> usize {
    let m = r.len();
    let pad = padlen.min(m - 1);
    buf.clear();
    let (first, last) = (r[0], r[m - 1]);
    buf.extend((0..pad).map(|i| 2.0 * first - r[pad - i]));
    buf.extend_from_slice(r);
    buf.extend((0..pad).map(|j| 2.0 * last - r[m - 2 - j]));
    pad
}

/// Filters per group of [`RESIDUAL_LANES`] in lockstep, as in [`residual_sums`].
pub(crate) const RESIDUAL_LANES: usize = 4;

/// The sums of squared residuals `Σ (x − filtfilt(x))²` of one finite signal for several
/// single-section filters of one pad length, or `None` where [`LowPass::filtfilt_into`] would
/// not take its sample-by-sample path (gaps, several sections, other pad lengths, or a run
/// long enough for the chunked path).
///
/// Bit-identical to running [`LowPass::filtfilt_into`] per filter and summing in sample
/// order: each lane performs `filter_run_direct`'s operations in its order, but
/// [`RESIDUAL_LANES`] filters run side by side, so the recursions (one dependency chain
/// each) share the odd extension and vectorise across filters. Winter's residual analysis
/// runs some 40 cutoffs over each marker coordinate; this is most of its cost.
pub(crate) fn residual_sums(
    filters: &[LowPass],
    x: &[f64],
    ext: &mut Vec<f64>,
    lanes: &mut Vec<[f64; RESIDUAL_LANES]>,
) -> Option<Vec<f64>> {
    let first = filters.first()?;
    let m = x.len();
    let padlen = first.padlen;
    if m == 0
        || !(m <= padlen || m + 2 * padlen < FAST_MIN)
        || filters
            .iter()
            .any(|f| f.sections.len() != 1 || f.padlen != padlen)
        || !crate::all_finite(x)
    {
        return None;
    }
    let pad = odd_extension(x, padlen, ext);
    let len = ext.len();
    lanes.clear();
    lanes.resize(len, [0.0; RESIDUAL_LANES]);
    let mut sums = Vec::with_capacity(filters.len());
    for group in filters.chunks(RESIDUAL_LANES) {
        // Short last group: repeat its last filter in the spare lanes (results dropped).
        let f = |l: usize| &group[l.min(group.len() - 1)];
        let c: [[f64; 6]; RESIDUAL_LANES] = std::array::from_fn(|l| f(l).sections[0]);
        let zi: [[f64; 2]; RESIDUAL_LANES] = std::array::from_fn(|l| f(l).zi[0]);
        let coef = |j: usize| -> [f64; RESIDUAL_LANES] { std::array::from_fn(|l| c[l][j]) };
        let (b0, b1, b2, a1, a2) = (coef(0), coef(1), coef(2), coef(4), coef(5));
        // Forward (transposed direct form II, `pass_forward`), from zi · x_ext[0].
        let x0 = ext[0];
        let mut z0: [f64; RESIDUAL_LANES] = std::array::from_fn(|l| zi[l][0] * x0);
        let mut z1: [f64; RESIDUAL_LANES] = std::array::from_fn(|l| zi[l][1] * x0);
        for (v, out) in ext.iter().zip(lanes.iter_mut()) {
            let x = *v;
            for l in 0..RESIDUAL_LANES {
                let y = b0[l] * x + z0[l];
                z0[l] = b1[l] * x - a1[l] * y + z1[l];
                z1[l] = b2[l] * x - a2[l] * y;
                out[l] = y;
            }
        }
        // Backward (`pass_backward`), from zi · y[last].
        let y0 = lanes[len - 1];
        let mut z0: [f64; RESIDUAL_LANES] = std::array::from_fn(|l| zi[l][0] * y0[l]);
        let mut z1: [f64; RESIDUAL_LANES] = std::array::from_fn(|l| zi[l][1] * y0[l]);
        for v in lanes.iter_mut().rev() {
            for l in 0..RESIDUAL_LANES {
                let x = v[l];
                let y = b0[l] * x + z0[l];
                z0[l] = b1[l] * x - a1[l] * y + z1[l];
                z1[l] = b2[l] * x - a2[l] * y;
                v[l] = y;
            }
        }
        let mut ss = [0.0; RESIDUAL_LANES];
        for (a, y) in x.iter().zip(&lanes[pad..pad + m]) {
            for l in 0..RESIDUAL_LANES {
                ss[l] += (a - y[l]) * (a - y[l]);
            }
        }
        sums.extend_from_slice(&ss[..group.len()]);
    }
    Some(sums)
}

/// Appends the run of finite samples of `x` starting at `i`, minus `offset`, to `buf` and
/// returns its end (exclusive); checks blocks without early exit so that the check
/// vectorises.
///
/// The fast path filters `x − x[start]` and adds `x[start]` back (exact in exact arithmetic:
/// the DC gain is 1, the odd extension and the steady-state initial conditions commute with
/// an offset). Its rounding errors then scale with the signal's excursion rather than with a
/// large offset (marker coordinates in mm, a force sensor's bias).
fn scan_copy(x: &[f64], mut i: usize, offset: f64, buf: &mut Vec<f64>) -> usize {
    const BLOCK: usize = 64;
    while let Some(block) = x.get(i..i + BLOCK) {
        if !block.iter().fold(true, |a, v| a & v.is_finite()) {
            break;
        }
        buf.extend(block.iter().map(|v| v - offset));
        i += BLOCK;
    }
    while i < x.len() && x[i].is_finite() {
        buf.push(x[i] - offset);
        i += 1;
    }
    i
}

/// Lanes of the chunked fast path.
const LANES: usize = 8;
/// Chunk length of the chunked fast path.
const CHUNK: usize = 512;
/// Shortest padded run that takes the fast path (one chunk + one group of lanes).
const FAST_MIN: usize = (LANES + 1) * CHUNK;
/// The fast path neglects homogeneous-response terms below this (relative to the signal).
const NEGLIGIBLE: f64 = 1e-18;

/// Responses of `y[n] = −a1·y[n−1] − a2·y[n−2]` to `y[−1] = 1` and to `y[−2] = 1`, over one
/// chunk, cut after the last sample where `|h1| + |h2| ≥ NEGLIGIBLE`.
fn homogeneous_tables(s: &[f64; 6]) -> (Vec<f64>, Vec<f64>) {
    let (a1, a2) = (s[4], s[5]);
    let mut h1 = Vec::with_capacity(CHUNK);
    let mut h2 = Vec::with_capacity(CHUNK);
    let (mut p1, mut p2) = (1.0, 0.0); // y[j-1], y[j-2] for h1
    let (mut q1, mut q2) = (0.0, 1.0); // for h2
    for _ in 0..CHUNK {
        let mut y = -a1 * p1 - a2 * p2;
        let mut z = -a1 * q1 - a2 * q2;
        if y.abs() < 1e-300 {
            y = 0.0;
        }
        if z.abs() < 1e-300 {
            z = 0.0;
        }
        h1.push(y);
        h2.push(z);
        (p2, p1) = (p1, y);
        (q2, q1) = (q1, z);
    }
    let keep = (0..CHUNK)
        .rev()
        .find(|&j| h1[j].abs() + h2[j].abs() >= NEGLIGIBLE)
        .map_or(0, |j| j + 1);
    // Level-and-difference form: h1·s1 + h2·s2 = (h1 + h2)·s1 + h2·(s2 − s1). With poles
    // near z = 1, h1 and h2 are large and of opposite sign while h1 + h2 is O(1) and
    // s2 − s1 is small, so this avoids a cancellation.
    let mut g: Vec<f64> = h1.iter().zip(&h2).map(|(a, b)| a + b).collect();
    g.truncate(keep);
    h2.truncate(keep);
    (g, h2)
}

/// One section over `x` into `y` (same length ≥ FAST_MIN), from DF2T state `z`; with
/// `REV` the input is read back to front (`x[len − 1 − n]`), which folds the reversal of
/// the backward pass into the first backward section.
///
/// The first chunk runs sample by sample (transposed direct form II, scipy's order). For the
/// others, the feed-forward part `f[n] = b0·x[n] + b1·x[n−1] + b2·x[n−2]` is computed in one
/// vectorised sweep, then the recursion `y[n] = f[n] − a1·y[n−1] − a2·y[n−2]` runs from a
/// zero state, `LANES` chunks in lockstep (independent dependency chains, vectorised across
/// lanes), and each chunk is finally corrected with the homogeneous response to the true
/// state at the end of the previous chunk: exact in exact arithmetic (linearity), a few ulp
/// apart from the direct form in floating point.
fn pass_chunked<const REV: bool>(
    s: &[f64; 6],
    h: &(Vec<f64>, Vec<f64>),
    z: [f64; 2],
    x: &[f64],
    y: &mut [f64],
) {
    let n = x.len().min(y.len());
    let (x, y) = (&x[..n], &mut y[..n]);
    let [b0, b1, b2, _, a1, a2] = *s;
    // First chunk: exact state, sample by sample.
    {
        let [mut z0, mut z1] = z;
        for (k, yo) in y[..CHUNK].iter_mut().enumerate() {
            let xv = if REV { x[n - 1 - k] } else { x[k] };
            let yv = b0 * xv + z0;
            z0 = b1 * xv - a1 * yv + z1;
            z1 = b2 * xv - a2 * yv;
            *yo = yv;
        }
    }
    // The other chunks, a group of `LANES` chunks (or one chunk) at a time so that the group
    // stays in cache: feed-forward part, zero-state recursion, correction.
    let n_chunks = n.div_ceil(CHUNK);
    let full_chunks = n / CHUNK;
    let (h1, h2) = (&h.0, &h.1);
    let (mut s1, mut s2) = (y[CHUNK - 1], y[CHUNK - 2]);
    let mut c = 1;
    while c < n_chunks {
        let g = if c + LANES <= full_chunks { LANES } else { 1 };
        let start = c * CHUNK;
        let end = ((c + g) * CHUNK).min(n);
        feed_forward::<REV>([b0, b1, b2], x, y, start, end);
        if g == LANES {
            lockstep(a1, a2, &mut y[start..end]);
        } else {
            let (mut y1, mut y2) = (0.0, 0.0);
            for v in &mut y[start..end] {
                let yv = (*v - a2 * y2) - a1 * y1;
                *v = yv;
                (y2, y1) = (y1, yv);
            }
        }
        for seg in y[start..end].chunks_mut(CHUNK) {
            let d = s2 - s1;
            for ((v, p), q) in seg.iter_mut().zip(h1).zip(h2) {
                *v += p * s1 + q * d;
            }
            if seg.len() >= 2 {
                (s1, s2) = (seg[seg.len() - 1], seg[seg.len() - 2]);
            }
        }
        c += g;
    }
}

/// `y[k] = b0·u[k] + b1·u[k−1] + b2·u[k−2]` for `k` in `start..end` (`start ≥ 2`), where
/// `u[k] = x[k]`, or `x[n − 1 − k]` with `REV`.
#[inline]
fn feed_forward<const REV: bool>(b: [f64; 3], x: &[f64], y: &mut [f64], start: usize, end: usize) {
    let [b0, b1, b2] = b;
    let n = x.len();
    let out = &mut y[start..end];
    // Butterworth low-pass sections have b0 == b2 ([g, 2g, g]): one multiplication less.
    let symmetric = b0 == b2;
    if REV {
        let it = x[n - end..n - start]
            .iter()
            .rev()
            .zip(x[n - end + 1..n - start + 1].iter().rev())
            .zip(x[n - end + 2..n - start + 2].iter().rev());
        if symmetric {
            for (yo, ((x0, x1), x2)) in out.iter_mut().zip(it) {
                *yo = b0 * (x0 + x2) + b1 * x1;
            }
        } else {
            for (yo, ((x0, x1), x2)) in out.iter_mut().zip(it) {
                *yo = b0 * x0 + b1 * x1 + b2 * x2;
            }
        }
    } else {
        let it = x[start..end]
            .iter()
            .zip(&x[start - 1..end - 1])
            .zip(&x[start - 2..end - 2]);
        if symmetric {
            for (yo, ((x0, x1), x2)) in out.iter_mut().zip(it) {
                *yo = b0 * (x0 + x2) + b1 * x1;
            }
        } else {
            for (yo, ((x0, x1), x2)) in out.iter_mut().zip(it) {
                *yo = b0 * x0 + b1 * x1 + b2 * x2;
            }
        }
    }
}

/// `LANES` consecutive chunks of `y` (exactly `LANES * CHUNK` samples) holding `f`: the
/// all-pole recursion from a zero state, in place, in lockstep.
#[inline]
fn lockstep(a1: f64, a2: f64, y: &mut [f64]) {
    let Some(yb) = y.get_mut(..LANES * CHUNK) else {
        return;
    };
    let mut y1 = [0.0; LANES];
    let mut y2 = [0.0; LANES];
    for j in 0..CHUNK {
        let mut yv = [0.0; LANES];
        for l in 0..LANES {
            yv[l] = (yb[l * CHUNK + j] - a2 * y2[l]) - a1 * y1[l];
        }
        for l in 0..LANES {
            yb[l * CHUNK + j] = yv[l];
        }
        y2 = y1;
        y1 = yv;
    }
}

/// One section, transposed direct form II, in scipy's operation order.
#[inline]
fn pass_forward(s: &[f64; 6], z: [f64; 2], buf: &mut [f64]) {
    let [b0, b1, b2, _, a1, a2] = *s;
    let [mut z0, mut z1] = z;
    for v in buf.iter_mut() {
        let x = *v;
        let y = b0 * x + z0;
        z0 = b1 * x - a1 * y + z1;
        z1 = b2 * x - a2 * y;
        *v = y;
    }
}

#[inline]
fn pass_backward(s: &[f64; 6], z: [f64; 2], buf: &mut [f64]) {
    let [b0, b1, b2, _, a1, a2] = *s;
    let [mut z0, mut z1] = z;
    for v in buf.iter_mut().rev() {
        let x = *v;
        let y = b0 * x + z0;
        z0 = b1 * x - a1 * y + z1;
        z1 = b2 * x - a2 * y;
        *v = y;
    }
}

/// scipy `sosfilt_zi` and `sosfiltfilt`'s default pad length.
fn zi_and_padlen(sections: &[[f64; 6]]) -> Result<(Vec<[f64; 2]>, usize), SignalError> {
    let mut zi = Vec::with_capacity(sections.len());
    let mut scale = 1.0;
    for s in sections {
        let [b0, b1, b2, _, a1, a2] = *s;
        // lfilter_zi: solve (I − Aᵀ) zi = B with A the companion matrix of a.
        let m = [[1.0 + a1, -1.0], [a2, 1.0]];
        let rhs = [b1 - a1 * b0, b2 - a2 * b0];
        let z = solve2(m, rhs).ok_or(SignalError::InvalidSections(
            "section has no steady state (1 + a1 + a2 == 0)",
        ))?;
        zi.push([scale * z[0], scale * z[1]]);
        let gain = (b0 + b1 + b2) / (1.0 + a1 + a2);
        if !gain.is_finite() {
            return Err(SignalError::InvalidSections("infinite DC gain"));
        }
        scale *= gain;
    }
    let zb = sections.iter().filter(|s| s[2] == 0.0).count();
    let za = sections.iter().filter(|s| s[5] == 0.0).count();
    let ntaps = 2 * sections.len() + 1 - zb.min(za);
    Ok((zi, 3 * ntaps))
}

/// 2×2 solve by LU with partial pivoting (as LAPACK `gesv`).
fn solve2(m: [[f64; 2]; 2], b: [f64; 2]) -> Option<[f64; 2]> {
    let (m, b) = if m[0][0].abs() >= m[1][0].abs() {
        (m, b)
    } else {
        ([m[1], m[0]], [b[1], b[0]])
    };
    if m[0][0] == 0.0 {
        return None;
    }
    let l = m[1][0] * (1.0 / m[0][0]);
    let u11 = m[1][1] - l * m[0][1];
    if u11 == 0.0 || !u11.is_finite() {
        return None;
    }
    let y1 = b[1] - l * b[0];
    let x1 = y1 / u11;
    let x0 = (b[0] - x1 * m[0][1]) / m[0][0];
    let r = [x0, x1];
    r.iter().all(|v| v.is_finite()).then_some(r)
}
