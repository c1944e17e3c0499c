//! The classic control-allocation methods, as baselines beside the exact QP solvers: each is a
//! published algorithm implemented as its sources define it, on the same
//! [`AllocationProblem`](crate::AllocationProblem) (its weights, `ε` and `u_pref`), and each
//! has a failure mode the exact solvers do not (docs/allocation.md, "The classic methods").
//!
//! - [`redistributed`]: the redistributed pseudo-inverse (Virnig & Bodden 1994), which is also
//!   the cascaded generalized inverse (Bordignon 1996; QCAT's `cgi_alloc`): clip the violators,
//!   fix them, re-solve the rest;
//! - [`direct`]: Durham's direct allocation (1993), the largest attainable wrench along the
//!   desired direction, from the attainable set's facets;
//! - [`fixed_point`]: the fixed-point iteration of Burken et al. (2001; QCAT's `fxp_alloc`), a
//!   projected gradient on `J` with a fixed number of steps.
//!
//! `least_squares_in_place` (crate-private) is the shared kernel: a Householder QR of a few columns of the
//! stacked matrix `A`, in a buffer allocated once.

pub mod direct;
pub mod fixed_point;
pub mod redistributed;

pub use direct::DirectAllocation;
pub use fixed_point::FixedPoint;
pub use redistributed::{CascadedGeneralizedInverse, RedistributedPseudoInverse};

use nalgebra::{DMatrix, DVector};

/// Solves `min ‖M x − r‖` over the first `n` columns of `m` by a Householder QR done in place
/// (`m` and `r` are overwritten), writing `x[0..n]`. Returns `false`, leaving `x` unspecified,
/// when a column is dependent on the ones before it to `2⁻⁵² · rows` of its norm (then the
/// least-squares solution is not unique). No allocation.
pub(crate) fn least_squares_in_place(
    m: &mut DMatrix<f64>,
    n: usize,
    r: &mut DVector<f64>,
    x: &mut [f64],
) -> bool {
    let rows = m.nrows();
    debug_assert!(n <= m.ncols() && n <= rows && r.len() == rows && x.len() >= n);
    for j in 0..n {
        let col_norm = (0..rows).map(|i| m[(i, j)] * m[(i, j)]).sum::<f64>().sqrt();
        let norm = (j..rows).map(|i| m[(i, j)] * m[(i, j)]).sum::<f64>().sqrt();
        if norm.is_nan() || norm <= f64::EPSILON * rows as f64 * col_norm {
            return false;
        }
        // v = x − α e₁ with α = −sign(x₀)‖x‖ (no cancellation); H = I − 2 v vᵀ / vᵀv.
        let alpha = if m[(j, j)] > 0.0 { -norm } else { norm };
        m[(j, j)] -= alpha;
        let vv: f64 = (j..rows).map(|i| m[(i, j)] * m[(i, j)]).sum();
        for c in j + 1..n {
            let dot: f64 = (j..rows).map(|i| m[(i, j)] * m[(i, c)]).sum();
            let f = 2.0 * dot / vv;
            for i in j..rows {
                m[(i, c)] -= f * m[(i, j)];
            }
        }
        let dot: f64 = (j..rows).map(|i| m[(i, j)] * r[i]).sum();
        let f = 2.0 * dot / vv;
        for i in j..rows {
            r[i] -= f * m[(i, j)];
        }
        m[(j, j)] = alpha;
    }
    for j in (0..n).rev() {
        let s: f64 = (j + 1..n).map(|c| m[(j, c)] * x[c]).sum();
        x[j] = (r[j] - s) / m[(j, j)];
    }
    true
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The in-place QR's solution is nalgebra's least-squares solution of the same columns.
    #[test]
    fn the_in_place_least_squares_is_the_qr_solution() {
        let a = DMatrix::from_fn(9, 5, |i, j| {
            ((i * 7 + j * 3) % 11) as f64 - 5.0 + 0.1 * j as f64
        });
        let r = DVector::from_fn(9, |i, _| (i as f64).sin());
        let sub = a.columns(0, 3).into_owned();
        let reference = sub.clone().svd(true, true).solve(&r, 1e-14).unwrap();
        let (mut m, mut rr, mut x) = (a.clone(), r.clone(), [0.0; 5]);
        assert!(least_squares_in_place(&mut m, 3, &mut rr, &mut x));
        for j in 0..3 {
            assert!((x[j] - reference[j]).abs() < 1e-12, "{x:?} {reference}");
        }
        // A repeated column is refused.
        let mut dup = a.clone();
        dup.set_column(1, &a.column(0).into_owned());
        let mut rr = r.clone();
        assert!(!least_squares_in_place(&mut dup, 2, &mut rr, &mut x));
    }
}
