//! `cotransport sweep`: a Monte-Carlo sweep on every core (or one shard of it), resumable;
//! `cotransport sweep merge` joins shard folders; `cotransport sweep show` prints a built-in;
//! `cotransport sweep scenario` prints the scenario of one run.

use std::path::PathBuf;

use cotransport::sweep::{self, Options, Shard, Sweep};
use indicatif::{ProgressBar, ProgressStyle};

/// Options of `cotransport sweep`.
#[derive(clap::Args)]
#[command(args_conflicts_with_subcommands = true, subcommand_negates_reqs = true)]
pub struct SweepArgs {
    /// `merge`, `show` or `scenario`; without one, runs the sweep.
    #[command(subcommand)]
    pub command: Option<SweepCommand>,
    /// A built-in sweep (paper-hexarotor-losses, random-missions) or a sweep TOML file.
    #[arg(required = true)]
    pub sweep: Option<String>,
    /// Output folder (default: runs/sweep-<name>). Rows already in its journal are not run
    /// again, so an interrupted sweep resumes where it stopped.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Worker threads (default: one per core).
    #[arg(long)]
    pub jobs: Option<usize>,
    /// Only shard K of N (1-based): the runs with index mod N = K − 1.
    #[arg(long, value_name = "K/N")]
    pub shard: Option<String>,
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
}

/// The subcommands of `cotransport sweep`.
#[derive(clap::Subcommand)]
pub enum SweepCommand {
    /// Join shard folders of one sweep into one table; refuses folders of different sweeps,
    /// overlapping runs and missing runs.
    Merge {
        /// The shard folders.
        #[arg(required = true)]
        dirs: Vec<PathBuf>,
        /// Output folder.
        #[arg(long)]
        out: PathBuf,
    },
    /// Print a built-in sweep's TOML (with its comments) to start a file from.
    Show {
        /// The sweep's name.
        name: String,
    },
    /// Print the scenario one run of a sweep flies, as TOML (`cotransport run` flies it again).
    Scenario {
        /// A built-in sweep or a sweep TOML file.
        sweep: String,
        /// The run's index (the table's `run` column).
        run: usize,
    },
}

/// Runs the subcommand. `Ok(true)` when the sweep (or merge) completed, whatever its runs did.
pub fn run(args: &SweepArgs) -> Result<bool, String> {
    match &args.command {
        Some(SweepCommand::Merge { dirs, out }) => {
            let report = sweep::merge(dirs, out).map_err(|e| e.to_string())?;
            finish(out, &report)
        }
        Some(SweepCommand::Show { name }) => {
            let text = sweep::builtin::text(name).ok_or_else(|| {
                format!(
                    "sweep: no built-in {name:?} (one of {})",
                    sweep::builtin::NAMES.join(", ")
                )
            })?;
            super::emit(text.trim_end())?;
            Ok(true)
        }
        Some(SweepCommand::Scenario { sweep, run }) => {
            let sweep = Sweep::load(sweep).map_err(|e| e.to_string())?;
            if *run >= sweep.len() {
                return Err(format!(
                    "run: {run} is out of range: the sweep has runs 0 to {}",
                    sweep.len().saturating_sub(1)
                ));
            }
            let scenario = sweep.scenario(*run).map_err(|e| e.to_string())?;
            let text = scenario.to_toml().map_err(|e| e.to_string())?;
            super::emit(&format!(
                "# Run {run} of sweep {} ({}); fly it again with `cotransport run FILE`.\n{}",
                sweep.name(),
                sweep.hash(),
                text.trim_end()
            ))?;
            Ok(true)
        }
        None => run_sweep(args),
    }
}

fn run_sweep(args: &SweepArgs) -> Result<bool, String> {
    let spec = args.sweep.as_deref().unwrap_or_default();
    let sweep = Sweep::load(spec).map_err(|e| e.to_string())?;
    let shard = args
        .shard
        .as_deref()
        .map(Shard::parse)
        .transpose()
        .map_err(|e| e.to_string())?;
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("runs").join(format!("sweep-{}", sweep.name())));
    let options = Options {
        jobs: args.jobs,
        shard,
    };
    let bar = if args.quiet {
        ProgressBar::hidden()
    } else {
        let b = ProgressBar::new(0);
        b.set_style(
            ProgressStyle::with_template("{bar:40} {pos}/{len} runs, {per_sec}, {eta} left")
                .unwrap_or_else(|_| ProgressStyle::default_bar()),
        );
        b
    };
    let progress = |done: usize, total: usize| {
        bar.set_length(total as u64);
        bar.set_position(done as u64);
    };
    let result = sweep::execute(&sweep, &out, &options, &progress);
    bar.finish_and_clear();
    let report = result.map_err(|e| e.to_string())?;
    if report.resumed > 0 {
        super::emit(&format!(
            "resumed: {} runs were already in {}",
            report.resumed,
            out.join(sweep::journal::FILE).display()
        ))?;
    }
    finish(&out, &report)
}

fn finish(out: &std::path::Path, report: &sweep::Report) -> Result<bool, String> {
    let md = std::fs::read_to_string(out.join("summary.md"))
        .map_err(|e| format!("{}: {e}", out.join("summary.md").display()))?;
    super::emit(md.trim_end())?;
    let c = &report.counts;
    super::emit(&format!(
        "\n{} runs: {} held, {} lost, {} diverged, {} refused; wrote {} files to {}",
        c.runs,
        c.held,
        c.lost,
        c.diverged,
        c.refused,
        report.files.len(),
        out.display()
    ))?;
    Ok(true)
}
