//! How the team's parameters are split among the agents (docs/model.md §6–7).
//!
//! The proof needs only that the agents' shares add up to the truth and that each agent's
//! adaptation gain is constant and positive definite: the split itself is set by each agent's
//! first estimate and gain, not by the law.
//!
//! - [`Sharing::Equal`] (the paper's): every agent starts from the same estimate and gain about
//!   `P_s`, so their estimates stay equal and each carries `1/n` of the wrench about `P_s` —
//!   through a lever from its own point, at the cost of a local torque `(c − r_i) × f/n`.
//! - [`Sharing::OwnPoint`]: the team's estimate and gain are read about each agent's nominal
//!   point `d_i⁰` (its first grasp estimate), `θ_i(0)` and `Γ_θ`, and moved to `P_s` once:
//!   `â_i(0) = T(d_i⁰) θ_i(0)`, `Γ_{a,i} = T(d_i⁰) Γ_θ T(d_i⁰)ᵀ` ([`cotransport_model::point_shift`]).
//!   Mass an agent learns is then added at its own point, where holding it takes no local torque.

use cotransport_model::{ParamVector, point_shift};
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

use crate::Matrix10;

/// How the team's inertial parameters are split among the agents.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Sharing {
    /// The same estimate and gain about `P_s` for every agent (the paper's).
    Equal,
    /// The estimate and gain about each agent's own nominal point (docs/model.md, agent-frame
    /// sharing): the default.
    #[default]
    OwnPoint,
    /// **Needs communication**: one estimate of the whole composite (the sum of the agents'
    /// own-point starts, with the sum of their gains) and the team's total wrench allocated
    /// jointly over every living actuator ([`crate::Centralized`], docs/model.md §8). The upper bound
    /// a decentralized split is measured against; never a default.
    Centralized,
}

impl Sharing {
    /// The name used in scenario files (`"equal"`, `"own-point"`, `"centralized"`).
    pub fn name(&self) -> &'static str {
        match self {
            Self::Equal => "equal",
            Self::OwnPoint => "own-point",
            Self::Centralized => "centralized",
        }
    }

    /// Whether the agents must communicate ([`Sharing::Centralized`]): a baseline, not a
    /// decentralized law.
    pub fn needs_communication(&self) -> bool {
        matches!(self, Self::Centralized)
    }

    /// One agent's adaptation gain `Γ_{a,i}` and first estimate `â_i(0)`, both about `P_s`, from
    /// the team's `gamma` and `first` and the agent's nominal point `d0` (payload frame, m).
    /// [`Sharing::Equal`] takes `gamma` and `first` as given about `P_s`; [`Sharing::OwnPoint`]
    /// reads them about `d0` and moves them: `(T Γ Tᵀ, T θ)` with `T = T(d0)`;
    /// [`Sharing::Centralized`] does the same (its one estimate and gain are the team's sums). The gain is formed
    /// once, here; it stays symmetric positive definite because `T` is invertible.
    pub fn agent_start(
        &self,
        gamma: &Matrix10,
        first: &ParamVector,
        d0: &Vector3<f64>,
    ) -> (Matrix10, ParamVector) {
        match self {
            Self::Equal => (*gamma, *first),
            Self::OwnPoint | Self::Centralized => {
                let t = point_shift(d0);
                let g = t * gamma * t.transpose();
                ((g + g.transpose()) * 0.5, t * first)
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use cotransport_model::InertialParams;
    use nalgebra::{Matrix3, SMatrix};

    /// Own-point sharing's first estimate is a body at the agent's point: its mass at `d0`.
    #[test]
    fn own_point_start_is_a_mass_at_the_agents_point() {
        let d0 = Vector3::new(-0.8, 1.2, 0.1);
        let theta =
            ParamVector::from_column_slice(&[10.0, 0.0, 0.0, 0.0, 3.0, 0.0, 0.0, 3.0, 0.0, 5.0]);
        let gamma = Matrix10::from_diagonal(&SMatrix::<f64, 10, 1>::from_column_slice(&[
            4.0, 1e-3, 1e-3, 1e-3, 2.0, 0.5, 0.5, 2.0, 0.5, 2.0,
        ]));
        let (g, a) = Sharing::OwnPoint.agent_start(&gamma, &theta, &d0);
        let body = InertialParams::from_vector(&a).unwrap();
        assert!((body.mass() - 10.0).abs() <= 1e-12);
        assert!((body.com() - d0).norm() <= 1e-12);
        assert!(
            (body.inertia_com() - Matrix3::from_diagonal(&Vector3::new(3.0, 3.0, 5.0))).norm()
                <= 1e-12
        );
        assert!(g.cholesky().is_some());
        assert_eq!(g, g.transpose());
        assert_eq!(
            Sharing::Equal.agent_start(&gamma, &theta, &d0),
            (gamma, theta)
        );
    }
}
