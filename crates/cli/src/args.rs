//! The command line: commands, their arguments, and the value parsers clap applies to them.

use clap::{Parser, Subcommand};
use std::path::PathBuf;

#[derive(Parser)]
#[command(
    name = "armdyn",
    version,
    disable_help_subcommand = true,
    about = "Upper-extremity inverse dynamics: net wrist, elbow and shoulder loads in anatomical axes"
)]
pub(crate) struct Cli {
    #[command(subcommand)]
    pub(crate) command: Command,
}

// Parsed once per run: the size of the largest variant does not matter.
#[allow(clippy::large_enum_variant)]
#[derive(Subcommand)]
pub(crate) enum Command {
    /// Simulate prescribed arm movements (default: the original study's shoulder flexion at internal
    /// rotation 0–50° of a 30 kg, 1.35 m boy) and write simulation.csv, figure3.svg, figure4.svg.
    Simulate {
        /// Simulation configuration (TOML; see the armdyn::simulate docs). Default: the original study's.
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
        /// Virtual-lab configuration (TOML; see the armdyn::synth docs). Default: the original study's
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
        /// The static calibration trial (not given when the subject file has [poses] or
        /// [plug_in_gait], whose trials pose the segments themselves, or [model], an OpenSim
        /// model whose chain tracks the trials' markers).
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

/// Command-line settings that override the subject file's `[processing]`.
pub(crate) struct Overrides {
    pub(crate) load_axes: Option<armdyn::subject::LoadAxes>,
    /// `--normalise`: turns `[processing] normalise` on.
    pub(crate) normalise: bool,
    /// `--power`: turns `[processing] power` on.
    pub(crate) power: bool,
    pub(crate) units: Option<String>,
    pub(crate) static_frames: Option<armdyn::analyze::Crop>,
    /// Print the markers and residuals per segment.
    pub(crate) verbose: bool,
    /// Write the trial pages (`<trial>.html`).
    pub(crate) report: bool,
    /// `--uncertainty N`: Monte Carlo draws per trial.
    pub(crate) uncertainty: Option<usize>,
    /// `--uncertainty-seed`.
    pub(crate) uncertainty_seed: Option<u64>,
}

/// `--preset`: a supported preset (plug-in-gait-upper is refused with its reason).
pub(crate) fn parse_preset(s: &str) -> Result<armdyn::subject::presets::Preset, String> {
    s.parse()
}

/// `--sex`: male or female.
pub(crate) fn parse_sex(s: &str) -> Result<armdyn_bsp::Sex, String> {
    s.parse().map_err(|e: armdyn_bsp::BspError| e.to_string())
}

/// `--table`: a body segment parameter table.
pub(crate) fn parse_table(s: &str) -> Result<armdyn_bsp::Table, String> {
    s.parse().map_err(|e: armdyn_bsp::BspError| e.to_string())
}

/// A joint-angle sequence in capitals (`ZXY`, `Y-X-Y`), by the library's rule (lowercase is
/// refused: extrinsic in other tools).
pub(crate) fn parse_sequence(s: &str) -> Result<armdyn::rotation::Sequence, String> {
    s.parse()
        .map_err(|e: armdyn::rotation::SequenceParseError| e.to_string())
}

/// `--load-axes`: distal, proximal, jcs or jcs-projection.
pub(crate) fn parse_load_axes(s: &str) -> Result<armdyn::subject::LoadAxes, String> {
    s.parse()
}

/// `--units`: mm, cm or m.
pub(crate) fn parse_units(s: &str) -> Result<String, String> {
    match armdyn_c3d::units_to_metres(s) {
        Some(_) => Ok(s.to_string()),
        None => Err(format!("'{s}' is not a length unit (mm, cm or m)")),
    }
}

/// `--frames` / `--static-frames`: FIRST:LAST.
pub(crate) fn parse_frames(s: &str) -> Result<armdyn::analyze::Crop, String> {
    armdyn::analyze::Crop::parse(s, false)
}

/// `--time`: T0:T1 in seconds.
pub(crate) fn parse_time(s: &str) -> Result<armdyn::analyze::Crop, String> {
    armdyn::analyze::Crop::parse(s, true)
}
