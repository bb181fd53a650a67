//! External-load stage: the force/torque sensor's wrench on the hand at the marker frames, in
//! the arm's right-equivalent space — from a C3D's analog channels or a CSV file, scaled or
//! calibrated, bias-corrected, low-passed, sampled, rotated into the lab (fixed, carried by a
//! segment, or tracked by three markers), and acting at the sensor origin.

use super::AnalyzeError;
use crate::kinematics::Mirror;
use crate::kinematics::calibration::Calibration;
use crate::kinematics::markers::MarkerData;
use crate::kinematics::tracking::{SegmentTrack, TrackingOptions, TrialPoses};
use crate::model::ExternalWrench;
use crate::subject::{SensorConfig, SensorReports, SubjectFile, parse_segment_key};
use crate::warning::{Warning, WarningKind};
use armdyn_bsp::Segment;
use nalgebra::{Matrix3, Vector3};
use std::path::Path;

/// With no `[sensor]` nothing acts on the hands: said on every analysis (a forgotten table
/// would otherwise give loads silently short of the hand's force), as a note: the subject
/// file states it, and the loads are right for what it states.
pub(crate) fn no_sensor_warning(subject: &SubjectFile, file: &Path) -> Option<Warning> {
    subject.sensor.is_none().then(|| {
        Warning::new(
            WarningKind::Sensor,
            "no [sensor]: nothing is applied to the hands, so the joint loads are those of gravity and of the segments' own inertia only".to_string(),
        )
        .note()
        .file(file)
    })
}

/// The external wrench on arm `cal` through the trial's frames (none without a sensor on
/// that side). `markers` is the trial (its `offset` says where its frames start in the
/// uncropped file, which `analogs` covers).
pub(crate) fn hand_load(
    subject: &SubjectFile,
    cal: &Calibration,
    markers: &MarkerData,
    analogs: &AnalogChannels,
    poses: &TrialPoses,
    hand: &SegmentTrack,
    warnings: &mut Vec<Warning>,
) -> Result<ExternalWrench, AnalyzeError> {
    let n = markers.frame_count();
    let mut ext = ExternalWrench::none(n);
    let Some(sensor) = subject.sensor.as_ref().filter(|s| s.side == cal.side) else {
        return Ok(ext);
    };
    let opts = subject.tracking();
    let (f, m) = sensor_wrench(
        sensor,
        analogs,
        markers,
        subject.processing.lowpass_hz,
        warnings,
    )?;
    if let Some(cov) = &analogs.csv {
        coverage_warnings(cov, markers, warnings);
    }
    warnings.extend(bias_movement(sensor, markers, hand, cal.side));
    let carried = match &sensor.markers {
        Some(names) => Some(sensor_marker_frames(
            names,
            markers,
            &subject.labels,
            &opts,
            warnings,
        )?),
        None => None,
    };
    // A subject file states it (`validate`); a subject made in code may not.
    let rotation = sensor
        .stated_rotation()
        .map_err(|message| AnalyzeError::Sensor {
            file: markers.source.clone(),
            message: format!("sensor.rotation: {message}"),
        })?;
    let mount = Matrix3::from_fn(|i, j| rotation[i][j]);
    for k in 0..n {
        // Sensor → lab: the fixed rotation, or the markers' frame times the mounting.
        let r = carried.as_ref().map_or(mount, |c| c.rotation[k] * mount);
        ext.force[k] = r * f[k];
        ext.moment[k] = r * m[k];
        ext.point[k] = sensor_point(
            sensor,
            cal.mirror.as_ref(),
            poses,
            hand,
            carried.as_ref(),
            k,
        );
    }
    Ok(ext)
}

/// The most the hand may move during the sensor's bias window, m: the bias is the mean of a
/// load-free rest, and a hand moving 2 cm in it is not at rest (its weight and inertia, or a
/// push, end in the bias and are then removed from every frame).
pub const MAX_BIAS_MOVEMENT_M: f64 = 0.020;

/// A warning when the hand (the sensor's segment) moves more than [`MAX_BIAS_MOVEMENT_M`]
/// during the first `bias_seconds` of the recording (the frames of it that were analysed).
fn bias_movement(
    sensor: &crate::subject::SensorConfig,
    markers: &MarkerData,
    hand: &SegmentTrack,
    side: crate::model::Side,
) -> Option<Warning> {
    // The bias window, in frames of the recording; the analysed frames start at `offset`.
    let rest = (sensor.bias_seconds * markers.rate_hz).round() as usize;
    let end = rest.saturating_sub(markers.offset).min(hand.origin.len());
    let p: Vec<&Vector3<f64>> = hand.origin[..end]
        .iter()
        .filter(|p| p.iter().all(|c| c.is_finite()))
        .collect();
    let first = *p.first()?;
    let moved = p.iter().map(|q| (*q - first).norm()).fold(0.0, f64::max);
    if moved <= MAX_BIAS_MOVEMENT_M {
        return None;
    }
    let tl = markers.timeline();
    let span = tl.span(0, end - 1);
    Some(
        Warning::new(
            WarningKind::Sensor,
            format!(
                "{side} sensor: its bias is the mean of the first {} s of the recording ([sensor] bias_seconds), but the {} moves {:.0} mm there ({span}): it is not a load-free rest, and what the sensor measured then is removed from every frame — record a rest at the start, or shorten bias_seconds",
                sensor.bias_seconds,
                hand.kind.name(),
                moved * 1000.0
            ),
        )
        .side(side)
        .segment(hand.kind.name())
        .frames(span),
    )
}

/// Per frame, a force and a moment.
type ForceAndMoment = (Vec<Vector3<f64>>, Vec<Vector3<f64>>);

/// Analog channels of a trial: one flat array, channel after channel (so the samples of a
/// C3D file are taken over without a copy).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct AnalogChannels {
    /// Sample rate, Hz.
    pub rate_hz: f64,
    /// Channel labels.
    pub labels: Vec<String>,
    /// The samples, channel after channel: channel `i` is `data[i·samples .. (i+1)·samples]`
    /// ([`AnalogChannels::channel`]).
    pub data: Vec<f64>,
    /// Samples per channel.
    pub samples: usize,
    /// Already low-passed at the marker cutoff (CSV data filtered at their own rate before
    /// resampling): the sensor pipeline does not filter again.
    pub prefiltered: bool,
    /// For channels from a sensor CSV: what of the trial the file covers (the frames outside
    /// are NaN, and named in a warning).
    pub csv: Option<CsvCoverage>,
}

/// What a sensor CSV covers of its trial.
#[derive(Debug, Clone, PartialEq)]
pub struct CsvCoverage {
    /// The CSV file.
    pub file: std::path::PathBuf,
    /// Rows of numbers read.
    pub rows: usize,
    /// The first and last row's time on the sensor's clock, s.
    pub sensor_span_s: (f64, f64),
    /// The frames (indices into the uncropped trial) that the recording covers; empty when
    /// none.
    pub frames: std::ops::Range<usize>,
}

impl AnalogChannels {
    /// Channels from separate arrays (a shorter one is padded with NaN).
    pub fn from_channels(
        rate_hz: f64,
        labels: Vec<String>,
        channels: &[Vec<f64>],
        prefiltered: bool,
    ) -> Self {
        let samples = channels.iter().map(Vec::len).max().unwrap_or(0);
        let mut data = Vec::with_capacity(samples * channels.len());
        for c in channels {
            data.extend_from_slice(c);
            data.resize(data.len() + samples - c.len(), f64::NAN);
        }
        AnalogChannels {
            rate_hz,
            labels,
            data,
            samples,
            prefiltered,
            csv: None,
        }
    }

    /// The samples of channel `i` (empty if there is no such channel).
    pub fn channel(&self, i: usize) -> &[f64] {
        self.data
            .get(i * self.samples..(i + 1) * self.samples)
            .unwrap_or(&[])
    }

    /// The samples of channel `i`, to change them (empty if there is no such channel).
    pub fn channel_mut(&mut self, i: usize) -> &mut [f64] {
        let s = self.samples;
        self.data.get_mut(i * s..(i + 1) * s).unwrap_or(&mut [])
    }

    /// The channels as separate arrays (e.g. for the C3D writer).
    pub fn to_channels(&self) -> Vec<Vec<f64>> {
        (0..self.labels.len())
            .map(|i| self.channel(i).to_vec())
            .collect()
    }

    /// The analog channels of a C3D file (copied; [`Self::take_from_c3d`] moves them). The rate
    /// is the point rate times the analog samples per frame of the data layout the reader used
    /// (it warns when `ANALOG:RATE` disagrees).
    pub fn from_c3d(c3d: &armdyn_c3d::C3d) -> Self {
        AnalogChannels {
            rate_hz: Self::c3d_rate(c3d),
            labels: c3d.analogs.labels.clone(),
            data: c3d.analogs.data.clone(),
            samples: c3d.analogs.samples_per_channel(),
            prefiltered: false,
            csv: None,
        }
    }

    /// As [`Self::from_c3d`], moving the samples out of `c3d` instead of copying them.
    pub fn take_from_c3d(c3d: &mut armdyn_c3d::C3d) -> Self {
        let rate_hz = Self::c3d_rate(c3d);
        let a = &mut c3d.analogs;
        AnalogChannels {
            rate_hz,
            labels: a.labels.clone(),
            samples: a.samples_per_channel(),
            data: std::mem::take(&mut a.data),
            prefiltered: false,
            csv: None,
        }
    }

    fn c3d_rate(c3d: &armdyn_c3d::C3d) -> f64 {
        let layout_rate = c3d.points.rate_hz * c3d.analogs.samples_per_frame as f64;
        if layout_rate.is_finite() && layout_rate > 0.0 {
            layout_rate
        } else {
            c3d.analogs.rate_hz
        }
    }

    /// The sensor channels from a CSV file (`[sensor.csv]`), resampled linearly at the
    /// marker frame times (NaN outside the recording, see [`AnalogChannels::csv`]), as
    /// channels at the marker rate named by the sensor's `channels`.
    ///
    /// The file is parsed as it is read (the `csv` crate, within a size limit tied to the
    /// trial), so only the columns used are held. Refused, naming the file, the line and the
    /// column (counted from 0, as `force_columns`): a row of another width than the header (or
    /// the first row), a cell that is not a finite number (with a word on decimal commas where
    /// a cell looks like one), `;`-separated rows with decimal commas, and, with
    /// `time_column`, times that do not strictly increase, that step at another rate than
    /// `rate_hz` or that skip samples.
    pub fn from_csv(
        sensor: &SensorConfig,
        csv: &crate::subject::ForceCsv,
        trial: &Path,
        frame_rate_hz: f64,
        frames: usize,
        lowpass_hz: f64,
    ) -> Result<AnalogChannels, AnalyzeError> {
        // The same path the command line's input-as-output guard checks.
        let path = crate::input::sensor_csv_path(csv, trial);
        let err = |message: String| AnalyzeError::Sensor {
            file: path.clone(),
            message,
        };
        let mut table = read_csv_columns(&path, csv, frames, frame_rate_hz)?;
        let n = table.rows();
        // Anti-alias: low-pass at the marker cutoff at the file's own rate, then sample.
        if lowpass_hz > 0.0 {
            let f = armdyn_signal::LowPass::winter(lowpass_hz, csv.rate_hz)
                .map_err(|e| err(format!("low-pass: {e}")))?;
            let mut out = vec![f64::NAN; n];
            let mut scratch = armdyn_signal::Scratch::with_capacity(n);
            for c in table.columns.iter_mut() {
                f.filtfilt_into(c, &mut out, &mut scratch);
                std::mem::swap(c, &mut out);
            }
        }
        // Where each frame falls on the sensor's clock: the time column, else row / rate.
        let times = table.times.as_deref();
        let at = |i: usize| times.map_or(i as f64 / csv.rate_hz, |t| t[i]);
        let (t_first, t_last) = (at(0), at(n - 1));
        let mut cursor = 0usize;
        let mut covered = frames..frames;
        let mut weights: Vec<(usize, f64)> = Vec::with_capacity(frames);
        for k in 0..frames {
            let t = k as f64 / frame_rate_hz - csv.time_offset_s;
            if !(t >= t_first && t <= t_last) {
                weights.push((usize::MAX, f64::NAN));
                continue;
            }
            if covered.start == frames {
                covered.start = k;
            }
            covered.end = k + 1;
            let i = match times {
                None => ((t * csv.rate_hz).floor() as usize).min(n - 2),
                Some(ts) => {
                    // Frames go forward in time: the cursor only moves on.
                    while cursor + 2 < n && ts[cursor + 1] <= t {
                        cursor += 1;
                    }
                    cursor
                }
            };
            let u = ((t - at(i)) / (at(i + 1) - at(i))).clamp(0.0, 1.0);
            weights.push((i, u));
        }
        if covered.start == frames {
            covered = 0..0;
        }
        let resample = |c: &[f64]| -> Vec<f64> {
            weights
                .iter()
                .map(|&(i, u)| {
                    if i == usize::MAX {
                        f64::NAN
                    } else {
                        c[i] * (1.0 - u) + c[i + 1] * u
                    }
                })
                .collect()
        };
        let mut data: Vec<Vec<f64>> = table.columns.iter().map(|c| resample(c)).collect();
        if table.columns.len() == 3 {
            // No moment columns: a pure force at the sensor origin (zero moments where
            // there is a force).
            let zero: Vec<f64> = weights
                .iter()
                .map(|&(i, _)| if i == usize::MAX { f64::NAN } else { 0.0 })
                .collect();
            data.extend([zero.clone(), zero.clone(), zero]);
        }
        drop(table.columns);
        let mut a = AnalogChannels::from_channels(
            frame_rate_hz,
            sensor.channels.to_vec(),
            &data,
            lowpass_hz > 0.0,
        );
        a.csv = Some(CsvCoverage {
            file: path.clone(),
            rows: n,
            sensor_span_s: (t_first, t_last),
            frames: covered,
        });
        Ok(a)
    }

    /// The channel a sensor names `label`: an exact label first, else one equal ignoring
    /// surrounding blanks and case.
    fn index_of(&self, label: &str) -> Option<usize> {
        self.labels.iter().position(|l| l == label).or_else(|| {
            self.labels
                .iter()
                .position(|l| l.trim().eq_ignore_ascii_case(label))
        })
    }
}

/// The columns of a sensor CSV that the sensor uses: Fx, Fy, Fz (and Mx, My, Mz with
/// `moment_columns`), and the times with `time_column`.
struct CsvColumns {
    columns: Vec<Vec<f64>>,
    times: Option<Vec<f64>>,
}

impl CsvColumns {
    fn rows(&self) -> usize {
        self.columns[0].len()
    }
}

/// Reads the used columns of a sensor CSV as it streams through the `csv` crate (see
/// [`AnalogChannels::from_csv`] for what is refused).
fn read_csv_columns(
    path: &Path,
    csv: &crate::subject::ForceCsv,
    frames: usize,
    frame_rate_hz: f64,
) -> Result<CsvColumns, AnalyzeError> {
    use std::io::BufRead;
    let err = |message: String| AnalyzeError::Sensor {
        file: path.to_path_buf(),
        message,
    };
    // Read through a limit tied to the trial; special files are refused by type.
    let file = crate::input::open_sensor_csv(path, frames, frame_rate_hz, csv.rate_hz)?;
    let size = file.len_hint();
    let mut input = std::io::BufReader::with_capacity(1 << 16, file);
    // The separator, from the first line of numbers (tab, ';' or ',').
    let delimiter = {
        let head = match input.fill_buf() {
            Ok(h) => h,
            Err(e) => return Err(input.get_ref().error(e).into()),
        };
        let line = head
            .split(|&b| b == b'\n')
            .skip(csv.header_rows)
            .find(|l| l.iter().any(|b| !b.is_ascii_whitespace()))
            .unwrap_or(&[]);
        if line.contains(&b'\t') {
            b'\t'
        } else if line.contains(&b';') {
            b';'
        } else {
            b','
        }
    };
    let mut wanted: Vec<(usize, &str)> = csv
        .force_columns
        .iter()
        .zip(["Fx", "Fy", "Fz"])
        .map(|(&c, n)| (c, n))
        .collect();
    if let Some(m) = csv.moment_columns {
        wanted.extend(m.iter().zip(["Mx", "My", "Mz"]).map(|(&c, n)| (c, n)));
    }
    if let Some(t) = csv.time_column {
        wanted.push((t, "time"));
    }
    let mut reader = csv::ReaderBuilder::new()
        .has_headers(false)
        .flexible(true)
        .delimiter(delimiter)
        .trim(csv::Trim::All)
        .from_reader(input);
    let mut columns: Vec<Vec<f64>> = vec![Vec::new(); wanted.len()];
    let mut record = csv::ByteRecord::new();
    // The width rows must have: the last header line's, else the first row's.
    let mut width: Option<(usize, u64, &str)> = None;
    let mut prev_time: Option<(u64, f64)> = None;
    let mut max_step: (f64, u64, u64) = (0.0, 0, 0);
    let mut first_time = None;
    let sep_name = match delimiter {
        b'\t' => "tab",
        b';' => "';'",
        _ => "','",
    };
    loop {
        match reader.read_byte_record(&mut record) {
            Ok(true) => {}
            Ok(false) => break,
            Err(e) => {
                return Err(match e.into_kind() {
                    csv::ErrorKind::Io(io) => {
                        AnalyzeError::from(reader.get_ref().get_ref().error(io))
                    }
                    csv::ErrorKind::Utf8 { pos, .. } => err(format!(
                        "line {}: not UTF-8 text",
                        pos.map_or(0, |p| p.line())
                    )),
                    _ => err("not a readable CSV file".into()),
                });
            }
        }
        let line = record.position().map_or(0, |p| p.line());
        if line <= csv.header_rows as u64 {
            if record.len() > 1 {
                width = Some((record.len(), line, "the header"));
            }
            continue;
        }
        if record.iter().all(<[u8]>::is_empty) {
            continue;
        }
        let (w, wl, what) = *width.get_or_insert((record.len(), line, "the first row"));
        if record.len() != w {
            let hint = if delimiter != b';' && record.len() > w {
                " (decimal commas, as in 1,5 for 1.5, split values in two: save the file with '.' decimals)"
            } else {
                ""
            };
            return Err(err(format!(
                "line {line} has {} fields where {what} (line {wl}) has {w}: every row must have the same columns (separator {sep_name}){hint}",
                record.len()
            )));
        }
        if columns[0].is_empty() {
            // The columns asked for exist, and room for the rows the file can hold.
            if let Some(&(c, name)) = wanted.iter().find(|(c, _)| *c >= w) {
                return Err(err(format!(
                    "column {c} ({name}) is not in the file: its rows have {w} fields (columns 0–{}, separator {sep_name}); check force_columns, moment_columns and time_column",
                    w - 1
                )));
            }
            let row_bytes = record.as_slice().len() as u64 + w as u64;
            let rows = (size / row_bytes.max(1)).saturating_add(16).min(1 << 28) as usize;
            for c in &mut columns {
                c.reserve_exact(rows);
            }
        }
        for (col, &(c, name)) in columns.iter_mut().zip(&wanted) {
            let cell = &record[c];
            let value = std::str::from_utf8(cell)
                .ok()
                .and_then(|t| t.parse::<f64>().ok());
            match value {
                Some(v) if v.is_finite() => col.push(v),
                Some(_) => {
                    return Err(err(format!(
                        "line {line}, column {c} ({name}): not a finite number (NaN or infinity): the sensor must give a value at every sample"
                    )));
                }
                None => {
                    // The cell itself is not quoted: a message never echoes a file.
                    let comma = cell.contains(&b',')
                        && cell
                            .iter()
                            .all(|b| b.is_ascii_digit() || b"+-,eE".contains(b));
                    return Err(err(format!(
                        "line {line}, column {c} ({name}): not a number{}",
                        if comma {
                            " (it looks like a decimal comma: save the file with '.' decimals)"
                        } else {
                            ""
                        }
                    )));
                }
            }
        }
        if csv.time_column.is_some() {
            let t = *columns.last().and_then(|c| c.last()).unwrap_or(&f64::NAN);
            if let Some((pl, t0)) = prev_time {
                if t <= t0 {
                    return Err(err(format!(
                        "line {line}: time {t} s is not after {t0} s on line {pl} ({}): the times must strictly increase",
                        if t == t0 {
                            "a duplicated time"
                        } else {
                            "the times go backwards"
                        }
                    )));
                }
                if t - t0 > max_step.0 {
                    max_step = (t - t0, pl, line);
                }
            }
            first_time.get_or_insert(line);
            prev_time = Some((line, t));
        }
    }
    let n = columns[0].len();
    if n < 2 {
        return Err(err(format!(
            "{n} rows of numbers after the {} header rows: at least 2 are needed",
            csv.header_rows
        )));
    }
    for c in &mut columns {
        c.shrink_to_fit();
    }
    let times = if csv.time_column.is_some() {
        let t = columns.pop().unwrap_or_default();
        let mean = (t[n - 1] - t[0]) / (n - 1) as f64;
        let nominal = 1.0 / csv.rate_hz;
        // The filter and the size limit assume rate_hz: 1 % off is a wrong rate, not jitter.
        if (mean / nominal - 1.0).abs() > 0.01 {
            return Err(err(format!(
                "the time column steps {mean:.6} s on average ({:.4} Hz) from line {} to line {}, but [sensor.csv] rate_hz = {}: set rate_hz to the recording's rate",
                1.0 / mean,
                first_time.unwrap_or(0),
                prev_time.map_or(0, |p| p.0),
                csv.rate_hz
            )));
        }
        // A step of more than 1.5 samples is a dropped stretch: the low-pass, which assumes
        // evenly spaced samples, and the interpolation across it would invent the force.
        if max_step.0 > 1.5 * nominal {
            return Err(err(format!(
                "lines {}–{}: the time jumps {:.6} s, {:.1} samples at rate_hz = {}: samples are missing; fill the gap or split the recording",
                max_step.1,
                max_step.2,
                max_step.0,
                max_step.0 * csv.rate_hz,
                csv.rate_hz
            )));
        }
        Some(t)
    } else {
        None
    };
    Ok(CsvColumns { columns, times })
}

/// The external wrench on the hand from the sensor's analog channels (docs/conventions.md §6) at the marker
/// frames, in the sensor frame: the force on the hand and the moment about the sensor origin
/// (`force_by_hand` already negated). The caller rotates it into the lab.
fn sensor_wrench(
    sensor: &SensorConfig,
    a: &AnalogChannels,
    markers: &MarkerData,
    lowpass_hz: f64,
    warnings: &mut Vec<Warning>,
) -> Result<ForceAndMoment, AnalyzeError> {
    let (point_rate, file) = (markers.rate_hz, markers.source.as_path());
    let (offset, frames) = (markers.offset, markers.frame_count());
    let err = |message: String| AnalyzeError::Sensor {
        file: file.to_path_buf(),
        message,
    };
    if a.labels.is_empty() {
        return Err(err(format!(
            "the trial has no analog channels, so no sensor channels {:?} (this looks like a static trial; a dynamic trial with the sensor's channels, or a [sensor.csv] file, is needed)",
            sensor.channels
        )));
    }
    let ratio = a.rate_hz / point_rate;
    if !ratio.is_finite() || ratio < 1.0 || (ratio - ratio.round()).abs() > 1e-9 {
        return Err(err(format!(
            "the analog rate {} Hz is not an integer multiple of the marker rate {point_rate} Hz",
            a.rate_hz
        )));
    }
    let per_frame = ratio.round() as usize;
    let mut raw: Vec<&[f64]> = Vec::with_capacity(6);
    for label in &sensor.channels {
        let i = a.index_of(label).ok_or_else(|| {
            let shown: Vec<&str> = a.labels.iter().take(40).map(String::as_str).collect();
            err(format!(
                "channel '{label}' not found among the {} analog channels ({}{})",
                a.labels.len(),
                shown.join(", "),
                if a.labels.len() > 40 { ", …" } else { "" }
            ))
        })?;
        raw.push(a.channel(i));
    }
    let n = raw[0].len();
    if n == 0 || n < (offset + frames.saturating_sub(1)) * per_frame + 1 {
        return Err(err(format!(
            "{n} analog samples for {} frames at {per_frame} samples per frame",
            offset + frames
        )));
    }
    // Every step is linear, so the scale (or the calibration matrix M) and the bias b are
    // applied at the marker frames only, after the zero-lag low-pass, which is linear and keeps
    // constants: filter(M·x − b) = M·filter(x) − b. Channel by channel, the raw samples are
    // filtered through one reused buffer and sampled at the frames; the bias is M times the
    // raw channels' means over the load-free rest. (With gaps in the analog data the filter
    // runs over each channel's own finite stretches.)
    let rest = (sensor.bias_seconds * a.rate_hz).round() as usize;
    if sensor.bias_seconds > 0.0 {
        if rest == 0 {
            return Err(err("bias_seconds covers no sample".into()));
        }
        if rest > n {
            return Err(err(format!(
                "bias_seconds = {} s is longer than the recording ({:.3} s): no load-free rest to remove the bias from",
                sensor.bias_seconds,
                n as f64 / a.rate_hz
            )));
        }
    }
    let filter = if lowpass_hz > 0.0 && !a.prefiltered {
        Some(
            armdyn_signal::LowPass::winter(lowpass_hz, a.rate_hz)
                .map_err(|e| err(format!("low-pass: {e}")))?,
        )
    } else {
        None
    };
    let mut filtered = vec![f64::NAN; if filter.is_some() { n } else { 0 }];
    let mut scratch = armdyn_signal::Scratch::with_capacity(if filter.is_some() { n } else { 0 });
    let mut sampled: [Vec<f64>; 6] = Default::default();
    let mut rest_mean = [0.0; 6];
    let mut non_finite: Vec<(&str, NonFinite)> = Vec::new();
    for (c, col) in sampled.iter_mut().enumerate() {
        let channel = raw[c];
        if a.csv.is_none()
            && let Some(s) = NonFinite::of(
                &channel[offset * per_frame..((offset + frames) * per_frame).min(n)],
                per_frame,
            )
        {
            non_finite.push((sensor.channels[c].as_str(), s));
        }
        if sensor.bias_seconds > 0.0 {
            let (sum, count) = channel[..rest]
                .iter()
                .filter(|x| x.is_finite())
                .fold((0.0, 0usize), |(s, k), x| (s + x, k + 1));
            if count == 0 {
                return Err(err(format!(
                    "channel '{}' has no sample in the first {} s (bias)",
                    sensor.channels[c], sensor.bias_seconds
                )));
            }
            rest_mean[c] = sum / count as f64;
        }
        let source = match &filter {
            Some(f) => {
                // filtfilt_into writes the finite runs only: the rest must read NaN.
                filtered.fill(f64::NAN);
                f.filtfilt_into(channel, &mut filtered, &mut scratch);
                &filtered[..]
            }
            None => channel,
        };
        *col = (offset..offset + frames)
            .map(|k| source[(k * per_frame).min(n - 1)])
            .collect();
    }
    non_finite_warnings(&non_finite, markers, warnings);
    let scale = sensor.scale.unwrap_or([1.0; 6]);
    let to_units = |v: [f64; 6]| -> [f64; 6] {
        match &sensor.calibration {
            Some(m) => std::array::from_fn(|r| (0..6).map(|j| m[r][j] * v[j]).sum::<f64>()),
            None => std::array::from_fn(|c| v[c] * scale[c]),
        }
    };
    let bias = if sensor.bias_seconds > 0.0 {
        to_units(rest_mean)
    } else {
        [0.0; 6]
    };
    let mut cols: [Vec<f64>; 6] = std::array::from_fn(|_| Vec::with_capacity(frames));
    for v in (0..frames).map(|k| to_units(std::array::from_fn(|c| sampled[c][k]))) {
        for (col, (x, b)) in cols.iter_mut().zip(v.iter().zip(&bias)) {
            col.push(x - b);
        }
    }
    let sign = if sensor.reports == SensorReports::ForceByHand {
        -1.0
    } else {
        1.0
    };
    let [fx, fy, fz, mx, my, mz] = &cols;
    let vectors = |x: &[f64], y: &[f64], z: &[f64]| -> Vec<Vector3<f64>> {
        x.iter()
            .zip(y)
            .zip(z)
            .map(|((x, y), z)| sign * Vector3::new(*x, *y, *z))
            .collect()
    };
    Ok((vectors(fx, fy, fz), vectors(mx, my, mz)))
}

/// The NaN or infinite analog samples of one sensor channel over the held frames.
#[derive(Debug, Clone, Copy, PartialEq)]
struct NonFinite {
    /// Samples that are not finite.
    samples: usize,
    /// The first and last held frame they fall in.
    frames: (usize, usize),
    /// Held frames whose own sample (the one the frame takes) is not finite.
    blank: usize,
}

impl NonFinite {
    /// For `samples` starting at the first held frame, `per_frame` a frame; None when all are
    /// finite.
    fn of(samples: &[f64], per_frame: usize) -> Option<Self> {
        // The usual channel has none: one vectorised pass.
        if armdyn_signal::all_finite(samples) {
            return None;
        }
        let first = samples.iter().position(|x| !x.is_finite())?;
        let last = samples
            .iter()
            .rposition(|x| !x.is_finite())
            .unwrap_or(first);
        Some(NonFinite {
            samples: samples.iter().filter(|x| !x.is_finite()).count(),
            frames: (first / per_frame, last / per_frame),
            blank: samples
                .iter()
                .step_by(per_frame)
                .filter(|x| !x.is_finite())
                .count(),
        })
    }
}

/// One warning per set of sensor channels whose NaN or infinite samples fall alike (a lost
/// packet blanks all six at once): the channels, the frames as the file counts them and
/// their times, and how many frames lose their force (and loads).
fn non_finite_warnings(
    channels: &[(&str, NonFinite)],
    markers: &MarkerData,
    warnings: &mut Vec<Warning>,
) {
    let mut done = vec![false; channels.len()];
    for i in 0..channels.len() {
        if done[i] {
            continue;
        }
        let s = channels[i].1;
        let same: Vec<usize> = (i..channels.len())
            .filter(|&j| !done[j] && channels[j].1 == s)
            .collect();
        let names: Vec<String> = same
            .iter()
            .map(|&j| {
                done[j] = true;
                format!("'{}'", crate::input::escape_control(channels[j].0))
            })
            .collect();
        let span = markers.timeline().span(s.frames.0, s.frames.1);
        warnings.push(
            Warning::new(
                WarningKind::Sensor,
                format!(
                    "sensor channel{} {}: {} analog samples{} are NaN or infinite in {span}; the force is empty in {} frames there (their loads too), and the low-pass restarts around the gaps",
                    if names.len() > 1 { "s" } else { "" },
                    names.join(", "),
                    s.samples,
                    if names.len() > 1 { " each" } else { "" },
                    s.blank
                ),
            )
            .file(&markers.source)
            .frames(span),
        );
    }
}

/// Warnings for the held frames of the trial that a sensor CSV does not cover (before its
/// first row, after its last): their force, hence their loads, are empty.
fn coverage_warnings(cov: &CsvCoverage, markers: &MarkerData, warnings: &mut Vec<Warning>) {
    let (offset, n) = (markers.offset, markers.frame_count());
    if n == 0 {
        return;
    }
    let (a, b) = (cov.frames.start, cov.frames.end);
    let held = offset..offset + n;
    let covered = a.max(held.start)..b.min(held.end).max(a.max(held.start));
    let percent = 100.0 * covered.len() as f64 / n as f64;
    let tl = markers.timeline();
    let gaps = [
        (held.start, covered.start.min(held.end)),
        (covered.end.max(held.start), held.end),
    ];
    let gaps: Vec<_> = if covered.is_empty() {
        vec![(held.start, held.end)]
    } else {
        gaps.into_iter().filter(|(s, e)| e > s).collect()
    };
    for (s, e) in gaps {
        let span = tl.span(s - offset, e - 1 - offset);
        warnings.push(
            Warning::new(
                WarningKind::Sensor,
                format!(
                    "the sensor CSV {} ({} rows, {:.3}–{:.3} s on its clock) covers {percent:.1} % of the trial's {n} frames: {span} have no force, so their loads are empty (check time_offset_s and the recording's length)",
                    cov.file.display(),
                    cov.rows,
                    cov.sensor_span_s.0,
                    cov.sensor_span_s.1,
                )
            )
            .file(&cov.file)
            .frames(span),
        );
    }
}

/// The frame carried by a sensor's three markers, per frame, in the lab (NaN where a marker
/// is missing).
struct SensorFrames {
    rotation: Vec<Matrix3<f64>>,
    origin: Vec<Vector3<f64>>,
}

/// The sensor's marker frames (`[sensor] markers`): the markers are gap-filled and low-passed
/// like the segments' ([`MarkerPreparation`]), then
/// [`crate::kinematics::frames::from_three_markers`] per frame.
fn sensor_marker_frames(
    names: &[String; 3],
    trial: &MarkerData,
    labels: &std::collections::BTreeMap<String, String>,
    opts: &TrackingOptions,
    warnings: &mut Vec<Warning>,
) -> Result<SensorFrames, AnalyzeError> {
    use crate::kinematics::tracking::{MarkerPreparation, marker_filter};
    let n = trial.frame_count();
    let filter = marker_filter(opts, trial.rate_hz, &trial.source)?;
    let mut prep = MarkerPreparation::new(filter, opts.max_gap_frames, n);
    let mut cols = Vec::with_capacity(3);
    for name in names {
        let i = trial
            .find(name, labels)
            .ok_or_else(|| AnalyzeError::Sensor {
                file: trial.source.clone(),
                message: format!(
                    "sensor marker '{name}' is not in the trial ([sensor] markers = {names:?})"
                ),
            })?;
        let (c, filled) = prep.prepare_marker(&trial.positions[i], &trial.timeline());
        for span in filled {
            warnings.push(
                Warning::new(
                    WarningKind::GapCubicFilled,
                    format!("sensor marker {name}: gap in {span} filled by a cubic"),
                )
                .file(&trial.source)
                .markers(std::slice::from_ref(name))
                .frames(span),
            );
        }
        cols.push(c);
    }
    let at = |m: usize, k: usize| Vector3::new(cols[m][0][k], cols[m][1][k], cols[m][2][k]);
    let nan = (Matrix3::repeat(f64::NAN), Vector3::repeat(f64::NAN));
    let (rotation, origin): (Vec<_>, Vec<_>) = (0..n)
        .map(|k| {
            crate::kinematics::frames::from_three_markers(&at(0, k), &at(1, k), &at(2, k))
                .map_or(nan, |f| (f.rotation, f.origin))
        })
        .unzip();
    let missing: Vec<usize> = (0..n).filter(|&k| origin[k].x.is_nan()).collect();
    if let (Some(&first), Some(&last)) = (missing.first(), missing.last()) {
        let span = trial.timeline().span(first, last);
        warnings.push(
            Warning::new(
                WarningKind::Sensor,
                format!(
                    "the sensor markers {} give no frame in {} frames of {span}; their loads are empty",
                    names.join(", "),
                    missing.len()
                ),
            )
            .file(&trial.source)
            .markers(names)
            .frames(span),
        );
    }
    Ok(SensorFrames { rotation, origin })
}

/// The sensor origin at frame `k` in the physical lab (a left arm's segment poses are those of
/// its right-equivalent arm: reflected back by `mirror`).
fn sensor_point(
    sensor: &SensorConfig,
    mirror: Option<&Mirror>,
    poses: &TrialPoses,
    hand: &SegmentTrack,
    carried: Option<&SensorFrames>,
    k: usize,
) -> Vector3<f64> {
    if let Some(p) = sensor.origin_m {
        return Vector3::from(p);
    }
    let offset = Vector3::from(sensor.origin_offset_m.unwrap_or([0.0; 3]));
    if let Some(c) = carried {
        return c.origin[k] + c.rotation[k] * offset;
    }
    let seg = sensor
        .origin
        .as_deref()
        .and_then(parse_segment_key)
        .map(|(_, s)| s);
    let track = match seg {
        Some(Segment::UpperArm) => &poses.upper_arm,
        Some(Segment::Forearm) => &poses.forearm,
        Some(Segment::Thorax) => match &poses.thorax {
            Some(t) => t,
            // Not tracked: the point, hence the loads, are unknown (empty cells).
            None => return Vector3::repeat(f64::NAN),
        },
        _ => hand,
    };
    let p = track.origin[k] + track.rotation[k] * offset;
    mirror.map_or(p, |m| m.apply(&p))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn force_csv_is_resampled_and_bad_cells_are_named() {
        use crate::subject::ForceCsv;
        let dir = std::env::temp_dir().join(format!("armdyn-csv-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(dir.join("t1-forces.csv"), "h\n0,1,2,3\n0,3,4,5\n0,5,6,7\n").unwrap();
        let sensor: SensorConfig = toml::from_str("side = \"r\"\norigin = \"r_hand\"").unwrap();
        let csv = ForceCsv {
            file: "{trial}-forces.csv".into(),
            rate_hz: 10.0,
            force_columns: [1, 2, 3],
            moment_columns: None,
            time_offset_s: 0.05,
            header_rows: 1,
            time_column: None,
        };
        // Frames at 20 Hz: t = 0, 0.05, 0.1, 0.15 → sensor t = −0.05 (none), 0, 0.05, 0.1.
        let a = AnalogChannels::from_csv(&sensor, &csv, &dir.join("t1.c3d"), 20.0, 4, 0.0).unwrap();
        assert!(a.channel(0)[0].is_nan());
        for (got, want) in a.channel(0)[1..].iter().zip([1.0, 2.0, 3.0]) {
            assert!((got - want).abs() < 1e-12, "{got} vs {want}");
        }
        assert_eq!(a.channel(3)[2], 0.0, "no moment columns: a pure force");
        std::fs::write(dir.join("t1-forces.csv"), "h\n0,1,x,3\n").unwrap();
        let e = AnalogChannels::from_csv(&sensor, &csv, &dir.join("t1.c3d"), 20.0, 4, 0.0)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("t1-forces.csv") && e.contains("line 2, column 2"),
            "{e}"
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
