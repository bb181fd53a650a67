//! Files and resources for armdyn: what it writes never loses data, what it reads never
//! exhausts memory or hangs. Every crate that touches the file system goes through here (the
//! C3D writer, the analysis outputs, the study's and the virtual lab's result trees, `init`),
//! so each guarantee holds once for all of them. What the guarantees mean for users is in
//! `docs/files.md`.
//!
//! **Writing** ([`write`](mod@write)):
//! * A result is written to a temporary file created with `O_CREAT | O_EXCL` under an
//!   unpredictable name ([`write::TEMP_PREFIX`] + random characters + the target's name) in the
//!   target's folder, so a link planted there is never followed, and is renamed over the
//!   target only once complete. It is removed on every error path.
//! * [`write::AtomicFile::commit_all`] renames a set (a trial's CSV, STO, JSON) while holding an
//!   exclusive advisory lock (`flock`) on the output folder: two runs into one folder replace
//!   the set one after the other, never interleaved. A reader that takes a shared lock on the
//!   folder (`flock -s DIR …`) sees one complete set.
//! * [`write::StagingDir`] writes a whole result tree (synth, study, demo) into a fresh
//!   temporary folder and moves it into place under the same lock: a full disk or a kill
//!   leaves the previous complete result.
//! * A run killed with `kill -9` leaves temporary files behind; the next run into the same
//!   folder removes those older than itself that no live process holds (each writer holds a
//!   lock on its own temporary file while it exists).
//! * [`write::refuse_inputs_as_outputs`] refuses to write over one of the run's inputs (the same
//!   path, a link, a hard link, or the same name but for letter case).
//!
//! **Reading** ([`read`](mod@read)): every text input is read through a size limit — whole
//! ([`read::read_text`]), line by line ([`read::BoundedLines`]) or as a byte stream for a
//! streaming parser ([`read::BoundedReader`]) — so that its text is never held next to the
//! decoded data; special files (FIFOs, devices, sockets, folders) are refused by type before
//! anything is read, so `/dev/zero` or a FIFO never fills the memory or hangs a run. Errors
//! name the file, the limit and what to do, and never quote the file's content.
//!
//! Why by hand: `tempfile` (used here) makes the unpredictable `O_EXCL` file and the
//! rename; what no crate provides is the rest — committing a *set* of files under a folder
//! lock, staging a tree and moving it in, cleaning what killed runs left without touching a
//! live run's files, and recognising an input behind a link or a hard link.

pub mod read;
pub mod write;
