//! Monte Carlo uncertainty bands of a trial's joint loads (`armdyn analyze --uncertainty N`,
//! `[uncertainty]` in the subject file; docs/conventions.md §5.2).
//!
//! Each draw re-runs the analysis of the trial with its inputs drawn over four sources:
//! - **BSP**: one table drawn uniformly from [`UncertaintyConfig::bsp_tables`] (de Leva 1996,
//!   Zatsiorsky–Seluyanov scaled, Dumas et al. 2007 by default), applied to the drawn segment
//!   lengths; explicit `[segments.*]` values stay as given (they were measured);
//! - **joint centres**: GH, EJC and WJC each displaced in the static trial by an isotropic
//!   Gaussian (SD per axis [`UncertaintyConfig::gh_sd_mm`], …); the anatomical frames and lengths
//!   are rebuilt from the displaced centres exactly as calibration builds them;
//! - **marker noise**: white Gaussian noise added to every coordinate of every tracking marker
//!   of a segment, its SD from that segment's measured unfiltered fit residual (the median RMS
//!   over the trial, `σ = rms·√(m / (3m − 6))` for `m` markers: the rigid fit leaves `3m − 6` of
//!   the `3m` coordinates' degrees of freedom in the residual);
//! - **cutoff**: the low-pass cutoff drawn uniformly within ± [`UncertaintyConfig::cutoff_half_width_hz`]
//!   of the chosen one (markers and sensor alike).
//!
//! **Re-use.** The joint-centre draws never re-track: a calibration changed by the rigid
//! transform `ΔT` of an anatomical frame gives, by the equivariance of the least-squares rigid
//! fit, the tracked pose `T·ΔT` — so the nominal poses are post-multiplied. The BSP draws re-use
//! the poses too; only marker-noise and cutoff draws re-track.
//!
//! **Percentiles.** Type 7 (linear interpolation between order statistics, numpy's default).
//! Memory stays bounded without approximation: the 2.5 % and 97.5 % points of `N` draws need
//! only the `⌊0.025 (N − 1)⌋ + 2` smallest and largest values of each (frame, column) cell, which
//! [`TailQuantiles`] keeps (52 values per cell for `N` = 1 000: 22 MB for a 15 s, 100 Hz trial
//! of one arm's 36 load columns, against 430 MB for all draws in f64). Draws run in parallel
//! in chunks and are merged in draw order, so a seed gives the same bands on any thread count.
//!
//! **Which source dominates.** One-at-a-time draws: [`UncertaintyConfig::decomposition_draws`]
//! more draws per source with only that source varied; per joint, each source's variance of the
//! anatomical moment (and force) components, summed over the three components and averaged over
//! the frames, and the largest named.

use super::calibration::SubjectModel;
use super::external_load::AnalogChannels;
use super::trial::TrialOptions;
use super::{AnalyzeError, crop_margin};
use crate::kinematics::frames::{self, AnatomicalFrame, mid};
use crate::kinematics::markers::MarkerData;
use crate::kinematics::tracking::{SegmentTrack, TrialPoses, track};
use crate::model::{ArmParameters, Joint, Side};
use crate::subject::ConfigError;
use armdyn_bsp::Table;
use nalgebra::{Matrix3, Vector3};
use rand::rngs::ChaCha8Rng;
use rand::{RngExt, SeedableRng};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::Path;

pub use crate::config::UncertaintyConfig;

/// The most draws accepted (a typo's 10⁹ would run for days).
pub const MAX_DRAWS: usize = 1_000_000;

impl UncertaintyConfig {
    /// Checks the values (`file` names the subject file in errors).
    pub fn validate(&self, file: &Path) -> Result<(), ConfigError> {
        let key = |k: &str| format!("uncertainty.{k}");
        if self.draws > MAX_DRAWS {
            return Err(ConfigError::new(
                file,
                key("draws"),
                format!("{} draws: at most {MAX_DRAWS}", self.draws),
            ));
        }
        for (k, v) in [
            ("gh_sd_mm", self.gh_sd_mm),
            ("ejc_sd_mm", self.ejc_sd_mm),
            ("wjc_sd_mm", self.wjc_sd_mm),
        ] {
            if !(v.is_finite() && (0.0..=100.0).contains(&v)) {
                return Err(ConfigError::new(
                    file,
                    key(k),
                    format!("{v} mm: an SD is finite, 0–100 mm"),
                ));
            }
        }
        let w = self.cutoff_half_width_hz;
        if !(w.is_finite() && w >= 0.0) {
            return Err(ConfigError::new(
                file,
                key("cutoff_half_width_hz"),
                format!("{w} Hz: a half-width is finite and ≥ 0"),
            ));
        }
        if self.decomposition_draws.is_some_and(|d| d > MAX_DRAWS) {
            return Err(ConfigError::new(
                file,
                key("decomposition_draws"),
                format!("at most {MAX_DRAWS}"),
            ));
        }
        Ok(())
    }

    /// The one-at-a-time draws per source.
    pub fn decomposition(&self) -> usize {
        self.decomposition_draws
            .unwrap_or_else(|| (self.draws / 5).max(20).min(self.draws.max(20)))
    }
}

/// A source of uncertainty.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Source {
    /// The body segment parameter table.
    Bsp,
    /// The joint centres' locations.
    JointCentres,
    /// Marker noise at the tracking residual.
    MarkerNoise,
    /// The low-pass cutoff.
    Cutoff,
}

impl Source {
    /// Every source, in the order of the summary.
    pub const ALL: [Source; 4] = [
        Source::Bsp,
        Source::JointCentres,
        Source::MarkerNoise,
        Source::Cutoff,
    ];

    /// Its name in the JSON.
    pub fn name(self) -> &'static str {
        match self {
            Source::Bsp => "bsp",
            Source::JointCentres => "joint-centres",
            Source::MarkerNoise => "marker-noise",
            Source::Cutoff => "cutoff",
        }
    }
}

/// Exact type-7 percentiles of a stream of values from the values' tails only: keeps the
/// `k` smallest and `k` largest values (`k` = [`TailQuantiles::tail_len`]).
#[derive(Debug, Clone)]
pub struct TailQuantiles {
    k: usize,
    low: Vec<f64>,
    high: Vec<f64>,
    count: usize,
    sum: f64,
}

impl TailQuantiles {
    /// The tail length that gives the `p` and `1 − p` percentiles of up to `n` values exactly
    /// (`⌊p (n − 1)⌋ + 2`, at most `n`).
    pub fn tail_len(n: usize, p: f64) -> usize {
        let p = p.min(1.0 - p);
        ((p * n.saturating_sub(1) as f64).floor() as usize + 2).min(n.max(1))
    }

    /// For up to `n` values and the percentiles `p`, `1 − p`.
    pub fn new(n: usize, p: f64) -> Self {
        let k = Self::tail_len(n, p);
        TailQuantiles {
            k,
            low: Vec::with_capacity(k),
            high: Vec::with_capacity(k),
            count: 0,
            sum: 0.0,
        }
    }

    /// Adds a value (a non-finite one is not counted).
    pub fn push(&mut self, v: f64) {
        tail_push(self.k, &mut self.low, &mut self.high, v);
        if v.is_finite() {
            self.count += 1;
            self.sum += v;
        }
    }

    /// The finite values pushed.
    pub fn count(&self) -> usize {
        self.count
    }

    /// Their mean (NaN for none).
    pub fn mean(&self) -> f64 {
        if self.count == 0 {
            f64::NAN
        } else {
            self.sum / self.count as f64
        }
    }

    /// The type-7 `q` percentile (`q` within the tails kept; NaN for no values).
    pub fn quantile(&self, q: f64) -> f64 {
        tail_quantile(&self.low, &self.high, self.count, q)
    }
}

/// Inserts `v` into the ascending `low` (the `k` smallest) and descending `high` (the `k`
/// largest) tails.
fn tail_push(k: usize, low: &mut Vec<f64>, high: &mut Vec<f64>, v: f64) {
    let (mut nl, mut nh) = (low.len(), high.len());
    low.resize(k, f64::NAN);
    high.resize(k, f64::NAN);
    tail_insert(low, &mut nl, v, |a, b| a < b);
    tail_insert(high, &mut nh, v, |a, b| a > b);
    low.truncate(nl);
    high.truncate(nh);
}

/// Inserts finite `v` into `tail[..*len]`, kept ordered by `before`, of capacity `tail.len()`.
fn tail_insert(tail: &mut [f64], len: &mut usize, v: f64, before: impl Fn(f64, f64) -> bool) {
    if !v.is_finite() {
        return;
    }
    let k = tail.len();
    if *len == k && !before(v, tail[k - 1]) {
        return;
    }
    let mut i = (*len).min(k - 1);
    // Shift the values after `v` one place on (the last falls off when full).
    while i > 0 && before(v, tail[i - 1]) {
        tail[i] = tail[i - 1];
        i -= 1;
    }
    tail[i] = v;
    *len = (*len + 1).min(k);
}

/// The type-7 `q` percentile of `n` values whose `k` smallest are `low` (ascending) and `k`
/// largest `high` (descending).
fn tail_quantile(low: &[f64], high: &[f64], n: usize, q: f64) -> f64 {
    if n == 0 {
        return f64::NAN;
    }
    let h = q * (n - 1) as f64;
    let i = h.floor() as usize;
    let f = h - i as f64;
    let j = (i + 1).min(n - 1);
    // Order statistic r (ascending): from the low tail, or from the high tail counted down.
    let stat = |r: usize| -> f64 {
        if r < low.len() {
            low[r]
        } else if n - 1 - r < high.len() {
            high[n - 1 - r]
        } else {
            f64::NAN
        }
    };
    let (a, b) = (stat(i), stat(j));
    if f == 0.0 { a } else { a + f * (b - a) }
}

/// The type-7 `q` percentile of ascending `sorted` (the reference [`TailQuantiles`] matches).
pub fn percentile_sorted(sorted: &[f64], q: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    let h = q * (sorted.len() - 1) as f64;
    let i = h.floor() as usize;
    let j = (i + 1).min(sorted.len() - 1);
    let f = h - i as f64;
    if f == 0.0 {
        sorted[i]
    } else {
        sorted[i] + f * (sorted[j] - sorted[i])
    }
}

/// The lower and upper percentiles of the bands.
pub const BAND: (f64, f64) = (0.025, 0.975);

/// The fewest draws whose band is given as the [`BAND`] percentiles: with fewer, the 2.5 %
/// point of the draws rests on one or two of them, so the band is their minimum to maximum
/// (and is labelled so). The one rule for every band armdyn draws (`analyze --uncertainty`,
/// the study's bands, the pages).
pub const QUANTILE_DRAWS: usize = 100;

/// The quantiles a band of `draws` draws spans: [`BAND`], or 0–1 (min–max) below
/// [`QUANTILE_DRAWS`].
pub fn band_quantiles(draws: usize) -> (f64, f64) {
    if draws >= QUANTILE_DRAWS {
        BAND
    } else {
        (0.0, 1.0)
    }
}

/// What a band of `draws` draws spans, in words: `2.5–97.5 %` or `min–max`.
pub fn band_name(draws: usize) -> &'static str {
    if draws >= QUANTILE_DRAWS {
        "2.5–97.5 %"
    } else {
        "min–max"
    }
}

/// One joint's spread per source (one-at-a-time draws).
#[derive(Debug, Clone, Serialize)]
pub struct JointSources {
    /// The arm.
    pub side: Side,
    /// The joint.
    pub joint: String,
    /// Per source, the RMS over frames of the SD of the anatomical moment (the root of the
    /// variance summed over fe, aa, rot), N·m.
    pub moment_sd_nm: BTreeMap<String, f64>,
    /// The same for the anatomical force, N.
    pub force_sd_n: BTreeMap<String, f64>,
    /// The source with the largest moment variance.
    pub dominant_moment: String,
    /// The source with the largest force variance.
    pub dominant_force: String,
    /// The same measure of the moment from the draws of all sources together, N·m (near the
    /// root of the summed variances when the sources act independently).
    pub moment_sd_all_nm: f64,
}

/// One load column's band.
#[derive(Debug, Clone, Serialize)]
pub struct ColumnBand {
    /// The load column (as in `<trial>.csv`).
    pub column: String,
    /// The widest band (97.5 % − 2.5 %) over the frames.
    pub max_width: Option<f64>,
    /// The mean width over the frames.
    pub mean_width: Option<f64>,
    /// The fewest draws with a finite value at a frame where the nominal value is finite.
    pub min_finite_draws: usize,
}

/// How the draws were made, and what they found (`<trial>_mc.json`).
#[derive(Debug, Clone, Serialize)]
pub struct UncertaintySummary {
    /// The trial.
    pub trial: String,
    /// Draws of all sources together.
    pub draws: usize,
    /// The seed.
    pub seed: u64,
    /// One-at-a-time draws per source.
    pub decomposition_draws: usize,
    /// The BSP tables drawn from.
    pub bsp_tables: Vec<String>,
    /// Joint-centre SDs per lab axis, mm: GH, EJC, WJC.
    pub joint_centre_sd_mm: [f64; 3],
    /// Per segment (`r upper arm`), the marker noise SD added per coordinate, mm.
    pub marker_noise_sd_mm: BTreeMap<String, f64>,
    /// The cutoffs drawn from (uniform), Hz; `None` without filtering.
    pub cutoff_range_hz: Option<[f64; 2]>,
    /// The percentile method.
    pub percentiles: String,
    /// The sources that were varied.
    pub sources: Vec<Source>,
    /// Per load column, its band.
    pub columns: Vec<ColumnBand>,
    /// Per joint, which source dominates.
    pub joints: Vec<JointSources>,
    /// What could not be drawn as asked, and bands over fewer draws than asked.
    pub warnings: Vec<crate::warning::Warning>,
}

/// A trial's bands: per frame and load column, the mean and the 2.5 / 97.5 % bounds.
#[derive(Debug, Clone)]
pub struct UncertaintyResult {
    /// The load columns (every arm's [`crate::output::load_columns`]).
    pub columns: Vec<String>,
    /// Frame times on the file's own clock (as the trial's table's `time_s`), s.
    pub time_s: Vec<f64>,
    /// Frame numbers as the file counts them (the trial's table's `frame`).
    pub frame: Vec<usize>,
    /// Mean per frame and column, `[k · columns + c]`.
    pub mean: Vec<f64>,
    /// 2.5 % bound, same layout.
    pub lo: Vec<f64>,
    /// 97.5 % bound, same layout.
    pub hi: Vec<f64>,
    /// The summary.
    pub summary: UncertaintySummary,
}

/// What drawn inputs differ from the nominal ones.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct Varied {
    bsp: bool,
    centres: bool,
    noise: bool,
    cutoff: bool,
}

impl Varied {
    fn only(s: Source) -> Self {
        Varied {
            bsp: s == Source::Bsp,
            centres: s == Source::JointCentres,
            noise: s == Source::MarkerNoise,
            cutoff: s == Source::Cutoff,
        }
    }
}

/// The static landmarks of one arm (right-equivalent space), rebuilt from its calibration.
#[derive(Debug, Clone, Copy)]
struct ArmLandmarks {
    gh: Vector3<f64>,
    el: Vector3<f64>,
    em: Vector3<f64>,
    rs: Vector3<f64>,
    us: Vector3<f64>,
    hand: Option<(Vector3<f64>, Vector3<f64>)>,
}

/// One trial prepared for Monte Carlo draws: everything the draws share. A study draws its
/// inputs for the whole cohort and evaluates each trial's draw with [`TrialDraws::loads`].
pub struct TrialDraws<'a> {
    model: &'a SubjectModel,
    markers: std::borrow::Cow<'a, MarkerData>,
    analogs: &'a AnalogChannels,
    options: &'a TrialOptions,
    keep: Option<(usize, usize)>,
    poses: Vec<TrialPoses>,
    landmarks: Vec<Option<ArmLandmarks>>,
    /// (marker index in `markers`, noise SD per coordinate, m).
    noise: Vec<(usize, f64)>,
    tables: Vec<Table>,
    cutoff: Option<(f64, f64)>,
    frames: usize,
    width: usize,
}

fn landmark(
    seg: &crate::kinematics::calibration::SegmentCalibration,
    n: &str,
) -> Option<Vector3<f64>> {
    let f = &seg.static_frame;
    seg.markers
        .iter()
        .zip(&seg.local)
        .find(|(m, _)| m.get(1..) == Some(n))
        .map(|(_, l)| f.rotation * l + f.origin)
}

/// The frame change `ΔT = F⁻¹·F'` (rotation, origin in `F`'s axes) from `f` to `g`.
fn delta(f: &AnatomicalFrame, g: &AnatomicalFrame) -> (Matrix3<f64>, Vector3<f64>) {
    (
        f.rotation.transpose() * g.rotation,
        f.rotation.transpose() * (g.origin - f.origin),
    )
}

/// `T·ΔT` for every frame of `t`.
fn moved(t: &SegmentTrack, d: &(Matrix3<f64>, Vector3<f64>)) -> SegmentTrack {
    SegmentTrack {
        kind: t.kind,
        rotation: t.rotation.iter().map(|r| r * d.0).collect(),
        origin: t
            .origin
            .iter()
            .zip(&t.rotation)
            .map(|(o, r)| o + r * d.1)
            .collect(),
        rms_m: t.rms_m.clone(),
        markers: t.markers.clone(),
        marker_residual_m: Vec::new(),
        reconstructed: t.reconstructed.clone(),
    }
}

/// Standard normal deviates, two at a time (Marsaglia's polar method: no trigonometry, one
/// logarithm per pair; Marsaglia & Bray 1964, SIAM Rev 6:260).
struct Normals {
    rng: ChaCha8Rng,
    spare: Option<f64>,
}

impl Normals {
    fn new(rng: ChaCha8Rng) -> Self {
        Normals { rng, spare: None }
    }

    fn next(&mut self) -> f64 {
        if let Some(z) = self.spare.take() {
            return z;
        }
        loop {
            let u = 2.0 * self.rng.random::<f64>() - 1.0;
            let v = 2.0 * self.rng.random::<f64>() - 1.0;
            let s = u * u + v * v;
            if s > 0.0 && s < 1.0 {
                let f = (-2.0 * s.ln() / s).sqrt();
                self.spare = Some(v * f);
                return u * f;
            }
        }
    }

    fn vector(&mut self, sd: f64) -> Vector3<f64> {
        Vector3::new(self.next(), self.next(), self.next()) * sd
    }

    fn uniform(&mut self) -> f64 {
        self.rng.random::<f64>()
    }
}

/// The draw's generator: the seed, the stream (0: all sources; 1–4: one source) and the draw.
fn generator(seed: u64, stream: u64, draw: u64) -> ChaCha8Rng {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(stream);
    rng.set_word_pos(u128::from(draw) << 40);
    rng
}

/// One draw's inputs, explicit (the default: the nominal analysis).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct DrawInputs {
    /// The BSP table (`None`: the subject's).
    pub table: Option<Table>,
    /// Per calibrated arm (in the model's order), the displacements of GH, EJC and WJC in the
    /// static trial, m (empty: none).
    pub centre_moves: Vec<[Vector3<f64>; 3]>,
    /// Where the cutoff lies in the trial's drawn range, 0 (its lower end) to 1 (`None`: the
    /// subject's cutoff).
    pub cutoff_fraction: Option<f64>,
}

/// Isotropic Gaussian displacements of the three joint centres of `arms` arms (SDs per lab
/// axis, mm, for GH, EJC, WJC), m.
fn centre_moves(rng: &mut Normals, arms: usize, sd_mm: [f64; 3]) -> Vec<[Vector3<f64>; 3]> {
    (0..arms)
        .map(|_| sd_mm.map(|s| rng.vector(s * 1e-3)))
        .collect()
}

/// Where a draw's deviates come from: a seed, a stream and the draw's index (ChaCha8; the
/// same key, the same deviates on any thread).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct DrawKey {
    /// The seed.
    pub seed: u64,
    /// The stream.
    pub stream: u64,
    /// The draw.
    pub draw: u64,
}

/// A source of deviates for drawing a study's inputs ([`DrawKey`]).
pub struct Deviates(Normals);

impl Deviates {
    /// The deviates of `key`.
    pub fn new(key: DrawKey) -> Self {
        Deviates(Normals::new(generator(key.seed, key.stream, key.draw)))
    }
    /// A uniform deviate in [0, 1).
    pub fn uniform(&mut self) -> f64 {
        self.0.uniform()
    }
    /// A uniform index below `n` (`n` > 0).
    pub fn index(&mut self, n: usize) -> usize {
        self.0.rng.random_range(0..n.max(1))
    }
    /// The joint centres' displacements of `arms` arms, SDs per lab axis in mm (GH, EJC, WJC).
    pub fn centre_moves(&mut self, arms: usize, sd_mm: [f64; 3]) -> Vec<[Vector3<f64>; 3]> {
        centre_moves(&mut self.0, arms, sd_mm)
    }
}

impl<'a> TrialDraws<'a> {
    /// Tracks the trial once (and once unfiltered, for its marker-noise SDs).
    pub fn new(
        model: &'a SubjectModel,
        markers: &'a MarkerData,
        analogs: &'a AnalogChannels,
        options: &'a TrialOptions,
        cfg: &UncertaintyConfig,
    ) -> Result<Self, AnalyzeError> {
        // The crop as `analyze_data` makes it: the part asked for and a margin.
        let (markers, keep) = match &options.crop {
            None => (std::borrow::Cow::Borrowed(markers), None),
            Some(crop) => {
                let tl = markers.timeline();
                let range = crop.range(&tl).map_err(|message| AnalyzeError::Crop {
                    file: markers.source.clone(),
                    message,
                })?;
                let margin = crop_margin(markers.rate_hz);
                let a = range.start.saturating_sub(margin);
                let b = (range.end + margin).min(tl.frames);
                let mut m = markers.clone();
                m.crop(a..b);
                (
                    std::borrow::Cow::Owned(m),
                    Some((range.start - a, range.len())),
                )
            }
        };
        let subject = &model.subject;
        let opts = subject.tracking();
        let mut poses = Vec::new();
        let mut landmarks = Vec::new();
        let mut noise: Vec<(usize, f64)> = Vec::new();
        for cal in &model.calibrations {
            poses.push(track(cal, &markers, &subject.labels, &opts)?);
            landmarks.push((|| {
                Some(ArmLandmarks {
                    gh: cal.upper_arm.static_frame.origin,
                    el: landmark(&cal.upper_arm, "EL")?,
                    em: landmark(&cal.upper_arm, "EM")?,
                    rs: landmark(&cal.forearm, "RS")?,
                    us: landmark(&cal.forearm, "US")?,
                    hand: cal
                        .hand
                        .as_ref()
                        .and_then(|h| Some((landmark(h, "MH2")?, landmark(h, "MH5")?))),
                })
            })());
            // The unfiltered fit residual of each segment: noise and skin motion as measured.
            let raw = crate::kinematics::tracking::TrackingOptions {
                lowpass_hz: 0.0,
                chain: None,
                ..opts.clone()
            };
            let raw_poses = track(cal, &markers, &subject.labels, &raw)?;
            for t in raw_poses.segments() {
                let mut r: Vec<f64> = t.rms_m.iter().copied().filter(|x| x.is_finite()).collect();
                if r.is_empty() || t.markers.len() < 3 {
                    continue;
                }
                let mid = r.len() / 2;
                let rms = *r.select_nth_unstable_by(mid, f64::total_cmp).1;
                let m = t.markers.len() as f64;
                let sd = rms * (m / (3.0 * m - 6.0)).sqrt();
                for name in &t.markers {
                    if let Some(i) = markers.find(name, &subject.labels)
                        && !noise.iter().any(|(j, _)| *j == i)
                    {
                        noise.push((i, sd));
                    }
                }
            }
        }
        let mut tables = cfg.bsp_tables.clone();
        tables.dedup();
        if tables.is_empty() {
            tables.push(subject.bsp);
        }
        let fc = subject.processing.lowpass_hz;
        let cutoff = (fc > 0.0 && cfg.cutoff_half_width_hz > 0.0).then(|| {
            let nyquist = 0.45 * markers.rate_hz;
            (
                (fc - cfg.cutoff_half_width_hz).max(0.5),
                (fc + cfg.cutoff_half_width_hz).min(nyquist),
            )
        });
        let frames = keep.map_or(markers.frame_count(), |(_, n)| n);
        let width = 36 * model.calibrations.len();
        Ok(TrialDraws {
            model,
            markers,
            analogs,
            options,
            keep,
            poses,
            landmarks,
            noise,
            tables,
            cutoff,
            frames,
            width,
        })
    }

    /// Frames of a draw (the kept frames of the trial).
    pub fn frames(&self) -> usize {
        self.frames
    }

    /// The load values of a draw of explicit inputs, `[k · 36·arms + 36·arm + c]` (`c` in
    /// [`crate::output::load_columns`] order); `noise`: the marker noise's deviates (`None`:
    /// no marker noise).
    pub fn loads(
        &self,
        inputs: &DrawInputs,
        noise: Option<DrawKey>,
    ) -> Result<Vec<f64>, AnalyzeError> {
        let mut n = noise.map(|k| Normals::new(generator(k.seed, k.stream, k.draw)));
        self.evaluate(inputs, n.as_mut())
    }

    /// The sources this trial can vary under `cfg`.
    pub fn sources(&self, cfg: &UncertaintyConfig) -> Vec<Source> {
        let mut out = Vec::new();
        if self.tables.len() > 1 || self.tables[0] != self.model.subject.bsp {
            out.push(Source::Bsp);
        }
        if cfg.gh_sd_mm + cfg.ejc_sd_mm + cfg.wjc_sd_mm > 0.0
            && self.landmarks.iter().all(Option::is_some)
        {
            out.push(Source::JointCentres);
        }
        if cfg.marker_noise && self.noise.iter().any(|n| n.1 > 0.0) {
            out.push(Source::MarkerNoise);
        }
        if self.cutoff.is_some() {
            out.push(Source::Cutoff);
        }
        out
    }

    /// One draw's load values, `[k · width + c]` over the kept frames: its inputs drawn from
    /// `rng` (the table, the centres' displacements, the cutoff, then the marker noise).
    fn draw(
        &self,
        cfg: &UncertaintyConfig,
        varied: Varied,
        rng: ChaCha8Rng,
    ) -> Result<Vec<f64>, AnalyzeError> {
        let mut rng = Normals::new(rng);
        let mut inputs = DrawInputs::default();
        if varied.bsp {
            inputs.table = Some(self.tables[rng.rng.random_range(0..self.tables.len())]);
        }
        if varied.centres {
            inputs.centre_moves = centre_moves(
                &mut rng,
                self.model.calibrations.len(),
                [cfg.gh_sd_mm, cfg.ejc_sd_mm, cfg.wjc_sd_mm],
            );
        }
        if varied.cutoff {
            inputs.cutoff_fraction = Some(rng.uniform());
        }
        self.evaluate(&inputs, varied.noise.then_some(&mut rng))
    }

    /// The loads of one draw of explicit inputs; `noise`: the marker noise's deviates.
    fn evaluate(
        &self,
        inputs: &DrawInputs,
        noise: Option<&mut Normals>,
    ) -> Result<Vec<f64>, AnalyzeError> {
        let model = self.model;
        let mut subject = model.subject.clone();
        if let Some(t) = inputs.table {
            subject.bsp = t;
        }
        let shifted_centres = !inputs.centre_moves.is_empty();
        if let (Some(u), Some((a, b))) = (inputs.cutoff_fraction, self.cutoff) {
            subject.processing.lowpass_hz = a + (b - a) * u.clamp(0.0, 1.0);
        }
        let retrack = noise.is_some() || inputs.cutoff_fraction.is_some() && self.cutoff.is_some();
        let noisy;
        let markers: &MarkerData = if let Some(rng) = noise {
            let mut m = self.markers.as_ref().clone();
            for &(i, s) in &self.noise {
                for p in m.positions[i].iter_mut() {
                    let e = rng.vector(s);
                    if p.x.is_finite() {
                        *p += e;
                    }
                }
            }
            noisy = m;
            &noisy
        } else {
            &self.markers
        };
        let opts = subject.tracking();
        let mut out = vec![f64::NAN; self.frames * self.width];
        let mut row = Vec::with_capacity(36);
        let mut scratch = Vec::new();
        for (i, cal) in model.calibrations.iter().enumerate() {
            let tracked;
            let base = if retrack {
                tracked = track(cal, markers, &subject.labels, &opts)?;
                &tracked
            } else {
                &self.poses[i]
            };
            let mut lengths = model.lengths[i];
            let shifted;
            let poses = match (&self.landmarks[i], inputs.centre_moves.get(i)) {
                (Some(l), Some(&[dg, de, dw])) => {
                    let (gh, el, em, rs, us) =
                        (l.gh + dg, l.el + de, l.em + de, l.rs + dw, l.us + dw);
                    let degenerate = |e: frames::FrameError| AnalyzeError::Static {
                        at: None,
                        file: model.static_window.file.clone().into(),
                        message: format!("a drawn joint centre makes a degenerate frame: {e}"),
                    };
                    let ua = frames::upper_arm(&gh, &el, &em).map_err(degenerate)?;
                    let fa = frames::forearm(&el, &em, &rs, &us).map_err(degenerate)?;
                    let mut p = base.clone();
                    p.upper_arm = moved(&base.upper_arm, &delta(&cal.upper_arm.static_frame, &ua));
                    p.forearm = moved(&base.forearm, &delta(&cal.forearm.static_frame, &fa));
                    lengths.upper_arm_m = (gh - mid(&el, &em)).norm();
                    lengths.forearm_m = (mid(&el, &em) - mid(&rs, &us)).norm();
                    if let (Some(h), Some(hc), Some((mh2, mh5))) = (&base.hand, &cal.hand, l.hand) {
                        let hf = frames::hand(&rs, &us, &mh2, &mh5).map_err(degenerate)?;
                        p.hand = Some(moved(h, &delta(&hc.static_frame, &hf)));
                        lengths.hand_m = (mid(&rs, &us) - mid(&mh2, &mh5)).norm();
                    }
                    shifted = p;
                    &shifted
                }
                _ => base,
            };
            let params = if inputs.table.is_some() || shifted_centres {
                ArmParameters::from(&subject.body_segment_parameters(
                    cal.side,
                    &lengths,
                    &model.subject_path,
                )?)
            } else {
                model.parameters[i]
            };
            scratch.clear();
            let (loads, _) = super::dynamics::arm_chain(
                &subject,
                cal,
                &params,
                None,
                poses,
                lengths.forearm_m,
                markers,
                self.analogs,
                &self.options.sequences,
                false,
                &mut scratch,
            )?;
            let first = self.keep.map_or(0, |(a, _)| a);
            for k in 0..self.frames {
                row.clear();
                crate::output::push_load_values(&loads, first + k, &mut row);
                out[k * self.width + 36 * i..k * self.width + 36 * (i + 1)].copy_from_slice(&row);
            }
        }
        Ok(out)
    }
}

/// Running variance per cell, in draw order: sums of the deviations `d = v − v₀` from the
/// nominal value `v₀` and of their squares (shifted sums: no cancellation for a spread small
/// against the value, and no division per value).
struct Moments<'a> {
    shift: &'a [f64],
    n: Vec<u32>,
    sum: Vec<f64>,
    sum2: Vec<f64>,
}

impl<'a> Moments<'a> {
    fn new(shift: &'a [f64]) -> Self {
        let cells = shift.len();
        Moments {
            shift,
            n: vec![0; cells],
            sum: vec![0.0; cells],
            sum2: vec![0.0; cells],
        }
    }

    fn push_all(&mut self, draws: &[Vec<f64>]) {
        let shift = self.shift;
        self.n
            .par_iter_mut()
            .zip(self.sum.par_iter_mut())
            .zip(self.sum2.par_iter_mut())
            .enumerate()
            .for_each(|(c, ((n, s), s2))| {
                let v0 = if shift[c].is_finite() { shift[c] } else { 0.0 };
                for d in draws {
                    let x = d[c] - v0;
                    if x.is_finite() {
                        *n += 1;
                        *s += x;
                        *s2 += x * x;
                    }
                }
            });
    }

    fn variance(&self, c: usize) -> f64 {
        let n = f64::from(self.n[c]);
        if self.n[c] < 2 {
            f64::NAN
        } else {
            ((self.sum2[c] - self.sum[c] * self.sum[c] / n) / (n - 1.0)).max(0.0)
        }
    }
}

/// Draws per parallel chunk (merged in draw order).
const CHUNK: usize = 32;

/// Runs `count` draws of `varied` on stream `stream`, handing each chunk to `merge` in order.
fn run_draws(
    prep: &TrialDraws<'_>,
    cfg: &UncertaintyConfig,
    varied: Varied,
    stream: u64,
    count: usize,
    mut merge: impl FnMut(&[Vec<f64>]),
) -> Result<(), AnalyzeError> {
    let mut start = 0;
    while start < count {
        let end = (start + CHUNK).min(count);
        let chunk: Vec<Vec<f64>> = (start..end)
            .into_par_iter()
            .map(|d| prep.draw(cfg, varied, generator(cfg.seed, stream, d as u64)))
            .collect::<Result<_, _>>()?;
        merge(&chunk);
        start = end;
    }
    Ok(())
}

/// The Monte Carlo bands of one trial's loads (module docs). `cfg.draws` draws of all sources
/// together, then [`UncertaintyConfig::decomposition`] draws of each source alone.
pub fn uncertainty_bands(
    model: &SubjectModel,
    markers: &MarkerData,
    analogs: &AnalogChannels,
    options: &TrialOptions,
    cfg: &UncertaintyConfig,
) -> Result<UncertaintyResult, AnalyzeError> {
    cfg.validate(&model.subject_path)?;
    super::markers::check_labels(model, markers)?;
    let n = cfg.draws.max(1);
    let prep = TrialDraws::new(model, markers, analogs, options, cfg)?;
    let sources = prep.sources(cfg);
    let (frames, width) = (prep.frames, prep.width);
    let cells = frames * width;
    let all = Varied {
        bsp: sources.contains(&Source::Bsp),
        centres: sources.contains(&Source::JointCentres),
        noise: sources.contains(&Source::MarkerNoise),
        cutoff: sources.contains(&Source::Cutoff),
    };
    let k = TailQuantiles::tail_len(n, BAND.0);
    let band = band_quantiles(n);
    let mut low = vec![f64::NAN; cells * k];
    let mut high = vec![f64::NAN; cells * k];
    let mut stats = vec![(0usize, 0.0f64, 0usize, 0usize); cells];
    // The nominal values: the shift of the variance sums, and the frames where a value exists.
    let nominal = prep.draw(
        cfg,
        Varied::only(Source::Bsp).none(),
        generator(cfg.seed, 99, 0),
    )?;
    let mut all_moments = Moments::new(&nominal);
    run_draws(&prep, cfg, all, 0, n, |chunk| {
        low.par_chunks_mut(k)
            .zip(high.par_chunks_mut(k))
            .zip(stats.par_iter_mut())
            .enumerate()
            .for_each(|(c, ((lo, hi), (count, sum, nl, nh)))| {
                for d in chunk {
                    let v = d[c];
                    if v.is_finite() {
                        *count += 1;
                        *sum += v;
                        tail_insert(lo, nl, v, |a, b| a < b);
                        tail_insert(hi, nh, v, |a, b| a > b);
                    }
                }
            });
        all_moments.push_all(chunk);
    })?;
    let mut mean = vec![f64::NAN; cells];
    let mut lo = vec![f64::NAN; cells];
    let mut hi = vec![f64::NAN; cells];
    for c in 0..cells {
        let (count, sum, nl, nh) = stats[c];
        if count > 0 {
            mean[c] = sum / count as f64;
            let (l, h) = (&low[c * k..c * k + nl], &high[c * k..c * k + nh]);
            lo[c] = tail_quantile(l, h, count, band.0);
            hi[c] = tail_quantile(l, h, count, band.1);
        }
    }
    drop((low, high));
    // One at a time.
    let m = cfg.decomposition();
    let mut per_source: Vec<(Source, Moments)> = Vec::new();
    if m >= 2 {
        for (s, &source) in Source::ALL.iter().enumerate() {
            if !sources.contains(&source) {
                continue;
            }
            let mut mo = Moments::new(&nominal);
            run_draws(&prep, cfg, Varied::only(source), s as u64 + 1, m, |chunk| {
                mo.push_all(chunk)
            })?;
            per_source.push((source, mo));
        }
    }
    let columns: Vec<String> = model
        .calibrations
        .iter()
        .flat_map(|c| crate::output::load_columns(c.side))
        .collect();
    // The nominal values' finite frames, to count the draws there.
    let nominal = prep.draw(
        cfg,
        Varied::only(Source::Bsp).none(),
        generator(cfg.seed, 99, 0),
    )?;
    let bands: Vec<ColumnBand> = columns
        .iter()
        .enumerate()
        .map(|(c, name)| {
            let widths: Vec<f64> = (0..frames)
                .map(|f| hi[f * width + c] - lo[f * width + c])
                .filter(|w| w.is_finite())
                .collect();
            let min_finite = (0..frames)
                .filter(|f| nominal[f * width + c].is_finite())
                .map(|f| stats[f * width + c].0)
                .min()
                .unwrap_or(0);
            ColumnBand {
                column: name.clone(),
                max_width: widths.iter().copied().reduce(f64::max),
                mean_width: (!widths.is_empty())
                    .then(|| widths.iter().sum::<f64>() / widths.len() as f64),
                min_finite_draws: min_finite,
            }
        })
        .collect();
    let mean_var = |mo: &Moments, arm: usize, first: usize| -> f64 {
        let mut total = 0.0;
        let mut used = 0usize;
        for f in 0..frames {
            let v: f64 = (first..first + 3)
                .map(|c| mo.variance(f * width + 36 * arm + c))
                .sum();
            if v.is_finite() {
                total += v;
                used += 1;
            }
        }
        if used == 0 {
            f64::NAN
        } else {
            total / used as f64
        }
    };
    let mut joints = Vec::new();
    for (arm, cal) in model.calibrations.iter().enumerate() {
        for (j, joint) in [Joint::Shoulder, Joint::Elbow, Joint::Wrist]
            .into_iter()
            .enumerate()
        {
            // Columns of joint j: force x y z fe aa rot, then moment; anatomical at +3.
            let (force, moment) = (12 * j + 3, 12 * j + 9);
            let mut moment_sd = BTreeMap::new();
            let mut force_sd = BTreeMap::new();
            let mut best_m = (String::new(), -1.0);
            let mut best_f = (String::new(), -1.0);
            for (s, mo) in &per_source {
                let (vm, vf) = (mean_var(mo, arm, moment), mean_var(mo, arm, force));
                moment_sd.insert(s.name().to_string(), vm.sqrt());
                force_sd.insert(s.name().to_string(), vf.sqrt());
                if vm > best_m.1 {
                    best_m = (s.name().to_string(), vm);
                }
                if vf > best_f.1 {
                    best_f = (s.name().to_string(), vf);
                }
            }
            joints.push(JointSources {
                side: cal.side,
                joint: joint.name().to_string(),
                moment_sd_nm: moment_sd,
                force_sd_n: force_sd,
                dominant_moment: best_m.0,
                dominant_force: best_f.0,
                moment_sd_all_nm: mean_var(&all_moments, arm, moment).sqrt(),
            });
        }
    }
    let mut noise_sd = BTreeMap::new();
    for (i, poses) in prep.poses.iter().enumerate() {
        let side = model.calibrations[i].side;
        for t in poses.segments() {
            if let Some(&(_, sd)) = t
                .markers
                .iter()
                .find_map(|name| prep.markers.find(name, &model.subject.labels))
                .and_then(|idx| prep.noise.iter().find(|(j, _)| *j == idx))
            {
                noise_sd.insert(format!("{side} {}", t.kind.name()), sd * 1e3);
            }
        }
    }
    let timeline = super::timeline_of(&prep.markers, prep.keep);
    let mut warnings = Vec::new();
    use crate::warning::{Warning, WarningKind};
    if sources.contains(&Source::MarkerNoise) {
        for cal in &model.calibrations {
            for seg in cal.segments().filter(|s| !s.rigid) {
                let name = format!("{} {}", cal.side, seg.kind.name());
                if let Some(sd) = noise_sd.get(&name) {
                    warnings.push(
                        Warning::new(
                            WarningKind::TrackingResidual,
                            format!(
                                "{name}: its markers are not one rigid cluster (it borrows its joint's landmarks), so its fit residual, and the marker noise drawn from it ({sd:.1} mm per coordinate), include their relative motion: the marker-noise band overstates noise there"
                            ),
                        )
                        .file(&markers.source)
                        .side(cal.side)
                        .segment(seg.kind.name())
                        .markers(&seg.markers),
                    );
                }
            }
        }
    }
    if cfg.gh_sd_mm + cfg.ejc_sd_mm + cfg.wjc_sd_mm > 0.0 {
        for (cal, l) in model.calibrations.iter().zip(&prep.landmarks) {
            if l.is_none() {
                warnings.push(
                    Warning::new(
                        WarningKind::UnusedInput,
                        format!(
                            "{}: [uncertainty] joint-centre SDs are not drawn: the calibration lacks EL, EM, RS or US among its markers, so the frames cannot be rebuilt from displaced centres",
                            cal.side
                        ),
                    )
                    .side(cal.side),
                );
            }
        }
    }
    for b in &bands {
        if b.min_finite_draws < n && (b.min_finite_draws > 0 || b.max_width.is_some()) {
            warnings.push(
                Warning::new(
                    WarningKind::MissingResult,
                    format!(
                        "{}: at some frames only {} of the {n} draws gave a value (the drawn inputs left the segment untracked or the loads not finite there); the band there is over those draws",
                        b.column, b.min_finite_draws
                    ),
                )
                .file(&markers.source),
            );
        }
    }
    Ok(UncertaintyResult {
        time_s: (0..frames).map(|k| timeline.time_s(k)).collect(),
        frame: (0..frames).map(|k| timeline.frame_number(k)).collect(),
        summary: UncertaintySummary {
            trial: super::output_name(&markers.source),
            draws: n,
            seed: cfg.seed,
            decomposition_draws: if per_source.is_empty() { 0 } else { m },
            bsp_tables: prep.tables.iter().map(|t| t.name().to_string()).collect(),
            joint_centre_sd_mm: [cfg.gh_sd_mm, cfg.ejc_sd_mm, cfg.wjc_sd_mm],
            marker_noise_sd_mm: noise_sd,
            cutoff_range_hz: prep.cutoff.map(|(a, b)| [a, b]),
            percentiles: if n >= QUANTILE_DRAWS {
                format!(
                    "type 7 (linear between order statistics) {} % and {} %, exact, from the {k} smallest and largest draws per frame and column",
                    100.0 * BAND.0,
                    100.0 * BAND.1
                )
            } else {
                format!(
                    "min–max of the {n} draws per frame and column (fewer than {QUANTILE_DRAWS} draws: their 2.5 % and 97.5 % points would rest on one or two draws)"
                )
            },
            sources,
            columns: bands,
            joints,
            warnings,
        },
        columns,
        mean,
        lo,
        hi,
    })
}

impl Varied {
    /// Nothing varied: the nominal analysis.
    fn none(self) -> Self {
        Varied {
            bsp: false,
            centres: false,
            noise: false,
            cutoff: false,
        }
    }
}

/// The nominal loads as the draws compute them (nothing varied), `[k · 36·arms + c]`: the
/// same numbers as [`super::analyze_data`]'s load columns (a check of the draw pipeline).
pub fn nominal_loads(
    model: &SubjectModel,
    markers: &MarkerData,
    analogs: &AnalogChannels,
    options: &TrialOptions,
) -> Result<Vec<f64>, AnalyzeError> {
    let cfg = UncertaintyConfig::default();
    let prep = TrialDraws::new(model, markers, analogs, options, &cfg)?;
    prep.draw(&cfg, Varied::only(Source::Bsp).none(), generator(0, 0, 0))
}

/// Writes `<trial>_mc.csv` (time, then per load column `<col>_mc_mean`, `<col>_mc_lo`,
/// `<col>_mc_hi`) and `<trial>_mc.json` (the [`UncertaintySummary`]) into `dir`.
pub fn write_uncertainty(
    result: &UncertaintyResult,
    dir: &Path,
) -> Result<Vec<std::path::PathBuf>, AnalyzeError> {
    use std::io::Write;
    let name = &result.summary.trial;
    let csv = dir.join(format!("{name}_mc.csv"));
    let json = dir.join(format!("{name}_mc.json"));
    let io = |path: &Path| {
        let path = path.to_path_buf();
        move |source| AnalyzeError::Io {
            path: path.clone(),
            source,
        }
    };
    let mut f = crate::output::AtomicFile::create(&csv).map_err(io(&csv))?;
    {
        let w = f.writer();
        let mut header: Vec<String> = super::outputs::CLOCK_COLUMNS
            .iter()
            .map(|c| c.to_string())
            .collect();
        for c in &result.columns {
            for s in ["mean", "lo", "hi"] {
                header.push(format!("{c}_mc_{s}"));
            }
        }
        writeln!(w, "{}", header.join(",")).map_err(io(&csv))?;
        let width = result.columns.len();
        let mut line = String::new();
        for (k, t) in result.time_s.iter().enumerate() {
            line.clear();
            line.push_str(&format!("{t},{}", result.frame[k]));
            for c in 0..width {
                for v in [&result.mean, &result.lo, &result.hi] {
                    let x = v[k * width + c];
                    line.push(',');
                    if x.is_finite() {
                        line.push_str(&format!("{x}"));
                    }
                }
            }
            writeln!(w, "{line}").map_err(io(&csv))?;
        }
    }
    let mut j = crate::output::AtomicFile::create(&json).map_err(io(&json))?;
    let text = serde_json::to_string_pretty(&result.summary).map_err(|e| AnalyzeError::Io {
        path: json.clone(),
        source: std::io::Error::other(e),
    })?;
    j.writer().write_all(text.as_bytes()).map_err(io(&json))?;
    crate::output::AtomicFile::commit_all(vec![f, j])
        .map_err(|(path, source)| AnalyzeError::Io { path, source })?;
    Ok(vec![csv, json])
}
