//! What allocation researchers compute about a vehicle, from its effectiveness `B` (6×k, vehicle
//! frame, about its centre of mass) and command bounds. Wrenches are `[f; τ]` in N and N m;
//! commands in their own units (rotor rad²/s², thruster N, wheel N m).
//!
//! - [`conditioning`]: rank, singular values, condition number of `B` (and per full range);
//! - [`zonotope`]: the attainable set `{B u : u_min ≤ u ≤ u_max}` as a zonotope: support
//!   function, facets in the 6-D wrench space and of the 3-D torque projection (Durham's
//!   attainable moment set), exact margins and ray casts over the facets;
//! - [`lp`]: the two small linear programs (Clarabel) behind margins and ray casts for any k;
//! - [`reach`]: ray casts from a wrench (closed form for six actuators, linear program);
//! - [`hover`]: the hover margin, defined precisely there;
//! - [`authority`]: per-axis force and torque limits, the roll / pitch / yaw authority against
//!   thrust;
//! - [`section`]: exact sections: the 3-D torque set at a given force, roll–pitch polygons;
//! - [`figure`]: the roll–pitch section as SVG;
//! - [`analyse`]: all of it for one vehicle, serializable ([`VehicleAnalysis`], what
//!   `cotransport vehicle` prints).
//!
//! ```
//! use cotransport_alloc::{analysis, presets};
//! use nalgebra::Vector3;
//!
//! let e = presets::hexarotor().effectiveness()?;
//! let roll = analysis::torque_authority(&e, 91.0, &Vector3::x())?.expect("91 N is attainable");
//! assert!((roll - 38.2).abs() < 0.05); // N m
//! # Ok::<(), analysis::AnalysisError>(())
//! ```

pub mod authority;
pub mod conditioning;
pub mod error;
pub mod figure;
pub mod hover;
pub mod lp;
pub mod reach;
pub mod section;
pub mod zonotope;

pub use authority::{
    AuthorityPoint, AxisLimit, Signed, authority_curve, axis_limits, torque_authority,
};
pub use conditioning::Conditioning;
pub use error::AnalysisError;
pub use hover::{HoverMargin, Margin, STANDARD_GRAVITY, hover_margin};
pub use reach::{ray, ray_closed_form, ray_lp};
pub use section::{Section2, Section3, SectionFacet, section2, section3, torque_set_at_force};
pub use zonotope::{Facet, Zonotope};

use nalgebra::{Vector3, Vector6};
use serde::Serialize;

use crate::Vehicle;

/// What [`analyse`] computes at.
#[derive(Debug, Clone, PartialEq)]
pub struct AnalysisOptions {
    /// Gravity, m/s² (finite, ≥ 0): the hover wrench is `[0, 0, m g, 0, 0, 0]`. Default
    /// [`STANDARD_GRAVITY`]; 0 analyses a space vehicle at rest.
    pub gravity: f64,
    /// Thrusts `f_z` (N) at which to sample the torque authority; `None`: the hover thrust (if
    /// positive) and 25, 50 and 75 % of the largest `+f_z` (the support value), ascending.
    pub thrusts: Option<Vec<f64>>,
}

impl Default for AnalysisOptions {
    fn default() -> Self {
        Self {
            gravity: STANDARD_GRAVITY,
            thrusts: None,
        }
    }
}

/// Facet counts of the attainable sets.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FacetCounts {
    /// Facets of the 6-D wrench set `{B u}`.
    pub wrench: usize,
    /// Facets of the 3-D torque projection (Durham's attainable moment set).
    pub torque_projection: usize,
    /// Facets of the 3-D torque set at the hover force, when hover is attainable.
    pub torque_at_hover: Option<usize>,
}

/// Every analysis of one vehicle. Each part that cannot be computed is `None` with the reason
/// in [`Self::notes`].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct VehicleAnalysis {
    /// The vehicle's name.
    pub vehicle: String,
    /// Number of actuators `k`.
    pub actuators: usize,
    /// Mass, kg.
    pub mass: f64,
    /// Gravity, m/s².
    pub gravity: f64,
    /// The hover wrench `[0, 0, m g, 0, 0, 0]`, N and N m: the reference of the held limits.
    pub hover_wrench: [f64; 6],
    /// Of `B` as built.
    pub conditioning: Conditioning,
    /// Of `B diag(u_max − u_min)`.
    pub conditioning_per_range: Conditioning,
    /// The hover margin, when hover is attainable.
    pub hover: Option<HoverMargin>,
    /// Largest force and torque along each signed axis, free and held at the hover wrench.
    pub axis_limits: Vec<AxisLimit>,
    /// Roll, pitch and yaw authority at the sampled thrusts.
    pub authority: Vec<AuthorityPoint>,
    /// How many facets each set has.
    pub facet_counts: Option<FacetCounts>,
    /// The torque projection's facets (N m).
    pub torque_projection: Option<Vec<Facet>>,
    /// The 3-D torque set at the hover force (N m).
    pub torque_at_hover: Option<Section3>,
    /// Its roll–pitch section at zero yaw torque (N m).
    pub roll_pitch_at_hover: Option<Section2>,
    /// The torque projection's roll–pitch section at zero yaw torque, any force (N m).
    pub roll_pitch_any_force: Option<Section2>,
    /// Why a part is missing, one line each.
    pub notes: Vec<String>,
}

/// All analyses of `vehicle` (refused only if its effectiveness is, or an option is bad).
pub fn analyse(
    vehicle: &Vehicle,
    options: &AnalysisOptions,
) -> Result<VehicleAnalysis, AnalysisError> {
    let g = options.gravity;
    if !(g.is_finite() && g >= 0.0) {
        return Err(AnalysisError::Invalid {
            field: "gravity".into(),
            reason: format!("must be finite and >= 0 m/s², got {g}"),
        });
    }
    let e = vehicle.effectiveness()?;
    let mass = vehicle.body.mass();
    let weight = mass * g;
    let hover_wrench = Vector6::new(0.0, 0.0, weight, 0.0, 0.0, 0.0);
    let mut notes = Vec::new();
    let hover = match hover_margin(vehicle, g) {
        Ok(h) => Some(h),
        Err(err @ AnalysisError::CannotHover { .. }) => {
            notes.push(format!("hover: {err}"));
            None
        }
        Err(err) => return Err(err),
    };
    let wrench_set = Zonotope::wrench_set(&e);
    let thrusts = match &options.thrusts {
        Some(t) => t.clone(),
        None => {
            let top = wrench_set.support(&[0.0, 0.0, 1.0, 0.0, 0.0, 0.0]);
            let mut t: Vec<f64> = [0.25, 0.5, 0.75].iter().map(|f| f * top).collect();
            if weight > 0.0 {
                t.push(weight);
            }
            t.sort_by(f64::total_cmp);
            t
        }
    };
    let authority = authority_curve(&e, &thrusts)?;
    let axis_limits = axis_limits(&e, &hover_wrench)?;
    let projection = Zonotope::torque_projection(&e);
    let (mut facet_counts, mut torque_projection) = (None, None);
    let (mut torque_at_hover, mut roll_pitch_at_hover, mut roll_pitch_any_force) =
        (None, None, None);
    match (wrench_set.facets(), projection.facets()) {
        (Ok(wf), Ok(pf)) => {
            let point = hover_wrench.as_slice();
            if hover.is_some() {
                match torque_set_at_force(&wrench_set, &wf, &Vector3::new(0.0, 0.0, weight)) {
                    Ok(s) => torque_at_hover = Some(s),
                    Err(err) => notes.push(format!("torque set at hover: {err}")),
                }
                match section2(&wrench_set, &wf, point, [3, 4]) {
                    Ok(s) => roll_pitch_at_hover = Some(s),
                    Err(err) => notes.push(format!("roll–pitch section at hover: {err}")),
                }
            }
            match section2(&projection, &pf, &[0.0; 3], [0, 1]) {
                Ok(s) => roll_pitch_any_force = Some(s),
                Err(err) => notes.push(format!("roll–pitch section of the projection: {err}")),
            }
            facet_counts = Some(FacetCounts {
                wrench: wf.len(),
                torque_projection: pf.len(),
                torque_at_hover: torque_at_hover.as_ref().map(|s| s.facets.len()),
            });
            torque_projection = Some(pf);
        }
        (Err(err), _) | (_, Err(err)) => notes.push(format!("facets: {err}")),
    }
    Ok(VehicleAnalysis {
        vehicle: vehicle.name.clone(),
        actuators: e.len(),
        mass,
        gravity: g,
        hover_wrench: [0.0, 0.0, weight, 0.0, 0.0, 0.0],
        conditioning: Conditioning::raw(&e),
        conditioning_per_range: Conditioning::normalised(&e),
        hover,
        axis_limits,
        authority,
        facet_counts,
        torque_projection,
        torque_at_hover,
        roll_pitch_at_hover,
        roll_pitch_any_force,
        notes,
    })
}

impl VehicleAnalysis {
    /// The attainable roll–pitch torque at zero yaw torque as SVG: the section at the hover
    /// force filled, the torque projection's section (any force) dashed. Refused when hover is
    /// not attainable (no section at the hover force).
    pub fn torque_svg(&self) -> Result<String, AnalysisError> {
        let at_hover =
            self.roll_pitch_at_hover
                .as_ref()
                .ok_or_else(|| AnalysisError::Unattainable {
                    what: format!("the roll–pitch section of {:?} at hover", self.vehicle),
                    reason: self
                        .notes
                        .first()
                        .cloned()
                        .unwrap_or_else(|| "it was not computed".into()),
                })?;
        let mut outlines = vec![figure::Outline {
            label: format!(
                "force [0, 0, {:.1}] N (hover), τ_z = 0",
                self.hover_wrench[2]
            ),
            section: at_hover,
            filled: true,
        }];
        if let Some(any) = &self.roll_pitch_any_force {
            outlines.push(figure::Outline {
                label: "any force, τ_z = 0 (torque projection)".into(),
                section: any,
                filled: false,
            });
        }
        figure::torque_section_svg(
            &format!(
                "{}: attainable roll–pitch torque at zero yaw torque [N m], g = {} m/s²",
                self.vehicle, self.gravity
            ),
            &outlines,
        )
    }
}
