//! Ray casts in the attainable wrench set: the largest `t ≥ 0` such that every wrench of the
//! segment `w₀ + [0, t] d` is realisable exactly (N and N m, vehicle frame, about the centre of
//! mass; `t` in wrench units per unit of `d`). By convexity that is `w₀` attainable and
//! `w₀ + t d` attainable. Three ways, checked against each other in
//! `tests/vehicle_analysis.rs`:
//!
//! - [`ray_closed_form`]: six actuators, `B` invertible: `u(t) = B⁻¹(w₀ + t d)` is affine in
//!   `t`, and `t` is where the first command meets a bound;
//! - [`ray_lp`]: any number of actuators: the command margin of `w₀` (a linear program) decides
//!   whether `w₀` is attainable, then a second program finds the far end of the line;
//! - [`super::Zonotope::ray_from_facets`]: from the facet list, exact, for up to 16 actuators.
//!
//! [`ray`] picks the closed form for six actuators and the linear program otherwise.

use nalgebra::{Matrix6, Vector6};

use super::{AnalysisError, lp};
use crate::Effectiveness;

/// Commands within this fraction of their range outside a bound still count as inside (the
/// origin's attainability test of the ray casts).
pub const INSIDE_RTOL: f64 = 1e-9;

/// The inputs of a ray cast: a finite origin, a finite non-zero direction.
fn check_ray(origin: &Vector6<f64>, direction: &Vector6<f64>) -> Result<(), AnalysisError> {
    if let Some(i) = (0..6).find(|&i| !origin[i].is_finite()) {
        return Err(AnalysisError::Invalid {
            field: format!("origin[{i}]"),
            reason: format!("is not finite ({})", origin[i]),
        });
    }
    if direction.iter().any(|v| !v.is_finite()) || direction.iter().all(|v| *v == 0.0) {
        return Err(AnalysisError::Invalid {
            field: "direction".into(),
            reason: format!(
                "must be finite and non-zero, got {:?}",
                direction.as_slice()
            ),
        });
    }
    Ok(())
}

/// The closed form for a vehicle with exactly six actuators. `Ok(None)` when `origin` is out
/// of reach (some command of `B⁻¹ w₀` beyond a bound by more than [`INSIDE_RTOL`] of its
/// range).
pub fn ray_closed_form(
    e: &Effectiveness,
    origin: &Vector6<f64>,
    direction: &Vector6<f64>,
) -> Result<Option<f64>, AnalysisError> {
    check_ray(origin, direction)?;
    if e.len() != 6 {
        return Err(AnalysisError::Invalid {
            field: "effectiveness".into(),
            reason: format!("the closed form needs exactly 6 actuators, got {}", e.len()),
        });
    }
    let b = Matrix6::from_fn(|i, j| e.matrix[(i, j)]);
    let inv = b.try_inverse().ok_or_else(|| AnalysisError::Invalid {
        field: "effectiveness".into(),
        reason: "is singular".into(),
    })?;
    let base = inv * origin;
    let rate = inv * direction;
    let mut t = f64::INFINITY;
    for j in 0..6 {
        let (lo, hi) = (e.lower[j], e.upper[j]);
        let tol = INSIDE_RTOL * (hi - lo);
        if base[j] < lo - tol || base[j] > hi + tol {
            return Ok(None);
        }
        if rate[j] > 0.0 {
            t = t.min((hi - base[j]) / rate[j]);
        } else if rate[j] < 0.0 {
            t = t.min((lo - base[j]) / rate[j]);
        }
    }
    Ok(Some(t.max(0.0)))
}

/// The linear-program ray cast, for any number of actuators (Clarabel, see [`lp`]; exact to
/// about 1e-9 of the problem's scale).
pub fn ray_lp(
    e: &Effectiveness,
    origin: &Vector6<f64>,
    direction: &Vector6<f64>,
) -> Result<Option<f64>, AnalysisError> {
    check_ray(origin, direction)?;
    if lp::margin(e, origin)?.value < -INSIDE_RTOL {
        return Ok(None);
    }
    Ok(lp::line_extent(e, origin, direction)?.map(|s| s.value.max(0.0)))
}

/// The ray cast by the closed form for six actuators, by the linear program otherwise.
pub fn ray(
    e: &Effectiveness,
    origin: &Vector6<f64>,
    direction: &Vector6<f64>,
) -> Result<Option<f64>, AnalysisError> {
    if e.len() == 6 {
        ray_closed_form(e, origin, direction)
    } else {
        ray_lp(e, origin, direction)
    }
}
