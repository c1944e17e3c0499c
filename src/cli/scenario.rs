//! `cotransport scenario`: list the built-in scenarios, print one as TOML to start from, or
//! print every key with its default.

use cotransport::sim::scenario::{self, BUILTIN};

/// What to do.
#[derive(clap::Subcommand)]
pub enum ScenarioCommand {
    /// List the built-in scenarios.
    List,
    /// Print a built-in scenario's TOML (with its comments) to start a file from.
    Show {
        /// The scenario's name.
        name: String,
    },
    /// Print every key of a scenario file with what a file that leaves it out gets (required,
    /// its default, or derived from the team) and its unit.
    Keys,
}

/// Runs the subcommand. `Ok(true)` on success.
pub fn run(command: &ScenarioCommand) -> Result<bool, String> {
    match command {
        ScenarioCommand::List => {
            for (name, _) in BUILTIN {
                let s = scenario::Scenario::builtin(name).map_err(|e| e.to_string())?;
                super::emit(&format!("{name:28} {}", s.description))?;
            }
        }
        ScenarioCommand::Show { name } => {
            let text = scenario::builtin_text(name).map_err(|e| e.to_string())?;
            super::emit(text.trim_end())?;
        }
        ScenarioCommand::Keys => {
            let text = scenario::Scenario::keys_reference().map_err(|e| e.to_string())?;
            super::emit(text.trim_end())?;
        }
    }
    Ok(true)
}
