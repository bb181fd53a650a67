//! The `armdyn` command-line tool: a thin layer over the `armdyn` library (SPEC §8).
//!
//! Exit status: 0 on success, 1 on a user error (one line naming file, item and frame),
//! 2 on bad usage (clap).
//!
//! The doc comments of the command and argument types are clap's `--help` text, written for a
//! terminal (`[processing]`, `<trial>.csv`), not rustdoc markup.
#![allow(rustdoc::broken_intra_doc_links, rustdoc::invalid_html_tags)]

use anyhow::{Context, Result};
use clap::{Parser, Subcommand};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "armdyn",
    version,
    disable_help_subcommand = true,
    about = "Upper-extremity inverse dynamics: net wrist, elbow and shoulder loads in anatomical axes"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

// Parsed once per run: the size of the largest variant does not matter.
#[allow(clippy::large_enum_variant)]
#[derive(Subcommand)]
enum Command {
    /// Simulate prescribed arm movements (default: the seed's shoulder flexion at internal
    /// rotation 0–50° of a 30 kg, 1.35 m boy) and write simulation.csv, figure3.svg, figure4.svg.
    Simulate {
        /// Simulation configuration (TOML; see the armdyn::simulate docs). Default: the seed.
        #[arg(long)]
        config: Option<PathBuf>,
        /// Internal rotations in degrees, comma-separated (overrides the configuration).
        // allow_hyphen_values: `-50,-10` is one value (allow_negative_numbers takes only a
        // value that is a number as a whole, and `-50,-10` is split after parsing).
        #[arg(long, value_delimiter = ',', allow_hyphen_values = true)]
        iro: Option<Vec<f64>>,
        /// Output directory (created if needed).
        #[arg(long)]
        out: PathBuf,
    },
    /// Print the body segment parameters of a subject.
    Bsp {
        /// Body mass, kg.
        #[arg(long, allow_negative_numbers = true)]
        mass: f64,
        /// Stature, m.
        #[arg(long, allow_negative_numbers = true)]
        height: f64,
        /// male or female.
        #[arg(long, value_parser = parse_sex)]
        sex: armdyn_bsp::Sex,
        /// de-leva (default), zatsiorsky-seluyanov, zatsiorsky-seluyanov-scaled, dumas-2007, dempster,
        /// dempster-plug-in-gait.
        #[arg(long, default_value = "de-leva", value_parser = parse_table)]
        table: armdyn_bsp::Table,
        /// Print JSON instead of a table.
        #[arg(long)]
        json: bool,
    },
    /// The virtual lab: write static and dynamic C3D trials of a virtual subject, its
    /// subject.toml and the true angles and loads (truth.csv).
    Synth {
        /// Output directory (created if needed).
        #[arg(long)]
        out: PathBuf,
        /// Virtual-lab configuration (TOML; see the armdyn::synth docs). Default: the seed's
        /// child flexing the right shoulder with the robot's sensor at the hand.
        #[arg(long)]
        config: Option<PathBuf>,
    },
    /// Analyse measured trials: angles and net joint loads per trial (<trial>.csv, .sto, .json,
    /// and the quick-look page <trial>.html).
    Analyze {
        /// The subject file (its keys: docs/conventions.md §9 in the repository).
        #[arg(long, required_unless_present = "study")]
        subject: Option<PathBuf>,
        /// The static calibration trial (not needed when the subject file has [poses]: the
        /// trials' C3D ROTATION segment poses are used instead of markers).
        #[arg(long = "static")]
        static_trial: Option<PathBuf>,
        /// Dynamic trials.
        #[arg(required_unless_present = "study")]
        trials: Vec<PathBuf>,
        /// Instead of one subject: every trial of every subject of a study file, in parallel,
        /// into OUT/<subject id>/ (processing options come from each subject file; the study
        /// file's `uncertainty` draws, or else each subject file's [uncertainty] draws, give
        /// every trial its Monte Carlo bands, <trial>_mc.csv and _mc.json).
        #[arg(long, conflicts_with_all = ["subject", "static_trial", "trials", "units", "load_axes", "normalise", "power", "static_frames", "frames", "time", "uncertainty", "uncertainty_seed"])]
        study: Option<PathBuf>,
        /// Output directory (created if needed).
        #[arg(long)]
        out: PathBuf,
        /// Shoulder angle sequence (default ZXY; ISB YXY available; any of the 12).
        #[arg(long, default_value = "ZXY", value_parser = parse_sequence)]
        shoulder_sequence: armdyn::rotation::Sequence,
        /// Elbow angle sequence.
        #[arg(long, default_value = "ZXY", value_parser = parse_sequence)]
        elbow_sequence: armdyn::rotation::Sequence,
        /// Wrist angle sequence.
        #[arg(long, default_value = "ZXY", value_parser = parse_sequence)]
        wrist_sequence: armdyn::rotation::Sequence,
        /// Sternoclavicular angle sequence.
        #[arg(long, default_value = "YXZ", value_parser = parse_sequence)]
        sc_sequence: armdyn::rotation::Sequence,
        /// Marker unit (mm, cm, m) for files whose POINT:UNITS is missing or unknown; overrides
        /// the subject file's [processing] point_units.
        #[arg(long, value_parser = parse_units)]
        units: Option<String>,
        /// Axes of the fe/aa/rot load components: distal (default), proximal, jcs
        /// (Grood–Suntay decomposition) or jcs-projection (projections on each joint's rotation
        /// axes: OpenSim's generalized forces, negated); overrides [processing] load_axes.
        #[arg(long, value_parser = parse_load_axes)]
        load_axes: Option<armdyn::subject::LoadAxes>,
        /// Also write the loads in % body weight (forces, _pctBW) and % body weight × height
        /// (moments, _pctBWh); as [processing] normalise = true.
        #[arg(long)]
        normalise: bool,
        /// Also write the net joint power per joint (_power_net_W); as [processing] power = true.
        #[arg(long)]
        power: bool,
        /// The static pose from these frames of the static trial, FIRST:LAST as the file
        /// counts them (default: its stillest window, [static] window_s).
        #[arg(long, value_parser = parse_frames)]
        static_frames: Option<armdyn::analyze::Crop>,
        /// Analyse only these frames of each trial, FIRST:LAST as the file counts them;
        /// time_s stays the time of the uncropped file.
        #[arg(long, value_parser = parse_frames, conflicts_with = "time")]
        frames: Option<armdyn::analyze::Crop>,
        /// Analyse only the frames in T0:T1 seconds of each trial, on the file's own clock (the
        /// outputs' time_s: a TRC file's Time, a C3D file's (frame − 1) / rate).
        #[arg(long, value_parser = parse_time)]
        time: Option<armdyn::analyze::Crop>,
        /// Also print the static window, and per segment the markers that calibrated and
        /// tracked it with their residuals.
        #[arg(long, short)]
        verbose: bool,
        /// Do not write the trial pages (<trial>.html: curves, the marked warnings, the 3-D
        /// view and the methods, one self-contained file per trial).
        #[arg(long)]
        no_report: bool,
        /// Also run N Monte Carlo draws per trial (BSP table, joint centres, marker noise,
        /// cutoff) and write <trial>_mc.csv (each load column's _mc_mean, _mc_lo, _mc_hi: the
        /// mean and 2.5 / 97.5 % bounds) and <trial>_mc.json (which source dominates per
        /// joint); overrides [uncertainty] draws.
        #[arg(long, value_name = "N")]
        uncertainty: Option<usize>,
        /// The Monte Carlo seed (default [uncertainty] seed, 1): the same seed, the same bands.
        #[arg(long, value_name = "SEED")]
        uncertainty_seed: Option<u64>,
    },
    /// A group study: analyse every trial of a study file (groups of subjects), compare the
    /// groups with SPM and write the curves, statistics, figures and report.html. With
    /// `uncertainty = N` in the study file the comparison is repeated per Monte Carlo draw of
    /// the inputs (BSP table, joint centres, marker noise, cutoff), and the report says how
    /// often each significant cluster survives.
    Study {
        /// The study file (TOML; see the armdyn_study docs).
        file: PathBuf,
        /// Output directory (default: the study file's `out`).
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// The whole method with no input files: a built-in synthetic cohort (4 healthy children,
    /// 4 with internal-rotation coping), analysed and compared, with how robust the
    /// comparison is to the BSP table and to 10 Monte Carlo draws; writes DIR/report.html.
    Demo {
        /// Output directory (created if needed).
        #[arg(long)]
        out: PathBuf,
    },
    /// Propose a subject file from a static trial: recognises the marker set (or Theia3D
    /// poses), proposes the [labels] map, the sides, gravity, the static window and any
    /// force-sensor channels, checks the proposal as `analyze` will, and writes an annotated
    /// subject file (every key with its meaning, unit and default) to stdout or --out.
    /// How it decided is in the file's head; warnings go to stderr. Exit status 1 when
    /// `analyze` would refuse the file as it stands (the draft is still written).
    Init {
        /// The static trial (C3D or TRC; a Theia3D C3D with ROTATION poses and no markers).
        #[arg(long = "static")]
        static_trial: PathBuf,
        /// isb-clusters or theia3d (default: the one that fits the file).
        #[arg(long, value_parser = parse_preset)]
        preset: Option<armdyn::subject::presets::Preset>,
        /// Body mass, kg (else the file asks for it).
        #[arg(long, allow_negative_numbers = true)]
        mass: Option<f64>,
        /// Stature, m.
        #[arg(long, allow_negative_numbers = true)]
        height: Option<f64>,
        /// male or female.
        #[arg(long, value_parser = parse_sex)]
        sex: Option<armdyn_bsp::Sex>,
        /// The static pose from these frames, FIRST:LAST as the file counts them (written as
        /// [static] frames).
        #[arg(long, value_parser = parse_frames)]
        static_frames: Option<armdyn::analyze::Crop>,
        /// Write the subject file here instead of stdout (an existing file is never replaced).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Marker unit (mm, cm, m) for a file whose own unit is missing or unknown (written as
        /// [processing] point_units).
        #[arg(long, value_parser = parse_units)]
        units: Option<String>,
        /// Probing trials, one landmark touched by a digitising probe in each (repeatable, or
        /// several after one --probing): the probe is recognised from its markers, each
        /// trial's landmark from its file name (checked against the probed point's position),
        /// and the [probing] table is proposed; a trial that cannot be assigned is listed.
        #[arg(long, value_name = "TRIAL", num_args = 1..)]
        probing: Vec<PathBuf>,
        /// A TOML file whose [marker_set] table (a subject file's, or that table alone) names
        /// the lab's labels and their roles (landmark, tracking marker, or both); searched
        /// before the built-in sets (`armdyn help subject`).
        #[arg(long, value_name = "FILE")]
        marker_set: Option<PathBuf>,
    },
    /// Help: `armdyn help subject` prints every key of the subject file (type, unit, default,
    /// meaning); `armdyn help COMMAND` a command's options.
    Help {
        /// `subject`, or a command.
        topic: Option<String>,
    },
    /// Show what a C3D file holds: header, parameters, points, analogs, force plates, events,
    /// warnings (for a `.trc` file: its rate, frames, markers and units).
    C3d {
        /// The C3D file (or a TRC file).
        file: PathBuf,
        /// Print JSON (the field names of the reference oracle) instead of a summary.
        #[arg(long)]
        json: bool,
        /// Refuse recoverable oddities instead of warning about them.
        #[arg(long)]
        strict: bool,
        /// The point units when POINT:UNITS is missing or unknown (mm, cm, m).
        #[arg(long, value_parser = parse_units)]
        units: Option<String>,
    },
}

/// `writeln!` into the output buffer (formatting into a String cannot fail).
macro_rules! outln {
    ($out:expr, $($arg:tt)*) => {{ use std::fmt::Write as _; let _ = writeln!($out, $($arg)*); }};
}
/// `write!` into the output buffer.
macro_rules! outp {
    ($out:expr, $($arg:tt)*) => {{ use std::fmt::Write as _; let _ = write!($out, $($arg)*); }};
}

/// Writes the command's output; a closed pipe (`armdyn c3d F | head`) is not an error.
///
/// Console text (`escape` true) may hold user-provided text (ids, labels, paths) with control
/// characters: they are escaped line by line ([`armdyn::input::escape_control`]). JSON output
/// (`escape` false) is written as it is: [`to_json`] escaped its strings already, as JSON.
fn emit(text: &str, escape: bool) {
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
struct ControlEscaping<'a>(serde_json::ser::PrettyFormatter<'a>);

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
fn to_json<T: serde::Serialize + ?Sized>(value: &T) -> Result<String> {
    let mut buf = Vec::new();
    let mut ser = serde_json::Serializer::with_formatter(
        &mut buf,
        ControlEscaping(serde_json::ser::PrettyFormatter::new()),
    );
    value.serialize(&mut ser)?;
    Ok(String::from_utf8(buf)?)
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    // JSON on stdout is escaped as JSON (to_json), not as console text.
    let json = matches!(
        cli.command,
        Command::C3d { json: true, .. } | Command::Bsp { json: true, .. }
    );
    let mut out = String::new();
    let result = run(cli, &mut out);
    emit(&out, !json);
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            // One line, control characters of user-provided text escaped (a NUL in an id, an
            // escape sequence in a label).
            eprintln!(
                "armdyn: error: {}",
                armdyn::input::escape_control(&one_line(&e))
            );
            ExitCode::from(1)
        }
    }
}

/// The error and its causes on one line, skipping a cause whose text the message before it
/// already contains (library errors often embed their source).
fn one_line(e: &anyhow::Error) -> String {
    let mut line = String::new();
    for cause in e.chain() {
        let text = cause.to_string();
        if !line.contains(&text) {
            if !line.is_empty() {
                line.push_str(": ");
            }
            line.push_str(&text);
        }
    }
    line.replace('\n', " ")
}

fn run(cli: Cli, out: &mut String) -> Result<()> {
    match cli.command {
        Command::Help { topic } => help(topic.as_deref(), out),
        Command::Simulate {
            config,
            iro,
            out: dir,
        } => simulate(config.as_deref(), iro, &dir, out),
        Command::Bsp {
            mass,
            height,
            sex,
            table,
            json,
        } => bsp(mass, height, sex, table, json, out),
        Command::Synth { out: dir, config } => synth(config.as_deref(), &dir, out),
        Command::Study { file, out: dir } => study(&file, dir.as_deref(), out),
        Command::Demo { out: dir } => demo(&dir, out),
        Command::Analyze {
            subject,
            static_trial,
            trials,
            study,
            out: dir,
            shoulder_sequence,
            elbow_sequence,
            wrist_sequence,
            sc_sequence,
            units,
            load_axes,
            normalise,
            power,
            static_frames,
            frames,
            time,
            verbose,
            no_report,
            uncertainty,
            uncertainty_seed,
        } => {
            let sequences = armdyn::analyze::AngleSequences {
                sc: sc_sequence,
                shoulder: shoulder_sequence,
                elbow: elbow_sequence,
                wrist: wrist_sequence,
            };
            match (study, subject, static_trial) {
                (Some(file), _, _) => analyze_study(&file, &dir, &sequences, !no_report, out),
                (None, Some(subject), static_trial) => analyze(
                    &subject,
                    static_trial.as_deref(),
                    &trials,
                    &dir,
                    &armdyn::analyze::TrialOptions {
                        sequences,
                        crop: frames.or(time),
                        // The trial page's 3-D view is drawn from the poses.
                        keep_poses: !no_report,
                    },
                    Overrides {
                        load_axes,
                        normalise,
                        power,
                        units,
                        static_frames,
                        verbose,
                        report: !no_report,
                        uncertainty,
                        uncertainty_seed,
                    },
                    out,
                ),
                // clap requires them without --study.
                _ => anyhow::bail!("--subject is required without --study"),
            }
        }
        Command::C3d {
            file,
            json,
            strict,
            units,
        } => c3d(&file, json, strict, units, out),
        Command::Init {
            static_trial,
            preset,
            mass,
            height,
            sex,
            static_frames,
            out: file,
            units,
            probing,
            marker_set,
        } => init(
            armdyn::subject::init::InitOptions {
                static_trial,
                preset,
                mass_kg: mass,
                height_m: height,
                sex,
                static_frames: match static_frames {
                    Some(armdyn::analyze::Crop::Frames { first, last }) => Some([first, last]),
                    _ => None,
                },
                subject_path: file.clone(),
                units,
                probing,
                marker_set,
            },
            file.as_deref(),
            out,
        ),
    }
}

/// `armdyn help [TOPIC]`.
fn help(topic: Option<&str>, out: &mut String) -> Result<()> {
    use clap::CommandFactory;
    let mut cli = Cli::command();
    match topic {
        Some("subject") => out.push_str(&armdyn::subject::reference::markdown()),
        None => out.push_str(&cli.render_long_help().to_string()),
        Some(name) => match cli.find_subcommand_mut(name) {
            Some(c) => out.push_str(&c.render_long_help().to_string()),
            None => anyhow::bail!(
                "no help on '{name}': try `armdyn help subject` or a command ({})",
                Cli::command()
                    .get_subcommands()
                    .map(|c| c.get_name().to_string())
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
        },
    }
    Ok(())
}

fn simulate(
    config: Option<&Path>,
    iro: Option<Vec<f64>>,
    dir: &Path,
    out: &mut String,
) -> Result<()> {
    use armdyn::simulate::{SimulationConfig, SimulationOutputs};
    let paths = SimulationOutputs::in_dir(dir);
    let planned = [
        paths.csv.clone(),
        paths.figure3.clone(),
        paths.figure4.clone(),
    ];
    // Before anything is read or written: no output replaces the configuration.
    let inputs: Vec<PathBuf> = config.into_iter().map(Path::to_path_buf).collect();
    armdyn::output::refuse_inputs_as_outputs(&inputs, &planned)?;
    let (mut cfg, file) = match config {
        Some(p) => (SimulationConfig::read(p)?, p.to_path_buf()),
        None => (
            SimulationConfig::default(),
            PathBuf::from("<built-in default>"),
        ),
    };
    if let Some(iro) = iro {
        cfg.iro_deg = iro;
    }
    let sim = armdyn::simulate::run(&cfg, &file)?;
    // The three files together, or none (a fresh folder moved into place).
    let stage = armdyn::output::StagingDir::new(dir)?;
    let staged = SimulationOutputs::in_dir(stage.path());
    sim.write_csv(&staged.csv)
        .with_context(|| format!("{}: cannot write", paths.csv.display()))?;
    armdyn_study::plot::simulation::figure3(&sim, &staged.figure3)?;
    armdyn_study::plot::simulation::figure4(&sim, &staged.figure4)?;
    stage.commit()?;
    let s = &cfg.subject;
    outln!(
        out,
        "armdyn simulate: subject {} ({} kg, {} m, {}), BSP table {}, {} arm, {} runs × {} frames at {} Hz",
        s.id,
        s.mass_kg,
        s.height_m,
        s.sex,
        sim.bsp.table,
        if cfg.side == armdyn::model::Side::Right {
            "right"
        } else {
            "left"
        },
        sim.runs.len(),
        sim.runs.first().map_or(0, |r| r.trajectory.time_s.len()),
        cfg.sample_rate_hz
    );
    for w in &sim.bsp.warnings {
        warn(w);
    }
    outln!(
        out,
        "\nShoulder net force, peaks over the movement (humeral axes):"
    );
    outp!(out, "{}", sim.peak_table());
    outln!(
        out,
        "\nwrote {}, {}, {}",
        paths.csv.display(),
        paths.figure3.display(),
        paths.figure4.display()
    );
    Ok(())
}

fn bsp(
    mass: f64,
    height: f64,
    sex: armdyn_bsp::Sex,
    table: armdyn_bsp::Table,
    json: bool,
    out: &mut String,
) -> Result<()> {
    use armdyn_bsp::{Anthropometry, SegmentLengths};
    let who = Anthropometry {
        mass_kg: mass,
        height_m: height,
        sex,
    };
    let lengths = SegmentLengths::from_stature(height, sex).context("--height")?;
    let bsp = armdyn_bsp::body_segment_parameters(table, &who, &lengths).with_context(|| {
        format!(
            "table {table} for {} kg, {} m, {sex}",
            armdyn_bsp::value_text(mass),
            armdyn_bsp::value_text(height)
        )
    })?;
    if json {
        outln!(out, "{}", to_json(&bsp)?);
    } else {
        outp!(out, "{}", armdyn_bsp::render_table(&bsp));
    }
    Ok(())
}

fn c3d(
    file: &Path,
    json: bool,
    strict: bool,
    units: Option<String>,
    out: &mut String,
) -> Result<()> {
    if file
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("trc"))
    {
        return trc(file, json, strict, units.as_deref(), out);
    }
    let opts = armdyn_c3d::ReadOptions {
        strict,
        point_units: units,
    };
    let c3d = armdyn_c3d::read_file(file, &opts)?;
    let summary = c3d.summary();
    if json {
        outln!(out, "{}", to_json(&summary)?);
    } else {
        outln!(out, "{}", file.display());
        outp!(out, "{summary}");
    }
    Ok(())
}

/// `armdyn c3d` on a TRC file: what it holds, as for a C3D (rate, frames, markers, units).
fn trc(file: &Path, json: bool, strict: bool, units: Option<&str>, out: &mut String) -> Result<()> {
    use armdyn::input::escape_control;
    let (m, stored) = armdyn::kinematics::markers::MarkerData::read_trc(file, units)?;
    if strict && let Some(w) = m.warnings.first() {
        anyhow::bail!("{}: strict mode: {}", file.display(), escape_control(w));
    }
    let tl = m.timeline();
    let frames = tl.frames;
    if json {
        let summary = serde_json::json!({
            "format": "trc",
            "file": file.display().to_string(),
            "rate_hz": m.rate_hz,
            "frames": frames,
            "first_frame": m.first_frame,
            "duration_s": frames.saturating_sub(1) as f64 / m.rate_hz,
            "units": stored,
            "markers": m.labels,
            "warnings": m.warnings,
        });
        outln!(out, "{}", to_json(&summary)?);
        return Ok(());
    }
    outln!(out, "{}", file.display());
    outln!(
        out,
        "TRC file (not a C3D): point data only, no analog channels"
    );
    outln!(
        out,
        "points: {} markers at {} Hz, {frames} frames{}; units {}",
        m.labels.len(),
        tl.rate_text(),
        if frames > 0 {
            let s = tl.span(0, frames - 1);
            format!(
                ", numbered {}–{} ({:.3}–{:.3} s)",
                s.first, s.last, s.start_s, s.end_s
            )
        } else {
            String::new()
        },
        if stored.is_empty() {
            "not stated".to_string()
        } else {
            format!("'{}'", escape_control(&stored))
        }
    );
    let labels: Vec<String> = m.labels.iter().map(|l| escape_control(l)).collect();
    outln!(out, "labels: {}", labels.join(", "));
    if !m.warnings.is_empty() {
        outln!(out, "warnings:");
        for w in &m.warnings {
            outln!(out, "  {}", escape_control(w));
        }
    }
    Ok(())
}

fn synth(config: Option<&Path>, dir: &Path, out: &mut String) -> Result<()> {
    use armdyn::synth::SynthConfig;
    // Before anything is read or written: no output replaces the configuration.
    armdyn::output::refuse_inputs_as_outputs(
        &config
            .into_iter()
            .map(Path::to_path_buf)
            .collect::<Vec<_>>(),
        &armdyn::synth::SynthOutputs::in_dir(dir).all(),
    )?;
    let (cfg, file) = match config {
        Some(p) => (SynthConfig::read(p)?, p.to_path_buf()),
        None => (SynthConfig::default(), PathBuf::from("<built-in default>")),
    };
    let o = armdyn::synth::run(&cfg, &file, dir)?;
    outln!(
        out,
        "armdyn synth: virtual subject {} ({} kg, {} m), {} arm, IRO {}°, noise {} mm\nwrote {}, {}, {}, {}",
        cfg.subject.id,
        cfg.subject.mass_kg,
        cfg.subject.height_m,
        if cfg.side == armdyn::model::Side::Right {
            "right"
        } else {
            "left"
        },
        cfg.iro_deg,
        cfg.marker_noise_mm,
        o.static_c3d.display(),
        o.dynamic_c3d.display(),
        o.subject_toml.display(),
        o.truth_csv.display()
    );
    Ok(())
}

/// Command-line settings that override the subject file's `[processing]`.
struct Overrides {
    load_axes: Option<armdyn::subject::LoadAxes>,
    /// `--normalise`: turns `[processing] normalise` on.
    normalise: bool,
    /// `--power`: turns `[processing] power` on.
    power: bool,
    units: Option<String>,
    static_frames: Option<armdyn::analyze::Crop>,
    /// Print the markers and residuals per segment.
    verbose: bool,
    /// Write the trial pages (`<trial>.html`).
    report: bool,
    /// `--uncertainty N`: Monte Carlo draws per trial.
    uncertainty: Option<usize>,
    /// `--uncertainty-seed`.
    uncertainty_seed: Option<u64>,
}

/// `--preset`: a supported preset (plug-in-gait-upper is refused with its reason).
fn parse_preset(s: &str) -> Result<armdyn::subject::presets::Preset, String> {
    s.parse()
}

/// `armdyn init`: the proposed subject file on stdout or into `file` (never replacing a file
/// or the static trial), how it decided in the file's head, warnings on stderr.
fn init(
    opts: armdyn::subject::init::InitOptions,
    file: Option<&Path>,
    out: &mut String,
) -> Result<()> {
    if let Some(f) = file {
        armdyn::subject::init::check_out(&opts, f)?;
    }
    let p = match armdyn::subject::init::propose(&opts) {
        Ok(p) => p,
        Err(e) => {
            // A refused proposal still writes its draft, the open questions as FILL_IN lines.
            if let Some(d) = e.draft() {
                match file {
                    Some(f) => {
                        d.write_new(f)?;
                        eprintln!("wrote the draft {}", f.display());
                    }
                    None => out.push_str(&d.render()),
                }
                for w in &d.warnings {
                    print_warning(w);
                }
            }
            return Err(e.into());
        }
    };
    match file {
        Some(f) => {
            p.write_new(f)?;
            eprintln!("wrote {}", f.display());
        }
        None => out.push_str(&p.render()),
    }
    for w in &p.warnings {
        print_warning(w);
    }
    let missing = p.missing_body();
    if !missing.is_empty() {
        let body = missing
            .iter()
            .any(|k| ["mass_kg", "height_m", "sex"].contains(k));
        eprintln!(
            "armdyn init: fill in {} (the FILL_IN lines){}",
            missing.join(", "),
            if body {
                ", or give --mass, --height and --sex"
            } else {
                ""
            }
        );
    }
    if let Err(e) = &p.check {
        anyhow::bail!(
            "the proposed subject file is written, but analyze refuses it as it stands: {e}"
        );
    }
    Ok(())
}

/// `--sex`: male or female.
fn parse_sex(s: &str) -> Result<armdyn_bsp::Sex, String> {
    s.parse().map_err(|e: armdyn_bsp::BspError| e.to_string())
}

/// `--table`: a body segment parameter table.
fn parse_table(s: &str) -> Result<armdyn_bsp::Table, String> {
    s.parse().map_err(|e: armdyn_bsp::BspError| e.to_string())
}

/// A joint-angle sequence in capitals (`ZXY`, `Y-X-Y`), by the library's rule (lowercase is
/// refused: extrinsic in other tools).
fn parse_sequence(s: &str) -> Result<armdyn::rotation::Sequence, String> {
    s.parse()
        .map_err(|e: armdyn::rotation::SequenceParseError| e.to_string())
}

/// `--load-axes`: distal, proximal, jcs or jcs-projection.
fn parse_load_axes(s: &str) -> Result<armdyn::subject::LoadAxes, String> {
    s.parse()
}

/// `--units`: mm, cm or m.
fn parse_units(s: &str) -> Result<String, String> {
    match armdyn_c3d::units_to_metres(s) {
        Some(_) => Ok(s.to_string()),
        None => Err(format!("'{s}' is not a length unit (mm, cm or m)")),
    }
}

/// `--frames` / `--static-frames`: FIRST:LAST.
fn parse_frames(s: &str) -> Result<armdyn::analyze::Crop, String> {
    armdyn::analyze::Crop::parse(s, false)
}

/// `--time`: T0:T1 in seconds.
fn parse_time(s: &str) -> Result<armdyn::analyze::Crop, String> {
    armdyn::analyze::Crop::parse(s, true)
}

fn analyze(
    subject_path: &Path,
    static_trial: Option<&Path>,
    trials: &[PathBuf],
    dir: &Path,
    options: &armdyn::analyze::TrialOptions,
    overrides: Overrides,
    out: &mut String,
) -> Result<()> {
    use armdyn::analyze::run::{AnalysisRequest, ArgNames, Bands, TrialInput, TrialSource};
    use rayon::prelude::*;
    let Overrides {
        load_axes,
        normalise,
        power,
        units,
        static_frames,
        verbose,
        report,
        uncertainty,
        uncertainty_seed,
    } = overrides;
    let subject = armdyn::subject::SubjectFile::read(subject_path)?;
    let mut request = AnalysisRequest::new(subject, subject_path, ArgNames::CLI);
    request.static_trial = static_trial.map(TrialSource::File);
    request.static_frames = static_frames;
    request.trials = trials.iter().map(|t| TrialInput::file(t)).collect();
    request.options = *options;
    request.overrides = armdyn::analyze::run::Overrides {
        load_axes,
        normalise,
        power,
        point_units: units,
    };
    request.bands = Bands::Override {
        draws: uncertainty,
        seed: uncertainty_seed,
    };
    let analysis = request.validate()?;
    analysis.check_outputs(dir, report, &[])?;
    let model = analysis.model()?;
    if verbose {
        print_calibration(out, &model);
    }
    std::fs::create_dir_all(dir)
        .with_context(|| format!("{}: cannot create directory", dir.display()))?;
    let bar = if trials.len() > 1 {
        progress_bar("trials")
    } else {
        indicatif::ProgressBar::hidden()
    };
    bar.set_length(trials.len() as u64);
    let page: Option<armdyn::analyze::run::Page> = report.then_some(armdyn_study::trial_page::page);
    let results: Vec<_> = (0..analysis.len())
        .into_par_iter()
        .map(|i| {
            let r = analysis
                .run_trial(&model, i)
                .and_then(|run| run.write(&model, dir, page));
            bar.inc(1);
            r
        })
        .collect();
    bar.finish_and_clear();
    for w in &model.warnings {
        print_warning(w);
    }
    let mut failed = Vec::new();
    for (t, r) in trials.iter().zip(&results) {
        match r {
            Ok(w) => {
                print_trial(
                    out,
                    &t.display().to_string(),
                    &w.summary,
                    dir,
                    model.warnings.len(),
                );
                if verbose {
                    print_segments(out, &w.summary);
                }
                if let Some((s, files)) = &w.bands {
                    print_uncertainty(out, t, s, files);
                }
            }
            Err(e) => failed.push(e.to_string()),
        }
    }
    fail_if_any(&failed, results.len())
}

/// A trial's Monte Carlo bands on the terminal: the files, and the dominant source per joint.
fn print_uncertainty(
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
fn print_calibration(out: &mut String, model: &armdyn::analyze::SubjectModel) {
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
fn print_segments(out: &mut String, s: &armdyn::analyze::TrialSummary) {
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

/// One analysed trial's line, then its own warnings (the first `skip` are the subject's
/// calibration warnings, printed once above).
fn print_trial(
    out: &mut String,
    what: &str,
    s: &armdyn::analyze::TrialSummary,
    dir: &Path,
    skip: usize,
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
    for w in s.warnings.iter().skip(skip) {
        print_warning(w);
    }
}

/// A warning on stderr, once, with the file it concerns (the message names the side,
/// segment, markers, frames and times where they apply), as `warning:` or `note:` as the
/// library typed it ([`armdyn::warning::Severity`]).
fn print_warning(w: &armdyn::warning::Warning) {
    let text = match &w.file {
        Some(f) if !w.message.contains(f.as_str()) => format!("{f}: {}", w.message),
        _ => w.message.clone(),
    };
    eprintln!("{}: {}", w.severity, armdyn::input::escape_control(&text));
}

/// A warning line on stderr, its control characters escaped (a NUL or a newline in a subject
/// id, an escape sequence in a label), as the errors are.
fn warn(text: &str) {
    eprintln!("warning: {}", armdyn::input::escape_control(text));
}

/// The error of a batch in which some trials failed (one line naming each).
fn fail_if_any(failed: &[String], total: usize) -> Result<()> {
    if failed.is_empty() {
        return Ok(());
    }
    anyhow::bail!(
        "{} of {total} trials failed: {}",
        failed.len(),
        failed.join("; ")
    )
}

/// `analyze --study`: every trial of every subject of a study file.
fn analyze_study(
    file: &Path,
    dir: &Path,
    sequences: &armdyn::analyze::AngleSequences,
    pages: bool,
    out: &mut String,
) -> Result<()> {
    let bar = progress_bar("trials");
    // Workers report out of order: the bar only moves forward.
    let shown = std::sync::atomic::AtomicUsize::new(0);
    let r = armdyn_study::analyze_study_trials(file, dir, sequences, pages, &|done, total| {
        bar.set_length(total as u64);
        let before = shown.fetch_max(done, std::sync::atomic::Ordering::Relaxed);
        bar.set_position(before.max(done) as u64);
    })?;
    bar.finish_and_clear();
    for w in &r.warnings {
        warn(w);
    }
    let mut failed = Vec::new();
    for o in &r.outcomes {
        match &o.result {
            Ok(s) => {
                let what = format!("{} {}", o.subject, o.trial.display());
                print_trial(out, &what, s, &o.out_dir, o.calibration_warnings);
                if let Some((s, files)) = &o.uncertainty {
                    print_uncertainty(out, &o.trial, s, files);
                }
            }
            Err(e) => failed.push(e.to_string()),
        }
    }
    fail_if_any(&failed, r.outcomes.len())
}

/// A progress bar on a terminal (stderr), hidden when piped.
fn progress_bar(what: &'static str) -> indicatif::ProgressBar {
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
fn relabelings_style() -> indicatif::ProgressStyle {
    indicatif::ProgressStyle::with_template(
        "{bar:25} {human_pos}/{human_len} relabellings {elapsed}, ~{eta} left",
    )
    .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar())
}

fn study(file: &Path, dir: Option<&Path>, out: &mut String) -> Result<()> {
    use std::sync::atomic::{AtomicU64, Ordering};
    let bar = progress_bar("trials");
    let trials = |done: usize, total: usize| {
        bar.set_length(total as u64);
        bar.set_position(done as u64);
    };
    // Then the permutation tests' relabellings (minutes with max_permutations = 10^7 and
    // 15 subjects per group), on the same bar, with the time left.
    let (work, done) = (AtomicU64::new(0), AtomicU64::new(0));
    let relabelings = |more_total: u64, more_done: u64| {
        let total = work.fetch_add(more_total, Ordering::Relaxed) + more_total;
        let now = done.fetch_add(more_done, Ordering::Relaxed) + more_done;
        if more_total > 0 && now == 0 {
            bar.set_style(relabelings_style());
        }
        bar.set_length(total);
        bar.set_position(now);
    };
    // Before anything is written: no output of the study replaces one of its inputs.
    let spec = armdyn_study::StudyFile::read(file)?;
    let out_dir = dir.map_or_else(
        || armdyn_study::StudyFile::resolve(file, &spec.out),
        Path::to_path_buf,
    );
    let inputs = spec.inputs(file);
    armdyn::output::refuse_inputs_as_outputs(
        &inputs,
        &armdyn_study::report::planned_outputs(&out_dir),
    )?;
    armdyn::input::refuse_special_files(&inputs, "input")?;
    let result = armdyn_study::run_study_with(
        file,
        &out_dir,
        &armdyn_study::Progress {
            trials: &trials,
            relabelings: &relabelings,
        },
    )?;
    bar.finish_and_clear();
    for w in &result.warnings {
        warn(w);
    }
    outln!(
        out,
        "armdyn study: {} — {} subjects in {} groups",
        result.title,
        result.subjects.len(),
        result.groups.len()
    );
    outln!(
        out,
        "wrote {} files; open {}",
        result.files.len(),
        result.report.display()
    );
    Ok(())
}

fn demo(dir: &Path, out: &mut String) -> Result<()> {
    let bar = progress_bar("trials");
    let progress = |done: usize, total: usize| {
        bar.set_length(total as u64);
        bar.set_position(done as u64);
    };
    let summary = armdyn_study::demo_with_progress(dir, &progress)?;
    bar.finish_and_clear();
    outln!(out, "{}", summary.summary());
    outln!(out, "open {}", summary.report.display());
    Ok(())
}
