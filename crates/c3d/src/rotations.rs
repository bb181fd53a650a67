//! The `ROTATION` group: 4×4 segment poses per frame (Theia3D, Visual3D DSX, Kinatrax …).
//!
//! C-Motion's definition (Visual3D wiki, "ROTATION DATA TYPE"): `ROTATION:USED` signals,
//! named by `ROTATION:LABELS`, stored from block `ROTATION:DATA_START` (1-based, 512-byte
//! blocks) at `ROTATION:RATE` (`ROTATION:RATIO` × the point rate), `ROTATION:FRAMES` frames
//! (else the points' frame count × the ratio). Each frame holds, per signal, 17 floats in the
//! file's processor format (never integers): the 4×4 matrix by columns, then a reliability
//! (residual) word. The matrix takes a vector from the segment's local coordinates to the lab,
//! `[R t; 0 1]·[v_local; 1] = [v_lab; 1]`. A negative (or NaN) residual marks a frame with no
//! pose (Theia3D writes −1 with NaN entries), as a negative residual does for points; a
//! matrix with a NaN entry is also treated as missing.
//!
//! The translation is in `ROTATION:UNITS` if present, else `POINT:UNITS` (Theia3D writes
//! `POINT:UNITS = mm` and no `ROTATION:UNITS`); [`Rotations::origin_m`] gives metres.
//!
//! A pose the file marks valid must be a rigid transform: finite, bottom row `0 0 0 1`, and a
//! rotation block orthonormal with determinant +1 within [`ORTHONORMAL_TOLERANCE`] (stored as
//! f32). Anything else is an [`Error::Data`] naming the signal, the frame and the byte offset:
//! a pose that is not a pose cannot be used, and guessing a repair would be a silent wrong
//! number.

use crate::dec::Processor;
use crate::error::{Error, Warning, WarningKind};
use crate::parameters::Parameters;
use crate::points::units_to_metres;

/// Floats per signal per frame: 16 matrix entries and the residual.
pub const WORDS_PER_SIGNAL: usize = 17;

/// The largest `|RᵀR − I|` entry (and `|det R − 1|`) accepted in a valid pose: f32 storage
/// rounds each entry by about 6e-8, so 1e-4 accepts any pose a program meant as a rotation and
/// refuses a scaled or sheared matrix.
pub const ORTHONORMAL_TOLERANCE: f64 = 1e-4;

/// The decoded `ROTATION` group: per signal, structure-of-arrays over frames, in f64.
#[derive(Debug, Clone, PartialEq)]
pub struct Rotations {
    /// `ROTATION:LABELS` (trimmed; empty where the file has fewer labels than signals).
    pub labels: Vec<String>,
    /// `ROTATION:DESCRIPTIONS`.
    pub descriptions: Vec<String>,
    /// Sampling rate, Hz.
    pub rate_hz: f64,
    /// Frames.
    pub frame_count: usize,
    /// The unit of the translations as stored (`ROTATION:UNITS`, else `POINT:UNITS`).
    pub units: String,
    /// Metres per stored unit, when the unit is known (or overridden by
    /// [`crate::ReadOptions::point_units`]).
    pub to_metres: Option<f64>,
    /// Byte offset of the first frame (`(ROTATION:DATA_START − 1) × 512`).
    pub data_start: usize,
    /// Per signal, the rotation entries `r[row][col]` row-major (9 arrays over frames).
    rotation: Vec<[Vec<f64>; 9]>,
    /// Per signal, the translation (3 arrays over frames), in the stored unit.
    translation: Vec<[Vec<f64>; 3]>,
    /// Per signal, the residual per frame (−1 where the frame has no pose).
    residual: Vec<Vec<f64>>,
}

impl Rotations {
    /// Number of signals.
    pub fn count(&self) -> usize {
        self.labels.len()
    }

    /// The signal labelled `label` (exact, then ignoring ASCII case).
    pub fn index_of(&self, label: &str) -> Option<usize> {
        let l = label.trim();
        self.labels
            .iter()
            .position(|x| x == l)
            .or_else(|| self.labels.iter().position(|x| x.eq_ignore_ascii_case(l)))
    }

    /// True where signal `i` has a pose in frame `k`.
    pub fn valid(&self, i: usize, k: usize) -> bool {
        self.residual[i][k] >= 0.0
    }

    /// The rotation block of signal `i` in frame `k` (local → lab; rows of the matrix), or
    /// `None` where the frame has no pose.
    pub fn rotation(&self, i: usize, k: usize) -> Option<[[f64; 3]; 3]> {
        if !self.valid(i, k) {
            return None;
        }
        let r = &self.rotation[i];
        Some(std::array::from_fn(|row| {
            std::array::from_fn(|col| r[3 * row + col][k])
        }))
    }

    /// The translation (the local origin in the lab) of signal `i` in frame `k`, metres;
    /// `None` where the frame has no pose or the unit is unknown.
    pub fn origin_m(&self, i: usize, k: usize) -> Option<[f64; 3]> {
        let s = self.to_metres?;
        if !self.valid(i, k) {
            return None;
        }
        let t = &self.translation[i];
        Some([t[0][k] * s, t[1][k] * s, t[2][k] * s])
    }

    /// Entry `r[row][col]` of signal `i`'s rotation block over the frames (NaN where no pose).
    pub fn entry(&self, i: usize, row: usize, col: usize) -> &[f64] {
        &self.rotation[i][3 * row + col]
    }

    /// Component `axis` (0 = x) of signal `i`'s translation over the frames, stored unit.
    pub fn translation(&self, i: usize, axis: usize) -> &[f64] {
        &self.translation[i][axis]
    }

    /// Signal `i`'s residual over the frames (−1 where no pose).
    pub fn residual(&self, i: usize) -> &[f64] {
        &self.residual[i]
    }

    /// Frames where signal `i` has a pose.
    pub fn valid_count(&self, i: usize) -> usize {
        self.residual[i].iter().filter(|r| **r >= 0.0).count()
    }
}

/// Where the `ROTATION` section lies, from the parameters (before any byte of it is read).
#[derive(Debug, Clone)]
pub(crate) struct RotationLayout {
    pub used: usize,
    pub frames: usize,
    pub data_start: usize,
    pub rate_hz: f64,
    /// Frames whose bytes are in the file (= `frames`: a truncated section is cut to them).
    pub stored_frames: usize,
}

impl RotationLayout {
    /// Bytes per frame.
    pub fn frame_bytes(&self) -> usize {
        self.used * WORDS_PER_SIGNAL * 4
    }

    /// The byte range of the stored frames.
    pub fn byte_range(&self) -> std::ops::Range<usize> {
        self.data_start..self.data_start + self.stored_frames * self.frame_bytes()
    }
}

fn param_err(p: &Parameters, name: &str, message: String) -> Error {
    Error::Parameter {
        offset: p.get("ROTATION", name).map_or(0, |x| x.offset),
        parameter: Some(format!("ROTATION:{name}")),
        message,
    }
}

/// Reads the layout of the `ROTATION` section, or `None` without a `ROTATION` group (or with
/// `ROTATION:USED = 0`). `point_frames` and `point_rate` are the points'; `parameters_end` is
/// the byte where the parameter section ends (the rotation data cannot start before it).
pub(crate) fn layout(
    p: &Parameters,
    point_frames: usize,
    point_rate: f64,
    parameters_end: usize,
    file_len: usize,
    warnings: &mut Vec<Warning>,
) -> Result<Option<RotationLayout>, Error> {
    if p.group("ROTATION").is_none() {
        return Ok(None);
    }
    let used = match p.get("ROTATION", "USED") {
        None => {
            return Err(Error::Parameter {
                offset: p
                    .group("ROTATION")
                    .and_then(|g| g.parameters.first())
                    .map_or(0, |x| x.offset),
                parameter: Some("ROTATION:USED".into()),
                message:
                    "the ROTATION group has no USED parameter: the number of signals is unknown"
                        .into(),
            });
        }
        Some(x) => x.first_count().ok_or_else(|| {
            param_err(
                p,
                "USED",
                "ROTATION:USED is not a non-negative count".into(),
            )
        })? as usize,
    };
    if used == 0 {
        return Ok(None);
    }
    let block = p
        .get("ROTATION", "DATA_START")
        .ok_or_else(|| {
            param_err(
                p,
                "USED",
                format!("ROTATION:USED = {used} but ROTATION:DATA_START is absent: the poses cannot be found"),
            )
        })?
        .first_count()
        .ok_or_else(|| param_err(p, "DATA_START", "ROTATION:DATA_START is not a block number".into()))?
        as usize;
    let data_start = block.saturating_sub(1) * 512;
    if block == 0 || data_start < parameters_end {
        return Err(param_err(
            p,
            "DATA_START",
            format!(
                "ROTATION:DATA_START = {block} points to byte {data_start}, inside the header or the parameter section (which ends at byte {parameters_end})"
            ),
        ));
    }
    let ratio = p
        .get("ROTATION", "RATIO")
        .and_then(|x| x.first_f64())
        .filter(|r| r.is_finite() && *r >= 1.0);
    let rate = p
        .get("ROTATION", "RATE")
        .and_then(|x| x.first_f64())
        .filter(|r| r.is_finite() && *r > 0.0);
    let (ratio, rate_hz) = match (ratio, rate) {
        (Some(q), Some(r)) => {
            if point_rate > 0.0 && (r - q * point_rate).abs() > 1e-6 * r {
                warnings.push(Warning::new(
                    WarningKind::HeaderParameterMismatch,
                    None,
                    format!(
                        "ROTATION:RATE = {r} Hz is not ROTATION:RATIO = {q} × the point rate {point_rate} Hz; ROTATION:RATE is used"
                    ),
                ));
            }
            (q.round() as usize, r)
        }
        (Some(q), None) => (q.round() as usize, q * point_rate),
        (None, Some(r)) => (
            if point_rate > 0.0 {
                (r / point_rate).round().max(1.0) as usize
            } else {
                1
            },
            r,
        ),
        (None, None) => {
            warnings.push(Warning::new(
                WarningKind::MissingParameter,
                None,
                format!("ROTATION:RATE and ROTATION:RATIO are absent: the point rate {point_rate} Hz is used"),
            ));
            (1, point_rate)
        }
    };
    let frames = match p.get("ROTATION", "FRAMES").and_then(|x| x.first_count()) {
        Some(n) => n as usize,
        None => point_frames.saturating_mul(ratio.max(1)),
    };
    let mut l = RotationLayout {
        used,
        frames,
        data_start,
        rate_hz,
        stored_frames: frames,
    };
    let fb = l.frame_bytes();
    if frames > 0 && data_start >= file_len {
        return Err(param_err(
            p,
            "DATA_START",
            format!(
                "ROTATION:DATA_START = {block} points to byte {data_start}, past the end of the file ({file_len} bytes)"
            ),
        ));
    }
    let avail = file_len.saturating_sub(data_start);
    let stored = avail / fb;
    if stored < frames {
        warnings.push(Warning::new(
            WarningKind::Truncated,
            Some(data_start + stored * fb),
            format!(
                "the ROTATION section (from byte {data_start}, {fb} bytes a frame) holds {stored} of its {frames} frames; {stored} frames read"
            ),
        ));
        l.frames = stored;
        l.stored_frames = stored;
    }
    Ok(Some(l))
}

/// Decodes the stored frames `bytes` (exactly [`RotationLayout::byte_range`] of the file).
pub(crate) fn decode(
    l: &RotationLayout,
    bytes: &[u8],
    proc_: Processor,
    p: &Parameters,
    units_override: Option<&str>,
    warnings: &mut Vec<Warning>,
) -> Result<Rotations, Error> {
    let n = l.frames;
    let mut labels = p.strings_continued("ROTATION", "LABELS");
    if labels.len() < l.used {
        warnings.push(Warning::new(
            WarningKind::MissingParameter,
            p.get("ROTATION", "LABELS").map(|x| x.offset),
            format!(
                "ROTATION:LABELS names {} of the {} signals; the others have empty labels",
                labels.len(),
                l.used
            ),
        ));
    }
    labels.truncate(l.used);
    labels.iter_mut().for_each(|s| *s = s.trim().to_string());
    labels.resize(l.used, String::new());
    let mut descriptions = p.strings_continued("ROTATION", "DESCRIPTIONS");
    descriptions.truncate(l.used);
    let stored_units = p
        .get("ROTATION", "UNITS")
        .or_else(|| p.get("POINT", "UNITS"))
        .and_then(|x| x.as_string())
        .map(|s| s.trim().to_string());
    let units = stored_units.clone().unwrap_or_default();
    let to_metres = match units_override {
        Some(u) => {
            Some(units_to_metres(u).ok_or_else(|| Error::UnknownUnitOverride(u.to_string()))?)
        }
        None => units_to_metres(&units),
    };
    if to_metres.is_none() {
        warnings.push(Warning::new(
            WarningKind::Units,
            None,
            match &stored_units {
                None => "ROTATION translations: neither ROTATION:UNITS nor POINT:UNITS is present: unit unknown (state it with ReadOptions::point_units)".to_string(),
                Some(u) => format!("ROTATION translations: unit {u:?} is not a known length unit (state it with ReadOptions::point_units)"),
            },
        ));
    }
    let mut rotation: Vec<[Vec<f64>; 9]> = (0..l.used)
        .map(|_| std::array::from_fn(|_| vec![f64::NAN; n]))
        .collect();
    let mut translation: Vec<[Vec<f64>; 3]> = (0..l.used)
        .map(|_| std::array::from_fn(|_| vec![f64::NAN; n]))
        .collect();
    let mut residual: Vec<Vec<f64>> = (0..l.used).map(|_| vec![-1.0; n]).collect();
    let fb = l.frame_bytes();
    let mut m = [0.0f64; 16];
    for (k, frame) in bytes.chunks_exact(fb).enumerate().take(n) {
        for (i, sig) in frame.chunks_exact(WORDS_PER_SIGNAL * 4).enumerate() {
            let word = |w: usize| {
                f64::from(proc_.f32([sig[4 * w], sig[4 * w + 1], sig[4 * w + 2], sig[4 * w + 3]]))
            };
            // Column-major: word 4c + r is entry (r, c).
            for (w, v) in m.iter_mut().enumerate() {
                *v = word(w);
            }
            let res = word(16);
            if res.is_nan() || res < 0.0 || m[..15].iter().any(|v| v.is_nan()) {
                continue;
            }
            let offset = l.data_start + k * fb + i * WORDS_PER_SIGNAL * 4;
            let at = |r: usize, c: usize| m[4 * c + r];
            check_pose(&at, &labels[i], k, offset)?;
            for r in 0..3 {
                for c in 0..3 {
                    rotation[i][3 * r + c][k] = at(r, c);
                }
                translation[i][r][k] = at(r, 3);
            }
            residual[i][k] = res;
        }
    }
    Ok(Rotations {
        labels,
        descriptions,
        rate_hz: l.rate_hz,
        frame_count: n,
        units,
        to_metres,
        data_start: l.data_start,
        rotation,
        translation,
        residual,
    })
}

/// Refuses a pose marked valid that is not a rigid transform.
fn check_pose(
    at: &impl Fn(usize, usize) -> f64,
    label: &str,
    frame: usize,
    offset: usize,
) -> Result<(), Error> {
    let bad = |what: String| Error::Data {
        offset,
        message: format!(
            "ROTATION signal '{label}', frame {} (0-based {frame}): {what}; a pose marked valid (residual ≥ 0) must be a rigid transform",
            frame + 1
        ),
    };
    if (0..4).any(|r| (0..4).any(|c| !at(r, c).is_finite())) {
        return Err(bad("an entry is infinite".into()));
    }
    let bottom = [at(3, 0), at(3, 1), at(3, 2), at(3, 3)];
    if bottom != [0.0, 0.0, 0.0, 1.0] {
        return Err(bad(format!(
            "the bottom row is {bottom:?}, not [0, 0, 0, 1]"
        )));
    }
    let mut worst: f64 = 0.0;
    for a in 0..3 {
        for b in 0..3 {
            let dot: f64 = (0..3).map(|r| at(r, a) * at(r, b)).sum();
            let want = if a == b { 1.0 } else { 0.0 };
            worst = worst.max((dot - want).abs());
        }
    }
    let det = at(0, 0) * (at(1, 1) * at(2, 2) - at(1, 2) * at(2, 1))
        - at(0, 1) * (at(1, 0) * at(2, 2) - at(1, 2) * at(2, 0))
        + at(0, 2) * (at(1, 0) * at(2, 1) - at(1, 1) * at(2, 0));
    if worst > ORTHONORMAL_TOLERANCE || (det - 1.0).abs() > ORTHONORMAL_TOLERANCE {
        return Err(bad(format!(
            "the rotation block is not a rotation (largest |RᵀR − I| entry {worst:.2e}, determinant {det:.6})"
        )));
    }
    Ok(())
}
