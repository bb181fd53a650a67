//! One error type for every way in: [`Error`], a [`ErrorKind`] and a [`Location`] taken from
//! the typed error it was converted from, and the one line the command line prints.
//!
//! Each module keeps its own typed error (`thiserror`); `Error::from` turns any of them into
//! this one. The command line prints `armdyn: error: {error}` and Python raises the exception
//! class of [`Error::kind`] with the [`Location`]'s parts as attributes: the same text both
//! ways, by construction. No module of the library uses this one (it converts the errors of
//! every layer, so it sits above them; no import reaches back).
//!
//! The kinds are what went wrong, as a user fixes it:
//! - [`ErrorKind::Config`]: a subject, simulation, virtual-lab or study file, or an argument
//!   (a crop outside the trial, a key of a bad value);
//! - [`ErrorKind::C3d`]: a C3D file that cannot be decoded (with its byte offset and
//!   parameter);
//! - [`ErrorKind::File`]: a file that cannot be read or written (a special file, too large,
//!   not text, an OS error, an output that would replace an input);
//! - [`ErrorKind::Marker`]: marker data that cannot be used (units, rate, a TRC line, an
//!   ambiguous label);
//! - [`ErrorKind::Kinematics`]: calibration or tracking (a landmark missing, a degenerate
//!   segment frame, a static trial that gives no pose);
//! - [`ErrorKind::Sensor`]: the force/torque sensor's channels;
//! - [`ErrorKind::Analysis`]: any other analysis failure (two trials with one output name,
//!   inconsistent arrays);
//! - [`ErrorKind::Simulation`]: a simulation or the virtual lab;
//! - [`ErrorKind::Study`]: a study (a trial without a repetition, a figure);
//! - [`ErrorKind::Internal`]: a value the command line could not serialise (a bug).
//!
//! The location holds what the typed error names: the file, the key (dotted, or the argument),
//! the line (TRC, `.osim`), the byte offset (C3D), the C3D parameter, the segment, the marker
//! and its label, the landmark, the study's subject, and the frames (as the file counts them,
//! with their times: a static window that moves, with the marker that moves most).

use crate::analyze::AnalyzeError;
use crate::dynamics::DynamicsError;
use crate::input::{InputError, MemoryError};
use crate::kinematics::KinematicsError;
use crate::kinematics::markers::MarkerError;
use crate::output::OutputError;
use crate::simulate::SimulationError;
use crate::subject::init::InitError;
use crate::subject::osim::OsimError;
use crate::synth::SynthError;
use crate::vocabulary::ConfigError;
use std::path::{Path, PathBuf};

/// What went wrong (see the [module docs](self)).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum ErrorKind {
    /// A configuration file or an argument.
    Config,
    /// A C3D file's content.
    C3d,
    /// Reading or writing a file.
    File,
    /// Marker data.
    Marker,
    /// Calibration or tracking.
    Kinematics,
    /// The force/torque sensor.
    Sensor,
    /// Any other analysis failure.
    Analysis,
    /// A simulation or the virtual lab.
    Simulation,
    /// A study.
    Study,
    /// A bug (a value that could not be serialised).
    Internal,
}

/// Where an error is: each part is `None` when the typed error does not name it.
#[derive(Debug, Clone, Default, PartialEq)]
#[non_exhaustive]
pub struct Location {
    /// The file concerned.
    pub file: Option<PathBuf>,
    /// The key (`segments.r_hand.mass_kg`, `point_units`, the TOML location) or argument.
    pub key: Option<String>,
    /// 1-based line (a TRC or `.osim` file).
    pub line: Option<usize>,
    /// Byte offset of the offending structure (a C3D file).
    pub byte_offset: Option<usize>,
    /// `GROUP:NAME` of the offending C3D parameter.
    pub parameter: Option<String>,
    /// The segment (a degenerate frame, a body segment parameter).
    pub segment: Option<String>,
    /// The canonical marker name.
    pub marker: Option<String>,
    /// The label in the file (of a marker or a landmark).
    pub label: Option<String>,
    /// The landmark's canonical name.
    pub landmark: Option<String>,
    /// The study's subject id.
    pub subject: Option<String>,
    /// The frames concerned, as the file counts them, with their times.
    pub frames: Option<crate::warning::FrameSpan>,
}

impl Location {
    /// This location in `file`.
    pub fn with_file(mut self, file: impl Into<PathBuf>) -> Self {
        self.file = Some(file.into());
        self
    }

    /// This location on `key`.
    pub fn with_key(mut self, key: impl Into<String>) -> Self {
        self.key = Some(key.into());
        self
    }

    /// This location in subject `id`'s data.
    pub fn with_subject(mut self, id: impl Into<String>) -> Self {
        self.subject = Some(id.into());
        self
    }

    fn file(file: &Path) -> Self {
        Location::default().with_file(file)
    }
}

/// One error of armdyn: its kind, its location and the one-line message the command line
/// prints after `armdyn: error: ` (its `Display`).
#[derive(Debug, Clone, PartialEq)]
pub struct Error {
    kind: ErrorKind,
    // Boxed: a `Result` with this error stays small.
    location: Box<Location>,
    message: String,
    os_error: Option<i32>,
    units: Option<String>,
}

impl std::fmt::Display for Error {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.message)
    }
}

impl std::error::Error for Error {}

impl Error {
    /// An error of `kind` with `message`, at no location.
    pub fn new(kind: ErrorKind, message: impl Into<String>) -> Self {
        Error {
            kind,
            location: Box::default(),
            message: message.into(),
            os_error: None,
            units: None,
        }
    }

    /// A bad argument: a [`ErrorKind::Config`] on `key`, the message `key: {message}`.
    pub fn argument(key: &str, message: impl std::fmt::Display) -> Self {
        Error::new(ErrorKind::Config, format!("{key}: {message}"))
            .at(Location::default().with_key(key))
    }

    /// What went wrong.
    pub fn kind(&self) -> ErrorKind {
        self.kind
    }

    /// Where.
    pub fn location(&self) -> &Location {
        &self.location
    }

    /// The one line (also `Display`).
    pub fn message(&self) -> &str {
        &self.message
    }

    /// The operating system's error number, for an I/O error.
    pub fn os_error(&self) -> Option<i32> {
        self.os_error
    }

    /// The unit text that was not understood (unknown point units).
    pub fn units(&self) -> Option<&str> {
        self.units.as_deref()
    }

    /// This error at `location` (replacing its own).
    pub fn at(mut self, location: Location) -> Self {
        *self.location = location;
        self
    }

    /// This error as `kind`.
    pub fn with_kind(mut self, kind: ErrorKind) -> Self {
        self.kind = kind;
        self
    }

    /// This error with `message` (a wrapping error's line).
    pub fn with_message(mut self, message: impl Into<String>) -> Self {
        self.message = message.into();
        self
    }

    /// In `file`, unless the error names a file already.
    pub fn in_file(mut self, file: &Path) -> Self {
        self.location.file.get_or_insert_with(|| file.to_path_buf());
        self
    }

    /// The message after `context: ` (the context leads, as a wrapping error's own text), the
    /// kind and location kept.
    pub fn context(mut self, context: impl std::fmt::Display) -> Self {
        let context = context.to_string();
        self.message = if context.contains(&self.message) {
            context
        } else {
            format!("{context}: {}", self.message)
        };
        self
    }

    fn os(mut self, e: &std::io::Error) -> Self {
        self.os_error = e.raw_os_error();
        self
    }
}

/// The error and its causes on one line, skipping a cause whose text the line before it
/// already contains (library errors often embed their source), newlines as spaces.
pub fn one_line(e: &(dyn std::error::Error + 'static)) -> String {
    let mut line = String::new();
    let mut cause: Option<&(dyn std::error::Error + 'static)> = Some(e);
    while let Some(c) = cause {
        let text = c.to_string();
        if !line.contains(&text) {
            if !line.is_empty() {
                line.push_str(": ");
            }
            line.push_str(&text);
        }
        cause = c.source();
    }
    line.replace('\n', " ")
}

/// Each error type's kind and location, `message` the line to show (the outermost error's).
trait Classify {
    fn classify(&self, message: String) -> Error;
}

macro_rules! from_classified {
    ($($t:ty),* $(,)?) => {$(
        impl From<$t> for Error {
            fn from(e: $t) -> Self {
                e.classify(one_line(&e))
            }
        }
    )*};
}

from_classified!(
    ConfigError,
    MemoryError,
    InputError,
    OutputError,
    armdyn_c3d::Error,
    MarkerError,
    KinematicsError,
    DynamicsError,
    AnalyzeError,
    SimulationError,
    SynthError,
    InitError,
    OsimError,
    armdyn_bsp::BspError,
    std::io::Error,
);

impl Classify for ConfigError {
    fn classify(&self, message: String) -> Error {
        Error::new(ErrorKind::Config, message).at(Location::file(&self.file).with_key(&self.key))
    }
}

impl Classify for MemoryError {
    fn classify(&self, message: String) -> Error {
        Error::new(ErrorKind::Config, message).at(Location::default().with_key(&self.key))
    }
}

impl Classify for std::io::Error {
    fn classify(&self, message: String) -> Error {
        Error::new(ErrorKind::File, message).os(self)
    }
}

impl Classify for InputError {
    fn classify(&self, message: String) -> Error {
        let e = Error::new(ErrorKind::File, message).at(Location::file(self.path()));
        match self {
            InputError::Io { source, .. } => e.os(source),
            _ => e,
        }
    }
}

impl Classify for OutputError {
    fn classify(&self, message: String) -> Error {
        let e = Error::new(ErrorKind::File, message).at(Location::file(self.path()));
        match self {
            OutputError::Io { source, .. } => e.os(source),
            _ => e,
        }
    }
}

impl Classify for armdyn_c3d::Error {
    fn classify(&self, message: String) -> Error {
        use armdyn_c3d::Error as E;
        let c3d = |offset: Option<usize>, parameter: Option<&String>| {
            Error::new(ErrorKind::C3d, message.clone()).at(Location {
                byte_offset: offset,
                parameter: parameter.cloned(),
                ..Location::default()
            })
        };
        match self {
            E::InFile { path, source } => source.classify(message).in_file(path),
            E::NotAFile { path, .. } => {
                Error::new(ErrorKind::File, message).at(Location::file(path))
            }
            E::Io { path, source } => source.classify(message).at(Location::file(path)),
            E::Truncated { offset, .. } | E::Header { offset, .. } | E::Data { offset, .. } => {
                c3d(Some(*offset), None)
            }
            E::Parameter {
                offset, parameter, ..
            } => c3d(Some(*offset), parameter.as_ref()),
            E::Strict(w) => c3d(w.offset, None),
            E::UnknownUnits(u) | E::UnknownUnitOverride(u) => Error {
                units: Some(u.clone()),
                ..c3d(None, None)
            },
            _ => c3d(None, None),
        }
    }
}

impl Classify for MarkerError {
    fn classify(&self, message: String) -> Error {
        let marker =
            |location: Location| Error::new(ErrorKind::Marker, message.clone()).at(location);
        match self {
            MarkerError::C3d(c) => c.classify(message),
            MarkerError::UnknownUnits { file, units } => Error {
                units: Some(units.clone()),
                ..marker(Location::file(file).with_key("point_units"))
            },
            MarkerError::NoRate { file } | MarkerError::NoPoints { file } => {
                marker(Location::file(file))
            }
            MarkerError::PointSection { file, offset, .. } => marker(Location {
                byte_offset: Some(*offset),
                ..Location::file(file)
            }),
            MarkerError::AmbiguousLabel {
                file, name, label, ..
            } => marker(Location {
                marker: Some(name.clone()),
                label: Some(label.clone()),
                ..Location::file(file)
            }),
            MarkerError::Io { file, source } => source.classify(message).at(Location::file(file)),
            MarkerError::Input(i) => i.classify(message),
            MarkerError::Trc { file, line, .. } => marker(Location {
                line: Some(*line),
                ..Location::file(file)
            }),
        }
    }
}

impl Classify for KinematicsError {
    fn classify(&self, message: String) -> Error {
        let location = match self {
            KinematicsError::MissingLandmark {
                landmark,
                label,
                file,
            } => Location {
                landmark: Some(landmark.clone()),
                label: Some(label.clone()),
                ..Location::file(file)
            },
            KinematicsError::TooFewMarkers { file, .. }
            | KinematicsError::Processing { file, .. }
            | KinematicsError::NoThoraxToMirror { file, .. } => Location::file(file),
            KinematicsError::Frame { source, file } => Location {
                segment: Some(source.segment.to_string()),
                ..Location::file(file)
            },
        };
        Error::new(ErrorKind::Kinematics, message).at(location)
    }
}

impl Classify for DynamicsError {
    fn classify(&self, message: String) -> Error {
        Error::new(ErrorKind::Analysis, message)
    }
}

impl Classify for AnalyzeError {
    fn classify(&self, message: String) -> Error {
        let at = |kind, location| Error::new(kind, message.clone()).at(location);
        match self {
            AnalyzeError::Markers(m) => m.classify(message),
            AnalyzeError::Kinematics(k) => k.classify(message),
            AnalyzeError::Config(c) => c.classify(message),
            AnalyzeError::Sensor { file, .. } => at(ErrorKind::Sensor, Location::file(file)),
            AnalyzeError::Io { path, source } => source.classify(message).at(Location::file(path)),
            AnalyzeError::Dynamics(d) => d.classify(message),
            AnalyzeError::Input(i) => i.classify(message),
            AnalyzeError::Static {
                file, at: fault, ..
            } => {
                let mut l = Location::file(file).with_key("static");
                if let Some(f) = fault {
                    l.frames = Some(f.0);
                    l.marker = Some(f.1.clone());
                }
                at(ErrorKind::Kinematics, l)
            }
            AnalyzeError::Crop { file, .. } => {
                at(ErrorKind::Config, Location::file(file).with_key("crop"))
            }
            AnalyzeError::Output(o) => o.classify(message),
            AnalyzeError::SameOutput { second, .. } => {
                at(ErrorKind::Analysis, Location::file(second))
            }
        }
    }
}

impl Classify for SimulationError {
    fn classify(&self, message: String) -> Error {
        match self {
            SimulationError::Config(c) => c.classify(message),
            SimulationError::Dynamics(_) => Error::new(ErrorKind::Simulation, message),
        }
    }
}

impl Classify for SynthError {
    fn classify(&self, message: String) -> Error {
        match self {
            SynthError::Config(c) => c.classify(message),
            SynthError::C3d { path, source } => source.classify(message).in_file(path),
            SynthError::Io { path, source } => source.classify(message).at(Location::file(path)),
            SynthError::Dynamics(_) => Error::new(ErrorKind::Simulation, message),
            SynthError::Output(o) => o.classify(message).with_kind(ErrorKind::Simulation),
        }
    }
}

impl Classify for InitError {
    fn classify(&self, message: String) -> Error {
        match self {
            InitError::Markers(m) => m.classify(message),
            InitError::MarkerSet(c) => c.classify(message),
            InitError::Probing { file, .. } => {
                Error::new(ErrorKind::Kinematics, message).at(Location::file(file))
            }
            InitError::Refused { file, .. } | InitError::NoPreset { file, .. } => {
                Error::new(ErrorKind::Marker, message).at(Location::file(file))
            }
        }
    }
}

impl Classify for OsimError {
    fn classify(&self, message: String) -> Error {
        let config = |file: &Path, line: u32| {
            Error::new(ErrorKind::Config, message.clone()).at(Location {
                line: Some(line as usize),
                ..Location::file(file)
            })
        };
        match self {
            OsimError::Input(i) => i.classify(message),
            OsimError::Xml { file, line, .. } | OsimError::Unsupported { file, line, .. } => {
                config(file, *line)
            }
            OsimError::Chain { .. } => Error::new(ErrorKind::Config, message),
        }
    }
}

impl Classify for armdyn_bsp::BspError {
    fn classify(&self, message: String) -> Error {
        use armdyn_bsp::BspError as B;
        let key = |k: &str| Location::default().with_key(k);
        let segment = |s: &dyn std::fmt::Display| Location {
            segment: Some(s.to_string()),
            ..Location::default()
        };
        let location = match self {
            B::InvalidInput { quantity, .. } | B::Implausible { quantity, .. } => key(quantity),
            B::NonFinite {
                segment: s,
                quantity,
            } => segment(s).with_key(*quantity),
            B::InvalidLength { segment: s, .. } | B::OutsideSample { segment: s, .. } => segment(s),
            B::NonPositiveMass { segment: s, .. }
            | B::NotSymmetric { segment: s, .. }
            | B::NotPositiveDefinite { segment: s, .. }
            | B::TriangleInequality { segment: s, .. } => segment(s),
            _ => Location::default(),
        };
        Error::new(ErrorKind::Config, message).at(location)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_c3d_error_has_its_byte_offset_parameter_and_file() {
        let e = armdyn_c3d::Error::Parameter {
            offset: 1042,
            parameter: Some("POINT:LABELS".into()),
            message: "dimension past the block".into(),
        }
        .in_file("trial.c3d");
        let text = e.to_string();
        let e = Error::from(e);
        assert_eq!((e.kind(), e.to_string()), (ErrorKind::C3d, text));
        let l = e.location();
        assert_eq!(l.byte_offset, Some(1042));
        assert_eq!(l.parameter.as_deref(), Some("POINT:LABELS"));
        assert_eq!(l.file.as_deref(), Some(Path::new("trial.c3d")));
        // Wrapped as marker data, the same location.
        let m = Error::from(MarkerError::C3d(
            armdyn_c3d::Error::Truncated {
                what: "the header".into(),
                offset: 0,
                needed: 512,
                len: 10,
            }
            .in_file("t.c3d"),
        ));
        assert_eq!(m.kind(), ErrorKind::C3d);
        assert_eq!(m.location().byte_offset, Some(0));
        assert!(m.to_string().starts_with("t.c3d: truncated file"), "{m}");
    }

    #[test]
    fn a_config_error_has_its_file_and_key_and_a_trc_error_its_line() {
        let e = Error::from(ConfigError::new(
            Path::new("s.toml"),
            "segments.r_hand.mass_kg",
            "-1 must be positive",
        ));
        assert_eq!(e.kind(), ErrorKind::Config);
        assert_eq!(
            e.to_string(),
            "s.toml: segments.r_hand.mass_kg: -1 must be positive"
        );
        assert_eq!(e.location().key.as_deref(), Some("segments.r_hand.mass_kg"));
        assert_eq!(e.location().file.as_deref(), Some(Path::new("s.toml")));
        let t = Error::from(AnalyzeError::Markers(MarkerError::Trc {
            file: "a.trc".into(),
            line: 7,
            message: "12 values, 3 markers need 14".into(),
        }));
        assert_eq!((t.kind(), t.location().line), (ErrorKind::Marker, Some(7)));
        assert_eq!(t.to_string(), "a.trc: line 7: 12 values, 3 markers need 14");
    }

    #[test]
    fn a_marker_error_names_the_marker_and_its_label_and_a_frame_error_its_segment() {
        let e = Error::from(AnalyzeError::Markers(MarkerError::AmbiguousLabel {
            file: "d.c3d".into(),
            name: "RUA1".into(),
            label: "RUA1".into(),
            indices: vec![3, 9],
        }));
        assert_eq!(e.kind(), ErrorKind::Marker);
        assert_eq!(e.location().marker.as_deref(), Some("RUA1"));
        assert_eq!(e.location().label.as_deref(), Some("RUA1"));
        assert!(e.to_string().contains("markers #4 and #10"), "{e}");
        let f = Error::from(KinematicsError::Frame {
            source: crate::kinematics::frames::FrameError {
                segment: "thorax",
                what: "Z axis",
            },
            file: "s.c3d".into(),
        });
        assert_eq!(f.kind(), ErrorKind::Kinematics);
        assert_eq!(f.location().segment.as_deref(), Some("thorax"));
        // The source is in the line once.
        assert_eq!(
            f.to_string(),
            "s.c3d: thorax frame: Z axis is degenerate (coincident or collinear landmarks)"
        );
    }

    #[test]
    fn a_wrapping_error_keeps_its_line_and_the_inner_location() {
        let io = std::io::Error::from_raw_os_error(2);
        let e = Error::from(AnalyzeError::Io {
            path: "out/x.csv".into(),
            source: io,
        });
        assert_eq!((e.kind(), e.os_error()), (ErrorKind::File, Some(2)));
        assert_eq!(e.location().file.as_deref(), Some(Path::new("out/x.csv")));
        let c = Error::from(AnalyzeError::Crop {
            file: "d.c3d".into(),
            message: "frames 500–600 reach outside the file's frames 1–400".into(),
        })
        .context("batch");
        assert_eq!(
            (c.kind(), c.location().key.as_deref()),
            (ErrorKind::Config, Some("crop"))
        );
        assert!(c.to_string().starts_with("batch: d.c3d: frames 500"), "{c}");
        let a = Error::argument("load_axes", "'x' is not distal");
        assert_eq!(a.to_string(), "load_axes: 'x' is not distal");
        assert_eq!(a.location().key.as_deref(), Some("load_axes"));
    }
}
