//! Marker trajectories of one trial in SI units, with the label resolution of SPEC §3/§10.

use nalgebra::Vector3;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// Marker trajectories of one trial: per marker one contiguous array over frames, metres, lab
/// frame, NaN where the marker is missing.
#[derive(Debug, Clone, PartialEq)]
pub struct MarkerData {
    /// The file the data came from (for messages).
    pub source: PathBuf,
    /// Frame rate, Hz, as the file states it.
    pub rate_hz: f64,
    /// The file's number for its first stored frame (a C3D header's first frame, a TRC
    /// file's first `Frame#`; 1 for data that never was a file).
    pub first_frame: usize,
    /// Index in the file of `positions[k = 0]`: 0, or where a crop starts.
    pub offset: usize,
    /// Labels as stored.
    pub labels: Vec<String>,
    /// Positions per marker, per frame.
    pub positions: Vec<Vec<Vector3<f64>>>,
    /// Anything the reader had to say.
    pub warnings: Vec<String>,
}

/// Why marker data could not be used.
#[derive(Debug, thiserror::Error)]
pub enum MarkerError {
    /// The C3D reader refused the file.
    #[error(transparent)]
    C3d(#[from] armdyn_c3d::Error),
    /// `POINT:UNITS` unknown and not stated.
    #[error("{}: unknown point units '{units}' (state them: [processing] point_units = \"mm\" in the subject file, or --units)", file.display())]
    UnknownUnits {
        /// The file.
        file: PathBuf,
        /// The stored unit text.
        units: String,
    },
    /// No usable frame rate.
    #[error("{}: no point frame rate", file.display())]
    NoRate {
        /// The file.
        file: PathBuf,
    },
    /// A file that could not be read.
    #[error("{}: {source}", file.display())]
    Io {
        /// The file.
        file: PathBuf,
        /// The error.
        source: std::io::Error,
    },
    /// A text input that could not be read (a special file, too large, not UTF-8).
    #[error(transparent)]
    Input(#[from] crate::input::InputError),
    /// A malformed TRC file.
    #[error("{}: line {line}: {message}", file.display())]
    Trc {
        /// The file.
        file: PathBuf,
        /// 1-based line number.
        line: usize,
        /// What is wrong.
        message: String,
    },
}

impl MarkerData {
    /// Reads a marker file by its extension: `.trc` (OpenSim / Motion Analysis) or C3D, in
    /// metres. `units` is the unit for a file that states none or an unknown one (SPEC §1: an
    /// unknown unit is an error unless the user states it); a file's own known unit always
    /// wins, and a differing `units` is then reported as a warning.
    pub fn read(path: &Path, units: Option<&str>) -> Result<Self, MarkerError> {
        let is_trc = path
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("trc"));
        if is_trc {
            // Read through a size limit; FIFOs, devices and folders are refused by type.
            let text = crate::input::read_trc(path)?;
            Self::from_trc(&text, path, units)
        } else {
            let c3d = armdyn_c3d::read_file(path, &armdyn_c3d::ReadOptions::default())?;
            Self::from_c3d(&c3d, path, units)
        }
    }

    /// Converts decoded C3D points (read without a unit override) to metres: `POINT:UNITS`
    /// when known, else `units`; invalid samples and NaN coordinates become NaN.
    pub fn from_c3d(
        c3d: &armdyn_c3d::C3d,
        path: &Path,
        units: Option<&str>,
    ) -> Result<Self, MarkerError> {
        let p = &c3d.points;
        let mut warnings: Vec<String> = c3d
            .warnings
            .iter()
            .filter(|w| !(units.is_some() && w.kind == armdyn_c3d::WarningKind::Units))
            .map(|w| w.to_string())
            .collect();
        let scale = resolve_units(&p.units, p.to_metres, units, path, &mut warnings)?;
        if !(p.rate_hz.is_finite() && p.rate_hz > 0.0) {
            return Err(MarkerError::NoRate {
                file: path.to_path_buf(),
            });
        }
        let positions = (0..p.count())
            .map(|i| {
                let (x, y, z) = (p.x(i), p.y(i), p.z(i));
                (0..p.frame_count)
                    .map(|f| Vector3::new(x[f], y[f], z[f]) * scale)
                    .collect()
            })
            .collect();
        Ok(MarkerData {
            source: path.to_path_buf(),
            rate_hz: p.rate_hz,
            first_frame: p.first_frame as usize,
            offset: 0,
            labels: p.labels.clone(),
            positions,
            warnings,
        })
    }

    /// Parses TRC text (tab- or comma-separated; `Units` mm, cm or m, else `units`). Empty
    /// cells are missing samples. The marker names of line 4 are used (the header's
    /// `NumMarkers` and `NumFrames` may disagree with the body: a warning says so). The first
    /// row's `Frame#` is the file's first frame number.
    pub fn from_trc(
        text: &str,
        path: &Path,
        units_override: Option<&str>,
    ) -> Result<Self, MarkerError> {
        let bad = |line: usize, message: String| MarkerError::Trc {
            file: path.to_path_buf(),
            line,
            message,
        };
        let lines: Vec<&str> = text.lines().collect();
        if lines.len() < 5 {
            return Err(bad(
                lines.len(),
                "a TRC file has at least 5 header lines".into(),
            ));
        }
        let sep = if lines[3].contains('\t') { '\t' } else { ',' };
        fn split(l: &str, sep: char) -> Vec<&str> {
            l.split(sep).map(str::trim).collect()
        }
        let cells = |l| split(l, sep);
        let keys = cells(lines[1]);
        let vals = cells(lines[2]);
        let get = |k: &str| {
            keys.iter()
                .position(|x| x.eq_ignore_ascii_case(k))
                .and_then(|i| vals.get(i).copied())
        };
        let rate: f64 = get("DataRate")
            .and_then(|v| v.parse().ok())
            .filter(|r: &f64| r.is_finite() && *r > 0.0)
            .ok_or_else(|| bad(3, "no positive DataRate".into()))?;
        let units = get("Units").unwrap_or("");
        let mut warnings = Vec::new();
        let scale = resolve_units(
            units,
            units_scale(units),
            units_override,
            path,
            &mut warnings,
        )?;
        let names = cells(lines[3]);
        // Each named marker keeps its own slot: an unnamed slot is skipped, not shifted into.
        let (slots, labels): (Vec<usize>, Vec<String>) = names
            .iter()
            .skip(2)
            .step_by(3)
            .enumerate()
            .filter(|(_, n)| !n.is_empty())
            .map(|(slot, n)| (slot, n.to_string()))
            .unzip();
        if labels.is_empty() {
            return Err(bad(4, "no marker names".into()));
        }
        let mut positions: Vec<Vec<Vector3<f64>>> = vec![Vec::new(); labels.len()];
        let mut first_frame = None;
        for (li, line) in lines.iter().enumerate().skip(5) {
            let c = cells(line);
            if c.iter().all(|x| x.is_empty()) {
                continue;
            }
            if first_frame.is_none() {
                first_frame = Some(c[0].parse::<usize>().unwrap_or(1));
            }
            for (m, pos) in positions.iter_mut().enumerate() {
                let v = |k: usize| -> Result<f64, MarkerError> {
                    match c.get(2 + 3 * slots[m] + k).copied().unwrap_or("") {
                        "" => Ok(f64::NAN),
                        // The cell itself is not quoted: a message never echoes a file.
                        x => x.parse::<f64>().map_err(|_| {
                            bad(
                                li + 1,
                                format!(
                                    "column {}: not a number (marker {}, {})",
                                    2 + 3 * slots[m] + k + 1,
                                    labels[m],
                                    ["X", "Y", "Z"][k]
                                ),
                            )
                        }),
                    }
                };
                pos.push(Vector3::new(v(0)?, v(1)?, v(2)?) * scale);
            }
        }
        let frames = positions[0].len();
        if let Some(n) = get("NumFrames")
            .and_then(|v| v.parse::<usize>().ok())
            .filter(|&n| n != frames)
        {
            warnings.push(format!(
                "the header says {n} frames, the file holds {frames}"
            ));
        }
        if let Some(n) = get("NumMarkers")
            .and_then(|v| v.parse::<usize>().ok())
            .filter(|&n| n != labels.len())
        {
            warnings.push(format!(
                "the header says {n} markers, {} are named",
                labels.len()
            ));
        }
        Ok(MarkerData {
            source: path.to_path_buf(),
            rate_hz: rate,
            first_frame: first_frame.unwrap_or(1),
            offset: 0,
            labels,
            positions,
            warnings,
        })
    }

    /// Number of frames.
    pub fn frame_count(&self) -> usize {
        self.positions.first().map_or(0, Vec::len)
    }

    /// The frames' clock: rate, the file's frame numbers and times.
    pub fn timeline(&self) -> Timeline {
        Timeline {
            rate_hz: self.rate_hz,
            first_frame: self.first_frame,
            offset: self.offset,
            frames: self.frame_count(),
        }
    }

    /// Keeps the frames `range` (indices into the data as it is now), so that the file's frame
    /// numbers and times stay those of the uncropped file.
    pub fn crop(&mut self, range: std::ops::Range<usize>) {
        let n = self.frame_count();
        let (a, b) = (range.start.min(n), range.end.min(n).max(range.start.min(n)));
        for p in &mut self.positions {
            p.truncate(b);
            p.drain(..a);
        }
        self.offset += a;
    }

    /// The index of canonical marker `name`: through the subject's label map if it names it,
    /// else an exact label, else a label whose part after a `Subject:` prefix matches.
    pub fn find(&self, name: &str, map: &BTreeMap<String, String>) -> Option<usize> {
        let wanted = map.get(name).map_or(name, String::as_str);
        self.labels.iter().position(|l| l == wanted).or_else(|| {
            self.labels
                .iter()
                .position(|l| l.rsplit(':').next() == Some(wanted))
        })
    }

    /// The mean position over the frames where the marker is present (None if never).
    pub fn mean(&self, i: usize) -> Option<Vector3<f64>> {
        let (sum, n) = self.positions[i]
            .iter()
            .filter(|p| p.iter().all(|c| c.is_finite()))
            .fold((Vector3::zeros(), 0usize), |(s, n), p| (s + p, n + 1));
        (n > 0).then(|| sum / n as f64)
    }
}

/// The scale to metres of a file whose unit text is `stored` (known as `known`, metres per
/// unit, when it is a length unit), given the user's `stated` unit. The one rule, for every
/// file (static, functional and dynamic trials alike): the file's own known unit wins; the
/// stated unit applies only where the file's unit is missing or unknown; a stated unit that
/// differs from the file's is reported, not applied.
fn resolve_units(
    stored: &str,
    known: Option<f64>,
    stated: Option<&str>,
    path: &Path,
    warnings: &mut Vec<String>,
) -> Result<f64, MarkerError> {
    let stated_scale = match stated {
        Some(u) => Some(units_scale(u).ok_or_else(|| MarkerError::UnknownUnits {
            file: path.to_path_buf(),
            units: u.to_string(),
        })?),
        None => None,
    };
    match (known, stated_scale) {
        (Some(k), Some(s)) => {
            if (k - s).abs() > 1e-12 * k {
                warnings.push(format!(
                    "the file states its unit as '{stored}': the stated unit '{}' is not applied (it is used only for files whose unit is missing or unknown)",
                    stated.unwrap_or_default()
                ));
            }
            Ok(k)
        }
        (Some(k), None) => Ok(k),
        (None, Some(s)) => Ok(s),
        (None, None) => Err(MarkerError::UnknownUnits {
            file: path.to_path_buf(),
            units: stored.to_string(),
        }),
    }
}

/// The clock of a trial's frames: the rate as the file states it, the file's own frame
/// numbers, and times on the file's clock (0 at its first stored frame), also after cropping.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Timeline {
    /// Frame rate, Hz.
    pub rate_hz: f64,
    /// The file's number for its first stored frame.
    pub first_frame: usize,
    /// Index in the file of the first frame held (0, or where a crop starts).
    pub offset: usize,
    /// Frames held.
    pub frames: usize,
}

impl Timeline {
    /// The file's number of held frame `k`.
    pub fn frame_number(&self, k: usize) -> usize {
        self.first_frame + self.offset + k
    }

    /// The time of held frame `k` on the file's clock, s.
    pub fn time_s(&self, k: usize) -> f64 {
        (self.offset + k) as f64 / self.rate_hz
    }

    /// The held frames `a..=b` as the file counts them, with their times.
    pub fn span(&self, a: usize, b: usize) -> crate::warning::FrameSpan {
        crate::warning::FrameSpan {
            first: self.frame_number(a),
            last: self.frame_number(b),
            start_s: self.time_s(a),
            end_s: self.time_s(b),
        }
    }

    /// The rate as the file gives it: a C3D file stores it as a float32, so 59.94 Hz is
    /// printed as 59.94, not 59.93999862670898.
    pub fn rate_text(&self) -> String {
        rate_text(self.rate_hz)
    }
}

/// A rate as its file gives it (see [`Timeline::rate_text`]).
pub fn rate_text(rate_hz: f64) -> String {
    let single = rate_hz as f32;
    if f64::from(single) == rate_hz {
        format!("{single}")
    } else {
        format!("{rate_hz}")
    }
}

/// Metres per unit for TRC `Units` (mm, cm, m; case-insensitive).
pub fn units_scale(units: &str) -> Option<f64> {
    armdyn_c3d::points::units_to_metres(units)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn trc_tab_and_comma_forms() {
        let tab = "PathFileType\t4\t(X/Y/Z)\tx.trc\nDataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\n120\t120\t3\t2\tmm\nFrame#\tTime\tA\t\t\tB\t\t\nx\t\tX1\tY1\tZ1\tX2\tY2\tZ2\n1\t0\t1\t2\t3\t4\t5\t6\n2\t0.01\t1\t2\t3\t\t\t\n";
        let m = MarkerData::from_trc(tab, Path::new("x.trc"), None).unwrap();
        assert_eq!(m.labels, ["A", "B"]);
        assert_eq!(m.rate_hz, 120.0);
        assert_eq!(m.frame_count(), 2);
        assert!((m.positions[1][0].y - 0.005).abs() < 1e-15);
        assert!(
            m.positions[1][1].x.is_nan(),
            "an empty cell is missing, not zero"
        );
        assert!(m.warnings[0].contains("3 frames"), "{:?}", m.warnings);
        let comma = tab.replace('\t', ",");
        let c = MarkerData::from_trc(&comma, Path::new("x.trc"), None).unwrap();
        assert_eq!(format!("{:?}", c.positions), format!("{:?}", m.positions));
        // An unnamed slot between two markers does not shift the second one.
        let gap = tab
            .replace("\tB\t", "\t\t\t\tB\t")
            .replace("\t4\t5\t6", "\t9\t9\t9\t4\t5\t6");
        let g = MarkerData::from_trc(&gap, Path::new("x.trc"), None).unwrap();
        assert_eq!(g.labels, ["A", "B"]);
        assert!(
            (g.positions[1][0].x - 0.004).abs() < 1e-15,
            "{:?}",
            g.positions[1][0]
        );
        let e = MarkerData::from_trc(&tab.replace("\t5\t", "\tfive\t"), Path::new("x.trc"), None)
            .unwrap_err();
        assert!(
            e.to_string().contains("line 6")
                && e.to_string()
                    .contains("column 7: not a number (marker B, Y)")
                && !e.to_string().contains("five"),
            "{e}"
        );
        let e = MarkerData::from_trc(&tab.replace("mm", "furlong"), Path::new("x.trc"), None)
            .unwrap_err();
        assert!(e.to_string().contains("furlong"), "{e}");
    }
}
