//! Per-axis limits of the attainable wrench set and the torque authority against thrust
//! (vehicle frame, about the centre of mass; roll, pitch and yaw are the torques about the
//! vehicle's x, y and z axes).

use nalgebra::{Vector3, Vector6};
use serde::Serialize;

use super::{AnalysisError, Zonotope, reach};
use crate::Effectiveness;

/// The wrench components, in the order of `B`'s rows.
pub const COMPONENTS: [&str; 6] = ["f_x", "f_y", "f_z", "τ_x", "τ_y", "τ_z"];

/// The unit of each wrench component.
pub const UNITS: [&str; 6] = ["N", "N", "N", "N m", "N m", "N m"];

/// How far the attainable set reaches along one signed wrench axis.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct AxisLimit {
    /// The signed axis, e.g. `+f_x` or `−τ_z`.
    pub axis: String,
    /// The unit of both figures: N or N m.
    pub unit: &'static str,
    /// The largest component along the signed axis over the whole attainable set, the other
    /// five components free: the support value `h(±e_i)`.
    pub free: f64,
    /// The largest component along the signed axis with the other five components held at the
    /// reference wrench (the hover wrench in [`super::analyse`]): `±w₀_i + t` for the ray cast
    /// `t` from `w₀` along `±e_i`. `None` when the reference is out of reach.
    pub held: Option<f64>,
}

/// For each of the twelve signed axes in the order `+f_x, −f_x, +f_y, …, −τ_z`: the free and
/// held limits about `reference` (N and N m). Ray casts by [`reach::ray`].
pub fn axis_limits(
    e: &Effectiveness,
    reference: &Vector6<f64>,
) -> Result<Vec<AxisLimit>, AnalysisError> {
    let z = Zonotope::wrench_set(e);
    let mut limits = Vec::with_capacity(12);
    for i in 0..6 {
        for sign in [1.0, -1.0] {
            let d = Vector6::ith(i, sign);
            let held = reach::ray(e, reference, &d)?.map(|t| sign * reference[i] + t);
            limits.push(AxisLimit {
                axis: format!("{}{}", if sign > 0.0 { "+" } else { "−" }, COMPONENTS[i]),
                unit: UNITS[i],
                free: z.support(d.as_slice()),
                held,
            });
        }
    }
    Ok(limits)
}

/// The largest torque about the unit `axis` (vehicle frame) realisable while the force is
/// exactly `[0, 0, f_z]` (N) and the torque has no other component: the ray cast from
/// `[0, 0, f_z, 0, 0, 0]` along `[0; axis]`, N m ([`reach::ray`]: closed form for six
/// actuators, linear program otherwise). `None` when that force with zero torque is out of
/// reach.
pub fn torque_authority(
    e: &Effectiveness,
    f_z: f64,
    axis: &Vector3<f64>,
) -> Result<Option<f64>, AnalysisError> {
    let (origin, direction) = authority_ray(f_z, axis)?;
    reach::ray(e, &origin, &direction)
}

/// The origin and direction of [`torque_authority`]'s ray.
pub fn authority_ray(
    f_z: f64,
    axis: &Vector3<f64>,
) -> Result<(Vector6<f64>, Vector6<f64>), AnalysisError> {
    if !f_z.is_finite() {
        return Err(AnalysisError::Invalid {
            field: "thrust".into(),
            reason: format!("must be finite, got {f_z}"),
        });
    }
    let n = axis.norm();
    if !(n.is_finite() && (n - 1.0).abs() < 1e-9) {
        return Err(AnalysisError::Invalid {
            field: "axis".into(),
            reason: format!("must be a unit vector, got |axis| = {n}"),
        });
    }
    Ok((
        Vector6::new(0.0, 0.0, f_z, 0.0, 0.0, 0.0),
        Vector6::new(0.0, 0.0, 0.0, axis.x, axis.y, axis.z),
    ))
}

/// The authority about one body axis, both ways, N m.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Signed {
    /// About `+axis`.
    pub positive: Option<f64>,
    /// About `−axis`, as a magnitude.
    pub negative: Option<f64>,
}

/// The roll, pitch and yaw authority at one thrust ([`torque_authority`]).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct AuthorityPoint {
    /// The thrust `f_z`, N.
    pub thrust: f64,
    /// About x, N m.
    pub roll: Signed,
    /// About y, N m.
    pub pitch: Signed,
    /// About z, N m.
    pub yaw: Signed,
}

/// The authority curve, sampled at the caller's thrusts (N, finite), in their order.
pub fn authority_curve(
    e: &Effectiveness,
    thrusts: &[f64],
) -> Result<Vec<AuthorityPoint>, AnalysisError> {
    thrusts
        .iter()
        .enumerate()
        .map(|(i, &f)| {
            if !f.is_finite() {
                return Err(AnalysisError::Invalid {
                    field: format!("thrusts[{i}]"),
                    reason: format!("must be finite, got {f}"),
                });
            }
            let about = |k: usize| -> Result<Signed, AnalysisError> {
                Ok(Signed {
                    positive: torque_authority(e, f, &Vector3::ith(k, 1.0))?,
                    negative: torque_authority(e, f, &Vector3::ith(k, -1.0))?,
                })
            };
            Ok(AuthorityPoint {
                thrust: f,
                roll: about(0)?,
                pitch: about(1)?,
                yaw: about(2)?,
            })
        })
        .collect()
}
