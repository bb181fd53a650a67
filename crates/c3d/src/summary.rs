//! A summary of a file: JSON (field names of `shared/reference/c3d/README.md`) and a
//! human-readable form for a terminal (`Display`).

use crate::parameters::{ParamData, Parameters};
use crate::reader::C3d;
use serde::Serialize;
use serde_json::{Value, json};
use std::fmt;

/// Everything `armdyn c3d FILE [--json]` reports.
#[derive(Debug, Clone, Serialize)]
pub struct Summary {
    /// The decoded header.
    pub header: HeaderSummary,
    /// Every group and parameter, in group-id order.
    pub parameters: Vec<GroupSummary>,
    /// Point data.
    pub points: PointsSummary,
    /// Analog data.
    pub analogs: AnalogsSummary,
    /// Force platforms.
    pub force_platforms: Vec<ForcePlatformSummary>,
    /// The `ROTATION` group's segment poses, when the file has one.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub rotations: Option<RotationsSummary>,
    /// Events (header and EVENT group).
    pub events: Vec<crate::events::Event>,
    /// Recoverable oddities.
    pub warnings: Vec<String>,
}

/// The header, as in the reference JSON.
#[derive(Debug, Clone, Serialize)]
pub struct HeaderSummary {
    /// Byte 1.
    pub parameter_block: u8,
    /// Byte 2.
    pub magic_byte: u8,
    /// First 4 bytes of the parameter section.
    pub parameter_section_header: crate::header::ParameterSectionHeader,
    /// `intel`, `dec` or `sgi`.
    pub processor: crate::dec::Processor,
    /// Word 2.
    pub point_count: u16,
    /// Word 3.
    pub analog_measurements_per_frame: u16,
    /// Word 4.
    pub first_frame: u16,
    /// Word 5.
    pub last_frame: u16,
    /// Word 6.
    pub max_interpolation_gap: u16,
    /// Words 7–8.
    pub point_scale: f64,
    /// `float` or `integer` (sign of the header scale).
    pub storage: &'static str,
    /// Word 9.
    pub data_start_block: u16,
    /// Word 10.
    pub analog_samples_per_frame: u16,
    /// Words 11–12.
    pub frame_rate: f64,
    /// Word 3 ÷ word 10.
    pub analog_channels: u16,
    /// Word 148.
    pub label_range_key: u16,
    /// Word 149.
    pub label_range_block: u16,
    /// Word 150.
    pub event_label_key: u16,
    /// Word 150 = 12345.
    pub four_char_event_labels: bool,
    /// Word 151.
    pub event_count: i16,
    /// Header events.
    pub events: Vec<crate::header::HeaderEvent>,
    /// File size.
    pub file_size_bytes: usize,
}

/// The `ROTATION` group.
#[derive(Debug, Clone, Serialize)]
pub struct RotationsSummary {
    /// Signals.
    pub count: usize,
    /// Rate, Hz.
    pub rate: f64,
    /// Frames.
    pub frame_count: usize,
    /// The translations' unit as stored.
    pub units: String,
    /// Metres per stored unit, when known.
    pub to_metres: Option<f64>,
    /// Per signal: its label, the frames with a pose, and the mean origin (stored unit).
    pub segments: Vec<RotationSegmentSummary>,
}

/// One signal of the `ROTATION` group.
#[derive(Debug, Clone, Serialize)]
pub struct RotationSegmentSummary {
    /// `ROTATION:LABELS` entry.
    pub label: String,
    /// Frames with a pose.
    pub valid_frames: usize,
    /// Mean origin over those frames, stored unit.
    pub mean_origin: Option<[f64; 3]>,
}

/// One group.
#[derive(Debug, Clone, Serialize)]
pub struct GroupSummary {
    /// Name, `null` when the id has no group record.
    pub group: Option<String>,
    /// Id.
    pub id: u8,
    /// Present (true) when locked.
    #[serde(skip_serializing_if = "std::ops::Not::not")]
    pub locked: bool,
    /// Parameters, each `{name, type, dimensions, values | (length, sum), locked?}`.
    pub parameters: Vec<Value>,
}

/// Points, as in the reference JSON.
#[derive(Debug, Clone, Serialize)]
pub struct PointsSummary {
    /// Points per frame.
    pub count: usize,
    /// First `count` labels.
    pub labels: Vec<String>,
    /// Number of label strings stored.
    pub labels_available: usize,
    /// First `count` descriptions.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub descriptions: Vec<String>,
    /// POINT:UNITS as stored.
    pub units: String,
    /// Metres per unit (`null` if unknown).
    pub to_metres: Option<f64>,
    /// Rate in Hz.
    pub rate: f64,
    /// Frames read.
    pub frame_count: usize,
    /// First frame number.
    pub first_frame: u32,
    /// Scale applied.
    pub scale_used: f64,
    /// Per-marker statistics.
    pub markers: Vec<MarkerSummary>,
}

/// One sample of one marker.
#[derive(Debug, Clone, Serialize)]
pub struct FrameSample {
    /// 0-based frame index.
    pub frame: usize,
    /// Coordinates, `null` where invalid or non-finite.
    pub xyz: Option<[f64; 3]>,
    /// Residual, −1 where invalid.
    pub residual: f64,
}

fn is_zero(n: &usize) -> bool {
    *n == 0
}

/// Statistics of one marker over its usable frames, in the file's units.
#[derive(Debug, Clone, Serialize)]
pub struct MarkerSummary {
    /// Label (`null` when none is stored).
    pub label: Option<String>,
    /// Frames whose residual word is not negative.
    pub valid_frames: usize,
    /// Valid frames whose coordinates are not finite (omitted when 0).
    #[serde(skip_serializing_if = "is_zero")]
    pub valid_but_nonfinite_frames: usize,
    /// Mean over usable frames.
    pub mean: Option<[f64; 3]>,
    /// Minimum over usable frames.
    pub min: Option<[f64; 3]>,
    /// Maximum over usable frames.
    pub max: Option<[f64; 3]>,
    /// Mean residual over usable frames.
    pub residual_mean: Option<f64>,
    /// First usable frame.
    pub first_valid: Option<FrameSample>,
    /// Frame `frame_count / 2`.
    pub middle: Option<FrameSample>,
    /// Last frame.
    pub last: Option<FrameSample>,
}

/// Analogs, as in the reference JSON.
#[derive(Debug, Clone, Serialize)]
pub struct AnalogsSummary {
    /// Channels.
    pub count: usize,
    /// First `count` labels.
    pub labels: Vec<String>,
    /// Number of label strings stored.
    pub labels_available: usize,
    /// First `count` units.
    pub units: Vec<String>,
    /// ANALOG:FORMAT or `null`.
    pub format: Option<String>,
    /// ANALOG:GEN_SCALE as stored.
    pub gen_scale: Option<f64>,
    /// ANALOG:SCALE (+2 …) as stored.
    pub scale: Option<Vec<f64>>,
    /// ANALOG:OFFSET (+2 …) as stored.
    pub offset: Option<Vec<f64>>,
    /// Offsets used, when they differ from the stored ones (UNSIGNED).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub offset_applied: Option<Vec<f64>>,
    /// Rate in Hz (`null` with no channels and no ANALOG:RATE).
    pub rate: Option<f64>,
    /// Samples per channel per frame.
    pub samples_per_frame: usize,
    /// Samples per channel.
    pub samples_per_channel: usize,
    /// Per-channel statistics of the scaled values.
    pub channels: Vec<ChannelSummary>,
}

/// Statistics of one analog channel (scaled values).
#[derive(Debug, Clone, Serialize)]
pub struct ChannelSummary {
    /// Label.
    pub label: String,
    /// Mean over finite samples.
    pub mean: Option<f64>,
    /// Minimum.
    pub min: Option<f64>,
    /// Maximum.
    pub max: Option<f64>,
    /// First 5 samples.
    pub first: Vec<f64>,
    /// Non-finite samples (omitted when 0).
    #[serde(skip_serializing_if = "is_zero")]
    pub nonfinite_samples: usize,
}

/// One force platform.
#[derive(Debug, Clone, Serialize)]
pub struct ForcePlatformSummary {
    /// FORCE_PLATFORM:TYPE.
    #[serde(rename = "type")]
    pub plate_type: i32,
    /// 1-based analog channels (`null` where missing).
    pub channels: Vec<Option<usize>>,
    /// Corners (lab).
    pub corners: [[f64; 3]; 4],
    /// ORIGIN as stored.
    pub origin: [f64; 3],
    /// Samples computed.
    pub samples: usize,
    /// Mean force (lab), over samples.
    pub mean_force: Option<[f64; 3]>,
    /// Peak |force|.
    pub max_force_magnitude: Option<f64>,
}

fn mean_xyz(v: &[[f64; 3]]) -> Option<[f64; 3]> {
    let good: Vec<&[f64; 3]> = v
        .iter()
        .filter(|p| p.iter().all(|x| x.is_finite()))
        .collect();
    if good.is_empty() {
        return None;
    }
    let n = good.len() as f64;
    let mut m = [0.0; 3];
    for p in good {
        for k in 0..3 {
            m[k] += p[k];
        }
    }
    Some(m.map(|x| x / n))
}

fn param_json(p: &crate::parameters::Parameter) -> Value {
    let mut o = serde_json::Map::new();
    o.insert("name".into(), json!(p.name));
    o.insert("type".into(), json!(p.data.type_name()));
    o.insert("dimensions".into(), json!(p.dimensions));
    let nums: Option<Vec<f64>> = p.as_f64s();
    match (&p.data, nums) {
        (ParamData::Char(_), _) => {
            o.insert("values".into(), json!(p.as_strings().unwrap_or_default()));
        }
        (_, Some(v)) if v.len() > 1000 => {
            o.insert("length".into(), json!(v.len()));
            o.insert("sum".into(), json!(v.iter().sum::<f64>()));
        }
        (_, Some(v)) => {
            o.insert("values".into(), json!(v));
        }
        _ => {}
    }
    if p.locked {
        o.insert("locked".into(), json!(true));
    }
    Value::Object(o)
}

fn groups(p: &Parameters) -> Vec<GroupSummary> {
    p.groups
        .iter()
        .map(|g| GroupSummary {
            group: g.has_record.then(|| g.name.clone()),
            id: g.id,
            locked: g.locked,
            parameters: g.parameters.iter().map(param_json).collect(),
        })
        .collect()
}

impl C3d {
    /// The JSON/terminal summary of this file.
    pub fn summary(&self) -> Summary {
        Summary::new(self)
    }
}

impl Summary {
    /// Build the summary of a decoded file.
    pub fn new(c: &C3d) -> Summary {
        let h = &c.header;
        let header = HeaderSummary {
            parameter_block: h.parameter_block,
            magic_byte: h.magic_byte,
            parameter_section_header: h.parameter_section_header,
            processor: h.processor,
            point_count: h.point_count,
            analog_measurements_per_frame: h.analog_measurements_per_frame,
            first_frame: h.first_frame,
            last_frame: h.last_frame,
            max_interpolation_gap: h.max_interpolation_gap,
            point_scale: f64::from(h.point_scale),
            storage: if h.is_float() { "float" } else { "integer" },
            data_start_block: h.data_start_block,
            analog_samples_per_frame: h.analog_samples_per_frame,
            frame_rate: f64::from(h.frame_rate),
            analog_channels: h.analog_channels(),
            label_range_key: h.label_range_key,
            label_range_block: h.label_range_block,
            event_label_key: h.event_label_key,
            four_char_event_labels: h.event_label_key == 12345,
            event_count: h.event_count,
            events: h.events.clone(),
            file_size_bytes: h.file_size_bytes,
        };
        let pr = &c.parameters;
        let pts = &c.points;
        let labels_available = pr.strings_continued("POINT", "LABELS").len();
        let nf = pts.frame_count;
        let sample = |i: usize, f: usize| FrameSample {
            frame: f,
            xyz: pts.position(i, f),
            residual: f64::from(pts.residual(i)[f]),
        };
        let markers = (0..pts.count())
            .map(|i| {
                let r = pts.residual(i);
                let (x, y, z) = (pts.x(i), pts.y(i), pts.z(i));
                let mut valid = 0;
                let mut nonfinite = 0;
                let mut sum = [0.0; 3];
                let mut mn = [f64::INFINITY; 3];
                let mut mx = [f64::NEG_INFINITY; 3];
                let mut rsum = 0.0;
                let mut first = None;
                for f in 0..nf {
                    if r[f] < 0.0 {
                        continue;
                    }
                    valid += 1;
                    let p = [x[f], y[f], z[f]];
                    if !p.iter().all(|v| v.is_finite()) {
                        nonfinite += 1;
                        continue;
                    }
                    if first.is_none() {
                        first = Some(f);
                    }
                    for k in 0..3 {
                        sum[k] += p[k];
                        mn[k] = mn[k].min(p[k]);
                        mx[k] = mx[k].max(p[k]);
                    }
                    rsum += f64::from(r[f]);
                }
                let usable = valid - nonfinite;
                let n = usable as f64;
                MarkerSummary {
                    label: (i < labels_available).then(|| pts.labels[i].clone()),
                    valid_frames: valid,
                    valid_but_nonfinite_frames: nonfinite,
                    mean: (usable > 0).then(|| sum.map(|s| s / n)),
                    min: (usable > 0).then_some(mn),
                    max: (usable > 0).then_some(mx),
                    residual_mean: (usable > 0).then(|| rsum / n),
                    first_valid: first.map(|f| sample(i, f)),
                    middle: (nf > 0).then(|| sample(i, nf / 2)),
                    last: (nf > 0).then(|| sample(i, nf - 1)),
                }
            })
            .collect();
        let mut descriptions = pr.strings_continued("POINT", "DESCRIPTIONS");
        descriptions.truncate(pts.count());
        let points = PointsSummary {
            count: pts.count(),
            labels: pts.labels.iter().take(labels_available).cloned().collect(),
            labels_available,
            descriptions,
            units: pts.units.clone(),
            to_metres: pts.to_metres,
            rate: pts.rate_hz,
            frame_count: nf,
            first_frame: pts.first_frame,
            scale_used: pts.scale,
            markers,
        };
        let an = &c.analogs;
        let stored_offset = pr.f64s_continued("ANALOG", "OFFSET");
        let offset_applied = match &stored_offset {
            Some(o) if o.iter().zip(&an.offset).any(|(a, b)| a != b) => Some(an.offset.clone()),
            _ => None,
        };
        let channels = (0..an.count())
            .map(|ci| {
                let v = an.channel(ci);
                let mut n = 0usize;
                let mut s = 0.0;
                let mut mn = f64::INFINITY;
                let mut mx = f64::NEG_INFINITY;
                for &x in v {
                    if x.is_finite() {
                        n += 1;
                        s += x;
                        mn = mn.min(x);
                        mx = mx.max(x);
                    }
                }
                ChannelSummary {
                    label: an.labels[ci].clone(),
                    mean: (n > 0).then(|| s / n as f64),
                    min: (n > 0).then_some(mn),
                    max: (n > 0).then_some(mx),
                    first: v.iter().take(5).copied().collect(),
                    nonfinite_samples: v.len() - n,
                }
            })
            .collect();
        let analog_rate_param = pr.get("ANALOG", "RATE").is_some();
        let alabels_available = pr.strings_continued("ANALOG", "LABELS").len();
        let analogs = AnalogsSummary {
            count: an.count(),
            labels: an.labels.iter().take(alabels_available).cloned().collect(),
            labels_available: alabels_available,
            units: {
                let mut u = pr.strings_continued("ANALOG", "UNITS");
                u.truncate(an.count());
                u
            },
            format: pr.get("ANALOG", "FORMAT").and_then(|x| x.as_string()),
            gen_scale: pr.get("ANALOG", "GEN_SCALE").and_then(|x| x.first_f64()),
            scale: pr.f64s_continued("ANALOG", "SCALE").map(|mut v| {
                v.truncate(an.count());
                v
            }),
            offset: stored_offset.map(|mut v| {
                v.truncate(an.count());
                v
            }),
            offset_applied,
            rate: (an.count() > 0 || analog_rate_param).then_some(an.rate_hz),
            samples_per_frame: an.samples_per_frame,
            samples_per_channel: an.samples_per_channel(),
            channels,
        };
        let force_platforms = c
            .force_platforms
            .iter()
            .map(|fp| ForcePlatformSummary {
                plate_type: fp.plate_type,
                channels: fp.channels.iter().map(|c| c.map(|c| c + 1)).collect(),
                corners: fp.corners,
                origin: fp.origin,
                samples: fp.force.len(),
                mean_force: mean_xyz(&fp.force),
                max_force_magnitude: fp
                    .force
                    .iter()
                    .map(|f| (f[0] * f[0] + f[1] * f[1] + f[2] * f[2]).sqrt())
                    .filter(|x| x.is_finite())
                    .reduce(f64::max),
            })
            .collect();
        let rotations = c.rotations.as_ref().map(|r| RotationsSummary {
            count: r.count(),
            rate: r.rate_hz,
            frame_count: r.frame_count,
            units: r.units.clone(),
            to_metres: r.to_metres,
            segments: (0..r.count())
                .map(|i| {
                    let v: Vec<[f64; 3]> = (0..r.frame_count)
                        .filter(|&k| r.valid(i, k))
                        .map(|k| std::array::from_fn(|a| r.translation(i, a)[k]))
                        .collect();
                    RotationSegmentSummary {
                        label: r.labels[i].clone(),
                        valid_frames: v.len(),
                        mean_origin: mean_xyz(&v),
                    }
                })
                .collect(),
        });
        Summary {
            header,
            parameters: groups(pr),
            points,
            analogs,
            force_platforms,
            rotations,
            events: c.events.clone(),
            warnings: c.warnings.iter().map(|w| w.to_string()).collect(),
        }
    }

    /// The summary as pretty JSON.
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).unwrap_or_else(|e| format!("{{\"error\": \"{e}\"}}"))
    }
}

fn fmt3(p: &Option<[f64; 3]>) -> String {
    match p {
        Some(p) => format!("({:.3}, {:.3}, {:.3})", p[0], p[1], p[2]),
        None => "-".into(),
    }
}

impl fmt::Display for Summary {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let h = &self.header;
        writeln!(f, "Header")?;
        writeln!(
            f,
            "  processor {}, {} storage (scale {}), {} points, frames {}-{} @ {} Hz",
            h.processor.name(),
            h.storage,
            h.point_scale,
            h.point_count,
            h.first_frame,
            h.last_frame,
            h.frame_rate
        )?;
        writeln!(
            f,
            "  analog: {} words per frame, {} samples per frame; parameters at block {}, data at block {}; {} bytes",
            h.analog_measurements_per_frame,
            h.analog_samples_per_frame,
            h.parameter_block,
            h.data_start_block,
            h.file_size_bytes
        )?;
        writeln!(f, "Groups")?;
        for g in &self.parameters {
            let names: Vec<&str> = g
                .parameters
                .iter()
                .filter_map(|p| p.get("name").and_then(Value::as_str))
                .collect();
            writeln!(
                f,
                "  {:<16} ({} parameters): {}",
                g.group.as_deref().unwrap_or("<no group record>"),
                names.len(),
                names.join(" ")
            )?;
        }
        let p = &self.points;
        writeln!(
            f,
            "Points: {} markers, units {:?}{}, {} Hz, {} frames (first frame {})",
            p.count,
            p.units,
            match p.to_metres {
                Some(k) => format!(" (x{k} to m)"),
                None => " (unknown unit)".into(),
            },
            p.rate,
            p.frame_count,
            p.first_frame
        )?;
        for m in &p.markers {
            writeln!(
                f,
                "  {:<24} valid {:>6}/{:<6}{} mean {}",
                m.label.as_deref().unwrap_or("<no label>"),
                m.valid_frames - m.valid_but_nonfinite_frames,
                p.frame_count,
                if m.valid_but_nonfinite_frames > 0 {
                    format!(" ({} NaN)", m.valid_but_nonfinite_frames)
                } else {
                    String::new()
                },
                fmt3(&m.mean)
            )?;
        }
        let a = &self.analogs;
        writeln!(
            f,
            "Analog: {} channels, {} Hz, {} samples per frame, {} samples per channel",
            a.count,
            a.rate.map_or("-".to_string(), |r| r.to_string()),
            a.samples_per_frame,
            a.samples_per_channel
        )?;
        for (c, u) in a.channels.iter().zip(&a.units) {
            writeln!(
                f,
                "  {:<24} [{}] mean {} min {} max {}",
                c.label,
                u,
                c.mean.map_or("-".into(), |v| format!("{v:.4}")),
                c.min.map_or("-".into(), |v| format!("{v:.4}")),
                c.max.map_or("-".into(), |v| format!("{v:.4}")),
            )?;
        }
        writeln!(f, "Force platforms: {}", self.force_platforms.len())?;
        for (i, fp) in self.force_platforms.iter().enumerate() {
            writeln!(
                f,
                "  #{} type {} channels {:?}, {} samples, mean force {}",
                i + 1,
                fp.plate_type,
                fp.channels,
                fp.samples,
                fmt3(&fp.mean_force)
            )?;
        }
        if let Some(r) = &self.rotations {
            writeln!(
                f,
                "Rotations: {} segments (4×4 poses), units {:?}{}, {} Hz, {} frames",
                r.count,
                r.units,
                match r.to_metres {
                    Some(k) => format!(" (x{k} to m)"),
                    None => " (unknown unit)".into(),
                },
                r.rate,
                r.frame_count
            )?;
            for s in &r.segments {
                writeln!(
                    f,
                    "  {:<24} posed {:>6}/{:<6} mean origin {}",
                    s.label,
                    s.valid_frames,
                    r.frame_count,
                    fmt3(&s.mean_origin)
                )?;
            }
        }
        writeln!(f, "Events: {}", self.events.len())?;
        for e in &self.events {
            writeln!(
                f,
                "  {:>9.4} s  {} {} ({:?})",
                e.time, e.context, e.label, e.source
            )?;
        }
        writeln!(f, "Warnings: {}", self.warnings.len())?;
        for w in &self.warnings {
            writeln!(f, "  {w}")?;
        }
        Ok(())
    }
}
