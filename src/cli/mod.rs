//! The subcommands, one file each, and the one way they print.

pub mod alloc_bench;
pub mod allocate;
pub mod export_mjcf;
pub mod run;
pub mod scenario;
pub mod sweep;
pub mod tune;
pub mod vehicle;
pub mod verify;

use std::io::Write;

/// Prints `text` and a newline to standard output. A closed pipe (`| head`) ends the output
/// quietly instead of panicking as `println!` would; other write errors are reported.
pub fn emit(text: &str) -> Result<(), String> {
    let mut out = std::io::stdout().lock();
    match writeln!(out, "{text}").and_then(|_| out.flush()) {
        Ok(()) => Ok(()),
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => Ok(()),
        Err(e) => Err(format!("stdout: {e}")),
    }
}
