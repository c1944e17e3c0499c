//! `cotransport run`: one mission end to end, its files, and a short summary table.

use std::path::PathBuf;
use std::time::{Duration, Instant};

use comfy_table::Table;
use cotransport::sim::{self, Scenario, Summary, scenario};
use indicatif::{ProgressBar, ProgressStyle};

/// Options of `cotransport run`.
#[derive(clap::Args)]
pub struct RunArgs {
    /// A built-in scenario (paper-hexarotor, paper-tug, tug-detumble, paper-hexarotor-equal-share)
    /// or a scenario TOML file.
    #[arg(default_value = scenario::DEFAULT)]
    pub scenario: String,
    /// Output folder (default: runs/<scenario name>).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
    /// The physics: `rigid` (ours), `mujoco-actuated` (MuJoCo flying the scene's actuators on the
    /// commands) or `mujoco` (MuJoCo pushed by each vehicle's wrench); the MuJoCo plants need a
    /// build with `--features mujoco`.
    #[arg(long, default_value = "rigid", value_parser = ["rigid", "mujoco-actuated", "mujoco"])]
    pub plant: String,
}

/// The progress bar appears only once a run has taken this long.
const SHOW_AFTER: Duration = Duration::from_millis(500);

/// Runs the mission, writes its files, prints the summary. `Ok(true)` when it ran.
pub fn run(args: &RunArgs) -> Result<bool, String> {
    let scenario = Scenario::load(&args.scenario).map_err(|e| e.to_string())?;
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("runs").join(&scenario.name));
    let start = Instant::now();
    let mut bar: Option<ProgressBar> = None;
    let quiet = args.quiet;
    let mut progress = |done: usize, total: usize| {
        if quiet || !done.is_multiple_of(50) {
            return;
        }
        if bar.is_none() && start.elapsed() >= SHOW_AFTER {
            let b = ProgressBar::new(total as u64);
            b.set_style(
                ProgressStyle::with_template("{bar:40} {pos}/{len} ticks, {eta} left")
                    .unwrap_or_else(|_| ProgressStyle::default_bar()),
            );
            bar = Some(b);
        }
        if let Some(b) = &bar {
            b.set_position(done as u64);
        }
    };
    let result = match args.plant.as_str() {
        "mujoco" | "mujoco-actuated" => run_on_mujoco(&scenario, &args.plant, &out, &mut progress),
        _ => sim::run(&scenario, Some(&out), &mut progress),
    };
    if let Some(b) = bar {
        b.finish_and_clear();
    }
    let run = result.map_err(|e| e.to_string())?;
    super::emit(&table(&run.summary, &run.timing))?;
    super::emit(&format!(
        "wrote {} files to {}",
        run.files.len(),
        out.display()
    ))?;
    Ok(true)
}

#[cfg(feature = "mujoco")]
fn run_on_mujoco(
    scenario: &Scenario,
    plant: &str,
    out: &std::path::Path,
    progress: &mut dyn FnMut(usize, usize),
) -> Result<sim::Run, sim::SimError> {
    use cotransport::mujoco::{Drive, MujocoPlant};
    let drive = if plant == "mujoco" {
        Drive::Wrenches
    } else {
        Drive::Actuators
    };
    let factory = MujocoPlant::factory(scenario, drive);
    sim::run_on(scenario, Some(&factory), Some(out), progress)
}

#[cfg(not(feature = "mujoco"))]
fn run_on_mujoco(
    _: &Scenario,
    plant: &str,
    _: &std::path::Path,
    _: &mut dyn FnMut(usize, usize),
) -> Result<sim::Run, sim::SimError> {
    Err(sim::SimError::invalid(
        "--plant",
        format!("{plant} needs a build with --features mujoco (after scripts/setup-mujoco.sh)"),
    ))
}

fn table(s: &Summary, timing: &sim::Timing) -> String {
    let mut t = Table::new();
    t.load_style(comfy_table::presets::UTF8_FULL_CONDENSED);
    t.set_header(vec![
        "phase",
        "from [s]",
        "RMS |p−p_d| [m]",
        "final [m]",
        "RMS |e_R| [rad]",
        "final [rad]",
    ]);
    for p in &s.phases {
        t.add_row(vec![
            p.label.clone(),
            format!("{:.1}", p.from),
            format!("{:.4}", p.position_rms),
            format!("{:.4}", p.position_final),
            format!("{:.4}", p.attitude_rms),
            format!("{:.4}", p.attitude_final),
        ]);
    }
    let mass: Vec<String> = s
        .team_estimate
        .iter()
        .take(1)
        .map(|(_, e, truth)| format!("Σ m̂_i = {e:.3} kg (truth {truth:.3} kg)"))
        .collect();
    let load = s
        .hover_load
        .map(|l| format!("\nhover load (team oracle, weakest phase): {l:.2}"))
        .unwrap_or_default();
    let e = &s.excitation;
    let excitation = if e.parameters_moved && e.points_moved {
        String::new()
    } else {
        format!("\nestimates: {}", e.note)
    };
    format!(
        "{} on the {} plant, {} allocator, sharing {}, feedback {}: {} s in {:.3} s wall ({:.0}× real time)\n{t}\n{}{load}{excitation}\nsaturation: {}",
        s.scenario,
        s.plant,
        s.allocator,
        if s.needs_communication {
            format!("{} (needs communication)", s.sharing)
        } else {
            s.sharing.clone()
        },
        s.feedback,
        s.duration,
        timing.wall,
        timing.real_time_factor,
        mass.join(""),
        s.saturation.verdict
    )
}
