//! The centralized baseline realises its demand on every team the team oracle calls carriable.
//!
//! The baseline is the yardstick a decentralized split is measured against
//! (docs/load-sharing.md, "The centralized baseline"): one estimate, the team's total wrench
//! `W = Y â − D s` allocated jointly over every living actuator. Where the oracle's hover test and reference test pass,
//! some split of the living actuators realises the wrench that holds the composite on the
//! reference; a controller that knows every vehicle must then realise its own demand once the
//! start's transient is over. What breaks it is the sampled loop: each tick holds `−D s_k` for
//! a period `T`, so `s_{k+1} ≈ (I − T M⁻¹ D) s_k`, which diverges once `T λ_max(M⁻¹ D)` passes
//! 2, and the actuators' limits turn the divergence into a limit cycle that is short on every
//! tick. The derived gains keep `T λ_max(M_min⁻¹ D)` within
//! [`cotransport::sim::tuning::SAMPLED_GAIN`] for the composite without payload, hence for every
//! payload (a payload only adds mass).
//!
//! Teams are drawn as a new user writes them: three to five preset hexarotors on the rim of a
//! box-shaped payload of random size, mass and centre of mass, a hold reference at a random
//! attitude and a start a few centimetres off it, gains derived, under each feedback.

use cotransport::alloc::saturation::REALISED_RTOL;
use cotransport::control::Feedback;
use cotransport::control::law::point_to_reference;
use cotransport::model::dynamics::{angular, linear};
use cotransport::model::strategies::vector3;
use cotransport::sim::Scenario;
use cotransport::sim::mission::Mission;
use cotransport::sim::mission::Tick;
use cotransport::sim::oracle::{REFERENCE_STEP, along_reference, hover};
use cotransport::sim::tuning::{SAMPLED_GAIN, derive};
use nalgebra::{Matrix6, Rotation3, Vector6};
use proptest::prelude::*;

/// When the start's transient is over, s.
const SETTLED: f64 = 2.0;

/// A team on the rim of a box, as TOML.
#[derive(Debug, Clone)]
struct Team {
    half: [f64; 2],
    mass: f64,
    com: [f64; 2],
    angles: Vec<f64>,
    feedback: &'static str,
    attitude: [f64; 3],
    offset: [f64; 3],
}

impl Team {
    /// The scenario, `duration` s long, under `sharing`, with `extra` lines in `[controller]`.
    fn scenario(&self, sharing: &str, duration: f64, extra: &str) -> String {
        let [a, b] = self.half;
        let (m, [cx, cy]) = (self.mass, self.com);
        // A uniform box 0.1 m thick.
        let (ixx, iyy) = (
            m * (4.0 * b * b + 0.01) / 12.0,
            m * (4.0 * a * a + 0.01) / 12.0,
        );
        let izz = m * (4.0 * a * a + 4.0 * b * b) / 12.0;
        let mut text = format!(
            "name = \"rim\"\nduration = {duration}\nphysics_step = 0.001\ncontrol_period = 0.01\n\
             gravity = \"earth\"\n[payload]\nmass = {m}\ncom = [{cx}, {cy}, -0.05]\n\
             inertia_com = [[{ixx}, 0.0, 0.0], [0.0, {iyy}, 0.0], [0.0, 0.0, {izz}]]\n"
        );
        for phi in &self.angles {
            // The rim point of the box along the direction phi.
            let (c, s) = (phi.cos(), phi.sin());
            let t = (a / c.abs().max(1e-9)).min(b / s.abs().max(1e-9));
            let (x, y) = (t * c, t * s);
            text += &format!(
                "[[agents]]\nvehicle = \"hexarotor\"\ngrasp = [{x}, {y}, 0.1]\n\
                 initial_d = [{x}, {y}, 0.1]\n"
            );
        }
        let [r0, r1, r2] = self.attitude;
        let [o0, o1, o2] = self.offset;
        text += &format!(
            "[controller]\nsharing = \"{sharing}\"\nfeedback = \"{}\"\n{extra}\n\
             [reference]\nkind = \"hold\"\nposition = [0.0, 1.0, 0.0]\n\
             attitude = [{r0}, {r1}, {r2}]\n[initial]\nposition = [{o0}, {}, {o2}]\n\
             attitude = [{r0}, {r1}, {r2}]\n",
            self.feedback,
            1.0 + o1,
        );
        text
    }
}

fn team() -> impl Strategy<Value = Team> {
    let feedback = prop_oneof![Just("p_s"), Just("own-point"), Just("margin-aware")];
    (
        (0.6..1.4f64, 0.6..1.4f64),
        2.0..12.0f64,
        (-0.3..0.3f64, -0.3..0.3f64),
        (3usize..=5, 0.0..std::f64::consts::TAU),
        proptest::collection::vec(-0.3..0.3f64, 5),
        feedback,
        vector3(0.1),
        vector3(0.05),
    )
        .prop_map(
            |(half, mass, com, (n, start), jitter, feedback, att, off)| {
                let step = std::f64::consts::TAU / n as f64;
                Team {
                    half: [half.0, half.1],
                    mass,
                    com: [com.0, com.1],
                    angles: (0..n)
                        .map(|i| start + step * (i as f64 + jitter[i]))
                        .collect(),
                    feedback,
                    attitude: att.into(),
                    offset: off.into(),
                }
            },
        )
}

/// The first tick after [`SETTLED`] whose joint allocation left the demand short.
fn first_short(ticks: &[Tick]) -> Option<(f64, f64)> {
    ticks
        .iter()
        .filter(|t| t.t >= SETTLED)
        .flat_map(|t| {
            t.agents
                .iter()
                .filter(|a| a.alive)
                .map(|a| (t.t, a.shortfall))
        })
        .find(|(_, s)| *s > REALISED_RTOL)
}

/// `(SAMPLED_GAIN / T) M − D + 1e-9 ‖M‖ I` for the true composite and the team's damping
/// `D = Σ_i D_i` at the scenario's gains (each vehicle's true centre of mass under own-point and
/// margin-aware feedback, `κ = 1`), payload frame.
fn sampled_margin(s: &Scenario) -> Matrix6<f64> {
    let c = &s.controller;
    let k = Matrix6::from_diagonal(&Vector6::from_column_slice(&c.k));
    let d: Matrix6<f64> = s
        .team()
        .unwrap()
        .iter()
        .map(|(_, m)| match c.feedback {
            Feedback::MeasurementPoint => k,
            Feedback::OwnPoint | Feedback::MarginAware => {
                let g = point_to_reference(&m.centre);
                g * k * g.transpose()
            }
        })
        .sum();
    let m = Mission::new(s)
        .unwrap()
        .plant()
        .body()
        .mass_matrix(&Rotation3::identity());
    m * (SAMPLED_GAIN / s.control_period) - d + Matrix6::identity() * (1e-9 * m.norm())
}

fn fly(scenario: &Scenario) -> Vec<Tick> {
    let mut mission = Mission::new(scenario).unwrap();
    let mut ticks = Vec::new();
    while !mission.finished() {
        ticks.push(mission.step().unwrap());
    }
    ticks
}

proptest! {
    #![proptest_config(crate::common::cases(96))]

    /// On every team whose hover and reference tests pass, the centralized baseline realises
    /// its demand on every tick after the start's transient.
    #[test]
    fn the_centralized_baseline_realises_its_demand_on_carriable_teams(team in team()) {
        let s = Scenario::from_toml(&team.scenario("centralized", 8.0, "")).unwrap();
        prop_assume!(hover(&s).unwrap().carriable);
        prop_assume!(along_reference(&s, REFERENCE_STEP).unwrap().carriable);
        let d = derive(&s).unwrap();
        prop_assert!(d.rate <= d.sampled_rate * (1.0 + 1e-12));
        // Independently of the eigensolver the rule uses: T λ_max(M⁻¹ D) ≤ SAMPLED_GAIN on the
        // loaded composite iff (SAMPLED_GAIN / T) M − D is positive semi-definite.
        let margin = sampled_margin(&s);
        prop_assert!(margin.cholesky().is_some(), "{margin}");
        let ticks = fly(&s);
        prop_assert!(first_short(&ticks).is_none(), "{:?} short: {}", first_short(&ticks), team.scenario("centralized", 8.0, ""));
    }

    /// At hover the per-tick oracle and the hover test agree: a mission that starts on its
    /// hold reference at rest, with the centralized estimate at the truth, demands the hover
    /// wrench on its first tick, and the oracle's answer for it is the hover test's.
    #[test]
    fn the_per_tick_oracle_agrees_with_the_hover_test_at_hover(team in team()) {
        let s = Scenario::from_toml(&team.scenario("centralized", 0.01, "")).unwrap();
        // The truth, shared over the team about P_s: with every first point at P_s the
        // centralized estimate starts as the sum of the agents', the truth.
        let truth = Mission::new(&s).unwrap().plant().body().parameter_vector();
        let share: Vec<String> = truth.iter().map(|x| format!("{}", x / team.angles.len() as f64)).collect();
        let mut at_rest = team.clone();
        at_rest.offset = [0.0; 3];
        let text = at_rest
            .scenario("centralized", 0.01, &format!("initial_a = [{}]", share.join(", ")))
            .lines()
            .map(|l| if l.starts_with("initial_d") { "initial_d = [0.0, 0.0, 0.0]" } else { l })
            .collect::<Vec<_>>()
            .join("\n");
        let s = Scenario::from_toml(&text).unwrap();
        let check = hover(&s).unwrap();
        let tick = fly(&s).remove(0);
        let team_check = tick.team.expect("the oracle is on");
        let hover_demand = Vector6::from_column_slice(&check.demand);
        if check.carriable {
            // The joint allocation realises the hover wrench (to its regularization's bias).
            let off = tick.total_body - hover_demand;
            prop_assert!(linear(&off).norm() + angular(&off).norm() <= 1e-6 * hover_demand.norm(),
                "realised {:?} against the hover wrench {hover_demand:?}", tick.total_body);
        }
        prop_assert_eq!(team_check.short, !check.carriable);
        prop_assert!((team_check.shortfall - check.shortfall).abs() <= 1e-9);
    }
}

/// The team a new user wrote: three hexarotors, no loss, the law's keys left out but
/// `sharing`. Flown on gains that ignore the sampled loop, the baseline's damping about `P_s`
/// made `T λ_max(M⁻¹ D)` = 3.2 on the loaded composite: a limit cycle, 25–40 % short on every
/// tick and 3.3 cm off at 30 s. On the default feedback and the derived gains it realises every
/// tick after the start and holds the payload.
#[test]
fn the_centralized_three_is_realised_after_the_start() {
    let s = Scenario::from_toml(CENTRALIZED_THREE).unwrap();
    let d = derive(&s).unwrap();
    assert!(d.rate <= d.sampled_rate * (1.0 + 1e-12));
    let ticks = fly(&s);
    assert_eq!(first_short(&ticks), None);
    let last = ticks.last().unwrap();
    assert!(
        last.tracking.position_error.norm() < 1e-3,
        "{:?}",
        last.tracking.position_error
    );
}

const CENTRALIZED_THREE: &str = r#"
name = "centralized-three"
duration = 10.0
physics_step = 0.001
control_period = 0.01
gravity = "earth"
[payload]
mass = 6.680858180833136
com = [0.22970140728254262, 0.1643335891303137, -0.060332075097721594]
inertia_com = [[2.3655862148336713, 0.0, 0.0], [0.0, 5.013090493422685, 0.0], [0.0, 0.0, 7.306131051950001]]
[[agents]]
vehicle = "hexarotor"
grasp = [1.4949283084238991, 0.2798779569328684, 0.12762483985956455]
initial_d = [1.4949283084238991, 0.2798779569328684, 0.12762483985956455]
[[agents]]
vehicle = "hexarotor"
grasp = [-0.34171917473406405, -1.0227240346776814, 0.12762483985956455]
initial_d = [-0.34171917473406405, -1.0227240346776814, 0.12762483985956455]
[[agents]]
vehicle = "hexarotor"
grasp = [0.8253072715134079, -1.0227240346776814, 0.12762483985956455]
initial_d = [0.8253072715134079, -1.0227240346776814, 0.12762483985956455]
[controller]
sharing = "centralized"
[reference]
kind = "hold"
position = [0.0, 1.0, 0.0]
attitude = [0.0, 0.0, 0.0]
[initial]
position = [-0.02641022023355165, 0.9627084045889349, -0.027221871547071883]
attitude = [0.0026883003040809247, 0.04326966092120561, 0.001465252216128185]
"#;
