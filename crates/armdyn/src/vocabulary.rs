//! The shared vocabulary at the bottom of the crate: the words every layer uses (sides,
//! segment kinds, load axes) and the configuration error, with no dependency on any other
//! module of the crate.

use std::fmt;

/// Body side. Left-side data are reflected into a right-equivalent arm (SPEC §2).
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
