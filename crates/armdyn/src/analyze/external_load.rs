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
    let trial = markers.source.as_path();
    let mut ext = ExternalWrench::none(n);
    let Some(sensor) = subject.sensor.as_ref().filter(|s| s.side == cal.side) else {
        return Ok(ext);
    };
    let opts = subject.processing.tracking();
    let (f, m) = sensor_wrench(
        sensor,
        analogs,
        markers.rate_hz,
        trial,
        subject.processing.lowpass_hz,
        markers.offset,
        n,
    )?;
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
    let rotation = sensor.effective_rotation();
    let mount = Matrix3::from_fn(|i, j| rotation[i][j]);
    for k in 0..n {
        // Sensor → lab: the fixed rotation, or the markers' frame times the mounting.
        let r = carried.as_ref().map_or(mount, |c| c.rotation[k] * mount);
        let (fl, ml) = (r * f[k], r * m[k]);
        ext.force[k] = cal.mirror.map_or(fl, |mi| mi.polar(&fl));
        ext.moment[k] = cal.mirror.map_or(ml, |mi| mi.axial(&ml));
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
    /// marker frame times (NaN outside the recording), as channels at the marker rate named
    /// by the sensor's `channels`.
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
        // Read through a limit tied to the trial; special files are refused by type.
        let text = crate::input::read_sensor_csv(&path, frames, frame_rate_hz, csv.rate_hz)?;
        let mut cols: [Vec<f64>; 6] = Default::default();
        for (li, line) in text.lines().enumerate().skip(csv.header_rows) {
            if line.trim().is_empty() {
                continue;
            }
            let cells: Vec<&str> = line
                .split(if line.contains('\t') { '\t' } else { ',' })
                .map(str::trim)
                .collect();
            let get = |c: usize| -> Result<f64, AnalyzeError> {
                let cell = cells
                    .get(c)
                    .ok_or_else(|| err(format!("line {}: no column {c}", li + 1)))?;
                // The cell itself is not quoted: a message never echoes a file.
                cell.parse::<f64>()
                    .map_err(|_| err(format!("line {}, column {c}: not a number", li + 1)))
            };
            for (i, &c) in csv.force_columns.iter().enumerate() {
                cols[i].push(get(c)?);
            }
            for i in 0..3 {
                cols[3 + i].push(match csv.moment_columns {
                    Some(m) => get(m[i])?,
                    None => 0.0,
                });
            }
        }
        let n = cols[0].len();
        if n < 2 {
            return Err(err(format!("{n} samples")));
        }
        // Anti-alias: low-pass at the marker cutoff at the file's own rate, then sample.
        if lowpass_hz > 0.0 {
            let f = armdyn_signal::LowPass::winter(lowpass_hz, csv.rate_hz)
                .map_err(|e| err(format!("low-pass: {e}")))?;
            for c in cols.iter_mut() {
                *c = f.filtfilt(c);
            }
        }
        let data: Vec<Vec<f64>> = cols
            .iter()
            .map(|c| {
                (0..frames)
                    .map(|k| {
                        let s = (k as f64 / frame_rate_hz - csv.time_offset_s) * csv.rate_hz;
                        if s < 0.0 || s > (n - 1) as f64 {
                            return f64::NAN;
                        }
                        let i = (s.floor() as usize).min(n - 2);
                        let u = s - i as f64;
                        c[i] * (1.0 - u) + c[i + 1] * u
                    })
                    .collect()
            })
            .collect();
        Ok(AnalogChannels::from_channels(
            frame_rate_hz,
            sensor.channels.to_vec(),
            &data,
            lowpass_hz > 0.0,
        ))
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

/// The external wrench on the hand from the sensor's analog channels (SPEC §6) at the marker
/// frames, in the sensor frame: the force on the hand and the moment about the sensor origin
/// (`force_by_hand` already negated). The caller rotates it into the lab.
fn sensor_wrench(
    sensor: &SensorConfig,
    a: &AnalogChannels,
    point_rate: f64,
    file: &Path,
    lowpass_hz: f64,
    offset: usize,
    frames: usize,
) -> Result<ForceAndMoment, AnalyzeError> {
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
    for (c, col) in sampled.iter_mut().enumerate() {
        let channel = raw[c];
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
        let mut c = MarkerPreparation::columns(&trial.positions[i], None);
        let tl = trial.timeline();
        for g in prep.fill_and_smooth(&mut c) {
            let span = tl.span(g.start, g.start + g.len - 1);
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

/// The sensor origin at frame `k` in the arm's right-equivalent space.
fn sensor_point(
    sensor: &SensorConfig,
    mirror: Option<&Mirror>,
    poses: &TrialPoses,
    hand: &SegmentTrack,
    carried: Option<&SensorFrames>,
    k: usize,
) -> Vector3<f64> {
    if let Some(p) = sensor.origin_m {
        let p = Vector3::from(p);
        return mirror.map_or(p, |m| m.apply(&p));
    }
    let offset = Vector3::from(sensor.origin_offset_m.unwrap_or([0.0; 3]));
    if let Some(c) = carried {
        let p = c.origin[k] + c.rotation[k] * offset;
        return mirror.map_or(p, |m| m.apply(&p));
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
    track.origin[k] + track.rotation[k] * offset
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
