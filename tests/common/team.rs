//! Strategies for teams: a true composite, agents with random gains and estimates, a state and
//! a reference.

use cotransport::control::{Agent, AgentOptions, Estimates, Gains, Matrix10, TeamMember};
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

/// Random gains with the given `β`.
pub fn gains(beta: f64) -> impl Strategy<Value = Gains> {
    (spd::<6>(10.0), spd::<10>(0.2), spd::<3>(0.05)).prop_map(move |(k, gamma_a, gamma_d)| Gains {
        beta,
        k,
        gamma_a: Matrix10::from(gamma_a),
        gamma_d,
    })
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

/// Teams of 1 to 12 agents on a random composite. With `same_gains` every agent has the same
/// gains; with `losses` some agents (never all) are dead.
pub fn team(same_gains: bool, losses: bool) -> impl Strategy<Value = TeamCase> {
    (1usize..=12, 0.1..5.0f64, super::gravity()).prop_flat_map(move |(n, beta, g)| {
        let agent_gains = if same_gains {
            gains(beta).prop_map(move |k| vec![k; n]).boxed()
        } else {
            proptest::collection::vec(gains(beta), n).boxed()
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
            proptest::collection::vec((param_vector(), vector3(2.0)), n),
            body_state(),
            reference(),
            proptest::collection::vec(twist(50.0, 50.0), n),
            alive,
        )
            .prop_map(
                move |(payload, vehicles, gains, estimates, state, reference, errors, alive)| {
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
                    let agents = gains
                        .into_iter()
                        .zip(estimates)
                        .map(|(k, (a, d))| {
                            Agent::new(k, g, Estimates { a, d }, AgentOptions::default())
                                .expect("valid")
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
                    }
                },
            )
    })
}

/// The gravity every agent of the case was built with.
pub fn gravity_of(case: &TeamCase) -> Gravity {
    case.body.gravity
}
