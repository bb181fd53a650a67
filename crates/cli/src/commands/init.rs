//! `armdyn init`: a first subject file.

use crate::print::*;
use std::path::Path;

/// `armdyn init`: the proposed subject file on stdout or into `file` (never replacing a file
/// or the static trial), how it decided in the file's head, warnings on stderr.
pub(crate) fn init(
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
        return Err(armdyn::Error::new(
            armdyn::ErrorKind::Config,
            format!(
                "the proposed subject file is written, but analyze refuses it as it stands: {e}"
            ),
        ));
    }
    Ok(())
}
