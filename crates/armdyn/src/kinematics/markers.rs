//! Marker trajectories of one trial in SI units, with the label resolution of docs/conventions.md §3/§9.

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
    /// The time of the file's first stored frame on the file's own clock, s: a TRC file's
    /// first `Time`, a C3D file's `(first_frame − 1) / rate` (Vicon Nexus's convention, so its
    /// events' times fall on their frames); 0 for data that never was a file.
    pub start_s: f64,
    /// Labels as stored.
    pub labels: Vec<String>,
    /// Positions per marker, per frame.
    pub positions: Vec<Vec<Vector3<f64>>>,
    /// Anything the reader had to say.
    pub warnings: Vec<String>,
    /// The lab's upward axis as the file states it (a C3D's `POINT:Y_SCREEN`, e.g. `+Z`), a
    /// unit vector; `None` where the file does not say.
    pub vertical_hint: Option<Vector3<f64>>,
}

/// The unit vector of a C3D screen-axis text (`+Z`, `-Y`, `Z`), or `None`.
pub fn screen_axis(text: &str) -> Option<Vector3<f64>> {
    let t = text.trim();
    let (sign, axis) = match t.strip_prefix('-') {
        Some(a) => (-1.0, a),
        None => (1.0, t.strip_prefix('+').unwrap_or(t)),
    };
    let mut v = Vector3::zeros();
    v[["X", "Y", "Z"]
        .iter()
        .position(|a| a.eq_ignore_ascii_case(axis.trim()))?] = sign;
    Some(v)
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
    /// A C3D file without 3-D points (an analog-only recording).
    #[error("{}: the file holds no 3-D points (POINT:USED and the header's point count are 0): an analog-only recording, not a marker trial", file.display())]
    NoPoints {
        /// The file.
        file: PathBuf,
    },
    /// A C3D file whose point section (the 3-D data) cannot be read.
    #[error("{}: unreadable point section (3-D data from byte offset {offset}): {reason}", file.display())]
    PointSection {
        /// The file.
        file: PathBuf,
        /// Byte offset of the data section.
        offset: usize,
        /// What is wrong.
        reason: String,
    },
    /// A marker name that resolves to more than one marker of a trial.
    #[error(
        "{}: {name} is ambiguous: label '{}' names markers #{} and #{} (in the file's order, from 1){}; rename one in the file, or map {name} to a label that names one marker in [labels]",
        file.display(),
        crate::input::escape_control(label),
        indices[0] + 1,
        indices[1] + 1,
        if indices.len() > 2 { format!(" and {} more", indices.len() - 2) } else { String::new() }
    )]
    AmbiguousLabel {
        /// The file.
        file: PathBuf,
        /// The canonical marker name.
        name: String,
        /// The label it resolves to.
        label: String,
        /// The 0-based indices of the markers with that label (at least two).
        indices: Vec<usize>,
    },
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
    /// metres. `units` is the unit for a file that states none or an unknown one (docs/conventions.md §1: an
    /// unknown unit is an error unless the user states it); a file's own known unit always
    /// wins, and a differing `units` is then reported as a warning.
    ///
    /// Memory: a TRC trial is decoded line by line, never held whole; a C3D's points are
    /// read without its analog samples and converted marker by marker while their arrays are
    /// released, so the peak stays near the size of [`MarkerData::positions`].
    pub fn read(path: &Path, units: Option<&str>) -> Result<Self, MarkerError> {
        let is_trc = path
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("trc"));
        if is_trc {
            Self::read_trc(path, units).map(|(m, _)| m)
        } else {
            let mut c3d = armdyn_c3d::read_file_points(path, &armdyn_c3d::ReadOptions::default())?;
            Self::take_from_c3d(&mut c3d, path, units)
        }
    }

    /// Reads a TRC file (whatever its extension), decoded line by line within
    /// [`crate::input::TRC_LIMIT`]; also returns its `Units` as written.
    pub fn read_trc(path: &Path, units: Option<&str>) -> Result<(Self, String), MarkerError> {
        // Read through a size limit; FIFOs, devices and folders are refused by type.
        let mut lines = crate::input::open_trc(path)?;
        let size = std::fs::metadata(path).map_or(0, |m| m.len());
        Self::parse_trc(
            |buf: &mut String| lines.next_line(buf).map_err(MarkerError::from),
            size,
            path,
            units,
        )
    }

    /// Converts decoded C3D points (read without a unit override) to metres: `POINT:UNITS`
    /// when known, else `units`; invalid samples and NaN coordinates become NaN. The points
    /// are copied; [`Self::take_from_c3d`] moves them.
    pub fn from_c3d(
        c3d: &armdyn_c3d::C3d,
        path: &Path,
        units: Option<&str>,
    ) -> Result<Self, MarkerError> {
        Self::convert_c3d(c3d, c3d.points.clone(), path, units)
    }

    /// As [`Self::from_c3d`], taking the points out of `c3d` (which keeps its header,
    /// parameters and analog channels): each marker's coordinates are released as soon as
    /// they are converted, so the C3D's arrays and the positions are never both held whole.
    ///
    /// `c3d.points` keeps its rate, first frame, units and scale (no markers are left in it):
    /// the analog channels' rate is the point rate times the samples per frame of the data
    /// layout ([`crate::analyze::AnalogChannels::take_from_c3d`]), also when `POINT:RATE`
    /// differs from the header's rate and `ANALOG:RATE` from both.
    pub fn take_from_c3d(
        c3d: &mut armdyn_c3d::C3d,
        path: &Path,
        units: Option<&str>,
    ) -> Result<Self, MarkerError> {
        let kept = armdyn_c3d::Points {
            units: c3d.points.units.clone(),
            to_metres: c3d.points.to_metres,
            rate_hz: c3d.points.rate_hz,
            first_frame: c3d.points.first_frame,
            scale: c3d.points.scale,
            ..Default::default()
        };
        let points = std::mem::replace(&mut c3d.points, kept);
        Self::convert_c3d(c3d, points, path, units)
    }

    fn convert_c3d(
        c3d: &armdyn_c3d::C3d,
        mut p: armdyn_c3d::Points,
        path: &Path,
        units: Option<&str>,
    ) -> Result<Self, MarkerError> {
        let mut warnings = c3d_reader_warnings(c3d, units.is_some());
        let unreadable = |reason: String| MarkerError::PointSection {
            file: path.to_path_buf(),
            offset: c3d.data_start_byte(),
            reason,
        };
        let (n, f) = (p.count(), p.frame_count);
        if n == 0 {
            return Err(MarkerError::NoPoints {
                file: path.to_path_buf(),
            });
        }
        if f == 0 {
            let why = c3d
                .warnings
                .iter()
                .find(|w| w.kind == armdyn_c3d::WarningKind::Truncated)
                .map_or_else(
                    || "the file declares no frame".to_string(),
                    |w| w.message.clone(),
                );
            return Err(unreadable(format!(
                "no frame of its {n} points could be read ({why})"
            )));
        }
        if p.xyz.len() != 3 * n * f {
            return Err(unreadable(format!(
                "{} coordinates for {n} points × {f} frames",
                p.xyz.len()
            )));
        }
        let scale = resolve_units(&p.units, p.to_metres, units, path, &mut warnings)?;
        if !(p.rate_hz.is_finite() && p.rate_hz > 0.0) {
            return Err(MarkerError::NoRate {
                file: path.to_path_buf(),
            });
        }
        // Invalid samples are NaN already: residuals and camera masks are not needed.
        p.residual = Vec::new();
        p.camera_mask = Vec::new();
        // Last marker first, each one's x, y, z released (the array shrunk) once converted.
        let mut positions: Vec<Vec<Vector3<f64>>> = Vec::with_capacity(n);
        for i in (0..n).rev() {
            let base = 3 * i * f;
            let (x, rest) = p.xyz[base..].split_at(f);
            let (y, z) = rest.split_at(f);
            positions.push(
                x.iter()
                    .zip(y)
                    .zip(z)
                    .map(|((x, y), z)| Vector3::new(*x, *y, *z) * scale)
                    .collect(),
            );
            p.xyz.truncate(base);
            p.xyz.shrink_to_fit();
        }
        positions.reverse();
        // Duplicate labels are among the C3D reader's warnings.
        let vertical_hint = c3d
            .parameters
            .get("POINT", "Y_SCREEN")
            .and_then(armdyn_c3d::Parameter::as_string)
            .and_then(|t| screen_axis(&t));
        Ok(MarkerData {
            source: path.to_path_buf(),
            rate_hz: p.rate_hz,
            first_frame: p.first_frame as usize,
            offset: 0,
            start_s: c3d_start_s(p.first_frame as usize, p.rate_hz),
            labels: std::mem::take(&mut p.labels),
            positions,
            warnings,
            vertical_hint,
        })
    }

    /// Parses TRC text (tab- or comma-separated; `Units` mm, cm or m, else `units`); see
    /// [`MarkerData::read`] for a file, which is decoded line by line.
    pub fn from_trc(
        text: &str,
        path: &Path,
        units_override: Option<&str>,
    ) -> Result<Self, MarkerError> {
        let mut lines = text.lines();
        Self::parse_trc(
            |buf: &mut String| {
                buf.clear();
                Ok(lines.next().map(|l| buf.push_str(l)).is_some())
            },
            text.len() as u64,
            path,
            units_override,
        )
        .map(|(m, _)| m)
    }

    /// The TRC parser, fed one line at a time by `next_line` (false at the end); `size` is
    /// the text's length, bytes (to bound the memory a malformed file may claim).
    ///
    /// Empty cells are missing samples. The marker names of line 4 are used (the header's
    /// `NumMarkers` and `NumFrames` may disagree with the body: a warning says so). The first
    /// row's `Frame#` is the file's first frame number; a `Frame#` that does not go up by one
    /// is a warning, a `Time` that does not strictly increase an error naming both lines.
    fn parse_trc(
        mut next_line: impl FnMut(&mut String) -> Result<bool, MarkerError>,
        size: u64,
        path: &Path,
        units_override: Option<&str>,
    ) -> Result<(Self, String), MarkerError> {
        let bad = |line: usize, message: String| MarkerError::Trc {
            file: path.to_path_buf(),
            line,
            message,
        };
        // The five header lines.
        let mut head: [String; 5] = Default::default();
        for (i, h) in head.iter_mut().enumerate() {
            if !next_line(h)? {
                return Err(bad(i, "a TRC file has at least 5 header lines".into()));
            }
        }
        let sep = if head[3].contains('\t') { '\t' } else { ',' };
        let keys: Vec<&str> = head[1].split(sep).map(str::trim).collect();
        let vals: Vec<&str> = head[2].split(sep).map(str::trim).collect();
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
        let declared_frames = get("NumFrames").and_then(|v| v.parse::<usize>().ok());
        let declared_markers = get("NumMarkers").and_then(|v| v.parse::<usize>().ok());
        // Each named marker keeps its own slot: an unnamed slot is skipped, not shifted into.
        let (slots, labels): (Vec<usize>, Vec<String>) = head[3]
            .split(sep)
            .map(str::trim)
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
        // Frames the text can hold (a row has at least two separators per marker): the
        // header's NumFrames is reserved only up to that.
        if let Some(n) = declared_frames {
            let fit = size / (2 * slots.last().map_or(1, |s| s + 1) as u64 + 2);
            for p in &mut positions {
                p.reserve_exact(n.min(fit as usize));
            }
        }
        let mut first_frame = None;
        let mut first_time: Option<f64> = None;
        // The file's start: the first row's Time, or the first Time given less the rows
        // before it at DataRate.
        let mut start_time: Option<f64> = None;
        let mut last_time: Option<(usize, f64)> = None; // line, Time
        let mut last_frame_no: Option<usize> = None;
        let mut frame_jumps = 0usize;
        let mut first_jump = None;
        let mut line = String::new();
        let mut li = 5;
        // The cells of a row as byte ranges into `line` (trimmed), reused from row to row.
        let mut spans: Vec<(usize, usize)> = Vec::new();
        while next_line(&mut line)? {
            li += 1;
            spans.clear();
            let mut at = 0;
            for c in line.split(sep) {
                let t = c.trim_start();
                let a = at + (c.len() - t.len());
                spans.push((a, a + t.trim_end().len()));
                at += c.len() + sep.len_utf8();
            }
            let cells = CellView {
                line: &line,
                spans: &spans,
            };
            if spans.iter().all(|(a, b)| a == b) {
                continue;
            }
            let frame_no = cells.get(0).unwrap_or("").parse::<usize>().ok();
            if first_frame.is_none() {
                first_frame = Some(frame_no.unwrap_or(1));
            }
            if let (Some(f0), Some(f1)) = (last_frame_no, frame_no)
                && f1 != f0 + 1
            {
                frame_jumps += 1;
                first_jump.get_or_insert((li, f0, f1));
            }
            last_frame_no = frame_no;
            match cells.get(1).unwrap_or("") {
                "" => {}
                t => {
                    let t = t
                        .parse::<f64>()
                        .ok()
                        .filter(|t| t.is_finite())
                        .ok_or_else(|| bad(li, "column 2: Time is not a finite number".into()))?;
                    if let Some((pl, t0)) = last_time
                        && t <= t0
                    {
                        return Err(bad(
                            li,
                            format!(
                                "Time {t} s is not after {t0} s on line {pl} ({}): the times must strictly increase",
                                if t == t0 {
                                    "a duplicated time"
                                } else {
                                    "the times go backwards"
                                }
                            ),
                        ));
                    }
                    first_time.get_or_insert(t);
                    start_time.get_or_insert(t - positions[0].len() as f64 / rate);
                    last_time = Some((li, t));
                }
            }
            for (m, pos) in positions.iter_mut().enumerate() {
                let v = |k: usize| -> Result<f64, MarkerError> {
                    match cells.get(2 + 3 * slots[m] + k).unwrap_or("") {
                        "" => Ok(f64::NAN),
                        // The cell itself is not quoted: a message never echoes a file.
                        x => x.parse::<f64>().map_err(|_| {
                            bad(
                                li,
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
            // Rows cut short cannot make the decoded data outgrow the text many times over.
            let decoded = positions[0].len() as u64 * labels.len() as u64 * 24;
            if decoded > 64 * size + (1 << 20) {
                return Err(bad(
                    li,
                    format!(
                        "{} rows of {} markers decode to more than 64 times the file's size: the rows lack their marker columns",
                        positions[0].len(),
                        labels.len()
                    ),
                ));
            }
        }
        for p in &mut positions {
            p.shrink_to_fit();
        }
        let frames = positions[0].len();
        if let Some(n) = declared_frames.filter(|&n| n != frames) {
            warnings.push(format!(
                "the header says {n} frames, the file holds {frames}"
            ));
        }
        if let Some(n) = declared_markers.filter(|&n| n != labels.len()) {
            warnings.push(format!(
                "the header says {n} markers, {} are named",
                labels.len()
            ));
        }
        if let Some((l, f0, f1)) = first_jump {
            warnings.push(format!(
                "Frame# does not go up by one {frame_jumps} time(s), first on line {l} (frame {f1} after {f0}): frames are counted on from the first row's Frame# at DataRate {rate} Hz"
            ));
        }
        if let (Some(t0), Some((l, t1))) = (first_time, last_time)
            && frames > 1
        {
            // The Time column against DataRate (within a frame: times are often rounded).
            let expected = (frames - 1) as f64 / rate;
            if ((t1 - t0) - expected).abs() > 1.0 / rate {
                warnings.push(format!(
                    "the Time column spans {:.4} s (to line {l}) over {frames} frames, but DataRate {rate} Hz makes it {expected:.4} s: the frames' times follow DataRate",
                    t1 - t0
                ));
            }
        }
        warnings.extend(duplicate_label_warnings(&labels));
        let units = units.to_string();
        Ok((
            MarkerData {
                source: path.to_path_buf(),
                rate_hz: rate,
                first_frame: first_frame.unwrap_or(1),
                offset: 0,
                // The file's Time column where it has one, else its Frame# at DataRate.
                start_s: start_time.unwrap_or_else(|| c3d_start_s(first_frame.unwrap_or(1), rate)),
                labels,
                positions,
                warnings,
                vertical_hint: None,
            },
            units,
        ))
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
            start_s: self.start_s,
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

    /// Every marker that canonical marker `name` resolves to, by the rules of [`Self::find`]
    /// (which takes the first): more than one when the label is duplicated in the file, or
    /// when its `Subject:` suffix matches several labels.
    pub fn matches(&self, name: &str, map: &BTreeMap<String, String>) -> Vec<usize> {
        let wanted = map.get(name).map_or(name, String::as_str);
        let exact: Vec<usize> = (0..self.labels.len())
            .filter(|&i| self.labels[i] == wanted)
            .collect();
        if !exact.is_empty() {
            return exact;
        }
        (0..self.labels.len())
            .filter(|&i| self.labels[i].rsplit(':').next() == Some(wanted))
            .collect()
    }

    /// Refuses a marker of `names` (canonical names, resolved through `map`) that names more
    /// than one marker of this trial: which one the analysis would take is a guess.
    pub fn check_unambiguous<S: AsRef<str>>(
        &self,
        names: impl IntoIterator<Item = S>,
        map: &BTreeMap<String, String>,
    ) -> Result<(), MarkerError> {
        for name in names {
            let name = name.as_ref();
            let found = self.matches(name, map);
            if found.len() > 1 {
                return Err(MarkerError::AmbiguousLabel {
                    file: self.source.clone(),
                    name: name.to_string(),
                    label: self.labels[found[0]].clone(),
                    indices: found,
                });
            }
        }
        Ok(())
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

/// The C3D reader's warnings that concern an arm analysis: all but those about force
/// platforms (armdyn uses no plate: a sensor's channels are read by their labels, a plate's
/// geometry and computed forces never), and but a units warning when the units are stated.
pub fn c3d_reader_warnings(c3d: &armdyn_c3d::C3d, units_stated: bool) -> Vec<String> {
    use armdyn_c3d::WarningKind;
    c3d.warnings
        .iter()
        .filter(|w| w.kind != WarningKind::ForcePlatform)
        .filter(|w| !(units_stated && w.kind == WarningKind::Units))
        .map(|w| w.to_string())
        .collect()
}

/// The time of a C3D file's first stored frame on its own clock, s: `(first_frame − 1) /
/// rate`, as Vicon Nexus counts it (frame 1 at 0 s; its events' times fall on their frames).
pub fn c3d_start_s(first_frame: usize, rate_hz: f64) -> f64 {
    first_frame.saturating_sub(1) as f64 / rate_hz
}

/// The clock of a trial's frames: the rate as the file states it, the file's own frame
/// numbers, and times on the file's own clock (a TRC file's `Time`, a C3D file's
/// `(frame − 1) / rate`), also after cropping.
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
    /// The time of the file's first stored frame on its own clock, s (see
    /// [`MarkerData::start_s`]).
    pub start_s: f64,
}

impl Timeline {
    /// The file's number of held frame `k`.
    pub fn frame_number(&self, k: usize) -> usize {
        self.first_frame + self.offset + k
    }

    /// The file's start in frame periods (`start_s · rate`), a whole number where it is
    /// one to within a millionth of a frame (so that times are whole frames over the rate,
    /// 0.24 s not 0.24000000000000002 s).
    fn start_periods(&self) -> f64 {
        let n = self.start_s * self.rate_hz;
        if (n - n.round()).abs() < 1e-6 {
            n.round()
        } else {
            n
        }
    }

    /// The time of held frame `k` on the file's own clock, s: the file's start plus `k`
    /// frames (after any crop) at the rate.
    pub fn time_s(&self, k: usize) -> f64 {
        (self.start_periods() + (self.offset + k) as f64) / self.rate_hz
    }

    /// The index in the file (not in the held frames) of the frame at time `t` on the
    /// file's clock, in frame periods (fractional between frames).
    pub fn file_index_at(&self, t: f64) -> f64 {
        t * self.rate_hz - self.start_periods()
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

/// The cells of one text row: byte ranges into the line.
struct CellView<'a> {
    line: &'a str,
    spans: &'a [(usize, usize)],
}

impl<'a> CellView<'a> {
    fn get(&self, i: usize) -> Option<&'a str> {
        self.spans.get(i).map(|&(a, b)| &self.line[a..b])
    }
}

/// A reader's warning per label that two or more markers share (empty labels aside): which
/// marker such a label means is ambiguous. A label the analysis uses is refused instead
/// ([`MarkerData::check_unambiguous`]).
fn duplicate_label_warnings(labels: &[String]) -> Vec<String> {
    let mut by_label: BTreeMap<&str, Vec<usize>> = BTreeMap::new();
    for (i, l) in labels.iter().enumerate().filter(|(_, l)| !l.is_empty()) {
        by_label.entry(l.as_str()).or_default().push(i);
    }
    by_label
        .into_iter()
        .filter(|(_, at)| at.len() > 1)
        .map(|(label, at)| {
            let list: Vec<String> = at.iter().map(|i| format!("#{}", i + 1)).collect();
            format!(
                "label '{}' is given to {} markers ({}, in the file's order, from 1): the analysis refuses it if it uses that label",
                crate::input::escape_control(label),
                at.len(),
                list.join(", ")
            )
        })
        .collect()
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
