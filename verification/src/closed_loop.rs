//! The closed loop linearized at its equilibrium (docs/model.md §4), eigenvalues by faer.
//!
//! The team holds a pose; at the equilibrium the body sits on it at rest, every agent's
//! estimates are exact (`â_i = a_i*` for a split with `Σ a_i* = a` — `a/n`, or any other, as
//! own-point sharing settles on —, `d̂_i = d_i`) and `s = 0`. The state, in tangent
//! coordinates about the equilibrium, is
//! `x = [δp, δθ, δv, δω, δâ_1, δd̂_1, …, δâ_n, δd̂_n]` (dimension `12 + 13n`) with
//! `R = exp(δθ) R_d`; its vector field is the true composite's forward dynamics under the wrenches
//! the agents put on it, plus the adaptation law. The Jacobian comes from central differences of
//! that field, not from any formula of the proof.
//!
//! What the proof predicts, and the evidence reports:
//! - the tracking block (`δp, δθ, δv, δω` with the estimates frozen) is, in the coordinates
//!   `e = (δp, δθ)`, `s = ξ − ξ_r`, block-triangular with `ė = −βe + s`, `M ṡ = −D s`,
//!   `D = Σ D_i` (`D_i = K_i` about `P_s`, `G_i K_i G_iᵀ` for own-point feedback, docs/model.md §7): its
//!   eigenvalues are `−β` (six times) and those of `−M⁻¹D` (`−n M⁻¹K` for the paper's law), all
//!   strictly negative;
//! - the full loop has no eigenvalue with positive real part; the parameter directions that the
//!   equilibrium's regressor does not see are neutral (zero eigenvalues), which is why the
//!   estimates converge only under persistent excitation.
//!
//! The full Jacobian has the block form `[[A, B], [C, D]]` with `D` (estimate rates against
//! estimates) zero at the equilibrium, because every rate is proportional to `s`. Its non-zero
//! eigenvalues are then exactly those of the 24×24 matrix `[[A, BC], [I, 0]]` (if `λ ≠ 0`,
//! `Cx = λy` gives `λ²x = λAx + BCx`), and the other `13n − 12` are zero. The evidence uses that
//! reduction (cheap for large teams) and reports `‖D‖` so the premise is checked every time;
//! [`ClosedLoop::full_spectrum`] gives the unreduced spectrum for cross-checking.

use cotransport_control::{
    Agent, EstimateRates, Estimates, LawOutput, damping_matrix, wrench_on_body,
};
use cotransport_model::dynamics::stack;
use cotransport_model::so3::exp;
use cotransport_model::{BodyState, ParamVector, Reference, RigidBody};
use faer::Mat;
use nalgebra::{DMatrix, Matrix6, Vector3};
use serde::Serialize;

/// An adaptation law: the real one is [`Agent::rates`].
pub type Rates = dyn Fn(&Agent, &BodyState, &Reference, &LawOutput) -> EstimateRates;

/// Central-difference step for the Jacobian (every coordinate is O(1) in SI units).
pub const JACOBIAN_STEP: f64 = 1e-6;

/// A team holding a pose, ready to be linearized.
pub struct ClosedLoop<'a> {
    /// The true composite.
    pub body: RigidBody,
    /// Each agent's true point `d_i`, payload frame, m.
    pub points: Vec<Vector3<f64>>,
    /// The agents (their estimates are overwritten with the state's).
    pub agents: Vec<Agent>,
    /// Each agent's share `a_i*` of the body's 10-vector at the equilibrium; they must add up to
    /// `a` ([`ClosedLoop::equal_split`] gives `a/n`).
    pub split: Vec<ParamVector>,
    /// The held pose.
    pub hold: Reference,
    /// The adaptation law.
    pub rates: &'a Rates,
}

/// Why the linearization could not be computed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum LinearizationError {
    /// The controller refused an input.
    #[error("controller: {0}")]
    Control(#[from] cotransport_control::ControlError),
    /// The body's mass matrix is not positive definite.
    #[error("the body's mass matrix is not positive definite")]
    MassMatrix,
    /// faer's eigenvalue solver did not converge.
    #[error("eigenvalue solver did not converge")]
    Eigen,
    /// The team is empty.
    #[error("the team has no agent")]
    EmptyTeam,
    /// `points` or `split` do not have one entry per agent.
    #[error("points and split need one entry per agent")]
    Length,
}

/// The eigenvalue evidence of one linearization.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LinearizationEvidence {
    /// Eigenvalues of the tracking block, `(re, im)`, sorted by real part.
    pub tracking: Vec<(f64, f64)>,
    /// The proof's prediction for them: `−β` six times and the eigenvalues of `−M⁻¹ Σ D_i`,
    /// sorted.
    pub predicted_tracking: Vec<f64>,
    /// Largest distance between a tracking eigenvalue and its prediction, relative to the
    /// largest predicted magnitude.
    pub tracking_mismatch: f64,
    /// Largest real part among the tracking eigenvalues (must be < 0).
    pub tracking_max_real: f64,
    /// Largest real part among all eigenvalues of the full loop (must not be > 0 beyond the
    /// difference noise).
    pub full_max_real: f64,
    /// `‖D‖_F / ‖J‖_F`: the estimate-on-estimate block, zero up to round-off at the equilibrium.
    pub estimate_block: f64,
    /// The full loop's eigenvalues from the reduced matrix, `(re, im)`, plus `dimension − 24`
    /// zeros not listed.
    pub reduced_spectrum: Vec<(f64, f64)>,
    /// The dimension of the full loop, `12 + 13n`.
    pub dimension: usize,
}

impl ClosedLoop<'_> {
    /// The paper's split: `a/n` for each of `n` agents.
    pub fn equal_split(body: &RigidBody, n: usize) -> Vec<ParamVector> {
        vec![body.parameter_vector() / n.max(1) as f64; n]
    }

    fn dimension(&self) -> usize {
        12 + 13 * self.agents.len()
    }

    /// The equilibrium estimates of agent `i`.
    fn exact(&self, i: usize) -> Estimates {
        Estimates {
            a: self.split[i],
            d: self.points[i],
        }
    }

    /// The vector field at tangent coordinates `x`.
    fn field(&self, x: &[f64]) -> Result<Vec<f64>, LinearizationError> {
        let v3 = |k: usize| Vector3::new(x[k], x[k + 1], x[k + 2]);
        let state = BodyState {
            position: self.hold.position + v3(0),
            rotation: exp(&v3(3)) * self.hold.rotation,
            twist: stack(&v3(6), &v3(9)),
        };
        let mut out = vec![0.0; self.dimension()];
        // δṗ = v and, to first order at ω = 0, δθ̇ = ω.
        out[..6].copy_from_slice(&x[6..12]);
        let mut total = nalgebra::Vector6::zeros();
        for (i, template) in self.agents.iter().enumerate() {
            let k = 12 + 13 * i;
            let exact = self.exact(i);
            let mut agent = template.clone();
            agent.set_estimates(Estimates {
                a: exact.a + nalgebra::SVector::<f64, 10>::from_column_slice(&x[k..k + 10]),
                d: exact.d + v3(k + 10),
            })?;
            let law = agent.law(&state, &self.hold)?;
            total += wrench_on_body(&state, &self.points[i], &law.applied);
            let rates = (self.rates)(&agent, &state, &self.hold, &law);
            out[k..k + 10].copy_from_slice(rates.a.as_slice());
            out[k + 10..k + 13].copy_from_slice(rates.d.as_slice());
        }
        let xi_dot = self
            .body
            .forward_dynamics(&state.rotation, &state.twist, &total)
            .ok_or(LinearizationError::MassMatrix)?;
        out[6..12].copy_from_slice(xi_dot.as_slice());
        Ok(out)
    }

    /// The Jacobian of the vector field at the equilibrium, by central differences.
    pub fn jacobian(&self) -> Result<Mat<f64>, LinearizationError> {
        let n = self.dimension();
        let mut jac = Mat::<f64>::zeros(n, n);
        let mut x = vec![0.0; n];
        for j in 0..n {
            x[j] = JACOBIAN_STEP;
            let plus = self.field(&x)?;
            x[j] = -JACOBIAN_STEP;
            let minus = self.field(&x)?;
            x[j] = 0.0;
            for i in 0..n {
                jac[(i, j)] = (plus[i] - minus[i]) / (2.0 * JACOBIAN_STEP);
            }
        }
        Ok(jac)
    }

    /// Linearizes and gathers the eigenvalue evidence.
    pub fn linearize(&self) -> Result<LinearizationEvidence, LinearizationError> {
        let first = self.agents.first().ok_or(LinearizationError::EmptyTeam)?;
        if self.split.len() != self.agents.len() || self.points.len() != self.agents.len() {
            return Err(LinearizationError::Length);
        }
        let jac = self.jacobian()?;
        let dimension = jac.nrows();
        let tracking_block = jac.as_ref().submatrix(0, 0, 12, 12).to_owned();
        let mut tracking: Vec<(f64, f64)> = tracking_block
            .eigenvalues()
            .map_err(|_| LinearizationError::Eigen)?
            .into_iter()
            .map(|z| (z.re, z.im))
            .collect();
        tracking.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.total_cmp(&b.1)));

        // The prediction: −β ×6 and eig(−M⁻¹ D) = eig(−L⁻¹ D L⁻ᵀ) with M = L Lᵀ (symmetric),
        // D = Σ D_i at the equilibrium (d̂_i = d_i).
        let m = self.body.mass_matrix(&self.hold.rotation);
        let k: Matrix6<f64> = self
            .agents
            .iter()
            .zip(&self.points)
            .map(|(a, d)| damping_matrix(a.gains(), &self.hold.rotation, d, a.kappa()))
            .sum();
        let l = m.cholesky().ok_or(LinearizationError::MassMatrix)?.l();
        let l_inv = l.try_inverse().ok_or(LinearizationError::MassMatrix)?;
        let sym = -(l_inv * k * l_inv.transpose());
        let sym = (sym + sym.transpose()) * 0.5;
        let mut predicted_tracking: Vec<f64> = vec![-first.gains().beta; 6];
        predicted_tracking.extend(
            DMatrix::from_fn(6, 6, |i, j| sym[(i, j)])
                .symmetric_eigenvalues()
                .iter(),
        );
        predicted_tracking.sort_by(f64::total_cmp);

        let scale = predicted_tracking
            .iter()
            .fold(0.0f64, |a, b| a.max(b.abs()));
        let tracking_mismatch = tracking
            .iter()
            .zip(&predicted_tracking)
            .map(|((re, im), p)| ((re - p).powi(2) + im * im).sqrt())
            .fold(0.0f64, f64::max)
            / scale;
        let j = jac.as_ref();
        let (a, b) = (
            j.submatrix(0, 0, 12, 12),
            j.submatrix(0, 12, 12, dimension - 12),
        );
        let (c, d) = (
            j.submatrix(12, 0, dimension - 12, 12),
            j.submatrix(12, 12, dimension - 12, dimension - 12),
        );
        let bc = b * c;
        let reduced = Mat::<f64>::from_fn(24, 24, |i, k| match (i < 12, k < 12) {
            (true, true) => a[(i, k)],
            (true, false) => bc[(i, k - 12)],
            (false, true) => f64::from(u8::from(i - 12 == k)),
            (false, false) => 0.0,
        });
        let reduced_spectrum: Vec<(f64, f64)> = reduced
            .eigenvalues()
            .map_err(|_| LinearizationError::Eigen)?
            .into_iter()
            .map(|z| (z.re, z.im))
            .collect();
        Ok(LinearizationEvidence {
            tracking_max_real: tracking
                .iter()
                .map(|z| z.0)
                .fold(f64::NEG_INFINITY, f64::max),
            tracking,
            predicted_tracking,
            tracking_mismatch,
            full_max_real: reduced_spectrum.iter().map(|z| z.0).fold(0.0, f64::max),
            estimate_block: d.norm_l2() / j.norm_l2(),
            reduced_spectrum,
            dimension,
        })
    }

    /// Every eigenvalue of the full Jacobian, `(re, im)`, by faer's general eigensolver.
    pub fn full_spectrum(&self) -> Result<Vec<(f64, f64)>, LinearizationError> {
        Ok(self
            .jacobian()?
            .eigenvalues()
            .map_err(|_| LinearizationError::Eigen)?
            .into_iter()
            .map(|z| (z.re, z.im))
            .collect())
    }
}
