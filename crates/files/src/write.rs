//! Writing: atomic files and file sets, staged result trees, stale temporaries, and the guard
//! that keeps outputs off the inputs (see the crate docs for the guarantees).

use std::collections::HashSet;
use std::fs::File;
use std::io::{self, BufWriter, Write};
use std::path::{Component, Path, PathBuf};
use std::sync::{Mutex, OnceLock};
use std::time::SystemTime;

/// The start of every temporary file or folder armdyn creates beside its outputs
/// (`.armdyn-tmp.` + 12 random characters + `.` + the target's name).
pub const TEMP_PREFIX: &str = ".armdyn-tmp.";

/// Why outputs could not be written where asked.
#[derive(Debug, thiserror::Error)]
pub enum OutputError {
    /// An output would replace one of the run's inputs.
    #[error(
        "{}: this output would replace the input {}: choose another output folder or rename the input",
        output.display(),
        input.display()
    )]
    ReplacesInput {
        /// The planned output.
        output: PathBuf,
        /// The input it is (same file, same inode, or same name in the same folder).
        input: PathBuf,
    },
    /// A file with an output's name exists and is not part of a previous output set.
    #[error(
        "{}: exists and is not an armdyn output (no {} beside it): move it away or choose another output folder",
        path.display(),
        marker.display()
    )]
    ForeignFile {
        /// The existing file.
        path: PathBuf,
        /// The set's file whose absence shows it is not an armdyn output.
        marker: PathBuf,
    },
    /// A folder on the way to an output is a symbolic link or not a folder.
    #[error(
        "{}: is a symbolic link or not a folder; armdyn writes only into real folders",
        path.display()
    )]
    NotAFolder {
        /// The path.
        path: PathBuf,
    },
    /// The output exists, and this output never replaces a file (`init --out`).
    #[error(
        "{}: already exists: armdyn init never replaces a file (remove it, or choose another --out)",
        path.display()
    )]
    Exists {
        /// The existing file.
        path: PathBuf,
    },
    /// A file system error.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file or folder.
        path: PathBuf,
        /// The error.
        source: io::Error,
    },
}

impl OutputError {
    /// The path concerned (the planned output, the existing file, the folder).
    pub fn path(&self) -> &Path {
        match self {
            OutputError::ReplacesInput { output, .. } => output,
            OutputError::ForeignFile { path, .. }
            | OutputError::NotAFolder { path }
            | OutputError::Exists { path }
            | OutputError::Io { path, .. } => path,
        }
    }

    /// The path and the error as an I/O error whose message does not repeat the path (for
    /// error types that carry a path and an `io::Error`).
    pub fn into_io(self) -> (PathBuf, io::Error) {
        let path = self.path().to_path_buf();
        match self {
            OutputError::Io { path, source } => (path, source),
            e => {
                let text = e.to_string();
                let prefix = format!("{}: ", path.display());
                let reason = text
                    .strip_prefix(&prefix)
                    .map_or(text.clone(), str::to_string);
                (path, io::Error::other(reason))
            }
        }
    }
}

fn io_err(path: &Path) -> impl FnOnce(io::Error) -> OutputError + '_ {
    move |source| OutputError::Io {
        path: path.to_path_buf(),
        source,
    }
}

/// When this process first wrote (or cleaned) anything: temporary files older than this come
/// from an earlier run.
fn run_start() -> SystemTime {
    static START: OnceLock<SystemTime> = OnceLock::new();
    *START.get_or_init(SystemTime::now)
}

/// The folder of a path (`.` for a bare name).
pub fn parent_dir(path: &Path) -> &Path {
    path.parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."))
}

/// A temporary name's suffix: the target's name, shortened so that the whole name stays
/// within the usual 255-byte limit.
fn temp_suffix(name: &std::ffi::OsStr) -> String {
    let name = name.to_string_lossy();
    let mut end = name.len().min(200);
    while !name.is_char_boundary(end) {
        end -= 1;
    }
    format!(".{}", &name[..end])
}

/// A builder of temporary names; `mode` is that of `File::create` (0o666) or `create_dir`
/// (0o777), the process umask then applies.
fn temp_builder(
    suffix: &str,
    #[cfg_attr(not(unix), allow(unused))] mode: u32,
) -> tempfile::Builder<'_, '_> {
    let mut b = tempfile::Builder::new();
    b.prefix(TEMP_PREFIX).suffix(suffix).rand_bytes(12);
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        b.permissions(std::fs::Permissions::from_mode(mode));
    }
    b
}

/// Removes, once per folder and process, what killed runs left in `dir` (see
/// [`clean_stale_temporaries`]).
fn clean_once(dir: &Path) {
    static DONE: OnceLock<Mutex<HashSet<PathBuf>>> = OnceLock::new();
    let key = std::fs::canonicalize(dir).unwrap_or_else(|_| dir.to_path_buf());
    let first = DONE
        .get_or_init(|| Mutex::new(HashSet::new()))
        .lock()
        .map(|mut s| s.insert(key))
        .unwrap_or(false);
    if first {
        let _ = clean_stale_temporaries(dir);
    }
}

/// Opens an existing entry without following a link and without blocking (a FIFO planted
/// under a temporary name is not waited on).
fn open_nofollow(path: &Path) -> io::Result<File> {
    let mut o = std::fs::OpenOptions::new();
    o.read(true);
    #[cfg(unix)]
    {
        use std::os::unix::fs::OpenOptionsExt;
        o.custom_flags(libc::O_NOFOLLOW | libc::O_NONBLOCK);
    }
    o.open(path)
}

/// Removes the temporary files and folders ([`TEMP_PREFIX`]) in `dir` that a killed run left
/// behind: those older than this run whose lock no live process holds (a running writer
/// holds an exclusive lock on its temporary file or folder until it is renamed or removed).
/// Symbolic links and special files are left alone. Returns how many were removed.
///
/// Called by [`AtomicFile::create`] and [`StagingDir::new`] once per folder and process.
pub fn clean_stale_temporaries(dir: &Path) -> io::Result<usize> {
    let start = run_start();
    // Exclusive: no other run is between creating a temporary file and locking it (they
    // create under a shared lock on the folder), so an unlocked one is truly abandoned.
    let _folder = FolderLock::exclusive(dir)?;
    let mut removed = 0;
    for entry in std::fs::read_dir(dir)? {
        let Ok(entry) = entry else { continue };
        let name = entry.file_name();
        if !name.to_string_lossy().starts_with(TEMP_PREFIX) {
            continue;
        }
        let path = entry.path();
        let Ok(meta) = std::fs::symlink_metadata(&path) else {
            continue;
        };
        let old = meta.modified().is_ok_and(|m| m < start);
        if !old || !(meta.is_file() || meta.is_dir()) {
            continue;
        }
        let Ok(f) = open_nofollow(&path) else {
            continue;
        };
        if f.try_lock().is_err() {
            continue; // a live run's
        }
        let ok = if meta.is_dir() {
            std::fs::remove_dir_all(&path)
        } else {
            std::fs::remove_file(&path)
        };
        if ok.is_ok() {
            removed += 1;
        }
    }
    Ok(removed)
}

/// An exclusive advisory lock on a folder, held until dropped: the lock that
/// [`AtomicFile::commit_all`] and [`StagingDir::commit`] hold while they rename. On Unix it
/// is a `flock` on the folder itself (no lock file to plant a link at).
pub struct FolderLock {
    _file: Option<File>,
}

/// Whether a folder is one of armdyn's temporary folders ([`TEMP_PREFIX`]).
fn is_temporary(dir: &Path) -> bool {
    dir.file_name()
        .is_some_and(|n| n.to_string_lossy().starts_with(TEMP_PREFIX))
}

impl FolderLock {
    /// Waits for and takes the exclusive lock on `dir`. A temporary folder of a
    /// [`StagingDir`] is private to its run and already locked by it (a second `flock` from
    /// the same process would wait on the first): it is not locked again.
    pub fn exclusive(dir: &Path) -> io::Result<Self> {
        if is_temporary(dir) {
            return Ok(FolderLock { _file: None });
        }
        let f = Self::open(dir)?;
        f.lock()?;
        Ok(FolderLock { _file: Some(f) })
    }

    /// Waits for and takes a shared lock on `dir`: while it is held no armdyn run replaces
    /// anything in it, so a reader sees complete sets.
    pub fn shared(dir: &Path) -> io::Result<Self> {
        if is_temporary(dir) {
            return Ok(FolderLock { _file: None });
        }
        let f = Self::open(dir)?;
        f.lock_shared()?;
        Ok(FolderLock { _file: Some(f) })
    }

    #[cfg(unix)]
    fn open(dir: &Path) -> io::Result<File> {
        let mut o = std::fs::OpenOptions::new();
        o.read(true);
        use std::os::unix::fs::OpenOptionsExt;
        o.custom_flags(libc::O_DIRECTORY);
        o.open(dir)
    }

    #[cfg(not(unix))]
    fn open(dir: &Path) -> io::Result<File> {
        std::fs::OpenOptions::new()
            .read(true)
            .write(true)
            .create(true)
            .truncate(false)
            .open(dir.join(".armdyn.lock"))
    }
}

/// A file written atomically: the content goes to a fresh temporary file in the same folder
/// (`O_EXCL`, unpredictable name: a planted link is never followed), which
/// [`AtomicFile::commit`] flushes and renames over the target. Dropped without a successful
/// commit (an error on the way, or in the commit itself), the temporary file is removed: a
/// failed run leaves any previous file untouched and no partial file behind. (No fsync:
/// results can be recomputed, and forcing tens of MB to disk per trial would dominate the
/// run; ext4 flushes a file renamed over another anyway.)
pub struct AtomicFile {
    target: PathBuf,
    tmp: Option<tempfile::TempPath>,
    writer: Option<BufWriter<File>>,
    /// After [`Self::finish`]: the file, kept open (and locked) until it is renamed.
    done: Option<File>,
}

impl AtomicFile {
    /// Starts writing `path`. The first file a process writes into a folder also removes what
    /// killed runs left there ([`clean_stale_temporaries`]).
    pub fn create(path: &Path) -> io::Result<Self> {
        let dir = parent_dir(path);
        let name = path
            .file_name()
            .ok_or_else(|| io::Error::new(io::ErrorKind::InvalidInput, "no file name"))?;
        run_start();
        clean_once(dir);
        // Created and locked under a shared lock on the folder, so that a cleanup (which
        // holds it exclusively) never sees the file before it is locked.
        let folder = FolderLock::shared(dir)?;
        let (file, tmp) = temp_builder(&temp_suffix(name), 0o666)
            .tempfile_in(dir)?
            .into_parts();
        // Held until the file is renamed or removed: a later run's cleanup leaves it alone
        // while this process lives.
        file.lock()?;
        drop(folder);
        Ok(AtomicFile {
            target: path.to_path_buf(),
            tmp: Some(tmp),
            writer: Some(BufWriter::with_capacity(1 << 20, file)),
            done: None,
        })
    }

    /// The file this will become.
    pub fn target(&self) -> &Path {
        &self.target
    }

    /// The temporary file being written.
    pub fn temporary_path(&self) -> Option<&Path> {
        self.tmp.as_deref()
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

    /// Flushes the temporary file (kept open until renamed).
    fn finish(&mut self) -> io::Result<()> {
        if let Some(w) = self.writer.take() {
            self.done = Some(w.into_inner().map_err(|e| e.into_error())?);
        }
        Ok(())
    }

    /// Renames the finished temporary file over the target (`noclobber`: only if no file is
    /// there, else an `AlreadyExists` error and the temporary file is removed on drop).
    fn rename(&mut self, noclobber: bool) -> io::Result<()> {
        let tmp = self
            .tmp
            .take()
            .ok_or_else(|| io::Error::other("already committed"))?;
        let persisted = if noclobber {
            tmp.persist_noclobber(&self.target)
        } else {
            tmp.persist(&self.target)
        };
        match persisted {
            Ok(()) => {
                self.done = None;
                Ok(())
            }
            Err(e) => {
                self.tmp = Some(e.path);
                Err(e.error)
            }
        }
    }

    /// Flushes and renames the file over its target (under the folder's lock).
    pub fn commit(mut self) -> io::Result<()> {
        self.finish()?;
        let _lock = FolderLock::exclusive(parent_dir(&self.target))?;
        self.rename(false)
    }

    /// As [`Self::commit`], but never replacing a file: a file that exists at the target by
    /// then (one that appeared since a check) is an `AlreadyExists` error, and the temporary
    /// file is removed.
    pub fn commit_new(mut self) -> io::Result<()> {
        self.finish()?;
        let _lock = FolderLock::exclusive(parent_dir(&self.target))?;
        self.rename(true)
    }

    /// Commits several files together: all are flushed first, and only then renamed, while
    /// holding an exclusive lock on their folders, so that a failure leaves none of them
    /// half-written and (but for a failing rename, which is rare) none of them replaced, and
    /// two runs committing the same set never interleave. The error names the file concerned.
    pub fn commit_all(mut files: Vec<AtomicFile>) -> Result<(), (PathBuf, io::Error)> {
        for f in files.iter_mut() {
            f.finish().map_err(|e| (f.target.clone(), e))?;
        }
        let mut dirs: Vec<PathBuf> = files
            .iter()
            .map(|f| parent_dir(&f.target).to_path_buf())
            .collect();
        dirs.sort();
        dirs.dedup();
        // Always in the same order, so that two runs never wait on each other's second lock.
        let mut locks = Vec::with_capacity(dirs.len());
        for d in &dirs {
            locks.push(FolderLock::exclusive(d).map_err(|e| (d.clone(), e))?);
        }
        for f in files.iter_mut() {
            f.rename(false).map_err(|e| (f.target.clone(), e))?;
        }
        drop(locks);
        Ok(())
    }
}

impl Drop for AtomicFile {
    fn drop(&mut self) {
        // Unwritten data need not reach a file about to be removed.
        if let Some(w) = self.writer.take() {
            let (file, _) = w.into_parts();
            drop(file);
        }
        self.done = None;
        // The TempPath removes the temporary file.
        self.tmp = None;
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

/// A whole result tree written aside and moved into place: a fresh temporary folder inside
/// the target folder (same file system, [`TEMP_PREFIX`] name, locked while it exists), into
/// which a command writes everything; [`StagingDir::commit`] then moves every file to the
/// same place under the target while holding the target's [`FolderLock`]. Dropped without a
/// commit (an error, a full disk), the temporary folder is removed and the target keeps its
/// previous complete result.
pub struct StagingDir {
    target: PathBuf,
    dir: Option<tempfile::TempDir>,
    _lock: Option<File>,
}

impl StagingDir {
    /// Creates the target folder if needed and a fresh temporary folder inside it. Also
    /// removes what killed runs left in the target ([`clean_stale_temporaries`]).
    pub fn new(target: &Path) -> Result<Self, OutputError> {
        run_start();
        std::fs::create_dir_all(target).map_err(io_err(target))?;
        clean_once(target);
        let name = target
            .file_name()
            .map_or_else(|| ".stage".to_string(), temp_suffix);
        // Created and locked under a shared lock on the target (see AtomicFile::create).
        let folder = FolderLock::shared(target).map_err(io_err(target))?;
        let dir = temp_builder(&name, 0o777)
            .tempdir_in(target)
            .map_err(io_err(target))?;
        let lock = open_nofollow(dir.path()).map_err(io_err(dir.path()))?;
        lock.try_lock().map_err(|e| OutputError::Io {
            path: dir.path().to_path_buf(),
            source: e.into(),
        })?;
        drop(folder);
        Ok(StagingDir {
            target: target.to_path_buf(),
            dir: Some(dir),
            _lock: Some(lock),
        })
    }

    /// The temporary folder to write into.
    pub fn path(&self) -> &Path {
        self.dir.as_ref().map_or(&self.target, |d| d.path())
    }

    /// The target folder.
    pub fn target(&self) -> &Path {
        &self.target
    }

    /// Where a path inside the temporary folder will be after [`Self::commit`] (other paths
    /// are returned unchanged).
    pub fn final_path(&self, staged: &Path) -> PathBuf {
        match staged.strip_prefix(self.path()) {
            Ok(rel) => self.target.join(rel),
            Err(_) => staged.to_path_buf(),
        }
    }

    /// Moves every file of the temporary folder to its place under the target (creating
    /// sub-folders, refusing a sub-folder that is a link), while holding the target's
    /// exclusive lock, then removes the temporary folder. Returns the final paths.
    pub fn commit(mut self) -> Result<Vec<PathBuf>, OutputError> {
        let root = self.path().to_path_buf();
        let mut files = Vec::new();
        collect_files(&root, Path::new(""), &mut files)?;
        let _lock = FolderLock::exclusive(&self.target).map_err(io_err(&self.target))?;
        let mut moved = Vec::with_capacity(files.len());
        for rel in &files {
            let to = self.target.join(rel);
            if let Some(parent) = rel.parent().filter(|p| !p.as_os_str().is_empty()) {
                ensure_real_dirs(&self.target, parent)?;
            }
            let from = root.join(rel);
            std::fs::rename(&from, &to).map_err(io_err(&to))?;
            moved.push(to);
        }
        self._lock = None;
        if let Some(d) = self.dir.take() {
            let p = d.path().to_path_buf();
            d.close().map_err(io_err(&p))?;
        }
        Ok(moved)
    }
}

/// The files under `root/rel`, as paths relative to `root` (links and special files are not
/// results and are skipped).
fn collect_files(root: &Path, rel: &Path, out: &mut Vec<PathBuf>) -> Result<(), OutputError> {
    let dir = root.join(rel);
    let mut entries: Vec<_> = std::fs::read_dir(&dir)
        .map_err(io_err(&dir))?
        .collect::<Result<_, _>>()
        .map_err(io_err(&dir))?;
    entries.sort_by_key(|e| e.file_name());
    for e in entries {
        let t = e.file_type().map_err(io_err(&e.path()))?;
        let r = rel.join(e.file_name());
        if t.is_dir() {
            collect_files(root, &r, out)?;
        } else if t.is_file() {
            out.push(r);
        }
    }
    Ok(())
}

/// Creates `target/rel` folder by folder, refusing any that is a link or not a folder.
fn ensure_real_dirs(target: &Path, rel: &Path) -> Result<(), OutputError> {
    let mut p = target.to_path_buf();
    for c in rel.components() {
        p.push(c);
        match std::fs::symlink_metadata(&p) {
            Ok(m) if m.is_dir() => {}
            Ok(_) => return Err(OutputError::NotAFolder { path: p }),
            Err(e) if e.kind() == io::ErrorKind::NotFound => match std::fs::create_dir(&p) {
                Ok(()) => {}
                Err(e) if e.kind() == io::ErrorKind::AlreadyExists => {
                    if !std::fs::symlink_metadata(&p).is_ok_and(|m| m.is_dir()) {
                        return Err(OutputError::NotAFolder { path: p });
                    }
                }
                Err(e) => return Err(OutputError::Io { path: p, source: e }),
            },
            Err(e) => return Err(OutputError::Io { path: p, source: e }),
        }
    }
    Ok(())
}

/// A path made absolute and shortened lexically (`a/b/../c` → `a/c`), without touching the
/// file system.
fn lexical_absolute(p: &Path) -> PathBuf {
    let abs = if p.is_absolute() {
        p.to_path_buf()
    } else {
        std::env::current_dir().unwrap_or_default().join(p)
    };
    let mut out = PathBuf::new();
    for c in abs.components() {
        match c {
            Component::ParentDir => {
                out.pop();
            }
            Component::CurDir => {}
            c => out.push(c),
        }
    }
    out
}

/// Where a path leads: its canonical form (links and `..` resolved; for a file that does not
/// exist yet, its folder's canonical form and its name) and, when it exists, its device and
/// inode.
struct Identity {
    path: PathBuf,
    inode: Option<(u64, u64)>,
}

fn identity(p: &Path) -> Identity {
    let path = std::fs::canonicalize(p).unwrap_or_else(|_| {
        let abs = lexical_absolute(p);
        match (abs.parent(), abs.file_name()) {
            (Some(dir), Some(name)) => std::fs::canonicalize(dir)
                .map(|d| d.join(name))
                .unwrap_or(abs.clone()),
            _ => abs,
        }
    });
    #[cfg(unix)]
    let inode = {
        use std::os::unix::fs::MetadataExt;
        std::fs::metadata(p).ok().map(|m| (m.dev(), m.ino()))
    };
    #[cfg(not(unix))]
    let inode = None;
    Identity { path, inode }
}

/// Refuses, before anything is written, any planned output that is one of the run's inputs:
/// the same path, the same file through a link or `..`, the same inode (a hard link), or the
/// same name in the same folder but for letter case (which a case-insensitive file system
/// would also replace). The error names both paths.
pub fn refuse_inputs_as_outputs(
    inputs: &[PathBuf],
    outputs: &[PathBuf],
) -> Result<(), OutputError> {
    let ins: Vec<(&PathBuf, Identity)> = inputs.iter().map(|p| (p, identity(p))).collect();
    for out in outputs {
        let o = identity(out);
        for (input, i) in &ins {
            let same_inode = matches!((o.inode, i.inode), (Some(a), Some(b)) if a == b);
            let same_path = o.path == i.path;
            let same_folded = o.path.parent() == i.path.parent()
                && match (o.path.file_name(), i.path.file_name()) {
                    (Some(a), Some(b)) => {
                        a.to_string_lossy().to_lowercase() == b.to_string_lossy().to_lowercase()
                    }
                    _ => false,
                };
            if same_inode || same_path || same_folded {
                return Err(OutputError::ReplacesInput {
                    output: out.clone(),
                    input: (*input).clone(),
                });
            }
        }
    }
    Ok(())
}

/// Refuses to replace files that exist under a set's names but are not a previous armdyn
/// output set: `marker` is the member every complete set has (a trial's `.json`). If it is
/// absent while another member exists (e.g. a `truth.csv` written by `synth`, or a sensor CSV
/// named like the trial), that file is someone else's and is not replaced.
pub fn refuse_foreign_files(marker: &Path, others: &[PathBuf]) -> Result<(), OutputError> {
    if std::fs::symlink_metadata(marker).is_ok() {
        return Ok(());
    }
    for p in others {
        if std::fs::symlink_metadata(p).is_ok() {
            return Err(OutputError::ForeignFile {
                path: p.clone(),
                marker: marker.to_path_buf(),
            });
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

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
            names.iter().all(|n| !n.starts_with(TEMP_PREFIX)),
            "temporary files left: {names:?}"
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }

    fn fresh(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("armdyn-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        dir
    }

    #[cfg(unix)]
    #[test]
    fn a_planted_link_is_replaced_never_followed() {
        let dir = fresh("planted");
        let victim = dir.join("victim.txt");
        std::fs::write(&victim, "precious\n").unwrap();
        let out = dir.join("out");
        std::fs::create_dir_all(&out).unwrap();
        // The old predictable names, and the target itself, as links to the victim.
        for n in [".out.csv.1-0.tmp", ".out.csv.tmp-1", "out.csv"] {
            std::os::unix::fs::symlink(&victim, out.join(n)).unwrap();
        }
        let mut f = AtomicFile::create(&out.join("out.csv")).unwrap();
        let tmp = f.temporary_path().unwrap().to_path_buf();
        let name = tmp.file_name().unwrap().to_string_lossy().into_owned();
        assert!(
            name.starts_with(TEMP_PREFIX) && name.ends_with(".out.csv"),
            "{name}"
        );
        f.writer().write_all(b"new\n").unwrap();
        f.commit().unwrap();
        assert_eq!(std::fs::read_to_string(&victim).unwrap(), "precious\n");
        let m = std::fs::symlink_metadata(out.join("out.csv")).unwrap();
        assert!(m.is_file(), "the link itself was replaced by the result");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn temporary_names_are_unpredictable() {
        let dir = fresh("names");
        let a = AtomicFile::create(&dir.join("x.csv")).unwrap();
        let b = AtomicFile::create(&dir.join("x.csv")).unwrap();
        assert_ne!(a.temporary_path(), b.temporary_path());
        let n = a.temporary_path().unwrap().file_name().unwrap().len();
        assert_eq!(n, TEMP_PREFIX.len() + 12 + ".x.csv".len());
        drop((a, b));
        assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 0);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn stale_temporaries_are_removed_but_live_ones_kept() {
        let dir = fresh("stale");
        // A killed run's leftovers: older than this run, nobody holds their lock.
        let stale = dir.join(format!("{TEMP_PREFIX}abcdefabcdef.t1.csv"));
        std::fs::write(&stale, vec![0u8; 1000]).unwrap();
        let stale_dir = dir.join(format!("{TEMP_PREFIX}abcdefabcdeg.stage"));
        std::fs::create_dir_all(stale_dir.join("figures")).unwrap();
        std::fs::write(stale_dir.join("figures/a.svg"), "x").unwrap();
        let other = dir.join("keep.txt");
        std::fs::write(&other, "x").unwrap();
        let past = SystemTime::now() - std::time::Duration::from_secs(3600);
        for p in [&stale, &stale_dir, &other] {
            File::open(p).unwrap().set_modified(past).unwrap();
        }
        // The first file written into the folder cleans it up.
        run_start();
        let live = AtomicFile::create(&dir.join("live.csv")).unwrap();
        assert!(!stale.exists() && !stale_dir.exists());
        assert!(other.exists());
        // A live writer's temporary file, also old, but locked: kept.
        File::open(live.temporary_path().unwrap())
            .unwrap()
            .set_modified(past)
            .unwrap();
        assert_eq!(clean_stale_temporaries(&dir).unwrap(), 0);
        assert!(live.temporary_path().unwrap().exists());
        live.commit().unwrap();
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn a_staging_dir_replaces_or_leaves_the_previous_result() {
        let dir = fresh("staging");
        let target = dir.join("out");
        std::fs::create_dir_all(target.join("figures")).unwrap();
        std::fs::write(target.join("a.csv"), "old a").unwrap();
        std::fs::write(target.join("figures/f.svg"), "old f").unwrap();
        // A failed run: nothing changes, nothing is left.
        {
            let s = StagingDir::new(&target).unwrap();
            std::fs::write(s.path().join("a.csv"), "partial").unwrap();
        }
        assert_eq!(
            std::fs::read_to_string(target.join("a.csv")).unwrap(),
            "old a"
        );
        assert_eq!(std::fs::read_dir(&target).unwrap().count(), 2);
        // A complete run replaces every file.
        let s = StagingDir::new(&target).unwrap();
        std::fs::create_dir_all(s.path().join("figures")).unwrap();
        std::fs::write(s.path().join("a.csv"), "new a").unwrap();
        std::fs::write(s.path().join("figures/f.svg"), "new f").unwrap();
        let staged = s.path().join("figures/f.svg");
        assert_eq!(s.final_path(&staged), target.join("figures/f.svg"));
        let moved = s.commit().unwrap();
        assert_eq!(moved.len(), 2);
        assert_eq!(
            std::fs::read_to_string(target.join("a.csv")).unwrap(),
            "new a"
        );
        assert_eq!(
            std::fs::read_to_string(target.join("figures/f.svg")).unwrap(),
            "new f"
        );
        assert_eq!(std::fs::read_dir(&target).unwrap().count(), 2);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[cfg(unix)]
    #[test]
    fn a_staging_dir_refuses_a_planted_sub_folder_link() {
        let dir = fresh("staging-link");
        let target = dir.join("out");
        let elsewhere = dir.join("elsewhere");
        std::fs::create_dir_all(&target).unwrap();
        std::fs::create_dir_all(&elsewhere).unwrap();
        std::os::unix::fs::symlink(&elsewhere, target.join("figures")).unwrap();
        let s = StagingDir::new(&target).unwrap();
        std::fs::create_dir_all(s.path().join("figures")).unwrap();
        std::fs::write(s.path().join("figures/f.svg"), "x").unwrap();
        let e = s.commit().unwrap_err();
        assert!(matches!(e, OutputError::NotAFolder { .. }), "{e}");
        assert_eq!(std::fs::read_dir(&elsewhere).unwrap().count(), 0);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn inputs_are_never_outputs() {
        let dir = fresh("inputs");
        let sub = dir.join("sub");
        std::fs::create_dir_all(&sub).unwrap();
        let input = dir.join("t1.csv");
        std::fs::write(&input, "1,2,3\n").unwrap();
        // The same file, through `..`.
        let via_dots = sub.join("../t1.csv");
        let e = refuse_inputs_as_outputs(
            std::slice::from_ref(&input),
            std::slice::from_ref(&via_dots),
        )
        .unwrap_err();
        let text = e.to_string();
        assert!(
            text.contains("t1.csv") && text.contains("would replace the input"),
            "{text}"
        );
        // Same inode through a hard link, and through a symbolic link.
        let hard = sub.join("hard.csv");
        std::fs::hard_link(&input, &hard).unwrap();
        assert!(refuse_inputs_as_outputs(std::slice::from_ref(&input), &[hard]).is_err());
        #[cfg(unix)]
        {
            let soft = sub.join("soft.csv");
            std::os::unix::fs::symlink(&input, &soft).unwrap();
            assert!(refuse_inputs_as_outputs(&[soft], std::slice::from_ref(&input)).is_err());
        }
        // Same name but for case; an output not yet there in a new folder is fine.
        assert!(
            refuse_inputs_as_outputs(std::slice::from_ref(&input), &[dir.join("T1.CSV")]).is_err()
        );
        refuse_inputs_as_outputs(
            std::slice::from_ref(&input),
            &[dir.join("new/t1.csv"), dir.join("t2.csv")],
        )
        .unwrap();
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn a_foreign_file_named_like_an_output_is_kept() {
        let dir = fresh("foreign");
        let csv = dir.join("truth.csv");
        std::fs::write(&csv, "synth's truth\n").unwrap();
        let json = dir.join("truth.json");
        let e = refuse_foreign_files(&json, std::slice::from_ref(&csv)).unwrap_err();
        assert!(e.to_string().contains("not an armdyn output"), "{e}");
        std::fs::write(&json, "{}").unwrap();
        refuse_foreign_files(&json, &[csv]).unwrap();
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
