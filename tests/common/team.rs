//! Strategies for teams: a true composite, agents with random gains and estimates, a state and
//! a reference.

use cotransport::control::{
    Agent, AgentOptions, EstimateRates, Estimates, Feedback, Gains, LawOutput, Matrix10, Sharing,
    TeamMember,
};
use cotransport::model::strategies::{
    body_state, inertial_params, param_vector, placement, reference, twist, vector3,
};
use cotransport::model::{BodyState, Composite, Gravity, Part, Reference, RigidBody};
use nalgebra::{SMatrix, Vector3, Vector6};
use proptest::prelude::*;

/// A random symmetric positive definite `N×N` matrix `scale (L Lᵀ + 0.05 I)`, `L` entries in
/// `[−1, 1]`.
pub fn spd<const N: usize>(scale: f64) -> impl Strategy<Value = SMatrix<f64, N, N>> {
    proptest::collection::vec(-1.0..1.0f64, N * N).prop_map(move |v| {
        let l = SMatrix::<f64, N, N>::from_column_slice(&v);
        (l * l.transpose() + SMatrix::<f64, N, N>::identity() * 0.05) * scale
    })
}

/// Random gains with the given `β` and feedback; `gamma_a` is the team's `Γ` (about `P_s`) or
/// `Γ_θ` (about the agent's point), as the sharing reads it.
pub fn gains(beta: f64, feedback: Feedback) -> impl Strategy<Value = Gains> {
    (spd::<6>(10.0), spd::<10>(0.2), spd::<3>(0.05)).prop_map(move |(k, gamma_a, gamma_d)| Gains {
        beta,
        k,
        feedback,
        gamma_a: Matrix10::from(gamma_a),
        gamma_d,
        kappa_min: 0.05,
    })
}

/// The two choices of docs/model.md §7.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Mode {
    pub sharing: Sharing,
    pub feedback: Feedback,
}

impl Mode {
    /// The paper's law: equal shares, `−K s` about `P_s`.
    pub const PAPER: Self = Self {
        sharing: Sharing::Equal,
        feedback: Feedback::MeasurementPoint,
    };
    /// Own-point shares with margin-aware feedback (each agent's torque damping scaled by its
    /// own `κ_i`, drawn in `[0, 1]` and clamped to `[κ_min, 1]`).
    pub const MARGIN_AWARE: Self = Self {
        sharing: Sharing::OwnPoint,
        feedback: Feedback::MarginAware,
    };
    /// Every combination of docs/model.md §7.
    pub const ALL: [Self; 4] = [
        Self::PAPER,
        Self {
            sharing: Sharing::Equal,
            feedback: Feedback::OwnPoint,
        },
        Self {
            sharing: Sharing::OwnPoint,
            feedback: Feedback::MeasurementPoint,
        },
        Self {
            sharing: Sharing::OwnPoint,
            feedback: Feedback::OwnPoint,
        },
    ];
}

/// A team case: the true body, each agent's true point, the agents, a state, a reference, a
/// realisation error per agent and which agents are alive.
#[derive(Debug, Clone)]
pub struct TeamCase {
    pub body: RigidBody,
    pub points: Vec<Vector3<f64>>,
    pub agents: Vec<Agent>,
    pub state: BodyState,
    pub reference: Reference,
    pub errors: Vec<Vector6<f64>>,
    pub alive: Vec<bool>,
    /// Each agent's nominal point `d_i⁰` (what own-point sharing formed its gain about), m.
    pub nominal: Vec<Vector3<f64>>,
    /// Each agent's `Γ_θ` (own-point sharing) or `Γ_a` (equal sharing) before the shift.
    pub gamma_theta: Vec<Matrix10>,
    pub mode: Mode,
}

impl TeamCase {
    pub fn members(&self) -> Vec<TeamMember<'_>> {
        self.agents
            .iter()
            .zip(&self.points)
            .zip(&self.alive)
            .map(|((agent, point), alive)| TeamMember {
                agent,
                point: *point,
                alive: *alive,
            })
            .collect()
    }
}

/// Teams of 1 to 12 agents on a random composite under the paper's law. With `same_gains`
/// every agent has the same gains; with `losses` some agents (never all) are dead.
pub fn team(same_gains: bool, losses: bool) -> impl Strategy<Value = TeamCase> {
    team_in(Mode::PAPER, same_gains, losses)
}

/// [`team`] under the sharing and feedback of `mode`. Each agent's estimates are random (its
/// `d̂_i` anywhere within 2 m, not its true point), and under own-point sharing its gain is
/// `T(d_i⁰) Γ_θ T(d_i⁰)ᵀ` about a random nominal point `d_i⁰` of its own.
pub fn team_in(mode: Mode, same_gains: bool, losses: bool) -> impl Strategy<Value = TeamCase> {
    (1usize..=12, 0.1..5.0f64, super::gravity()).prop_flat_map(move |(n, beta, g)| {
        let agent_gains = if same_gains {
            gains(beta, mode.feedback)
                .prop_map(move |k| vec![k; n])
                .boxed()
        } else {
            proptest::collection::vec(gains(beta, mode.feedback), n).boxed()
        };
        let alive = if losses {
            (proptest::collection::vec(any::<bool>(), n), 0..n)
                .prop_map(|(mut a, keep)| {
                    a[keep] = true;
                    a
                })
                .boxed()
        } else {
            Just(vec![true; n]).boxed()
        };
        (
            inertial_params(),
            proptest::collection::vec((inertial_params(), placement()), n),
            agent_gains,
            proptest::collection::vec((param_vector(), vector3(2.0), vector3(2.0)), n),
            body_state(),
            reference(),
            proptest::collection::vec(twist(50.0, 50.0), n),
            alive,
            proptest::collection::vec(0.0..=1.0f64, n),
        )
            .prop_map(
                move |(
                    payload,
                    vehicles,
                    gains,
                    estimates,
                    state,
                    reference,
                    errors,
                    alive,
                    kappas,
                )| {
                    let mut composite = Composite::new(payload);
                    let mut points = Vec::with_capacity(n);
                    for (i, (params, placement)) in vehicles.into_iter().enumerate() {
                        points.push(placement.position + placement.rotation * params.com());
                        composite.attach(Part {
                            name: format!("vehicle {i}"),
                            params,
                            placement,
                        });
                    }
                    let body = RigidBody::new(&composite.params().expect("consistent parts"), g);
                    let gamma_theta: Vec<Matrix10> = gains.iter().map(|k| k.gamma_a).collect();
                    let nominal: Vec<Vector3<f64>> = estimates.iter().map(|e| e.2).collect();
                    let agents = gains
                        .into_iter()
                        .zip(estimates)
                        .zip(kappas)
                        .map(|((mut k, (a, d, d0)), kappa)| {
                            k.gamma_a = mode.sharing.agent_start(&k.gamma_a, &a, &d0).0;
                            let mut agent =
                                Agent::new(k, g, Estimates { a, d }, AgentOptions::default())
                                    .expect("valid");
                            agent.set_kappa(kappa);
                            agent
                        })
                        .collect();
                    TeamCase {
                        body,
                        points,
                        agents,
                        state,
                        reference,
                        errors,
                        alive,
                        nominal,
                        gamma_theta,
                        mode,
                    }
                },
            )
    })
}

/// The gravity every agent of the case was built with.
pub fn gravity_of(case: &TeamCase) -> Gravity {
    case.body.gravity
}

/// The law's adaptation rates with the sign of the parameter rates (`flip_a`) and/or the grasp
/// rates (`flip_d`) flipped: a deliberately broken law the checks must catch.
pub fn flipped_rates(
    flip_a: bool,
    flip_d: bool,
) -> impl Fn(&Agent, &BodyState, &Reference, &LawOutput) -> EstimateRates {
    move |agent, state, reference, out| {
        let mut r = agent.rates(state, reference, out);
        if flip_a {
            r.a = -r.a;
        }
        if flip_d {
            r.d = -r.d;
        }
        r
    }
}
