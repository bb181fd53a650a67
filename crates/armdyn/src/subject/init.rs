//! `armdyn init`: a subject file proposed from a static trial.
//!
//! [`propose`] reads the static trial's labels (C3D or TRC; for a C3D with a `ROTATION` group
//! and no markers, its segment poses), removes Vicon subject prefixes (`Name:LABEL`), decides
//! which [`Preset`] fits and, for `isb-clusters`, which canonical markers of
//! docs/conventions.md §2 the labels are (a case- and punctuation-insensitive match against
//! the canonical names and the spellings of [`SPELLINGS`] and [`WHOLE_LABELS`]). It proposes the
//! `[labels]` map, the arm sides, the lab's gravity (from the static thorax, a C3D's
//! `POINT:Y_SCREEN`, the markers' heights, or Theia3D's torso pose) and a static window, and
//! checks the proposal the way `analyze` will: it calibrates the subject from the static
//! trial (or poses it from the ROTATION group) with the same code. With probing trials
//! ([`InitOptions::probing`]) it proposes the `[probing]` table too ([`probing`]: the probe from
//! its markers, each trial's landmark from its file name, checked by the probed point's
//! position). [`Proposal::render`] writes the annotated subject file, every key of [`KEYS`]
//! commented with its meaning, unit and default.

mod labels;
mod pig;
mod render;

use super::marker_sets::MarkerSet;
use super::presets::Preset;
use super::reference::{KEYS, KeyDoc};
use super::{PoseAxes, SubjectFile};
use crate::analyze::{AnalyzeError, StaticTrial, calibrate_subject};
use crate::kinematics::SegmentKind;
use crate::kinematics::markers::{MarkerData, MarkerError};
use crate::model::Side;
use crate::warning::{Warning, WarningKind};
use armdyn_bsp::Sex;
use nalgebra::Vector3;
use std::path::{Path, PathBuf};

pub mod probing;

/// A landmark's name for messages.
fn landmark_name(n: &str) -> &'static str {
    match n {
        "IJ" => "incisura jugularis",
        "PX" => "xiphoid process",
        "C7" => "7th cervical vertebra",
        "T8" => "8th thoracic vertebra",
        "GH" => "shoulder centre (GH, SHA and SHP, or an acromion marker)",
        "EL" => "lateral epicondyle",
        "EM" => "medial epicondyle",
        "RS" => "radial styloid",
        "US" => "ulnar styloid",
        "MH2" => "second metacarpal head (optional: without it and MH5 there is no hand)",
        "MH5" => "fifth metacarpal head (optional: without it and MH2 there is no hand)",
        _ => "landmark",
    }
}

/// Standard gravity, m/s².
const G: f64 = 9.81;

/// The static windows tried, longest first, s: a shorter window of a trial that is not still
/// for one second may be (the movement limit is never raised).
const WINDOWS_S: [f64; 3] = [1.0, 0.5, 0.2];

/// Heights above the lab's floor that every marker of a seated or standing subject has, m.
const HUMAN_HEIGHTS_M: std::ops::RangeInclusive<f64> = 0.05..=2.5;

/// Body values used to check a proposal when the user has not given them (they scale the
/// segment parameters, not the calibration).
const PLACEHOLDER: (f64, f64, Sex) = (70.0, 1.75, Sex::Male);

/// What `armdyn init` is asked.
#[derive(Debug, Clone)]
pub struct InitOptions {
    /// The static trial (C3D or TRC).
    pub static_trial: PathBuf,
    /// The preset to use (default: the one that fits).
    pub preset: Option<Preset>,
    /// Body mass, kg.
    pub mass_kg: Option<f64>,
    /// Stature, m.
    pub height_m: Option<f64>,
    /// Sex.
    pub sex: Option<Sex>,
    /// The static pose from these frames, as the file counts them.
    pub static_frames: Option<[usize; 2]>,
    /// Where the subject file will be (for the check's messages); `subject.toml` if `None`.
    pub subject_path: Option<PathBuf>,
    /// The marker unit (`mm`, `cm`, `m`) for a file whose own unit is missing or unknown
    /// (written as `[processing] point_units`).
    pub units: Option<String>,
    /// Probing trials (one landmark touched by a digitising probe in each): proposed as the
    /// `[probing]` table (see [`probing`]).
    pub probing: Vec<PathBuf>,
    /// A file whose `[marker_set]` table (a subject file's, or a file of that table alone)
    /// names the lab's labels and their roles; it is searched before the built-in sets.
    pub marker_set: Option<PathBuf>,
}

/// Why no subject file could be proposed.
#[derive(Debug, thiserror::Error)]
pub enum InitError {
    /// The static trial could not be read.
    #[error(transparent)]
    Markers(#[from] MarkerError),
    /// The probing trials cannot be used as given (no known probe fits them, or the model
    /// cannot take them).
    #[error("{}: {message}", file.display())]
    Probing {
        /// The (first) probing trial.
        file: PathBuf,
        /// What is wrong and what to do.
        message: String,
    },
    /// The `--marker-set` file cannot be read or its table is wrong.
    #[error(transparent)]
    MarkerSet(#[from] crate::vocabulary::ConfigError),
    /// No arm of the isb-clusters model is found: the best draft is in `draft`, its open
    /// questions as `FILL_IN` lines, and `message` says what is missing.
    #[error("{}: {message}", file.display())]
    Refused {
        /// The static trial.
        file: PathBuf,
        /// What was found and what is missing.
        message: String,
        /// The draft subject file, to be written all the same.
        draft: Box<Proposal>,
    },
    /// No preset fits the recording: what is missing for the closest.
    #[error("{}: {message}", file.display())]
    NoPreset {
        /// The static trial.
        file: PathBuf,
        /// What was found and what is missing.
        message: String,
    },
}

impl InitError {
    /// The draft written all the same when the proposal is refused.
    pub fn draft(&self) -> Option<&Proposal> {
        match self {
            InitError::Refused { draft, .. } => Some(draft),
            _ => None,
        }
    }
}

/// Where a recognised label goes in the model.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Target {
    /// A thorax landmark (`IJ`, …): no side.
    Thorax(&'static str),
    /// An arm landmark (`GH`, `EL`, …) without its side letter.
    Arm(&'static str),
    /// A cluster marker of this segment.
    Cluster(SegmentKind),
}

/// How well a spelling names its target: 0 the landmark itself, 1 a neighbour used in its
/// place (said in a note).
type Rank = u8;

/// Words that name a model marker, matched after the side (`R`/`L`/`right`/`left`, leading or
/// trailing) and, for clusters, the trailing number are removed: canonical names, ISB and
/// common lab spellings (Vicon, OptiTrack/kineticstoolkit `AcromionR`, Motion Analysis
/// `RLE`/`R3M`, clusters `ArmR1`, `ForearmR1`, `GloveR1`; the fei-nta wheelchair upper-arm
/// cluster `AS PS AI PI`). Keys are lowercase letters and digits only.
pub const SPELLINGS: &[(&str, &str, Rank)] = &[
    ("ij", "IJ", 0),
    ("ster", "IJ", 0),
    ("sternum", "IJ", 0),
    ("jn", "IJ", 0),
    ("jugularnotch", "IJ", 0),
    ("incisurajugularis", "IJ", 0),
    ("px", "PX", 0),
    ("xiph", "PX", 0),
    ("xiphoid", "PX", 0),
    ("xyph", "PX", 0),
    ("c7", "C7", 0),
    ("t8", "T8", 0),
    ("sc", "SC", 0),
    ("scj", "SC", 0),
    ("sternoclavicular", "SC", 0),
    ("ac", "AC", 0),
    ("acj", "AC", 0),
    ("acromioclavicular", "AC", 0),
    ("gh", "GH", 0),
    ("ghj", "GH", 0),
    ("glenohumeral", "GH", 0),
    ("acromion", "GH", 1),
    ("sha", "SHA", 0),
    ("shp", "SHP", 0),
    ("el", "EL", 0),
    ("le", "EL", 0),
    ("lepi", "EL", 0),
    ("lateralepicondyle", "EL", 0),
    ("em", "EM", 0),
    ("me", "EM", 0),
    ("mepi", "EM", 0),
    ("medialepicondyle", "EM", 0),
    ("rs", "RS", 0),
    ("radialstyloid", "RS", 0),
    ("us", "US", 0),
    ("ulnarstyloid", "US", 0),
    ("mh2", "MH2", 0),
    ("mc2", "MH2", 0),
    ("mcp2", "MH2", 0),
    ("2m", "MH2", 0),
    ("mh3", "MH2", 1),
    ("mc3", "MH2", 1),
    ("3m", "MH2", 1),
    ("mh5", "MH5", 0),
    ("mc5", "MH5", 0),
    ("mcp5", "MH5", 0),
    ("5m", "MH5", 0),
    ("th", "cluster:TH", 0),
    ("thorax", "cluster:TH", 0),
    ("cl", "cluster:CL", 0),
    ("clav", "cluster:CL", 0),
    ("clavicle", "cluster:CL", 0),
    ("ua", "cluster:UA", 0),
    ("uarm", "cluster:UA", 0),
    ("upperarm", "cluster:UA", 0),
    ("arm", "cluster:UA", 0),
    ("humerus", "cluster:UA", 0),
    ("as", "cluster:UA", 0),
    ("ps", "cluster:UA", 0),
    ("ai", "cluster:UA", 0),
    ("pi", "cluster:UA", 0),
    ("fa", "cluster:FA", 0),
    ("forearm", "cluster:FA", 0),
    ("ha", "cluster:HA", 0),
    ("hand", "cluster:HA", 0),
    ("glove", "cluster:HA", 0),
];

/// Whole labels of one lab's marker set that name a model marker as they stand (no side is
/// removed: `EPICl` is the lateral epicondyle, not a left one): the IRSST/S2M set of pyomeca
/// (`STER`, `EPICl`, `STYLr`, `ARMl`, `LARM_elb`, …), whose arm is given by its position.
pub const WHOLE_LABELS: &[(&str, &str, Rank)] = &[
    ("t1", "C7", 1),
    ("t10", "T8", 1),
    ("sterr", "cluster:TH", 0),
    ("sterl", "cluster:TH", 0),
    ("clavsc", "SC", 0),
    ("clavac", "AC", 0),
    ("clavm", "cluster:CL", 0),
    ("clavant", "cluster:CL", 0),
    ("clavpost", "cluster:CL", 0),
    ("clavl", "cluster:CL", 0),
    ("acrotip", "SHA", 0),
    ("scapaa", "SHP", 0),
    ("epicl", "EL", 0),
    ("epicm", "EM", 0),
    ("stylr", "RS", 0),
    ("stylu", "US", 0),
    ("index", "MH2", 0),
    ("lastc", "MH5", 0),
    ("delt", "cluster:UA", 0),
    ("arml", "cluster:UA", 0),
    ("armm", "cluster:UA", 0),
    ("armpup", "cluster:UA", 0),
    ("armpdo", "cluster:UA", 0),
    ("larmm", "cluster:FA", 0),
    ("larml", "cluster:FA", 0),
    ("larmelb", "cluster:FA", 0),
    ("larmant", "cluster:FA", 0),
    ("stylrup", "cluster:FA", 0),
    ("wrist", "cluster:HA", 0),
    ("medh", "cluster:HA", 0),
    ("lath", "cluster:HA", 0),
];

fn target(name: &'static str) -> Target {
    const THORAX: [&str; 4] = ["IJ", "PX", "C7", "T8"];
    match name.strip_prefix("cluster:") {
        Some("TH") => Target::Cluster(SegmentKind::Thorax),
        Some("CL") => Target::Cluster(SegmentKind::Clavicle),
        Some("UA") => Target::Cluster(SegmentKind::UpperArm),
        Some("FA") => Target::Cluster(SegmentKind::Forearm),
        Some(_) => Target::Cluster(SegmentKind::Hand),
        None if THORAX.contains(&name) => Target::Thorax(name),
        None => Target::Arm(name),
    }
}

/// A label's key: lowercase ASCII letters and digits only.
fn key(label: &str) -> String {
    label
        .chars()
        .filter(char::is_ascii_alphanumeric)
        .map(|c| c.to_ascii_lowercase())
        .collect()
}

/// The label without a Vicon subject prefix (`Daphnee:STER` → `STER`).
pub fn strip_prefix(label: &str) -> &str {
    label.rsplit(':').next().unwrap_or(label)
}

fn lookup(table: &[(&str, &'static str, Rank)], k: &str) -> Option<(Target, Rank)> {
    table
        .iter()
        .find(|(s, _, _)| *s == k)
        .map(|(_, t, r)| (target(t), *r))
}

/// The side marks a key may carry, and the key without them.
fn sided(k: &str) -> Vec<(Side, &str)> {
    let mut out = Vec::new();
    for (mark, side) in [
        ("right", Side::Right),
        ("left", Side::Left),
        ("r", Side::Right),
        ("l", Side::Left),
    ] {
        if let Some(rest) = k.strip_prefix(mark).filter(|r| !r.is_empty()) {
            out.push((side, rest));
        }
        if let Some(rest) = k.strip_suffix(mark).filter(|r| !r.is_empty()) {
            out.push((side, rest));
        }
    }
    out
}

/// What a label names in the isb-clusters model: its target, side (`None`: not in the label),
/// the spelling's rank and its cluster number where it carries one.
fn recognise(label: &str) -> Option<(Target, Option<Side>, Rank)> {
    recognise_all(label, None).into_iter().next()
}

/// Every role a label plays (one, or a landmark and a tracking marker: Rancho's `RTB`): the
/// user's `[marker_set]` first, then the whole labels of [`WHOLE_LABELS`], the built-in marker
/// sets ([`super::marker_sets`]), and the spellings of [`SPELLINGS`].
fn recognise_all(label: &str, user: Option<&MarkerSet>) -> Vec<(Target, Option<Side>, Rank)> {
    let k = key(strip_prefix(label));
    if let Some(r) = user.and_then(|u| u.roles(label)) {
        return from_role(&r);
    }
    if let Some((t, r)) = lookup(WHOLE_LABELS, &k) {
        return vec![(t, None, r)];
    }
    if let Some(r) = super::marker_sets::builtin_roles(label) {
        return from_role(&r);
    }
    recognise_spelling(&k).into_iter().collect()
}

/// The targets of a marker-set role.
fn from_role(r: &super::marker_sets::Role) -> Vec<(Target, Option<Side>, Rank)> {
    let rank = Rank::from(r.stands_in);
    let landmark = r.landmark.map(|l| (target(l), r.side, rank));
    let tracking = r.tracking.map(|k| (Target::Cluster(k), r.side, 0));
    landmark.into_iter().chain(tracking).collect()
}

/// What a label's key names by the spellings of [`SPELLINGS`] (a side mark and a cluster
/// number taken off).
fn recognise_spelling(k: &str) -> Option<(Target, Option<Side>, Rank)> {
    if let Some((t, r)) = lookup(SPELLINGS, k) {
        return Some((t, None, r));
    }
    let arm = |t: &Target| !matches!(t, Target::Thorax(_));
    for (side, rest) in sided(k) {
        if let Some((t, r)) = lookup(SPELLINGS, rest).filter(|(t, _)| arm(t)) {
            return Some((t, Some(side), r));
        }
    }
    // Cluster markers carry a number: `RUA1`, `ArmR2`, `TH3`.
    let base = k.trim_end_matches(|c: char| c.is_ascii_digit());
    if base.len() == k.len() || base.is_empty() {
        return None;
    }
    let cluster = |t: &Target| matches!(t, Target::Cluster(_));
    if let Some((t, r)) = lookup(SPELLINGS, base).filter(|(t, _)| cluster(t)) {
        return Some((t, None, r));
    }
    sided(base).into_iter().find_map(|(side, rest)| {
        lookup(SPELLINGS, rest)
            .filter(|(t, _)| cluster(t) && *t != Target::Cluster(SegmentKind::Thorax))
            .map(|(t, r)| (t, Some(side), r))
    })
}

/// The labels, analog channels and poses of a static trial.
struct Recording {
    markers: Option<MarkerData>,
    analog_labels: Vec<String>,
    /// The force platforms.
    plates: Vec<Plate>,
    rotations: Option<armdyn_c3d::Rotations>,
    /// A C3D's parameter section (Plug-in Gait's `PROCESSING` measurements).
    parameters: Option<armdyn_c3d::Parameters>,
}

fn read_recording(path: &Path, units: Option<&str>) -> Result<Recording, InitError> {
    let trc = path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("trc"));
    if trc {
        return Ok(Recording {
            markers: Some(MarkerData::read(path, units)?),
            analog_labels: Vec::new(),
            plates: Vec::new(),
            rotations: None,
            parameters: None,
        });
    }
    crate::input::check_regular_file(path, "static trial").map_err(MarkerError::from)?;
    let mut c3d = armdyn_c3d::read_file_points(path, &armdyn_c3d::ReadOptions::default())
        .map_err(MarkerError::from)?;
    let rotations = c3d.rotations.take();
    let markers = if c3d.points.count() > 0 || rotations.is_none() {
        Some(MarkerData::take_from_c3d(&mut c3d, path, units)?)
    } else {
        None
    };
    // Plate geometry is in POINT:UNITS (a file without a known unit gives no plate origin).
    let k = c3d.points.metres_per_unit().unwrap_or(f64::NAN);
    let plates = c3d
        .force_platforms
        .iter()
        .map(|p| {
            let [x, y, z] = p.axes;
            // ORIGIN: from the measurement origin to the surface centre, in plate axes (a
            // positive z taken as the opposite convention, as the reader does).
            let o = if p.origin[2] > 0.0 {
                p.origin.map(|v| -v)
            } else {
                p.origin
            };
            let centre_m = p.centre.map(|v| v * k);
            let origin_m = std::array::from_fn(|i| {
                centre_m[i] - k * (x[i] * o[0] + y[i] * o[1] + z[i] * o[2])
            });
            Plate {
                plate_type: p.plate_type,
                channels: p.channels.clone(),
                axes: p.axes,
                centre_m,
                origin_m,
            }
        })
        .collect();
    Ok(Recording {
        markers,
        analog_labels: c3d.analogs.labels.clone(),
        plates,
        rotations,
        parameters: Some(std::mem::take(&mut c3d.parameters)),
    })
}

/// One proposed `[labels]` entry.
#[derive(Debug, Clone, PartialEq)]
pub struct LabelEntry {
    /// The canonical name (`RGH`, `TH1`).
    pub canonical: String,
    /// The label to write (without the subject prefix where that is unambiguous).
    pub label: String,
    /// A note for the file (a neighbour used in the landmark's place).
    pub note: Option<String>,
}

/// A proposed force/torque sensor: six analog channels that look like Fx … Mz.
#[derive(Debug, Clone, PartialEq)]
pub struct SensorProposal {
    /// Fx, Fy, Fz, Mx, My, Mz.
    pub channels: [String; 6],
    /// The other channel sets that also looked like one.
    pub others: Vec<[String; 6]>,
    /// When the channels are a force platform's off the floor: what its FORCE_PLATFORM
    /// parameters tell of the sensor's axes and origin.
    pub plate: Option<PlateSensor>,
}

/// A force platform proposed as the hand's sensor: one that is not in the floor (a handle,
/// a manipulandum, a pushrim's transducer exported as a plate), whose `CORNERS` give its axes
/// in the lab and `ORIGIN` its measurement origin.
#[derive(Debug, Clone, PartialEq)]
pub struct PlateSensor {
    /// The platform's number (1-based, as FORCE_PLATFORM counts them).
    pub number: usize,
    /// Sensor → lab: the plate's X, Y, Z axes in the lab as columns.
    pub rotation: [[f64; 3]; 3],
    /// The measurement origin in the lab, m.
    pub origin_m: [f64; 3],
}

/// A force platform of the recording, as `init` weighs it for the hand's sensor.
#[derive(Debug, Clone)]
struct Plate {
    plate_type: i32,
    channels: Vec<Option<usize>>,
    /// X, Y, Z in the lab.
    axes: [[f64; 3]; 3],
    /// The surface centre and the measurement origin in the lab, m.
    centre_m: [f64; 3],
    origin_m: [f64; 3],
}

/// A platform whose normal is within 10° of a lab axis and whose surface lies within 100 mm
/// of the lab's origin plane along it is in the floor (the usual gait plate): not a hand
/// sensor.
fn in_the_floor(p: &Plate) -> bool {
    let z = p.axes[2];
    (0..3).any(|k| z[k].abs() > 10f64.to_radians().cos() && p.centre_m[k].abs() < 0.1)
}

/// A proposed subject file and how it was decided.
#[derive(Debug, Clone)]
pub struct Proposal {
    /// The static trial.
    pub static_trial: PathBuf,
    /// The subject (with placeholder body values where none were given, see `body_given`).
    pub subject: SubjectFile,
    /// Which of mass, height, sex were given.
    pub body_given: [bool; 3],
    /// The label map, in the model's order.
    pub labels: Vec<LabelEntry>,
    /// How each choice was made (gravity, side, static window, labels), for the file's head.
    pub notes: Vec<String>,
    /// Warnings: guesses and missing markers (typed), and the check's own warnings.
    pub warnings: Vec<Warning>,
    /// The force sensor the analog channels suggest.
    pub sensor: Option<SensorProposal>,
    /// The check (the calibration `analyze` will run) on the proposal: `Err` with its message
    /// when `analyze` would refuse the file as it stands.
    pub check: Result<(), String>,
    /// Plug-in Gait's measurement keys: the trial's `PROCESSING` value, or `None` to fill in.
    pub plug_in_gait: Vec<(&'static str, Option<f64>)>,
    /// The probing trials assigned to landmarks (`[probing.landmarks]`).
    pub probed: Vec<probing::ProbedEntry>,
    /// The probing trials left out, with why.
    pub probing_left_out: Vec<probing::LeftOut>,
    /// The open questions of a refused proposal: canonical name and why it is open, written
    /// as `FILL_IN` lines of `[labels]`.
    pub open: Vec<(String, String)>,
    /// The sides some of whose markers were found (a refused proposal's `sides`).
    pub open_sides: Vec<Side>,
}

/// Proposes a subject file for the static trial of `opts`.
pub fn propose(opts: &InitOptions) -> Result<Proposal, InitError> {
    let mut p = draft(opts)?;
    // The rules `analyze` applies to every subject file it reads, on the values given (a body
    // mass of 2 000 kg is refused here, not only when the file is analysed).
    if p.check.is_ok() {
        let path = opts
            .subject_path
            .clone()
            .unwrap_or_else(|| PathBuf::from("subject.toml"));
        p.check = p.subject.validate(&path).map_err(|e| e.to_string());
    }
    Ok(p)
}

/// Refuses `--out` before anything is proposed: an existing file (init never replaces one) or
/// one of the inputs (the static and probing trials).
pub fn check_out(opts: &InitOptions, out: &Path) -> Result<(), crate::output::OutputError> {
    let inputs: Vec<PathBuf> = std::iter::once(opts.static_trial.clone())
        .chain(opts.probing.iter().cloned())
        .collect();
    crate::output::refuse_inputs_as_outputs(&inputs, &[out.to_path_buf()])?;
    if std::fs::symlink_metadata(out).is_ok() {
        return Err(crate::output::OutputError::Exists {
            path: out.to_path_buf(),
        });
    }
    Ok(())
}

impl Proposal {
    /// Writes the rendered subject file to `out` atomically (a temporary file renamed into
    /// place: a full disk leaves no file), never replacing a file, even one that appeared
    /// since [`check_out`].
    pub fn write_new(&self, out: &Path) -> Result<(), crate::output::OutputError> {
        use std::io::Write;
        let io = |source| crate::output::OutputError::Io {
            path: out.to_path_buf(),
            source,
        };
        let mut f = crate::output::AtomicFile::create(out).map_err(io)?;
        f.writer().write_all(self.render().as_bytes()).map_err(io)?;
        f.commit_new().map_err(|e| {
            if e.kind() == std::io::ErrorKind::AlreadyExists {
                crate::output::OutputError::Exists {
                    path: out.to_path_buf(),
                }
            } else {
                io(e)
            }
        })
    }
}

/// The proposal before the subject-file rules ([`propose`] applies them).
fn draft(opts: &InitOptions) -> Result<Proposal, InitError> {
    let path = &opts.static_trial;
    let rec = read_recording(path, opts.units.as_deref())?;
    let subject_path = opts
        .subject_path
        .clone()
        .unwrap_or_else(|| PathBuf::from("subject.toml"));
    let (mass, height, sex) = PLACEHOLDER;
    let mut subject = SubjectFile {
        id: subject_id(path, rec.markers.as_ref()),
        mass_kg: opts.mass_kg.unwrap_or(mass),
        height_m: opts.height_m.unwrap_or(height),
        sex: opts.sex.unwrap_or(sex),
        ..SubjectFile::default_child()
    };
    subject.processing.point_units = opts.units.clone();
    let mut p = Proposal {
        static_trial: path.clone(),
        subject: SubjectFile::default_child(),
        body_given: [
            opts.mass_kg.is_some(),
            opts.height_m.is_some(),
            opts.sex.is_some(),
        ],
        labels: Vec::new(),
        notes: Vec::new(),
        warnings: Vec::new(),
        sensor: propose_sensor(&rec.analog_labels, &plate_channels(&rec.plates))
            .or_else(|| propose_plate_sensor(&rec.analog_labels, &rec.plates)),
        check: Ok(()),
        plug_in_gait: Vec::new(),
        probed: Vec::new(),
        probing_left_out: Vec::new(),
        open: Vec::new(),
        open_sides: Vec::new(),
    };
    let mut plan = if opts.probing.is_empty() {
        None
    } else {
        if opts.preset == Some(Preset::Theia3d) {
            return Err(InitError::Probing {
                file: opts.probing[0].clone(),
                message: "probing trials give landmarks for the isb-clusters model; preset theia3d takes segment poses and no landmarks".into(),
            });
        }
        Some(probing::plan(
            &opts.probing,
            opts.units.as_deref(),
            &subject_path,
        )?)
    };
    let probed_names = |plan: &Option<probing::Plan>| -> Probed {
        plan.as_ref().map_or_else(Probed::default, |pl| Probed {
            names: pl.assigned.keys().cloned().collect(),
            probe_labels: pl.probe_labels.clone(),
        })
    };
    if let Some(s) = &p.sensor {
        p.notes.push(match &s.plate {
            Some(plate) => format!(
                "force platform {} (channels {}) is not in the floor: [sensor] below proposes it as the hand's sensor (commented out), fixed in the lab, with its axes (rotation) and measurement origin from FORCE_PLATFORM:CORNERS and ORIGIN; check the side, then uncomment",
                plate.number,
                s.channels.join(" ")
            ),
            None => format!(
                "analog channels {} look like a force/torque sensor: [sensor] below proposes them (commented out: state its side, origin and rotation, then uncomment; the file does not give the sensor's axes, so its rotation is an open question, FILL_IN)",
                s.channels.join(" ")
            ),
        });
        if !s.others.is_empty() {
            p.notes.push(format!(
                "{} more channel sets look like one: {}",
                s.others.len(),
                s.others
                    .iter()
                    .map(|c| c.join(" "))
                    .collect::<Vec<_>>()
                    .join("; ")
            ));
        }
    }
    let user_set = opts
        .marker_set
        .as_deref()
        .map(super::marker_sets::read_table)
        .transpose()?;
    subject.marker_set = user_set.clone();
    if let (Some(f), Some(u)) = (&opts.marker_set, &user_set) {
        p.notes.push(format!(
            "labels named by the [marker_set] of {} ({} labels) before the built-in sets",
            f.display(),
            u.markers.len()
        ));
    }
    let theia = theia3d_sides(rec.rotations.as_ref());
    // Plug-in Gait when asked, or when its arm markers are there and the isb-clusters model
    // finds no arm.
    let want_pig = match (opts.preset, rec.markers.as_ref()) {
        (Some(Preset::PlugInGaitUpper), Some(_)) => true,
        (None, Some(m)) => {
            plan.is_none() && plug_in_gait(m).is_some() && {
                let mut trial = p.clone();
                labels::isb_labels(m, &mut trial, &Probed::default(), user_set.as_ref()).is_err()
            }
        }
        _ => false,
    };
    if let (true, Some(m)) = (want_pig, rec.markers.as_ref()) {
        return pig::propose(opts, m, rec.parameters.as_ref(), subject, p, &subject_path);
    }
    // Without --preset: Theia3D's poses when there are no markers, or when the markers give
    // no arm of the isb-clusters model.
    let want_theia = match opts.preset {
        Some(Preset::Theia3d) => true,
        Some(Preset::IsbClusters) => false,
        Some(Preset::PlugInGaitUpper) => false,
        None => {
            !theia.is_empty()
                && plan.is_none()
                && rec.markers.as_ref().is_none_or(|m| {
                    let mut trial = p.clone();
                    labels::isb_labels(m, &mut trial, &Probed::default(), user_set.as_ref())
                        .is_err()
                })
        }
    };
    if want_theia {
        let Some(rot) = rec.rotations.as_ref().filter(|_| !theia.is_empty()) else {
            return Err(InitError::NoPreset {
                file: path.clone(),
                message: format!(
                    "preset theia3d needs a ROTATION group with Theia3D's r_uarm_4X4 and r_larm_4X4 (or l_…) signals; {}",
                    match &rec.rotations {
                        Some(r) => format!("the file's signals are {}", r.labels.join(", ")),
                        None => "the file has no ROTATION group".into(),
                    }
                ),
            });
        };
        subject.preset = Some(Preset::Theia3d);
        subject.sides = theia;
        p.notes.push(format!(
            "preset theia3d: the file's ROTATION group holds Theia3D's segment poses ({}); analyse the trials without --static",
            rot.labels.join(", ")
        ));
        subject.gravity = pose_gravity(rot, &mut p);
        super::presets::apply(&mut subject, &subject_path)
            .map_err(|e| no_preset(path, e.to_string()))?;
        p.check = crate::analyze::poses::pose_subject(&subject, &subject_path, path)
            .map(|m| p.warnings.extend(m.warnings))
            .map_err(|e| e.to_string());
        p.subject = subject;
        return Ok(p);
    }
    let Some(markers) = rec.markers.as_ref() else {
        return Err(no_preset(
            path,
            format!(
                "preset isb-clusters needs markers; the file holds none{}",
                if theia.is_empty() {
                    ""
                } else {
                    ", only Theia3D segment poses (preset theia3d)"
                }
            ),
        ));
    };
    subject.preset = Some(Preset::IsbClusters);
    let found = labels::isb_labels(markers, &mut p, &probed_names(&plan), user_set.as_ref());
    let (sides, thorax_up) = match (found, &plan) {
        (Err(InitError::NoPreset { file, message }), Some(pl)) if !pl.left_out.is_empty() => {
            return Err(InitError::NoPreset {
                file,
                message: format!("{message}; {}", pl.left_out_text()),
            });
        }
        (Err(InitError::NoPreset { file, message }), None) => {
            // The best draft all the same: what was found, the open questions as FILL_IN.
            subject.sides = if p.open_sides.is_empty() {
                vec![Side::Right]
            } else {
                p.open_sides.clone()
            };
            subject.labels = p
                .labels
                .iter()
                .map(|e| (e.canonical.clone(), e.label.clone()))
                .collect();
            subject.static_pose.frames = opts.static_frames;
            subject.gravity = hint_gravity(markers, &mut p);
            if p.open.is_empty() {
                for n in ["GH", "EL", "EM", "RS", "US"] {
                    p.open.push((
                        format!("R{n}"),
                        format!("{}: no label of the static trial is it", landmark_name(n)),
                    ));
                }
            }
            p.check = Err(message.clone());
            p.subject = subject;
            return Err(InitError::Refused {
                file,
                message,
                draft: Box::new(p),
            });
        }
        (found, _) => found?,
    };
    if let Some(pl) = plan.take() {
        pl.report(&mut p);
        subject.probing = Some(pl.config());
        p.probed = pl.assigned.into_values().collect();
        p.probing_left_out = pl.left_out;
    }
    subject.sides = sides;
    subject.labels = p
        .labels
        .iter()
        .map(|e| (e.canonical.clone(), e.label.clone()))
        .collect();
    // A cluster marker that lies on another segment moves there (analyze would refuse it).
    for m in crate::analyze::marker_positions::place_proposed(&mut subject, markers) {
        p.labels.retain(|e| e.canonical != m.from);
        if let Some(canonical) = m.to {
            p.labels.push(LabelEntry {
                canonical,
                label: m.label,
                note: None,
            });
        }
        p.notes.push(m.note);
    }
    subject.static_pose.frames = opts.static_frames;
    subject.gravity = match thorax_up {
        Some(up) => thorax_gravity(&up, markers, &mut p),
        None => hint_gravity(markers, &mut p),
    };
    check_isb(&mut subject, &subject_path, markers, &mut p);
    p.subject = subject;
    Ok(p)
}

fn no_preset(path: &Path, message: String) -> InitError {
    InitError::NoPreset {
        file: path.to_path_buf(),
        message,
    }
}

/// The subject's id: the Vicon subject prefix of the labels when they share one, else the
/// file's stem.
fn subject_id(path: &Path, markers: Option<&MarkerData>) -> String {
    let prefixes: Vec<&str> = markers
        .map(|m| {
            m.labels
                .iter()
                .filter(|l| recognise(l).is_some())
                .filter_map(|l| l.rsplit_once(':').map(|(p, _)| p))
                .collect()
        })
        .unwrap_or_default();
    match prefixes.first() {
        Some(first) if !first.is_empty() && prefixes.iter().all(|p| p == first) => {
            first.to_string()
        }
        _ => path
            .file_stem()
            .map_or("S01".into(), |s| s.to_string_lossy().into_owned()),
    }
}

/// The sides whose upper arm and forearm Theia3D poses.
fn theia3d_sides(rot: Option<&armdyn_c3d::Rotations>) -> Vec<Side> {
    let Some(rot) = rot else {
        return Vec::new();
    };
    [Side::Right, Side::Left]
        .into_iter()
        .filter(|side| {
            ["uarm", "larm"]
                .iter()
                .all(|s| rot.index_of(&format!("{side}_{s}_4X4")).is_some())
        })
        .collect()
}

/// Gravity from Theia3D's torso pose: its Z axis (proximal) is up in an upright subject.
fn pose_gravity(rot: &armdyn_c3d::Rotations, p: &mut Proposal) -> [f64; 3] {
    let up = rot.index_of("torso_4X4").map(|i| {
        (0..rot.frame_count)
            .filter_map(|k| rot.rotation(i, k))
            .map(|m| crate::analyze::poses::isb_axes(PoseAxes::Theia3d, &m)[1])
            .sum::<Vector3<f64>>()
    });
    match up.and_then(|u| u.try_normalize(1e-9)) {
        Some(up) => {
            let g = nearest_axis(&up);
            p.notes.push(format!(
                "gravity {}: the torso pose's long axis points along {} ({:.0}° off it)",
                show(&g),
                axis_name(&(-g)),
                up.angle(&(-g)).to_degrees()
            ));
            g.into()
        }
        None => {
            p.warnings.push(Warning::new(
                WarningKind::Calibration,
                "no torso_4X4 pose: gravity cannot be taken from the posture; the default [0, 0, -9.81] (Z up) is proposed, check it",
            ));
            [0.0, 0.0, -G]
        }
    }
}

/// −g along the signed lab axis nearest to `up`.
fn nearest_axis(up: &Vector3<f64>) -> Vector3<f64> {
    let i = up.iamax();
    let mut g = Vector3::zeros();
    g[i] = -G * up[i].signum();
    g
}

fn axis_name(up: &Vector3<f64>) -> String {
    let i = up.iamax();
    format!(
        "{}{}",
        if up[i] >= 0.0 { "+" } else { "−" },
        ["X", "Y", "Z"][i]
    )
}

fn show(g: &Vector3<f64>) -> String {
    format!("[{}, {}, {}]", num(g.x), num(g.y), num(g.z))
}

fn num(v: f64) -> String {
    let v = if v == 0.0 { 0.0 } else { v };
    format!("{v:?}")
}

/// The sides [`labels::isb_labels`] finds, and the static thorax's upward axis (when its
/// landmarks give it).
type Sides = (Vec<Side>, Option<Vector3<f64>>);

/// The landmarks that probing trials give (canonical names), and the probe's marker labels.
#[derive(Debug, Clone, Default)]
struct Probed {
    names: std::collections::BTreeSet<String>,
    probe_labels: Vec<String>,
}

/// When the labels are Plug-in Gait's upper body (four or more of its shoulder, elbow and
/// wrist-bar markers, [`crate::analyze::plug_in_gait::ARM_MARKERS`] but FIN, on either arm):
/// what to say, naming the markers found.
fn plug_in_gait(markers: &MarkerData) -> Option<String> {
    let found: Vec<String> = ["R", "L"]
        .into_iter()
        .flat_map(|s| {
            crate::analyze::plug_in_gait::ARM_MARKERS[..4]
                .iter()
                .map(move |m| format!("{s}{m}"))
        })
        .filter(|m| markers.labels.iter().any(|l| strip_prefix(l) == m))
        .collect();
    (found.len() >= 4).then(|| {
        format!(
            "the labels are Plug-in Gait's upper body ({}), which has no epicondyle or styloid markers: use --preset plug-in-gait-upper",
            found.join(", ")
        )
    })
}

/// The static thorax's upward (long) and rightward axes from its landmarks' mean positions
/// (ISB: Y = mid(IJ, C7) − mid(PX, T8), X from C7 to IJ, Z = X × Y to the right; without PX
/// or T8, the frame of IJ, C7 and the acromia, [`crate::kinematics::frames::thorax_from_acromia`]).
fn thorax_axes(
    markers: &MarkerData,
    found: &[(usize, Target, Option<Side>, Rank)],
) -> Option<(Vector3<f64>, Vector3<f64>, Vector3<f64>)> {
    // A frozen marker (a placeholder that never moves, or one at the lab's origin) is no
    // evidence of the thorax's axes, as in analyze's gravity check.
    let frozen: Vec<usize> = crate::analyze::marker_positions::frozen_markers(markers)
        .iter()
        .map(|f| f.index)
        .collect();
    let mean = |name: &str| {
        found
            .iter()
            .filter(|(i, t, _, _)| *t == Target::Thorax(leak(name)) && !frozen.contains(i))
            .min_by_key(|(_, _, _, r)| *r)
            .and_then(|(i, ..)| markers.mean(*i))
    };
    let (ij, c7) = (mean("IJ")?, mean("C7")?);
    if let (Some(px), Some(t8)) = (mean("PX"), mean("T8")) {
        let up = ((ij + c7) / 2.0 - (px + t8) / 2.0).try_normalize(1e-9)?;
        let right = (ij - c7).cross(&up).try_normalize(1e-9)?;
        return Some((up, right, ij));
    }
    // The acromia (AC, else a GH stand-in) of both sides, sided by their labels.
    let acromion = |side: Side| {
        ["AC", "GH"].into_iter().find_map(|n| {
            found
                .iter()
                .filter(|(_, t, s, _)| *t == Target::Arm(n) && *s == Some(side))
                .min_by_key(|(_, _, _, r)| *r)
                .and_then(|(i, ..)| markers.mean(*i))
        })
    };
    let f = crate::kinematics::frames::thorax_from_acromia(
        &ij,
        &c7,
        &acromion(Side::Right)?,
        &acromion(Side::Left)?,
    )
    .ok()?;
    Some((
        f.rotation.column(1).into_owned(),
        f.rotation.column(2).into_owned(),
        ij,
    ))
}

/// The side of labels that carry none: right of the static thorax's sagittal plane or left of
/// it; right, said in a warning, without a thorax.
fn side_from_position(
    markers: &MarkerData,
    thorax: Option<(Vector3<f64>, Vector3<f64>, Vector3<f64>)>,
    unsided: &[usize],
    p: &mut Proposal,
) -> Side {
    let arm: Vec<Vector3<f64>> = unsided.iter().filter_map(|i| markers.mean(*i)).collect();
    if let (Some((_, right, ij)), false) = (thorax, arm.is_empty()) {
        let centre = arm.iter().sum::<Vector3<f64>>() / arm.len() as f64;
        let d = (centre - ij).dot(&right);
        let side = if d >= 0.0 { Side::Right } else { Side::Left };
        p.notes.push(format!(
            "the arm markers carry no side in their labels; they lie {:.0} mm {} of the static thorax's sagittal plane: side {side}",
            d.abs() * 1000.0,
            if d >= 0.0 { "right" } else { "left" }
        ));
        return side;
    }
    p.warnings.push(Warning::new(
        WarningKind::Labels,
        "the arm markers carry no side in their labels and there is no thorax to tell it from their position: the right arm is assumed (rename them R… or L… if it is the left)",
    ));
    Side::Right
}

/// The `'static` name of a thorax landmark.
fn leak(name: &str) -> &'static str {
    ["IJ", "PX", "C7", "T8"]
        .into_iter()
        .find(|n| *n == name)
        .unwrap_or("IJ")
}

/// Gravity from the static thorax's long axis: along the nearest lab axis.
fn thorax_gravity(up: &Vector3<f64>, markers: &MarkerData, p: &mut Proposal) -> [f64; 3] {
    let g = nearest_axis(up);
    p.notes.push(format!(
        "gravity {}: the static thorax's long axis points along {} ({:.0}° off it)",
        show(&g),
        axis_name(&(-g)),
        up.angle(&(-g)).to_degrees()
    ));
    if let Some(h) = markers.vertical_hint
        && h.angle(&(-g)).to_degrees() > 45.0
    {
        p.warnings.push(Warning::new(
            WarningKind::Calibration,
            format!(
                "the file's POINT:Y_SCREEN says the lab's vertical is {}, the static thorax {}: the thorax is followed",
                axis_name(&h),
                axis_name(&(-g))
            ),
        ));
    }
    g.into()
}

/// The static window and the check of an isb-clusters proposal: the static trial is
/// calibrated as `analyze` will calibrate it (shorter still windows are tried when the
/// stillest second moves).
fn check_isb(subject: &mut SubjectFile, path: &Path, markers: &MarkerData, p: &mut Proposal) {
    let given = subject.static_pose.frames.is_some();
    let windows: &[f64] = if given { &[1.0] } else { &WINDOWS_S };
    let mut first_refusal = None;
    for &w in windows {
        subject.static_pose.window_s = w;
        match calibrate_subject(subject, path, &StaticTrial::data(markers)) {
            Ok(model) => {
                let span = &model.static_window.frames;
                p.notes.push(if given {
                    format!("static pose: the frames given, {span}")
                } else if let Some(refused) = &first_refusal {
                    format!(
                        "static pose: the stillest {w} s, {span} (the stillest second was refused: {refused})"
                    )
                } else {
                    format!("static pose: the stillest second, {span}")
                });
                p.warnings.extend(model.warnings);
                return;
            }
            Err(e @ AnalyzeError::Static { .. }) if !given => {
                first_refusal.get_or_insert(e.to_string());
            }
            Err(e) => {
                first_refusal = Some(e.to_string());
                break;
            }
        }
    }
    subject.static_pose.window_s = 1.0;
    p.check = Err(first_refusal.unwrap_or_default());
}

/// Gravity without a thorax: the file's `POINT:Y_SCREEN`, else the one signed lab axis along
/// which every marker is at a human height.
fn hint_gravity(markers: &MarkerData, p: &mut Proposal) -> [f64; 3] {
    if let Some(h) = markers.vertical_hint {
        let g = nearest_axis(&h);
        p.notes.push(format!(
            "gravity {}: no thorax landmarks; the file's POINT:Y_SCREEN gives the lab's vertical as {}",
            show(&g),
            axis_name(&h)
        ));
        return g.into();
    }
    let means: Vec<Vector3<f64>> = (0..markers.labels.len())
        .filter_map(|i| markers.mean(i))
        .collect();
    let fits: Vec<Vector3<f64>> = (0..3)
        .flat_map(|axis| [1.0, -1.0].map(|s| Vector3::ith(axis, s)))
        .filter(|up| {
            !means.is_empty() && means.iter().all(|m| HUMAN_HEIGHTS_M.contains(&m.dot(up)))
        })
        .collect();
    if let [up] = fits.as_slice() {
        let g = nearest_axis(up);
        p.notes.push(format!(
            "gravity {}: no thorax and no POINT:Y_SCREEN; only along {} is every marker at a human height above the floor",
            show(&g),
            axis_name(up)
        ));
        return g.into();
    }
    p.warnings.push(Warning::new(
        WarningKind::Calibration,
        "no thorax, no POINT:Y_SCREEN, and the markers' heights do not tell the lab's vertical: the default gravity [0, 0, -9.81] (Z up) is proposed; check it",
    ));
    [0.0, 0.0, -G]
}

/// Six analog channels named like a force/torque sensor (`Fx Fy Fz Mx My Mz`, `FX1 … MZ1`,
/// `Force.Fx1 … Moment.Mz1`), force-platform channels excepted.
fn propose_sensor(labels: &[String], plates: &[usize]) -> Option<SensorProposal> {
    const AXES: [&str; 6] = ["fx", "fy", "fz", "mx", "my", "mz"];
    // The family of a channel: its lowercase label with the axis and the words force/moment
    // taken out.
    let family = |label: &str| -> Option<(String, usize)> {
        let l = label.to_ascii_lowercase();
        AXES.iter().enumerate().find_map(|(a, ax)| {
            let at = l.find(ax)?;
            let f = format!("{}{{}}{}", &l[..at], &l[at + 2..]);
            Some((f.replace("force", "").replace("moment", ""), a))
        })
    };
    let mut families: Vec<(String, [Option<usize>; 6])> = Vec::new();
    for (i, l) in labels.iter().enumerate() {
        if plates.contains(&i) {
            continue;
        }
        let Some((f, a)) = family(l) else { continue };
        match families.iter_mut().find(|(g, _)| *g == f) {
            Some((_, slots)) => {
                slots[a].get_or_insert(i);
            }
            None => {
                let mut slots = [None; 6];
                slots[a] = Some(i);
                families.push((f, slots));
            }
        }
    }
    let mut complete = families
        .into_iter()
        .filter_map(|(_, s)| {
            let idx: Option<Vec<usize>> = s.into_iter().collect();
            idx.map(|v| std::array::from_fn(|k| labels[v[k]].clone()))
        })
        .collect::<Vec<[String; 6]>>()
        .into_iter();
    let channels = complete.next()?;
    Some(SensorProposal {
        channels,
        others: complete.collect(),
        plate: None,
    })
}

/// The analog channels (0-based) that belong to force platforms.
fn plate_channels(plates: &[Plate]) -> Vec<usize> {
    plates
        .iter()
        .flat_map(|p| p.channels.iter().flatten().copied())
        .collect()
}

/// A type-2 force platform that is not in the floor ([`in_the_floor`]) as the hand's sensor:
/// its six channels (Fx Fy Fz Mx My Mz about its measurement origin), and from its
/// FORCE_PLATFORM parameters the sensor → lab rotation and the origin (the first such plate;
/// a type-4 plate's calibration matrix is not proposed).
fn propose_plate_sensor(labels: &[String], plates: &[Plate]) -> Option<SensorProposal> {
    plates.iter().enumerate().find_map(|(i, p)| {
        if p.plate_type != 2 || in_the_floor(p) || p.origin_m.iter().any(|v| !v.is_finite()) {
            return None;
        }
        // Its six channels, each one the file has.
        let ch: Vec<String> = p
            .channels
            .iter()
            .map(|c| c.and_then(|c| labels.get(c)).cloned())
            .collect::<Option<_>>()?;
        let channels: [String; 6] = ch.try_into().ok()?;
        let [x, y, z] = p.axes;
        // For the file: the axes to 1e-9 (no 6e-17 for a zero), the origin to a micrometre.
        let round = |v: f64, q: f64| ((v * q).round() / q) + 0.0;
        Some(SensorProposal {
            channels,
            others: Vec::new(),
            plate: Some(PlateSensor {
                number: i + 1,
                rotation: std::array::from_fn(|r| [x[r], y[r], z[r]].map(|v| round(v, 1e9))),
                origin_m: p.origin_m.map(|v| round(v, 1e6)),
            }),
        })
    })
}

impl Proposal {
    /// The body values still to fill in (`mass_kg`, `height_m`, `sex`).
    pub fn missing_body(&self) -> Vec<&'static str> {
        ["mass_kg", "height_m", "sex"]
            .into_iter()
            .zip(self.body_given)
            .filter(|(_, given)| !given)
            .map(|(k, _)| k)
            .chain(
                self.plug_in_gait
                    .iter()
                    .filter(|(_, v)| v.is_none())
                    .map(|(k, _)| *k),
            )
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn r(label: &str) -> Option<(Target, Option<Side>, Rank)> {
        recognise(label)
    }

    #[test]
    fn lab_spellings_are_recognised() {
        use SegmentKind as K;
        let right = Some(Side::Right);
        let left = Some(Side::Left);
        for (label, want) in [
            ("RGH", (Target::Arm("GH"), right, 0)),
            ("Child01:REL", (Target::Arm("EL"), right, 0)),
            ("LateralEpicondyleR", (Target::Arm("EL"), right, 0)),
            ("AcromionR", (Target::Arm("GH"), right, 1)),
            ("RAC", (Target::Arm("AC"), right, 0)),
            ("R3M", (Target::Arm("MH2"), right, 1)),
            ("L5M", (Target::Arm("MH5"), left, 0)),
            ("ArmR1", (Target::Cluster(K::UpperArm), right, 0)),
            ("ArmL2", (Target::Cluster(K::UpperArm), left, 0)),
            ("ForearmR3", (Target::Cluster(K::Forearm), right, 0)),
            ("GloveR1", (Target::Cluster(K::Hand), right, 0)),
            ("RAS", (Target::Cluster(K::UpperArm), right, 0)),
            ("TH1", (Target::Cluster(K::Thorax), None, 0)),
            ("RCL2", (Target::Cluster(K::Clavicle), right, 0)),
            ("Daphnee:STER", (Target::Thorax("IJ"), None, 0)),
            ("Daphnee:T1", (Target::Thorax("C7"), None, 1)),
            ("EPICl", (Target::Arm("EL"), None, 0)),
            ("STYLr", (Target::Arm("RS"), None, 0)),
            ("ARMl", (Target::Cluster(K::UpperArm), None, 0)),
            ("LARM_elb", (Target::Cluster(K::Forearm), None, 0)),
            ("CLAVl", (Target::Cluster(K::Clavicle), None, 0)),
            ("STERl", (Target::Cluster(K::Thorax), None, 0)),
            ("ij", (Target::Thorax("IJ"), None, 0)),
        ] {
            assert_eq!(r(label), Some(want), "{label}");
        }
        for label in [
            "RW",
            "ASISr",
            "SCAPl",
            "boite:gauche_ext",
            "OlecraneR",
            "Probe1",
            "Head1",
            "V_mid_elbow_r",
            "RC7",
        ] {
            assert_eq!(r(label), None, "{label}");
        }
    }

    #[test]
    fn force_like_channels_are_proposed_and_plates_are_not() {
        let labels: Vec<String> = [
            "FX1",
            "FY1",
            "FZ1",
            "MX1",
            "MY1",
            "MZ1",
            "Force.Fx2",
            "Force.Fy2",
            "Force.Fz2",
            "Moment.Mx2",
            "Moment.My2",
            "Moment.Mz2",
            "EMG1",
        ]
        .map(String::from)
        .to_vec();
        // The first six are a force plate's.
        let s = propose_sensor(&labels, &[0, 1, 2, 3, 4, 5]).unwrap();
        assert_eq!(s.channels[0], "Force.Fx2");
        assert_eq!(s.channels[5], "Moment.Mz2");
        assert!(s.others.is_empty());
        let s = propose_sensor(&labels, &[]).unwrap();
        assert_eq!(s.channels[0], "FX1");
        assert_eq!(s.others.len(), 1);
        // Five of six: no sensor.
        assert!(propose_sensor(&labels[..5], &[]).is_none());
        assert!(propose_sensor(&["Voltage.1".to_string()], &[]).is_none());
    }
}
