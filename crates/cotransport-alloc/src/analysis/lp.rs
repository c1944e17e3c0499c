//! The small linear programs of the analyses, solved by Clarabel (an interior point, here with
//! `P = 0`) in normalised commands `t = (u − u_min) / (u_max − u_min) ∈ [0, 1]`, one extra free
//! variable `s`, and the wrench rows scaled to unit largest entry (N and N m rows compare).
//!
//! - [`margin`]: `max s` subject to `B u = w`, `u_min + s r ≤ u ≤ u_max − s r` (`r` the ranges);
//! - [`line_extent`]: `max s` subject to `B u = w₀ + s d`, `u_min ≤ u ≤ u_max`.
//!
//! Gap and feasibility tolerances are 1e-10 (as the allocation QP's, `clarabel_qp::settings`),
//! so `s` is exact to about 1e-9 of the problem's scale.

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT,
};
use nalgebra::{DMatrix, DVector, Vector6};

use super::AnalysisError;
use crate::Effectiveness;

/// A solved program: the optimal `s` and the commands `u` (command units).
#[derive(Debug, Clone, PartialEq)]
pub struct LpSolution {
    /// The optimal value of `s`.
    pub value: f64,
    /// Commands at the optimum, clipped to their bounds (an interior point stops just inside).
    pub commands: DVector<f64>,
}

/// Dense `max c·x` subject to `A_eq x = b_eq`, `A_le x ≤ b_le`. `Ok(None)` if infeasible.
fn maximize(
    c: &DVector<f64>,
    a_eq: &DMatrix<f64>,
    b_eq: &DVector<f64>,
    a_le: &DMatrix<f64>,
    b_le: &DVector<f64>,
    what: &str,
) -> Result<Option<DVector<f64>>, AnalysisError> {
    let n = c.len();
    let (me, ml) = (a_eq.nrows(), a_le.nrows());
    let (mut rows, mut cols, mut vals) = (Vec::new(), Vec::new(), Vec::new());
    for (offset, a) in [(0, a_eq), (me, a_le)] {
        for j in 0..n {
            for i in 0..a.nrows() {
                if a[(i, j)] != 0.0 {
                    rows.push(offset + i);
                    cols.push(j);
                    vals.push(a[(i, j)]);
                }
            }
        }
    }
    let a = CscMatrix::new_from_triplets(me + ml, n, rows, cols, vals);
    let b: Vec<f64> = b_eq.iter().chain(b_le.iter()).copied().collect();
    let q: Vec<f64> = c.iter().map(|v| -v).collect();
    let p = CscMatrix::zeros((n, n));
    let cones = [
        SupportedConeT::ZeroConeT(me),
        SupportedConeT::NonnegativeConeT(ml),
    ];
    let settings = DefaultSettingsBuilder::default()
        .verbose(false)
        .tol_gap_abs(1e-10)
        .tol_gap_rel(1e-10)
        .tol_feas(1e-10)
        .build()
        .map_err(|e| AnalysisError::LinearProgram {
            what: what.into(),
            status: format!("settings: {e}"),
        })?;
    let mut solver = DefaultSolver::new(&p, &q, &a, &b, &cones, settings).map_err(|e| {
        AnalysisError::LinearProgram {
            what: what.into(),
            status: format!("setup: {e}"),
        }
    })?;
    solver.solve();
    match solver.solution.status {
        SolverStatus::Solved | SolverStatus::AlmostSolved => {
            Ok(Some(DVector::from_column_slice(&solver.solution.x)))
        }
        SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible => Ok(None),
        status => Err(AnalysisError::LinearProgram {
            what: what.into(),
            status: format!("{status:?}"),
        }),
    }
}

/// `B diag(r)` and `w − B u_min`, each row scaled to unit largest entry of `B diag(r)`, `extra`
/// and the right-hand side together.
fn scaled_rows(
    e: &Effectiveness,
    w: &Vector6<f64>,
    extra: Option<&Vector6<f64>>,
) -> (DMatrix<f64>, DVector<f64>) {
    let k = e.len();
    let cols = k + 1;
    let mut a = DMatrix::zeros(6, cols);
    let mut b = DVector::zeros(6);
    let base = w - e.wrench(&e.lower);
    for i in 0..6 {
        for j in 0..k {
            a[(i, j)] = e.matrix[(i, j)] * (e.upper[j] - e.lower[j]);
        }
        if let Some(d) = extra {
            a[(i, k)] = -d[i];
        }
        let scale = a.row(i).amax();
        let scale = if scale > 0.0 { scale } else { 1.0 };
        for j in 0..cols {
            a[(i, j)] /= scale;
        }
        b[i] = base[i] / scale;
    }
    (a, b)
}

fn commands(e: &Effectiveness, t: &DVector<f64>) -> DVector<f64> {
    DVector::from_fn(e.len(), |j, _| {
        (e.lower[j] + t[j] * (e.upper[j] - e.lower[j])).clamp(e.lower[j], e.upper[j])
    })
}

/// The largest fraction `s` of every range that the commands can keep from both bounds while
/// realising `w` exactly (N and N m, vehicle frame): `max s` subject to `B u = w`,
/// `u_min + s r ≤ u ≤ u_max − s r`. Negative when `w` is out of reach; at most 1/2. The
/// commands returned are the optimum's, clipped to the box (so they realise `w` only when
/// `s ≥ 0`).
pub fn margin(e: &Effectiveness, w: &Vector6<f64>) -> Result<LpSolution, AnalysisError> {
    let k = e.len();
    let (a_eq, b_eq) = scaled_rows(e, w, None);
    // t_j − s ≥ 0 and t_j + s ≤ 1.
    let mut a_le = DMatrix::zeros(2 * k, k + 1);
    let mut b_le = DVector::zeros(2 * k);
    for j in 0..k {
        a_le[(j, j)] = -1.0;
        a_le[(j, k)] = 1.0;
        a_le[(k + j, j)] = 1.0;
        a_le[(k + j, k)] = 1.0;
        b_le[k + j] = 1.0;
    }
    let mut c = DVector::zeros(k + 1);
    c[k] = 1.0;
    let x = maximize(&c, &a_eq, &b_eq, &a_le, &b_le, "the command margin")?.ok_or_else(|| {
        AnalysisError::LinearProgram {
            what: "the command margin".into(),
            status: "PrimalInfeasible (B does not span the wrench)".into(),
        }
    })?;
    Ok(LpSolution {
        value: x[k],
        commands: commands(e, &x.rows(0, k).into_owned()),
    })
}

/// The largest `s` with `w₀ + s d` attainable (`max s` subject to `B u = w₀ + s d`,
/// `u_min ≤ u ≤ u_max`; `s` of any sign, in units of the wrench per unit of `d`). `None` when
/// the line misses the attainable set.
pub fn line_extent(
    e: &Effectiveness,
    origin: &Vector6<f64>,
    direction: &Vector6<f64>,
) -> Result<Option<LpSolution>, AnalysisError> {
    let k = e.len();
    let (a_eq, b_eq) = scaled_rows(e, origin, Some(direction));
    let mut a_le = DMatrix::zeros(2 * k, k + 1);
    let mut b_le = DVector::zeros(2 * k);
    for j in 0..k {
        a_le[(j, j)] = -1.0;
        a_le[(k + j, j)] = 1.0;
        b_le[k + j] = 1.0;
    }
    let mut c = DVector::zeros(k + 1);
    c[k] = 1.0;
    Ok(
        maximize(&c, &a_eq, &b_eq, &a_le, &b_le, "a ray in the wrench set")?.map(|x| LpSolution {
            value: x[k],
            commands: commands(e, &x.rows(0, k).into_owned()),
        }),
    )
}
