//! Writing results: atomic files and the column names of SPEC §9.

use crate::model::{ArmLoads, Joint, Side};
use std::fs::File;
use std::io::{self, BufWriter, Write};
use std::path::Path;

/// A file written atomically: the content goes to a temporary file in the same directory,
/// which [`AtomicFile::commit`] flushes, closes and renames over the target. Dropped without
/// a successful commit (an error on the way, or in the commit itself), the temporary file is
/// removed: a failed run leaves any previous file untouched and no partial file behind. (No
/// fsync: results can be recomputed, and forcing tens of MB to disk per trial would dominate
/// the run; ext4 flushes a file renamed over another anyway.)
pub struct AtomicFile {
    target: std::path::PathBuf,
    tmp: std::path::PathBuf,
    writer: Option<BufWriter<File>>,
    committed: bool,
}

impl AtomicFile {
    /// Starts writing `path`.
    pub fn create(path: &Path) -> io::Result<Self> {
        let dir = path
            .parent()
            .filter(|p| !p.as_os_str().is_empty())
            .unwrap_or(Path::new("."));
        let name = path
            .file_name()
            .ok_or_else(|| io::Error::new(io::ErrorKind::InvalidInput, "no file name"))?;
        // Unique per process and per file being written, so that two writers of one name
        // never share a temporary file.
        static NEXT: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
        let tmp = dir.join(format!(
            ".{}.{}-{}.tmp",
            name.to_string_lossy(),
            std::process::id(),
            NEXT.fetch_add(1, std::sync::atomic::Ordering::Relaxed)
        ));
        let writer = BufWriter::with_capacity(1 << 20, File::create(&tmp)?);
        Ok(AtomicFile {
            target: path.to_path_buf(),
            tmp,
            writer: Some(writer),
            committed: false,
        })
    }

    /// The file this will become.
    pub fn target(&self) -> &Path {
        &self.target
    }

    /// The writer.
    pub fn writer(&mut self) -> &mut BufWriter<File> {
        self.writer.as_mut().expect("open until committed")
    }

    /// Writes a block of bytes: a large block goes straight to the file (after what is
    /// buffered) instead of being copied through the buffer.
    pub fn write_block(&mut self, data: &[u8]) -> io::Result<()> {
        let w = self.writer();
        if data.len() >= w.capacity() / 4 {
            w.flush()?;
            w.get_mut().write_all(data)
        } else {
            w.write_all(data)
        }
    }

    /// Flushes and closes the temporary file.
    fn finish(&mut self) -> io::Result<()> {
        match self.writer.take() {
            Some(w) => w.into_inner().map(drop).map_err(|e| e.into_error()),
            None => Ok(()),
        }
    }

    /// Flushes, closes and renames the file over its target.
    pub fn commit(mut self) -> io::Result<()> {
        self.finish()?;
        std::fs::rename(&self.tmp, &self.target)?;
        self.committed = true;
        Ok(())
    }

    /// Commits several files together: all are flushed and closed first, and only then
    /// renamed, so that a failure leaves none of them half-written and (but for a failing
    /// rename, which is rare) none of them replaced. The error names the file concerned.
    pub fn commit_all(mut files: Vec<AtomicFile>) -> Result<(), (std::path::PathBuf, io::Error)> {
        for f in files.iter_mut() {
            f.finish().map_err(|e| (f.target.clone(), e))?;
        }
        for f in files {
            let target = f.target.clone();
            f.commit().map_err(|e| (target, e))?;
        }
        Ok(())
    }
}

impl Drop for AtomicFile {
    fn drop(&mut self) {
        if !self.committed {
            drop(self.writer.take());
            let _ = std::fs::remove_file(&self.tmp);
        }
    }
}

/// Writes a file atomically with [`AtomicFile`].
pub fn atomic_write(
    path: &Path,
    write: impl FnOnce(&mut BufWriter<File>) -> io::Result<()>,
) -> io::Result<()> {
    let mut f = AtomicFile::create(path)?;
    write(f.writer())?;
    f.commit()
}

/// A column name `{side}_{joint}_{quantity}_{component}_{unit}` (SPEC §9).
pub fn column_name(
    side: Side,
    joint: Joint,
    quantity: &str,
    component: &str,
    unit: &str,
) -> String {
    format!(
        "{}_{}_{quantity}_{component}_{unit}",
        side.prefix(),
        joint.name()
    )
}

/// The lab then anatomical components, in column order.
pub const LOAD_COMPONENTS: [&str; 6] = ["x", "y", "z", "fe", "aa", "rot"];
/// Anatomical angle components, in column order.
pub const ANGLE_COMPONENTS: [&str; 3] = ["fe", "aa", "rot"];

/// The load columns of one arm: per joint (shoulder, elbow, wrist) force then moment, each
/// `x y z fe aa rot`.
pub fn load_columns(side: Side) -> Vec<String> {
    let mut cols = Vec::with_capacity(36);
    for joint in [Joint::Shoulder, Joint::Elbow, Joint::Wrist] {
        for (q, unit) in [("force", "N"), ("moment", "Nm")] {
            for c in LOAD_COMPONENTS {
                cols.push(column_name(side, joint, q, c, unit));
            }
        }
    }
    cols
}

/// Appends frame `k`'s 36 load values in [`load_columns`] order.
pub fn push_load_values(loads: &ArmLoads, k: usize, out: &mut Vec<f64>) {
    for j in [&loads.shoulder, &loads.elbow, &loads.wrist] {
        for (lab, anat) in [
            (&j.force, &j.force_anatomical),
            (&j.moment, &j.moment_anatomical),
        ] {
            out.extend_from_slice(lab[k].as_slice());
            out.extend_from_slice(&anat[k].to_array());
        }
    }
}

/// The columns of a prescribed-motion table (simulation, virtual-lab truth): `time_s`, the
/// Z-X-Y angles of shoulder, elbow and wrist, then [`load_columns`].
pub fn chain_columns(side: Side) -> Vec<String> {
    let mut cols = vec!["time_s".to_string()];
    for joint in [Joint::Shoulder, Joint::Elbow, Joint::Wrist] {
        for c in ANGLE_COMPONENTS {
            cols.push(column_name(side, joint, "angle", c, "deg"));
        }
    }
    cols.extend(load_columns(side));
    cols
}

/// Appends frame `k` of a prescribed motion in [`chain_columns`] order.
pub fn push_chain_row(
    trajectory: &crate::forward::ChainTrajectory,
    loads: &ArmLoads,
    k: usize,
    row: &mut Vec<f64>,
) {
    row.push(trajectory.time_s[k]);
    let a = &trajectory.angles[k];
    for joint in [&a.shoulder, &a.elbow, &a.wrist] {
        row.extend(joint.iter().map(|q| q.angle.to_degrees()));
    }
    push_load_values(loads, k, row);
}

/// Writes one CSV row; NaN values become empty cells (SPEC §9: missing is empty, never 0).
pub fn write_csv_row(w: &mut impl Write, values: &[f64]) -> io::Result<()> {
    let mut buf = zmij::Buffer::new();
    for (i, v) in values.iter().enumerate() {
        if i > 0 {
            w.write_all(b",")?;
        }
        if v.is_finite() {
            let s = buf.format_finite(if *v == 0.0 { 0.0 } else { *v });
            w.write_all(s.strip_suffix(".0").unwrap_or(s).as_bytes())?;
        }
    }
    w.write_all(b"\n")
}

/// Appends one row of a trial table to its CSV and STO bodies at once, each value formatted
/// once: `time_s` (the first value) as the shortest text that reads back to the same f64, the
/// measured quantities as the shortest text that reads back to the same f32 — 7 significant
/// digits, a relative 6e-8, far below any marker or sensor resolution, and half the bytes (the
/// files are tens of MB per trial, so their size is most of a run's time). Missing values are
/// an empty CSV cell and `NaN` in the STO (which OpenSim reads as missing).
pub fn push_table_row(csv: &mut Vec<u8>, sto: &mut Vec<u8>, values: &[f64]) {
    let mut b64 = zmij::Buffer::new();
    let mut b32 = zmij::Buffer::new();
    for (i, &v) in values.iter().enumerate() {
        if i > 0 {
            csv.push(b',');
            sto.push(b'\t');
        }
        if !v.is_finite() {
            sto.extend_from_slice(b"NaN");
            continue;
        }
        let v32 = v as f32;
        // Beyond float32's range (never a physical load) the value is kept whole.
        let text = if i == 0 || !v32.is_finite() {
            b64.format_finite(if v == 0.0 { 0.0 } else { v })
        } else {
            b32.format_finite(if v32 == 0.0 { 0.0 } else { v32 })
        };
        let text = text.strip_suffix(".0").unwrap_or(text).as_bytes();
        csv.extend_from_slice(text);
        sto.extend_from_slice(text);
    }
    csv.push(b'\n');
    sto.push(b'\n');
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn table_rows_keep_time_exact_and_values_to_float32() {
        let (mut csv, mut sto) = (Vec::new(), Vec::new());
        let t = 12345.0 / 150.0;
        push_table_row(
            &mut csv,
            &mut sto,
            &[t, 1.0, f64::NAN, -0.0, 2.5e-7, 0.1 + 0.2, 1e300],
        );
        let csv = String::from_utf8(csv).unwrap();
        let sto = String::from_utf8(sto).unwrap();
        assert_eq!(csv, format!("{t},1,,0,2.5e-7,0.3,1e+300\n"));
        assert_eq!(sto, format!("{t}\t1\tNaN\t0\t2.5e-7\t0.3\t1e+300\n"));
        let back: f64 = csv.split(',').next().unwrap().parse().unwrap();
        assert_eq!(back, t, "time reads back exactly");
        // Any value reads back within float32 rounding.
        for v in [123.456789012, -0.000123456789, 98765.4321] {
            let (mut c, mut s) = (Vec::new(), Vec::new());
            push_table_row(&mut c, &mut s, &[0.0, v]);
            let text = String::from_utf8(c).unwrap();
            let got: f64 = text.trim().split(',').nth(1).unwrap().parse().unwrap();
            assert!(((got - v) / v).abs() < 6e-8, "{v} → {got}");
        }
    }

    #[test]
    fn rows_have_empty_cells_for_missing_values() {
        let mut v = Vec::new();
        write_csv_row(&mut v, &[1.0, f64::NAN, -0.0, 2.5e-7]).unwrap();
        assert_eq!(String::from_utf8(v).unwrap(), "1,,0,2.5e-7\n");
    }

    #[test]
    fn atomic_write_leaves_nothing_on_failure() {
        let dir = std::env::temp_dir().join(format!("armdyn-atomic-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join("out.csv");
        atomic_write(&p, |w| w.write_all(b"old\n")).unwrap();
        let e = atomic_write(&p, |w| {
            w.write_all(b"partial")?;
            Err(io::Error::other("boom"))
        });
        assert!(e.is_err());
        assert_eq!(std::fs::read_to_string(&p).unwrap(), "old\n");
        assert_eq!(
            std::fs::read_dir(&dir).unwrap().count(),
            1,
            "temporary file left behind"
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn a_failed_commit_leaves_no_temporary_file() {
        let dir = std::env::temp_dir().join(format!("armdyn-commit-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        // The target is a directory: the rename fails.
        std::fs::create_dir_all(dir.join("out.csv")).unwrap();
        let mut f = AtomicFile::create(&dir.join("out.csv")).unwrap();
        f.writer().write_all(b"data").unwrap();
        assert!(f.commit().is_err());
        let mut g = AtomicFile::create(&dir.join("fine.csv")).unwrap();
        g.writer().write_all(b"x").unwrap();
        let h = AtomicFile::create(&dir.join("out.csv")).unwrap();
        let (path, _) = AtomicFile::commit_all(vec![g, h]).unwrap_err();
        assert!(path.ends_with("out.csv"), "{}", path.display());
        let names: Vec<String> = std::fs::read_dir(&dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        assert!(
            names.iter().all(|n| !n.ends_with(".tmp")),
            "temporary files left: {names:?}"
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn column_names_follow_the_spec() {
        let cols = load_columns(Side::Right);
        assert_eq!(cols.len(), 36);
        assert_eq!(cols[3], "r_shoulder_force_fe_N");
        assert_eq!(cols[6], "r_shoulder_moment_x_Nm");
        assert_eq!(cols[35], "r_wrist_moment_rot_Nm");
    }
}
