//! Reading text inputs within a size limit, refusing special files by type (see the crate
//! docs for the guarantees).

use std::io::Read;
use std::path::{Path, PathBuf};

/// Why a text input could not be read.
#[derive(Debug, thiserror::Error)]
pub enum InputError {
    /// The path is not a regular file.
    #[error(
        "{}: the {what} is {kind}, not a regular file: give the path of the file itself",
        path.display()
    )]
    NotAFile {
        /// The path.
        path: PathBuf,
        /// What the file was to be (`subject file`, `sensor CSV`).
        what: String,
        /// What it is (`a directory`, `a FIFO`, `a character device`).
        kind: &'static str,
    },
    /// The file is larger than its limit.
    #[error(
        "{}: the {what} is larger than {} (the limit for a {what}); check that this is the right file{hint}",
        path.display(),
        human_bytes(*limit)
    )]
    TooLarge {
        /// The path.
        path: PathBuf,
        /// What the file was to be.
        what: String,
        /// The limit, bytes.
        limit: u64,
        /// What else to do (may be empty).
        hint: String,
    },
    /// The file is not UTF-8 text.
    #[error(
        "{}: the {what} is not UTF-8 text (invalid byte at offset {offset}); save it as UTF-8",
        path.display()
    )]
    NotText {
        /// The path.
        path: PathBuf,
        /// What the file was to be.
        what: String,
        /// Offset of the first invalid byte.
        offset: usize,
    },
    /// The file could not be opened or read.
    #[error("{}: cannot read the {what}: {source}", path.display())]
    Io {
        /// The path.
        path: PathBuf,
        /// What the file was to be.
        what: String,
        /// The error.
        source: std::io::Error,
    },
}

impl InputError {
    /// The file concerned.
    pub fn path(&self) -> &Path {
        match self {
            InputError::NotAFile { path, .. }
            | InputError::TooLarge { path, .. }
            | InputError::NotText { path, .. }
            | InputError::Io { path, .. } => path,
        }
    }

    /// The message without the leading file name (for errors that name the file themselves).
    pub fn reason(&self) -> String {
        let text = self.to_string();
        let prefix = format!("{}: ", self.path().display());
        text.strip_prefix(&prefix)
            .map_or(text.clone(), str::to_string)
    }
}

/// A byte count for messages: `4 MiB`, `1.5 GiB`, `512 bytes`.
pub fn human_bytes(n: u64) -> String {
    const UNITS: [(&str, u64); 4] = [
        ("TiB", 1 << 40),
        ("GiB", 1 << 30),
        ("MiB", 1 << 20),
        ("KiB", 1 << 10),
    ];
    for (unit, size) in UNITS {
        if n >= size {
            let v = n as f64 / size as f64;
            return if (v - v.round()).abs() < 0.05 {
                format!("{v:.0} {unit}")
            } else {
                format!("{v:.1} {unit}")
            };
        }
    }
    format!("{n} bytes")
}

/// Checks that `path` leads (through links) to a regular file, without opening it.
pub fn check_regular_file(path: &Path, what: &str) -> Result<(), InputError> {
    let meta = std::fs::metadata(path).map_err(|source| InputError::Io {
        path: path.to_path_buf(),
        what: what.to_string(),
        source,
    })?;
    match special_kind(meta.file_type()) {
        None => Ok(()),
        Some(kind) => Err(InputError::NotAFile {
            path: path.to_path_buf(),
            what: what.to_string(),
            kind,
        }),
    }
}

/// Refuses, by type and before anything is opened, any of `paths` that exists and is not a
/// regular file (through links): a FIFO, a device, a socket, a folder. Paths that do not
/// exist are left to the readers, which name them.
pub fn refuse_special_files(paths: &[PathBuf], what: &str) -> Result<(), InputError> {
    for p in paths {
        if std::fs::metadata(p).is_ok() {
            check_regular_file(p, what)?;
        }
    }
    Ok(())
}

/// Reads a text file of at most `limit_bytes` bytes. `what` names the file in messages
/// (`subject file`, `sensor CSV`).
///
/// FIFOs, devices, sockets and folders are refused by type before the file is opened (and
/// again on the opened file, which is opened non-blocking, so a file swapped for a FIFO in
/// between is not waited on). At most `limit_bytes + 1` bytes are read: a larger file is
/// refused. The errors name the file, the limit and what to do, never the content.
pub fn read_text(path: &Path, limit_bytes: u64, what: &str) -> Result<String, InputError> {
    read_text_hint(path, limit_bytes, what, "")
}

/// As [`read_text`], with a hint appended to the message of a file over its limit (e.g. which
/// setting the limit comes from).
pub fn read_text_hint(
    path: &Path,
    limit_bytes: u64,
    what: &str,
    hint: &str,
) -> Result<String, InputError> {
    let io = |source| InputError::Io {
        path: path.to_path_buf(),
        what: what.to_string(),
        source,
    };
    let file = open_regular(path, what)?;
    let meta = file.metadata().map_err(io)?;
    let too_large = || InputError::TooLarge {
        path: path.to_path_buf(),
        what: what.to_string(),
        limit: limit_bytes,
        hint: hint.to_string(),
    };
    if meta.len() > limit_bytes {
        return Err(too_large());
    }
    // The size as stated, +1 to see the end; a file growing meanwhile is stopped at the limit.
    let mut bytes = Vec::with_capacity(meta.len().saturating_add(1) as usize);
    file.take(limit_bytes.saturating_add(1))
        .read_to_end(&mut bytes)
        .map_err(io)?;
    if bytes.len() as u64 > limit_bytes {
        return Err(too_large());
    }
    String::from_utf8(bytes).map_err(|e| InputError::NotText {
        path: path.to_path_buf(),
        what: what.to_string(),
        offset: e.utf8_error().valid_up_to(),
    })
}

/// A text file read line by line within a size limit, for parsers that decode as they go
/// (a TRC trial, a sensor CSV): the peak memory is then the decoded data plus one line, not
/// the whole text as well. Opened like [`read_text`] (special files refused by type, never
/// blocking); [`BoundedLines::next_line`] fails once more than the limit has been read, or on
/// a line that is not UTF-8, naming the file and never quoting it.
pub struct BoundedLines {
    reader: std::io::BufReader<std::io::Take<std::fs::File>>,
    path: PathBuf,
    what: String,
    limit: u64,
    hint: String,
    read: u64,
    line: usize,
}

impl BoundedLines {
    /// Opens `path` for reading at most `limit_bytes` bytes; `hint` is appended to the
    /// message of a file over its limit.
    pub fn open(path: &Path, limit_bytes: u64, what: &str, hint: &str) -> Result<Self, InputError> {
        let file = open_regular(path, what)?;
        Ok(BoundedLines {
            reader: std::io::BufReader::with_capacity(
                1 << 16,
                file.take(limit_bytes.saturating_add(1)),
            ),
            path: path.to_path_buf(),
            what: what.to_string(),
            limit: limit_bytes,
            hint: hint.to_string(),
            read: 0,
            line: 0,
        })
    }

    /// Reads the next line into `buf` (cleared first, without its `\n` or `\r\n`); false at
    /// the end of the file.
    pub fn next_line(&mut self, buf: &mut String) -> Result<bool, InputError> {
        use std::io::BufRead;
        buf.clear();
        let mut bytes = std::mem::take(buf).into_bytes();
        let n = self
            .reader
            .read_until(b'\n', &mut bytes)
            .map_err(|source| InputError::Io {
                path: self.path.clone(),
                what: self.what.clone(),
                source,
            })?;
        self.read += n as u64;
        if self.read > self.limit {
            return Err(InputError::TooLarge {
                path: self.path.clone(),
                what: self.what.clone(),
                limit: self.limit,
                hint: self.hint.clone(),
            });
        }
        if n == 0 {
            return Ok(false);
        }
        self.line += 1;
        if bytes.last() == Some(&b'\n') {
            bytes.pop();
            if bytes.last() == Some(&b'\r') {
                bytes.pop();
            }
        }
        let start = self.read - n as u64;
        *buf = String::from_utf8(bytes).map_err(|e| InputError::NotText {
            path: self.path.clone(),
            what: self.what.clone(),
            offset: start as usize + e.utf8_error().valid_up_to(),
        })?;
        Ok(true)
    }

    /// The number of the line last read (1-based; 0 before the first).
    pub fn line_number(&self) -> usize {
        self.line
    }
}

/// A file read as a byte stream within a size limit, for parsers that take a
/// [`std::io::Read`] and decode as they go (the sensor CSV through the `csv` crate). Opened
/// like [`read_text`]; a read past the limit fails, and [`BoundedReader::error`] then turns
/// the parser's I/O error back into [`InputError::TooLarge`].
pub struct BoundedReader {
    inner: std::io::Take<std::fs::File>,
    path: PathBuf,
    what: String,
    limit: u64,
    hint: String,
    len: u64,
    read: u64,
}

impl BoundedReader {
    /// Opens `path` for reading at most `limit_bytes` bytes; `hint` is appended to the
    /// message of a file over its limit.
    pub fn open(path: &Path, limit_bytes: u64, what: &str, hint: &str) -> Result<Self, InputError> {
        let file = open_regular(path, what)?;
        let len = file.metadata().map_or(0, |m| m.len());
        let r = BoundedReader {
            inner: file.take(limit_bytes.saturating_add(1)),
            path: path.to_path_buf(),
            what: what.to_string(),
            limit: limit_bytes,
            hint: hint.to_string(),
            len,
            read: 0,
        };
        if len > limit_bytes {
            return Err(r.too_large());
        }
        Ok(r)
    }

    /// The file's size when it was opened, bytes (to size the decoded arrays).
    pub fn len_hint(&self) -> u64 {
        self.len
    }

    /// Whether more than the limit was read.
    pub fn over_limit(&self) -> bool {
        self.read > self.limit
    }

    fn too_large(&self) -> InputError {
        InputError::TooLarge {
            path: self.path.clone(),
            what: self.what.clone(),
            limit: self.limit,
            hint: self.hint.clone(),
        }
    }

    /// The [`InputError`] for an I/O error met while parsing: [`InputError::TooLarge`] once
    /// the limit was passed, else [`InputError::Io`].
    pub fn error(&self, source: std::io::Error) -> InputError {
        if self.over_limit() {
            return self.too_large();
        }
        InputError::Io {
            path: self.path.clone(),
            what: self.what.clone(),
            source,
        }
    }
}

impl Read for BoundedReader {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        let n = self.inner.read(buf)?;
        self.read += n as u64;
        if self.over_limit() {
            return Err(std::io::Error::other("the file is larger than its limit"));
        }
        Ok(n)
    }
}

/// Opens a regular file for reading, refusing special files by type before and after
/// opening (opened non-blocking).
fn open_regular(path: &Path, what: &str) -> Result<std::fs::File, InputError> {
    let io = |source| InputError::Io {
        path: path.to_path_buf(),
        what: what.to_string(),
        source,
    };
    check_regular_file(path, what)?;
    let mut o = std::fs::OpenOptions::new();
    o.read(true);
    #[cfg(unix)]
    {
        use std::os::unix::fs::OpenOptionsExt;
        o.custom_flags(libc::O_NONBLOCK);
    }
    let file = o.open(path).map_err(io)?;
    let meta = file.metadata().map_err(io)?;
    if let Some(kind) = special_kind(meta.file_type()) {
        return Err(InputError::NotAFile {
            path: path.to_path_buf(),
            what: what.to_string(),
            kind,
        });
    }
    Ok(file)
}

/// What a file type is, for messages (`a FIFO (named pipe)`, `a directory`…); `None` for a
/// regular file. (Also used by armdyn's bounded text readers.)
pub fn special_kind(t: std::fs::FileType) -> Option<&'static str> {
    if t.is_file() {
        return None;
    }
    if t.is_dir() {
        return Some("a directory");
    }
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        if t.is_fifo() {
            return Some("a FIFO (named pipe)");
        }
        if t.is_char_device() {
            return Some("a character device");
        }
        if t.is_block_device() {
            return Some("a block device");
        }
        if t.is_socket() {
            return Some("a socket");
        }
    }
    Some("not a regular file")
}

/// User-provided text made safe to print on one terminal line: control characters (a NUL, an
/// escape sequence, a newline) become `\u{…}` escapes (`\n`, `\t` and `\r` as such); the rest
/// is kept.
pub fn escape_control(text: &str) -> String {
    if !text.chars().any(char::is_control) {
        return text.to_string();
    }
    let mut out = String::with_capacity(text.len() + 8);
    for c in text.chars() {
        match c {
            '\n' => out.push_str("\\n"),
            '\t' => out.push_str("\\t"),
            '\r' => out.push_str("\\r"),
            c if c.is_control() => out.push_str(&format!("\\u{{{:x}}}", c as u32)),
            c => out.push(c),
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A configuration file's limit (armdyn's `input::CONFIG_LIMIT`) and a sensor CSV's largest.
    const CONFIG_LIMIT: u64 = 4 << 20;
    const CSV_MAX_LIMIT: u64 = 1 << 30;

    fn fresh(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("armdyn-input-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        dir
    }

    #[test]
    fn text_within_the_limit_is_read() {
        let dir = fresh("ok");
        let p = dir.join("a.toml");
        std::fs::write(&p, "id = \"x\"\n").unwrap();
        assert_eq!(read_text(&p, 9, "subject file").unwrap(), "id = \"x\"\n");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn a_file_over_the_limit_is_refused_without_its_content() {
        let dir = fresh("large");
        let p = dir.join("a.toml");
        std::fs::write(&p, "secret-line\n".repeat(10)).unwrap();
        let e = read_text(&p, 100, "subject file").unwrap_err();
        let text = e.to_string();
        assert!(text.contains("larger than 100 bytes"), "{text}");
        assert!(
            text.contains("a.toml") && !text.contains("secret"),
            "{text}"
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn binary_is_refused_without_its_content() {
        let dir = fresh("binary");
        let p = dir.join("a.csv");
        std::fs::write(&p, b"ok\xff\xfe").unwrap();
        let e = read_text(&p, 100, "sensor CSV").unwrap_err();
        assert!(e.to_string().contains("offset 2"), "{e}");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[cfg(unix)]
    #[test]
    fn special_files_are_refused_by_type() {
        let e = read_text(Path::new("/dev/zero"), CSV_MAX_LIMIT, "sensor CSV").unwrap_err();
        assert!(e.to_string().contains("a character device"), "{e}");
        let dir = fresh("special");
        let e = read_text(&dir, CONFIG_LIMIT, "subject file").unwrap_err();
        assert!(e.to_string().contains("a directory"), "{e}");
        // A FIFO with no writer would block a plain open: refused before it.
        let fifo = dir.join("fifo.csv");
        let made = std::process::Command::new("mkfifo")
            .arg(&fifo)
            .status()
            .is_ok_and(|s| s.success());
        if made {
            let e = read_text(&fifo, CONFIG_LIMIT, "sensor CSV").unwrap_err();
            assert!(e.to_string().contains("FIFO"), "{e}");
        } else {
            eprintln!("skipped the FIFO case: mkfifo is not available");
        }
        // A link to a device is refused as the device.
        let link = dir.join("zero.csv");
        std::os::unix::fs::symlink("/dev/zero", &link).unwrap();
        assert!(matches!(
            read_text(&link, CONFIG_LIMIT, "sensor CSV"),
            Err(InputError::NotAFile { .. })
        ));
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn bounded_lines_stop_at_the_limit() {
        let dir = fresh("lines");
        let p = dir.join("a.csv");
        std::fs::write(&p, "1,2\r\n3,4\nsecret\n").unwrap();
        let mut r = BoundedLines::open(&p, 100, "sensor CSV", "").unwrap();
        let mut line = String::new();
        let mut got = Vec::new();
        while r.next_line(&mut line).unwrap() {
            got.push(line.clone());
        }
        assert_eq!(got, ["1,2", "3,4", "secret"]);
        assert_eq!(r.line_number(), 3);
        let mut r = BoundedLines::open(&p, 9, "sensor CSV", " (hint)").unwrap();
        assert!(r.next_line(&mut line).unwrap());
        assert!(r.next_line(&mut line).unwrap());
        let e = r.next_line(&mut line).unwrap_err().to_string();
        assert!(
            e.contains("larger than 9 bytes") && e.ends_with("(hint)"),
            "{e}"
        );
        assert!(!e.contains("secret"), "{e}");
        std::fs::write(&p, b"ok\nb\xffd\n").unwrap();
        let mut r = BoundedLines::open(&p, 100, "sensor CSV", "").unwrap();
        assert!(r.next_line(&mut line).unwrap());
        let e = r.next_line(&mut line).unwrap_err().to_string();
        assert!(e.contains("offset 4"), "{e}");
        #[cfg(unix)]
        assert!(matches!(
            BoundedLines::open(Path::new("/dev/zero"), 100, "sensor CSV", ""),
            Err(InputError::NotAFile { .. })
        ));
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn control_characters_are_escaped() {
        assert_eq!(escape_control("plain ü"), "plain ü");
        assert_eq!(escape_control("a\0b\x1b[31m\n"), "a\\u{0}b\\u{1b}[31m\\n");
        assert_eq!(human_bytes(4 << 20), "4 MiB");
        assert_eq!(human_bytes(1536), "1.5 KiB");
    }
}
