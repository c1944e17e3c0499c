//! `cotransport export-mjcf`: a scenario as a MuJoCo scene, to open in MuJoCo's viewer.

use std::path::PathBuf;

use cotransport::sim::{Scenario, mjcf, scenario};

/// Options of `cotransport export-mjcf`.
#[derive(clap::Args)]
pub struct ExportMjcfArgs {
    /// A built-in scenario or a scenario TOML file.
    #[arg(default_value = scenario::DEFAULT)]
    pub scenario: String,
    /// Output file (default: standard output).
    #[arg(long)]
    pub out: Option<PathBuf>,
}

/// Writes the scene. `Ok(true)` on success.
pub fn run(args: &ExportMjcfArgs) -> Result<bool, String> {
    let scenario = Scenario::load(&args.scenario).map_err(|e| e.to_string())?;
    let xml = mjcf::scene(&scenario).map_err(|e| e.to_string())?;
    match &args.out {
        Some(path) => cotransport::alloc::files::write_atomic(path, xml.as_bytes())
            .map_err(|e| format!("--out: {e}"))?,
        None => super::emit(xml.trim_end())?,
    }
    Ok(true)
}
