//! The controller as a component reproduces a mission: a team built from the default scenario
//! and stepped by the caller, tick by tick, on the mission's true states (the scenario has no
//! measurement noise) and its own reference, with agent 0 lost by the caller at the event's
//! tick, gives every agent's desired wrench and commands as the mission's `trajectory.csv` holds
//! them. The same team with the loss left out departs from the file after it.

use cotransport::sim::component::Team;
use cotransport::sim::mission::{Mission, Outcome};
use cotransport::sim::report::trajectory::trajectory_csv;
use cotransport::sim::{EventKind, Scenario};

const WRENCH: [&str; 6] = ["f_x", "f_y", "f_z", "tau_x", "tau_y", "tau_z"];

/// The largest gap, relative to `max(1, |value|)`, between the team's desired wrenches and
/// commands and the file's, over every tick and agent; the caller loses agents if `lose`.
fn largest_gap(scenario: &Scenario, outcome: &Outcome, csv: &str, lose: bool) -> f64 {
    let mut lines = csv.lines().filter(|l| !l.starts_with('#'));
    let header: Vec<&str> = lines.next().expect("header").split(',').collect();
    let col = |name: &str| {
        header
            .iter()
            .position(|h| *h == name)
            .unwrap_or_else(|| panic!("trajectory.csv has no column {name}"))
    };
    let losses: Vec<(usize, usize)> = scenario
        .events
        .iter()
        .filter_map(|e| match e.kind {
            EventKind::AgentLoss { agent } => Some((
                ((e.at / scenario.control_period) - 1e-9).ceil() as usize,
                agent,
            )),
            _ => None,
        })
        .collect();
    assert!(!losses.is_empty(), "the default mission loses an agent");
    let mut team = Team::from_scenario(scenario).expect("team");
    let mut worst = 0.0f64;
    for (k, (tick, line)) in outcome.ticks.iter().zip(lines).enumerate() {
        let row: Vec<f64> = line
            .split(',')
            .map(|v| v.parse().expect("number"))
            .collect();
        for &(at, agent) in &losses {
            if lose && k == at {
                team.lose(agent);
            }
        }
        let reference = team.reference(tick.t);
        assert_eq!(
            reference, tick.reference,
            "the team's reference at t = {}",
            tick.t
        );
        let steps = team.step(&tick.state, &reference).expect("step");
        for (i, step) in steps.iter().enumerate() {
            let (desired, commands): (Vec<f64>, Vec<f64>) = match step {
                Some(s) => (
                    s.desired.iter().copied().collect(),
                    s.allocation.commands.iter().copied().collect(),
                ),
                None => (vec![0.0; 6], vec![0.0; outcome.command_units[i].len()]),
            };
            let names = WRENCH
                .iter()
                .map(|s| format!("a{i}_desired_{s}"))
                .chain((0..commands.len()).map(|j| format!("a{i}_u{j}")));
            for (name, ours) in names.zip(desired.iter().chain(&commands)) {
                let theirs = row[col(&name)];
                worst = worst.max((ours - theirs).abs() / theirs.abs().max(1.0));
            }
        }
    }
    worst
}

#[test]
fn a_team_stepped_by_the_caller_reproduces_the_missions_trajectory() {
    let scenario = Scenario::builtin("paper-hexarotor").expect("default");
    assert!(!scenario.noise.is_on(), "the replay feeds the true state");
    let outcome = Mission::new(&scenario)
        .expect("mission")
        .run(&mut |_, _| {})
        .expect("run");
    let csv = String::from_utf8(trajectory_csv(&outcome).expect("csv")).expect("utf-8");
    let gap = largest_gap(&scenario, &outcome, &csv, true);
    eprintln!("largest relative gap to trajectory.csv: {gap:e}");
    assert!(
        gap <= 1e-12,
        "the team departs from trajectory.csv by {gap:e}"
    );
    let without_loss = largest_gap(&scenario, &outcome, &csv, false);
    assert!(
        without_loss > 1e-3,
        "a team that never loses agent 0 should depart from the file ({without_loss:e})"
    );
}
