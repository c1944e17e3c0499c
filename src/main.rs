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
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match &cli.command {
        Command::Verify(args) => cli::verify::run(args),
        Command::Allocate(args) => cli::allocate::run(args),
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
