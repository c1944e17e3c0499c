//! The Lyapunov function of the proof and its derivative along the true dynamics (MODEL.md §4).
//!
//! ```text
//! V = ½ sᵀ M s + ½ Σ ã_iᵀ Γ_a⁻¹ ã_i + ½ Σ d̃_iᵀ Γ_d⁻¹ d̃_i,   ã_i = â_i − a/n,  d̃_i = d_i − d̂_i
//! ```
//!
//! summed over the agents alive; `n` counts them, so when an agent dies `V` is re-based on the
//! survivors and jumps. It needs the true parameters and grasp points: it is for reports and tests,
//! never for the controller.
//!
//! [`lyapunov_rate`] computes `V̇` from the physics, not from the proof: the acceleration comes from
//! the true body's forward dynamics under the wrenches the agents actually put on it, `Ṁ` from
//! `ΩM − MΩ`, and the estimate rates from the adaptation law given to it. The proof's prediction
//! `−sᵀ(Σ K_i)s + sᵀ Σ Δw_i` is returned beside it, so a test can compare them.

use cotransport_model::dynamics::{angular, linear, stack, twist_omega};
use cotransport_model::{BodyState, ParamVector, Reference, RigidBody};
use nalgebra::{Cholesky, Const, Vector3, Vector6};

use crate::ControlError;
use crate::agent::{Agent, EstimateRates, LawOutput};

/// One agent as the truth sees it.
#[derive(Debug, Clone, Copy)]
pub struct TeamMember<'a> {
    /// The agent.
    pub agent: &'a Agent,
    /// Its true point `d_i` (its centre of mass) relative to `P_s`, payload frame, m.
    pub point: Vector3<f64>,
    /// Whether it is alive; a dead agent applies nothing and leaves `V`.
    pub alive: bool,
}

/// The terms of `V`, J.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Lyapunov {
    /// `½ sᵀ M s`.
    pub kinetic: f64,
    /// `½ Σ ã_iᵀ Γ_a⁻¹ ã_i`.
    pub parameters: f64,
    /// `½ Σ d̃_iᵀ Γ_d⁻¹ d̃_i`.
    pub grasp: f64,
}

impl Lyapunov {
    /// `V`, J.
    pub fn value(&self) -> f64 {
        self.kinetic + self.parameters + self.grasp
    }
}

/// `V̇` along the true dynamics, and the proof's prediction of it, W.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LyapunovRate {
    /// `sᵀ M ṡ + ½ sᵀ Ṁ s + Σ ã_iᵀ Γ_a⁻¹ â̇_i − Σ d̃_iᵀ Γ_d⁻¹ ḋ̂_i` from the physics.
    pub actual: f64,
    /// `−sᵀ (Σ K_i) s + sᵀ Σ Δw_i`.
    pub predicted: f64,
    /// The sum of the magnitudes of the terms added up in `actual`, for relative tolerances.
    pub scale: f64,
}

fn alive<'a, 'b>(team: &'b [TeamMember<'a>]) -> impl Iterator<Item = &'b TeamMember<'a>> {
    team.iter().filter(|m| m.alive)
}

/// The common `β` of the living agents (they share `s` only if they share `β`).
fn common_beta(team: &[TeamMember<'_>]) -> Result<(f64, usize), ControlError> {
    let mut living = alive(team);
    let first = living.next().ok_or(ControlError::EmptyTeam)?;
    let beta = first.agent.gains().beta;
    let mut n = 1;
    for m in living {
        if m.agent.gains().beta != beta {
            return Err(ControlError::MixedBeta);
        }
        n += 1;
    }
    Ok((beta, n))
}

/// Cholesky factors of an agent's `Γ_a` and `Γ_d`.
type GammaFactors = (Cholesky<f64, Const<10>>, Cholesky<f64, Const<3>>);

/// Factors an agent's `Γ_a` and `Γ_d` (validated positive definite at construction).
fn gamma_factors(m: &TeamMember<'_>) -> Result<GammaFactors, ControlError> {
    let g = m.agent.gains();
    let ga = g
        .gamma_a
        .cholesky()
        .ok_or(ControlError::NotPositiveDefinite { field: "gamma_a" })?;
    let gd = g
        .gamma_d
        .cholesky()
        .ok_or(ControlError::NotPositiveDefinite { field: "gamma_d" })?;
    Ok((ga, gd))
}

/// `ã_i = â_i − a/n` and `d̃_i = d_i − d̂_i`.
fn errors(m: &TeamMember<'_>, share: &ParamVector) -> (ParamVector, Vector3<f64>) {
    let e = m.agent.estimates();
    (e.a - share, m.point - e.d)
}

/// `V` for the true `body` (the whole composite, dead vehicles included), at `state`.
pub fn lyapunov(
    body: &RigidBody,
    state: &BodyState,
    reference: &Reference,
    team: &[TeamMember<'_>],
) -> Result<Lyapunov, ControlError> {
    let (beta, n) = common_beta(team)?;
    let s = cotransport_model::TrackingError::new(state, reference, beta).s;
    let share = body.parameter_vector() / n as f64;
    let mut v = Lyapunov {
        kinetic: 0.5 * s.dot(&(body.mass_matrix(&state.rotation) * s)),
        parameters: 0.0,
        grasp: 0.0,
    };
    for m in alive(team) {
        let (at, dt) = errors(m, &share);
        let (ga, gd) = gamma_factors(m)?;
        v.parameters += 0.5 * at.dot(&ga.solve(&at));
        v.grasp += 0.5 * dt.dot(&gd.solve(&dt));
    }
    Ok(v)
}

/// The wrench agent `m` puts on the body about `P_s` (world frame) when it applies `applied`
/// about its true point: `[f; τ + (R d_i) × f]`.
pub fn wrench_on_body(
    state: &BodyState,
    point: &Vector3<f64>,
    applied: &Vector6<f64>,
) -> Vector6<f64> {
    let f = linear(applied);
    stack(&f, &(angular(applied) + (state.rotation * point).cross(&f)))
}

/// `V̇` along the true dynamics when each living agent's wrench about `P_s` is realised with
/// the error `realisation_errors[i]` (world frame, N and N·m; zeros for exact realisation), and
/// the estimates move at `rates` (pass [`Agent::rates`] for the real law).
pub fn lyapunov_rate(
    body: &RigidBody,
    state: &BodyState,
    reference: &Reference,
    team: &[TeamMember<'_>],
    realisation_errors: &[Vector6<f64>],
    rates: &dyn Fn(&Agent, &BodyState, &LawOutput) -> EstimateRates,
) -> Result<LyapunovRate, ControlError> {
    if realisation_errors.len() != team.len() {
        return Err(ControlError::Length {
            field: "realisation_errors",
            expected: team.len(),
            found: realisation_errors.len(),
        });
    }
    let (_, n) = common_beta(team)?;
    let share = body.parameter_vector() / n as f64;
    let mut total = Vector6::zeros();
    let mut outputs = Vec::with_capacity(team.len());
    for (m, dw) in team.iter().zip(realisation_errors) {
        if m.alive {
            let out = m.agent.law(state, reference)?;
            total += wrench_on_body(state, &m.point, &out.applied) + dw;
            outputs.push((m, out, dw));
        }
    }
    let r = &state.rotation;
    let xi_dot = body.forward_dynamics(r, &state.twist, &total).ok_or(
        ControlError::NotPositiveDefinite {
            field: "body mass matrix",
        },
    )?;
    let tracking = outputs[0].1.tracking;
    let s = tracking.s;
    let s_dot = xi_dot - tracking.reference_twist_rate;
    let mm = body.mass_matrix(r);
    let om = twist_omega(&state.twist);
    let m_dot = om * mm - mm * om;

    let mut terms = vec![s.dot(&(mm * s_dot)), 0.5 * s.dot(&(m_dot * s))];
    let mut predicted = 0.0;
    for (m, out, dw) in &outputs {
        let (ga, gd) = gamma_factors(m)?;
        let rate = rates(m.agent, state, out);
        let (at, dt) = errors(m, &share);
        terms.push(at.dot(&ga.solve(&rate.a)));
        terms.push(-dt.dot(&gd.solve(&rate.d)));
        predicted += -s.dot(&(m.agent.gains().k * s)) + s.dot(dw);
    }
    Ok(LyapunovRate {
        actual: terms.iter().sum(),
        predicted,
        scale: terms.iter().map(|t| t.abs()).sum(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{AgentOptions, Estimates, Gains};
    use cotransport_model::{Gravity, paper};
    use nalgebra::Rotation3;

    #[test]
    fn a_team_without_living_agents_is_refused() {
        let body = RigidBody::new(&paper::payload().unwrap(), Gravity::EARTH);
        let state = BodyState {
            position: Vector3::zeros(),
            rotation: Rotation3::identity(),
            twist: Vector6::zeros(),
        };
        let r = Reference::hold(Vector3::zeros(), Rotation3::identity());
        assert_eq!(
            lyapunov(&body, &state, &r, &[]).unwrap_err(),
            ControlError::EmptyTeam
        );
        let agent = Agent::new(
            Gains::default(),
            Gravity::EARTH,
            Estimates {
                a: ParamVector::zeros(),
                d: Vector3::zeros(),
            },
            AgentOptions::default(),
        )
        .unwrap();
        let dead = [TeamMember {
            agent: &agent,
            point: Vector3::zeros(),
            alive: false,
        }];
        let rates = |a: &Agent, s: &BodyState, o: &LawOutput| a.rates(s, o);
        let e = lyapunov_rate(&body, &state, &r, &dead, &[Vector6::zeros()], &rates).unwrap_err();
        assert_eq!(e.to_string(), "the team has no living agent");
        let e = lyapunov_rate(&body, &state, &r, &dead, &[], &rates).unwrap_err();
        assert!(matches!(e, ControlError::Length { .. }), "{e}");
    }

    #[test]
    fn v_is_rebased_on_the_survivors() {
        // Two agents with exact shares a/2; after one dies the survivor's share error is a/2.
        let payload = paper::payload().unwrap();
        let body = RigidBody::new(&payload, Gravity::EARTH);
        let a = body.parameter_vector();
        let gains = Gains::default();
        let make = || {
            Agent::new(
                gains,
                Gravity::EARTH,
                Estimates {
                    a: a / 2.0,
                    d: Vector3::zeros(),
                },
                AgentOptions::default(),
            )
            .unwrap()
        };
        let (a1, a2) = (make(), make());
        let state = BodyState {
            position: Vector3::zeros(),
            rotation: Rotation3::identity(),
            twist: Vector6::zeros(),
        };
        let r = Reference::hold(Vector3::zeros(), Rotation3::identity());
        let both = [
            TeamMember {
                agent: &a1,
                point: Vector3::zeros(),
                alive: true,
            },
            TeamMember {
                agent: &a2,
                point: Vector3::zeros(),
                alive: true,
            },
        ];
        assert_eq!(lyapunov(&body, &state, &r, &both).unwrap().value(), 0.0);
        let one = [
            both[0],
            TeamMember {
                alive: false,
                ..both[1]
            },
        ];
        let v = lyapunov(&body, &state, &r, &one).unwrap();
        let half = a / 2.0;
        let expected = 0.5 * half.dot(&gains.gamma_a.cholesky().unwrap().solve(&half));
        assert!((v.parameters - expected).abs() <= 1e-12 * expected);
    }
}
