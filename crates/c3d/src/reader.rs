//! Reading: the header and parameters decide a frame layout, then the data section is decoded
//! directly into the final structure-of-arrays (from a slice, or streamed from a file in
//! chunks so that the whole file is never held next to the decoded arrays).

use crate::analogs::Analogs;
use crate::dec::{Processor, dec_f32};
use crate::error::{Error, Warning, WarningKind};
use crate::events::{Event, read_events};
use crate::force_platforms::{ForcePlatform, read_force_platforms};
use crate::header::Header;
use crate::parameters::Parameters;
use crate::points::{Points, units_to_metres};
use crate::rotations::{self, Rotations};
use std::io::{Read, Seek, SeekFrom};
use std::path::Path;

/// Frames are decoded in chunks of about this many bytes (small enough to stay in cache).
const CHUNK_BYTES: usize = 2 << 20;

/// Options for reading.
#[derive(Debug, Clone, Default)]
pub struct ReadOptions {
    /// Refuse any recoverable oddity: the first warning becomes [`Error::Strict`].
    pub strict: bool,
    /// Override `POINT:UNITS` (e.g. `"mm"`) when it is missing, empty or unknown. An unknown
    /// override is an [`Error::UnknownUnitOverride`].
    pub point_units: Option<String>,
}

/// A whole C3D file, decoded.
#[derive(Debug, Clone, PartialEq)]
pub struct C3d {
    /// The header.
    pub header: Header,
    /// Every group and parameter.
    pub parameters: Parameters,
    /// 3-D points.
    pub points: Points,
    /// Analog channels.
    pub analogs: Analogs,
    /// Events from the header and the EVENT group.
    pub events: Vec<Event>,
    /// Force platforms.
    pub force_platforms: Vec<ForcePlatform>,
    /// Recoverable oddities found while reading.
    pub warnings: Vec<Warning>,
    /// The `ROTATION` group's segment poses, when the file has one ([`crate::rotations`]).
    pub rotations: Option<Rotations>,
}

/// Read a C3D file. Errors name the file.
///
/// A path that is not a regular file (a FIFO, a device, a folder) is refused by its type
/// before it is opened ([`Error::NotAFile`]).
///
/// The header and parameter section are read first; the data section is then decoded in
/// chunks of whole frames straight into the output arrays.
pub fn read_file(path: impl AsRef<Path>, opts: &ReadOptions) -> Result<C3d, Error> {
    let path = path.as_ref();
    read_file_inner(path, opts, true).map_err(|e| e.in_file(path))
}

/// As [`read_file`], without decoding the analog samples: for a caller that needs the points
/// only (the peak memory is then that of the point arrays). The analog channels' labels,
/// units and rate are read; [`Analogs::data`] is empty, and so are the force platforms'
/// samples.
pub fn read_file_points(path: impl AsRef<Path>, opts: &ReadOptions) -> Result<C3d, Error> {
    let path = path.as_ref();
    read_file_inner(path, opts, false).map_err(|e| e.in_file(path))
}

fn io_err(path: &Path) -> impl FnOnce(std::io::Error) -> Error + '_ {
    move |source| Error::Io {
        path: path.to_path_buf(),
        source,
    }
}

fn read_prefix(f: &mut std::fs::File, buf: &mut Vec<u8>, upto: usize) -> std::io::Result<()> {
    if buf.len() >= upto {
        return Ok(());
    }
    let need = upto - buf.len();
    f.seek(SeekFrom::Start(buf.len() as u64))?;
    f.by_ref().take(need as u64).read_to_end(buf)?;
    Ok(())
}

pub use armdyn_files::read::special_kind;

/// Refuses a path that leads (through links) to anything but a regular file, by its type
/// and before it is opened: opening a FIFO would block until a writer appears, and a device
/// (`/dev/zero`) never ends.
fn check_regular_file(path: &Path) -> Result<(), Error> {
    let meta = std::fs::metadata(path).map_err(io_err(path))?;
    match special_kind(meta.file_type()) {
        None => Ok(()),
        Some(kind) => Err(Error::NotAFile {
            path: path.to_path_buf(),
            kind,
        }),
    }
}

fn read_file_inner(path: &Path, opts: &ReadOptions, analogs: bool) -> Result<C3d, Error> {
    check_regular_file(path)?;
    let mut f = std::fs::File::open(path).map_err(io_err(path))?;
    let meta = f.metadata().map_err(io_err(path))?;
    // The path may have been replaced between the check and the opening.
    if let Some(kind) = special_kind(meta.file_type()) {
        return Err(Error::NotAFile {
            path: path.to_path_buf(),
            kind,
        });
    }
    let file_len = meta.len();
    let file_len = usize::try_from(file_len).map_err(|_| Error::Data {
        offset: 0,
        message: "file too large for this platform".into(),
    })?;
    let mut prefix = Vec::new();
    read_prefix(&mut f, &mut prefix, 512).map_err(io_err(path))?;
    if prefix.len() < 512 {
        return C3d::from_bytes(&prefix, opts);
    }
    let ps = (usize::from(prefix[0]).max(1) - 1) * 512;
    read_prefix(&mut f, &mut prefix, ps + 4).map_err(io_err(path))?;
    // No readable parameter-section header: the header's own error (or "not a C3D file"),
    // without reading the rest of the file.
    let Some(proc_) = prefix
        .get(ps + 3)
        .and_then(|&b| Processor::from_byte(b))
        .filter(|_| prefix[0] > 0)
    else {
        return C3d::from_bytes(&prefix, opts);
    };
    let ds = (usize::from(proc_.u16([prefix[16], prefix[17]])).max(1) - 1) * 512;
    if ds <= ps || ds > file_len {
        // Unusual layout: read everything.
        read_prefix(&mut f, &mut prefix, file_len).map_err(io_err(path))?;
        return C3d::from_bytes(&prefix, opts);
    }
    read_prefix(&mut f, &mut prefix, ds).map_err(io_err(path))?;
    let meta = Meta::parse(&prefix, file_len, opts)?;
    if meta.layout.data_start != ds {
        // The data start came from POINT:DATA_START: read everything.
        read_prefix(&mut f, &mut prefix, file_len).map_err(io_err(path))?;
        return C3d::from_bytes(&prefix, opts);
    }
    drop(prefix);
    let mut buffers = Buffers::new(&meta.layout, analogs);
    let fb = meta.layout.frame_bytes;
    let frames = meta.layout.frames;
    if fb > 0 && frames > 0 {
        f.seek(SeekFrom::Start(ds as u64)).map_err(io_err(path))?;
        let per_chunk = CHUNK_BYTES / fb + 1;
        // A reader thread fills chunks (double-buffered) while persistent workers, each
        // owning the output slices of a range of markers and channels, decode them.
        let layout = &meta.layout;
        let mut parts = buffers.parts(layout, thread_count(frames * fb));
        let result = std::thread::scope(|sc| -> std::io::Result<()> {
            type Msg = std::sync::Arc<(Vec<u8>, usize, usize)>;
            let (tx_full, rx_full) = std::sync::mpsc::sync_channel::<(Vec<u8>, usize)>(1);
            let (tx_empty, rx_empty) = std::sync::mpsc::sync_channel::<Vec<u8>>(3);
            for _ in 0..2 {
                let _ = tx_empty.send(vec![0u8; per_chunk * fb]);
            }
            let reader = sc.spawn(move || -> std::io::Result<()> {
                let mut done = 0;
                while done < frames {
                    let Ok(mut b) = rx_empty.recv() else {
                        return Ok(());
                    };
                    let n = per_chunk.min(frames - done);
                    f.read_exact(&mut b[..n * fb])?;
                    if tx_full.send((b, n)).is_err() {
                        return Ok(());
                    }
                    done += n;
                }
                Ok(())
            });
            let mut mine = parts.pop();
            let (done_tx, done_rx) = std::sync::mpsc::channel::<()>();
            let mut workers = Vec::new();
            for mut p in parts {
                let (tx, rx) = std::sync::mpsc::channel::<Msg>();
                workers.push(tx);
                let done = done_tx.clone();
                sc.spawn(move || {
                    for msg in rx {
                        decode_chunk(layout, &msg.0[..msg.1 * fb], msg.2, &mut p);
                        drop(msg);
                        if done.send(()).is_err() {
                            return;
                        }
                    }
                });
            }
            drop(done_tx);
            let mut done = 0;
            for (b, n) in rx_full {
                let msg: Msg = std::sync::Arc::new((b, n, done));
                let sent = workers
                    .iter()
                    .filter(|w| w.send(msg.clone()).is_ok())
                    .count();
                if let Some(p) = mine.as_mut() {
                    decode_chunk(layout, &msg.0[..n * fb], done, p);
                }
                for _ in 0..sent {
                    if done_rx.recv().is_err() {
                        break;
                    }
                }
                done += n;
                let buf = std::sync::Arc::try_unwrap(msg)
                    .map_or_else(|_| vec![0u8; per_chunk * fb], |(b, _, _)| b);
                let _ = tx_empty.send(buf);
            }
            drop(workers);
            drop(tx_empty);
            reader
                .join()
                .unwrap_or_else(|_| Err(std::io::Error::other("reader thread panicked")))
        });
        result.map_err(io_err(path))?;
    }
    let c3d = meta.finish(buffers, opts)?;
    with_rotations(c3d, opts, |r| {
        let mut f = std::fs::File::open(path).map_err(io_err(path))?;
        f.seek(SeekFrom::Start(r.start as u64))
            .map_err(io_err(path))?;
        let mut b = vec![0u8; r.len()];
        f.read_exact(&mut b).map_err(io_err(path))?;
        Ok(std::borrow::Cow::Owned(b))
    })
}

/// Decodes the `ROTATION` section of a decoded file, its bytes fetched by `read` (a range
/// inside the file, checked against its length first).
fn with_rotations<'a>(
    mut c3d: C3d,
    opts: &ReadOptions,
    read: impl FnOnce(std::ops::Range<usize>) -> Result<std::borrow::Cow<'a, [u8]>, Error>,
) -> Result<C3d, Error> {
    let mut w = Vec::new();
    let p = &c3d.parameters;
    let params_end = p
        .groups
        .iter()
        .flat_map(|g| g.parameters.iter().map(|x| x.offset + 1))
        .max()
        .unwrap_or(0)
        .max((usize::from(c3d.header.parameter_block).max(1) - 1) * 512 + 4);
    let Some(l) = rotations::layout(
        p,
        c3d.points.frame_count,
        c3d.points.rate_hz,
        params_end,
        c3d.header.file_size_bytes,
        &mut w,
    )?
    else {
        return Ok(c3d);
    };
    let bytes = read(l.byte_range())?;
    let r = rotations::decode(
        &l,
        &bytes,
        c3d.header.processor,
        p,
        opts.point_units.as_deref(),
        &mut w,
    )?;
    if opts.strict
        && let Some(x) = w.first()
    {
        return Err(Error::Strict(x.clone()));
    }
    c3d.rotations = Some(r);
    c3d.warnings.append(&mut w);
    Ok(c3d)
}

impl C3d {
    /// Decode a C3D file held in memory.
    pub fn from_bytes(bytes: &[u8], opts: &ReadOptions) -> Result<C3d, Error> {
        let meta = Meta::parse(bytes, bytes.len(), opts)?;
        let mut buffers = Buffers::new(&meta.layout, true);
        let l = &meta.layout;
        if l.frame_bytes > 0 && l.frames > 0 {
            let s = l.data_start;
            let e = s + l.frames * l.frame_bytes;
            let per_chunk = CHUNK_BYTES / l.frame_bytes + 1;
            let data = &bytes[s..e];
            let run = |p: &mut Part<'_>| {
                for (k, chunk) in data.chunks(per_chunk * l.frame_bytes).enumerate() {
                    decode_chunk(l, chunk, k * per_chunk, p);
                }
            };
            let mut parts = buffers.parts(l, thread_count(data.len()));
            let mine = parts.pop();
            std::thread::scope(|sc| {
                for mut p in parts {
                    sc.spawn(move || run(&mut p));
                }
                if let Some(mut p) = mine {
                    run(&mut p);
                }
            });
        }
        let c3d = meta.finish(buffers, opts)?;
        with_rotations(c3d, opts, |r| Ok(std::borrow::Cow::Borrowed(&bytes[r])))
    }

    /// The byte offset where the data section (the 3-D points, then the analog samples of
    /// each frame) starts: the header's data block (word 9), else `POINT:DATA_START`.
    pub fn data_start_byte(&self) -> usize {
        let block = match self.header.data_start_block {
            0 => self
                .parameters
                .get("POINT", "DATA_START")
                .and_then(|x| x.first_count())
                .map_or(1, |b| b as usize),
            b => usize::from(b),
        };
        block.max(1).saturating_sub(1) * 512
    }
}

/// How the data section is laid out.
#[derive(Debug, Clone)]
pub(crate) struct Layout {
    pub proc_: Processor,
    pub float: bool,
    /// |point scale|.
    pub scale: f64,
    /// Signed point scale applied.
    pub scale_signed: f64,
    pub npoints: usize,
    pub nanalog: usize,
    pub spf: usize,
    pub frames: usize,
    pub frame_bytes: usize,
    pub data_start: usize,
    pub unsigned: bool,
    pub offsets: Vec<f64>,
    pub scales: Vec<f64>,
    pub gen_scale: f64,
    pub analog_scales: Vec<f64>,
}

struct Meta {
    header: Header,
    parameters: Parameters,
    layout: Layout,
    warnings: Vec<Warning>,
    first_frame: u32,
    point_rate: f64,
    analog_rate: f64,
}

fn warn(w: &mut Vec<Warning>, kind: WarningKind, msg: impl Into<String>) {
    w.push(Warning::new(kind, None, msg));
}

fn differs(a: f64, b: f64) -> bool {
    (a - b).abs() > 1e-6 * a.abs().max(b.abs())
}

impl Meta {
    /// `bytes` holds at least the header and the parameter section; `file_len` is the length
    /// of the whole file.
    fn parse(bytes: &[u8], file_len: usize, _opts: &ReadOptions) -> Result<Meta, Error> {
        if file_len == 0 {
            return Err(Error::Truncated {
                what: "the 512-byte header (the file is empty)".into(),
                offset: 0,
                needed: 512,
                len: 0,
            });
        }
        let (header, parameters, mut w) = sections(bytes, file_len)?;
        let pr = &parameters;
        let scale = point_scale(&header, pr, &mut w);
        let float = scale < 0.0;
        let (npoints, point_rate) = point_counts(&header, pr, &mut w);
        let (nanalog, spf, analog_rate) = analog_counts(&header, pr, point_rate, &mut w);
        let data_start = data_section_start(&header, pr, &mut w)?;
        let (declared, first_frame) = declared_frames(&header, pr);
        let avail_bytes = file_len.saturating_sub(data_start);
        let words = FrameWords {
            npoints,
            nanalog,
            spf,
            word: if float { 4 } else { 2 },
        };
        let frame_bytes = frame_size(&header, words, declared, avail_bytes, data_start, &mut w)?;
        let frames = stored_frames(pr, declared, avail_bytes, frame_bytes, data_start, &mut w);
        let (unsigned, gen_scale, offsets, scales) = analog_scaling(pr, nanalog, &mut w);
        let analog_scales = scales.iter().map(|s| s * gen_scale).collect();
        let layout = Layout {
            proc_: header.processor,
            float,
            scale: scale.abs(),
            scale_signed: scale,
            npoints,
            nanalog,
            spf,
            frames,
            frame_bytes,
            data_start,
            unsigned,
            offsets,
            scales,
            gen_scale,
            analog_scales,
        };
        Ok(Meta {
            header,
            parameters,
            layout,
            warnings: w,
            first_frame,
            point_rate,
            analog_rate,
        })
    }

    fn finish(self, b: Buffers, opts: &ReadOptions) -> Result<C3d, Error> {
        let Meta {
            header,
            parameters,
            layout: l,
            mut warnings,
            first_frame,
            point_rate,
            analog_rate,
        } = self;
        let pr = &parameters;
        let mut labels = pr.strings_continued("POINT", "LABELS");
        labels.truncate(l.npoints);
        labels.iter_mut().for_each(|s| *s = s.trim().to_string());
        labels.resize(l.npoints, String::new());
        duplicate_labels(&labels, "POINT:LABELS", "points", &mut warnings);
        let mut descriptions = pr.strings_continued("POINT", "DESCRIPTIONS");
        descriptions.truncate(l.npoints);
        let stored_units = pr.get("POINT", "UNITS").and_then(|x| x.as_string());
        let units = stored_units.clone().unwrap_or_default();
        let mut to_metres = units_to_metres(&units);
        if let Some(u) = &opts.point_units {
            to_metres =
                Some(units_to_metres(u).ok_or_else(|| Error::UnknownUnitOverride(u.clone()))?);
        } else if l.npoints > 0 && to_metres.is_none() {
            warn(
                &mut warnings,
                WarningKind::Units,
                match &stored_units {
                    None => "POINT:UNITS is absent: unit unknown (state it with ReadOptions::point_units)".to_string(),
                    Some(u) => format!("POINT:UNITS {u:?} is not a known length unit (state it with ReadOptions::point_units)"),
                },
            );
        }
        let points = Points {
            labels,
            descriptions,
            units,
            to_metres,
            rate_hz: point_rate,
            frame_count: l.frames,
            first_frame,
            scale: l.scale_signed,
            xyz: b.xyz,
            residual: b.residual,
            camera_mask: b.camera,
        };
        let mut alabels = pr.strings_continued("ANALOG", "LABELS");
        alabels.truncate(l.nanalog);
        alabels.iter_mut().for_each(|s| *s = s.trim().to_string());
        alabels.resize(l.nanalog, String::new());
        let mut aunits = pr.strings_continued("ANALOG", "UNITS");
        aunits.truncate(l.nanalog);
        aunits.resize(l.nanalog, String::new());
        let mut adesc = pr.strings_continued("ANALOG", "DESCRIPTIONS");
        adesc.truncate(l.nanalog);
        let analogs = Analogs {
            labels: alabels,
            descriptions: adesc,
            units: aunits,
            rate_hz: analog_rate,
            samples_per_frame: l.spf,
            scale: l.scales.clone(),
            offset: l.offsets.clone(),
            gen_scale: l.gen_scale,
            unsigned: l.unsigned,
            data: b.analog,
        };
        let events = read_events(&header, pr, &mut warnings);
        let force_platforms = read_force_platforms(pr, &analogs, &mut warnings);
        if opts.strict
            && let Some(w) = warnings.first()
        {
            return Err(Error::Strict(w.clone()));
        }
        Ok(C3d {
            header,
            parameters,
            points,
            analogs,
            events,
            force_platforms,
            warnings,
            rotations: None,
        })
    }
}

/// The header and the parameter section (walked up to the data section, or the file's end),
/// with the warnings on them.
fn sections(bytes: &[u8], file_len: usize) -> Result<(Header, Parameters, Vec<Warning>), Error> {
    let mut header = Header::parse(bytes)?;
    header.file_size_bytes = file_len;
    let mut w = Vec::new();
    if header.magic_byte != 0x50 {
        w.push(Warning::new(
            WarningKind::Other,
            Some(1),
            format!("header byte 2 is {:#04x}, not 0x50", header.magic_byte),
        ));
    }
    let ps = (usize::from(header.parameter_block) - 1) * 512;
    let ds_header = (usize::from(header.data_start_block).max(1) - 1) * 512;
    let walk_end = if header.data_start_block > 0 && ds_header > ps {
        ds_header
    } else {
        file_len
    };
    let parameters = Parameters::parse(
        bytes,
        ps,
        walk_end.min(bytes.len()),
        header.processor,
        &mut w,
    )?;
    let declared_end =
        ps + 512 * usize::from(header.parameter_section_header.parameter_block_count);
    if parameters.groups.is_empty() {
        warn(
            &mut w,
            WarningKind::MissingParameter,
            "the parameter section holds no group or parameter: the data are described by the header alone",
        );
    } else if declared_end != walk_end && header.data_start_block > 0 && ds_header > ps {
        warn(
            &mut w,
            WarningKind::ParameterSection,
            format!(
                "the parameter header declares {} blocks (ending at byte {declared_end}) but the data section starts at byte {walk_end}",
                header.parameter_section_header.parameter_block_count
            ),
        );
    }
    Ok((header, parameters, w))
}

/// The signed point scale: POINT:SCALE, else the header's; negative for float storage (also
/// when neither is usable).
fn point_scale(header: &Header, pr: &Parameters, w: &mut Vec<Warning>) -> f64 {
    let mut scale = f64::from(header.point_scale);
    match pr.get("POINT", "SCALE").and_then(|x| x.first_f64()) {
        Some(s) if s != 0.0 && s.is_finite() => {
            if differs(s, scale) {
                warn(
                    w,
                    WarningKind::HeaderParameterMismatch,
                    format!(
                        "header point scale {scale} differs from POINT:SCALE {s}; POINT:SCALE is used (with the header scale, integer coordinates would be {:.6} times these)",
                        scale / s
                    ),
                );
            }
            scale = s;
        }
        Some(s) => warn(
            w,
            WarningKind::ParameterType,
            format!("POINT:SCALE is {s}; the header scale {scale} is used"),
        ),
        None => {
            if pr.group("POINT").is_some() || header.point_count > 0 {
                warn(
                    w,
                    WarningKind::MissingParameter,
                    format!("POINT:SCALE is absent; the header scale {scale} is used"),
                );
            }
        }
    }
    if scale == 0.0 || !scale.is_finite() {
        warn(
            w,
            WarningKind::Other,
            format!("point scale {scale} is unusable; float storage assumed"),
        );
        scale = -1.0;
    }
    scale
}

/// `GROUP:USED`: counts are 16-bit in the standard; a larger (float) value is not trusted.
fn count16(pr: &Parameters, group: &str, w: &mut Vec<Warning>) -> Option<u32> {
    let u = pr.get(group, "USED").and_then(|x| x.first_count())?;
    if u > 65535 {
        warn(
            w,
            WarningKind::ParameterType,
            format!("{group}:USED = {u} exceeds 65535; the header count is used"),
        );
        None
    } else {
        Some(u)
    }
}

/// The point count (POINT:USED, else the header's) and rate (POINT:RATE, else the header's).
fn point_counts(header: &Header, pr: &Parameters, w: &mut Vec<Warning>) -> (usize, f64) {
    let mut npoints = usize::from(header.point_count);
    if let Some(u) = count16(pr, "POINT", w) {
        if u as usize != npoints {
            warn(
                w,
                WarningKind::HeaderParameterMismatch,
                format!(
                    "header point count {npoints} differs from POINT:USED {u}; POINT:USED is used"
                ),
            );
        }
        npoints = u as usize;
    }
    let point_rate = match pr.get("POINT", "RATE").and_then(|x| x.first_f64()) {
        Some(r) => {
            if differs(r, f64::from(header.frame_rate)) {
                warn(
                    w,
                    WarningKind::HeaderParameterMismatch,
                    format!(
                        "the header's frame rate {} Hz differs from POINT:RATE {r} Hz; POINT:RATE ({r} Hz) is used",
                        header.frame_rate
                    ),
                );
            }
            r
        }
        None => {
            if pr.group("POINT").is_some() || npoints > 0 {
                warn(
                    w,
                    WarningKind::MissingParameter,
                    format!(
                        "POINT:RATE is absent; the header rate {} Hz is used",
                        header.frame_rate
                    ),
                );
            }
            f64::from(header.frame_rate)
        }
    };
    (npoints, point_rate)
}

/// The analog channel count (ANALOG:USED, else the header's; 0 without samples per frame),
/// samples per frame (the header's, else ANALOG:RATE / POINT:RATE) and rate (ANALOG:RATE,
/// else the point rate × samples per frame).
fn analog_counts(
    header: &Header,
    pr: &Parameters,
    point_rate: f64,
    w: &mut Vec<Warning>,
) -> (usize, usize, f64) {
    let mut nanalog = usize::from(header.analog_channels());
    if let Some(u) = count16(pr, "ANALOG", w) {
        if u as usize != nanalog {
            warn(
                w,
                WarningKind::HeaderParameterMismatch,
                format!(
                    "header analog channels {nanalog} (word 3 / word 10) differ from ANALOG:USED {u}; ANALOG:USED is used"
                ),
            );
        }
        nanalog = u as usize;
    }
    let analog_rate_param = pr.get("ANALOG", "RATE").and_then(|x| x.first_f64());
    let mut spf = usize::from(header.analog_samples_per_frame);
    if let Some(ar) = analog_rate_param
        && point_rate > 0.0
        && ar > 0.0
    {
        let ratio = ar / point_rate;
        let r = ratio.round();
        if spf == 0 && nanalog > 0 && (ratio - r).abs() < 1e-3 && (1.0..65536.0).contains(&r) {
            spf = r as usize;
        } else if nanalog > 0 && (ratio - spf as f64).abs() > 1e-3 {
            warn(
                w,
                WarningKind::HeaderParameterMismatch,
                format!(
                    "ANALOG:RATE {ar} Hz / POINT:RATE {point_rate} Hz = {ratio} differs from the header's {spf} analog samples per frame; the header's {spf} samples per frame are used, so the analog channels are at {} Hz (POINT:RATE × {spf})",
                    point_rate * spf as f64
                ),
            );
        }
    }
    if nanalog > 0 && spf == 0 {
        warn(
            w,
            WarningKind::Other,
            format!("{nanalog} analog channels but 0 samples per frame: analog data ignored"),
        );
        nanalog = 0;
    }
    let analog_rate = analog_rate_param.unwrap_or(point_rate * spf as f64);
    if analog_rate_param.is_none() && nanalog > 0 {
        warn(
            w,
            WarningKind::MissingParameter,
            format!(
                "ANALOG:RATE is absent; the analog rate is the header rate × word 10 = {analog_rate} Hz"
            ),
        );
    }
    (nanalog, spf, analog_rate)
}

/// The data section's first byte: from the header's data start block, else POINT:DATA_START.
fn data_section_start(
    header: &Header,
    pr: &Parameters,
    w: &mut Vec<Warning>,
) -> Result<usize, Error> {
    let ds_param = pr
        .get("POINT", "DATA_START")
        .and_then(|x| x.first_count())
        .map(|b| b as usize);
    let data_start_block = if header.data_start_block > 0 {
        if let Some(b) = ds_param
            && b != usize::from(header.data_start_block)
        {
            warn(
                w,
                WarningKind::HeaderParameterMismatch,
                format!(
                    "header data start block {} differs from POINT:DATA_START {b}; the header is used",
                    header.data_start_block
                ),
            );
        }
        usize::from(header.data_start_block)
    } else {
        match ds_param {
            Some(b) if b > 0 => {
                warn(
                    w,
                    WarningKind::HeaderParameterMismatch,
                    format!("header data start block is 0; POINT:DATA_START {b} is used"),
                );
                b
            }
            _ => {
                return Err(Error::Header {
                    offset: 16,
                    message: "data start block (word 9) is 0 and POINT:DATA_START is missing"
                        .into(),
                });
            }
        }
    };
    Ok((data_start_block - 1) * 512)
}

/// The frame count declared, and the first frame's number: the header's first and last frame,
/// past 65535 frames (the header saturates) TRIAL:ACTUAL_*_FIELD (two words, low first) and
/// POINT:LONG_FRAMES, else POINT:FRAMES.
fn declared_frames(header: &Header, pr: &Parameters) -> (u64, u32) {
    let hf = u32::from(header.first_frame);
    let hl = u32::from(header.last_frame);
    let mut first_frame = hf;
    let mut declared: u64 = if hl >= hf { u64::from(hl - hf) + 1 } else { 0 };
    let pair = |name: &str| -> Option<u32> {
        let v = pr.get("TRIAL", name)?.as_u16s()?;
        match v.len() {
            0 => None,
            1 => Some(u32::from(v[0])),
            _ => Some(u32::from(v[0]) | (u32::from(v[1]) << 16)),
        }
    };
    let saturated = hl == 65535 || declared == 0;
    if saturated
        && let (Some(s), Some(e)) = (pair("ACTUAL_START_FIELD"), pair("ACTUAL_END_FIELD"))
        && e >= s
    {
        let n = u64::from(e - s) + 1;
        if n > declared {
            declared = n;
            first_frame = s;
        }
    }
    if saturated
        && let Some(n) = pr.get("POINT", "LONG_FRAMES").and_then(|x| x.first_f64())
        && n.is_finite()
        && n > declared as f64
        && n < 4.0e9
    {
        declared = n as u64;
    }
    if declared == 0
        && let Some(n) = pr.get("POINT", "FRAMES").and_then(|x| x.first_count())
    {
        declared = u64::from(n);
    }
    (declared, first_frame)
}

/// What a frame holds as the parameters describe it.
#[derive(Debug, Clone, Copy)]
struct FrameWords {
    npoints: usize,
    nanalog: usize,
    /// Analog samples per frame.
    spf: usize,
    /// Bytes per word: 4 (float) or 2 (integer).
    word: usize,
}

/// The bytes of a frame: 4 words per point and one per analog sample, or the header's frame
/// size where only it fits the data section.
fn frame_size(
    header: &Header,
    f: FrameWords,
    declared: u64,
    avail_bytes: usize,
    data_start: usize,
    w: &mut Vec<Warning>,
) -> Result<usize, Error> {
    let frame_words = f
        .npoints
        .checked_mul(4)
        .and_then(|x| x.checked_add(f.nanalog.checked_mul(f.spf)?))
        .ok_or_else(|| Error::Data {
            offset: data_start,
            message: "frame size overflows".into(),
        })?;
    // When the header declares more analog words per frame than the parameters describe
    // (e.g. ANALOG:USED = 0 with analog data present), and only the header's stride fits
    // the data section, keep that stride and skip the undescribed words.
    let fits = |fw: usize| {
        let fb = fw * f.word;
        fb > 0 && declared > 0 && {
            let need = declared as usize * fb;
            avail_bytes >= need && avail_bytes - need < 512.max(fb)
        }
    };
    let header_words = 4 * f.npoints + usize::from(header.analog_measurements_per_frame);
    let frame_words = if header_words > frame_words && !fits(frame_words) && fits(header_words) {
        warn(
            w,
            WarningKind::HeaderParameterMismatch,
            format!(
                "the header's {} analog words per frame exceed the {} described by ANALOG:USED × samples per frame; the header's frame size fits the data section and is used, the undescribed words are skipped",
                header.analog_measurements_per_frame,
                f.nanalog * f.spf
            ),
        );
        header_words
    } else {
        frame_words
    };
    Ok(frame_words * f.word)
}

/// The frames read: those declared, or as many as the data section holds.
fn stored_frames(
    pr: &Parameters,
    declared: u64,
    avail_bytes: usize,
    frame_bytes: usize,
    data_start: usize,
    w: &mut Vec<Warning>,
) -> usize {
    let frames = if let Some(available) = avail_bytes.checked_div(frame_bytes) {
        let available = available as u64;
        if declared > available {
            let partial = avail_bytes % frame_bytes;
            warn(
                w,
                WarningKind::Truncated,
                format!(
                    "{declared} frames declared but the data section (from byte {data_start}) holds only {available}{}; {available} frames read",
                    if partial > 0 {
                        format!(" and a partial frame of {partial} bytes")
                    } else {
                        String::new()
                    }
                ),
            );
            available as usize
        } else {
            let trailing = avail_bytes - declared as usize * frame_bytes;
            if trailing >= 512 {
                warn(
                    w,
                    WarningKind::Truncated,
                    format!("{trailing} bytes after the {declared} declared frames are ignored"),
                );
            }
            declared as usize
        }
    } else {
        // Nothing stored per frame (no points, no analog): the count costs no memory.
        declared.min(u64::from(u32::MAX)) as usize
    };
    if let Some(n) = pr.get("POINT", "FRAMES").and_then(|x| x.first_count())
        && u64::from(n) != declared
        && declared <= 65535
        && frame_bytes > 0
    {
        warn(
            w,
            WarningKind::HeaderParameterMismatch,
            format!("POINT:FRAMES = {n} differs from the header's {declared} frames"),
        );
    }
    frames
}

/// The analog scaling: unsigned storage (ANALOG:FORMAT), ANALOG:GEN_SCALE, and per channel
/// ANALOG:OFFSET (continued in OFFSET2 …; 0 where absent) and ANALOG:SCALE (1 where absent).
fn analog_scaling(
    pr: &Parameters,
    nanalog: usize,
    w: &mut Vec<Warning>,
) -> (bool, f64, Vec<f64>, Vec<f64>) {
    let unsigned = pr
        .get("ANALOG", "FORMAT")
        .and_then(|x| x.as_string())
        .is_some_and(|s| s.trim().eq_ignore_ascii_case("UNSIGNED"));
    let gen_scale = pr
        .get("ANALOG", "GEN_SCALE")
        .and_then(|x| x.first_f64())
        .unwrap_or(1.0);
    let scales = pr.f64s_continued("ANALOG", "SCALE").unwrap_or_default();
    let offset_p = pr.get("ANALOG", "OFFSET");
    if let Some(o) = offset_p
        && matches!(o.data, crate::parameters::ParamData::Float(_))
    {
        warn(
            w,
            WarningKind::ParameterType,
            "ANALOG:OFFSET is stored as float (the standard says int16); its values are used",
        );
    }
    let offsets: Vec<f64> = match offset_p {
        None => {
            if nanalog > 0 {
                warn(
                    w,
                    WarningKind::MissingParameter,
                    "ANALOG:OFFSET is absent; 0 is used",
                );
            }
            Vec::new()
        }
        Some(o) => {
            let mut v: Vec<f64> = Vec::new();
            let mut add = |p: &crate::parameters::Parameter| {
                if unsigned && let Some(u) = p.as_u16s() {
                    v.extend(u.iter().map(|&x| f64::from(x)));
                } else {
                    v.extend(p.as_f64s().unwrap_or_default());
                }
            };
            add(o);
            for k in 2.. {
                match pr.get("ANALOG", &format!("OFFSET{k}")) {
                    Some(p) => add(p),
                    None => break,
                }
            }
            v
        }
    };
    let ch_offsets = (0..nanalog)
        .map(|c| offsets.get(c).copied().unwrap_or(0.0))
        .collect();
    let ch_scales = (0..nanalog)
        .map(|c| scales.get(c).copied().unwrap_or(1.0))
        .collect();
    (unsigned, gen_scale, ch_offsets, ch_scales)
}

/// A warning per non-empty label that several entries of `labels` share, naming them by
/// their 1-based place in the file.
fn duplicate_labels(labels: &[String], parameter: &str, what: &str, w: &mut Vec<Warning>) {
    let mut seen: std::collections::BTreeMap<&str, Vec<usize>> = Default::default();
    for (i, l) in labels.iter().enumerate().filter(|(_, l)| !l.is_empty()) {
        seen.entry(l.as_str()).or_default().push(i + 1);
    }
    for (label, at) in seen.into_iter().filter(|(_, at)| at.len() > 1) {
        let list: Vec<String> = at.iter().map(|i| format!("#{i}")).collect();
        warn(
            w,
            WarningKind::Labels,
            format!(
                "{parameter}: label '{label}' is given to {} {what} ({}, in the file's order, from 1)",
                at.len(),
                list.join(", ")
            ),
        );
    }
}

/// The output arrays, filled chunk by chunk.
struct Buffers {
    xyz: Vec<f64>,
    residual: Vec<f32>,
    camera: Vec<u8>,
    analog: Vec<f64>,
}

trait Word {
    const SIZE: usize;
    fn get(b: &[u8]) -> f64;
    /// Residual word as a signed integer (None = NaN residual).
    fn resid(b: &[u8]) -> Option<i32>;
    fn analog(b: &[u8], unsigned: bool) -> f64;
}

macro_rules! float_word {
    ($name:ident, $conv:expr) => {
        struct $name;
        impl Word for $name {
            const SIZE: usize = 4;
            #[inline(always)]
            fn get(b: &[u8]) -> f64 {
                let f: fn([u8; 4]) -> f32 = $conv;
                f64::from(f([b[0], b[1], b[2], b[3]]))
            }
            #[inline(always)]
            fn resid(b: &[u8]) -> Option<i32> {
                let f: fn([u8; 4]) -> f32 = $conv;
                let r = f([b[0], b[1], b[2], b[3]]);
                if r.is_nan() { None } else { Some(r as i32) }
            }
            #[inline(always)]
            fn analog(b: &[u8], _u: bool) -> f64 {
                Self::get(b)
            }
        }
    };
}
float_word!(FloatLe, f32::from_le_bytes);
float_word!(FloatBe, f32::from_be_bytes);
float_word!(FloatDec, dec_f32);

macro_rules! int_word {
    ($name:ident, $conv:expr) => {
        struct $name;
        impl Word for $name {
            const SIZE: usize = 2;
            #[inline(always)]
            fn get(b: &[u8]) -> f64 {
                let f: fn([u8; 2]) -> i16 = $conv;
                f64::from(f([b[0], b[1]]))
            }
            #[inline(always)]
            fn resid(b: &[u8]) -> Option<i32> {
                let f: fn([u8; 2]) -> i16 = $conv;
                Some(i32::from(f([b[0], b[1]])))
            }
            #[inline(always)]
            fn analog(b: &[u8], u: bool) -> f64 {
                let f: fn([u8; 2]) -> i16 = $conv;
                let v = f([b[0], b[1]]);
                if u { f64::from(v as u16) } else { f64::from(v) }
            }
        }
    };
}
int_word!(IntLe, i16::from_le_bytes);
int_word!(IntBe, i16::from_be_bytes);

impl Buffers {
    /// The arrays of `l`; without `analogs`, no analog samples (none are decoded).
    fn new(l: &Layout, analogs: bool) -> Buffers {
        let n = l.npoints * l.frames;
        Buffers {
            xyz: vec![0.0; 3 * n],
            residual: vec![0.0; n],
            camera: vec![0; n],
            analog: if analogs {
                vec![0.0; l.nanalog * l.spf * l.frames]
            } else {
                Vec::new()
            },
        }
    }

    /// Split the output arrays into `threads` parts of consecutive markers and channels.
    fn parts(&mut self, l: &Layout, threads: usize) -> Vec<Part<'_>> {
        let threads = threads.max(1);
        let nf = l.frames;
        let ns = l.frames * l.spf;
        let mut parts: Vec<Part<'_>> = Vec::with_capacity(threads);
        let (mut xyz, mut res, mut cam, mut ana) = (
            &mut self.xyz[..],
            &mut self.residual[..],
            &mut self.camera[..],
            &mut self.analog[..],
        );
        let (mut m0, mut c0) = (0, 0);
        for t in 0..threads {
            let left = threads - t;
            let m = (l.npoints - m0).div_ceil(left);
            let c = (l.nanalog - c0).div_ceil(left);
            let (x1, x2) = std::mem::take(&mut xyz).split_at_mut(3 * nf * m);
            let (r1, r2) = std::mem::take(&mut res).split_at_mut(nf * m);
            let (k1, k2) = std::mem::take(&mut cam).split_at_mut(nf * m);
            let alen = (ns * c).min(ana.len());
            let (a1, a2) = std::mem::take(&mut ana).split_at_mut(alen);
            parts.push(Part {
                first_marker: m0,
                first_channel: c0,
                xyz: x1,
                res: r1,
                cam: k1,
                analog: a1,
            });
            (xyz, res, cam, ana) = (x2, r2, k2, a2);
            m0 += m;
            c0 += c;
        }
        parts
    }
}

/// Threads for decoding `bytes` of frames.
fn thread_count(bytes: usize) -> usize {
    if bytes >= PARALLEL_BYTES {
        std::thread::available_parallelism().map_or(1, |n| n.get().min(4))
    } else {
        1
    }
}

/// Decode whole frames `frame0..frame0 + chunk.len() / frame_bytes` into one part.
fn decode_chunk(l: &Layout, chunk: &[u8], frame0: usize, p: &mut Part<'_>) {
    match (l.float, l.proc_) {
        (true, Processor::Intel) => decode_part::<FloatLe>(l, chunk, frame0, p),
        (true, Processor::Sgi) => decode_part::<FloatBe>(l, chunk, frame0, p),
        (true, Processor::Dec) => decode_part::<FloatDec>(l, chunk, frame0, p),
        (false, Processor::Sgi) => decode_part::<IntBe>(l, chunk, frame0, p),
        (false, _) => decode_part::<IntLe>(l, chunk, frame0, p),
    }
}

/// Data sections at least this large are decoded by several threads.
const PARALLEL_BYTES: usize = 1 << 20;

/// The output slices of a range of markers and analog channels.
struct Part<'a> {
    first_marker: usize,
    first_channel: usize,
    xyz: &'a mut [f64],
    res: &'a mut [f32],
    cam: &'a mut [u8],
    analog: &'a mut [f64],
}

/// Decode a chunk of whole frames into one part. Marker-outer, frame-inner: every output
/// array is written sequentially while the chunk stays in cache.
fn decode_part<W: Word>(l: &Layout, chunk: &[u8], frame0: usize, p: &mut Part<'_>) {
    let nf = l.frames;
    let fb = l.frame_bytes;
    let k = chunk.len() / fb;
    let scale = if l.float { 1.0 } else { l.scale };
    let rscale = l.scale;
    let rec_len = 4 * W::SIZE;
    let f1 = frame0 + k;
    if nf > 0 {
        let marker_xyz = p.xyz.chunks_exact_mut(3 * nf);
        let marker_res = p.res.chunks_exact_mut(nf);
        let marker_cam = p.cam.chunks_exact_mut(nf);
        for (j, ((xyz, res), cam)) in marker_xyz.zip(marker_res).zip(marker_cam).enumerate() {
            let (xs, rest) = xyz.split_at_mut(nf);
            let (ys, zs) = rest.split_at_mut(nf);
            let off = (p.first_marker + j) * rec_len;
            let it = chunk
                .chunks_exact(fb)
                .zip(&mut xs[frame0..f1])
                .zip(&mut ys[frame0..f1])
                .zip(&mut zs[frame0..f1])
                .zip(&mut res[frame0..f1])
                .zip(&mut cam[frame0..f1]);
            for (((((frame, x), y), z), r), c) in it {
                let rec = &frame[off..off + rec_len];
                match W::resid(&rec[3 * W::SIZE..]) {
                    Some(w) if w >= 0 => {
                        *x = W::get(rec) * scale;
                        *y = W::get(&rec[W::SIZE..]) * scale;
                        *z = W::get(&rec[2 * W::SIZE..]) * scale;
                        *r = (f64::from(w & 0xFF) * rscale) as f32;
                        *c = ((w >> 8) & 0x7F) as u8;
                    }
                    _ => {
                        *x = f64::NAN;
                        *y = f64::NAN;
                        *z = f64::NAN;
                        *r = -1.0;
                        *c = 0;
                    }
                }
            }
        }
    }
    let na = l.nanalog;
    let spf = l.spf;
    let ns = nf * spf;
    if na == 0 || ns == 0 {
        return;
    }
    let abase = l.npoints * rec_len;
    for (j, out) in p.analog.chunks_exact_mut(ns).enumerate() {
        let ch = p.first_channel + j;
        let (off, sc) = (l.offsets[ch], l.analog_scales[ch]);
        let out = &mut out[frame0 * spf..f1 * spf];
        for (frame, o) in chunk.chunks_exact(fb).zip(out.chunks_exact_mut(spf)) {
            let words = &frame[abase..];
            for (s, v) in o.iter_mut().enumerate() {
                let at = (s * na + ch) * W::SIZE;
                *v = (W::analog(&words[at..at + W::SIZE], l.unsigned) - off) * sc;
            }
        }
    }
}
