//! # armdyn-c3d: a complete, tolerant, fast C3D reader and writer
//!
//! [C3D](https://www.c3d.org) is the motion-capture file format of Vicon, Qualisys, Motion
//! Analysis, BTS, Optotrak, Kinarm and others. Every vendor bends it, so this reader is
//! **lenient by default**: a recoverable oddity (missing `POINT:UNITS`, `ANALOG:OFFSET` stored
//! as float, header/parameter disagreements, rates only in the header, wrong parameter block
//! counts, truncated last frames) becomes a [`Warning`] in [`C3d::warnings`]; only a file that
//! cannot be decoded consistently is an [`Error`], which names the byte offset and, where there
//! is one, the parameter. With [`ReadOptions::strict`] the first warning is an error.
//! The reader never panics, never reads past the buffer and never allocates from a count that
//! the file's remaining bytes cannot back.
//!
//! ## Why written by hand
//! c3dio 0.8.0, the only serious Rust crate, refuses 12 of the 96 c3d.org samples (missing
//! `POINT:UNITS`, float `ANALOG:OFFSET`, header/parameter scale mismatch …), fails its own
//! write → read round trip and has had no release since 2024-04; c3d-rs is an abandoned early
//! port. ezc3d (C++) cannot read SGI files and segfaults on some malformed ones.
//!
//! ## What is read
//! - the header ([`Header`]; both pointers honoured: parameters and data may start anywhere),
//! - the whole parameter section ([`Parameters`]: every group and parameter, all types,
//!   multi-dimensional arrays, locked flags, descriptions, `LABELS2…` continuation), walked by
//!   the next-record offsets and bounded by the data section (not by the declared block count),
//! - processor types Intel, DEC (VAX F floats, [`dec`]) and SGI/MIPS (big-endian), integer and
//!   float storage,
//! - [`Points`] with residuals and camera masks (an invalid sample is NaN, never 0), units →
//!   metres, Vicon `Subject:` prefixes in [`Points::index_of`],
//! - [`Analogs`] scaled by `(raw − OFFSET) × SCALE × GEN_SCALE`, signed or unsigned,
//! - files past 65 535 frames (`TRIAL:ACTUAL_*_FIELD`, `POINT:LONG_FRAMES`),
//! - [`Event`]s from the header and the `EVENT` group,
//! - the `ROTATION` group's 4×4 segment poses ([`Rotations`]: Theia3D, Visual3D),
//! - [`ForcePlatform`]s of types 1–4 (force, moment, centre of pressure in the lab).
//!
//! Storage is structure-of-arrays, per marker (and per analog channel) contiguous over frames,
//! in f64. [`read_file`] streams the data section in 2 MB chunks (a reader thread fills one
//! while the other is decoded) straight into those arrays, split by marker and channel ranges
//! over a few scoped threads, so the file is never held next to the decoded arrays: the peak
//! memory of a read is about the size of the arrays (see `README.md` for measured figures;
//! `cargo bench -p armdyn-c3d`).
//!
//! ## Validity
//! A sample is invalid when its residual word is negative (the standard's test): its
//! coordinates are NaN, its residual −1. Coordinates stored as NaN with a valid residual (some
//! OptiTrack/ktk files) are also treated as missing by [`Points::position`]. Force platform
//! conventions are documented in [`force_platforms`].
//!
//! ## Example: write a small trial, read it back
//! ```
//! use armdyn_c3d::{C3d, C3dWriter, ReadOptions};
//!
//! let frames = 100;
//! let rgh: Vec<[f64; 3]> = (0..frames).map(|f| [f as f64, 200.0, 1000.0]).collect();
//! let mut lel = rgh.clone();
//! lel[10] = [f64::NAN; 3]; // a gap
//! let fz: Vec<f64> = (0..frames * 10).map(|s| 0.5 * s as f64).collect();
//! let bytes = C3dWriter::new(100.0)
//!     .points(vec!["Child01:RGH".into(), "LEL".into()], "mm", vec![rgh, lel])
//!     .analogs(1000.0, vec!["Fz".into()], vec!["N".into()], vec![fz])
//!     .event("Start", 0.25)
//!     .write_to_vec()?;
//!
//! let c3d = C3d::from_bytes(&bytes, &ReadOptions { strict: true, ..Default::default() })?;
//! let p = &c3d.points;
//! assert_eq!(p.frame_count, 100);
//! let i = p.index_of("RGH").unwrap(); // resolves the subject prefix
//! let pos = p.position_m(i, 3).unwrap();
//! assert!((pos[0] - 0.003).abs() < 1e-12 && (pos[2] - 1.0).abs() < 1e-12);
//! assert!(p.x(1)[10].is_nan() && p.residual(1)[10] == -1.0);
//! assert_eq!(c3d.analogs.channel(0)[20], 10.0);
//! assert!(c3d.events.iter().any(|e| e.label == "Start" && (e.time - 0.25).abs() < 1e-6));
//! println!("{}", c3d.summary());
//! # Ok::<(), armdyn_c3d::Error>(())
//! ```

pub mod analogs;
pub mod dec;
pub mod error;
pub mod events;
pub mod force_platforms;
pub mod header;
pub mod parameters;
pub mod points;
pub mod reader;
pub mod rotations;
pub mod summary;
pub mod writer;

pub use analogs::Analogs;
pub use dec::Processor;
pub use error::{Error, Warning, WarningKind};
pub use events::{Event, EventSource};
pub use force_platforms::ForcePlatform;
pub use header::{Header, HeaderEvent};
pub use parameters::{Group, ParamData, Parameter, Parameters};
pub use points::{Points, units_to_metres};
pub use reader::{C3d, ReadOptions, read_file, read_file_points};
pub use rotations::Rotations;
pub use summary::Summary;
pub use writer::{C3dWriter, MAX_POINT_RATE_HZ};
