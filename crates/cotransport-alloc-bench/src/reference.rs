//! The exact answer to every problem, independent of the solvers it scores.
//!
//! The QP is formed here from the effectiveness and the weights in use (not from the problem's
//! own `A`): `J(u) = ‖A u − b‖²`, `A = [W_w B; √ε W_u]`, `b = [W_w w; √ε W_u u_pref]`, strictly
//! convex, so its minimizer is unique and any point meeting the KKT conditions is it. In order:
//!
//! 1. **closed form**: the unconstrained minimizer (a QR of `A`), when it lies in the box;
//! 2. **enumeration** for up to [`ENUMERATE_MAX`] actuators: every one of the `3^k` active sets
//!    (each command free, at its lower or at its upper bound), the free commands by least
//!    squares, the best subspace minimizer inside the box;
//! 3. **KKT certificate** otherwise: the bound patterns of the methods' own answers (a command
//!    within [`PATTERN_RTOL`] of a bound read both ways), each solved
//!    again here for its subspace minimizer and kept if it is inside the box and every bound's
//!    multiplier has the right sign to within [`KKT_UNITS`] round-off units (a unit is
//!    `2⁻⁵² (6 + k) ‖a_j‖ (‖A‖ ‖u‖ + ‖b‖)`, the scale of a multiplier's round-off). A problem no
//!    pattern certifies has no reference, and its scores are left empty.

use cotransport_alloc::AllocationProblem;
use nalgebra::{DMatrix, DVector, Vector6};

/// Up to this many actuators the reference enumerates every active set (`3^6 = 729`).
pub const ENUMERATE_MAX: usize = 6;

/// A bound pattern certifies its subspace minimizer when no multiplier is wrong-signed by more
/// than this many round-off units (the exact active set's worst on its KKT test is 3.97).
pub const KKT_UNITS: f64 = 64.0;

/// A command this close to a bound, as a fraction of its range, is read both as on it and as
/// free when a method's answer is turned into bound patterns to certify.
pub const PATTERN_RTOL: f64 = 1e-7;

/// How a reference was found.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum How {
    /// The unconstrained minimizer, inside the box.
    ClosedForm,
    /// The best of all `3^k` active sets.
    Enumerated,
    /// A method's bound pattern, solved again and certified by its KKT conditions.
    Certified,
}

impl How {
    /// The name in tables.
    pub fn name(self) -> &'static str {
        match self {
            Self::ClosedForm => "closed-form",
            Self::Enumerated => "enumerated",
            Self::Certified => "kkt-certified",
        }
    }
}

/// The exact minimizer of one problem.
#[derive(Debug, Clone, PartialEq)]
pub struct Reference {
    /// `J(u*)` (dimensionless).
    pub objective: f64,
    /// `‖W_w (B u* − w)‖`, the least weighted wrench residual any method can leave.
    pub residual: f64,
    /// `u*` (command units).
    pub commands: DVector<f64>,
    /// How it was found.
    pub how: How,
}

/// A bound state in a pattern.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
enum Side {
    Free,
    Lower,
    Upper,
}

/// The least-squares data of one problem, formed from the effectiveness and weights in use.
#[derive(Debug, Clone)]
pub struct LeastSquares {
    a: DMatrix<f64>,
    /// `√ε W_u u_pref` rows of `b` (the wrench rows are filled per problem).
    reg_rhs: DVector<f64>,
    axis: Vector6<f64>,
    lower: DVector<f64>,
    upper: DVector<f64>,
    norm_a: f64,
}

impl LeastSquares {
    /// `A` and the fixed part of `b` for `problem` (module docs).
    pub fn new(problem: &AllocationProblem) -> Self {
        let e = &problem.effectiveness;
        let w = &problem.weights;
        let k = e.len();
        let se = w.regularization.sqrt();
        let axis = Vector6::from_fn(|i, _| w.axis[i]);
        let a = DMatrix::from_fn(6 + k, k, |i, j| {
            if i < 6 {
                axis[i] * e.matrix[(i, j)]
            } else if i - 6 == j {
                se * w.actuator[j]
            } else {
                0.0
            }
        });
        let reg_rhs = DVector::from_fn(k, |j, _| se * w.actuator[j] * w.preferred[j]);
        let norm_a = a.norm();
        Self {
            a,
            reg_rhs,
            axis,
            lower: e.lower.clone(),
            upper: e.upper.clone(),
            norm_a,
        }
    }

    /// The number of actuators.
    pub fn len(&self) -> usize {
        self.a.ncols()
    }

    /// Never true: a problem has actuators.
    pub fn is_empty(&self) -> bool {
        self.a.ncols() == 0
    }

    fn rhs(&self, w: &Vector6<f64>) -> DVector<f64> {
        let k = self.len();
        DVector::from_fn(6 + k, |i, _| {
            if i < 6 {
                self.axis[i] * w[i]
            } else {
                self.reg_rhs[i - 6]
            }
        })
    }

    /// `J(u)` for the desired wrench `w`.
    pub fn objective(&self, u: &DVector<f64>, w: &Vector6<f64>) -> f64 {
        (&self.a * u - self.rhs(w)).norm_squared()
    }

    /// `‖W_w (B u − w)‖`.
    pub fn residual(&self, u: &DVector<f64>, w: &Vector6<f64>) -> f64 {
        let r = self.a.rows(0, 6) * u;
        (0..6)
            .map(|i| (r[i] - self.axis[i] * w[i]).powi(2))
            .sum::<f64>()
            .sqrt()
    }

    /// `J`'s own round-off at `u`: `2 ‖r‖ √n δ + n δ²`, `δ = 2⁻⁵² (6 + k)(‖A‖‖u‖ + ‖b‖)` the
    /// round-off of one residual entry.
    pub fn objective_roundoff(&self, u: &DVector<f64>, w: &Vector6<f64>) -> f64 {
        let b = self.rhs(w);
        let r = (&self.a * u - &b).norm();
        let n = (6 + self.len()) as f64;
        let delta = f64::EPSILON * n * (self.norm_a * u.norm() + b.norm());
        2.0 * r * n.sqrt() * delta + n * delta * delta
    }

    /// The largest distance of a command outside its range, as a fraction of the range.
    pub fn violation(&self, u: &DVector<f64>) -> f64 {
        (0..self.len())
            .map(|j| {
                let range = self.upper[j] - self.lower[j];
                ((self.lower[j] - u[j]).max(u[j] - self.upper[j]) / range).max(0.0)
            })
            .fold(0.0, f64::max)
    }

    /// The subspace minimizer of `pattern` (bounded commands fixed, the free ones by least
    /// squares through a QR of `A`'s free columns); `None` if a free command leaves its range
    /// or the free columns are singular.
    fn subspace_minimizer(&self, pattern: &[Side], b: &DVector<f64>) -> Option<DVector<f64>> {
        let k = self.len();
        let mut u = DVector::zeros(k);
        let mut free = Vec::with_capacity(k);
        for j in 0..k {
            match pattern[j] {
                Side::Free => free.push(j),
                Side::Lower => u[j] = self.lower[j],
                Side::Upper => u[j] = self.upper[j],
            }
        }
        if !free.is_empty() {
            let d = b - &self.a * &u;
            let qr = self.a.select_columns(&free).qr();
            let z = qr.r().solve_upper_triangular(&(qr.q().transpose() * d))?;
            for (i, &j) in free.iter().enumerate() {
                if !(z[i] >= self.lower[j] && z[i] <= self.upper[j]) {
                    return None;
                }
                u[j] = z[i];
            }
        }
        Some(u)
    }

    /// Whether `u` meets the KKT conditions of `pattern` to [`KKT_UNITS`].
    fn kkt_holds(&self, pattern: &[Side], u: &DVector<f64>, b: &DVector<f64>) -> bool {
        let r = &self.a * u - b;
        let floor = f64::EPSILON * (6 + self.len()) as f64 * (self.norm_a * u.norm() + b.norm());
        (0..self.len()).all(|j| {
            let g = self.a.column(j).dot(&r);
            let unit = floor * self.a.column(j).norm();
            let wrong = match pattern[j] {
                Side::Free => g.abs(),
                Side::Lower => -g,
                Side::Upper => g,
            };
            wrong <= KKT_UNITS * unit
        })
    }

    /// The bound patterns `u` may stand for: each command within [`PATTERN_RTOL`] of a bound
    /// (but not on it) both at that bound and free, every combination (up to 2^10; beyond, the
    /// nearest reading only).
    fn patterns_of(&self, u: &DVector<f64>) -> Vec<Vec<Side>> {
        let k = self.len();
        let mut base = Vec::with_capacity(k);
        let mut unsure = Vec::new();
        for j in 0..k {
            let tol = PATTERN_RTOL * (self.upper[j] - self.lower[j]);
            let (side, exact) = if u[j] <= self.lower[j] + tol {
                (Side::Lower, u[j] <= self.lower[j])
            } else if u[j] >= self.upper[j] - tol {
                (Side::Upper, u[j] >= self.upper[j])
            } else {
                (Side::Free, true)
            };
            if !exact {
                unsure.push(j);
            }
            base.push(side);
        }
        if unsure.len() > 10 {
            return vec![base];
        }
        (0..1usize << unsure.len())
            .map(|code| {
                let mut p = base.clone();
                for (bit, &j) in unsure.iter().enumerate() {
                    if code & (1 << bit) != 0 {
                        p[j] = Side::Free;
                    }
                }
                p
            })
            .collect()
    }

    fn reference(&self, u: DVector<f64>, w: &Vector6<f64>, how: How) -> Reference {
        Reference {
            objective: self.objective(&u, w),
            residual: self.residual(&u, w),
            commands: u,
            how,
        }
    }

    /// The exact minimizer for `w` (module docs), `candidates` the methods' answers whose bound
    /// patterns may certify it when there are too many actuators to enumerate.
    pub fn solve(&self, w: &Vector6<f64>, candidates: &[&DVector<f64>]) -> Option<Reference> {
        let k = self.len();
        let b = self.rhs(w);
        let all_free = vec![Side::Free; k];
        if let Some(u) = self.subspace_minimizer(&all_free, &b) {
            return Some(self.reference(u, w, How::ClosedForm));
        }
        if k <= ENUMERATE_MAX {
            let mut best: Option<(f64, DVector<f64>)> = None;
            let mut pattern = vec![Side::Free; k];
            for code in 0..3usize.pow(k as u32) {
                let mut rest = code;
                for p in pattern.iter_mut() {
                    *p = match rest % 3 {
                        0 => Side::Free,
                        1 => Side::Lower,
                        _ => Side::Upper,
                    };
                    rest /= 3;
                }
                if let Some(u) = self.subspace_minimizer(&pattern, &b) {
                    let j = (&self.a * &u - &b).norm_squared();
                    if best.as_ref().is_none_or(|(jb, _)| j < *jb) {
                        best = Some((j, u));
                    }
                }
            }
            return best.map(|(_, u)| self.reference(u, w, How::Enumerated));
        }
        let mut tried: Vec<Vec<Side>> = Vec::new();
        for c in candidates {
            if c.len() != k || c.iter().any(|v| !v.is_finite()) {
                continue;
            }
            for pattern in self.patterns_of(c) {
                if tried.contains(&pattern) {
                    continue;
                }
                if let Some(u) = self.subspace_minimizer(&pattern, &b)
                    && self.kkt_holds(&pattern, &u, &b)
                {
                    return Some(self.reference(u, w, How::Certified));
                }
                tried.push(pattern);
            }
        }
        None
    }
}
