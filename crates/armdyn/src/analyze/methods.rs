//! The methods block: how a trial's numbers were made, on record in its JSON summary (and in
//! the reports): the armdyn version, the body segment parameters used, the lengths, the joint
//! centres and how they were found, the static window, the filter, the angle sequences with
//! the meaning of each component, the load axes, gravity and the markers per segment.

use super::calibration::{StaticWindow, SubjectModel};
use super::trial::TrialResult;
use crate::kinematics::angles::component_names;
use crate::kinematics::calibration::ShoulderCentre;
use crate::model::{InertialParameters, Joint, Side};
use crate::rotation::Sequence;
use crate::subject::LoadAxes;
use serde::Serialize;
use std::collections::BTreeMap;

/// How a trial's numbers were made.
#[derive(Debug, Clone, Serialize)]
pub struct Methods {
    /// The armdyn version that made them.
    pub armdyn_version: String,
    /// The body segment parameter table (`de-leva`, …, or explicit values per segment).
    pub bsp_table: String,
    /// Segments given explicitly in the subject file (`[segments.*]`), which the table does
    /// not set.
    pub explicit_segments: Vec<String>,
    /// Per arm: its segments' parameters, lengths and joint centres.
    pub arms: Vec<ArmMethods>,
    /// How the shoulder centre was found.
    pub shoulder_centre: String,
    /// How the elbow and wrist centres were found.
    pub elbow_wrist_centres: String,
    /// The static pose's window.
    pub static_window: StaticWindow,
    /// The marker filter.
    pub filter: FilterMethods,
    /// Per joint: the angle sequence and what each column means.
    pub angles: Vec<AngleMethods>,
    /// The axes of the `fe aa rot` load components.
    pub load_axes: LoadAxes,
    /// What the load axes are.
    pub load_axes_meaning: String,
    /// Gravity in the lab, m/s².
    pub gravity_m_s2: [f64; 3],
    /// The label map: canonical marker name → the file's label.
    pub labels: BTreeMap<String, String>,
    /// The force/torque sensor on the hand (`None`: no `[sensor]`, nothing applied to the
    /// hands).
    pub sensor: Option<SensorMethods>,
}

/// The force/torque sensor on a hand: where its load comes from and how it was made.
#[derive(Debug, Clone, Serialize)]
pub struct SensorMethods {
    /// The hand holding it.
    pub side: Side,
    /// Where its channels come from: the trial's analog channels or a CSV file.
    pub source: String,
    /// The channels of Fx, Fy, Fz, Mx, My, Mz: analog labels, or the CSV's 0-based columns
    /// (`"none"` for moments a CSV does not give).
    pub channels: Vec<String>,
    /// How the channels become N and N·m: `"none"`, `"scale"` (per channel) or
    /// `"matrix"` (6×6).
    pub calibration: String,
    /// The per-channel scale (with `calibration = "scale"`).
    pub scale: Option<[f64; 6]>,
    /// The 6×6 calibration matrix, rows (with `calibration = "matrix"`).
    pub matrix: Option<[[f64; 6]; 6]>,
    /// The bias: the mean of the first `bias_seconds` of the recording (a load-free rest),
    /// removed from every frame (0: no bias removed).
    pub bias_seconds: f64,
    /// The zero-lag low-pass cutoff applied to the channels, Hz (0: none).
    pub lowpass_hz: f64,
    /// The sensor → lab rotation in use (rows); with `markers`, the sensor → marker-frame
    /// mounting.
    pub rotation: [[f64; 3]; 3],
    /// `"given"`: a `[sensor]` requires its `rotation` (there is no default; the key is kept
    /// for the readers of earlier files).
    pub rotation_from: String,
    /// How the sensor's axes reach the lab.
    pub orientation: String,
    /// Where the load acts (the sensor origin; the moment is about it).
    pub point: String,
    /// Whether the channels give the force on the hand or by it (then negated).
    pub reports: crate::subject::SensorReports,
}

/// The methods entry of the subject's sensor; `lowpass_hz` as the trial applied it.
fn sensor_methods(s: &crate::subject::SensorConfig, lowpass_hz: f64) -> SensorMethods {
    let (source, channels) = match &s.csv {
        Some(c) => (
            format!("CSV file {} at {} Hz", c.file, c.rate_hz),
            c.force_columns
                .iter()
                .map(|i| format!("column {i}"))
                .chain(match c.moment_columns {
                    Some(m) => m.map(|i| format!("column {i}")).to_vec(),
                    None => vec!["none".to_string(); 3],
                })
                .collect(),
        ),
        None => (
            "the trial's analog channels".to_string(),
            s.channels.to_vec(),
        ),
    };
    let calibration = match (&s.calibration, &s.scale) {
        (Some(_), _) => "matrix",
        (None, Some(_)) => "scale",
        (None, None) => "none",
    };
    let orientation = match (&s.markers, &s.origin, &s.origin_m) {
        (Some(m), _, _) => format!(
            "tracked by its markers {}: lab = R_markers(t) · rotation · sensor",
            m.join(", ")
        ),
        _ => {
            "fixed in the lab: lab = rotation · sensor, whatever the hand's orientation".to_string()
        }
    };
    // To 0.1 mm.
    let xyz = |p: [f64; 3]| format!("({:.4}, {:.4}, {:.4}) m", p[0], p[1], p[2]);
    let offset = xyz(s.origin_offset_m.unwrap_or([0.0; 3]));
    let point = match (&s.origin_m, &s.markers, &s.origin) {
        (Some(p), _, _) => format!("fixed in the lab at {}", xyz(*p)),
        (None, Some(m), _) => format!("the marker {} + {offset} in the marker frame", m[0]),
        (None, None, seg) => format!(
            "the {} origin + {offset} in its anatomical axes",
            seg.as_deref().unwrap_or("hand")
        ),
    };
    SensorMethods {
        side: s.side,
        source,
        channels,
        calibration: calibration.to_string(),
        scale: s.scale,
        matrix: s.calibration,
        bias_seconds: s.bias_seconds,
        lowpass_hz,
        // Required (`validate`; an analysis without it is refused before the methods).
        rotation: s.rotation.unwrap_or([[f64::NAN; 3]; 3]),
        rotation_from: if s.rotation.is_some() {
            "given"
        } else {
            "missing"
        }
        .to_string(),
        orientation,
        point,
        reports: s.reports,
    }
}

/// One arm's segment parameters, lengths and joint centres.
#[derive(Debug, Clone, Serialize)]
pub struct ArmMethods {
    /// The arm.
    pub side: Side,
    /// Upper arm, forearm and hand: mass, COM and inertia, in the segment's anatomical axes
    /// (COM from the proximal joint centre).
    pub segments: Vec<SegmentMethods>,
    /// Segment lengths between joint centres, m (the thorax's and, without hand landmarks,
    /// the hand's from stature).
    pub upper_arm_length_m: f64,
    /// EJC → WJC, m.
    pub forearm_length_m: f64,
    /// WJC → mid(MH2, MH5), m.
    pub hand_length_m: f64,
    /// Joint centres in the static pose, lab axes, m.
    pub joint_centres_m: BTreeMap<String, [f64; 3]>,
    /// The markers that calibrated each segment (canonical names).
    pub markers: BTreeMap<String, Vec<String>>,
}

/// One segment's inertial parameters.
#[derive(Debug, Clone, Serialize)]
pub struct SegmentMethods {
    /// The segment.
    pub segment: String,
    /// Mass, kg.
    pub mass_kg: f64,
    /// Centre of mass from the proximal joint centre, anatomical axes (X, Y, Z), m.
    pub com_m: [f64; 3],
    /// Inertia tensor about the COM, anatomical axes, kg·m² (rows).
    pub inertia_kgm2: [[f64; 3]; 3],
}

/// The marker filter.
#[derive(Debug, Clone, Serialize)]
pub struct FilterMethods {
    /// What it is.
    pub kind: String,
    /// Effective cutoff, Hz (0: no filter).
    pub cutoff_hz: f64,
    /// Order of each pass.
    pub order: usize,
    /// Winter's residual analysis's suggested cutoff per arm, Hz.
    pub suggested_cutoff_hz: Vec<Option<f64>>,
}

/// One joint's angle sequence and the meaning of its columns.
#[derive(Debug, Clone, Serialize)]
pub struct AngleMethods {
    /// The joint.
    pub joint: String,
    /// The sequence, e.g. `Z-X-Y` (intrinsic, about the moving axes).
    pub sequence: String,
    /// Per angle column suffix (`fe`, `aa`, `rot`, or `e1`, `e2`, `e3`): what it is and its
    /// positive sense.
    pub components: BTreeMap<String, String>,
}

/// What each component of `sequence` means, by its column name.
fn component_meanings(joint: Joint, sequence: Sequence) -> BTreeMap<String, String> {
    let names = component_names(sequence);
    let axes = sequence.axes();
    let about = |a: crate::rotation::Axis| match a {
        crate::rotation::Axis::Z => {
            "about Z (lateral): flexion/extension, + flexion (the distal segment forward)"
        }
        crate::rotation::Axis::X => {
            "about X (anterior): ab/adduction, + adduction (the distal segment towards the midline)"
        }
        crate::rotation::Axis::Y => {
            "about Y (the long axis): axial rotation, + internal (pronation at the elbow)"
        }
    };
    let mut out = BTreeMap::new();
    for (i, (name, axis)) in names.iter().zip(axes).enumerate() {
        let order = ["first", "second", "third"][i];
        let isb = if joint == Joint::Shoulder && sequence == Sequence::YXY {
            [
                " — the ISB plane of elevation",
                " — the ISB elevation (negative upwards in this sign convention)",
                " — the ISB axial rotation",
            ][i]
        } else {
            ""
        };
        out.insert(
            name.to_string(),
            format!("{order} rotation, {}{isb}", about(axis)),
        );
    }
    out
}

fn segment(name: &str, p: &InertialParameters) -> SegmentMethods {
    SegmentMethods {
        segment: name.to_string(),
        mass_kg: p.mass_kg,
        com_m: p.com_m.into(),
        inertia_kgm2: std::array::from_fn(|r| std::array::from_fn(|c| p.inertia_kgm2[(r, c)])),
    }
}

/// The methods block of `result`, analysed with `model`.
pub fn methods(model: &SubjectModel, result: &TrialResult) -> Methods {
    let subject = &model.subject;
    let arms = model
        .calibrations
        .iter()
        .zip(&model.parameters)
        .zip(&model.lengths)
        .map(|((cal, p), l)| {
            // Back to the physical lab from the right-equivalent space of a left arm.
            let physical = |v: nalgebra::Vector3<f64>| -> [f64; 3] {
                cal.mirror.as_ref().map_or(v, |m| m.apply(&v)).into()
            };
            let fa = &cal.forearm.static_frame;
            let wjc = fa.origin - fa.rotation.column(1) * l.forearm_m;
            let mut joint_centres_m = BTreeMap::new();
            joint_centres_m.insert(
                "GH".to_string(),
                physical(cal.upper_arm.static_frame.origin),
            );
            joint_centres_m.insert("EJC".to_string(), physical(fa.origin));
            joint_centres_m.insert("WJC".to_string(), physical(wjc));
            let markers = cal
                .segments()
                .map(|s| (s.kind.name().to_string(), s.markers.clone()))
                .collect();
            ArmMethods {
                side: cal.side,
                segments: vec![
                    segment("upper arm", &p.upper_arm),
                    segment("forearm", &p.forearm),
                    segment("hand", &p.hand),
                ],
                upper_arm_length_m: l.upper_arm_m,
                forearm_length_m: l.forearm_m,
                hand_length_m: l.hand_m,
                joint_centres_m,
                markers,
            }
        })
        .collect();
    let mut angles = Vec::new();
    if let Some(arm) = result.arms.first() {
        for (joint, a) in super::outputs::angle_list(arm) {
            if let Some(a) = a {
                angles.push(AngleMethods {
                    joint: joint.name().to_string(),
                    sequence: a.sequence.to_string(),
                    components: component_meanings(joint, a.sequence),
                });
            }
        }
    }
    let cutoff = subject.processing.lowpass_hz;
    Methods {
        armdyn_version: env!("CARGO_PKG_VERSION").to_string(),
        bsp_table: subject.bsp.to_string(),
        explicit_segments: subject.segments.keys().cloned().collect(),
        arms,
        shoulder_centre: match subject.processing.shoulder_centre {
            ShoulderCentre::Auto => {
                "the GH landmark if the static trial has it, else the midpoint of SHA and SHP"
            }
            ShoulderCentre::Marker => "the GH landmark of the static trial",
            ShoulderCentre::Midpoint => "the midpoint of SHA and SHP in the static trial",
            ShoulderCentre::Score => {
                "SCoRE (Ehrig et al. 2006) over the functional trial: the point fixed in both the thorax and the upper arm"
            }
        }
        .to_string(),
        elbow_wrist_centres: "EJC = mid(EL, EM), WJC = mid(RS, US) in the static pose".to_string(),
        static_window: model.static_window.clone(),
        filter: FilterMethods {
            kind: if cutoff > 0.0 {
                "zero-lag Butterworth, forward and backward, cutoff corrected for the two passes (Winter 2009)".to_string()
            } else {
                "none".to_string()
            },
            cutoff_hz: cutoff,
            order: 2,
            suggested_cutoff_hz: result.arms.iter().map(|a| a.suggested_lowpass_hz).collect(),
        },
        angles,
        load_axes: subject.processing.load_axes,
        load_axes_meaning: match subject.processing.load_axes {
            LoadAxes::Distal => "the distal segment's anatomical axes (fe about Z, aa about X, rot about Y)",
            LoadAxes::Proximal => "the proximal segment's anatomical axes (the thorax's for the shoulder)",
            LoadAxes::Jcs => "the joint coordinate system, G⁻¹·v: the non-orthogonal components along proximal Z, the floating axis and distal Y (Grood & Suntay 1983), which sum to the vector",
            LoadAxes::JcsProjection => "the projections Gᵀ·v on the joint's rotation axes for its angle sequence: OpenSim's generalized forces (Desroches, Chèze & Dumas 2010)",
        }
        .to_string(),
        gravity_m_s2: subject.gravity,
        labels: subject.labels.clone(),
        sensor: subject.sensor.as_ref().map(|s| {
            let applied = result
                .arms
                .iter()
                .find(|a| a.side == s.side)
                .and_then(|a| a.hand_load.as_ref())
                .map_or(0.0, |h| h.lowpass_hz);
            sensor_methods(s, applied)
        }),
    }
}
