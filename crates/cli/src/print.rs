//! What the commands print: the output buffer, JSON safe for a terminal, one-line errors,
//! warnings and notes as the library typed them, and the progress bars.

use std::path::{Path, PathBuf};

/// What a command returns: every library error converted into one [`armdyn::Error`] at `?`.
pub(crate) type Result<T = ()> = std::result::Result<T, armdyn::Error>;

/// Writes the command's output; a closed pipe (`armdyn c3d F | head`) is not an error.
///
/// Console text (`escape` true) may hold user-provided text (ids, labels, paths) with control
/// characters: they are escaped line by line ([`armdyn::input::escape_control`]). JSON output
/// (`escape` false) is written as it is: [`to_json`] escaped its strings already, as JSON.
pub(crate) fn emit(text: &str, escape: bool) {
    use std::io::Write;
    let mut stdout = std::io::stdout().lock();
    let text: String = if escape {
        text.split_inclusive('\n')
            .map(|l| match l.strip_suffix('\n') {
                Some(body) => armdyn::input::escape_control(body) + "\n",
                None => armdyn::input::escape_control(l),
            })
            .collect()
    } else {
        text.to_string()
    };
    let _ = stdout
        .write_all(text.as_bytes())
        .and_then(|()| stdout.flush());
}

/// serde_json's pretty printer, with every control character left in a string (DEL and the
/// C1 controls U+0080–U+009F, which JSON allows raw) written as a `\uXXXX` escape too: the
/// output is JSON that parses to the same text and is safe to print on a terminal.
pub(crate) struct ControlEscaping<'a>(serde_json::ser::PrettyFormatter<'a>);

impl serde_json::ser::Formatter for ControlEscaping<'_> {
    fn write_string_fragment<W: ?Sized + std::io::Write>(
        &mut self,
        writer: &mut W,
        fragment: &str,
    ) -> std::io::Result<()> {
        let mut start = 0;
        for (i, c) in fragment.char_indices() {
            if c.is_control() {
                writer.write_all(&fragment.as_bytes()[start..i])?;
                write!(writer, "\\u{:04x}", c as u32)?;
                start = i + c.len_utf8();
            }
        }
        writer.write_all(&fragment.as_bytes()[start..])
    }
    fn begin_array<W: ?Sized + std::io::Write>(&mut self, w: &mut W) -> std::io::Result<()> {
        self.0.begin_array(w)
    }
    fn end_array<W: ?Sized + std::io::Write>(&mut self, w: &mut W) -> std::io::Result<()> {
        self.0.end_array(w)
    }
    fn begin_array_value<W: ?Sized + std::io::Write>(
        &mut self,
        w: &mut W,
        first: bool,
    ) -> std::io::Result<()> {
        self.0.begin_array_value(w, first)
    }
    fn end_array_value<W: ?Sized + std::io::Write>(&mut self, w: &mut W) -> std::io::Result<()> {
        self.0.end_array_value(w)
    }
    fn begin_object<W: ?Sized + std::io::Write>(&mut self, w: &mut W) -> std::io::Result<()> {
        self.0.begin_object(w)
    }
    fn end_object<W: ?Sized + std::io::Write>(&mut self, w: &mut W) -> std::io::Result<()> {
        self.0.end_object(w)
    }
    fn begin_object_key<W: ?Sized + std::io::Write>(
        &mut self,
        w: &mut W,
        first: bool,
    ) -> std::io::Result<()> {
        self.0.begin_object_key(w, first)
    }
    fn begin_object_value<W: ?Sized + std::io::Write>(&mut self, w: &mut W) -> std::io::Result<()> {
        self.0.begin_object_value(w)
    }
    fn end_object_value<W: ?Sized + std::io::Write>(&mut self, w: &mut W) -> std::io::Result<()> {
        self.0.end_object_value(w)
    }
}

/// `value` as pretty-printed JSON for the terminal (see [`ControlEscaping`]).
pub(crate) fn to_json<T: serde::Serialize + ?Sized>(value: &T) -> Result<String> {
    let mut buf = Vec::new();
    let mut ser = serde_json::Serializer::with_formatter(
        &mut buf,
        ControlEscaping(serde_json::ser::PrettyFormatter::new()),
    );
    let internal = |e: &dyn std::fmt::Display| {
        armdyn::Error::new(armdyn::ErrorKind::Internal, format!("JSON output: {e}"))
    };
    value.serialize(&mut ser).map_err(|e| internal(&e))?;
    String::from_utf8(buf).map_err(|e| internal(&e))
}

/// A trial's Monte Carlo bands on the terminal: the files, and the dominant source per joint.
pub(crate) fn print_uncertainty(
    out: &mut String,
    t: &Path,
    s: &armdyn::analyze::uncertainty::UncertaintySummary,
    files: &[PathBuf],
) {
    for w in &s.warnings {
        print_warning(w);
    }
    out.push_str(&format!(
        "{}: {} Monte Carlo draws (seed {}, {} per source alone) -> {}\n",
        t.display(),
        s.draws,
        s.seed,
        s.decomposition_draws,
        files
            .iter()
            .map(|f| f.display().to_string())
            .collect::<Vec<_>>()
            .join(", ")
    ));
    for j in &s.joints {
        out.push_str(&format!(
            "  {} {}: moment spread dominated by {} ({:.3} N·m of {:.3} N·m overall), force by {}\n",
            j.side,
            j.joint,
            j.dominant_moment,
            j.moment_sd_nm
                .get(&j.dominant_moment)
                .copied()
                .unwrap_or(f64::NAN),
            j.moment_sd_all_nm,
            j.dominant_force
        ));
    }
}

/// `--verbose`: the static window, its most moving marker, and each segment's calibrated
/// markers with their calibration residual.
pub(crate) fn print_calibration(out: &mut String, model: &armdyn::analyze::SubjectModel) {
    let w = &model.static_window;
    let still = w
        .movement
        .iter()
        .max_by(|a, b| a.rms_mm.total_cmp(&b.rms_mm))
        .map_or(String::new(), |m| {
            format!("; most moving marker {} ({:.1} mm RMS)", m.marker, m.rms_mm)
        });
    let choice = format!("{:?}", w.choice).to_lowercase();
    outln!(out, "static: {} of {} ({choice}){still}", w.frames, w.file);
    let labels = &model.subject.labels;
    for r in &model.residuals {
        let markers: Vec<String> = r
            .markers
            .iter()
            .map(|m| match labels.get(m) {
                Some(l) => format!("{m} ('{l}')"),
                None => m.clone(),
            })
            .collect();
        outln!(
            out,
            "  {}: calibrated with {} (residual {:.2} mm)",
            r.segment,
            markers.join(", "),
            r.mean_residual_mm
        );
    }
}

/// `--verbose`: each segment's tracking markers and residuals in one trial.
pub(crate) fn print_segments(out: &mut String, s: &armdyn::analyze::TrialSummary) {
    for q in &s.segments {
        outln!(
            out,
            "  {}: tracked with {} in {} of {} frames (residual mean {:.2} mm, max {:.2} mm)",
            q.segment,
            q.markers.join(", "),
            q.tracked_frames,
            s.frames,
            q.mean_residual_mm,
            q.max_residual_mm
        );
    }
}

/// One analysed trial's line, then its own warnings (the subject's, printed once above, are
/// left out by their scope).
pub(crate) fn print_trial(
    out: &mut String,
    what: &str,
    s: &armdyn::analyze::TrialSummary,
    dir: &Path,
) {
    outln!(
        out,
        "{what}: {} frames ({}–{}) at {} Hz -> {}",
        s.frames,
        s.first_frame,
        s.last_frame,
        armdyn::kinematics::markers::rate_text(s.rate_hz),
        dir.join(format!("{}.csv", s.trial)).display()
    );
    for w in s
        .warnings
        .iter()
        .filter(|w| w.scope == armdyn::warning::Scope::Trial)
    {
        print_warning(w);
    }
}

/// A warning on stderr, once, with the file it concerns (the message names the side,
/// segment, markers, frames and times where they apply), as `warning:` or `note:` as the
/// library typed it ([`armdyn::warning::Severity`]).
pub(crate) fn print_warning(w: &armdyn::warning::Warning) {
    let text = match &w.file {
        Some(f) if !w.message.contains(f.as_str()) => format!("{f}: {}", w.message),
        _ => w.message.clone(),
    };
    eprintln!("{}: {}", w.severity, armdyn::input::escape_control(&text));
}

/// A warning line on stderr, its control characters escaped (a NUL or a newline in a subject
/// id, an escape sequence in a label), as the errors are.
pub(crate) fn warn(text: &str) {
    eprintln!("warning: {}", armdyn::input::escape_control(text));
}

/// The error of a batch in which some trials failed (one line naming each).
pub(crate) fn fail_if_any(failed: &[String], total: usize) -> Result<()> {
    if failed.is_empty() {
        return Ok(());
    }
    Err(armdyn::Error::new(
        armdyn::ErrorKind::Analysis,
        format!(
            "{} of {total} trials failed: {}",
            failed.len(),
            failed.join("; ")
        ),
    ))
}

/// A progress bar on a terminal (stderr), hidden when piped.
pub(crate) fn progress_bar(what: &'static str) -> indicatif::ProgressBar {
    use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
    use std::io::IsTerminal;
    if !std::io::stderr().is_terminal() {
        return ProgressBar::hidden();
    }
    let b = ProgressBar::with_draw_target(None, ProgressDrawTarget::stderr());
    b.set_style(
        ProgressStyle::with_template(&format!("{{bar:30}} {{pos}}/{{len}} {what} {{elapsed}}"))
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    b
}

/// The bar's style while the permutation tests run: relabelling evaluations (each
/// relabelling twice: the maximum, then the clusters), the time spent and the time left.
pub(crate) fn relabelings_style() -> indicatif::ProgressStyle {
    indicatif::ProgressStyle::with_template(
        "{bar:25} {human_pos}/{human_len} relabellings {elapsed}, ~{eta} left",
    )
    .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar())
}
