//! Both paper missions end to end on the rigid plant (issue 5): tracking before and after the
//! loss of agent 0, bounded estimates, `V` non-increasing wherever every wrench was realised,
//! and the detumble mission bringing its client to rest.

use cotransport::sim::mission::{Mission, Outcome, Tick};
use cotransport::sim::output::{Summary, summarise};
use cotransport::sim::{EventKind, Scenario};

fn run(s: &Scenario) -> (Outcome, Summary) {
    let outcome = Mission::new(s).unwrap().run(&mut |_, _| {}).unwrap();
    let summary = summarise(s, "rigid", &outcome);
    (outcome, summary)
}

/// `V` may not rise between consecutive ticks with no event between them and every living
/// agent's wrench realised on the first. Continuous time gives `V̇ = −n sᵀKs ≤ 0`; the
/// zero-order hold of the control over `T_c` and the forward-Euler estimate update add
/// `O(T_c²)` terms, so a rise up to `V_TOL · V` is allowed. Measured worst rise: 9e-9 J with
/// `V` = 93 J (`tug-detumble`, first tick, where `s` starts at 0); in both paper missions `V`
/// fell on every such interval.
const V_TOL: f64 = 1e-9;

/// The intervals where `V` rose beyond the tolerance: `(t, ΔV, V)`.
fn v_rises(outcome: &Outcome) -> Vec<(f64, f64, f64)> {
    let events: Vec<f64> = outcome.events.iter().map(|e| e.0).collect();
    outcome
        .ticks
        .windows(2)
        .filter(|w| {
            let (a, b): (&Tick, &Tick) = (&w[0], &w[1]);
            !events.iter().any(|e| *e > a.t + 1e-9 && *e <= b.t + 1e-9)
                && a.agents.iter().all(|x| !x.alive || x.exact)
        })
        .map(|w| {
            let (a, b) = (w[0].lyapunov.value(), w[1].lyapunov.value());
            (w[0].t, b - a, a)
        })
        .filter(|(_, dv, v)| *dv > V_TOL * v)
        .collect()
}

fn bounded_estimates(outcome: &Outcome) {
    for tick in &outcome.ticks {
        for (i, a) in tick.agents.iter().enumerate() {
            let share = tick.truth.norm();
            assert!(
                a.estimates.a.iter().all(|x| x.is_finite()) && a.estimates.a.norm() <= 2.0 * share,
                "agent {i} at t = {}: |â| = {} against |a| = {share}",
                tick.t,
                a.estimates.a.norm()
            );
            let d = (a.estimates.d - outcome.points[i]).norm();
            assert!(d <= 1.0, "agent {i} at t = {}: |d̃| = {d} m", tick.t);
        }
    }
}

fn tracks_and_recovers(name: &str, before: f64, after: f64) {
    let s = Scenario::builtin(name).unwrap();
    let (outcome, summary) = run(&s);
    assert_eq!(summary.phases.len(), 2, "{name}: start and after the loss");
    let (p0, p1) = (&summary.phases[0], &summary.phases[1]);
    assert_eq!(p1.label, "agent 0 lost");
    assert!(
        p0.position_final <= before && p0.attitude_final <= before,
        "{name} before the loss: {p0:?}"
    );
    assert!(
        p1.position_final <= after && p1.attitude_final <= after,
        "{name} after the loss: {p1:?}"
    );
    // The loss disturbs the survivors, who then recover: the error at the end of the run is
    // below its peak after the loss.
    let peak = outcome
        .ticks
        .iter()
        .filter(|t| t.t >= 10.0)
        .map(|t| t.tracking.position_error.norm())
        .fold(0.0, f64::max);
    assert!(
        p1.position_final < 0.1 * peak,
        "{name}: peak {peak} m, final {p1:?}"
    );
    bounded_estimates(&outcome);
    let rises = v_rises(&outcome);
    assert!(
        rises.is_empty(),
        "{name}: V rose at {:?}",
        &rises[..rises.len().min(5)]
    );
}

#[test]
fn paper_hexarotor_tracks_and_recovers() {
    tracks_and_recovers("paper-hexarotor", 0.02, 0.005);
}

#[test]
fn paper_tug_tracks_and_recovers() {
    tracks_and_recovers("paper-tug", 0.02, 0.005);
}

/// The hexarotor mission is not feasible as the paper states it: the report says so.
#[test]
fn paper_hexarotor_reports_its_shortfall() {
    let s = Scenario::builtin("paper-hexarotor").unwrap();
    let (_, summary) = run(&s);
    assert!(!summary.saturation.feasible);
    assert!(summary.saturation.verdict.starts_with("NOT FEASIBLE"));
    assert!(summary.saturation.unrealised_ticks_after_transient > 0);
    let s = Scenario::builtin("paper-tug").unwrap();
    let (_, summary) = run(&s);
    // The tug is short only during the start's transient.
    assert!(
        summary.saturation.feasible,
        "{}",
        summary.saturation.verdict
    );
    assert!(
        summary
            .saturation
            .verdict
            .starts_with("feasible after the start")
    );
    assert_eq!(
        summary.saturation.unrealised_ticks_after_transient, 0,
        "{:?}",
        summary.saturation
    );
}

#[test]
fn detumble_brings_the_client_to_rest() {
    let s = Scenario::builtin("tug-detumble").unwrap();
    let (outcome, _) = run(&s);
    let last = outcome.ticks.last().unwrap();
    let w = last.state.twist.fixed_rows::<3>(3).norm();
    assert!(w < 1e-3, "still turning at {w} rad/s");
    assert!(
        last.state.position.norm() < 0.01,
        "drifted to {}",
        last.state.position
    );
    assert!(v_rises(&outcome).is_empty());
}

/// The `V` check is not vacuous: the proof assumes the agents measure the true state. With
/// measurement noise (1 mm, 1 mrad, 1 cm/s, 10 mrad/s) every wrench is still realised, but the
/// agents act on a wrong `s` and `V` rises.
#[test]
fn v_check_catches_noisy_measurements() {
    let mut s = Scenario::builtin("paper-tug").unwrap();
    s.duration = 8.0;
    s.events.clear();
    s.noise.seed = 1;
    s.noise.position = 1e-3;
    s.noise.attitude = 1e-3;
    s.noise.velocity = 1e-2;
    s.noise.angular_velocity = 1e-2;
    let (outcome, _) = run(&s);
    assert!(!v_rises(&outcome).is_empty());
}

/// Actuator faults, a payload mass change and noise all act, and runs stay deterministic.
#[test]
fn events_and_noise_take_effect() {
    let mut s = Scenario::builtin("paper-tug").unwrap();
    s.duration = 6.0;
    s.events.clear();
    let (clean, _) = run(&s);
    let add = |s: &mut Scenario, at: f64, kind: EventKind| {
        s.events.push(cotransport::sim::Event { at, kind })
    };
    let mut faulty = s.clone();
    add(
        &mut faulty,
        2.0,
        EventKind::ActuatorStuck {
            agent: 1,
            actuator: 6,
        },
    );
    add(
        &mut faulty,
        3.0,
        EventKind::ActuatorLost {
            agent: 2,
            actuator: 7,
        },
    );
    add(&mut faulty, 4.0, EventKind::PayloadMass { mass: 7.0 });
    let (out, summary) = run(&faulty);
    assert_eq!(summary.phases.len(), 4);
    let mass = |o: &Outcome, t: f64| o.ticks.iter().find(|k| k.t >= t).unwrap().truth[0];
    assert_eq!(mass(&out, 3.9), 9.0);
    assert_eq!(mass(&out, 4.0), 11.0);
    // The stuck wheel holds its output; the lost one gives nothing: the wrenches go unrealised.
    assert!(out.saturation[1].unrealised_ticks > 0 && out.saturation[2].unrealised_ticks > 0);
    assert_ne!(
        out.ticks.last().unwrap().state,
        clean.ticks.last().unwrap().state
    );

    let mut noisy = s.clone();
    noisy.noise.seed = 7;
    noisy.noise.position = 1e-3;
    noisy.noise.attitude = 1e-3;
    let (a, _) = run(&noisy);
    let (b, _) = run(&noisy);
    assert_eq!(a.ticks, b.ticks, "same seed, same run");
    noisy.noise.seed = 8;
    let (c, _) = run(&noisy);
    assert_ne!(a.ticks, c.ticks, "another seed, another run");
    assert_ne!(a.ticks, clean.ticks);
}
