//! Errors (unrecoverable) and warnings (recoverable oddities).

use std::fmt;
use std::path::PathBuf;

/// An unrecoverable problem while reading or writing a C3D file.
///
/// Every variant that concerns the file's content names the byte offset and, where there is
/// one, the parameter involved.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// The file is shorter than the structure that must be read.
    #[error(
        "truncated file: {what} needs {needed} bytes at byte offset {offset}, but the file has {len} bytes"
    )]
    Truncated {
        /// What was being read.
        what: String,
        /// Byte offset where it starts.
        offset: usize,
        /// Number of bytes needed.
        needed: usize,
        /// Length of the file.
        len: usize,
    },
    /// The file is not a C3D file: its header cannot be a C3D header and its second byte is
    /// not the C3D key 0x50. No more of its content is shown.
    #[error(
        "not a C3D file (first byte {first:#04x}, second byte {second:#04x}: a C3D file's second byte is 0x50){}",
        if *.text { "; it starts like a text file (a TRC or CSV file?)" } else { "" }
    )]
    NotC3d {
        /// The file's first byte.
        first: u8,
        /// Its second byte.
        second: u8,
        /// Whether its first bytes are printable text.
        text: bool,
    },
    /// The header (first 512 bytes) cannot be used.
    #[error("bad header at byte offset {offset}: {message}")]
    Header {
        /// Byte offset of the offending field.
        offset: usize,
        /// What is wrong.
        message: String,
    },
    /// The parameter section cannot be walked consistently.
    #[error("bad parameter section at byte offset {offset}{}: {message}", param_suffix(.parameter))]
    Parameter {
        /// Byte offset of the offending record.
        offset: usize,
        /// `GROUP:NAME` of the offending parameter, when known.
        parameter: Option<String>,
        /// What is wrong.
        message: String,
    },
    /// The data section is inconsistent with the parameters.
    #[error("bad data section at byte offset {offset}: {message}")]
    Data {
        /// Byte offset of the data section or the offending frame.
        offset: usize,
        /// What is wrong.
        message: String,
    },
    /// A recoverable oddity, refused because strict mode was requested.
    #[error("strict mode: {0}")]
    Strict(Warning),
    /// `POINT:UNITS` is not a known length unit and the caller did not override it.
    #[error("unknown POINT:UNITS {0:?}: state the unit explicitly (ReadOptions::point_units)")]
    UnknownUnits(String),
    /// The unit given to override `POINT:UNITS` ([`crate::ReadOptions::point_units`]) is not a
    /// length unit.
    #[error("unknown point unit {0:?} given for POINT:UNITS (mm, cm or m)")]
    UnknownUnitOverride(String),
    /// The writer was given inconsistent input.
    #[error("cannot write C3D: {0}")]
    Write(String),
    /// An I/O error, with the file it concerns.
    #[error("{}: {source}", .path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The underlying error.
        #[source]
        source: std::io::Error,
    },
    /// The path is not a regular file (a FIFO, a device, a socket, a folder): refused by its
    /// type before it is opened, so that a FIFO never blocks the reader.
    #[error(
        "{}: the C3D file is {kind}, not a regular file: give the path of the file itself",
        .path.display()
    )]
    NotAFile {
        /// The path.
        path: PathBuf,
        /// What it is (`a FIFO (named pipe)`, `a directory`, `a character device`).
        kind: &'static str,
    },
    /// An error in a named file.
    #[error("{}: {source}", .path.display())]
    InFile {
        /// The file.
        path: PathBuf,
        /// The underlying error.
        #[source]
        source: Box<Error>,
    },
}

fn param_suffix(p: &Option<String>) -> String {
    match p {
        Some(p) => format!(" (parameter {p})"),
        None => String::new(),
    }
}

impl Error {
    /// Wrap this error with the path of the file it concerns.
    pub fn in_file(self, path: impl Into<PathBuf>) -> Error {
        match self {
            e @ (Error::Io { .. } | Error::NotAFile { .. } | Error::InFile { .. }) => e,
            e => Error::InFile {
                path: path.into(),
                source: Box::new(e),
            },
        }
    }
}

/// The kind of a recoverable oddity.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum WarningKind {
    /// The header and a parameter disagree.
    HeaderParameterMismatch,
    /// A parameter is missing and a default or the header value was used.
    MissingParameter,
    /// A parameter has an unexpected type or shape and was converted.
    ParameterType,
    /// The parameter section's structure is odd (block count, offsets) but was walked.
    ParameterSection,
    /// The data section holds fewer (or more) frames than declared.
    Truncated,
    /// Point units are missing or unknown.
    Units,
    /// Something about force platforms could not be used.
    ForcePlatform,
    /// Something about events could not be used.
    Event,
    /// Two or more points (or channels) share a label: which one the label means is
    /// ambiguous.
    Labels,
    /// Anything else.
    Other,
}

/// A recoverable oddity found while reading; the file was read anyway.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Warning {
    /// What kind of oddity.
    pub kind: WarningKind,
    /// Byte offset concerned, when there is one.
    pub offset: Option<usize>,
    /// Human-readable description.
    pub message: String,
}

impl Warning {
    pub(crate) fn new(
        kind: WarningKind,
        offset: Option<usize>,
        message: impl Into<String>,
    ) -> Self {
        Warning {
            kind,
            offset,
            message: message.into(),
        }
    }
}

impl fmt::Display for Warning {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.offset {
            Some(o) => write!(f, "{} (byte offset {o})", self.message),
            None => write!(f, "{}", self.message),
        }
    }
}
