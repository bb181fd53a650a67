//! 3-D points: structure-of-arrays storage, per marker contiguous over frames.

/// Metres per unit for a `POINT:UNITS` string (`mm`, `cm`, `m`, `dm`, `in`, `ft`, and
/// truncations of the long names such as `mete`, `millim`). `None` when unknown or empty.
pub fn units_to_metres(units: &str) -> Option<f64> {
    let u = units.trim().to_ascii_lowercase();
    let u = u.trim_end_matches('.');
    match u {
        "mm" => return Some(1e-3),
        "cm" => return Some(1e-2),
        "dm" => return Some(1e-1),
        "m" => return Some(1.0),
        "km" => return Some(1e3),
        "in" | "inch" | "inches" => return Some(0.0254),
        "ft" | "feet" | "foot" => return Some(0.3048),
        _ => {}
    }
    if u.len() < 3 {
        return None;
    }
    let long: [(&str, f64); 8] = [
        ("millimeters", 1e-3),
        ("millimetres", 1e-3),
        ("centimeters", 1e-2),
        ("centimetres", 1e-2),
        ("decimeters", 1e-1),
        ("decimetres", 1e-1),
        ("meters", 1.0),
        ("metres", 1.0),
    ];
    long.iter()
        .find(|(name, _)| name.starts_with(u))
        .map(|&(_, f)| f)
}

/// The 3-D point data of a trial.
///
/// Storage: `xyz` holds, for marker `i`, the x samples of all frames, then y, then z:
/// `xyz[(3 i + c) F + f]` with `F = frame_count`. Coordinates are in the file's own units
/// (`units`, converted by `to_metres`), NaN where the sample is invalid. `residual` holds one
/// value per marker and frame (`residual[i F + f]`), −1 where invalid, and `camera_mask` the
/// 7-bit camera byte.
///
/// A sample is *usable* when its residual is ≥ 0 and its coordinates are finite (some writers
/// store missing markers as NaN with a valid residual).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Points {
    /// Labels (POINT:LABELS, LABELS2 …), one per point; empty strings where missing.
    pub labels: Vec<String>,
    /// Descriptions (may be shorter than `labels`).
    pub descriptions: Vec<String>,
    /// POINT:UNITS as stored.
    pub units: String,
    /// Metres per unit, `None` when the unit is unknown.
    pub to_metres: Option<f64>,
    /// Frame rate in Hz.
    pub rate_hz: f64,
    /// Number of frames read.
    pub frame_count: usize,
    /// Number of the first frame (header word 4, or TRIAL:ACTUAL_START_FIELD).
    pub first_frame: u32,
    /// The point scale applied (negative = float storage).
    pub scale: f64,
    /// Coordinates, see the type docs.
    pub xyz: Vec<f64>,
    /// Residuals, see the type docs.
    pub residual: Vec<f32>,
    /// Camera masks, see the type docs.
    pub camera_mask: Vec<u8>,
}

impl Points {
    /// Number of points.
    pub fn count(&self) -> usize {
        self.labels.len()
    }

    /// X coordinates of point `i` over all frames.
    pub fn x(&self, i: usize) -> &[f64] {
        self.coord(i, 0)
    }

    /// Y coordinates of point `i`.
    pub fn y(&self, i: usize) -> &[f64] {
        self.coord(i, 1)
    }

    /// Z coordinates of point `i`.
    pub fn z(&self, i: usize) -> &[f64] {
        self.coord(i, 2)
    }

    fn coord(&self, i: usize, c: usize) -> &[f64] {
        let f = self.frame_count;
        &self.xyz[(3 * i + c) * f..(3 * i + c + 1) * f]
    }

    /// Residuals of point `i` (−1 where invalid).
    pub fn residual(&self, i: usize) -> &[f32] {
        let f = self.frame_count;
        &self.residual[i * f..(i + 1) * f]
    }

    /// Camera masks of point `i`.
    pub fn camera_mask(&self, i: usize) -> &[u8] {
        let f = self.frame_count;
        &self.camera_mask[i * f..(i + 1) * f]
    }

    /// Position of point `i` at `frame` in the file's units, `None` when not usable.
    pub fn position(&self, i: usize, frame: usize) -> Option<[f64; 3]> {
        if i >= self.count() || frame >= self.frame_count {
            return None;
        }
        if self.residual(i)[frame] < 0.0 {
            return None;
        }
        let p = [self.x(i)[frame], self.y(i)[frame], self.z(i)[frame]];
        p.iter().all(|v| v.is_finite()).then_some(p)
    }

    /// Position of point `i` at `frame` in metres, `None` when not usable or the unit is
    /// unknown.
    pub fn position_m(&self, i: usize, frame: usize) -> Option<[f64; 3]> {
        let k = self.to_metres?;
        self.position(i, frame).map(|p| p.map(|v| v * k))
    }

    /// Metres per unit, or [`crate::Error::UnknownUnits`] when `POINT:UNITS` is missing or
    /// unknown (docs/conventions.md §1: an unknown unit is an error unless the user states it, see
    /// [`crate::ReadOptions::point_units`]).
    pub fn metres_per_unit(&self) -> Result<f64, crate::Error> {
        self.to_metres
            .ok_or_else(|| crate::Error::UnknownUnits(self.units.clone()))
    }

    /// Index of a label: an exact match first, then a match ignoring case, then a match after
    /// stripping a `Subject:` prefix from the stored labels and/or the query
    /// (`index_of("RGH")` finds `Child01:RGH`).
    pub fn index_of(&self, label: &str) -> Option<usize> {
        index_of(&self.labels, label)
    }

    /// Time in seconds of frame `f` (0 at the first frame).
    pub fn time(&self, f: usize) -> f64 {
        if self.rate_hz > 0.0 {
            f as f64 / self.rate_hz
        } else {
            f64::NAN
        }
    }
}

pub(crate) fn strip_prefix(s: &str) -> &str {
    match s.rfind(':') {
        Some(i) => &s[i + 1..],
        None => s,
    }
}

pub(crate) fn index_of(labels: &[String], label: &str) -> Option<usize> {
    let q = label.trim();
    labels
        .iter()
        .position(|l| l == q)
        .or_else(|| labels.iter().position(|l| l.eq_ignore_ascii_case(q)))
        .or_else(|| {
            let qs = strip_prefix(q);
            labels
                .iter()
                .position(|l| strip_prefix(l) == qs)
                .or_else(|| {
                    labels
                        .iter()
                        .position(|l| strip_prefix(l).eq_ignore_ascii_case(qs))
                })
        })
}

#[cfg(test)]
mod tests {
    use super::*;
    #[test]
    fn units() {
        assert_eq!(units_to_metres("mm"), Some(1e-3));
        assert_eq!(units_to_metres("mete"), Some(1.0));
        assert_eq!(units_to_metres("m"), Some(1.0));
        assert_eq!(units_to_metres(" cm "), Some(1e-2));
        assert_eq!(units_to_metres("furlong"), None);
        assert_eq!(units_to_metres(""), None);
    }
    #[test]
    fn prefixes() {
        let l = vec!["Child01:RGH".to_string(), "RGH2".into(), "LGH".into()];
        assert_eq!(index_of(&l, "RGH"), Some(0));
        assert_eq!(index_of(&l, "Child01:RGH"), Some(0));
        assert_eq!(index_of(&l, "Other:LGH"), Some(2));
        assert_eq!(index_of(&l, "lgh"), Some(2));
        assert_eq!(index_of(&l, "XX"), None);
    }
}
