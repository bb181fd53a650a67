//! The shared vocabulary at the bottom of the crate: the words every layer uses (sides,
//! segment kinds, load axes) and the configuration error, with no dependency on any other
//! module of the crate.

use serde::{Deserialize, Serialize};
use std::fmt;
use std::path::{Path, PathBuf};

/// Body side. Left-side data are reflected into a right-equivalent arm (docs/conventions.md §2).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
pub enum Side {
    /// Right side, prefix `r`.
    #[serde(rename = "r")]
    Right,
    /// Left side, prefix `l`.
    #[serde(rename = "l")]
    Left,
}

impl Side {
    /// The column and segment-name prefix: `r` or `l`.
    pub fn prefix(self) -> &'static str {
        match self {
            Side::Right => "r",
            Side::Left => "l",
        }
    }
}

impl fmt::Display for Side {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.prefix())
    }
}

/// The segments of the kinematic model.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum SegmentKind {
    /// Thorax (one for both arms).
    Thorax,
    /// Clavicle.
    Clavicle,
    /// Upper arm (humerus).
    UpperArm,
    /// Forearm.
    Forearm,
    /// Hand.
    Hand,
}

impl SegmentKind {
    /// Name for messages.
    pub fn name(self) -> &'static str {
        match self {
            SegmentKind::Thorax => "thorax",
            SegmentKind::Clavicle => "clavicle",
            SegmentKind::UpperArm => "upper arm",
            SegmentKind::Forearm => "forearm",
            SegmentKind::Hand => "hand",
        }
    }

    /// The cluster marker prefix (docs/conventions.md §3): `TH`, `CL`, `UA`, `FA`, `HA`.
    pub fn cluster_prefix(self) -> &'static str {
        match self {
            SegmentKind::Thorax => "TH",
            SegmentKind::Clavicle => "CL",
            SegmentKind::UpperArm => "UA",
            SegmentKind::Forearm => "FA",
            SegmentKind::Hand => "HA",
        }
    }

    /// Whether `name` (canonical, e.g. `RUA2` or `TH1`) is one of this segment's cluster
    /// markers rather than a landmark.
    pub fn is_cluster_marker(self, name: &str) -> bool {
        let p = self.cluster_prefix();
        name.starts_with(p) || name.trim_start_matches(['R', 'L']).starts_with(p)
    }

    /// The landmarks on the segment's surface, which track it when present.
    pub fn landmarks(self) -> &'static [&'static str] {
        match self {
            SegmentKind::Thorax => &["IJ", "PX", "C7", "T8"],
            SegmentKind::Clavicle => &["SC", "AC"],
            SegmentKind::UpperArm => &["EL", "EM"],
            SegmentKind::Forearm => &["RS", "US"],
            SegmentKind::Hand => &["MH2", "MH5"],
        }
    }
}

/// The axes in which the `fe aa rot` components of the joint loads are reported.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum LoadAxes {
    /// The distal segment's anatomical axes (docs/conventions.md §5 default: the original study's `R_Wᵀ·F`).
    #[default]
    Distal,
    /// The proximal segment's anatomical axes (thorax for the shoulder).
    Proximal,
    /// The joint coordinate system (Grood & Suntay 1983): proximal Z, floating axis, distal Y,
    /// as the non-orthogonal decomposition (`G⁻¹·v`; components sum to the vector).
    Jcs,
    /// The projections on the rotation axes of each joint's angle sequence (`Gᵀ·v`): for the
    /// moment, the generalized forces of a joint with these axes (OpenSim's inverse dynamics
    /// of a CustomJoint with the same axes, which reports the load on the child, is their
    /// negative).
    JcsProjection,
}

impl std::str::FromStr for LoadAxes {
    type Err = String;
    /// `distal`, `proximal`, `jcs` or `jcs-projection` (the subject file's spelling).
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "distal" => Ok(LoadAxes::Distal),
            "proximal" => Ok(LoadAxes::Proximal),
            "jcs" => Ok(LoadAxes::Jcs),
            "jcs-projection" => Ok(LoadAxes::JcsProjection),
            other => Err(format!(
                "'{other}' is not distal, proximal, jcs or jcs-projection"
            )),
        }
    }
}

/// An error in a configuration or subject file, naming the file and the key.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{}: {key}: {message}", file.display())]
pub struct ConfigError {
    /// The file (or `<built-in>` for defaults).
    pub file: PathBuf,
    /// The key, dotted (`segments.r_hand.mass_kg`), or the TOML location.
    pub key: String,
    /// What is wrong.
    pub message: String,
}

impl ConfigError {
    /// A configuration file that could not be read, on the key `(file)`.
    pub fn from_input(e: crate::input::InputError) -> Self {
        ConfigError::new(e.path(), "(file)", e.reason())
    }

    /// A new error.
    pub fn new(file: &Path, key: impl Into<String>, message: impl Into<String>) -> Self {
        ConfigError {
            file: file.to_path_buf(),
            key: key.into(),
            message: message.into(),
        }
    }

    /// From a TOML parse error: its message names the key and line.
    pub fn from_toml(file: &Path, e: &toml::de::Error) -> Self {
        let message = e.message().to_string();
        let key = match e.span() {
            Some(_) => {
                // The toml crate's Display has the line/column and a caret; keep it compact.
                let text = e.to_string();
                text.lines().next().unwrap_or("").trim().to_string()
            }
            None => "(file)".to_string(),
        };
        ConfigError::new(file, key, message)
    }
}
