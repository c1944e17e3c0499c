//! Inertial parameters of a rigid body and their 10-vector `a` (docs/model.md §1).
//!
//! About a reference point `P` (for the payload: the shared measurement point `P_s`), in a body
//! frame B, the parameters are
//!
//! ```text
//! a = [m, m c_x, m c_y, m c_z, J_xx, J_xy, J_xz, J_yy, J_yz, J_zz]
//! J = J_cm + m (cᵀc I − c cᵀ)                       (parallel axes)
//! ```
//!
//! with `m` the mass (kg), `c` the centre of mass relative to `P` (m) and `J_cm` the inertia about
//! the centre of mass (kg m²). Every term of the dynamics is linear in `a`, which is what the
//! adaptive law estimates. [`InertialParams`] holds a physically consistent body; a bare
//! [`ParamVector`] (an estimate, say) need not be one, and [`InertialParams::from_vector`] says
//! why not.

use nalgebra::{Matrix3, SMatrix, SVector, Vector3};
use serde::{Deserialize, Serialize};

/// The 10-vector `a = [m, m c, J_xx, J_xy, J_xz, J_yy, J_yz, J_zz]` (kg, kg m, kg m²).
pub type ParamVector = SVector<f64, 10>;

/// A 10×10 matrix acting on 10-vectors: a change of reference point ([`point_shift`]), an
/// adaptation gain.
pub type ParamMatrix = SMatrix<f64, 10, 10>;

/// Relative tolerance for the symmetry of an inertia matrix and for the triangle inequalities
/// (a flat plate sits exactly on `I_z = I_x + I_y`, so equality within round-off is accepted).
pub const CONSISTENCY_RTOL: f64 = 1e-9;

/// Smallest accepted ratio of the smallest to the largest principal moment: below it the inertia
/// is treated as singular (a point mass or an ideal rod), which the dynamics cannot invert.
pub const MIN_PRINCIPAL_RATIO: f64 = 1e-12;

/// Why a set of inertial parameters is not a physical rigid body.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum InertiaError {
    /// A number is NaN or infinite.
    #[error("{field} is not finite ({value})")]
    NonFinite {
        /// Which number, e.g. `com[1]` or `inertia_com[0][2]`.
        field: String,
        /// The value found.
        value: f64,
    },
    /// The mass is zero or negative.
    #[error("mass must be positive, got {mass} kg")]
    NonPositiveMass {
        /// The mass found, kg.
        mass: f64,
    },
    /// `J_cm` differs from its transpose by more than round-off.
    #[error("inertia_com is not symmetric: largest |J - Jᵀ| entry is {asymmetry:e} kg m²")]
    NotSymmetric {
        /// Largest entry of `|J − Jᵀ|`, kg m².
        asymmetry: f64,
    },
    /// `J_cm` has a zero or negative principal moment.
    #[error(
        "inertia_com is not positive definite: principal moments {principal:?} kg m² (smallest must be > 0)"
    )]
    NotPositiveDefinite {
        /// Principal moments, ascending, kg m².
        principal: [f64; 3],
    },
    /// One principal moment exceeds the sum of the other two, which no mass distribution gives.
    #[error(
        "inertia_com breaks the triangle inequality: principal moment {largest} kg m² exceeds the sum of the other two, {sum_of_others} kg m²"
    )]
    TriangleInequality {
        /// The largest principal moment, kg m².
        largest: f64,
        /// The sum of the other two, kg m².
        sum_of_others: f64,
    },
}

/// A physically consistent rigid body: mass, centre of mass and inertia about the centre of mass,
/// all in one body frame relative to one reference point. Built only through [`Self::new`] or
/// [`Self::from_vector`], which validate it; read from files through the same validation.
///
/// Serialized as `{ mass, com: [x, y, z], inertia_com: [[row 1], [row 2], [row 3]] }`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "RawInertialParams", into = "RawInertialParams")]
pub struct InertialParams {
    mass: f64,
    com: Vector3<f64>,
    inertia_com: Matrix3<f64>,
}

/// The serialized form of [`InertialParams`]; validated when read.
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawInertialParams {
    mass: f64,
    com: [f64; 3],
    inertia_com: [[f64; 3]; 3],
}

impl TryFrom<RawInertialParams> for InertialParams {
    type Error = InertiaError;
    fn try_from(raw: RawInertialParams) -> Result<Self, Self::Error> {
        let j = raw.inertia_com;
        let rows = Matrix3::new(
            j[0][0], j[0][1], j[0][2], j[1][0], j[1][1], j[1][2], j[2][0], j[2][1], j[2][2],
        );
        Self::new(raw.mass, Vector3::from(raw.com), rows)
    }
}

impl From<InertialParams> for RawInertialParams {
    fn from(p: InertialParams) -> Self {
        let j = p.inertia_com;
        Self {
            mass: p.mass,
            com: p.com.into(),
            inertia_com: [0, 1, 2].map(|i| [j[(i, 0)], j[(i, 1)], j[(i, 2)]]),
        }
    }
}

impl InertialParams {
    /// Validates and builds a body.
    ///
    /// - `mass`: kg, must be > 0;
    /// - `com`: centre of mass relative to the reference point, in the body frame, m;
    /// - `inertia_com`: inertia about the centre of mass, in the body frame, kg m²; must be
    ///   symmetric, positive definite and obey the triangle inequalities.
    ///
    /// The stored inertia is the symmetrised `(J + Jᵀ)/2`.
    pub fn new(
        mass: f64,
        com: Vector3<f64>,
        inertia_com: Matrix3<f64>,
    ) -> Result<Self, InertiaError> {
        finite("mass", mass)?;
        for (i, &v) in com.iter().enumerate() {
            finite(&format!("com[{i}]"), v)?;
        }
        for i in 0..3 {
            for j in 0..3 {
                finite(&format!("inertia_com[{i}][{j}]"), inertia_com[(i, j)])?;
            }
        }
        if mass <= 0.0 {
            return Err(InertiaError::NonPositiveMass { mass });
        }
        let asymmetry = (inertia_com - inertia_com.transpose()).abs().max();
        if asymmetry > CONSISTENCY_RTOL * inertia_com.abs().max() {
            return Err(InertiaError::NotSymmetric { asymmetry });
        }
        let inertia_com = (inertia_com + inertia_com.transpose()) * 0.5;
        let principal = principal_moments(&inertia_com);
        if principal[0] <= MIN_PRINCIPAL_RATIO * principal[2] {
            return Err(InertiaError::NotPositiveDefinite { principal });
        }
        let sum_of_others = principal[0] + principal[1];
        if principal[2] > sum_of_others * (1.0 + CONSISTENCY_RTOL) {
            return Err(InertiaError::TriangleInequality {
                largest: principal[2],
                sum_of_others,
            });
        }
        Ok(Self {
            mass,
            com,
            inertia_com,
        })
    }

    /// A body whose inertia about its centre of mass is `diag(i_xx, i_yy, i_zz)` (kg m²).
    pub fn with_principal_inertia(
        mass: f64,
        com: Vector3<f64>,
        principal: Vector3<f64>,
    ) -> Result<Self, InertiaError> {
        Self::new(mass, com, Matrix3::from_diagonal(&principal))
    }

    /// Reads a 10-vector back as a body, refusing it (with the reason) when it is not physical.
    pub fn from_vector(a: &ParamVector) -> Result<Self, InertiaError> {
        let (mass, com, inertia_com) = unpack(a)?;
        Self::new(mass, com, inertia_com)
    }

    /// The body of `a` (as [`Self::from_vector`]) with its inertia about the centre of mass
    /// moved onto the triangle inequality where it breaks it: the principal moments
    /// `λ₁ ≤ λ₂ < λ₃` with `λ₃ > λ₁ + λ₂` become `λ₁ + t, λ₂ + t, λ₃ − t`,
    /// `t = (λ₃ − λ₁ − λ₂) / 3`, the Euclidean projection of the moments onto
    /// `λ₃ ≤ λ₁ + λ₂` (the principal axes kept), which is the Frobenius-nearest inertia with
    /// those axes that obeys it. Mass and centre of mass are kept. For a vector formed from
    /// physical bodies that round-off or rounding pushed just outside the set (a flat frame sits
    /// on `I_z = I_x + I_y`). Refuses what no such move makes physical (a mass ≤ 0, a moment
    /// ≤ 0 after it) as [`Self::from_vector`] does.
    pub fn nearest_consistent(a: &ParamVector) -> Result<Self, InertiaError> {
        let (mass, com, j) = unpack(a)?;
        let eigen = ((j + j.transpose()) * 0.5).symmetric_eigen();
        let mut order = [0, 1, 2];
        order.sort_by(|&x, &y| eigen.eigenvalues[x].total_cmp(&eigen.eigenvalues[y]));
        let mut moments = eigen.eigenvalues;
        let [l1, l2, l3] = order.map(|k| moments[k]);
        let t = (l3 - l1 - l2) / 3.0;
        if t > 0.0 {
            moments[order[0]] += t;
            moments[order[1]] += t;
            moments[order[2]] -= t;
        }
        let q = eigen.eigenvectors;
        let inertia_com = q * Matrix3::from_diagonal(&moments) * q.transpose();
        Self::new(mass, com, (inertia_com + inertia_com.transpose()) * 0.5)
    }

    /// The 10-vector `a` about the reference point.
    pub fn to_vector(&self) -> ParamVector {
        pack(
            self.mass,
            &(self.com * self.mass),
            &self.inertia_about_reference(),
        )
    }

    /// Mass, kg.
    pub fn mass(&self) -> f64 {
        self.mass
    }

    /// Centre of mass relative to the reference point, body frame, m.
    pub fn com(&self) -> Vector3<f64> {
        self.com
    }

    /// Inertia about the centre of mass, body frame, kg m².
    pub fn inertia_com(&self) -> Matrix3<f64> {
        self.inertia_com
    }

    /// Inertia about the reference point, body frame, kg m²: `J_cm + m (cᵀc I − c cᵀ)`.
    pub fn inertia_about_reference(&self) -> Matrix3<f64> {
        self.inertia_com + steiner(self.mass, &self.com)
    }

    /// Principal moments of `J_cm`, ascending, kg m².
    pub fn principal_moments(&self) -> [f64; 3] {
        principal_moments(&self.inertia_com)
    }
}

/// A 10-vector's mass (kg), centre of mass (m) and inertia about it (kg m², not yet checked),
/// refusing a non-finite entry or a mass ≤ 0.
fn unpack(a: &ParamVector) -> Result<(f64, Vector3<f64>, Matrix3<f64>), InertiaError> {
    for (i, &v) in a.iter().enumerate() {
        finite(&format!("a[{i}]"), v)?;
    }
    let mass = a[0];
    if mass <= 0.0 {
        return Err(InertiaError::NonPositiveMass { mass });
    }
    let com = Vector3::new(a[1], a[2], a[3]) / mass;
    Ok((mass, com, unpack_inertia(a) - steiner(mass, &com)))
}

/// The parallel-axis term `m (cᵀc I − c cᵀ)`: the inertia of a point mass `m` at `c`, kg m².
pub fn steiner(mass: f64, c: &Vector3<f64>) -> Matrix3<f64> {
    (Matrix3::identity() * c.norm_squared() - c * c.transpose()) * mass
}

/// The 10-vector `[m, h, J_xx, J_xy, J_xz, J_yy, J_yz, J_zz]` from a mass (kg), a first moment
/// `h = m c` (kg m) and a symmetric inertia (kg m², upper triangle read).
pub fn pack(mass: f64, h: &Vector3<f64>, j: &Matrix3<f64>) -> ParamVector {
    ParamVector::from_column_slice(&[
        mass,
        h.x,
        h.y,
        h.z,
        j[(0, 0)],
        j[(0, 1)],
        j[(0, 2)],
        j[(1, 1)],
        j[(1, 2)],
        j[(2, 2)],
    ])
}

/// The symmetric 3×3 inertia `J` stored in entries 4..10 of `a`.
pub fn unpack_inertia(a: &ParamVector) -> Matrix3<f64> {
    Matrix3::new(a[4], a[5], a[6], a[5], a[7], a[8], a[6], a[8], a[9])
}

/// `T(d) θ`: the 10-vector of a body about the reference point, given its 10-vector `θ` about a
/// point at `d` from the reference point (same frame), docs/model.md §7:
///
/// ```text
/// m → m,   h → h_d + m d,   J → J_d + m(|d|² I − d dᵀ) + 2(d·h_d) I − d h_dᵀ − h_d dᵀ
/// ```
///
/// (`h` first moment, `J` inertia, each about its point). Linear in `θ`, and exact for any
/// `θ`, physical or not (an estimate need not be a body).
pub fn shift_point(theta: &ParamVector, d: &Vector3<f64>) -> ParamVector {
    let m = theta[0];
    let h = Vector3::new(theta[1], theta[2], theta[3]);
    let j = unpack_inertia(theta) + steiner(m, d) + Matrix3::identity() * (2.0 * d.dot(&h))
        - d * h.transpose()
        - h * d.transpose();
    pack(m, &(h + d * m), &j)
}

/// `T(d)`: the matrix of [`shift_point`], mapping the 10 parameters about a point at `d`
/// (relative to the reference point, same frame, m) to those about the reference point. It is
/// invertible, `T(d)⁻¹ = T(−d)` ([`point_shift_inverse`]), `T(0) = I`, and the shifts compose:
/// `T(d₁) T(d₂) = T(d₁ + d₂)`.
pub fn point_shift(d: &Vector3<f64>) -> ParamMatrix {
    let mut t = ParamMatrix::zeros();
    for k in 0..10 {
        t.set_column(k, &shift_point(&ParamVector::ith(k, 1.0), d));
    }
    t
}

/// `T(d)⁻¹ = T(−d)`: the 10 parameters about the reference point to those about the point `d`.
pub fn point_shift_inverse(d: &Vector3<f64>) -> ParamMatrix {
    point_shift(&-d)
}

fn finite(field: &str, value: f64) -> Result<(), InertiaError> {
    if value.is_finite() {
        Ok(())
    } else {
        Err(InertiaError::NonFinite {
            field: field.to_owned(),
            value,
        })
    }
}

fn principal_moments(j: &Matrix3<f64>) -> [f64; 3] {
    let mut e: [f64; 3] = j.symmetric_eigenvalues().into();
    e.sort_by(f64::total_cmp);
    e
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::strategies::inertial_params;
    use proptest::prelude::*;

    fn diag(x: f64, y: f64, z: f64) -> Matrix3<f64> {
        Matrix3::from_diagonal(&Vector3::new(x, y, z))
    }

    proptest! {
        /// `a` is read back as the same mass, centre of mass and inertia.
        #[test]
        fn vector_round_trip(b in inertial_params()) {
            let back = InertialParams::from_vector(&b.to_vector()).expect("consistent body");
            let scale = 1.0 + b.inertia_about_reference().norm();
            prop_assert!((back.mass() - b.mass()).abs() <= 1e-14 * b.mass());
            prop_assert!((back.com() - b.com()).norm() <= 1e-14 * (1.0 + b.com().norm()));
            prop_assert!((back.inertia_com() - b.inertia_com()).norm() <= 1e-13 * scale);
        }

        /// The parallel-axis inertia about any point is the inertia of the mass distribution
        /// about that point: for a body made of point masses, `J = Σ m_k (|r_k|² I − r_k r_kᵀ)`.
        #[test]
        fn parallel_axis_matches_point_masses(
            pts in proptest::collection::vec((0.1f64..5.0, crate::strategies::vector3(2.0)), 4..8),
        ) {
            let m: f64 = pts.iter().map(|p| p.0).sum();
            let c = pts.iter().map(|p| p.1 * p.0).sum::<Vector3<f64>>() / m;
            let j_ref: Matrix3<f64> = pts.iter().map(|(mk, r)| steiner(*mk, r)).sum();
            let j_cm: Matrix3<f64> = pts.iter().map(|(mk, r)| steiner(*mk, &(r - c))).sum();
            let err = (j_cm + steiner(m, &c) - j_ref).norm();
            prop_assert!(err <= 1e-12 * (1.0 + j_ref.norm()));
            // and a point-mass cloud satisfies the triangle inequalities
            if let Ok(b) = InertialParams::new(m, c, j_cm) {
                prop_assert!((b.inertia_about_reference() - j_ref).norm() <= 1e-12 * (1.0 + j_ref.norm()));
            }
        }
    }

    proptest! {
        /// `T(d)` of a body's parameters about the point `d` equals its parameters about the
        /// reference point, computed from the body itself (mass, centre of mass, inertia about
        /// the centre of mass, moved by parallel axes).
        #[test]
        fn point_shift_moves_the_reference_point(b in inertial_params(), d in crate::strategies::vector3(3.0)) {
            let about_d = InertialParams::new(b.mass(), b.com() - d, b.inertia_com()).unwrap().to_vector();
            let about_ps = b.to_vector();
            let shifted = point_shift(&d) * about_d;
            prop_assert!((shifted - about_ps).norm() <= 1e-12 * (1.0 + about_ps.norm()));
            prop_assert!((shift_point(&about_d, &d) - about_ps).norm() <= 1e-12 * (1.0 + about_ps.norm()));
            // and back
            let back = point_shift_inverse(&d) * about_ps;
            prop_assert!((back - about_d).norm() <= 1e-12 * (1.0 + about_d.norm()));
        }

        /// `T(0) = I`, `T(d)⁻¹ = T(−d)` and `T(d₁) T(d₂) = T(d₁ + d₂)`.
        #[test]
        fn point_shifts_form_a_group(d1 in crate::strategies::vector3(3.0), d2 in crate::strategies::vector3(3.0)) {
            let i = ParamMatrix::identity();
            prop_assert_eq!(point_shift(&Vector3::zeros()), i);
            let t1 = point_shift(&d1);
            let scale = 1.0 + t1.norm() * t1.norm();
            prop_assert!((t1 * point_shift_inverse(&d1) - i).norm() <= 1e-13 * scale);
            prop_assert!((t1.try_inverse().unwrap() - point_shift(&-d1)).norm() <= 1e-11 * scale);
            let composed = t1 * point_shift(&d2);
            prop_assert!((composed - point_shift(&(d1 + d2))).norm() <= 1e-13 * scale * (1.0 + d2.norm_squared()));
        }
    }

    /// The identity catches a wrong sign in `T`: with `− d h_dᵀ − h_d dᵀ` added instead of
    /// subtracted, a body with its centre of mass off the point is moved wrongly.
    #[test]
    fn a_sign_flipped_in_the_shift_is_caught() {
        let b =
            InertialParams::new(2.0, Vector3::new(0.3, -0.2, 0.5), diag(0.2, 0.3, 0.4)).unwrap();
        let d = Vector3::new(0.7, 0.1, -0.4);
        let about_d = InertialParams::new(2.0, b.com() - d, b.inertia_com())
            .unwrap()
            .to_vector();
        let m = about_d[0];
        let h = Vector3::new(about_d[1], about_d[2], about_d[3]);
        let flipped = unpack_inertia(&about_d)
            + steiner(m, &d)
            + Matrix3::identity() * (2.0 * d.dot(&h))
            + d * h.transpose()
            + h * d.transpose();
        let broken = pack(m, &(h + d * m), &flipped);
        assert!(
            (broken - b.to_vector()).norm() > 0.1,
            "{}",
            (broken - b.to_vector()).norm()
        );
        assert!((shift_point(&about_d, &d) - b.to_vector()).norm() <= 1e-13);
    }

    #[test]
    fn refuses_each_inconsistency_by_name() {
        let c = Vector3::zeros();
        let e = InertialParams::new(-1.0, c, diag(1.0, 1.0, 1.0)).unwrap_err();
        assert!(matches!(e, InertiaError::NonPositiveMass { .. }), "{e}");
        assert!(e.to_string().contains("mass must be positive"));
        let e = InertialParams::new(0.0, c, diag(1.0, 1.0, 1.0)).unwrap_err();
        assert!(matches!(e, InertiaError::NonPositiveMass { .. }), "{e}");
        let e = InertialParams::new(1.0, c, diag(1.0, -0.5, 1.0)).unwrap_err();
        assert!(matches!(e, InertiaError::NotPositiveDefinite { .. }), "{e}");
        assert!(e.to_string().contains("not positive definite"));
        let e = InertialParams::new(1.0, c, diag(0.0, 1.0, 1.0)).unwrap_err();
        assert!(matches!(e, InertiaError::NotPositiveDefinite { .. }), "{e}");
        let e = InertialParams::new(1.0, c, diag(1.0, 1.0, 2.5)).unwrap_err();
        assert!(matches!(e, InertiaError::TriangleInequality { .. }), "{e}");
        assert!(e.to_string().contains("triangle inequality"));
        let mut j = diag(1.0, 1.0, 1.0);
        j[(0, 1)] = 0.1;
        let e = InertialParams::new(1.0, c, j).unwrap_err();
        assert!(matches!(e, InertiaError::NotSymmetric { .. }), "{e}");
        let e = InertialParams::new(1.0, Vector3::new(0.0, f64::NAN, 0.0), diag(1.0, 1.0, 1.0))
            .unwrap_err();
        assert_eq!(e.to_string(), "com[1] is not finite (NaN)");
    }

    #[test]
    fn accepts_a_flat_plate_on_the_triangle_equality() {
        // thin rectangular plate a × b: I_x = m b²/12, I_y = m a²/12, I_z = I_x + I_y
        let (m, a, b) = (2.0, 0.6, 0.3);
        let (ix, iy) = (m * b * b / 12.0, m * a * a / 12.0);
        assert!(InertialParams::new(m, Vector3::zeros(), diag(ix, iy, ix + iy)).is_ok());
    }

    /// The nearest consistent body of a vector just outside the set lies on the triangle
    /// equality with its mass, centre of mass and principal axes kept; a physical vector is
    /// left as it is; no move fixes a negative mass.
    #[test]
    fn the_nearest_consistent_body_projects_the_principal_moments() {
        let axes = crate::so3::exp(&Vector3::new(0.3, -0.2, 0.5));
        let (m, c) = (3.0, Vector3::new(0.2, -0.1, 0.4));
        let broken = axes.matrix() * diag(1.0, 2.0, 3.01) * axes.matrix().transpose();
        let a = pack(m, &(c * m), &(broken + steiner(m, &c)));
        assert!(InertialParams::from_vector(&a).is_err());
        let body = InertialParams::nearest_consistent(&a).unwrap();
        let [l1, l2, l3] = body.principal_moments();
        assert!((l3 - (l1 + l2)).abs() <= 1e-12 * l3, "{l1} {l2} {l3}");
        // The projection moves each moment by t = 0.01 / 3 along (1, 1, −1).
        for (got, want) in
            [l1, l2, l3]
                .iter()
                .zip([1.0 + 0.01 / 3.0, 2.0 + 0.01 / 3.0, 3.01 - 0.01 / 3.0])
        {
            assert!((got - want).abs() <= 1e-12, "{got} {want}");
        }
        assert!((body.mass() - m).abs() <= 1e-15 && (body.com() - c).norm() <= 1e-15);
        // Principal axes kept: the projected inertia commutes with the broken one.
        let (j, b) = (body.inertia_com(), broken);
        assert!((j * b - b * j).norm() <= 1e-12 * b.norm_squared());
        let physical = InertialParams::new(m, c, diag(1.0, 2.0, 2.5)).unwrap();
        let again = InertialParams::nearest_consistent(&physical.to_vector()).unwrap();
        assert!((again.to_vector() - physical.to_vector()).norm() <= 1e-12);
        let mut negative = a;
        negative[0] = -1.0;
        assert!(InertialParams::nearest_consistent(&negative).is_err());
    }

    #[test]
    fn refuses_a_vector_whose_inertia_is_not_physical() {
        let mut a = InertialParams::new(2.0, Vector3::new(0.1, 0.0, 0.0), diag(1.0, 1.0, 1.0))
            .unwrap()
            .to_vector();
        a[9] = -3.0;
        assert!(InertialParams::from_vector(&a).is_err());
        a[0] = -1.0;
        assert!(matches!(
            InertialParams::from_vector(&a),
            Err(InertiaError::NonPositiveMass { .. })
        ));
    }

    #[test]
    fn serde_round_trip_validates() {
        let b = InertialParams::new(
            5.0,
            Vector3::new(0.74, 0.1, -0.2),
            diag(1.4255, 1.4255, 0.8411),
        )
        .unwrap();
        let text = serde_json::to_string(&b).unwrap();
        let back: InertialParams = serde_json::from_str(&text).unwrap();
        assert_eq!(back, b);
        let bad = text.replace("\"mass\":5.0", "\"mass\":-5.0");
        let err = serde_json::from_str::<InertialParams>(&bad).unwrap_err();
        assert!(err.to_string().contains("mass must be positive"), "{err}");
    }
}
