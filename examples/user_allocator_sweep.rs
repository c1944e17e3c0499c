//! Fly your own allocation method through the loss sweep: a clipped pseudo-inverse (written
//! here, as a user would) in place of every run's `[allocation] method`, over one twentieth of
//! the built-in `paper-hexarotor-losses` sweep (75 runs: each agent or none lost at a random
//! time, under each sharing law), with its table, rates and figures written to
//! `runs/sweep-user-method/`. Run: `cargo run --release --example user_allocator_sweep`.

#![allow(clippy::print_stdout)]

use cotransport::alloc::{AllocationProblem, Allocator, Status};
use cotransport::sweep::{self, Method, Options, Shard, Sweep};
use nalgebra::{DVector, Vector6};

/// The weighted least-squares commands without bounds, each clipped to its range.
struct ClippedPinv {
    problem: AllocationProblem,
}

impl Allocator for ClippedPinv {
    fn name(&self) -> &'static str {
        "my-clipped-pinv"
    }

    fn problem(&self) -> &AllocationProblem {
        &self.problem
    }

    fn solve(&mut self, desired: &Vector6<f64>) -> (DVector<f64>, Status, u32) {
        let e = &self.problem.effectiveness;
        let u = self.problem.unconstrained(desired);
        let clipped = DVector::from_fn(u.len(), |j, _| u[j].clamp(e.lower[j], e.upper[j]));
        (clipped, Status::Solved, 0)
    }
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let sweep = Sweep::load("paper-hexarotor-losses")?;
    let factory = |_agent: usize, problem: AllocationProblem| {
        Ok(Box::new(ClippedPinv { problem }) as Box<dyn Allocator + Send>)
    };
    let method = Method {
        name: "my-clipped-pinv",
        factory: &factory,
    };
    let options = Options {
        shard: Some(Shard::parse("1/20")?),
        ..Options::default()
    };
    let out = std::path::Path::new("runs/sweep-user-method");
    let report = sweep::execute_with(&sweep, out, &options, Some(method), &|_, _| {})?;
    let c = report.counts;
    println!(
        "{} runs flown by my-clipped-pinv: {} held, {} lost, {} diverged; files in {}",
        c.held + c.lost + c.diverged,
        c.held,
        c.lost,
        c.diverged,
        out.display()
    );
    Ok(())
}
