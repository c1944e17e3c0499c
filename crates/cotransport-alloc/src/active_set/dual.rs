//! The dual active-set method (Goldfarb and Idnani 1983, in the form DAQP uses for box
//! constraints) on the allocation QP `min ‖A u − b‖²`, `u_min ≤ u ≤ u_max`: the cold path of
//! [`super::ActiveSet`], for solves past the closed form that are unrelated to the last.
//!
//! With `H = AᵀA` and the unconstrained minimizer `u*`, fixing the commands of a working set `S`
//! at their bounds `c_S` gives `u = u* − H⁻¹ N λ`, where `N` holds the constraint normals
//! `n_i = σ_i e_{j_i}` (`σ = +1` on an upper bound, `−1` on a lower one) and the multipliers solve
//! `G λ = Nᵀ u* − σ c_S` with `G = Nᵀ H⁻¹ N`, whose entries `σ_i σ_l (H⁻¹)_{j_i j_l}` are a signed
//! principal submatrix of `H⁻¹`. `H⁻¹ = R₀⁻¹ R₀⁻ᵀ` is formed once, at setup, from the QR of `A`,
//! so a solve never factors anything larger than `G` (at most k×k, Cholesky, a row appended per
//! added bound).
//!
//! The iterates stay dual feasible (`λ ≥ 0`): each adds the most violated bound (violation per
//! unit of the command's range) and raises its multiplier `t` until the bound holds or a
//! multiplier of the working set reaches zero, in which case that bound leaves and the same one
//! is raised further. With `H` positive definite and the constraints on distinct commands, `G`
//! stays positive definite and the method ends in at most a few steps per bound active at the
//! optimum. It starts from no bound at all: [`super::ActiveSet`] uses it where the last working
//! set is no warm start (the first solve, and a jump of the unconstrained minimizer).
//!
//! The answer is accurate to `cond(H)` round-off, not `cond(A)`'s as the primal method's QR: the
//! caller tests it against the KKT conditions and hands it to the primal method when it fails.

// Dense kernels over stack arrays indexed by several loop variables.
#![allow(clippy::needless_range_loop)]

use super::M;
use crate::BoundState;

/// A violation below this many round-off units of a command's scale (`max(|u_min|, |u_max|)`)
/// counts as none: clipping it changes `g_j` by at most `32 · 2⁻⁵² ‖a_j‖² max(|u_min|, |u_max|)`,
/// at most `8 / (6 + k)` of the KKT test's tolerance where the command's scale is no larger than
/// `‖u‖` (module docs of [`super`]); the test decides in every case.
const FEASIBILITY: f64 = 32.0 * f64::EPSILON;

/// `y += a x` over the whole stack array (a fixed length, so it vectorises; entries past the
/// actuator count are zero in every operand).
#[inline(always)]
fn axpy(a: f64, x: &[f64; M], y: &mut [f64; M]) {
    for r in 0..M {
        y[r] += a * x[r];
    }
}

/// The dual active-set solver's state: `H⁻¹`, the bounds and the working set with its factor.
#[derive(Debug, Clone)]
pub(super) struct Dual {
    k: usize,
    /// `H⁻¹`, symmetric, every entry stored.
    hinv: [[f64; M]; M],
    lower: [f64; M],
    upper: [f64; M],
    /// `FEASIBILITY · max(|u_min|, |u_max|)` per command.
    feasible: [f64; M],
    /// `1 / (u_max − u_min)`: violations are compared per unit of range.
    per_range: [f64; M],
    /// The working set in order: constraint `i` holds command `act[i]` on the bound of side
    /// `sign[i]` (`+1` upper, `−1` lower) with multiplier `lambda[i] ≥ 0`.
    act: [usize; M],
    sign: [f64; M],
    lambda: [f64; M],
    na: usize,
    /// The Cholesky factor of `G`, lower: `l[i][c]` for `c ≤ i < na`.
    l: [[f64; M]; M],
}

impl Dual {
    /// From the triangle `R₀` of `A = Q₀ R₀` (k×k, upper) and the bounds.
    pub(super) fn new(k: usize, r0: &[[f64; M]; M], lower: &[f64; M], upper: &[f64; M]) -> Self {
        // R₀⁻¹, upper, by columns: R₀ x = e_c.
        let mut rinv = [[0.0; M]; M];
        for c in 0..k {
            for i in (0..=c).rev() {
                let mut v = if i == c { 1.0 } else { 0.0 };
                for l in i + 1..=c {
                    v -= r0[i][l] * rinv[l][c];
                }
                rinv[i][c] = v / r0[i][i];
            }
        }
        let mut hinv = [[0.0; M]; M];
        for i in 0..k {
            for j in 0..=i {
                let v: f64 = (i.max(j)..k).map(|l| rinv[i][l] * rinv[j][l]).sum();
                hinv[i][j] = v;
                hinv[j][i] = v;
            }
        }
        let mut feasible = [0.0; M];
        let mut per_range = [0.0; M];
        for j in 0..k {
            feasible[j] = FEASIBILITY * lower[j].abs().max(upper[j].abs());
            per_range[j] = 1.0 / (upper[j] - lower[j]);
        }
        Self {
            k,
            hinv,
            lower: *lower,
            upper: *upper,
            feasible,
            per_range,
            act: [0; M],
            sign: [0.0; M],
            lambda: [0.0; M],
            na: 0,
            l: [[0.0; M]; M],
        }
    }

    /// The bound of constraint side `sign` on command `j`.
    fn bound(&self, j: usize, sign: f64) -> f64 {
        if sign > 0.0 {
            self.upper[j]
        } else {
            self.lower[j]
        }
    }

    /// `G`'s entry for constraints `i` and `l` of the working set (or a candidate `(j, σ)`).
    fn gram(&self, ji: usize, si: f64, jl: usize, sl: f64) -> f64 {
        si * sl * self.hinv[ji][jl]
    }

    /// Factors `G` of the working set afresh; false if it is not numerically positive definite.
    fn factor(&mut self) -> bool {
        for i in 0..self.na {
            for c in 0..=i {
                let mut v = self.gram(self.act[i], self.sign[i], self.act[c], self.sign[c]);
                for l in 0..c {
                    v -= self.l[i][l] * self.l[c][l];
                }
                if c == i {
                    if v <= 0.0 || v.is_nan() {
                        return false;
                    }
                    self.l[i][i] = v.sqrt();
                } else {
                    self.l[i][c] = v / self.l[c][c];
                }
            }
        }
        true
    }

    /// `L y = g` in place.
    fn forward(&self, y: &mut [f64; M]) {
        for i in 0..self.na {
            let mut v = y[i];
            for c in 0..i {
                v -= self.l[i][c] * y[c];
            }
            y[i] = v / self.l[i][i];
        }
    }

    /// `Lᵀ x = y` in place.
    fn backward(&self, y: &mut [f64; M]) {
        for i in (0..self.na).rev() {
            let mut v = y[i];
            for c in i + 1..self.na {
                v -= self.l[c][i] * y[c];
            }
            y[i] = v / self.l[i][i];
        }
    }

    /// Removes constraint `q` from the working set and refactors `G`.
    fn remove(&mut self, q: usize) -> bool {
        for i in q..self.na - 1 {
            self.act[i] = self.act[i + 1];
            self.sign[i] = self.sign[i + 1];
            self.lambda[i] = self.lambda[i + 1];
        }
        self.na -= 1;
        self.factor()
    }

    /// One step of iterative refinement from the gradient `g = Aᵀ (A x − b)` computed
    /// accurately from the residual: `x ← x − P g`, `P = H⁻¹ − H⁻¹ N G⁻¹ Nᵀ H⁻¹` the inverse
    /// Hessian on the free commands (`Nᵀ P = 0`: the working set stays on its bounds), so the
    /// error `cond(H)` round-off left in the free commands shrinks by that factor per step.
    pub(super) fn refine(&self, g: &[f64; M], x: &mut [f64; M]) {
        let k = self.k;
        // Only the free gradient counts (P N = 0); the working set's entries, the multipliers
        // and of order one, would cancel in P g to cond(H) round-off.
        let mut gf = *g;
        for i in 0..self.na {
            gf[self.act[i]] = 0.0;
        }
        let mut v = [0.0; M];
        for c in 0..k {
            if gf[c] != 0.0 {
                axpy(gf[c], &self.hinv[c], &mut v);
            }
        }
        let mut mu = [0.0; M];
        for i in 0..self.na {
            mu[i] = self.sign[i] * v[self.act[i]];
        }
        self.forward(&mut mu);
        self.backward(&mut mu);
        axpy(-1.0, &v, x);
        for i in 0..self.na {
            axpy(self.sign[i] * mu[i], &self.hinv[self.act[i]], x);
        }
        for i in 0..self.na {
            let j = self.act[i];
            x[j] = self.bound(j, self.sign[i]);
        }
        for j in 0..k {
            x[j] = x[j].clamp(self.lower[j], self.upper[j]);
        }
    }

    /// The working set as bound states per command.
    pub(super) fn working_set_into(&self, state: &mut [BoundState; M]) {
        state[..self.k].fill(BoundState::Free);
        for i in 0..self.na {
            state[self.act[i]] = if self.sign[i] > 0.0 {
                BoundState::Upper
            } else {
                BoundState::Lower
            };
        }
    }

    /// Solves from the unconstrained minimizer `u*` and no bound into `x`: commands of the
    /// working set exactly on their bounds, the others clipped into theirs. Returns the steps
    /// taken (bounds added plus bounds dropped), or `None` if `G` lost positive definiteness or
    /// `max_steps` ran out.
    pub(super) fn solve(
        &mut self,
        unconstrained: &[f64; M],
        max_steps: u32,
        x: &mut [f64; M],
    ) -> Option<u32> {
        let k = self.k;
        self.na = 0;
        x[..k].copy_from_slice(&unconstrained[..k]);
        let mut in_set = [false; M];
        let mut steps = 0u32;
        loop {
            // The most violated bound, per unit of range.
            let (mut worst, mut add) = (0.0, None);
            for j in 0..k {
                if in_set[j] {
                    continue;
                }
                let over = x[j] - self.upper[j];
                let under = self.lower[j] - x[j];
                let (v, s) = if over > under {
                    (over, 1.0)
                } else {
                    (under, -1.0)
                };
                if v > self.feasible[j] && v * self.per_range[j] > worst {
                    worst = v * self.per_range[j];
                    add = Some((j, s));
                }
            }
            let Some((jp, sp)) = add else { break };
            let cp = self.bound(jp, sp);
            let mut lam_p = 0.0;
            loop {
                steps += 1;
                if steps > max_steps {
                    return None;
                }
                // y = L⁻¹ g, δ = L⁻ᵀ y, s = (H⁻¹)_pp − yᵀ y: the Schur complement of G with p.
                let mut y = [0.0; M];
                for i in 0..self.na {
                    y[i] = self.gram(self.act[i], self.sign[i], jp, sp);
                }
                self.forward(&mut y);
                let mut delta = y;
                self.backward(&mut delta);
                let yy: f64 = y[..self.na].iter().map(|v| v * v).sum();
                let schur = self.hinv[jp][jp] - yy;
                if schur <= 1e-14 * self.hinv[jp][jp] || schur.is_nan() {
                    return None;
                }
                // The full step that puts p on its bound, and the first multiplier to reach zero.
                let t_full = sp * (x[jp] - cp) / schur;
                let (mut t_drop, mut drop) = (f64::INFINITY, None);
                for i in 0..self.na {
                    if delta[i] > 0.0 {
                        let t = self.lambda[i] / delta[i];
                        if t < t_drop {
                            t_drop = t;
                            drop = Some(i);
                        }
                    }
                }
                let t = t_full.min(t_drop);
                // u ← u − t H⁻¹ (n_p − N δ), a column of H⁻¹ (a row: it is symmetric) per term.
                axpy(-t * sp, &self.hinv[jp], x);
                for i in 0..self.na {
                    axpy(t * self.sign[i] * delta[i], &self.hinv[self.act[i]], x);
                }
                for i in 0..self.na {
                    self.lambda[i] -= t * delta[i];
                }
                lam_p += t;
                match drop {
                    Some(q) if t_drop < t_full => {
                        in_set[self.act[q]] = false;
                        if !self.remove(q) {
                            return None;
                        }
                    }
                    _ => {
                        let n = self.na;
                        self.act[n] = jp;
                        self.sign[n] = sp;
                        self.lambda[n] = lam_p;
                        self.l[n][..n].copy_from_slice(&y[..n]);
                        self.l[n][n] = schur.sqrt();
                        self.na += 1;
                        in_set[jp] = true;
                        x[jp] = cp;
                        break;
                    }
                }
            }
        }
        for i in 0..self.na {
            let j = self.act[i];
            x[j] = self.bound(j, self.sign[i]);
        }
        for j in 0..k {
            if !x[j].is_finite() {
                return None;
            }
            x[j] = x[j].clamp(self.lower[j], self.upper[j]);
        }
        Some(steps)
    }
}
