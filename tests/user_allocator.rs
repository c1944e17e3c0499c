//! A user's allocation method flies a mission in place of the scenario's: each agent's allocator
//! is built by the caller's factory from that agent's allocation problem, every tick goes
//! through it, and the reports name it. A factory that builds the scenario's own method gives
//! the very mission `Mission::new` flies, tick for tick: the factory is handed the right
//! problem for the right agent and nothing else changes.

use std::sync::atomic::{AtomicUsize, Ordering};

use cotransport::alloc::{AllocationProblem, Allocator, Method, Status, Weights, presets};
use cotransport::sim::component::{AllocatorFactory, Team};
use cotransport::sim::{Mission, Scenario, SimError, run_with};
use cotransport::sweep::{self, Sweep};
use nalgebra::{DVector, Vector6};

/// The clipped pseudo-inverse, as a user writes it: the least-squares commands of the
/// regularized problem, each clipped to its range. Counts its calls.
struct Clipped<'a> {
    problem: AllocationProblem,
    calls: &'a AtomicUsize,
}

impl Allocator for Clipped<'_> {
    fn name(&self) -> &'static str {
        "user-clipped-pinv"
    }

    fn problem(&self) -> &AllocationProblem {
        &self.problem
    }

    fn solve(&mut self, desired: &Vector6<f64>) -> (DVector<f64>, Status, u32) {
        self.calls.fetch_add(1, Ordering::Relaxed);
        let e = &self.problem.effectiveness;
        let u = self.problem.unconstrained(desired);
        let clipped = DVector::from_fn(u.len(), |j, _| u[j].clamp(e.lower[j], e.upper[j]));
        (clipped, Status::Solved, 0)
    }
}

/// The built-in `name`, `duration` s long, its events within it kept.
fn short(name: &str, duration: f64) -> Scenario {
    let mut s = Scenario::builtin(name).unwrap();
    s.duration = duration;
    s.events.retain(|e| e.at < duration);
    s
}

/// A factory of [`Clipped`] allocators counting their calls in `calls`.
fn clipped(
    calls: &'static AtomicUsize,
) -> impl Fn(usize, AllocationProblem) -> Result<Box<dyn Allocator + Send>, SimError> + Sync {
    move |_, problem| Ok(Box::new(Clipped { problem, calls }) as Box<dyn Allocator + Send>)
}

#[test]
fn a_user_allocator_flies_the_mission_and_the_report_names_it() {
    static CALLS: AtomicUsize = AtomicUsize::new(0);
    let factory = clipped(&CALLS);
    let s = short("paper-hexarotor", 2.0);
    let run = run_with(&s, None, Some(&factory), None, &mut |_, _| {}).unwrap();
    assert_eq!(run.summary.allocator, "user-clipped-pinv");
    // Every living agent's every tick went through it, at least once (margin-aware damping
    // may call it more often).
    let ticks = run.outcome.ticks.len();
    assert_eq!(ticks, 200);
    assert!(CALLS.load(Ordering::Relaxed) >= 4 * ticks);
    // The commands it gave are what the actuators were told.
    for t in &run.outcome.ticks {
        for a in t.agents.iter().filter(|a| a.alive) {
            assert!(a.commands.iter().all(|u| u.is_finite()));
        }
    }
}

#[test]
fn the_scenarios_own_method_through_the_factory_is_the_same_mission() {
    // A mixed team, so that each agent's problem is its own.
    let mut s = short("paper-hexarotor", 12.0);
    s.agents[1].vehicle = "hexarotor-wide".into();
    let team_of = s.team().unwrap();
    let factory = |i: usize, problem: AllocationProblem| {
        // The problem is agent i's: its vehicle's effectiveness.
        let own = team_of[i].0.effectiveness().unwrap();
        assert_eq!(problem.effectiveness.matrix, own.matrix, "agent {i}");
        Method::ActiveSet
            .build(problem)
            .map_err(|e| SimError::invalid("allocator", e.to_string()))
    };
    let mut plain = Mission::new(&s).unwrap();
    let mut plugged = Mission::with_options(&s, None, Some(&factory)).unwrap();
    while !plain.finished() {
        let (a, b) = (plain.step().unwrap(), plugged.step().unwrap());
        assert_eq!(a, b, "t = {}", a.t);
    }
    // Through a team too: the same commands as the scenario's team.
    let mut team = Team::from_scenario(&s).unwrap();
    let mut mine = Team::with_allocators(&s, &factory).unwrap();
    let state = s.initial_state();
    let r = team.reference(0.0);
    let (a, b) = (
        team.step(&state, &r).unwrap(),
        mine.step(&state, &r).unwrap(),
    );
    assert_eq!(a, b);
}

#[test]
fn a_factory_that_fails_or_builds_for_another_vehicle_is_refused_naming_the_agent() {
    let s = short("paper-hexarotor", 1.0);
    let failing: AllocatorFactory<'_> = &|i: usize, _: AllocationProblem| {
        Err(SimError::invalid(
            "method",
            format!("no solver for agent {i}"),
        ))
    };
    let Err(e) = Mission::with_options(&s, None, Some(failing)) else {
        panic!("a failing factory was accepted");
    };
    assert!(e.to_string().starts_with("agents[0].allocator"), "{e}");
    assert!(e.to_string().contains("no solver for agent 0"), "{e}");
    let tug = presets::space_tug().effectiveness().unwrap();
    let other: AllocatorFactory<'_> = &|_: usize, _: AllocationProblem| {
        let wrong = AllocationProblem::new(tug.clone(), &Weights::default()).unwrap();
        Method::ActiveSet
            .build(wrong)
            .map_err(|e| SimError::invalid("allocator", e.to_string()))
    };
    let Err(e) = Mission::with_options(&s, None, Some(other)) else {
        panic!("an allocator for another vehicle was accepted");
    };
    assert!(e.to_string().contains("allocator"), "{e}");
    assert!(e.to_string().contains("actuators"), "{e}");
}

/// A loss sweep over the default mission cut to 3 s (the loss at 1.5 s, each of four agents and
/// none): every run flown by the caller's method.
fn loss_sweep() -> Sweep {
    Sweep::from_toml(
        r#"
name = "user-method"
base = "paper-hexarotor"
draws = 1

[[vary]]
path = "duration"
kind = "grid"
values = [3.0]

[[vary]]
path = "events[0].at"
kind = "grid"
values = [1.5]

[[vary]]
name = "lost_agent"
kind = "cases"
cases = [
  { label = "none", set = { events = [] } },
  { label = "0", set = { "events[0].agent" = 0 } },
  { label = "1", set = { "events[0].agent" = 1 } },
  { label = "2", set = { "events[0].agent" = 2 } },
  { label = "3", set = { "events[0].agent" = 3 } },
]
"#,
    )
    .unwrap()
}

#[test]
fn a_user_allocator_flies_a_loss_sweep_and_its_files_name_it() {
    static CALLS: AtomicUsize = AtomicUsize::new(0);
    let factory = clipped(&CALLS);
    let method = sweep::Method {
        name: "user-clipped-pinv",
        factory: &factory,
    };
    let sweep = loss_sweep();
    let dir = tempfile::tempdir().unwrap();
    let options = sweep::Options::default();
    let report =
        sweep::execute_with(&sweep, dir.path(), &options, Some(method), &|_, _| {}).unwrap();
    let c = report.counts;
    assert_eq!(c.held + c.lost + c.diverged, 5, "{c:?}");
    // Five runs of 300 ticks, four agents (three after the loss), at least a call each.
    assert!(CALLS.load(Ordering::Relaxed) >= 5 * 3 * 300);
    let json = std::fs::read_to_string(dir.path().join("sweep.json")).unwrap();
    assert!(
        json.contains(r#""allocator": "user-clipped-pinv""#),
        "{json}"
    );
    let md = std::fs::read_to_string(dir.path().join("summary.md")).unwrap();
    assert!(
        md.contains("the caller's method `user-clipped-pinv`"),
        "{md}"
    );
    // The folder holds the user method's runs: resuming it with the scenario's is refused.
    let e = sweep::execute(&sweep, dir.path(), &options, &|_, _| {})
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("holds runs flown by the caller's \"user-clipped-pinv\""),
        "{e}"
    );
    assert!(!e.contains('\n'), "{e}");
    // The same sweep on the scenario's own method writes no allocator.
    let own = tempfile::tempdir().unwrap();
    sweep::execute(&sweep, own.path(), &options, &|_, _| {}).unwrap();
    let json = std::fs::read_to_string(own.path().join("sweep.json")).unwrap();
    assert!(!json.contains(r#""allocator""#));
}

#[test]
fn a_sweep_method_misnamed_is_a_refused_row() {
    static CALLS: AtomicUsize = AtomicUsize::new(0);
    let factory = clipped(&CALLS);
    let method = sweep::Method {
        name: "active_set",
        factory: &factory,
    };
    let row = sweep::run_one_with(&loss_sweep(), 1, Some(method));
    assert_eq!(row.status, sweep::Status::Refused);
    let e = row.error.unwrap();
    assert!(
        e.contains(r#"the factory built "user-clipped-pinv", not the "active_set""#),
        "{e}"
    );
}

#[test]
fn shards_flown_by_different_methods_do_not_merge() {
    static CALLS: AtomicUsize = AtomicUsize::new(0);
    let factory = clipped(&CALLS);
    let method = sweep::Method {
        name: "user-clipped-pinv",
        factory: &factory,
    };
    let sweep = loss_sweep();
    let shard = |k: &str| sweep::Options {
        shard: Some(sweep::Shard::parse(k).unwrap()),
        ..sweep::Options::default()
    };
    let (a, b, c, out) = (
        tempfile::tempdir().unwrap(),
        tempfile::tempdir().unwrap(),
        tempfile::tempdir().unwrap(),
        tempfile::tempdir().unwrap(),
    );
    sweep::execute_with(&sweep, a.path(), &shard("1/2"), Some(method), &|_, _| {}).unwrap();
    sweep::execute_with(&sweep, b.path(), &shard("2/2"), Some(method), &|_, _| {}).unwrap();
    sweep::execute(&sweep, c.path(), &shard("2/2"), &|_, _| {}).unwrap();
    let dirs = |x: &tempfile::TempDir, y: &tempfile::TempDir| {
        vec![x.path().to_path_buf(), y.path().to_path_buf()]
    };
    let e = sweep::merge(&dirs(&a, &c), out.path())
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("holds runs flown by allocator the scenario's"),
        "{e}"
    );
    sweep::merge(&dirs(&a, &b), out.path()).unwrap();
    let json = std::fs::read_to_string(out.path().join("sweep.json")).unwrap();
    assert!(json.contains(r#""allocator": "user-clipped-pinv""#));
}
