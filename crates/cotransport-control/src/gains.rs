//! The gains of one agent, with units and typical ranges, and their validation.

use nalgebra::{Matrix3, Matrix6, SMatrix, Vector3, Vector6};
use serde::{Deserialize, Serialize};

use crate::ControlError;

/// A 10×10 matrix (the parameter adaptation gain).
pub type Matrix10 = cotransport_model::ParamMatrix;

/// Where the damping `K` acts (docs/model.md §7a).
///
/// - [`Feedback::MeasurementPoint`] (`"p_s"`, the paper's law): `−K s` about `P_s`; at the
///   agent's own point that is `−K s` plus the lever arm `−(R d̂_i) × (K s)_f`.
/// - [`Feedback::OwnPoint`] (`"own-point"`): `−G_i K G_iᵀ s` with `G_i = [I 0; (R d̂_i)× I]`:
///   `G_iᵀ s` is the composite error seen at the agent's point, and the agent applies `−K G_iᵀ s`
///   there, with no lever arm. `V̇ = −Σ (G_iᵀ s)ᵀ K (G_iᵀ s) ≤ 0` still holds exactly.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum Feedback {
    /// `−K s` about the measurement point `P_s` (the paper's law).
    #[serde(rename = "p_s")]
    MeasurementPoint,
    /// `−G_i K G_iᵀ s`: the damping acts at the agent's own (estimated) point.
    #[serde(rename = "own-point")]
    OwnPoint,
    /// Own-point feedback whose rotational damping each agent weighs by its own actuators'
    /// margin: `−G_i S_i K S_i G_iᵀ s`, `S_i = diag(I, √κ_i I)`, with `κ_i ∈ [κ_min, 1]` the
    /// largest fraction of `K`'s torque block whose wrench its own allocator realises this tick
    /// ([`crate::Agent::step_with`]). `V̇ = −Σ (G_iᵀ s)ᵀ S_i K S_i (G_iᵀ s) ≤ 0` whatever the
    /// `κ_i`: `K` does not enter `V`. An agent near its idle thrust has little roll and pitch
    /// authority; it then damps rotation through its force (the lever arm to `P_s`), which
    /// costs thrust it has, instead of through local torque it lacks. The default.
    #[default]
    #[serde(rename = "margin-aware")]
    MarginAware,
}

impl Feedback {
    /// The name used in scenario files (`"p_s"`, `"own-point"`, `"margin-aware"`).
    pub fn name(&self) -> &'static str {
        match self {
            Self::MeasurementPoint => "p_s",
            Self::OwnPoint => "own-point",
            Self::MarginAware => "margin-aware",
        }
    }
}

/// One agent's gains (docs/model.md §3–4).
///
/// ```
/// use cotransport_control::Gains;
/// let g = Gains { beta: 2.0, ..Gains::default() };
/// assert!(g.validate().is_ok());
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Gains {
    /// `β` > 0, 1/s: once `s = 0` the position and attitude errors decay as `e^{−βt}`.
    /// Typical 0.5–5; it must be the same for every agent of a team (they share `s`).
    pub beta: f64,
    /// `K`, symmetric positive definite, 6×6, acting on `s = [s_v; s_ω]`: the top-left block in
    /// N·s/m, the bottom-right in N·m·s/rad. Each agent's share of the damping; the team's is
    /// `n K`. Typical diagonal 1–50 per agent for a 5–20 kg payload.
    pub k: Matrix6<f64>,
    /// Where `K` acts: about `P_s` (the paper's law, default) or at the agent's own point.
    pub feedback: Feedback,
    /// `Γ_a`, symmetric positive definite, 10×10: adaptation gain of `â_i`. The Lyapunov function
    /// is in joules, so a diagonal entry has units of `[a_k]²/J` (kg²/J for the mass, kg²m²/J for
    /// the first moments, kg²m⁴/J for the inertia entries). Typical 0.01–1.
    pub gamma_a: Matrix10,
    /// `Γ_d`, symmetric positive definite, 3×3, m²/J: adaptation gain of the grasp-point estimate
    /// `d̂_i`. Typical 1e-3–0.1.
    pub gamma_d: Matrix3<f64>,
    /// `κ_min` ∈ (0, 1], dimensionless: under [`Feedback::MarginAware`], the smallest fraction
    /// of `K`'s torque block an agent keeps when its actuators cannot realise more (it bounds
    /// the team's damping below, so `s → 0` as with fixed gains). Typical 0.02–0.2.
    pub kappa_min: f64,
}

impl Default for Gains {
    /// `β = 1 /s`, `K = diag(10, 10, 10, 5, 5, 5)` about `P_s`, `Γ_a = diag(0.5, 0.1 ×3, 0.05 ×6)`,
    /// `Γ_d = 0.01 I`.
    fn default() -> Self {
        let mut ga = [0.05; 10];
        ga[0] = 0.5;
        ga[1..4].fill(0.1);
        Self {
            beta: 1.0,
            k: Matrix6::from_diagonal(&Vector6::new(10.0, 10.0, 10.0, 5.0, 5.0, 5.0)),
            feedback: Feedback::MeasurementPoint,
            gamma_a: Matrix10::from_diagonal(&SMatrix::<f64, 10, 1>::from_column_slice(&ga)),
            gamma_d: Matrix3::from_diagonal(&Vector3::repeat(0.01)),
            kappa_min: DEFAULT_KAPPA_MIN,
        }
    }
}

/// The default [`Gains::kappa_min`].
pub const DEFAULT_KAPPA_MIN: f64 = 0.05;

/// Relative tolerance on the symmetry of a gain matrix.
const SYMMETRY_RTOL: f64 = 1e-12;

/// Checks that a gain matrix is finite, symmetric and positive definite.
pub(crate) fn check_spd<const N: usize>(
    field: &'static str,
    m: &SMatrix<f64, N, N>,
) -> Result<(), ControlError> {
    if let Some(v) = m.iter().find(|v| !v.is_finite()) {
        return Err(ControlError::NonFinite {
            field: field.to_owned(),
            value: *v,
        });
    }
    if (m - m.transpose()).abs().max() > SYMMETRY_RTOL * m.abs().max() {
        return Err(ControlError::NotSymmetric { field });
    }
    if m.cholesky().is_none() {
        return Err(ControlError::NotPositiveDefinite { field });
    }
    Ok(())
}

impl Gains {
    /// Checks every gain: `β` finite and > 0; `K`, `Γ_a`, `Γ_d` finite, symmetric, positive
    /// definite. The error names the field.
    pub fn validate(&self) -> Result<(), ControlError> {
        if !(self.beta.is_finite() && self.beta > 0.0) {
            return Err(ControlError::NotPositive {
                field: "beta",
                value: self.beta,
            });
        }
        check_spd("k", &self.k)?;
        if !(self.kappa_min.is_finite() && self.kappa_min > 0.0 && self.kappa_min <= 1.0) {
            return Err(ControlError::OutOfRange {
                field: "kappa_min",
                range: "(0, 1]",
                value: self.kappa_min,
            });
        }
        check_spd("gamma_a", &self.gamma_a)?;
        check_spd("gamma_d", &self.gamma_d)?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_gains_are_valid() {
        assert_eq!(Gains::default().validate(), Ok(()));
    }

    #[test]
    fn bad_gains_name_the_field() {
        let g = Gains {
            beta: 0.0,
            ..Gains::default()
        };
        assert_eq!(
            g.validate().unwrap_err().to_string(),
            "beta must be positive, got 0"
        );
        let mut g = Gains::default();
        g.k[(3, 3)] = -1.0;
        assert_eq!(
            g.validate().unwrap_err().to_string(),
            "k is not positive definite"
        );
        let mut g = Gains::default();
        g.gamma_a[(0, 1)] = 0.3;
        assert_eq!(
            g.validate().unwrap_err().to_string(),
            "gamma_a is not symmetric"
        );
        let mut g = Gains::default();
        g.gamma_d[(2, 2)] = f64::NAN;
        assert_eq!(
            g.validate().unwrap_err().to_string(),
            "gamma_d is not finite (NaN)"
        );
    }
}
