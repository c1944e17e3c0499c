//! The centralized baseline (docs/model.md §8): one estimate of the whole composite and the team's
//! total wrench about `P_s`, to be allocated jointly over every living actuator. It **needs
//! communication** (one computer knows every vehicle's point and commands every actuator), so it
//! is never a default: it is the upper bound against which a decentralized split is measured.
//!
//! ```text
//! W = Y â − D s,   D = Σ_i D_i   (D_i = K, or G(R d_i) K G(R d_i)ᵀ for own-point feedback)
//! â̇ = −Γ Yᵀ s,     Γ = Σ_i Γ_{a,i}   (less the noise's bias, crate::noise)
//! V = ½ sᵀ M s + ½ ãᵀ Γ⁻¹ ã,  ã = â − a:   V̇ = −sᵀ D s + sᵀ ΔW
//! ```
//!
//! with `ΔW` the part of `W` the joint allocation could not realise. It is the decentralized
//! team's total law with exact points (no grasp estimates) and one estimate that does not lose
//! a share when a vehicle dies (the dead vehicle stays attached, so the composite does not
//! change): `Σ_i D_i` runs over the whole team, so a loss changes only what the actuators can
//! realise.

use cotransport_model::{
    BodyState, Gravity, ParamVector, Reference, RigidBody, TrackingError, regressor,
};
use nalgebra::{Matrix6, Rotation3, Vector3};

use crate::law::{LawOutput, check_period, damping_matrix, damping_wrench};
use crate::noise::{MeasurementNoise, attitude_bias, regressor_twist_bias};
use crate::{ControlError, Gains, Lyapunov};

/// The centralized controller: the team's gains, every vehicle's true point, one estimate.
#[derive(Debug, Clone, PartialEq)]
pub struct Centralized {
    gains: Gains,
    gravity: Gravity,
    points: Vec<Vector3<f64>>,
    estimate: ParamVector,
    noise: MeasurementNoise,
}

impl Centralized {
    /// A controller with `gains` (`β`, the per-vehicle `K` and where it acts, and the team's
    /// adaptation gain `Γ` in `gamma_a`; `gamma_d` is not used), the vehicles' true points
    /// (centres of mass relative to `P_s`, payload frame, m) and a first estimate of the whole
    /// composite's 10-vector (kg, kg m, kg m²).
    pub fn new(
        gains: Gains,
        gravity: Gravity,
        points: Vec<Vector3<f64>>,
        initial: ParamVector,
    ) -> Result<Self, ControlError> {
        gains.validate()?;
        if points.is_empty() {
            return Err(ControlError::EmptyTeam);
        }
        if let Some(v) = initial
            .iter()
            .chain(points.iter().flat_map(|p| p.iter()))
            .find(|v| !v.is_finite())
        {
            return Err(ControlError::NonFinite {
                field: "centralized.initial".into(),
                value: *v,
            });
        }
        Ok(Self {
            gains,
            gravity,
            points,
            estimate: initial,
            noise: MeasurementNoise::default(),
        })
    }

    /// The same controller, its rate less the bias of the measurement noise `noise`
    /// ([`crate::noise`]).
    pub fn with_noise(mut self, noise: MeasurementNoise) -> Result<Self, ControlError> {
        noise.validate()?;
        self.noise = noise;
        Ok(self)
    }

    /// The gains (`gamma_a` is the team's `Γ`).
    pub fn gains(&self) -> &Gains {
        &self.gains
    }

    /// The estimate `â` of the whole composite about `P_s`, payload frame.
    pub fn estimate(&self) -> &ParamVector {
        &self.estimate
    }

    /// `D = Σ_i D_i` at the attitude `rotation`.
    pub fn damping(&self, rotation: &Rotation3<f64>) -> Matrix6<f64> {
        self.points
            .iter()
            .map(|d| damping_matrix(&self.gains, rotation, d, 1.0))
            .sum()
    }

    /// The law at the current estimate: `W = Y â − D s` about `P_s`, world frame (in both
    /// `wrench` and `applied`). Refuses a non-finite wrench.
    pub fn law(&self, state: &BodyState, reference: &Reference) -> Result<LawOutput, ControlError> {
        let out = self.unchecked_law(state, reference);
        if let Some(v) = out.wrench.iter().find(|v| !v.is_finite()) {
            return Err(ControlError::NonFinite {
                field: "wrench".into(),
                value: *v,
            });
        }
        Ok(out)
    }

    /// [`Self::law`] without its check of the wrench.
    fn unchecked_law(&self, state: &BodyState, reference: &Reference) -> LawOutput {
        let tracking = TrackingError::new(state, reference, self.gains.beta);
        let y = regressor(
            &state.rotation,
            &state.twist,
            &tracking.reference_twist,
            &tracking.reference_twist_rate,
            self.gravity,
        );
        let mut wrench = y * self.estimate;
        for d in &self.points {
            wrench -= damping_wrench(&self.gains, &state.rotation, d, &tracking.s, 1.0);
        }
        LawOutput {
            tracking,
            regressor: y,
            wrench,
            applied: wrench,
            kappa: 1.0,
        }
    }

    /// `â̇ = −Γ (Yᵀ s − b_a)` at `out`, the law at `state` and `reference` (`b_a` the bias of
    /// the measurement noise, [`crate::noise`]; 0 without).
    pub fn rate(&self, state: &BodyState, reference: &Reference, out: &LawOutput) -> ParamVector {
        let mut ys = out.regressor.transpose() * out.tracking.s;
        if self.noise.is_on() {
            ys -= regressor_twist_bias(&self.noise, self.gains.beta, state, reference);
            ys -= attitude_bias(&self.noise, state, out, |moved| {
                self.unchecked_law(moved, reference)
            })
            .regressor;
        }
        -(self.gains.gamma_a * ys)
    }

    /// One control tick of `dt` seconds: the law, then a forward-Euler step of the estimate.
    pub fn step(
        &mut self,
        state: &BodyState,
        reference: &Reference,
        dt: f64,
    ) -> Result<LawOutput, ControlError> {
        check_period(dt)?;
        let out = self.law(state, reference)?;
        self.estimate += self.rate(state, reference, &out) * dt;
        Ok(out)
    }

    /// `V = ½ sᵀ M s + ½ ãᵀ Γ⁻¹ ã` on the true `body` (J; no grasp term: the points are known).
    pub fn lyapunov(
        &self,
        body: &RigidBody,
        state: &BodyState,
        reference: &Reference,
    ) -> Result<Lyapunov, ControlError> {
        let s = TrackingError::new(state, reference, self.gains.beta).s;
        let error = self.estimate - body.parameter_vector();
        let gain = self
            .gains
            .gamma_a
            .cholesky()
            .ok_or(ControlError::NotPositiveDefinite { field: "gamma_a" })?;
        Ok(Lyapunov {
            kinetic: 0.5 * s.dot(&(body.mass_matrix(&state.rotation) * s)),
            parameters: 0.5 * error.dot(&gain.solve(&error)),
            grasp: 0.0,
        })
    }
}
