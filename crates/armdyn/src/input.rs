//! Reading text inputs within a size limit, and the memory a configuration implies.
//!
//! Every text input is read through a size limit: the subject, study, synth and simulate
//! files whole through [`read_text`]; TRC trials line by line ([`open_trc`], a
//! [`BoundedLines`]) and sensor CSVs as a byte stream for the `csv` crate
//! ([`open_sensor_csv`], a [`BoundedReader`]), so that their text is never held next to the
//! decoded data. Special files (FIFOs, devices, sockets, folders) are refused by type before
//! anything is read, so `/dev/zero`, a FIFO or a runaway file never fills the memory or hangs
//! a run. Errors name the file, the limit and what to do, and never quote the file's content.
//! What the limits are and why is written for users in `docs/files.md`.

use std::path::{Path, PathBuf};

/// The size limit of a configuration file (subject, study, synth, simulate): 4 MiB. The
/// largest real one is a few kB; a 6×6 calibration matrix and hundreds of label entries stay
/// far below.
pub const CONFIG_LIMIT: u64 = 4 << 20;

/// The size limit of a TRC trial: 1 GiB, about 5× a 100 000-frame, 60-marker trial written
/// with 12 characters per coordinate.
pub const TRC_LIMIT: u64 = 1 << 30;

/// The smallest limit of a sensor CSV: 16 MiB (any short recording fits).
pub const CSV_MIN_LIMIT: u64 = 16 << 20;

/// The largest limit of a sensor CSV: 1 GiB.
pub const CSV_MAX_LIMIT: u64 = 1 << 30;

/// Bytes allowed per row of a sensor CSV in [`sensor_csv_limit`] (a time and 6 channels at
/// full `f64` precision take about 170).
pub const CSV_BYTES_PER_ROW: u64 = 512;

/// The memory a single configuration may make armdyn allocate: 4 GiB (the build machines have
/// 24 GiB shared by several users). See [`check_memory`].
pub const MEMORY_BUDGET: u64 = 4 << 30;

pub use armdyn_files::read::{
    BoundedLines, BoundedReader, InputError, check_regular_file, escape_control, human_bytes,
    read_text, read_text_hint, refuse_special_files,
};

/// Reads a configuration file (subject, study, synth, simulate) within [`CONFIG_LIMIT`].
pub fn read_config(path: &Path, what: &str) -> Result<String, InputError> {
    read_text(path, CONFIG_LIMIT, what)
}

/// The size limit of a sensor CSV for a trial of `frames` frames at `frame_rate_hz`, sampled
/// at `csv_rate_hz`: [`CSV_BYTES_PER_ROW`] per row for four times the trial's duration (the
/// recording may start earlier or end later), at least [`CSV_MIN_LIMIT`] and at most
/// [`CSV_MAX_LIMIT`].
pub fn sensor_csv_limit(frames: usize, frame_rate_hz: f64, csv_rate_hz: f64) -> u64 {
    let rows = frames as f64 / frame_rate_hz * csv_rate_hz * 4.0 + 1000.0;
    let bytes = rows * CSV_BYTES_PER_ROW as f64;
    if !bytes.is_finite() || bytes >= CSV_MAX_LIMIT as f64 {
        return CSV_MAX_LIMIT;
    }
    (bytes as u64).clamp(CSV_MIN_LIMIT, CSV_MAX_LIMIT)
}

/// Opens a TRC trial for reading line by line within [`TRC_LIMIT`] (see [`BoundedLines`]).
pub fn open_trc(path: &Path) -> Result<BoundedLines, InputError> {
    BoundedLines::open(path, TRC_LIMIT, "TRC trial", "")
}

/// Opens a sensor CSV for a streaming parser (the `csv` crate) within [`sensor_csv_limit`]
/// for its trial (see [`BoundedReader`]).
pub fn open_sensor_csv(
    path: &Path,
    frames: usize,
    frame_rate_hz: f64,
    csv_rate_hz: f64,
) -> Result<BoundedReader, InputError> {
    BoundedReader::open(
        path,
        sensor_csv_limit(frames, frame_rate_hz, csv_rate_hz),
        "sensor CSV",
        &csv_hint(frames, frame_rate_hz, csv_rate_hz),
    )
}

fn csv_hint(frames: usize, frame_rate_hz: f64, csv_rate_hz: f64) -> String {
    format!(
        " (at most {CSV_BYTES_PER_ROW} bytes per row for 4× the trial's {frames} frames at {frame_rate_hz} Hz, sampled at [sensor.csv] rate_hz = {csv_rate_hz})"
    )
}

/// The sensor CSV of a trial: `[sensor.csv] file` with `{trial}` replaced by the trial's file
/// stem, relative to the trial's folder.
pub fn sensor_csv_path(csv: &crate::config::ForceCsv, trial: &Path) -> PathBuf {
    let stem = trial
        .file_stem()
        .map_or(String::new(), |s| s.to_string_lossy().into_owned());
    trial
        .parent()
        .unwrap_or(Path::new("."))
        .join(csv.file.replace("{trial}", &stem))
}

/// Why a configuration was refused before anything was allocated.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error(
    "{key}: {detail} would need about {} of memory, more than the {} armdyn allows one run; {advice}",
    human_bytes(*bytes),
    human_bytes(*budget)
)]
pub struct MemoryError {
    /// The key (or keys) whose values drive the allocation.
    pub key: String,
    /// How the size comes about (`3 runs × 10 000 001 samples`).
    pub detail: String,
    /// The memory implied, bytes.
    pub bytes: u64,
    /// The limit, bytes.
    pub budget: u64,
    /// What to change.
    pub advice: String,
}

impl MemoryError {
    /// The message without the leading key.
    pub fn reason(&self) -> String {
        let text = self.to_string();
        let prefix = format!("{}: ", self.key);
        text.strip_prefix(&prefix)
            .map_or(text.clone(), str::to_string)
    }

    /// As a [`crate::vocabulary::ConfigError`] of `file`, on the error's key.
    pub fn in_file(&self, file: &Path) -> crate::vocabulary::ConfigError {
        crate::vocabulary::ConfigError::new(file, self.key.clone(), self.reason())
    }
}

/// Checks `items × bytes_per_item` against [`MEMORY_BUDGET`] (in floating point, so that no
/// product overflows).
pub fn check_memory(
    key: &str,
    detail: impl FnOnce() -> String,
    items: f64,
    bytes_per_item: f64,
    advice: &str,
) -> Result<(), MemoryError> {
    let bytes = items * bytes_per_item;
    if bytes.is_finite() && bytes <= MEMORY_BUDGET as f64 {
        return Ok(());
    }
    Err(MemoryError {
        key: key.to_string(),
        detail: detail(),
        bytes: if bytes.is_finite() && bytes < u64::MAX as f64 {
            bytes as u64
        } else {
            u64::MAX
        },
        budget: MEMORY_BUDGET,
        advice: advice.to_string(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn csv_limits_follow_the_trial() {
        assert_eq!(sensor_csv_limit(100, 100.0, 100.0), CSV_MIN_LIMIT);
        // 100 000 frames at 100 Hz, 1000 Hz sensor: 4 × 10^6 rows × 512 bytes, capped.
        assert_eq!(sensor_csv_limit(100_000, 100.0, 1000.0), CSV_MAX_LIMIT);
        let mid = sensor_csv_limit(60_000, 100.0, 240.0);
        assert_eq!(
            mid,
            ((60_000.0 / 100.0 * 240.0 * 4.0 + 1000.0) * 512.0) as u64
        );
        assert_eq!(sensor_csv_limit(10, 0.0, 100.0), CSV_MAX_LIMIT);
    }

    #[test]
    fn memory_checks_name_the_key_and_the_memory() {
        check_memory("k", String::new, 1e6, 8.0, "").unwrap();
        let e = check_memory(
            "sensor.analog_rate_hz",
            || "6 channels × 10^10 samples".into(),
            6e10,
            8.0,
            "lower it",
        )
        .unwrap_err();
        let t = e.to_string();
        assert!(t.starts_with("sensor.analog_rate_hz: 6 channels"), "{t}");
        assert!(t.contains("447 GiB") && t.contains("4 GiB"), "{t}");
        assert!(check_memory("k", String::new, f64::INFINITY, 8.0, "").is_err());
    }
}
