//! Proptest strategies for the property tests of this and later crates (feature `proptest`).
//!
//! Every strategy draws bounded, finite values and shrinks toward simple ones (zero vectors, the
//! identity rotation, small bodies), so a failing case reduces to a readable one and replays from
//! proptest's seed file.

use nalgebra::{Matrix3, Rotation3, Unit, UnitQuaternion, Vector3, Vector6};
use proptest::prelude::*;

use crate::composite::{Composite, Part, Placement};
use crate::inertia::{InertialParams, ParamVector};
use crate::tracking::{BodyState, Reference};

/// A proptest configuration with `default` cases unless the environment's `PROPTEST_CASES`
/// says otherwise (a soak, or a quick local run).
pub fn cases(default: u32) -> proptest::test_runner::Config {
    let cases = std::env::var("PROPTEST_CASES")
        .ok()
        .and_then(|c| c.parse().ok())
        .unwrap_or(default);
    proptest::test_runner::Config {
        cases,
        ..proptest::test_runner::Config::default()
    }
}

/// A vector with entries in `[−max, max]`.
pub fn vector3(max: f64) -> impl Strategy<Value = Vector3<f64>> + Clone {
    [-max..=max, -max..=max, -max..=max].prop_map(Vector3::from)
}

/// A unit vector, uniform on the sphere.
pub fn unit_vector() -> impl Strategy<Value = Unit<Vector3<f64>>> + Clone {
    (-1.0..=1.0f64, 0.0..std::f64::consts::TAU).prop_map(|(z, phi)| {
        let rho = (1.0 - z * z).max(0.0).sqrt();
        Unit::new_normalize(Vector3::new(rho * phi.cos(), rho * phi.sin(), z))
    })
}

/// A rotation: a normalised quaternion drawn from the 4-cube (every rotation, half turns
/// included); shrinks toward the identity.
pub fn rotation() -> impl Strategy<Value = Rotation3<f64>> + Clone {
    (0.05..=1.0f64, [-1.0..=1.0f64, -1.0..=1.0, -1.0..=1.0]).prop_map(|(w, [x, y, z])| {
        let q = nalgebra::Quaternion::new(w, x, y, z);
        UnitQuaternion::from_quaternion(q).to_rotation_matrix()
    })
}

/// A world twist `[v; ω]` with `|v_k| ≤ max_linear` (m/s) and `|ω_k| ≤ max_angular` (rad/s).
pub fn twist(max_linear: f64, max_angular: f64) -> impl Strategy<Value = Vector6<f64>> + Clone {
    (vector3(max_linear), vector3(max_angular))
        .prop_map(|(v, w)| Vector6::new(v.x, v.y, v.z, w.x, w.y, w.z))
}

/// Any 10-vector with entries in `[−5, 5]`: an estimate, not necessarily a physical body.
pub fn param_vector() -> impl Strategy<Value = ParamVector> + Clone {
    proptest::collection::vec(-5.0..=5.0f64, 10).prop_map(|v| ParamVector::from_column_slice(&v))
}

/// A physically consistent body: mass 0.05–50 kg, centre of mass within 2 m of the reference
/// point, and an inertia built from second moments of a mass distribution
/// (`I_x = m(σ_y² + σ_z²)`, …, `σ² ∈ [0.001, 1] m²`) about randomly rotated principal axes, so
/// the triangle inequalities hold with margin and elongated and flat bodies both appear.
pub fn inertial_params() -> impl Strategy<Value = InertialParams> + Clone {
    (
        0.05..=50.0f64,
        vector3(2.0),
        [0.001..=1.0f64, 0.001..=1.0, 0.001..=1.0],
        rotation(),
    )
        .prop_filter_map("physically consistent", |(m, c, [sx, sy, sz], axes)| {
            let principal = Vector3::new(sy + sz, sx + sz, sx + sy) * m;
            let j = axes.matrix() * Matrix3::from_diagonal(&principal) * axes.matrix().transpose();
            InertialParams::new(m, c, j).ok()
        })
}

/// A placement of a part within 2.5 m of `P_s`, in any orientation.
pub fn placement() -> impl Strategy<Value = Placement> + Clone {
    (vector3(2.5), rotation()).prop_map(|(position, rotation)| Placement { position, rotation })
}

/// A payload with `vehicles` rigidly attached vehicles, each a consistent body placed anywhere.
pub fn composite(vehicles: std::ops::Range<usize>) -> impl Strategy<Value = Composite> + Clone {
    (
        inertial_params(),
        proptest::collection::vec((inertial_params(), placement()), vehicles),
    )
        .prop_map(|(payload, parts)| {
            let mut c = Composite::new(payload);
            for (i, (params, placement)) in parts.into_iter().enumerate() {
                c.attach(Part {
                    name: format!("vehicle {}", i + 1),
                    params,
                    placement,
                });
            }
            c
        })
}

/// A measured state: position within 5 m, any orientation, twist within 5 m/s and 5 rad/s.
pub fn body_state() -> impl Strategy<Value = BodyState> + Clone {
    (vector3(5.0), rotation(), twist(5.0, 5.0)).prop_map(|(position, rotation, twist)| BodyState {
        position,
        rotation,
        twist,
    })
}

/// A reference: pose like [`body_state`], velocities within 5, accelerations within 20.
pub fn reference() -> impl Strategy<Value = Reference> + Clone {
    (vector3(5.0), rotation(), twist(5.0, 5.0), twist(20.0, 20.0)).prop_map(|(p, r, v, a)| {
        Reference {
            position: p,
            rotation: r,
            velocity: v.fixed_rows::<3>(0).into_owned(),
            angular_velocity: v.fixed_rows::<3>(3).into_owned(),
            acceleration: a.fixed_rows::<3>(0).into_owned(),
            angular_acceleration: a.fixed_rows::<3>(3).into_owned(),
        }
    })
}
