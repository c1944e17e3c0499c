//! `M(R)` is symmetric positive definite (docs/model.md §2).
//!
//! faer does the linear algebra: the self-adjoint eigendecomposition gives the smallest and largest
//! eigenvalue and an LLᵀ (Cholesky) factorization must succeed. Both read only one triangle, so
//! symmetry is checked separately: a non-symmetric `M` (the paper's printed one) fails here even
//! though its symmetric part is positive definite.

use faer::{Mat, Side};
use nalgebra::Matrix6;

use crate::evidence::{Bound, Check, Figure, Outcome, Reduce};
use crate::model_under_test::DynamicsModel;
use crate::motion::Motion;

/// Largest accepted `‖M − Mᵀ‖_F / ‖M‖_F`: `M = T M_b Tᵀ` is formed with a few dozen roundings.
pub const SYMMETRY_TOL: f64 = 64.0 * f64::EPSILON;

/// Copies a nalgebra 6×6 matrix into a faer matrix.
pub fn to_faer(m: &Matrix6<f64>) -> Mat<f64> {
    Mat::from_fn(6, 6, |i, j| m[(i, j)])
}

/// The figures of one `M`: relative asymmetry, extreme eigenvalues, whether Cholesky succeeds.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MassMatrixFigures {
    /// `‖M − Mᵀ‖_F / ‖M‖_F`.
    pub asymmetry: f64,
    /// Smallest eigenvalue of the lower triangle's self-adjoint matrix (NaN if the solver fails).
    pub min_eigenvalue: f64,
    /// Largest eigenvalue (NaN if the solver fails).
    pub max_eigenvalue: f64,
    /// Whether faer's LLᵀ factorization succeeded.
    pub cholesky_ok: bool,
}

/// Computes the figures of one mass matrix.
pub fn mass_matrix_figures(m: &Matrix6<f64>) -> MassMatrixFigures {
    let asymmetry = (m - m.transpose()).norm() / m.norm();
    let fm = to_faer(m);
    let (min_eigenvalue, max_eigenvalue) = match fm.self_adjoint_eigenvalues(Side::Lower) {
        Ok(e) => (e[0], e[e.len() - 1]),
        Err(_) => (f64::NAN, f64::NAN),
    };
    MassMatrixFigures {
        asymmetry,
        min_eigenvalue,
        max_eigenvalue,
        cholesky_ok: fm.llt(Side::Lower).is_ok(),
    }
}

/// The check: symmetric, smallest eigenvalue > 0, Cholesky succeeds.
#[derive(Debug, Clone, Copy, Default)]
pub struct MassMatrixPositiveDefinite;

impl Check for MassMatrixPositiveDefinite {
    fn name(&self) -> &'static str {
        "mass_matrix_spd"
    }
    fn property(&self) -> &'static str {
        "M(R) symmetric positive definite"
    }
    fn statistic(&self) -> &'static str {
        "smallest eigenvalue of M (kg or kg m²)"
    }
    fn bound(&self) -> Bound {
        Bound::Above(0.0)
    }
    fn evaluate(&self, model: &dyn DynamicsModel, motion: &Motion) -> Outcome {
        let f = mass_matrix_figures(&model.mass_matrix(&motion.rotation));
        let symmetric = f.asymmetry <= SYMMETRY_TOL;
        Outcome {
            value: f.min_eigenvalue,
            ok: symmetric && f.cholesky_ok && self.bound().holds(f.min_eigenvalue),
            figures: vec![
                Figure {
                    name: "largest eigenvalue",
                    value: f.max_eigenvalue,
                    reduce: Reduce::Max,
                },
                Figure {
                    name: "largest asymmetry |M-Mᵀ|/|M|",
                    value: f.asymmetry,
                    reduce: Reduce::Max,
                },
                Figure {
                    name: "Cholesky failures",
                    value: f64::from(u8::from(!f.cholesky_ok)),
                    reduce: Reduce::Sum,
                },
            ],
        }
    }
}
