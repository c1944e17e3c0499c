//! The exact solver of the allocation QP `min ‖A u − b‖²`, `A = [W_w B; √ε W_u]`,
//! `u_min ≤ u ≤ u_max` ([`crate::problem`]): a closed form, a dual active-set method for solves
//! unrelated to the last, a primal active-set method (as ActiveSetCtlAlloc and wls-alloc) for
//! small changes, and a KKT test that every answer past the closed form passes.
//!
//! - **Closed form first**: the unconstrained minimizer solves `R₀ u = Q₀ᵀ b` for the QR
//!   `A = Q₀ R₀` of setup, with `Q₀ᵀ b = G w + h` (`G = Q₀ᵀ[:, :6] W_w` and `h` precomputed): one
//!   k×6 product and one triangular solve, backward stable. If it is inside the box, that is the
//!   answer.
//! - **After a jump** of the unconstrained minimizer (more than [`JUMP`] of a range; the first
//!   solve), the **dual method** (`active_set/dual.rs`) solves from no bound at all on `H⁻¹ = R₀⁻¹ R₀⁻ᵀ`
//!   formed at setup: each step adds the most violated bound and drops those whose multipliers
//!   reach zero, a Cholesky factor of a principal submatrix of `H⁻¹` its only factorization. Its
//!   answer carries `cond(H)` round-off, so it gets up to two steps of iterative
//!   refinement from the gradient computed from the residual, and is accepted only if it passes
//!   the KKT test below; otherwise the primal method finishes from its working set
//!   ([`ActiveSet::fallbacks`] counts those: on the presets with the default weights, none).
//! - **Otherwise the primal method**, warm-started from the last solve's working set: the
//!   commands in the working set sit on their bounds, the free ones solve
//!   `min ‖A_F u_F − (b − A_W u_W)‖²` through a QR `A_F = Q R` kept from solve to solve (moved by
//!   column updates to the working set a dual solve left). A step toward that subspace minimizer
//!   that meets a bound adds the bound (its column leaves `R`: Givens rotations restore the
//!   triangle); at a subspace minimizer, a bound whose multiplier `g_j = a_jᵀ (A u − b)` has the
//!   wrong sign beyond round-off is released (its column joins `R`: `Qᵀ a_j`, then Givens
//!   rotations). `H` is never formed here, so the answer is as accurate as `A`'s conditioning
//!   allows, not `H`'s.
//! - **Optimality** is tested with each multiplier against its own round-off scale,
//!   `tol_j = τ · 2⁻⁵² (6 + k) ‖a_j‖ (‖A‖_F ‖u‖ + ‖b‖)` (τ =
//!   [`ActiveSet::optimality_tolerance`]): the round-off of `a_jᵀ (A u − b)` itself, so the test
//!   does not depend on the units of the commands or the size of the wrench. The dual method's
//!   answer must also have every free gradient within `tol_j` of zero. A multiplier within that
//!   scale of zero has no known sign; where the objective is nearly flat (a tiny `ε W_u²`) such a
//!   bound can still hold the commands off the optimum, so the primal method releases it on
//!   trial and keeps it free only if the objective drops by more than its own round-off (and a
//!   dual answer with such a bound goes to the primal method).
//!
//! When it stops, the KKT conditions hold to that tolerance, so the commands are the QP's unique
//! minimizer up to round-off (`A` has full column rank). Everything lives on the stack; no
//! allocation happens per solve.

// The dense kernels below index several stack arrays with one loop variable; iterator chains
// would obscure them.
#![allow(clippy::needless_range_loop)]

use nalgebra::{DVector, Vector6};

use crate::{AllocError, AllocationProblem, Allocator, BoundState, Status};

mod dual;

/// The most actuators the solver handles (it keeps its matrices on the stack).
pub const MAX_ACTUATORS: usize = 16;

const M: usize = MAX_ACTUATORS;
/// Most rows of `A`: six wrench axes and one regularization row per actuator.
const ROWS: usize = 6 + M;

/// The default [`ActiveSet::optimality_tolerance`], in units of a multiplier's round-off
/// `2⁻⁵² (6 + k) ‖a_j‖ (‖A‖_F ‖u‖ + ‖b‖)`: a multiplier counts as wrong-signed beyond four times
/// the round-off of its own computation.
pub const OPTIMALITY_TOLERANCE: f64 = 4.0;

/// A jump of the unconstrained minimizer, as a fraction of an actuator's range, beyond which the
/// last working set is no warm start: the dual method then solves from no bound at all, where
/// below it the primal method goes on from the last working set. Along the allocation
/// benchmark's tick sequences (64 ticks between two unrelated out-of-reach wrenches, steeper than
/// a control loop's) the largest per-tick change is 0.022–0.036 of a range; between its unrelated
/// wrenches it is 0.05–0.39 (attainable) and 0.36–3.2 (out of reach).
pub const JUMP: f64 = 0.05;

/// Steps of iterative refinement the dual method's answer gets before it is handed to the
/// primal method ([`dual::Dual::refine`]).
const REFINEMENTS: usize = 2;

/// The verdict of the KKT test on a candidate answer.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Kkt {
    /// Every condition holds to the tolerance.
    Holds,
    /// A free gradient or a bound's multiplier is off beyond the tolerance.
    Off,
    /// The conditions hold, but a bound's multiplier is unsigned where a release could pay.
    Unsigned,
}

/// The active-set allocator.
#[derive(Debug, Clone)]
pub struct ActiveSet {
    problem: AllocationProblem,
    k: usize,
    rows: usize,
    /// `A`, column-major: `a[j]` is column `j` (`rows` entries).
    a: [[f64; ROWS]; M],
    /// `‖a_j‖`.
    col_norm: [f64; M],
    /// `‖A‖_F`.
    a_norm: f64,
    /// `W_w` diagonal: `b[0..6] = W_w w`.
    axis_weight: [f64; 6],
    /// `b[6..6+k] = √ε W_u u_pref`, fixed.
    b_reg: [f64; M],
    /// The closed form `R₀ u = G w + h`: `g0[i]` is row `i` of `G`, `r0` is `R₀` (k×k upper).
    g0: [[f64; 6]; M],
    h0: [f64; M],
    r0: [[f64; M]; M],
    lower: [f64; M],
    upper: [f64; M],
    /// `Q` of the free columns' QR, `q[i][j] = Q_ij`, `rows × rows`, orthogonal.
    q: [[f64; ROWS]; ROWS],
    /// `R`, `r[i][c]` for row `i` and free column position `c`; zero below the diagonal.
    r: [[f64; M]; ROWS],
    /// The free commands, in the column order of `R`.
    free: [usize; M],
    nf: usize,
    /// The last active-set solve's working set, the warm start of the next.
    state: [BoundState; M],
    /// The dual active-set method (the cold path past the closed form).
    dual: dual::Dual,
    /// Solves whose dual answer failed the KKT test and the primal method finished.
    fallbacks: u64,
    /// Whether the last solve was the closed form (every command free, `state` kept as the warm
    /// start).
    closed_form: bool,
    /// The last solve's unconstrained minimizer, to tell a smooth sequence of wrenches from a
    /// jump ([`JUMP`]).
    last_unconstrained: [f64; M],
    /// Iteration cap of each active-set loop, dual and primal (bounds added plus bounds dropped
    /// or released).
    pub max_iterations: u32,
    /// `τ` of the multiplier test, in round-off units (see the module documentation). Default
    /// [`OPTIMALITY_TOLERANCE`]; larger values stop earlier with wrong-signed multipliers.
    pub optimality_tolerance: f64,
}

/// A Givens rotation `[c s; −s c]` that zeroes `y` in `(x, y)`: returns `(c, s, ρ)`.
fn givens(x: f64, y: f64) -> (f64, f64, f64) {
    if y == 0.0 {
        return (1.0, 0.0, x);
    }
    let rho = x.hypot(y);
    (x / rho, y / rho, rho)
}

impl ActiveSet {
    /// Copies `A`, the closed form and the bounds; factors `A` with every command free.
    /// Refuses more than [`MAX_ACTUATORS`] actuators.
    pub fn new(problem: AllocationProblem) -> Result<Self, AllocError> {
        let k = problem.len();
        if k > M {
            return Err(AllocError::Invalid {
                field: "actuators".into(),
                reason: format!("has {k} entries; the active-set solver takes at most {M}"),
            });
        }
        let rows = 6 + k;
        let mut s = Self {
            k,
            rows,
            a: [[0.0; ROWS]; M],
            col_norm: [0.0; M],
            a_norm: 0.0,
            axis_weight: [0.0; 6],
            b_reg: [0.0; M],
            g0: [[0.0; 6]; M],
            h0: [0.0; M],
            r0: [[0.0; M]; M],
            lower: [0.0; M],
            upper: [0.0; M],
            q: [[0.0; ROWS]; ROWS],
            r: [[0.0; M]; ROWS],
            free: [0; M],
            nf: 0,
            state: [BoundState::Free; M],
            dual: dual::Dual::new(0, &[[0.0; M]; M], &[0.0; M], &[0.0; M]),
            fallbacks: 0,
            closed_form: true,
            last_unconstrained: [f64::NAN; M],
            max_iterations: 8 * M as u32,
            optimality_tolerance: OPTIMALITY_TOLERANCE,
            problem,
        };
        let p = &s.problem;
        for j in 0..k {
            for i in 0..rows {
                s.a[j][i] = p.stacked[(i, j)];
            }
            s.col_norm[j] = s.a[j][..rows].iter().map(|x| x * x).sum::<f64>().sqrt();
            s.b_reg[j] = p.stacked[(6 + j, j)] * p.preferred[j];
            s.lower[j] = p.effectiveness.lower[j];
            s.upper[j] = p.effectiveness.upper[j];
        }
        for i in 0..6 {
            s.axis_weight[i] = p.axis_weight_sq[i].sqrt();
        }
        s.a_norm = s.col_norm[..k].iter().map(|x| x * x).sum::<f64>().sqrt();
        // Every command free: the QR of A itself, kept apart for the closed form.
        s.reset();
        for c in 0..k {
            let j = s.free[c];
            debug_assert_eq!(j, c);
            for i in 0..6 {
                s.g0[c][i] = (0..rows).map(|l| s.q[l][c] * s.a_row_weight(l, i)).sum();
            }
            s.h0[c] = (0..k).map(|l| s.q[6 + l][c] * s.b_reg[l]).sum();
            for cc in 0..k {
                s.r0[c][cc] = s.r[c][cc];
            }
        }
        s.dual = dual::Dual::new(k, &s.r0, &s.lower, &s.upper);
        Ok(s)
    }

    /// The working set left by the last solve (every command free after a closed-form solve).
    pub fn working_set(&self) -> &[BoundState] {
        const ALL_FREE: [BoundState; M] = [BoundState::Free; M];
        if self.closed_form {
            &ALL_FREE[..self.k]
        } else {
            &self.state[..self.k]
        }
    }

    /// Forgets the warm start: every command free, `A` factored afresh.
    pub fn reset(&mut self) {
        self.state = [BoundState::Free; M];
        for i in 0..ROWS {
            self.q[i] = [0.0; ROWS];
            self.q[i][i] = 1.0;
            self.r[i] = [0.0; M];
        }
        self.nf = 0;
        for j in 0..self.k {
            self.add_column(j);
        }
    }

    /// How many solves so far the dual method's answer failed the KKT test (or the method
    /// stopped) and the primal method finished from its working set. Zero on the presets with
    /// the default weights; ill-conditioned problems (`cond(A)` beyond about 1e5, so `H⁻¹`
    /// carries more than 1e-6 relative error) and the nearly flat ones (tiny `ε W_u²`) reach it.
    pub fn fallbacks(&self) -> u64 {
        self.fallbacks
    }

    /// Appends column `j` of `A` to the QR of the free columns: `Qᵀ a_j` becomes the new last
    /// column of `R`, and Givens rotations from the bottom zero it below the diagonal.
    fn add_column(&mut self, j: usize) {
        let (rows, c) = (self.rows, self.nf);
        let mut v = [0.0; ROWS];
        for l in 0..rows {
            let (a, q) = (self.a[j][l], &self.q[l]);
            for i in 0..rows {
                v[i] += q[i] * a;
            }
        }
        for i in 0..rows {
            self.r[i][c] = v[i];
        }
        for i in (c + 1..rows).rev() {
            let (cs, sn, rho) = givens(self.r[i - 1][c], self.r[i][c]);
            if sn == 0.0 {
                continue;
            }
            self.r[i - 1][c] = rho;
            self.r[i][c] = 0.0;
            self.rotate_q(i - 1, i, cs, sn);
        }
        self.free[c] = j;
        self.nf += 1;
    }

    /// Removes the column at position `c` from the QR: the later columns shift left and Givens
    /// rotations restore the triangle (the Hessenberg part below the diagonal).
    fn remove_column(&mut self, c: usize) {
        let nf = self.nf;
        // R is upper triangular: rows past the last column hold zeros.
        for i in 0..nf {
            for col in c..nf - 1 {
                self.r[i][col] = self.r[i][col + 1];
            }
            self.r[i][nf - 1] = 0.0;
        }
        for col in c..nf - 1 {
            self.free[col] = self.free[col + 1];
        }
        for col in c..nf - 1 {
            let (cs, sn, rho) = givens(self.r[col][col], self.r[col + 1][col]);
            if sn == 0.0 {
                continue;
            }
            self.r[col][col] = rho;
            self.r[col + 1][col] = 0.0;
            for l in col + 1..nf - 1 {
                let (x, y) = (self.r[col][l], self.r[col + 1][l]);
                self.r[col][l] = cs * x + sn * y;
                self.r[col + 1][l] = -sn * x + cs * y;
            }
            self.rotate_q(col, col + 1, cs, sn);
        }
        self.nf -= 1;
    }

    /// `Q ← Q Gᵀ` for the rotation of rows `i1, i2` of `R` by `[c s; −s c]`, so `A_F = Q R`.
    fn rotate_q(&mut self, i1: usize, i2: usize, c: f64, s: f64) {
        for l in 0..self.rows {
            let (x, y) = (self.q[l][i1], self.q[l][i2]);
            self.q[l][i1] = c * x + s * y;
            self.q[l][i2] = -s * x + c * y;
        }
    }

    /// The entry of `b` in row `l` per unit of wrench axis `i`: `W_w` on the wrench rows.
    fn a_row_weight(&self, l: usize, i: usize) -> f64 {
        if l == i { self.axis_weight[i] } else { 0.0 }
    }

    /// The closed form: the unconstrained minimizer into `x`.
    fn unconstrained_into(&self, w: &Vector6<f64>, x: &mut [f64; M]) {
        let k = self.k;
        for c in (0..k).rev() {
            let mut v = self.h0[c];
            for i in 0..6 {
                v += self.g0[c][i] * w[i];
            }
            for l in c + 1..k {
                v -= self.r0[c][l] * x[l];
            }
            x[c] = v / self.r0[c][c];
        }
    }

    /// `b` for the wrench `w`.
    fn rhs(&self, w: &Vector6<f64>) -> [f64; ROWS] {
        let mut b = [0.0; ROWS];
        for i in 0..6 {
            b[i] = self.axis_weight[i] * w[i];
        }
        b[6..6 + self.k].copy_from_slice(&self.b_reg[..self.k]);
        b
    }

    /// The subspace minimizer of the free commands with the others at `x`: `R₁ z = (Qᵀ d)₁`,
    /// `d = b − A_W x_W`, into `z` by free position. False if `R` has a zero pivot.
    fn subspace_minimizer(&self, b: &[f64; ROWS], x: &[f64; M], z: &mut [f64; M]) -> bool {
        let (rows, nf) = (self.rows, self.nf);
        let mut d = *b;
        for j in 0..self.k {
            if self.state[j] != BoundState::Free {
                for i in 0..rows {
                    d[i] -= self.a[j][i] * x[j];
                }
            }
        }
        for c in 0..nf {
            let mut v = 0.0;
            for l in 0..rows {
                v += self.q[l][c] * d[l];
            }
            z[c] = v;
        }
        for c in (0..nf).rev() {
            let mut v = z[c];
            for l in c + 1..nf {
                v -= self.r[c][l] * z[l];
            }
            let pivot = self.r[c][c];
            if pivot == 0.0 || !pivot.is_finite() {
                return false;
            }
            z[c] = v / pivot;
        }
        true
    }

    fn solve_stack(&mut self, w: &Vector6<f64>, x: &mut [f64; M]) -> (Status, u32) {
        let k = self.k;
        self.unconstrained_into(w, x);
        self.closed_form = (0..k).all(|i| x[i] >= self.lower[i] && x[i] <= self.upper[i]);
        if self.closed_form {
            self.last_unconstrained[..k].copy_from_slice(&x[..k]);
            // The closed form is the answer; the last working set stays as the next warm start.
            return (Status::Solved, 0);
        }
        let jumped = (0..k).any(|i| {
            // NaN (no solve yet) counts as a jump.
            let d = (x[i] - self.last_unconstrained[i]).abs();
            d.is_nan() || d > JUMP * (self.upper[i] - self.lower[i])
        });
        self.last_unconstrained[..k].copy_from_slice(&x[..k]);
        if !jumped {
            // A small change: the primal method from the last working set, its factorization
            // moved there by column updates (it is already there after a primal solve).
            self.sync_factorization();
            for i in 0..k {
                x[i] = match self.state[i] {
                    BoundState::Lower => self.lower[i],
                    BoundState::Upper => self.upper[i],
                    BoundState::Free => x[i].clamp(self.lower[i], self.upper[i]),
                };
            }
            return self.iterate(w, x);
        }
        // A jump: the dual method from no bound at all.
        let unconstrained = *x;
        let steps = self.dual.solve(&unconstrained, self.max_iterations, x);
        self.dual.working_set_into(&mut self.state);
        if let Some(steps) = steps {
            let b = self.rhs(w);
            let b_norm = b[..self.rows].iter().map(|v| v * v).sum::<f64>().sqrt();
            let mut g = [0.0; M];
            for attempt in 0..=REFINEMENTS {
                match self.kkt(&b, b_norm, x, &mut g) {
                    Kkt::Holds => return (Status::Solved, steps),
                    Kkt::Off if attempt < REFINEMENTS => self.dual.refine(&g, x),
                    Kkt::Off | Kkt::Unsigned => break,
                }
            }
        }
        // The primal method from the dual's working set, its free commands from the dual's
        // answer (or the unconstrained minimizer's, clipped, if that stopped without one).
        self.fallbacks += 1;
        let guess = self.state;
        let start = if steps.is_some() { *x } else { unconstrained };
        self.primal_from(w, &guess, &start, x)
    }

    /// Moves the QR of the free columns to the working set `state` by column updates: a command
    /// free in `state` but not in the factorization joins it, one on a bound leaves it.
    fn sync_factorization(&mut self) {
        for i in 0..self.k {
            let at = (0..self.nf).find(|&c| self.free[c] == i);
            match (self.state[i], at) {
                (BoundState::Free, None) => self.add_column(i),
                (BoundState::Lower | BoundState::Upper, Some(c)) => self.remove_column(c),
                _ => {}
            }
        }
    }

    /// The primal method from the working set `guess` (its factorization built afresh) and the
    /// free commands of `start` (clipped into their bounds), to the KKT conditions.
    fn primal_from(
        &mut self,
        w: &Vector6<f64>,
        guess: &[BoundState; M],
        start: &[f64; M],
        x: &mut [f64; M],
    ) -> (Status, u32) {
        let k = self.k;
        self.reset();
        for j in 0..k {
            if guess[j] != BoundState::Free {
                if let Some(c) = (0..self.nf).find(|&c| self.free[c] == j) {
                    self.remove_column(c);
                }
                self.state[j] = guess[j];
            }
        }
        self.closed_form = false;
        for j in 0..k {
            x[j] = match guess[j] {
                BoundState::Lower => self.lower[j],
                BoundState::Upper => self.upper[j],
                BoundState::Free => start[j].clamp(self.lower[j], self.upper[j]),
            };
        }
        self.iterate(w, x)
    }

    /// How `x` (with `state` its working set) meets the KKT conditions to the multiplier test's
    /// tolerance: the gradient `g_j = a_jᵀ (A x − b)` of every free command within `tol_j` of
    /// zero and of every bound not wrong-signed beyond it; and whether a bound's multiplier is
    /// unsigned where releasing it could pay ([`ActiveSet::release_that_pays`]'s screen). The
    /// gradient goes into `g`.
    fn kkt(&self, b: &[f64; ROWS], b_norm: f64, x: &[f64; M], g: &mut [f64; M]) -> Kkt {
        let (k, rows) = (self.k, self.rows);
        let (res, x_norm) = self.residual(b, x);
        let n = rows as f64;
        let dr = f64::EPSILON * n * (self.a_norm * x_norm.sqrt() + b_norm);
        let scale = self.optimality_tolerance * dr;
        let mut verdict = Kkt::Holds;
        let mut noise = None;
        for j in 0..k {
            g[j] = (0..rows).map(|i| self.a[j][i] * res[i]).sum();
            let tol = scale * self.col_norm[j];
            let violation = match self.state[j] {
                BoundState::Free => {
                    if g[j].abs() > tol {
                        verdict = Kkt::Off;
                    }
                    continue;
                }
                BoundState::Lower => -g[j],
                BoundState::Upper => g[j],
            };
            if violation > tol {
                verdict = Kkt::Off;
            } else if violation.abs() <= tol && verdict == Kkt::Holds {
                let noise = *noise.get_or_insert_with(|| {
                    let now: f64 = res[..rows].iter().map(|r| r * r).sum();
                    2.0 * now.sqrt() * n.sqrt() * dr + n * dr * dr
                });
                let reg = self.a[j][6 + j] * self.a[j][6 + j];
                if tol * tol > reg * noise {
                    return Kkt::Unsigned;
                }
            }
        }
        verdict
    }

    /// The active-set loop from the feasible `x`, whose commands in the working set sit on their
    /// bounds and whose factorization is that working set's.
    fn iterate(&mut self, w: &Vector6<f64>, x: &mut [f64; M]) -> (Status, u32) {
        let b = self.rhs(w);
        let b_norm = b[..self.rows].iter().map(|v| v * v).sum::<f64>().sqrt();
        let mut z = [0.0; M];
        for it in 1..=self.max_iterations {
            if !self.subspace_minimizer(&b, x, &mut z) {
                return (Status::FellBack("zero pivot in R".into()), it);
            }
            // Step toward the subspace minimizer until the first bound blocks. A minimizer beyond
            // a bound blocks even when rounding puts the step at exactly 1 (`t ≤ α`): a command
            // 0.3 from its bound and 5e-32 beyond it gives (0 − 0.3)/(−5e-32 − 0.3) = 1.
            let mut alpha = 1.0;
            let mut block: Option<(usize, BoundState)> = None;
            for c in 0..self.nf {
                let i = self.free[c];
                let d = z[c] - x[i];
                if z[c] < self.lower[i] {
                    let t = (self.lower[i] - x[i]) / d;
                    if t <= alpha {
                        alpha = t;
                        block = Some((c, BoundState::Lower));
                    }
                } else if z[c] > self.upper[i] {
                    let t = (self.upper[i] - x[i]) / d;
                    if t <= alpha {
                        alpha = t;
                        block = Some((c, BoundState::Upper));
                    }
                }
            }
            if let Some((c, s)) = block {
                let alpha = alpha.max(0.0);
                for cc in 0..self.nf {
                    let i = self.free[cc];
                    x[i] = (x[i] + alpha * (z[cc] - x[i])).clamp(self.lower[i], self.upper[i]);
                }
                let i = self.free[c];
                x[i] = if s == BoundState::Lower {
                    self.lower[i]
                } else {
                    self.upper[i]
                };
                self.state[i] = s;
                self.remove_column(c);
                continue;
            }
            for c in 0..self.nf {
                x[self.free[c]] = z[c];
            }
            // Subspace minimizer: release the bound whose multiplier is most wrong-signed,
            // each measured against its own round-off scale; failing that, one whose multiplier
            // round-off leaves unsigned but whose release the objective shows to pay.
            let release = match self.most_wrong_multiplier(&b, b_norm, x) {
                (Some(j), ..) => Some(j),
                (None, 0, _) => None,
                (None, unsigned, now) => self.release_that_pays(&b, b_norm, x, unsigned, now),
            };
            match release {
                Some(j) => {
                    if self.state[j] != BoundState::Free {
                        self.state[j] = BoundState::Free;
                        self.add_column(j);
                    }
                }
                None => return (Status::Solved, it),
            }
        }
        (Status::IterationLimit, self.max_iterations)
    }

    /// Solves from an approximate answer (an interior point's, say): `guess` is taken as the
    /// working set (its factorization built afresh) and `start` gives the free commands (clipped
    /// into their bounds); the active-set loop then runs to the KKT conditions. When the guess is
    /// the optimal active set, that takes one subspace solve and no change of the working set
    /// (returned iterations: 1). Returns the commands, status and iterations.
    pub fn solve_from(
        &mut self,
        w: &Vector6<f64>,
        guess: &[BoundState],
        start: &DVector<f64>,
    ) -> (DVector<f64>, Status, u32) {
        let k = self.k;
        let mut x = [0.0; M];
        if guess.len() != k || start.len() != k {
            let (status, it) = self.solve_stack(w, &mut x);
            return (DVector::from_column_slice(&x[..k]), status, it);
        }
        let mut g = [BoundState::Free; M];
        g[..k].copy_from_slice(guess);
        let mut s = [0.0; M];
        s[..k].copy_from_slice(start.as_slice());
        let (status, it) = self.primal_from(w, &g, &s, &mut x);
        (DVector::from_column_slice(&x[..k]), status, it)
    }

    /// `J = ‖A x − b‖²`.
    fn objective(&self, b: &[f64; ROWS], x: &[f64; M]) -> f64 {
        self.residual(b, x).0[..self.rows]
            .iter()
            .map(|r| r * r)
            .sum()
    }

    /// The residual `A x − b` and `‖x‖²`.
    fn residual(&self, b: &[f64; ROWS], x: &[f64; M]) -> ([f64; ROWS], f64) {
        let mut res = [0.0; ROWS];
        for i in 0..self.rows {
            res[i] = -b[i];
        }
        let mut x_norm = 0.0;
        for j in 0..self.k {
            x_norm += x[j] * x[j];
            for i in 0..self.rows {
                res[i] += self.a[j][i] * x[j];
            }
        }
        (res, x_norm)
    }

    /// At a subspace minimizer `x` (objective `now`) whose multipliers are all right-signed to
    /// round-off: a bound among `unsigned` (a bit mask; multiplier within its round-off of zero)
    /// whose release lowers the objective by more than the objective's own round-off, if any. Where `ε W_u²` is tiny the
    /// objective is nearly flat along such a command, so its multiplier (first order) drowns in
    /// round-off while the objective's drop (the subspace minimizer with the command free: its
    /// position, resolved to the command's own scale) does not. The first such bound is left
    /// free and returned; every other trial is undone.
    ///
    /// A trial is made only where it could pay: releasing `j` lowers `J` by at most `g_j² / h_j`,
    /// with `h_j = min_z ‖a_j − A_F z‖² ≥ ε w_{u,j}²` (no free column has an entry in `j`'s
    /// regularization row), so with `|g_j| ≤ tol_j` a bound whose `tol_j² / (ε w_{u,j}²)` is
    /// below `J`'s round-off is left as it is — on ordinary problems, every one.
    #[cold]
    #[inline(never)]
    fn release_that_pays(
        &mut self,
        b: &[f64; ROWS],
        b_norm: f64,
        x: &[f64; M],
        unsigned: u32,
        now: f64,
    ) -> Option<usize> {
        let (k, n) = (self.k, self.rows as f64);
        let x_norm = x[..k].iter().map(|v| v * v).sum::<f64>().sqrt();
        // The round-off of one residual entry, and of `J` (`2 ‖r‖ √n δr + n δr²`).
        let dr = f64::EPSILON * n * (self.a_norm * x_norm + b_norm);
        let noise = 2.0 * now.sqrt() * n.sqrt() * dr + n * dr * dr;
        let mut z = [0.0; M];
        for j in 0..k {
            if unsigned & (1 << j) == 0 {
                continue;
            }
            let tol = self.optimality_tolerance * dr * self.col_norm[j];
            let reg = self.a[j][6 + j] * self.a[j][6 + j];
            if tol * tol <= reg * noise {
                continue;
            }
            let held = self.state[j];
            self.state[j] = BoundState::Free;
            self.add_column(j);
            let mut trial = *x;
            let ok = self.subspace_minimizer(b, x, &mut z);
            if ok {
                for c in 0..self.nf {
                    trial[self.free[c]] = z[c];
                }
            }
            // The freed command must move into its range, and the objective drop must be seen.
            let inward = match held {
                BoundState::Lower => trial[j] > self.lower[j],
                _ => trial[j] < self.upper[j],
            };
            if ok && inward && self.objective(b, &trial) < now - noise {
                return Some(j);
            }
            self.remove_column(self.nf - 1);
            self.state[j] = held;
        }
        None
    }

    /// The bound in the working set whose multiplier `g_j = a_jᵀ (A x − b)` has the wrong sign
    /// by the most, relative to `tol_j`, if any exceeds it, and the bounds whose multipliers are
    /// within `tol_j` of zero (no known sign), as a bit mask, with `J = ‖A x − b‖²` when those
    /// are to be tried (else 0). On a lower bound `g_j ≥ 0` is right, on an upper bound
    /// `g_j ≤ 0`.
    fn most_wrong_multiplier(
        &self,
        b: &[f64; ROWS],
        b_norm: f64,
        x: &[f64; M],
    ) -> (Option<usize>, u32, f64) {
        let (k, rows) = (self.k, self.rows);
        let (res, x_norm) = self.residual(b, x);
        let scale = self.optimality_tolerance
            * f64::EPSILON
            * rows as f64
            * (self.a_norm * x_norm.sqrt() + b_norm);
        let mut worst = 1.0;
        let mut release = None;
        let mut unsigned = 0u32;
        for j in 0..k {
            let s = self.state[j];
            if s == BoundState::Free {
                continue;
            }
            let g: f64 = (0..rows).map(|i| self.a[j][i] * res[i]).sum();
            let violation = if s == BoundState::Lower { -g } else { g };
            let ratio = violation / (scale * self.col_norm[j]).max(f64::MIN_POSITIVE);
            if ratio.abs() <= 1.0 {
                unsigned |= 1 << j;
            }
            if ratio > worst {
                worst = ratio;
                release = Some(j);
            }
        }
        // `J` where a trial release may follow (none needs it otherwise).
        let objective = if release.is_none() && unsigned != 0 {
            res[..rows].iter().map(|r| r * r).sum()
        } else {
            0.0
        };
        (release, unsigned, objective)
    }
}

impl Allocator for ActiveSet {
    fn name(&self) -> &'static str {
        "active_set"
    }
    fn problem(&self) -> &AllocationProblem {
        &self.problem
    }
    fn solve(&mut self, desired: &Vector6<f64>) -> (DVector<f64>, Status, u32) {
        let mut x = [0.0; M];
        let (status, it) = self.solve_stack(desired, &mut x);
        (DVector::from_column_slice(&x[..self.k]), status, it)
    }
    fn solve_into(&mut self, desired: &Vector6<f64>, commands: &mut DVector<f64>) -> (Status, u32) {
        let mut x = [0.0; M];
        let (status, it) = self.solve_stack(desired, &mut x);
        if commands.len() == self.k {
            commands.copy_from_slice(&x[..self.k]);
        } else {
            *commands = DVector::from_column_slice(&x[..self.k]);
        }
        (status, it)
    }
}
