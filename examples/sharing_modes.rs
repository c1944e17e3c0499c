//! Side by side: the paper's law against agent-frame load sharing (docs/model.md §7) on the paper's
//! missions, and the default mission with each agent lost in turn. Prints Markdown tables (the
//! README's). Run: `cargo run --release --example sharing_modes [SCENARIO ...]` (default:
//! `paper-hexarotor paper-tug`).
//!
//! Each scenario runs under the four combinations of `sharing` (`equal`, `own-point`) and
//! `feedback` (`p_s`, `own-point`) with everything else as in its file. Columns: ticks on which
//! some wrench went unrealised after the start's first second and before the first event, and
//! from the event on; the largest relative shortfall `|Δw| / max(|w|, 1)` after the first second;
//! RMS and final `|p − p_d|` per phase; final `|e_R|` per phase; the largest local torque an
//! agent asked for about its own centre of mass, per phase (largest over the agents); the time
//! after the event until `|p − p_d| ≤ 1 cm` and `|e_R| ≤ 10 mrad` for good.

#![allow(clippy::print_stdout)]

use cotransport::control::{Feedback, Sharing};
use cotransport::sim::report::saturation::TRANSIENT;
use cotransport::sim::report::summary::{Phase, Summary};
use cotransport::sim::{Event, EventKind, Scenario};

fn summary(s: &Scenario) -> Result<(Summary, Vec<usize>), String> {
    let outcome = cotransport::sim::Mission::new(s)
        .and_then(|m| m.run(&mut |_, _| {}))
        .map_err(|e| e.to_string())?;
    let summary = cotransport::sim::report::summarise(s, "rigid", &outcome);
    // Unrealised ticks after the first second, before the first event and from it on.
    let first_event = outcome.events.first().map_or(f64::INFINITY, |e| e.0);
    let mut short = vec![0, 0];
    for t in outcome.ticks.iter().filter(|t| t.t >= TRANSIENT) {
        if t.agents.iter().any(|a| a.alive && !a.exact()) {
            short[usize::from(t.t >= first_event - 1e-9)] += 1;
        }
    }
    Ok((summary, short))
}

fn mm(x: f64) -> String {
    format!("{:.1}", 1e3 * x)
}

/// Millimetres with two decimals (final errors are well under a millimetre).
fn mm2(x: f64) -> String {
    format!("{:.2}", 1e3 * x)
}

/// Cells of one phase: RMS / final position error, final attitude error, largest local torque,
/// settle time. A phase that ends more than 1 m off the path lost the payload: said so.
fn phase_cells(p: Option<&Phase>) -> [String; 4] {
    match p {
        None => ["–".into(), "–".into(), "–".into(), "–".into()],
        Some(p) if p.position_final > 1.0 => [
            format!("lost ({:.0} m off at the end)", p.position_final),
            "–".into(),
            "–".into(),
            "never".into(),
        ],
        Some(p) => [
            format!("{} / {}", mm(p.position_rms), mm2(p.position_final)),
            mm2(p.attitude_final),
            format!(
                "{:.1}",
                p.local_torque_max.iter().fold(0.0f64, |a, b| a.max(*b))
            ),
            p.settle_time.map_or("never".into(), |t| format!("{t:.1}")),
        ],
    }
}

fn modes_table(names: &[String]) -> Result<(), String> {
    println!(
        "| scenario | sharing | feedback | short ticks 1 s–loss / after | worst shortfall | \
         RMS / final \\|p−p_d\\| before, after [mm] | final \\|e_R\\| before, after [mrad] | \
         max local torque before, after [N m] | settle after loss [s] |"
    );
    println!("|---|---|---|---|---|---|---|---|---|");
    for name in names {
        let base = Scenario::load(name).map_err(|e| e.to_string())?;
        for sharing in [Sharing::Equal, Sharing::OwnPoint] {
            for feedback in [Feedback::MeasurementPoint, Feedback::OwnPoint] {
                let mut s = base.clone();
                s.controller.sharing = sharing;
                s.controller.feedback = feedback;
                let row = match summary(&s) {
                    Err(e) => format!("diverged ({e}) | | | | | |"),
                    Ok((sum, short)) => {
                        let [b, a] = [sum.phases.first(), sum.phases.get(1)].map(phase_cells);
                        format!(
                            "{} / {} | {:.2} % | {}, {} | {}, {} | {}, {} | {} |",
                            short[0],
                            short[1],
                            100.0 * sum.saturation.worst_shortfall_after_transient[0],
                            b[0],
                            a[0],
                            b[1],
                            a[1],
                            b[2],
                            a[2],
                            a[3]
                        )
                    }
                };
                println!(
                    "| {name} | {} | {} | {row}",
                    sharing.name(),
                    feedback.name()
                );
            }
        }
    }
    Ok(())
}

/// The first scenario with agent 0, 1, 2 or 3 lost at its first event's time, or none.
fn losses_table(name: &str) -> Result<(), String> {
    let base = Scenario::load(name).map_err(|e| e.to_string())?;
    let at = base.events.first().map_or(10.0, |e| e.at);
    println!(
        "| {name}: lost at {at} s | short ticks after 1 s | worst shortfall | \
         max \\|p−p_d\\| after 2 s [mm] | peak after the loss [mm] | settle [s] | \
         final \\|p−p_d\\| per phase [mm] | final \\|e_R\\| per phase [mrad] | verdict |"
    );
    println!("|---|---|---|---|---|---|---|---|---|");
    let lost: Vec<Option<usize>> = std::iter::once(None)
        .chain((0..base.agents.len()).map(Some))
        .collect();
    for agent in lost {
        let mut s = base.clone();
        s.events = agent
            .map(|agent| Event {
                at,
                kind: EventKind::AgentLoss { agent },
            })
            .into_iter()
            .collect();
        let outcome = cotransport::sim::Mission::new(&s)
            .and_then(|m| m.run(&mut |_, _| {}))
            .map_err(|e| e.to_string())?;
        let sum = cotransport::sim::report::summarise(&s, "rigid", &outcome);
        let late_max = outcome
            .ticks
            .iter()
            .filter(|t| t.t >= 2.0)
            .map(|t| t.tracking.position_error.norm())
            .fold(0.0, f64::max);
        let after_loss = outcome
            .ticks
            .iter()
            .filter(|t| t.t >= at)
            .map(|t| t.tracking.position_error.norm())
            .fold(0.0, f64::max);
        let last = sum.phases.last().and_then(|p| p.settle_time);
        let finals: Vec<String> = sum.phases.iter().map(|p| mm2(p.position_final)).collect();
        let att: Vec<String> = sum.phases.iter().map(|p| mm2(p.attitude_final)).collect();
        println!(
            "| {} | {} | {:.2} % | {} | {} | {} | {} | {} | {} |",
            agent.map_or("none".into(), |a| format!("agent {a}")),
            sum.saturation.unrealised_ticks_after_transient,
            100.0 * sum.saturation.worst_shortfall_after_transient[0],
            mm(late_max),
            if agent.is_some() {
                mm(after_loss)
            } else {
                "–".into()
            },
            last.map_or("never".into(), |t| format!("{t:.2}")),
            finals.join(" / "),
            att.join(" / "),
            if sum.saturation.feasible {
                "feasible"
            } else {
                "NOT FEASIBLE"
            }
        );
    }
    Ok(())
}

fn main() -> Result<(), String> {
    let mut names: Vec<String> = std::env::args().skip(1).collect();
    if names.is_empty() {
        names = vec!["paper-hexarotor".into(), "paper-tug".into()];
    }
    modes_table(&names)?;
    println!();
    losses_table(&names[0])?;
    Ok(())
}
