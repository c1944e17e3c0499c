//! The Lyapunov function of the proof and its derivative along the true dynamics (docs/model.md §4, §7).
//!
//! ```text
//! V = ½ sᵀ M s + ½ ãᵀ Γ⁻¹ ã + ½ Σ d̃_iᵀ Γ_{d,i}⁻¹ d̃_i,   ã = Σ â_i − a,  Γ = Σ Γ_{a,i},  d̃_i = d_i − d̂_i
//! ```
//!
//! summed over the agents alive, so when an agent dies `V` is re-based on the survivors and
//! jumps. It needs the true parameters and grasp points: it is for reports and tests, never for
//! the controller.
//!
//! The parameter term is docs/model.md §4's `½ Σ (â_i − a_i*)ᵀ Γ_{a,i}⁻¹ (â_i − a_i*)` at the split
//! `a_i*` of the truth that makes it least. Every constant split with `Σ a_i* = a` gives a valid
//! `V` with the same `V̇` (the term's rate is `−(Σ â_i − a)ᵀ Yᵀ s` whatever the split), so the
//! proof never needed one. Minimising over the splits (`a_i* = â_i + Γ_{a,i} λ`,
//! `λ = Γ⁻¹(a − Σ â_i)`) leaves `½ ãᵀ Γ⁻¹ ã`, whose rate `ãᵀ Γ⁻¹ Σ â̇_i = −ãᵀ Γ⁻¹ Σ Γ_{a,i} Yᵀ s
//! = −ãᵀ Yᵀ s` is the same again: the team adapts its total like one agent of gain `Γ`. With
//! equal gains and equal estimates (the paper's case) this is exactly `½ Σ ã_iᵀ Γ_a⁻¹ ã_i` with
//! `ã_i = â_i − a/n`, and it is never above that form. Under own-point sharing the `a/n` split
//! would be a large constant (each agent's first moment about its own point is far from
//! `a/n`'s), so this form is the one a figure of `V` can be read from.
//!
//! [`lyapunov_rate`] computes `V̇` from the physics, not from the proof: the acceleration comes from
//! the true body's forward dynamics under the wrenches the agents actually put on it, `Ṁ` from
//! `ΩM − MΩ`, and the estimate rates from the adaptation law given to it. The proof's prediction
//! `−Σ sᵀ D_i s + sᵀ Σ Δw_i` (`D_i = K_i`, or `G_i K_i G_iᵀ` for own-point feedback) is returned
//! beside it, so a test can compare them.

use cotransport_model::dynamics::{angular, linear, stack, twist_omega};
use cotransport_model::{BodyState, ParamVector, Reference, RigidBody};
use nalgebra::{Cholesky, Const, Vector3, Vector6};

use crate::agent::Agent;
use crate::law::{EstimateRates, LawOutput};
use crate::{ControlError, Matrix10};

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
    /// `½ ãᵀ Γ⁻¹ ã`, `ã = Σ â_i − a`, `Γ = Σ Γ_{a,i}` (the least over the splits of `a`).
    pub parameters: f64,
    /// `½ Σ d̃_iᵀ Γ_{d,i}⁻¹ d̃_i`.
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
    /// `sᵀ M ṡ + ½ sᵀ Ṁ s + ãᵀ Γ⁻¹ Σ â̇_i − Σ d̃_iᵀ Γ_{d,i}⁻¹ ḋ̂_i` from the physics.
    pub actual: f64,
    /// `−Σ sᵀ D_i s + sᵀ Σ Δw_i`.
    pub predicted: f64,
    /// The sum of the magnitudes of the terms added up in `actual`, for relative tolerances.
    pub scale: f64,
}

fn alive<'a, 'b>(team: &'b [TeamMember<'a>]) -> impl Iterator<Item = &'b TeamMember<'a>> {
    team.iter().filter(|m| m.alive)
}

/// The common `β` of the living agents (they share `s` only if they share `β`).
fn common_beta(team: &[TeamMember<'_>]) -> Result<f64, ControlError> {
    let mut living = alive(team);
    let first = living.next().ok_or(ControlError::EmptyTeam)?;
    let beta = first.agent.gains().beta;
    if living.any(|m| m.agent.gains().beta != beta) {
        return Err(ControlError::MixedBeta);
    }
    Ok(beta)
}

/// The team's parameter error `ã = Σ_alive â_i − a`.
fn parameter_error(body: &RigidBody, team: &[TeamMember<'_>]) -> ParamVector {
    let mut error = -body.parameter_vector();
    for m in alive(team) {
        error += m.agent.estimates().a;
    }
    error
}

/// The Cholesky factor of the team's gain `Γ = Σ_alive Γ_{a,i}` (positive definite: a sum of
/// positive definite gains).
fn team_gain(team: &[TeamMember<'_>]) -> Result<Cholesky<f64, Const<10>>, ControlError> {
    let mut gain = Matrix10::zeros();
    for m in alive(team) {
        gain += m.agent.gains().gamma_a;
    }
    gain.cholesky()
        .ok_or(ControlError::NotPositiveDefinite { field: "gamma_a" })
}

/// Cholesky factor of an agent's `Γ_d` (validated positive definite at construction).
fn grasp_gain(m: &TeamMember<'_>) -> Result<Cholesky<f64, Const<3>>, ControlError> {
    m.agent
        .gains()
        .gamma_d
        .cholesky()
        .ok_or(ControlError::NotPositiveDefinite { field: "gamma_d" })
}

/// `d̃_i = d_i − d̂_i`.
fn grasp_error(m: &TeamMember<'_>) -> Vector3<f64> {
    m.point - m.agent.estimates().d
}

/// The factors `V`'s metric needs for one living set: `Γ = Σ_alive Γ_{a,i}` and each living
/// agent's `Γ_{d,i}`, with the common `β`. The gains are constant, so a caller that evaluates
/// `V` every tick forms these once per living set ([`TeamMetric::lyapunov`]) instead of once
/// per call ([`lyapunov`]); the value is the same to the bit.
#[derive(Debug, Clone)]
pub struct TeamMetric {
    beta: f64,
    gain: Cholesky<f64, Const<10>>,
    /// Per agent, its `Γ_d`'s factor if alive.
    grasp: Vec<Option<Cholesky<f64, Const<3>>>>,
}

impl TeamMetric {
    /// The factors for `team` (its living agents must share `β`).
    pub fn new(team: &[TeamMember<'_>]) -> Result<Self, ControlError> {
        let beta = common_beta(team)?;
        let gain = team_gain(team)?;
        let grasp = team
            .iter()
            .map(|m| m.alive.then(|| grasp_gain(m)).transpose())
            .collect::<Result<_, _>>()?;
        Ok(Self { beta, gain, grasp })
    }

    /// `V` for the true `body` (the whole composite, dead vehicles included), at `state`, for
    /// the team and living set this metric was formed for (another living set or team size is
    /// refused, naming `team`; the gains are the caller's to keep the same).
    pub fn lyapunov(
        &self,
        body: &RigidBody,
        state: &BodyState,
        reference: &Reference,
        team: &[TeamMember<'_>],
    ) -> Result<Lyapunov, ControlError> {
        self.lyapunov_of(body, state, reference, team.iter().copied())
    }

    /// [`Self::lyapunov`] with the team given as an iterator of its members (each agent in
    /// order), so a caller that evaluates `V` every tick needs no buffer to hold them.
    pub fn lyapunov_of<'a, I>(
        &self,
        body: &RigidBody,
        state: &BodyState,
        reference: &Reference,
        team: I,
    ) -> Result<Lyapunov, ControlError>
    where
        I: Iterator<Item = TeamMember<'a>> + Clone,
    {
        let mut members = 0;
        for (m, g) in team.clone().zip(&self.grasp) {
            members += 1;
            if m.alive != g.is_some() {
                return Err(ControlError::OtherTeam);
            }
        }
        if members != self.grasp.len() || team.clone().count() != members {
            return Err(ControlError::OtherTeam);
        }
        let s = cotransport_model::TrackingError::new(state, reference, self.beta).s;
        let mut error = -body.parameter_vector();
        for m in team.clone().filter(|m| m.alive) {
            error += m.agent.estimates().a;
        }
        let mut v = Lyapunov {
            kinetic: 0.5 * s.dot(&(body.mass_matrix(&state.rotation) * s)),
            parameters: 0.5 * error.dot(&self.gain.solve(&error)),
            grasp: 0.0,
        };
        for (m, g) in team.zip(&self.grasp) {
            if let Some(g) = g {
                let d = grasp_error(&m);
                v.grasp += 0.5 * d.dot(&g.solve(&d));
            }
        }
        Ok(v)
    }
}

/// `V` for the true `body` (the whole composite, dead vehicles included), at `state`.
pub fn lyapunov(
    body: &RigidBody,
    state: &BodyState,
    reference: &Reference,
    team: &[TeamMember<'_>],
) -> Result<Lyapunov, ControlError> {
    TeamMetric::new(team)?.lyapunov(body, state, reference, team)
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
    rates: &dyn Fn(&Agent, &BodyState, &Reference, &LawOutput) -> EstimateRates,
) -> Result<LyapunovRate, ControlError> {
    if realisation_errors.len() != team.len() {
        return Err(ControlError::Length {
            field: "realisation_errors",
            expected: team.len(),
            found: realisation_errors.len(),
        });
    }
    let metric = TeamMetric::new(team)?;
    let error = parameter_error(body, team);
    let mut total = Vector6::zeros();
    let mut outputs = Vec::with_capacity(team.len());
    for ((m, dw), grasp) in team.iter().zip(realisation_errors).zip(&metric.grasp) {
        if let Some(grasp) = grasp {
            let out = m.agent.law(state, reference)?;
            total += wrench_on_body(state, &m.point, &out.applied) + dw;
            outputs.push((m, grasp, out, dw));
        }
    }
    let r = &state.rotation;
    let xi_dot = body.forward_dynamics(r, &state.twist, &total).ok_or(
        ControlError::NotPositiveDefinite {
            field: "body mass matrix",
        },
    )?;
    let tracking = outputs[0].2.tracking;
    let s = tracking.s;
    let s_dot = xi_dot - tracking.reference_twist_rate;
    let mm = body.mass_matrix(r);
    let om = twist_omega(&state.twist);
    let m_dot = om * mm - mm * om;

    let weighted_error = metric.gain.solve(&error);
    let mut terms = vec![s.dot(&(mm * s_dot)), 0.5 * s.dot(&(m_dot * s))];
    let mut predicted = 0.0;
    for (m, grasp, out, dw) in &outputs {
        let rate = rates(m.agent, state, reference, out);
        terms.push(weighted_error.dot(&rate.a));
        terms.push(-grasp_error(m).dot(&grasp.solve(&rate.d)));
        predicted += -s.dot(&(m.agent.damping(r) * s)) + s.dot(dw);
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
        let rates = |a: &Agent, s: &BodyState, r: &Reference, o: &LawOutput| a.rates(s, r, o);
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
        // A metric formed once gives the same V to the bit, and only for its own living set.
        let metric = TeamMetric::new(&one).unwrap();
        assert_eq!(metric.lyapunov(&body, &state, &r, &one).unwrap(), v);
        for other in [&both[..], &one[..1]] {
            let e = metric.lyapunov(&body, &state, &r, other).unwrap_err();
            assert!(matches!(e, ControlError::OtherTeam), "{e}");
        }
    }
}
