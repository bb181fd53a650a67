//! The configuration layer: the tables of the subject file that algorithm modules read
//! (tracking options, the shoulder-centre method, `[uncertainty]`, `[probing]`,
//! `[plug_in_gait]`, a sensor's CSV), defined here beside the subject schema
//! ([`crate::subject`]) so that the schema does not import the algorithms. Their behaviour
//! (checks, derived values) stays with the algorithm that uses them, in `impl` blocks there;
//! the old paths re-export them.

use serde::{Deserialize, Serialize};

/// Force data from a separate CSV file (e.g. an instrumented wheelchair wheel).
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct ForceCsv {
    /// The file, relative to the trial's folder; `{trial}` stands for the trial's file stem.
    pub file: String,
    /// Sample rate, Hz.
    pub rate_hz: f64,
    /// 0-based columns of Fx, Fy, Fz.
    pub force_columns: [usize; 3],
    /// 0-based columns of Mx, My, Mz about the sensor origin; absent: a pure force there.
    #[serde(default)]
    pub moment_columns: Option<[usize; 3]>,
    /// The sensor's clock at the trial's first frame is `−time_offset_s`: sample time
    /// `t_sensor = t_trial − time_offset_s` (synchronisation).
    #[serde(default)]
    pub time_offset_s: f64,
    /// Lines to skip before the numbers.
    #[serde(default)]
    pub header_rows: usize,
    /// 0-based column of the sample times, s (absent: sample `i` is at `i / rate_hz`). Times
    /// must strictly increase at `rate_hz`; they are then the sensor's clock.
    #[serde(default)]
    pub time_column: Option<usize>,
}
