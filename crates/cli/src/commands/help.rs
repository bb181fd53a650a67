//! `armdyn help [TOPIC]`.

use crate::args::*;
use crate::print::Result;

/// `armdyn help [TOPIC]`.
pub(crate) fn help(topic: Option<&str>, out: &mut String) -> Result<()> {
    use clap::CommandFactory;
    let mut cli = Cli::command();
    match topic {
        Some("subject") => out.push_str(&armdyn::subject::reference::markdown()),
        None => out.push_str(&cli.render_long_help().to_string()),
        Some(name) => match cli.find_subcommand_mut(name) {
            Some(c) => out.push_str(&c.render_long_help().to_string()),
            None => {
                return Err(armdyn::Error::new(
                    armdyn::ErrorKind::Config,
                    format!(
                        "no help on '{name}': try `armdyn help subject` or a command ({})",
                        Cli::command()
                            .get_subcommands()
                            .map(|c| c.get_name().to_string())
                            .collect::<Vec<_>>()
                            .join(", ")
                    ),
                ));
            }
        },
    }
    Ok(())
}
