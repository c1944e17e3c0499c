//! No communication: a robot's controller reads only the shared measurement, the reference and
//! its own law, estimates and allocation. By type, [`Robot::step`] takes the measured payload
//! state and the reference and nothing else, and each robot owns its agent and allocator. Here
//! it is checked by behaviour: robot `i` of a team gives bit-identical steps whatever the other
//! robots are fed (other measurements, extra ticks, losses), on random measurement sequences.
//! The same check run on a team whose allocators share one cell (each adds a trace of the last
//! wrench any robot asked for) finds the leak, so it can fail; and a team refuses the
//! centralized baseline, which needs communication.

use std::sync::{Arc, Mutex};

use cotransport::alloc::{AllocationProblem, Allocator, Status};
use cotransport::model::{BodyState, Reference};
use cotransport::sim::component::{AllocatorFactory, RobotStep, Team};
use cotransport::sim::{Scenario, SimError};
use nalgebra::{DVector, Rotation3, Vector3, Vector6};
use proptest::prelude::*;
use proptest::test_runner::{Config, RngSeed, TestRunner};

/// One tick: the measurement robot `i` gets, the one the other robots get in the disturbed
/// team, whether they are stepped twice, and which of them (if any) is lost before it.
#[derive(Debug, Clone)]
struct Tick {
    mine: BodyState,
    theirs: BodyState,
    twice: bool,
    lose: Option<usize>,
}

/// A measured state near `base`: up to 0.2 m and 0.2 rad off it, moving at up to 0.5 m/s and
/// 0.5 rad/s.
fn near(base: BodyState) -> impl Strategy<Value = BodyState> {
    (
        prop::array::uniform3(-0.2..0.2f64),
        prop::array::uniform3(-0.2..0.2f64),
        prop::array::uniform6(-0.5..0.5f64),
    )
        .prop_map(move |(dp, dr, twist)| BodyState {
            position: base.position + Vector3::from(dp),
            rotation: Rotation3::from_scaled_axis(Vector3::from(dr)) * base.rotation,
            twist: Vector6::from(twist),
        })
}

fn ticks(base: BodyState, n: usize) -> impl Strategy<Value = Vec<Tick>> {
    prop::collection::vec(
        (
            near(base),
            near(base),
            any::<bool>(),
            prop::option::weighted(0.1, 0..4usize),
        )
            .prop_map(|(mine, theirs, twice, lose)| Tick {
                mine,
                theirs,
                twice,
                lose,
            }),
        1..n,
    )
}

/// Robot `i`'s steps on `ticks`, its teammates either fed the same measurement (`disturb`
/// false) or each tick's other one, stepped twice when the tick says so, and lost when it says.
fn steps_of(
    make: &dyn Fn() -> Team,
    period: f64,
    i: usize,
    ticks: &[Tick],
    disturb: bool,
) -> Vec<RobotStep> {
    let mut team = make();
    let mut mine = Vec::with_capacity(ticks.len());
    for (k, tick) in ticks.iter().enumerate() {
        let reference: Reference = team.reference(k as f64 * period);
        if disturb && let Some(j) = tick.lose.filter(|&j| j != i) {
            team.lose(j);
        }
        let alive = team.alive().to_vec();
        let robots = team.robots_mut();
        for (j, robot) in robots.iter_mut().enumerate() {
            if !alive[j] {
                continue;
            }
            if j == i {
                mine.push(robot.step(&tick.mine, &reference).expect("step"));
                continue;
            }
            let state = if disturb { &tick.theirs } else { &tick.mine };
            let times = if disturb && tick.twice { 2 } else { 1 };
            for _ in 0..times {
                robot.step(state, &reference).expect("step");
            }
        }
    }
    mine
}

/// The first tick at which robot `i`'s step depends on what its teammates were fed, if any.
fn first_dependence(
    make: &dyn Fn() -> Team,
    period: f64,
    i: usize,
    ticks: &[Tick],
) -> Option<usize> {
    let quiet = steps_of(make, period, i, ticks, false);
    let disturbed = steps_of(make, period, i, ticks, true);

    quiet.iter().zip(&disturbed).position(|(a, b)| a != b)
}

fn default_mission() -> Scenario {
    Scenario::builtin("paper-hexarotor").expect("default")
}

/// The property over 256 drawn cases (robot index and tick sequence), seeded: robot `i`'s
/// steps do not depend on what its teammates are fed. `Err` holds the shrunk counterexample.
fn independence(
    make: &dyn Fn() -> Team,
    period: f64,
) -> Result<(), proptest::test_runner::TestError<(usize, Vec<Tick>)>> {
    let base = default_mission().initial_state();
    let mut runner = TestRunner::new(Config {
        cases: 256,
        rng_seed: RngSeed::Fixed(20),
        failure_persistence: None,
        ..Config::default()
    });
    runner.run(
        &(0..4usize, ticks(base, 24)),
        |(i, t)| match first_dependence(make, period, i, &t) {
            None => Ok(()),
            Some(k) => Err(TestCaseError::fail(format!(
                "robot {i}'s step {k} depends on its teammates' inputs"
            ))),
        },
    )
}

#[test]
fn a_robot_steps_the_same_whatever_its_teammates_are_fed() {
    let scenario = default_mission();
    assert_eq!(scenario.agents.len(), 4);
    let make = || Team::from_scenario(&scenario).expect("team");
    if let Err(e) = independence(&make, scenario.control_period) {
        panic!("{e}");
    }
}

/// A clipped pseudo-inverse that reads and writes one cell shared by every robot's allocator:
/// the cell sums the size of every wrench any robot asked for, and each solve adds 10⁻⁴ of it
/// to its own vertical force first. A leak.
struct Leaky {
    problem: AllocationProblem,
    shared: Arc<Mutex<f64>>,
}

impl Allocator for Leaky {
    fn name(&self) -> &'static str {
        "leaky"
    }

    fn problem(&self) -> &AllocationProblem {
        &self.problem
    }

    fn solve(&mut self, desired: &Vector6<f64>) -> (DVector<f64>, Status, u32) {
        let e = &self.problem.effectiveness;
        let mut last = self.shared.lock().expect("cell");
        let asked = desired + Vector6::new(0.0, 0.0, 1e-4 * *last, 0.0, 0.0, 0.0);
        *last += desired.norm();
        let u = self.problem.unconstrained(&asked);
        let clipped = DVector::from_fn(u.len(), |j, _| u[j].clamp(e.lower[j], e.upper[j]));
        (clipped, Status::Solved, 0)
    }
}

#[test]
fn the_check_finds_allocators_that_share_state() {
    let scenario = default_mission();
    let period = scenario.control_period;
    let make = || {
        let shared = Arc::new(Mutex::new(0.0));
        let factory = move |_: usize, problem: AllocationProblem| {
            Ok(Box::new(Leaky {
                problem,
                shared: Arc::clone(&shared),
            }) as Box<dyn Allocator + Send>)
        };
        let factory: AllocatorFactory<'_> = &factory;
        Team::with_allocators(&scenario, factory).expect("team")
    };
    match independence(&make, period) {
        Err(proptest::test_runner::TestError::Fail(why, (i, ticks))) => {
            assert!(why.message().contains("depends on its teammates"), "{why}");
            // Shrunk to a few ticks: the smallest sequence in which a teammate writes the
            // cell between two of robot i's reads.
            assert!(ticks.len() <= 3, "robot {i}, {} ticks", ticks.len());
        }
        other => panic!("the leak went unnoticed: {other:?}"),
    }
}

#[test]
fn a_team_refuses_the_centralized_baseline() {
    let mut scenario = default_mission();
    scenario.controller.sharing = cotransport::control::Sharing::Centralized;
    let err: SimError = Team::from_scenario(&scenario).err().expect("refused");
    let text = err.to_string();
    assert!(
        text.starts_with("controller.sharing:") && text.contains("needs communication"),
        "{text}"
    );
    assert_eq!(text.lines().count(), 1, "{text}");
}
