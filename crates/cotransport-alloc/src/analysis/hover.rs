//! The hover margin: how much of every actuator's range is left when the vehicle holds its own
//! weight.
//!
//! Commands are taken normalised, `t_j = (u_j − u_min,j) / (u_max,j − u_min,j)`; the margin of a
//! command vector is that of its tightest actuator, `min_j min(t_j, 1 − t_j)`: the fraction of
//! its range between it and its nearer bound (0 on a bound, 1/2 at mid-range, negative beyond).
//! The **hover margin** is the largest margin over every command vector that realises the hover
//! wrench `w_h = [0, 0, m g, 0, 0, 0]` (vehicle frame: weight along the vehicle's +z) exactly:
//!
//! `s* = max { min_j min(t_j, 1 − t_j) : B u(t) = w_h }`,
//!
//! a linear program in `(t, s)` (closed form for six actuators, where the commands are unique).
//! `s* ≥ 0` iff hover is attainable. Beside it, the margin of the minimum-norm exact solution in
//! normalised commands about mid-range, `t = ½ + (B D)⁺ (w_h − B (u_min + D/2))`, `D` the
//! diagonal of ranges — what an unweighted pseudo-inverse would fly (it may be negative where
//! `s*` is not).

use nalgebra::{DMatrix, DVector, Matrix6, Vector6};
use serde::Serialize;

use super::{AnalysisError, lp};
use crate::{Effectiveness, Vehicle};

/// Standard gravity, m/s², the default of the analyses.
pub const STANDARD_GRAVITY: f64 = 9.81;

/// A command margin and where it is attained.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Margin {
    /// The margin, a fraction of each range (dimensionless, at most 1/2).
    pub margin: f64,
    /// Commands attaining it (command units: rotor rad²/s², thruster N, wheel N m).
    pub commands: Vec<f64>,
    /// The actuator with the smallest margin at those commands (the lowest index on ties).
    pub tightest: usize,
}

/// The hover margin of a vehicle.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct HoverMargin {
    /// Gravity, m/s².
    pub gravity: f64,
    /// The hover thrust `m g`, N, along the vehicle's +z.
    pub thrust: f64,
    /// The largest margin over the exact hover commands (`s*` of the module's doc): the best
    /// case.
    pub best: Margin,
    /// The margin of the minimum-norm exact hover commands in normalised commands about
    /// mid-range.
    pub minimum_norm: Margin,
}

/// `min_j min(t_j, 1 − t_j)` and its first arg-min, of commands `u`.
fn margin_of(e: &Effectiveness, u: &DVector<f64>) -> (f64, usize) {
    (0..e.len())
        .map(|j| {
            let t = (u[j] - e.lower[j]) / (e.upper[j] - e.lower[j]);
            (t.min(1.0 - t), j)
        })
        .fold((f64::INFINITY, 0), |a, b| if b.0 < a.0 { b } else { a })
}

fn margin_record(e: &Effectiveness, u: &DVector<f64>) -> Margin {
    let (margin, tightest) = margin_of(e, u);
    Margin {
        margin,
        commands: u.iter().copied().collect(),
        tightest,
    }
}

/// The largest margin over the commands realising `w` exactly (N and N m, vehicle frame):
/// closed form for six actuators, the linear program [`lp::margin`] otherwise. Negative when
/// `w` is out of reach (for six actuators the commands are then the unique exact solution,
/// beyond their bounds; otherwise the program's optimum, clipped).
pub fn best_margin(e: &Effectiveness, w: &Vector6<f64>) -> Result<Margin, AnalysisError> {
    if e.len() == 6 {
        let b = Matrix6::from_fn(|i, j| e.matrix[(i, j)]);
        let u = b.try_inverse().ok_or_else(|| AnalysisError::Invalid {
            field: "effectiveness".into(),
            reason: "is singular".into(),
        })? * w;
        return Ok(margin_record(e, &DVector::from_column_slice(u.as_slice())));
    }
    let solution = lp::margin(e, w)?;
    let (_, tightest) = margin_of(e, &solution.commands);
    Ok(Margin {
        margin: solution.value,
        commands: solution.commands.iter().copied().collect(),
        tightest,
    })
}

/// The minimum-norm exact solution in normalised commands about mid-range, and its margin.
pub fn minimum_norm_margin(e: &Effectiveness, w: &Vector6<f64>) -> Result<Margin, AnalysisError> {
    let k = e.len();
    let range = &e.upper - &e.lower;
    let mid = (&e.lower + &e.upper) * 0.5;
    let bd = DMatrix::from_fn(6, k, |i, j| e.matrix[(i, j)] * range[j]);
    let pinv = bd
        .svd(true, true)
        .pseudo_inverse(crate::vehicle::RANK_RTOL)
        .map_err(|reason| AnalysisError::Invalid {
            field: "effectiveness".into(),
            reason: reason.into(),
        })?;
    let rhs = DVector::from_column_slice((w - e.wrench(&mid)).as_slice());
    let dt = pinv * rhs;
    let u = DVector::from_fn(k, |j, _| mid[j] + dt[j] * range[j]);
    Ok(margin_record(e, &u))
}

/// The hover margin at gravity `g` (m/s², finite, ≥ 0; [`STANDARD_GRAVITY`] on Earth, 0 for
/// the margin at rest in orbit). Refused with [`AnalysisError::CannotHover`] (naming the
/// actuator furthest out and by how much) when the weight is out of reach, i.e. `s* < 0` beyond
/// 1e-9 of a range.
pub fn hover_margin(vehicle: &Vehicle, gravity: f64) -> Result<HoverMargin, AnalysisError> {
    if !(gravity.is_finite() && gravity >= 0.0) {
        return Err(AnalysisError::Invalid {
            field: "gravity".into(),
            reason: format!("must be finite and >= 0 m/s², got {gravity}"),
        });
    }
    let e = vehicle.effectiveness()?;
    let thrust = vehicle.body.mass() * gravity;
    let w = Vector6::new(0.0, 0.0, thrust, 0.0, 0.0, 0.0);
    let best = best_margin(&e, &w)?;
    if best.margin < -super::reach::INSIDE_RTOL {
        return Err(AnalysisError::CannotHover {
            vehicle: vehicle.name.clone(),
            gravity,
            weight: thrust,
            actuator: best.tightest,
            excess: -best.margin,
        });
    }
    Ok(HoverMargin {
        gravity,
        thrust,
        minimum_norm: minimum_norm_margin(&e, &w)?,
        best,
    })
}
