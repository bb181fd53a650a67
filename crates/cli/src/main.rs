//! The `armdyn` command-line tool: a thin layer over the `armdyn` library (docs/conventions.md
//! §8). [`args`] holds the commands and their arguments, [`commands`] one module per command
//! (each a loop over the library), [`print`] what they print.
//!
//! Exit status: 0 on success, 1 on a user error (one line naming file, item and frame),
//! 2 on bad usage (clap).
//!
//! The doc comments of the command and argument types are clap's `--help` text, written for a
//! terminal (`[processing]`, `<trial>.csv`), not rustdoc markup.
#![allow(rustdoc::broken_intra_doc_links, rustdoc::invalid_html_tags)]

use clap::Parser;
use std::process::ExitCode;

/// `writeln!` into the output buffer (formatting into a String cannot fail).
macro_rules! outln {
    ($out:expr, $($arg:tt)*) => {{ use std::fmt::Write as _; let _ = writeln!($out, $($arg)*); }};
}
/// `write!` into the output buffer.
macro_rules! outp {
    ($out:expr, $($arg:tt)*) => {{ use std::fmt::Write as _; let _ = write!($out, $($arg)*); }};
}

mod args;
mod commands;
mod print;

use args::{Cli, Command, Overrides};
use commands::*;
use print::{Result, emit};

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
            // The library's one line (every error is an `armdyn::Error` here), control
            // characters of user-provided text escaped (a NUL in an id, an escape sequence in
            // a label).
            eprintln!(
                "armdyn: error: {}",
                armdyn::input::escape_control(&e.to_string())
            );
            ExitCode::from(1)
        }
    }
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
                _ => Err(armdyn::Error::new(
                    armdyn::ErrorKind::Config,
                    "--subject is required without --study",
                )),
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
