//! The `cotransport` command-line tool.

mod cli;

use std::process::ExitCode;

use clap::{Parser, Subcommand};

/// Decentralized adaptive cooperative transport of unknown payloads.
#[derive(Parser)]
#[command(version, about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Check numerically the properties the stability proof relies on (M positive definite,
    /// Ṁ − 2C skew, regressor and Newton–Euler consistency) on the paper's payload and on random
    /// consistent bodies, and show that the paper's printed M and C violate them.
    Verify(cli::verify::VerifyArgs),
    /// Allocate a desired wrench to a vehicle's actuators and show what was realised.
    Allocate(cli::allocate::AllocateArgs),
    /// Rate allocation methods on the benchmark suite (every preset, each with an actuator lost
    /// and one stuck, and your vehicle files; wrenches inside, on, just outside and far beyond
    /// the attainable set, and mission ticks) against the exact optimum of every problem; write
    /// the tables (Parquet, CSV), a Markdown summary and performance profiles.
    AllocBench(cli::alloc_bench::AllocBenchArgs),
    /// Analyse a vehicle's actuation: rank and conditioning of B, hover margin, largest force
    /// and torque per axis, roll / pitch / yaw authority against thrust, the attainable sets'
    /// facets; optionally the attainable roll–pitch torque as SVG.
    Vehicle(cli::vehicle::VehicleArgs),
    /// Run a mission (default: paper-hexarotor) and write its trajectory, summary, saturation
    /// report and plots.
    Run(cli::run::RunArgs),
    /// Write a scenario as a MuJoCo scene (MJCF) to open in MuJoCo's viewer.
    ExportMjcf(cli::export_mjcf::ExportMjcfArgs),
    /// Run a Monte-Carlo sweep of missions on every core (or one shard of it), resumably, and
    /// write its table (Parquet, CSV), success rates and figures; `merge` joins shard folders.
    Sweep(cli::sweep::SweepArgs),
    /// Print a scenario with its gains derived from its team (vehicles' authority, team size,
    /// payload mass bound, reference, delays) as commented TOML.
    Tune(cli::tune::TuneArgs),
    /// List the built-in scenarios or print one as TOML.
    #[command(subcommand)]
    Scenario(cli::scenario::ScenarioCommand),
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match &cli.command {
        Command::Verify(args) => cli::verify::run(args),
        Command::Allocate(args) => cli::allocate::run(args),
        Command::Vehicle(args) => cli::vehicle::run(args),
        Command::AllocBench(args) => cli::alloc_bench::run(args),
        Command::Run(args) => cli::run::run(args),
        Command::Scenario(command) => cli::scenario::run(command),
        Command::ExportMjcf(args) => cli::export_mjcf::run(args),
        Command::Sweep(args) => cli::sweep::run(args),
        Command::Tune(args) => cli::tune::run(args),
    };
    match result {
        Ok(true) => ExitCode::SUCCESS,
        Ok(false) => ExitCode::from(1),
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(2)
        }
    }
}
