//! `armdyn simulate`.

use crate::print::*;
use std::path::{Path, PathBuf};

pub(crate) fn simulate(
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
    sim.write_csv(&staged.csv).map_err(|e| {
        armdyn::Error::from(e)
            .context(format!("{}: cannot write", paths.csv.display()))
            .in_file(&paths.csv)
    })?;
    armdyn_report::plot::simulation::figure3(&sim, &staged.figure3)?;
    armdyn_report::plot::simulation::figure4(&sim, &staged.figure4)?;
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
