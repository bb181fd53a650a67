//! The writer: Intel processor, float storage, points with residuals, analog channels,
//! events, the parameters other readers need, label continuation (> 255 labels) and long
//! files (> 65 535 frames).

use crate::dec::Processor;
use crate::error::Error;
use crate::events::Event;
use crate::header::{Header, HeaderEvent, ParameterSectionHeader};
use crate::parameters::{Parameter, Parameters};
use std::io::Write;
use std::path::Path;

/// The highest point (frame) rate the writer accepts, Hz: a million frames per second, above
/// any motion-capture or high-speed camera system. Higher rates are a unit mix-up, and past
/// `f32::MAX` the header and `POINT:RATE` would store infinity.
pub const MAX_POINT_RATE_HZ: f64 = 1e6;

/// A value for a message: in exponent form when very large or small (`1e300`, not its 301
/// digits).
fn value_text(v: f64) -> String {
    if v.is_finite() && v != 0.0 && !(1e-3..1e6).contains(&v.abs()) {
        format!("{v:e}")
    } else {
        format!("{v}")
    }
}

/// Builder for a C3D file.
///
/// Points are given per marker as a vector over frames of `[x, y, z]` in `units`; NaN (any
/// coordinate) marks a missing sample, written with residual −1. Residuals, when given, are
/// stored in the residual byte with a resolution of `|POINT:SCALE|`, which the writer picks as
/// `max residual / 255` (override with [`C3dWriter::point_scale`]). Analog channels are written
/// as floats with scale 1 and offset 0, so they read back exactly (to f32 precision).
#[derive(Debug, Clone, Default)]
pub struct C3dWriter {
    point_rate: f64,
    first_frame: u32,
    frames: Option<usize>,
    labels: Vec<String>,
    descriptions: Vec<String>,
    units: String,
    points: Vec<Vec<[f64; 3]>>,
    residuals: Option<Vec<Vec<f32>>>,
    point_scale: Option<f32>,
    analog_rate: f64,
    analog_labels: Vec<String>,
    analog_units: Vec<String>,
    analog: Vec<Vec<f64>>,
    events: Vec<Event>,
    extra: Vec<(String, Parameter)>,
    rotation_labels: Vec<String>,
    /// Per signal, per frame: the 4×4 pose (row-major), or `None` where it has no pose.
    rotations: Vec<Vec<Option<[[f64; 4]; 4]>>>,
}

fn chunked_strings(p: &mut Parameters, group: &str, base: &str, v: &[String]) {
    let chunks: Vec<&[String]> = if v.is_empty() {
        vec![&[]]
    } else {
        v.chunks(255).collect()
    };
    for (k, c) in chunks.iter().enumerate() {
        let name = if k == 0 {
            base.to_string()
        } else {
            format!("{base}{}", k + 1)
        };
        p.set(group, Parameter::strings(name, c));
    }
}

fn chunked_floats(p: &mut Parameters, group: &str, base: &str, v: &[f32]) {
    let chunks: Vec<&[f32]> = if v.is_empty() {
        vec![&[]]
    } else {
        v.chunks(255).collect()
    };
    for (k, c) in chunks.iter().enumerate() {
        let name = if k == 0 {
            base.to_string()
        } else {
            format!("{base}{}", k + 1)
        };
        p.set(group, Parameter::floats(name, vec![c.len()], c.to_vec()));
    }
}

fn chunked_ints(p: &mut Parameters, group: &str, base: &str, v: &[i16]) {
    let chunks: Vec<&[i16]> = if v.is_empty() {
        vec![&[]]
    } else {
        v.chunks(255).collect()
    };
    for (k, c) in chunks.iter().enumerate() {
        let name = if k == 0 {
            base.to_string()
        } else {
            format!("{base}{}", k + 1)
        };
        p.set(group, Parameter::ints(name, vec![c.len()], c.to_vec()));
    }
}

impl C3dWriter {
    /// A writer for a trial at `point_rate_hz` frames per second.
    pub fn new(point_rate_hz: f64) -> Self {
        C3dWriter {
            point_rate: point_rate_hz,
            first_frame: 1,
            ..Default::default()
        }
    }

    /// Number of the first frame (default 1).
    pub fn first_frame(mut self, n: u32) -> Self {
        self.first_frame = n;
        self
    }

    /// Number of frames, for files without points (otherwise taken from the points).
    pub fn frames(mut self, n: usize) -> Self {
        self.frames = Some(n);
        self
    }

    /// Points: labels, units (`mm`, `m` …) and per-marker positions over frames.
    pub fn points(mut self, labels: Vec<String>, units: &str, data: Vec<Vec<[f64; 3]>>) -> Self {
        self.labels = labels;
        self.units = units.to_string();
        self.points = data;
        self
    }

    /// Point descriptions (optional).
    pub fn descriptions(mut self, d: Vec<String>) -> Self {
        self.descriptions = d;
        self
    }

    /// Per-marker residuals over frames (optional; negative = invalid).
    pub fn residuals(mut self, r: Vec<Vec<f32>>) -> Self {
        self.residuals = Some(r);
        self
    }

    /// Override the (negative) point scale, i.e. the residual resolution.
    pub fn point_scale(mut self, s: f32) -> Self {
        self.point_scale = Some(-s.abs());
        self
    }

    /// Analog channels at `rate_hz` (an integer multiple of the point rate), each holding
    /// `frames × rate_hz / point_rate` samples.
    pub fn analogs(
        mut self,
        rate_hz: f64,
        labels: Vec<String>,
        units: Vec<String>,
        channels: Vec<Vec<f64>>,
    ) -> Self {
        self.analog_rate = rate_hz;
        self.analog_labels = labels;
        self.analog_units = units;
        self.analog = channels;
        self
    }

    /// Add an event (label, time in seconds from the first frame).
    pub fn event(mut self, label: &str, time_s: f64) -> Self {
        self.events.push(Event::new(label, time_s));
        self
    }

    /// Add an event with its context and description.
    pub fn event_full(mut self, e: Event) -> Self {
        self.events.push(e);
        self
    }

    /// A `ROTATION` group (Theia3D/Visual3D, [`crate::rotations`]): per signal `labels[i]`,
    /// per frame its 4×4 pose (row-major, local → lab, translation in the point unit), or
    /// `None` where it has no pose (written as NaN entries with residual −1, as Theia3D
    /// does). Stored after the point and analog data, at the point rate (`RATIO` 1). The
    /// translations are in `POINT:UNITS` (for a file without points:
    /// `.points(vec![], "mm", vec![]).frames(n)`).
    pub fn rotations(
        mut self,
        labels: Vec<String>,
        poses: Vec<Vec<Option<[[f64; 4]; 4]>>>,
    ) -> Self {
        self.rotation_labels = labels;
        self.rotations = poses;
        self
    }

    /// Add (or replace) any parameter.
    pub fn parameter(mut self, group: &str, p: Parameter) -> Self {
        self.extra.push((group.to_string(), p));
        self
    }

    fn layout(&self) -> Result<(usize, usize), Error> {
        let err = |m: String| Err(Error::Write(m));
        if !(self.point_rate.is_finite()
            && self.point_rate > 0.0
            && self.point_rate <= MAX_POINT_RATE_HZ)
        {
            return err(format!(
                "point rate {} Hz is not a frame rate (more than 0 and at most {MAX_POINT_RATE_HZ:e} Hz)",
                value_text(self.point_rate)
            ));
        }
        if self.labels.len() != self.points.len() {
            return err(format!(
                "{} point labels for {} markers",
                self.labels.len(),
                self.points.len()
            ));
        }
        let frames = match (self.points.first(), self.frames) {
            (Some(p), _) => p.len(),
            (None, Some(n)) => n,
            (None, None) => {
                let spf = (self.analog_rate / self.point_rate).round().max(1.0) as usize;
                self.analog.first().map_or(0, |c| c.len() / spf)
            }
        };
        if let Some((i, _)) = self
            .points
            .iter()
            .enumerate()
            .find(|(_, p)| p.len() != frames)
        {
            return err(format!(
                "marker {} ({}) has {} frames, marker 0 has {frames}",
                i,
                self.labels[i],
                self.points[i].len()
            ));
        }
        if let Some(r) = &self.residuals
            && (r.len() != self.points.len() || r.iter().any(|r| r.len() != frames))
        {
            return err("residuals must have one vector of `frames` values per marker".into());
        }
        if self.points.len() > 65535 {
            return err(format!("{} points (at most 65535)", self.points.len()));
        }
        let spf = if self.analog.is_empty() {
            0
        } else {
            let ratio = self.analog_rate / self.point_rate;
            if !(ratio.is_finite() && ratio >= 1.0 && (ratio - ratio.round()).abs() < 1e-9) {
                return err(format!(
                    "analog rate {} Hz is not an integer multiple of the point rate {} Hz",
                    self.analog_rate, self.point_rate
                ));
            }
            // The header stores the analog samples per frame in 16 bits.
            if ratio > 65535.0 {
                return err(format!(
                    "analog rate {} Hz is {} × the point rate {} Hz (at most 65535 analog samples per frame)",
                    value_text(self.analog_rate),
                    value_text(ratio),
                    value_text(self.point_rate)
                ));
            }
            ratio.round() as usize
        };
        if self.analog_labels.len() != self.analog.len() {
            return err(format!(
                "{} analog labels for {} channels",
                self.analog_labels.len(),
                self.analog.len()
            ));
        }
        if let Some((i, c)) = self
            .analog
            .iter()
            .enumerate()
            .find(|(_, c)| c.len() != frames * spf)
        {
            return err(format!(
                "analog channel {i} has {} samples, expected {frames} frames × {spf}",
                c.len()
            ));
        }
        if self.analog.len() * spf > 65535 {
            return err("more than 65535 analog samples per frame".into());
        }
        if self.events.len() > 255 {
            return err(format!("{} events (at most 255)", self.events.len()));
        }
        if self.first_frame > 65535 {
            return err(format!("first frame {} > 65535", self.first_frame));
        }
        if self.rotation_labels.len() != self.rotations.len()
            || self.rotations.iter().any(|r| r.len() != frames)
        {
            return err(format!(
                "{} rotation labels for {} signals; each needs {frames} frames",
                self.rotation_labels.len(),
                self.rotations.len()
            ));
        }
        if !self.rotations.is_empty() && (frames > 65535 || self.rotations.len() > 32767) {
            return err("ROTATION data: at most 65535 frames and 32767 signals".into());
        }
        Ok((frames, spf))
    }

    fn residual_scale(&self) -> f32 {
        if let Some(s) = self.point_scale {
            return s;
        }
        let max = self
            .residuals
            .iter()
            .flatten()
            .flatten()
            .copied()
            .filter(|r| r.is_finite())
            .fold(0.0f32, f32::max);
        if max > 0.0 { -(max / 255.0) } else { -1.0 }
    }

    fn parameters(&self, frames: usize, spf: usize, scale: f32, data_start: u16) -> Parameters {
        let mut p = Parameters::default();
        let g = "POINT";
        let np = self.points.len();
        p.set(g, Parameter::ints("USED", vec![], vec![np as u16 as i16]));
        p.set(g, Parameter::floats("SCALE", vec![], vec![scale]));
        p.set(
            g,
            Parameter::floats("RATE", vec![], vec![self.point_rate as f32]),
        );
        p.set(
            g,
            Parameter::ints("DATA_START", vec![], vec![data_start as i16]),
        );
        p.set(
            g,
            Parameter::ints("FRAMES", vec![], vec![frames.min(65535) as u16 as i16]),
        );
        if frames > 65535 {
            p.set(
                g,
                Parameter::floats("LONG_FRAMES", vec![], vec![frames as f32]),
            );
        }
        chunked_strings(&mut p, g, "LABELS", &self.labels);
        let mut d = self.descriptions.clone();
        d.resize(np, String::new());
        chunked_strings(&mut p, g, "DESCRIPTIONS", &d);
        p.set(g, Parameter::string("UNITS", &self.units));
        let g = "ANALOG";
        let na = self.analog.len();
        p.set(g, Parameter::ints("USED", vec![], vec![na as i16]));
        chunked_strings(&mut p, g, "LABELS", &self.analog_labels);
        chunked_strings(&mut p, g, "DESCRIPTIONS", &vec![String::new(); na]);
        chunked_floats(&mut p, g, "SCALE", &vec![1.0; na]);
        chunked_ints(&mut p, g, "OFFSET", &vec![0; na]);
        let mut u = self.analog_units.clone();
        u.resize(na, String::new());
        chunked_strings(&mut p, g, "UNITS", &u);
        p.set(g, Parameter::floats("GEN_SCALE", vec![], vec![1.0]));
        let ar = if na > 0 {
            self.analog_rate
        } else {
            self.point_rate * spf as f64
        };
        p.set(g, Parameter::floats("RATE", vec![], vec![ar as f32]));
        p.set(g, Parameter::string("FORMAT", "SIGNED"));
        let g = "TRIAL";
        let first = self.first_frame;
        let last = first as u64 + frames.max(1) as u64 - 1;
        let split = |v: u64| {
            vec![
                (v & 0xFFFF) as u16 as i16,
                ((v >> 16) & 0xFFFF) as u16 as i16,
            ]
        };
        p.set(
            g,
            Parameter::ints("ACTUAL_START_FIELD", vec![2], split(u64::from(first))),
        );
        p.set(g, Parameter::ints("ACTUAL_END_FIELD", vec![2], split(last)));
        p.set(
            g,
            Parameter::floats("CAMERA_RATE", vec![], vec![self.point_rate as f32]),
        );
        if !self.events.is_empty() {
            let g = "EVENT";
            let n = self.events.len();
            p.set(g, Parameter::ints("USED", vec![], vec![n as i16]));
            let ctx: Vec<String> = self.events.iter().map(|e| e.context.clone()).collect();
            let lab: Vec<String> = self.events.iter().map(|e| e.label.clone()).collect();
            let des: Vec<String> = self.events.iter().map(|e| e.description.clone()).collect();
            p.set(g, Parameter::strings("CONTEXTS", &ctx));
            p.set(g, Parameter::strings("LABELS", &lab));
            p.set(g, Parameter::strings("DESCRIPTIONS", &des));
            let mut t = Vec::with_capacity(2 * n);
            for e in &self.events {
                let m = (e.time / 60.0).floor();
                t.push(m as f32);
                t.push((e.time - m * 60.0) as f32);
            }
            p.set(g, Parameter::floats("TIMES", vec![2, n], t));
        }
        if !self.rotations.is_empty() {
            // After the point and analog data, padded to a whole block.
            let data_len = frames * (4 * self.points.len() + self.analog.len() * spf) * 4;
            let block = i32::from(data_start) + data_len.div_ceil(512) as i32;
            let g = "ROTATION";
            p.set(
                g,
                Parameter::ints("USED", vec![], vec![self.rotations.len() as i16]),
            );
            p.set(
                g,
                Parameter::ints("DATA_START", vec![], vec![block.min(32767) as i16]),
            );
            p.set(
                g,
                Parameter::floats("RATE", vec![], vec![self.point_rate as f32]),
            );
            p.set(g, Parameter::ints("RATIO", vec![], vec![1]));
            p.set(g, Parameter::strings("LABELS", &self.rotation_labels));
        }
        for (g, q) in &self.extra {
            p.set(g, q.clone());
        }
        p
    }

    /// Write the file to any writer.
    pub fn write_to<W: Write>(&self, out: W) -> Result<(), Error> {
        let (frames, spf) = self.layout()?;
        let scale = self.residual_scale();
        let probe = self
            .parameters(frames, spf, scale, 0)
            .encode(Processor::Intel, 2);
        let blocks = probe.len() / 512;
        let data_start = 2 + blocks;
        if data_start > 32767 {
            return Err(Error::Write("parameter section too large".into()));
        }
        let params = self.parameters(frames, spf, scale, data_start as u16);
        let pbytes = params.encode(Processor::Intel, 2);
        let np = self.points.len();
        let na = self.analog.len();
        let last = (u64::from(self.first_frame) + frames.max(1) as u64 - 1).min(65535);
        let header = Header {
            parameter_block: 2,
            magic_byte: 0x50,
            parameter_section_header: ParameterSectionHeader {
                byte1: 0,
                byte2: 0x50,
                parameter_block_count: blocks as u8,
                processor_byte: 84,
            },
            processor: Processor::Intel,
            point_count: np as u16,
            analog_measurements_per_frame: (na * spf) as u16,
            first_frame: self.first_frame as u16,
            last_frame: last as u16,
            max_interpolation_gap: 0,
            point_scale: scale,
            data_start_block: data_start as u16,
            analog_samples_per_frame: spf as u16,
            frame_rate: self.point_rate as f32,
            label_range_key: 0,
            label_range_block: 0,
            event_label_key: 12345,
            event_count: self.events.len().min(18) as i16,
            events: self
                .events
                .iter()
                .take(18)
                .map(|e| HeaderEvent {
                    label: e.label.chars().take(4).collect(),
                    time: e.time,
                    display_flag: e.display_flag,
                })
                .collect(),
            file_size_bytes: 0,
        };
        let mut w = std::io::BufWriter::with_capacity(1 << 20, out);
        let ioe = |source| Error::Io {
            path: "<output>".into(),
            source,
        };
        w.write_all(&header.encode()).map_err(ioe)?;
        w.write_all(&pbytes).map_err(ioe)?;
        let rs = f64::from(scale.abs());
        let mut frame = Vec::with_capacity((4 * np + na * spf) * 4);
        for f in 0..frames {
            frame.clear();
            for i in 0..np {
                let p = self.points[i][f];
                let r = self.residuals.as_ref().map_or(0.0, |r| r[i][f]);
                if p.iter().all(|v| v.is_finite()) && r >= 0.0 {
                    for v in p {
                        frame.extend_from_slice(&(v as f32).to_le_bytes());
                    }
                    let byte = (f64::from(r) / rs).round().clamp(0.0, 255.0);
                    frame.extend_from_slice(&(byte as f32).to_le_bytes());
                } else {
                    for _ in 0..3 {
                        frame.extend_from_slice(&0f32.to_le_bytes());
                    }
                    frame.extend_from_slice(&(-1f32).to_le_bytes());
                }
            }
            for s in 0..spf {
                for c in &self.analog {
                    frame.extend_from_slice(&(c[f * spf + s] as f32).to_le_bytes());
                }
            }
            w.write_all(&frame).map_err(ioe)?;
        }
        // Pad the data section to a whole block, except past 65535 frames, where readers
        // (ezc3d) count frames from the file size and would take the padding for frames.
        if frames <= 65535 {
            let data_len = frames * (4 * np + na * spf) * 4;
            let pad = (512 - data_len % 512) % 512;
            w.write_all(&vec![0u8; pad]).map_err(ioe)?;
        }
        if !self.rotations.is_empty() {
            let mut frame = Vec::with_capacity(self.rotations.len() * 68);
            for f in 0..frames {
                frame.clear();
                for r in &self.rotations {
                    let (m, res) = match r[f] {
                        Some(m) => (m, 0f32),
                        None => {
                            let mut m = [[f64::NAN; 4]; 4];
                            m[3] = [0.0, 0.0, 0.0, 1.0];
                            (m, -1f32)
                        }
                    };
                    // Column-major.
                    for c in 0..4 {
                        for row in m.iter() {
                            frame.extend_from_slice(&(row[c] as f32).to_le_bytes());
                        }
                    }
                    frame.extend_from_slice(&res.to_le_bytes());
                }
                w.write_all(&frame).map_err(ioe)?;
            }
            let len = frames * self.rotations.len() * 68;
            w.write_all(&vec![0u8; (512 - len % 512) % 512])
                .map_err(ioe)?;
        }
        w.flush().map_err(ioe)?;
        Ok(())
    }

    /// Write the file into memory.
    pub fn write_to_vec(&self) -> Result<Vec<u8>, Error> {
        let mut v = Vec::new();
        self.write_to(&mut v)?;
        Ok(v)
    }

    /// Write the file atomically: to a fresh temporary file in the same directory, then
    /// renamed, so that a failed write never leaves a partial file at `path`. The temporary
    /// file is created with `O_CREAT | O_EXCL` under an unpredictable name
    /// (`.armdyn-tmp.` + 12 random characters + `.` + the file's name): a link planted in the
    /// folder is never followed. It holds an exclusive advisory lock while it exists (so that
    /// armdyn's cleanup of killed runs' leftovers leaves it alone) and is removed on every
    /// error. (The recipe is [`armdyn_files::write::AtomicFile`]'s, as for every file armdyn
    /// writes; it also removes what killed runs left in the folder.)
    pub fn write_to_path(&self, path: impl AsRef<Path>) -> Result<(), Error> {
        let path = path.as_ref();
        self.layout().map_err(|e| e.in_file(path))?;
        let ioe = |p: &Path| {
            let p = p.to_path_buf();
            move |source| Error::Io { path: p, source }
        };
        let mut file = armdyn_files::write::AtomicFile::create(path).map_err(ioe(path))?;
        let tmp = file
            .temporary_path()
            .map_or_else(|| path.to_path_buf(), Path::to_path_buf);
        self.write_to(file.writer()).map_err(|e| match e {
            Error::Io { source, .. } => Error::Io { path: tmp, source },
            e => e,
        })?;
        file.commit().map_err(ioe(path))
    }
}
