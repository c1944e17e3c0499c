//! The per-tick path allocates nothing on the heap: `Mission::step_into` (reusing the last
//! tick's record) and `component::Team::step` (into the team's own records), counted by
//! allocation-counter (this crate's tests' global allocator, counting only the thread that
//! asks) over whole missions of the built-in scenarios, with and without noise and lag, and
//! rings of 1 to 16 space tugs. The team oracle, an analysis, is off: its joint active set
//! allocates on the ticks it has a bound active.

use cotransport_sim::component::Team;
use cotransport_sim::scenario::BUILTIN;
use cotransport_sim::{AgentSpec, Mission, Scenario, Tick};

/// `f`'s result and the heap allocations it made on this thread.
fn allocations<R>(f: impl FnOnce() -> R) -> (R, u64) {
    let mut r = None;
    let info = allocation_counter::measure(|| r = Some(f()));
    (r.expect("ran"), info.count_total)
}

/// `n` space tugs evenly around a 1.2 m circle on the paper's payload, 3 s, the oracle off.
fn ring(n: usize) -> Scenario {
    let mut s = Scenario::builtin("paper-tug").expect("built-in");
    s.duration = 3.0;
    s.events.clear();
    s.analysis.oracle = false;
    s.agents = (0..n)
        .map(|i| {
            let a = std::f64::consts::TAU * i as f64 / n as f64;
            let grasp = [1.2 * a.cos(), 1.2 * a.sin(), 0.1];
            AgentSpec {
                vehicle: "space-tug".into(),
                grasp,
                initial_d: grasp,
            }
        })
        .collect();
    s
}

/// Per tick of `scenario`'s mission, the allocations `step_into` made (the first tick sizes
/// the record).
fn mission_counts(scenario: &Scenario) -> Vec<u64> {
    let mut mission = Mission::new(scenario).expect("mission");
    let mut tick = Tick::empty();
    let mut counts = Vec::new();
    while !mission.finished() {
        let (r, n) = allocations(|| mission.step_into(&mut tick));
        r.expect("tick");
        counts.push(n);
    }
    counts
}

/// The ticks (after the first, which sizes the records) at which `scenario`'s events happen.
fn event_ticks(scenario: &Scenario) -> Vec<usize> {
    let period = scenario.control_period;
    scenario
        .events
        .iter()
        .map(|e| ((e.at / period) - 1e-9).ceil().max(0.0) as usize)
        .collect()
}

/// Asserts that no tick of `scenario`'s mission but the first and the events' allocates.
fn assert_lean(label: &str, scenario: &Scenario) {
    let counts = mission_counts(scenario);
    let events = event_ticks(scenario);
    let heavy: Vec<(usize, u64)> = counts
        .iter()
        .copied()
        .enumerate()
        .filter(|&(k, n)| k > 0 && n > 0 && !events.contains(&k))
        .collect();
    assert!(
        heavy.is_empty(),
        "{label}: {} of {} ticks allocate (tick, allocations): {:?}",
        heavy.len(),
        counts.len(),
        &heavy[..heavy.len().min(10)]
    );
}

/// The built-in missions (the team oracle off: its joint active set allocates), with the
/// defaults' margin-aware damping, motion capture's noise (each agent's estimator on) and actuator
/// lag, and with slow, late, per-agent pose-only sensors.
#[test]
fn mission_ticks_allocate_nothing() {
    for (name, _) in BUILTIN {
        let mut s = Scenario::builtin(name).expect("built-in");
        s.analysis.oracle = false;
        assert_lean(name, &s);
        s.noise.position = 1e-3;
        s.noise.attitude = 0.5f64.to_radians();
        s.noise.velocity = 5e-3;
        s.noise.angular_velocity = 0.5f64.to_radians();
        s.actuators.lag = 0.02;
        s.duration = s.duration.min(12.0);
        assert_lean(&format!("{name} with noise and lag"), &s);
        // Each agent its own pose-only sensor at a third of the control rate, two ticks late.
        s.noise.measures = cotransport_control::Measures::Pose;
        s.noise.per_agent = true;
        s.noise.rate = Some(1.0 / (3.0 * s.control_period));
        s.noise.latency = 2.0 * s.control_period;
        assert_lean(&format!("{name} with slow, late, own pose sensors"), &s);
    }
}

/// Teams of 1 to 16 space tugs.
#[test]
fn rings_of_up_to_sixteen_allocate_nothing() {
    for n in 1..=16 {
        assert_lean(&format!("{n} tugs"), &ring(n));
    }
}

/// `Team::step` over the default mission's ticks, a robot lost half way: nothing after the
/// first tick.
#[test]
fn team_steps_allocate_nothing() {
    let s = Scenario::builtin("paper-hexarotor").expect("built-in");
    let outcome = Mission::new(&s)
        .expect("mission")
        .run(&mut |_, _| {})
        .expect("run");
    let mut team = Team::from_scenario(&s).expect("team");
    for (k, tick) in outcome.ticks.iter().enumerate() {
        if k == outcome.ticks.len() / 2 {
            team.lose(1);
        }
        let reference = team.reference(tick.t);
        let (r, n) = allocations(|| team.step(&tick.state, &reference).map(|_| ()));
        r.expect("step");
        assert!(k == 0 || n == 0, "tick {k}: {n} allocations");
    }
}

/// The count sees what allocates: `Mission::step` returns a new record (its agents' `Vec` and
/// each one's commands), and the team oracle's joint active set allocates on the default
/// mission's saturated ticks.
#[test]
fn the_count_sees_ticks_that_allocate() {
    let mut s = Scenario::builtin("paper-hexarotor").expect("built-in");
    s.analysis.oracle = false;
    let mut mission = Mission::new(&s).expect("mission");
    mission.step().expect("tick");
    let (r, n) = allocations(|| mission.step().map(|_| ()));
    r.expect("tick");
    assert!(n > s.agents.len() as u64, "{n}");
    s.analysis.oracle = true;
    let counts = mission_counts(&s);
    assert!(counts.iter().skip(1).filter(|&&n| n > 0).count() > 100);
}
