//! `armdyn synth`: the virtual lab.

use crate::print::Result;
use std::path::{Path, PathBuf};

pub(crate) fn synth(config: Option<&Path>, dir: &Path, out: &mut String) -> Result<()> {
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
