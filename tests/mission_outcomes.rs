//! Both paper missions end to end on the rigid plant: tracking before and after the loss of
//! agent 0, bounded estimates, `V` non-increasing wherever every wrench was realised, and the
//! detumble mission bringing its client to rest. The default mission — the realistic 0.9 m
//! hexarotor under agent-frame sharing (docs/model.md §7) — meets its targets with any agent lost;
//! the same mission under the paper's equal-share law is reported infeasible.

use cotransport::control::{Feedback, Sharing};
use cotransport::sim::mission::{Mission, Outcome, Tick};
use cotransport::sim::report::{Summary, summarise};
use cotransport::sim::{EventKind, Scenario};

fn run(s: &Scenario) -> (Outcome, Summary) {
    let outcome = Mission::new(s).unwrap().run(&mut |_, _| {}).unwrap();
    let summary = summarise(s, "rigid", &outcome);
    (outcome, summary)
}

/// `V` may not rise between consecutive ticks with no event between them and every living
/// agent's wrench realised on the first. Continuous time gives `V̇ = −Σ sᵀ D_i s ≤ 0`; the
/// zero-order hold of the control over `T_c` and the forward-Euler estimate update add
/// `O(T_c²)` terms, so a rise up to `V_TOL · V` is allowed. Measured worst rise: 9e-9 J with
/// `V` = 93 J (`tug-detumble`, first tick, where `s` starts at 0).
const V_TOL: f64 = 1e-9;

/// Control periods after an event left out of the `V` check. An agent lost at a tick is a step
/// in the wrench on the body; the survivors' wrenches are held over the period from before they
/// see its effect, and right after the step that hold cancels the leading `−sᵀDs` term, so `V`
/// can rise for a few periods: 0.037 J in all at `T_c` = 10 ms on the default mission, shrinking
/// with the period (`v_rise_after_a_loss_vanishes_with_the_control_period`).
const AFTER_EVENT: f64 = 5.0;

/// The intervals where `V` rose beyond the tolerance: `(t, ΔV, V)`.
fn v_rises(outcome: &Outcome) -> Vec<(f64, f64, f64)> {
    let events: Vec<f64> = outcome.events.iter().map(|e| e.0).collect();
    let period = outcome.ticks.get(1).map_or(1.0, |t| t.t) - outcome.ticks[0].t;
    outcome
        .ticks
        .windows(2)
        .filter(|w| {
            let (a, b): (&Tick, &Tick) = (&w[0], &w[1]);
            !events
                .iter()
                .any(|e| *e <= b.t + 1e-9 && a.t < *e + AFTER_EVENT * period - 1e-9)
                && a.agents.iter().all(|x| !x.alive || x.exact())
        })
        .map(|w| {
            let (a, b) = (w[0].lyapunov.value(), w[1].lyapunov.value());
            (w[0].t, b - a, a)
        })
        .filter(|(_, dv, v)| *dv > V_TOL * v)
        .collect()
}

/// Total rise of `V` over the first 0.1 s after the loss on the default mission, J.
fn rise_after_loss(control_period: f64) -> f64 {
    let mut s = Scenario::builtin("paper-hexarotor").unwrap();
    s.duration = 10.2;
    s.control_period = control_period;
    let (outcome, _) = run(&s);
    outcome
        .ticks
        .windows(2)
        .filter(|w| w[0].t >= 10.0 - 1e-9 && w[0].t < 10.1)
        .map(|w| (w[1].lyapunov.value() - w[0].lyapunov.value()).max(0.0))
        .sum()
}

/// The rise of `V` right after a loss is the sampled-data effect, not a flaw of the law: it
/// vanishes as the control period shrinks (measured 3.7e-2 J at 10 ms, 3.0e-3 J at 2 ms).
#[test]
fn v_rise_after_a_loss_vanishes_with_the_control_period() {
    let (coarse, fine) = (rise_after_loss(0.01), rise_after_loss(0.002));
    assert!(coarse > 0.0, "no rise to study");
    assert!(fine < coarse / 5.0, "{coarse} J at 10 ms, {fine} J at 2 ms");
}

/// The largest `|p − p_d|` from `t0` (s) on, m.
fn largest_position_error_from(outcome: &Outcome, t0: f64) -> f64 {
    outcome
        .ticks
        .iter()
        .filter(|t| t.t >= t0)
        .map(|t| t.tracking.position_error.norm())
        .fold(0.0, f64::max)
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
    let peak = largest_position_error_from(&outcome, 10.0);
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

/// The default mission's targets: after the first second every wrench is realised, except
/// within 2 s after the loss, where each shortfall stays within 1 % of its demand; the final
/// position and attitude errors of each phase are within 5 mm and 5 mrad; `Σ m̂_i` is within
/// 1 % of the composite's mass; and it flies the realistic `hexarotor`.
#[test]
fn paper_hexarotor_meets_its_targets() {
    let s = Scenario::builtin("paper-hexarotor").unwrap();
    assert!(s.agents.iter().all(|a| a.vehicle == "hexarotor"));
    let (outcome, summary) = run(&s);
    let loss = 10.0;
    for tick in outcome.ticks.iter().filter(|t| t.t >= 1.0) {
        for (i, a) in tick.agents.iter().enumerate().filter(|(_, a)| a.alive) {
            if tick.t >= loss && tick.t < loss + 2.0 {
                assert!(
                    a.shortfall <= 0.01,
                    "agent {i} at t = {}: {}",
                    tick.t,
                    a.shortfall
                );
            } else {
                assert!(
                    a.exact(),
                    "agent {i} at t = {}: shortfall {}",
                    tick.t,
                    a.shortfall
                );
            }
        }
    }
    assert!(
        summary.saturation.feasible,
        "{}",
        summary.saturation.verdict
    );
    let e = &summary.excitation;
    assert!(e.parameters_moved && e.points_moved, "{e:?}");
    assert_eq!(summary.phases.len(), 2);
    for p in &summary.phases {
        assert!(
            p.position_final <= 5e-3 && p.attitude_final <= 5e-3,
            "{p:?}"
        );
    }
    let (_, mass, truth) = &summary.team_estimate[0];
    assert!(
        (mass - truth).abs() <= 0.01 * truth,
        "Σm̂ {mass} of {truth} kg"
    );
    assert_eq!(
        (summary.sharing.as_str(), summary.feedback.as_str()),
        ("own-point", "margin-aware")
    );
}

/// The same mission with no loss, or with agent 1, 2 or 3 lost instead of agent 0, is held:
/// `|p − p_d| ≤ 0.1 m` after the first 2 s. Where the composite's centre of mass lies outside
/// the survivors' support (agent 3 lost: 1.5 cm, `paper_sizing.rs`) some torque is unavoidable
/// and wrenches may go short; the ticks are reported (`--nocapture`).
#[test]
fn paper_hexarotor_holds_whichever_agent_is_lost() {
    let base = Scenario::builtin("paper-hexarotor").unwrap();
    for lost in [None, Some(1), Some(2), Some(3)] {
        let mut s = base.clone();
        s.events = lost
            .map(|agent| cotransport::sim::Event {
                at: 10.0,
                kind: EventKind::AgentLoss { agent },
            })
            .into_iter()
            .collect();
        let (outcome, summary) = run(&s);
        let worst = largest_position_error_from(&outcome, 2.0);
        eprintln!(
            "lost {lost:?}: max |p − p_d| after 2 s {worst:.4} m; {} ticks short after 1 s, worst {:.2} %",
            summary.saturation.unrealised_ticks_after_transient,
            100.0 * summary.saturation.worst_shortfall_after_transient[0]
        );
        assert!(worst <= 0.1, "lost {lost:?}: {worst} m");
        // Margin-aware damping: every loss is feasible, and no tick after the start's second
        // goes short while the team as a whole could have realised its total.
        assert!(
            summary.saturation.feasible,
            "lost {lost:?}: {}",
            summary.saturation.verdict
        );
        let cause = summary.saturation.cause.as_ref().expect("the oracle is on");
        assert_eq!(
            cause.split_ticks_beyond_grace, 0,
            "lost {lost:?}: {cause:?}"
        );
        if lost.is_none() {
            assert_eq!(summary.saturation.unrealised_ticks_after_transient, 0);
        }
    }
}

/// The centralized baseline (which needs communication) realises the team's total wherever the
/// oracle says some split could, and where it cannot, the verdict names physics. Run on the
/// default mission with agent 1 lost early, where the decentralized own-point law goes short.
#[test]
fn the_centralized_baseline_is_short_only_where_physics_is() {
    let mut s = Scenario::builtin("paper-hexarotor").unwrap();
    s.controller.sharing = Sharing::Centralized;
    s.controller.feedback = Feedback::OwnPoint;
    s.duration = 6.0;
    s.events = vec![cotransport::sim::Event {
        at: 3.0,
        kind: EventKind::AgentLoss { agent: 1 },
    }];
    let (outcome, summary) = run(&s);
    assert!(summary.needs_communication);
    let mut physics = 0;
    for tick in &outcome.ticks {
        let team = tick.team.as_ref().expect("the oracle is on");
        let short = tick.agents.iter().any(|a| a.alive && !a.exact());
        if team.short {
            physics += 1;
        } else {
            assert!(
                !short,
                "t = {}: the team could, the centralized allocation did not",
                tick.t
            );
        }
    }
    let cause = summary.saturation.cause.as_ref().unwrap();
    assert_eq!(cause.split_ticks, [0, 0], "{cause:?}");
    assert_eq!(cause.physics_ticks[0], physics);
    assert!(physics > 0, "the start's transient is short by physics");
    assert!(
        summary.saturation.verdict.contains("short by physics"),
        "{}",
        summary.saturation.verdict
    );
    // The same mission flown decentralized under full own-point damping goes short by the split.
    s.controller.sharing = Sharing::OwnPoint;
    let (_, decentralized) = run(&s);
    let cause = decentralized.saturation.cause.unwrap();
    assert!(cause.split_ticks[1] > 0, "{cause:?}");
}

/// The paper's law on the same airframe: every agent holds `1/n` of the payload through a lever
/// from its own point and the report says the mission is not feasible.
#[test]
fn equal_share_hexarotor_reports_its_shortfall() {
    let s = Scenario::builtin("paper-hexarotor-equal-share").unwrap();
    assert_eq!(
        (s.controller.sharing, s.controller.feedback),
        (Sharing::Equal, Feedback::MeasurementPoint)
    );
    let (_, summary) = run(&s);
    assert!(!summary.saturation.feasible);
    assert!(summary.saturation.verdict.starts_with("NOT FEASIBLE"));
    assert!(summary.saturation.unrealised_ticks_after_transient > 1000);
}

/// The tug is short only during its start's transient.
#[test]
fn paper_tug_is_feasible_after_the_start() {
    let s = Scenario::builtin("paper-tug").unwrap();
    let (_, summary) = run(&s);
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
    let (outcome, summary) = run(&s);
    // The reference starts on the spin, so s stays near 0 and the adaptation is never excited:
    // the summary says the detumble was done by −K s alone.
    let e = &summary.excitation;
    assert!(!e.parameters_moved && !e.points_moved, "{e:?}");
    assert!(e.note.contains("did not move"), "{}", e.note);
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
