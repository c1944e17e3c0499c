//! Joint allocation over the stacked actuators of a whole team: one box-constrained least squares
//! with six rows and as many columns as the team has actuators, for the team oracle (the least
//! shortfall any split of a total wrench over the team could reach) and for a centralized
//! allocator (docs/model.md §8).
//!
//! In normalised commands `t = (u − u_min) / (u_max − u_min) ∈ [0, 1]`, with `A` the 6×N matrix
//! from the stacked commands to the total wrench (about a common point, in a common frame) and
//! `M = W_w A D` (`D = diag(u_max − u_min)`, `W_w` the axis weights):
//!
//! ```text
//! min_t  ‖M t − W_w (w − A u_min)‖² + ε ‖t − t_pref‖²      subject to  0 ≤ t ≤ 1
//! ```
//!
//! `ε > 0` makes the problem strictly convex (the team has far more actuators than the wrench has
//! axes), so the minimizer is unique; where `w` is attainable the regularization picks, of all the
//! exact splits, the one nearest `t_pref` (with `t_pref = ½`: the split that keeps every actuator
//! farthest from its bounds in the least-squares sense), and where it is not, the residual is the
//! least one to within `O(ε)`.
//!
//! The solver is a primal active-set method on dense heap matrices (the team's size is not known
//! at compile time): the closed form first (every command free, precomputed), then, if that leaves
//! the box, the working set of the last solve as the warm start. Each subspace solve is a
//! Householder QR of the stacked `[M_F; √ε I]`, so `MᵀM` is never formed. It stops when the KKT
//! conditions hold: each multiplier of a bound against its own round-off scale, as in
//! [`crate::ActiveSet`].

use nalgebra::{DMatrix, DVector, Vector6};

use crate::{AllocError, BoundState, Status};

/// The default `τ` of the multiplier test, in units of a multiplier's round-off
/// `2⁻⁵² (6 + N) ‖ã_j‖ (‖Ã‖_F ‖t‖ + ‖b̃‖)`, with `Ã = [M; √ε I]` the stacked least-squares
/// matrix, `ã_j` its column and `b̃ = [b; √ε t_pref]` its right-hand side.
pub const OPTIMALITY_TOLERANCE: f64 = 8.0;

/// A team's joint allocation problem and its solver state.
#[derive(Debug, Clone)]
pub struct JointAllocator {
    /// `M = W_w A D`, 6×N.
    m: DMatrix<f64>,
    /// `W_w` diagonal.
    axis: Vector6<f64>,
    /// `A`, 6×N, command units: the realised wrench is `A u`.
    a: DMatrix<f64>,
    lower: DVector<f64>,
    upper: DVector<f64>,
    /// `A u_min`: the wrench at every command on its lower bound (`t = 0`).
    offset: Vector6<f64>,
    range: DVector<f64>,
    eps: f64,
    preferred: DVector<f64>,
    /// The closed form with every command free, from the QR `[M; √ε I] = Q₀ R₀`:
    /// `R₀ t = G b + h` with `G = Q₀ᵀ[:, :6]` (N×6), `h = Q₀ᵀ[:, 6:] √ε t_pref` and `R₀` upper
    /// triangular (N×N): one N×6 product and one triangular solve per tick, backward stable.
    closed_g: DMatrix<f64>,
    closed_h: DVector<f64>,
    closed_r: DMatrix<f64>,
    col_norm: DVector<f64>,
    m_norm: f64,
    /// The working set and the normalised commands of the last solve (the warm start).
    state: Vec<BoundState>,
    t: DVector<f64>,
    /// Work space of the closed form and of the commands (one entry per column), reused from
    /// solve to solve.
    work: DVector<f64>,
    commands: DVector<f64>,
    /// `A u` before it is copied to a `Vector6`.
    product: DVector<f64>,
    /// The QR of `[M_F; √ε I]` of the last subspace solve's free set `F`: the working set
    /// changes rarely from tick to tick, so the next solve usually reuses it.
    cached: Option<(Vec<usize>, Factor)>,
    /// Iteration cap of the active-set loop (bounds added plus bounds released).
    pub max_iterations: u32,
    /// `τ` of the multiplier test, in round-off units (see [`OPTIMALITY_TOLERANCE`]); larger
    /// values stop earlier with wrong-signed multipliers.
    pub optimality_tolerance: f64,
}

/// A QR factorization of a stacked `[M_F; √ε I]` and its `R`.
type Factor = (
    nalgebra::linalg::QR<f64, nalgebra::Dyn, nalgebra::Dyn>,
    DMatrix<f64>,
);

/// What a joint solve gives back.
#[derive(Debug, Clone, PartialEq)]
pub struct JointSolution {
    /// The stacked commands `u`, in the columns' order and command units.
    pub commands: DVector<f64>,
    /// `A u`, the wrench realised (the matrix's frame and point; N and N m).
    pub realised: Vector6<f64>,
    /// `w − A u`, N and N m.
    pub residual: Vector6<f64>,
    /// How the solve ended: [`Status::Solved`] at the KKT conditions, or
    /// [`Status::IterationLimit`] (feasible commands, maybe not optimal).
    pub status: Status,
    /// Active-set changes (0: the closed form).
    pub iterations: u32,
}

impl JointAllocator {
    /// A joint problem of `matrix` (6×N, from stacked commands to the total wrench, N and N m
    /// per command unit) with commands in `[lower, upper]` (each `lower < upper`), axis weights
    /// `axis` (`W_w` diagonal, ≥ 0, 1/N and 1/(N m)), regularization `regularization` (ε > 0) and
    /// preferred normalised commands `preferred` (each in `[0, 1]`).
    pub fn new(
        matrix: DMatrix<f64>,
        lower: DVector<f64>,
        upper: DVector<f64>,
        axis: [f64; 6],
        regularization: f64,
        preferred: DVector<f64>,
    ) -> Result<Self, AllocError> {
        let bad = |field: &str, reason: String| AllocError::Invalid {
            field: field.into(),
            reason,
        };
        let n = matrix.ncols();
        if matrix.nrows() != 6 {
            return Err(bad(
                "matrix",
                format!("has {} rows, expected 6", matrix.nrows()),
            ));
        }
        if n == 0 {
            return Err(bad("matrix", "has no columns (no actuator)".into()));
        }
        for (field, len) in [
            ("lower", lower.len()),
            ("upper", upper.len()),
            ("preferred", preferred.len()),
        ] {
            if len != n {
                return Err(bad(field, format!("has {len} entries, expected {n}")));
            }
        }
        if let Some(v) = matrix.iter().find(|v| !v.is_finite()) {
            return Err(bad("matrix", format!("has a non-finite entry ({v})")));
        }
        if let Some(j) = (0..n).find(|&j| !(lower[j].is_finite() && upper[j].is_finite())) {
            return Err(bad(&format!("bounds[{j}]"), "must be finite".into()));
        }
        if let Some(j) = (0..n).find(|&j| lower[j] >= upper[j]) {
            return Err(bad(
                &format!("bounds[{j}]"),
                format!("need min < max, got [{}, {}]", lower[j], upper[j]),
            ));
        }
        if let Some(i) = (0..6).find(|&i| !(axis[i].is_finite() && axis[i] >= 0.0)) {
            return Err(bad(
                &format!("axis[{i}]"),
                format!("must be finite and >= 0, got {}", axis[i]),
            ));
        }
        if !(regularization.is_finite() && regularization > 0.0) {
            return Err(bad(
                "regularization",
                format!("must be finite and > 0, got {regularization}"),
            ));
        }
        if let Some(j) = (0..n).find(|&j| !(0.0..=1.0).contains(&preferred[j])) {
            return Err(bad(
                &format!("preferred[{j}]"),
                format!("must be in [0, 1], got {}", preferred[j]),
            ));
        }
        let range = &upper - &lower;
        let axis = Vector6::from_column_slice(&axis);
        let m = DMatrix::from_fn(6, n, |i, j| axis[i] * matrix[(i, j)] * range[j]);
        // Norms of the stacked least-squares matrix [M; √ε I], the scale of the round-off.
        let col_norm = DVector::from_fn(n, |j, _| {
            (m.column(j).norm_squared() + regularization).sqrt()
        });
        let m_norm = (m.norm_squared() + n as f64 * regularization).sqrt();
        let offset = Vector6::from_column_slice((&matrix * &lower).as_slice());
        let mut s = Self {
            m,
            offset,
            axis,
            a: matrix,
            lower,
            upper,
            range,
            eps: regularization,
            preferred,
            closed_g: DMatrix::zeros(n, 6),
            closed_h: DVector::zeros(n),
            closed_r: DMatrix::zeros(n, n),
            col_norm,
            m_norm,
            state: vec![BoundState::Free; n],
            t: DVector::zeros(n),
            work: DVector::zeros(n),
            commands: DVector::zeros(n),
            product: DVector::zeros(6),
            cached: None,
            max_iterations: 10 * n as u32 + 50,
            optimality_tolerance: OPTIMALITY_TOLERANCE,
        };
        let qr = s.stacked(&(0..n).collect::<Vec<_>>()).qr();
        let q = qr.q();
        s.closed_g = q.rows(0, 6).transpose();
        let sq = regularization.sqrt();
        s.closed_h = q.rows(6, n).transpose() * (&s.preferred * sq);
        s.closed_r = qr.r();
        s.t = s.preferred.clone();
        Ok(s)
    }

    /// Number of stacked commands.
    pub fn len(&self) -> usize {
        self.range.len()
    }

    /// Whether there are no commands (never: [`Self::new`] refuses it).
    pub fn is_empty(&self) -> bool {
        self.range.is_empty()
    }

    /// `A`, 6×N.
    pub fn matrix(&self) -> &DMatrix<f64> {
        &self.a
    }

    /// The command bounds `(u_min, u_max)`.
    pub fn bounds(&self) -> (DVector<f64>, DVector<f64>) {
        (self.lower.clone(), self.upper.clone())
    }

    /// `ε`.
    pub fn regularization(&self) -> f64 {
        self.eps
    }

    /// The preferred normalised commands `t_pref`.
    pub fn preferred(&self) -> &DVector<f64> {
        &self.preferred
    }

    /// The axis weights `W_w` (diagonal).
    pub fn axis_weights(&self) -> &Vector6<f64> {
        &self.axis
    }

    /// The working set of the last solve.
    pub fn working_set(&self) -> &[BoundState] {
        &self.state
    }

    /// The minimizer of the subspace problem with the commands of `state` that are not free on
    /// their bounds: full normalised commands, the free ones unconstrained by their bounds.
    fn subspace(&mut self, b: &Vector6<f64>, state: &[BoundState], free: &[usize]) -> DVector<f64> {
        let n = self.len();
        let mut t = DVector::from_fn(n, |j, _| match state[j] {
            BoundState::Upper => 1.0,
            _ => 0.0,
        });
        let mut r = *b;
        for (j, _) in state
            .iter()
            .enumerate()
            .filter(|(_, s)| **s == BoundState::Upper)
        {
            r -= self.m.column(j);
        }
        let nf = free.len();
        if nf == 0 {
            return t;
        }
        let x = if nf == n {
            self.closed_form(&r)
        } else {
            let factor = match self.cached.take() {
                Some((f, factor)) if f == free => factor,
                _ => {
                    let qr = self.stacked(free).qr();
                    let r = qr.r();
                    (qr, r)
                }
            };
            let x = self.least_squares(&factor, &r, free);
            self.cached = Some((free.to_vec(), factor));
            x
        };
        for (c, &j) in free.iter().enumerate() {
            t[j] = x[c];
        }
        t
    }

    /// The minimizer with every command free (bounds ignored): `R₀⁻¹ (G b + h)`.
    fn closed_form(&self, b: &Vector6<f64>) -> DVector<f64> {
        let rhs = &self.closed_g * b + &self.closed_h;
        self.closed_r
            .solve_upper_triangular(&rhs)
            .unwrap_or_else(|| DVector::zeros(self.len()))
    }

    /// [`Self::closed_form`] into `work`, without allocating.
    fn closed_form_into_work(&mut self, b: &Vector6<f64>) {
        self.closed_g.mul_to(b, &mut self.work);
        self.work += &self.closed_h;
        if !self.closed_r.solve_upper_triangular_mut(&mut self.work) {
            self.work.fill(0.0);
        }
    }

    /// `[M_F; √ε I]` of the free columns `free`.
    fn stacked(&self, free: &[usize]) -> DMatrix<f64> {
        let nf = free.len();
        let sq = self.eps.sqrt();
        let mut a = DMatrix::zeros(6 + nf, nf);
        for (c, &j) in free.iter().enumerate() {
            a.view_mut((0, c), (6, 1)).copy_from(&self.m.column(j));
            a[(6 + c, c)] = sq;
        }
        a
    }

    /// The least-squares solution of `[M_F; √ε I] x ≈ [r; √ε t_pref,F]` from a QR of the stacked
    /// matrix (backward stable; `MᵀM` is never formed).
    fn least_squares(
        &self,
        (qr, upper): &Factor,
        r: &Vector6<f64>,
        free: &[usize],
    ) -> DVector<f64> {
        let nf = free.len();
        let sq = self.eps.sqrt();
        let mut rhs = DVector::zeros(6 + nf);
        rhs.rows_mut(0, 6).copy_from(r);
        for (c, &j) in free.iter().enumerate() {
            rhs[6 + c] = sq * self.preferred[j];
        }
        qr.q_tr_mul(&mut rhs);
        upper
            .solve_upper_triangular(&rhs.rows(0, nf).into_owned())
            .unwrap_or_else(|| DVector::zeros(nf))
    }

    /// Half the gradient of the objective at `t`: `Mᵀ (M t − b) + ε (t − t_pref)`.
    fn gradient(&self, t: &DVector<f64>, b: &Vector6<f64>) -> DVector<f64> {
        let r = &self.m * t - b;
        self.m.transpose() * r + (t - &self.preferred) * self.eps
    }

    /// Allocates `w` (the matrix's frame and point; N and N m) jointly.
    pub fn solve(&mut self, w: &Vector6<f64>) -> JointSolution {
        let (status, iterations) = self.solve_in_place(w);
        let realised = self.realised();
        JointSolution {
            residual: w - realised,
            realised,
            commands: self.commands.clone(),
            status,
            iterations,
        }
    }

    /// The unrealised wrench `w − A u` of the joint allocation of `w` (the matrix's frame and
    /// point; N and N m): [`Self::solve`] without its commands, and without a heap allocation
    /// when no bound is active (the closed form).
    pub fn residual(&mut self, w: &Vector6<f64>) -> Vector6<f64> {
        self.solve_in_place(w);
        w - self.realised()
    }

    /// `A u` of the commands the last solve left, N and N m.
    fn realised(&mut self) -> Vector6<f64> {
        self.a.mul_to(&self.commands, &mut self.product);
        Vector6::from_column_slice(self.product.as_slice())
    }

    /// Solves for `w`, leaving the normalised answer in `t`, its working set in `state` and
    /// its commands in `commands`.
    fn solve_in_place(&mut self, w: &Vector6<f64>) -> (Status, u32) {
        let (status, iterations) = self.solve_normalised(w);
        // Commands on a bound are the bound itself, not u_min + D·1 rounded.
        for j in 0..self.len() {
            self.commands[j] = match self.state[j] {
                BoundState::Lower => self.lower[j],
                BoundState::Upper => self.upper[j],
                BoundState::Free => {
                    (self.lower[j] + self.range[j] * self.t[j]).clamp(self.lower[j], self.upper[j])
                }
            };
        }
        (status, iterations)
    }

    /// The active-set solve in normalised commands `t ∈ [0, 1]`.
    fn solve_normalised(&mut self, w: &Vector6<f64>) -> (Status, u32) {
        let n = self.len();
        let b = (w - self.offset).component_mul(&self.axis);
        self.closed_form_into_work(&b);
        if self.work.iter().all(|t| (0.0..=1.0).contains(t)) {
            self.state.fill(BoundState::Free);
            self.t.copy_from(&self.work);
            return (Status::Solved, 0);
        }
        let t0 = self.work.clone();
        // Warm start: the last working set and commands (feasible by construction), unless the
        // last solve was the closed form, which leaves no working set: then the bounds the
        // closed form violates, at its clipped commands.
        if self.state.iter().all(|s| *s == BoundState::Free) {
            for j in 0..n {
                self.state[j] = if t0[j] < 0.0 {
                    BoundState::Lower
                } else if t0[j] > 1.0 {
                    BoundState::Upper
                } else {
                    BoundState::Free
                };
            }
            self.t = t0.map(|t| t.clamp(0.0, 1.0));
        }
        for j in 0..n {
            match self.state[j] {
                BoundState::Lower => self.t[j] = 0.0,
                BoundState::Upper => self.t[j] = 1.0,
                BoundState::Free => self.t[j] = self.t[j].clamp(0.0, 1.0),
            }
        }
        let b_norm = (b.norm_squared() + self.eps * self.preferred.norm_squared()).sqrt();
        let unit = f64::EPSILON * (6 + n) as f64 * self.optimality_tolerance;
        let mut iterations = 0;
        while iterations < self.max_iterations {
            let free: Vec<usize> = (0..n)
                .filter(|&j| self.state[j] == BoundState::Free)
                .collect();
            let state = self.state.clone();
            let target = self.subspace(&b, &state, &free);
            // A step toward the subspace minimizer that meets a bound stops there.
            let mut alpha = 1.0;
            let mut blocking = None;
            for &j in &free {
                let (from, to) = (self.t[j], target[j]);
                let bound = if to < 0.0 {
                    0.0
                } else if to > 1.0 {
                    1.0
                } else {
                    continue;
                };
                let a = ((bound - from) / (to - from)).clamp(0.0, 1.0);
                if a < alpha {
                    alpha = a;
                    blocking = Some(j);
                }
            }
            iterations += 1;
            if let Some(j) = blocking {
                for &i in &free {
                    self.t[i] += alpha * (target[i] - self.t[i]);
                }
                let upper = target[j] > 1.0;
                self.t[j] = if upper { 1.0 } else { 0.0 };
                self.state[j] = if upper {
                    BoundState::Upper
                } else {
                    BoundState::Lower
                };
                continue;
            }
            self.t = target;
            // At the subspace minimizer: release the bound whose multiplier has the wrong sign
            // by the most, beyond its round-off.
            let g = self.gradient(&self.t, &b);
            let t_norm = self.t.norm();
            let mut worst: Option<(usize, f64)> = None;
            for j in 0..n {
                let tol = unit * self.col_norm[j] * (self.m_norm * t_norm + b_norm);
                let wrong = match self.state[j] {
                    BoundState::Free => continue,
                    // On the lower bound, a negative gradient says moving up would descend.
                    BoundState::Lower => -g[j] - tol,
                    BoundState::Upper => g[j] - tol,
                };
                if wrong > 0.0 && worst.is_none_or(|(_, w)| wrong / tol > w) {
                    worst = Some((j, wrong / tol));
                }
            }
            match worst {
                None => return (Status::Solved, iterations),
                Some((j, _)) => self.state[j] = BoundState::Free,
            }
        }
        (Status::IterationLimit, iterations)
    }
}
