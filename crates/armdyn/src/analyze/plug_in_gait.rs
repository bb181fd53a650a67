//! Plug-in Gait upper body (`preset = "plug-in-gait-upper"`, `[plug_in_gait]`;
//! docs/conventions.md §2.2): the segments of each frame built from Vicon's Plug-in Gait
//! markers and the subject measurements, with no static trial and no cluster tracking.
//!
//! - **Measurements** (shoulder offset, elbow width, wrist width, hand thickness per side, and
//!   the marker diameter) come from the trial's C3D `PROCESSING` parameters when present
//!   (Nexus writes `RShoulderOffset` or `RightShoulderOffset`, `MarkerDiameter`), else from
//!   `[plug_in_gait]`; where both give a value and they differ, the C3D's is used and the
//!   difference is a warning. A measurement neither gives is an error naming both places.
//! - **Joint centres and frames** are Plug-in Gait's, frame by frame
//!   ([`crate::kinematics::plug_in_gait`]); each segment is then handed to the pose path
//!   ([`super::poses`]) in ISB axes, which fills gaps, filters and differentiates it as it
//!   does Theia3D's poses. A frame in which a marker a segment needs is missing is a gap of
//!   that segment, named with the marker in a warning.

use super::AnalyzeError;
use super::external_load::AnalogChannels;
use super::poses::{PoseSource, PoseTrial, Signal};
use crate::kinematics::SegmentKind;
use crate::kinematics::markers::MarkerData;
use crate::kinematics::plug_in_gait::{self as pig, ArmMarkers, SideMeasurements, ThoraxMarkers};
use crate::kinematics::tracking::{
    MAX_COORDINATE_M, MarkerPreparation, leave_out_far, marker_filter,
};
use crate::model::Side;
use crate::subject::{ConfigError, SubjectFile};
use crate::warning::{Warning, WarningKind};
use nalgebra::Vector3;
use std::path::Path;

pub use crate::config::PlugInGaitConfig;

/// One subject measurement of Plug-in Gait.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Measurement {
    /// Marker diameter (both sides).
    MarkerDiameter,
    /// Shoulder offset.
    ShoulderOffset,
    /// Elbow width.
    ElbowWidth,
    /// Wrist width.
    WristWidth,
    /// Hand thickness.
    HandThickness,
}

/// The per-side measurements, in the order of [`SideMeasurements`].
const PER_SIDE: [Measurement; 4] = [
    Measurement::ShoulderOffset,
    Measurement::ElbowWidth,
    Measurement::WristWidth,
    Measurement::HandThickness,
];

/// Every measurement of `sides`' arms, with its side, after the marker diameter (no side).
pub fn measurements(sides: &[Side]) -> Vec<(Measurement, Option<Side>)> {
    let mut all = vec![(Measurement::MarkerDiameter, None)];
    for &side in sides {
        all.extend(PER_SIDE.map(|m| (m, Some(side))));
    }
    all
}

impl Measurement {
    /// Vicon's name, without the side (`ShoulderOffset`).
    pub fn vicon_name(self) -> &'static str {
        match self {
            Measurement::MarkerDiameter => "MarkerDiameter",
            Measurement::ShoulderOffset => "ShoulderOffset",
            Measurement::ElbowWidth => "ElbowWidth",
            Measurement::WristWidth => "WristWidth",
            Measurement::HandThickness => "HandThickness",
        }
    }

    /// The `[plug_in_gait]` key for `side` (`None` for the marker diameter).
    pub fn key(self, side: Option<Side>) -> String {
        let stem = match self {
            Measurement::MarkerDiameter => "marker_diameter_mm",
            Measurement::ShoulderOffset => "shoulder_offset_mm",
            Measurement::ElbowWidth => "elbow_width_mm",
            Measurement::WristWidth => "wrist_width_mm",
            Measurement::HandThickness => "hand_thickness_mm",
        };
        match side {
            Some(s) => format!("plug_in_gait.{s}_{stem}"),
            None => format!("plug_in_gait.{stem}"),
        }
    }

    /// Its value in a C3D's `PROCESSING` group under one of Vicon's names, with that name.
    pub fn from_processing(
        self,
        parameters: &armdyn_c3d::Parameters,
        side: Option<Side>,
    ) -> Option<(String, f64)> {
        self.processing_names(side).into_iter().find_map(|n| {
            parameters
                .get("PROCESSING", &n)
                .and_then(armdyn_c3d::Parameter::first_f64)
                .map(|v| (n, v))
        })
    }

    /// The plausible range, mm: a value outside it is in another unit or mistyped.
    pub fn range_mm(self) -> (f64, f64) {
        match self {
            Measurement::MarkerDiameter => (3.0, 40.0),
            Measurement::ShoulderOffset => (10.0, 150.0),
            Measurement::ElbowWidth => (30.0, 150.0),
            Measurement::WristWidth => (15.0, 120.0),
            Measurement::HandThickness => (5.0, 80.0),
        }
    }

    /// The `PROCESSING` parameter names Vicon writes for it (`RShoulderOffset`,
    /// `RightShoulderOffset`; `MarkerDiameter`, `Marker Diameter`).
    pub fn processing_names(self, side: Option<Side>) -> Vec<String> {
        let n = self.vicon_name();
        match side {
            Some(Side::Right) => vec![format!("R{n}"), format!("Right{n}")],
            Some(Side::Left) => vec![format!("L{n}"), format!("Left{n}")],
            None => vec![n.to_string(), "Marker Diameter".to_string()],
        }
    }
}

impl PlugInGaitConfig {
    /// The field of measurement `m` for `side` (`None` for the marker diameter).
    pub fn slot_mut(&mut self, m: Measurement, side: Option<Side>) -> &mut Option<f64> {
        let right = side == Some(Side::Right);
        match (m, right) {
            (Measurement::MarkerDiameter, _) => &mut self.marker_diameter_mm,
            (Measurement::ShoulderOffset, true) => &mut self.r_shoulder_offset_mm,
            (Measurement::ElbowWidth, true) => &mut self.r_elbow_width_mm,
            (Measurement::WristWidth, true) => &mut self.r_wrist_width_mm,
            (Measurement::HandThickness, true) => &mut self.r_hand_thickness_mm,
            (Measurement::ShoulderOffset, false) => &mut self.l_shoulder_offset_mm,
            (Measurement::ElbowWidth, false) => &mut self.l_elbow_width_mm,
            (Measurement::WristWidth, false) => &mut self.l_wrist_width_mm,
            (Measurement::HandThickness, false) => &mut self.l_hand_thickness_mm,
        }
    }

    fn value(&self, m: Measurement, side: Option<Side>) -> Option<f64> {
        // Read through a copy: one mapping serves reading and writing.
        *{ *self }.slot_mut(m, side)
    }

    /// Checks each value given against its plausible range.
    pub fn validate(&self, file: &Path) -> Result<(), ConfigError> {
        for (m, side) in measurements(&[Side::Right, Side::Left]) {
            if let Some(v) = self.value(m, side) {
                check_range(m, v).map_err(|msg| ConfigError::new(file, m.key(side), msg))?;
            }
        }
        Ok(())
    }
}

fn check_range(m: Measurement, v: f64) -> Result<(), String> {
    let (lo, hi) = m.range_mm();
    if v.is_finite() && (lo..=hi).contains(&v) {
        return Ok(());
    }
    Err(format!(
        "{v} mm is not a plausible {} ({lo}–{hi} mm{})",
        m.vicon_name(),
        if v > 0.0 && v < lo / 10.0 {
            "; metres or centimetres given?"
        } else {
            ""
        }
    ))
}

/// One resolved measurement: its value and where it came from.
#[derive(Debug, Clone, PartialEq)]
pub struct Resolved {
    /// The value, m.
    pub value_m: f64,
    /// Where it came from: `PROCESSING:RShoulderOffset` or `plug_in_gait.r_shoulder_offset_mm`.
    pub source: String,
}

/// The measurements of one trial, resolved from its `PROCESSING` group and the subject file.
#[derive(Debug, Clone, PartialEq)]
pub struct Measurements {
    /// The marker diameter.
    pub marker_diameter: Resolved,
    /// Per side in the subject's `sides` order: shoulder offset, elbow width, wrist width,
    /// hand thickness.
    pub sides: Vec<(Side, [Resolved; 4])>,
}

impl Measurements {
    /// The geometry's inputs for `side`, m.
    pub fn side(&self, side: Side) -> Option<SideMeasurements> {
        let (_, v) = self.sides.iter().find(|(s, _)| *s == side)?;
        Some(SideMeasurements {
            shoulder_offset_m: v[0].value_m,
            elbow_width_m: v[1].value_m,
            wrist_width_m: v[2].value_m,
            hand_thickness_m: v[3].value_m,
            marker_diameter_m: self.marker_diameter.value_m,
        })
    }

    /// `side`'s values and the marker diameter in mm with their sources, for its
    /// calibration note.
    pub fn describe(&self, side: Side) -> String {
        let one = |name: &str, r: &Resolved| {
            format!("{name} {:.1} mm ({})", 1000.0 * r.value_m, r.source)
        };
        let mut parts = vec![one("marker diameter", &self.marker_diameter)];
        if let Some((_, v)) = self.sides.iter().find(|(s, _)| *s == side) {
            for (m, r) in PER_SIDE.iter().zip(v) {
                parts.push(one(m.vicon_name(), r));
            }
        }
        parts.join(", ")
    }
}

/// Resolves the measurements of `subject`'s sides from the trial's C3D `PROCESSING` group
/// (`processing`, if the trial has one) and `[plug_in_gait]`; a difference between the two
/// above 0.5 mm is a warning (the C3D's value is used).
pub fn resolve_measurements(
    subject: &SubjectFile,
    subject_path: &Path,
    trial: &Path,
    processing: Option<&armdyn_c3d::Parameters>,
    warnings: &mut Vec<Warning>,
) -> Result<Measurements, AnalyzeError> {
    let cfg = subject.plug_in_gait.unwrap_or_default();
    let mut one = |m: Measurement, side: Option<Side>| -> Result<Resolved, AnalyzeError> {
        let names = m.processing_names(side);
        let from_c3d = processing.and_then(|p| m.from_processing(p, side));
        let key = m.key(side);
        match (from_c3d, cfg.value(m, side)) {
            (Some((name, v)), mine) => {
                check_range(m, v).map_err(|msg| AnalyzeError::Crop {
                    file: trial.to_path_buf(),
                    message: format!("PROCESSING:{name}: {msg}"),
                })?;
                if let Some(mine) = mine.filter(|mine| (mine - v).abs() > 0.5) {
                    warnings.push(
                        Warning::new(
                            WarningKind::Calibration,
                            format!(
                                "{}PROCESSING:{name} = {v:.1} mm in the trial and {key} = {mine:.1} mm in the subject file differ: the trial's value is used",
                                side.map(|s| format!("{s} ")).unwrap_or_default()
                            ),
                        )
                        .file(trial),
                    );
                }
                Ok(Resolved {
                    value_m: v / 1000.0,
                    source: format!("PROCESSING:{name}"),
                })
            }
            (None, Some(v)) => Ok(Resolved {
                value_m: v / 1000.0,
                source: key,
            }),
            (None, None) => Err(ConfigError::new(
                subject_path,
                key,
                format!(
                    "Plug-in Gait needs the {}{}: the trial {} has no PROCESSING:{} parameter, so give it in [plug_in_gait] (mm)",
                    side.map(|s| format!("{s} ")).unwrap_or_default(),
                    m.vicon_name(),
                    trial.display(),
                    names[0]
                ),
            )
            .into()),
        }
    };
    let marker_diameter = one(Measurement::MarkerDiameter, None)?;
    let mut sides = Vec::new();
    for &side in &subject.sides {
        let [a, b, c, d] = PER_SIDE;
        sides.push((
            side,
            [
                one(a, Some(side))?,
                one(b, Some(side))?,
                one(c, Some(side))?,
                one(d, Some(side))?,
            ],
        ));
    }
    Ok(Measurements {
        marker_diameter,
        sides,
    })
}

/// The thorax markers armdyn's Plug-in Gait uses (canonical names).
pub const THORAX_MARKERS: [&str; 4] = ["CLAV", "C7", "STRN", "T10"];
/// Each arm's markers it uses, without the side's `R`/`L`.
pub const ARM_MARKERS: [&str; 5] = ["SHO", "ELB", "WRA", "WRB", "FIN"];
/// Markers of the Plug-in Gait set that serve labelling only (accepted in `[labels]`, not
/// used): per arm `UPA`, `FRM`; the right scapula's `RBAK`.
pub const LABELLING_MARKERS: [&str; 2] = ["UPA", "FRM"];

/// The canonical names of the markers of `sides`' model, used and labelling-only.
pub fn known_markers(sides: &[Side]) -> Vec<String> {
    let mut out: Vec<String> = THORAX_MARKERS.iter().map(|s| s.to_string()).collect();
    out.push("RBAK".into());
    for side in sides {
        let p = side_prefix(*side);
        for m in ARM_MARKERS.iter().chain(&LABELLING_MARKERS) {
            out.push(format!("{p}{m}"));
        }
    }
    out
}

fn side_prefix(side: Side) -> &'static str {
    match side {
        Side::Right => "R",
        Side::Left => "L",
    }
}

/// An elbow within this many degrees of straight (the angle at ELB between SJC and the wrist
/// bar) leaves Plug-in Gait's elbow centre and upper-arm axes ill-defined (both use the
/// normal to that plane): warned.
pub const STRAIGHT_ELBOW_DEG: f64 = 10.0;

/// Reads trial `path` (C3D or TRC) and builds its segment poses by Plug-in Gait: the markers
/// through `[labels]`, the measurements from its `PROCESSING` group or `[plug_in_gait]`.
/// The returned [`MarkerData`] is the trial's own points.
pub fn read_trial(
    subject: &SubjectFile,
    subject_path: &Path,
    path: &Path,
) -> Result<(MarkerData, AnalogChannels, PoseTrial), AnalyzeError> {
    let (mut markers, analogs, params) = super::markers::read_trial_files(subject, path)?;
    check_labels(subject, subject_path, &markers)?;
    let mut warnings = Vec::new();
    let meas = resolve_measurements(subject, subject_path, path, params.as_ref(), &mut warnings)?;
    let find = |name: String| -> Result<usize, AnalyzeError> {
        markers.find(&name, &subject.labels).ok_or_else(|| {
            let label = subject.labels.get(&name).unwrap_or(&name);
            ConfigError::new(
                subject_path,
                format!("labels.{name}"),
                format!(
                    "{}: Plug-in Gait marker {name} (label '{}') is not in the trial; its labels are: {}; map {name} to one of them in [labels]",
                    path.display(),
                    crate::input::escape_control(label),
                    markers
                        .labels
                        .iter()
                        .map(|l| crate::input::escape_control(l))
                        .collect::<Vec<_>>()
                        .join(", ")
                ),
            )
            .into()
        })
    };
    let thorax_ix: Vec<usize> = THORAX_MARKERS
        .iter()
        .map(|m| find(m.to_string()))
        .collect::<Result<_, _>>()?;
    let arm_ix: Vec<Vec<usize>> = subject
        .sides
        .iter()
        .map(|&side| {
            ARM_MARKERS
                .iter()
                .map(|m| find(format!("{}{m}", side_prefix(side))))
                .collect::<Result<Vec<_>, _>>()
        })
        .collect::<Result<_, _>>()?;
    let n = markers.frame_count();
    let timeline = markers.timeline();
    // The markers are prepared as Vicon's pipeline does before Plug-in Gait: gaps up to
    // max_gap_frames filled by a cubic, then the zero-lag low-pass; the construction then
    // holds in every frame, filled or filtered (filling or filtering each segment's pose on
    // its own would break the forearm's shared flexion axis). Longer gaps stay gaps of the
    // segments, named by the pose path, which does not filter these poses again.
    let opts = subject.tracking();
    let mut prep = MarkerPreparation::new(
        marker_filter(&opts, markers.rate_hz, path)?,
        opts.max_gap_frames,
        n,
    );
    let mut filled: std::collections::BTreeMap<usize, Vec<Vector3<f64>>> = Default::default();
    for &i in thorax_ix.iter().chain(arm_ix.iter().flatten()) {
        if filled.contains_key(&i) {
            continue;
        }
        // An arm's marker is that side's (a thorax marker is named once, with no side).
        let side = subject
            .sides
            .iter()
            .zip(&arm_ix)
            .find(|(_, ix)| ix.contains(&i))
            .map(|(s, _)| *s);
        // A coordinate no lab can hold: left out (a gap), as on the marker path.
        let far = leave_out_far(&mut markers.positions[i], &timeline);
        let label = markers.labels[i].clone();
        if let Some(mut w) = Warning::from_episodes(
            WarningKind::MarkerOutlier,
            format!(
                "marker {label} has a coordinate beyond {MAX_COORDINATE_M} m (a reconstruction or export fault)"
            ),
            "left out there, before Plug-in Gait's construction (a gap: filled by a cubic up to max_gap_frames)",
            &far,
        ) {
            w = w.file(path).markers(std::slice::from_ref(&label));
            if let Some(side) = side {
                w = w.side(side);
            }
            warnings.push(w);
        }
        let (cols, filled_gaps) = prep.prepare_marker(&markers.positions[i], &timeline);
        let p: Vec<Vector3<f64>> = (0..n)
            .map(|k| Vector3::new(cols[0][k], cols[1][k], cols[2][k]))
            .collect();
        for span in filled_gaps {
            let frames = span.last + 1 - span.first;
            let label = &markers.labels[i];
            let mut w = Warning::new(
                    WarningKind::GapCubicFilled,
                    format!(
                        "marker {label} missing in {span} ({frames} frame{}), filled by a cubic through its neighbouring samples before Plug-in Gait's construction",
                        if frames == 1 { "" } else { "s" }
                    ),
                )
            .file(path)
            .markers(std::slice::from_ref(label))
            .frames(span);
            if let Some(side) = side {
                w = w.side(side);
            }
            warnings.push(w);
        }
        filled.insert(i, p);
    }
    let at = |i: usize, k: usize| filled[&i][k];
    let thorax_label = format!("Plug-in Gait thorax ({})", THORAX_MARKERS.join(" "));
    let mut thorax = Signal::empty(thorax_label, "plug_in_gait".into(), thorax_ix.clone(), n);
    let mut thorax_frames: Vec<Option<pig::Thorax>> = vec![None; n];
    for (k, frame) in thorax_frames.iter_mut().enumerate() {
        let t = ThoraxMarkers {
            clav: at(thorax_ix[0], k),
            c7: at(thorax_ix[1], k),
            strn: at(thorax_ix[2], k),
            t10: at(thorax_ix[3], k),
        };
        let Some(t) = pig::thorax(&t, meas.marker_diameter.value_m)
            .filter(|t| t.origin.iter().all(|c| c.is_finite()))
        else {
            continue;
        };
        thorax.origin[k] = t.origin;
        thorax.anterior[k] = t.axes.anterior;
        thorax.proximal[k] = t.axes.proximal;
        thorax.right[k] = t.axes.right;
        *frame = Some(t);
    }
    let mut signals = Vec::new();
    for (&side, ix) in subject.sides.iter().zip(&arm_ix) {
        let p = side_prefix(side);
        let s = meas.side(side).expect("resolved for every side");
        let names = |segment: &str, used: &[&str]| {
            format!(
                "Plug-in Gait {side} {segment} ({})",
                used.iter()
                    .map(|m| format!("{p}{m}"))
                    .collect::<Vec<_>>()
                    .join(" ")
            )
        };
        // Every arm centre depends on the shoulder's construction, hence on the thorax.
        let deps: Vec<usize> = thorax_ix.iter().chain(ix.iter()).copied().collect();
        let mut ua = Signal::empty(
            names("upper arm", &["SHO", "ELB", "WRA", "WRB"]),
            "plug_in_gait".into(),
            deps.clone(),
            n,
        );
        let mut fa = Signal::empty(
            names("forearm", &["SHO", "ELB", "WRA", "WRB"]),
            "plug_in_gait".into(),
            deps.clone(),
            n,
        );
        let mut ha = Signal::empty(
            names("hand", &["SHO", "ELB", "WRA", "WRB", "FIN"]),
            "plug_in_gait".into(),
            deps,
            n,
        );
        let mut hand_centre = vec![Vector3::repeat(f64::NAN); n];
        let mut straight = vec![false; n];
        for k in 0..n {
            let Some(t) = &thorax_frames[k] else {
                continue;
            };
            let m = ArmMarkers {
                sho: at(ix[0], k),
                elb: at(ix[1], k),
                wra: at(ix[2], k),
                wrb: at(ix[3], k),
                fin: at(ix[4], k),
            };
            let Some(a) = pig::arm(side, t, &m, &s).filter(|a| {
                [a.sjc, a.ejc, a.wjc, a.hand_centre]
                    .iter()
                    .all(|p| p.iter().all(|c| c.is_finite()))
            }) else {
                continue;
            };
            let set = |sig: &mut Signal, o: Vector3<f64>, ax: &pig::IsbAxes| {
                sig.origin[k] = o;
                sig.anterior[k] = ax.anterior;
                sig.proximal[k] = ax.proximal;
                sig.right[k] = ax.right;
            };
            set(&mut ua, a.sjc, &a.upper_arm);
            set(&mut fa, a.ejc, &a.forearm);
            set(&mut ha, a.wjc, &a.hand);
            hand_centre[k] = a.hand_centre;
            if a.elbow_included_rad.to_degrees() > 180.0 - STRAIGHT_ELBOW_DEG {
                straight[k] = true;
            }
        }
        ha.distal = Some(hand_centre);
        for r in super::quality::runs(n, |k| straight[k]) {
            let span = timeline.span(r.start, r.end - 1);
            warnings.push(
                Warning::new(
                    WarningKind::Calibration,
                    format!(
                        "{side} upper arm: the elbow is within {STRAIGHT_ELBOW_DEG}° of straight in {span} (SJC, {p}ELB and the wrist bar nearly in line): Plug-in Gait takes the elbow chord's stick and the upper arm's lateral axis normal to their plane, which is ill-defined there; the elbow centre, the upper arm's rotation about its long axis (the shoulder's rotation angle, the loads in its axes) are unreliable in these frames"
                    ),
                )
                .file(path)
                .side(side)
                .segment(SegmentKind::UpperArm.name())
                .frames(span),
            );
        }
        signals.push([Some(thorax.clone()), None, Some(ua), Some(fa), Some(ha)]);
    }
    Ok((
        markers,
        analogs,
        PoseTrial::new(
            path.to_path_buf(),
            PoseSource::PlugInGait(
                subject
                    .sides
                    .iter()
                    .map(|&side| (side, meas.describe(side)))
                    .collect(),
            ),
            subject.sides.clone(),
            signals,
            warnings,
        ),
    ))
}

/// Refuses a `[labels]` name that is not a marker of the Plug-in Gait model (with the
/// closest one), two names on one label, and a used marker whose label names two of the
/// trial's markers.
fn check_labels(
    subject: &SubjectFile,
    subject_path: &Path,
    markers: &MarkerData,
) -> Result<(), AnalyzeError> {
    let known = known_markers(&[Side::Right, Side::Left]);
    let sensor = subject.sensor.as_ref().and_then(|s| s.markers.as_ref());
    let mut by_label: std::collections::BTreeMap<&str, &str> = Default::default();
    for (name, label) in &subject.labels {
        let is_sensor = sensor.is_some_and(|m| m.contains(name));
        if !known.contains(name) && !is_sensor {
            let closest = crate::subject::closest_name(name, known.iter().map(String::as_str));
            return Err(ConfigError::new(
                subject_path,
                format!("labels.{name}"),
                match closest {
                    Some(k) => format!(
                        "'{name}' is not a marker of the Plug-in Gait model (did you mean '{k}'?)"
                    ),
                    None => format!(
                        "'{name}' is not a marker of the Plug-in Gait model ({}, and per arm R/L + {})",
                        THORAX_MARKERS.join(", "),
                        ARM_MARKERS.join(", ")
                    ),
                },
            )
            .into());
        }
        if let Some(other) = by_label.insert(label.as_str(), name.as_str()) {
            return Err(ConfigError::new(
                subject_path,
                format!("labels.{name}"),
                format!("label '{label}' is also given to '{other}': one label names one marker"),
            )
            .into());
        }
    }
    let used = known_markers(&subject.sides)
        .into_iter()
        .filter(|m| {
            THORAX_MARKERS.contains(&m.as_str()) || ARM_MARKERS.iter().any(|a| m.ends_with(a))
        })
        .chain(sensor.into_iter().flatten().cloned());
    markers.check_unambiguous(used, &subject.labels)?;
    Ok(())
}
