//! The controlled body: a payload with rigidly attached vehicles (docs/model.md §1).
//!
//! Each part is described in its own frame (mass, centre of mass and inertia about it) and placed
//! in the payload frame B by the position of its frame origin relative to `P_s` and the rotation
//! from its frame to B. The composite's parameters follow from the parallel-axis theorem:
//!
//! ```text
//! m = Σ m_k,   c = Σ m_k c_k / m,
//! J_cm = Σ [ R_k J_k R_kᵀ + m_k (|c_k − c|² I − (c_k − c)(c_k − c)ᵀ) ]
//! ```
//!
//! where `c_k` is part k's centre of mass in B. About `P_s` the 10-vector of the composite is the
//! sum of the parts' 10-vectors (a test checks both routes agree). A vehicle that dies stays
//! attached, so its mass stays in the composite.

use nalgebra::{Matrix3, Rotation3, Vector3};
use serde::{Deserialize, Serialize};

use crate::inertia::{InertiaError, InertialParams, steiner};

/// Where a part's frame sits in the payload frame B.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Placement {
    /// Origin of the part's frame relative to `P_s`, in B, m.
    pub position: Vector3<f64>,
    /// Rotation from the part's frame to B (the mounting rotation).
    pub rotation: Rotation3<f64>,
}

impl Placement {
    /// A part whose frame is B itself (the payload).
    pub fn identity() -> Self {
        Self {
            position: Vector3::zeros(),
            rotation: Rotation3::identity(),
        }
    }

    /// The part's parameters expressed in B about `P_s`.
    ///
    /// A rigid motion preserves physical consistency, so this fails only when round-off pushes a
    /// body that sits on a consistency limit over it.
    pub fn express(&self, part: &InertialParams) -> Result<InertialParams, InertiaError> {
        let r = self.rotation.matrix();
        let com = self.position + r * part.com();
        let inertia = r * part.inertia_com() * r.transpose();
        InertialParams::new(part.mass(), com, inertia)
    }
}

/// One rigidly attached part of the composite.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Part {
    /// A name for reports ("payload", "vehicle 1", …).
    pub name: String,
    /// The part's own parameters, in its own frame.
    pub params: InertialParams,
    /// Where its frame sits in B.
    pub placement: Placement,
}

/// A payload with rigidly attached vehicles.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Composite {
    parts: Vec<Part>,
}

impl Composite {
    /// A composite holding only the payload, whose parameters are given in B about `P_s`.
    pub fn new(payload: InertialParams) -> Self {
        Self {
            parts: vec![Part {
                name: "payload".to_owned(),
                params: payload,
                placement: Placement::identity(),
            }],
        }
    }

    /// Attaches a part rigidly.
    pub fn attach(&mut self, part: Part) -> &mut Self {
        self.parts.push(part);
        self
    }

    /// The parts, payload first.
    pub fn parts(&self) -> &[Part] {
        &self.parts
    }

    /// The composite's parameters in B about `P_s`, by the parallel-axis theorem.
    ///
    /// Consistent parts make a consistent composite, so this fails only when round-off dominates
    /// (masses spanning many orders of magnitude).
    pub fn params(&self) -> Result<InertialParams, InertiaError> {
        let placed = self
            .parts
            .iter()
            .map(|p| p.placement.express(&p.params))
            .collect::<Result<Vec<_>, _>>()?;
        let mass: f64 = placed.iter().map(InertialParams::mass).sum();
        let com = placed
            .iter()
            .map(|p| p.com() * p.mass())
            .sum::<Vector3<f64>>()
            / mass;
        let inertia: Matrix3<f64> = placed
            .iter()
            .map(|p| p.inertia_com() + steiner(p.mass(), &(p.com() - com)))
            .sum();
        InertialParams::new(mass, com, inertia)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::inertia::ParamVector;
    use crate::strategies::composite;
    use proptest::prelude::*;

    proptest! {
        /// Parallel axes about the composite's centre of mass give the same `a` about `P_s` as
        /// adding the parts' own 10-vectors about `P_s`: `a` is additive over parts.
        #[test]
        fn parallel_axis_equals_sum_of_part_vectors(body in composite(1..6)) {
            let total = body.params().expect("consistent").to_vector();
            let sum: ParamVector = body
                .parts()
                .iter()
                .map(|p| p.placement.express(&p.params).unwrap().to_vector())
                .sum();
            prop_assert!((total - sum).norm() <= 1e-12 * (1.0 + sum.norm()), "{total} vs {sum}");
        }
    }

    #[test]
    fn two_point_like_cubes_on_a_line() {
        // Two 1 kg cubes (side 0.1 m) at x = ±1 m: centre at 0, I_yy = I_zz = 2·(1/600 + 1),
        // I_xx = 2/600.
        let i = 0.1 * 0.1 / 6.0;
        let cube =
            InertialParams::with_principal_inertia(1.0, Vector3::zeros(), Vector3::repeat(i))
                .unwrap();
        let left = Placement {
            position: Vector3::new(-1.0, 0.0, 0.0),
            rotation: Rotation3::identity(),
        }
        .express(&cube)
        .unwrap();
        let mut c = Composite::new(left);
        c.attach(Part {
            name: "right".into(),
            params: cube,
            placement: Placement {
                position: Vector3::new(1.0, 0.0, 0.0),
                rotation: Rotation3::from_euler_angles(0.3, -0.2, 1.0),
            },
        });
        let p = c.params().unwrap();
        assert!((p.mass() - 2.0).abs() < 1e-15);
        assert!(p.com().norm() < 1e-15);
        let expected =
            Matrix3::from_diagonal(&Vector3::new(2.0 * i, 2.0 * (i + 1.0), 2.0 * (i + 1.0)));
        assert!(
            (p.inertia_com() - expected).norm() < 1e-14,
            "{}",
            p.inertia_com()
        );
    }
}
