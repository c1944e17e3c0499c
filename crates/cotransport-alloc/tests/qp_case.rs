//! The allocation case both exactness tests draw (a vehicle, its weights, a desired wrench), the
//! strategies of its parts, and its least-squares data formed here from the case, not from the
//! problem's own fields: shared by `allocation_exact.rs` and `classic_methods.rs`.

use cotransport_alloc::{Effectiveness, Weights};
use nalgebra::{DMatrix, DVector, Vector6};
use proptest::prelude::*;

/// A vehicle, its weights and a desired wrench.
#[derive(Debug, Clone)]
pub struct Case {
    pub effectiveness: Effectiveness,
    pub weights: Weights,
    pub wrench: Vector6<f64>,
}

/// A unit 6-vector, uniform in direction up to the cube's bias.
pub fn unit6() -> impl Strategy<Value = Vector6<f64>> {
    proptest::collection::vec(-1.0..1.0f64, 6).prop_filter_map("non-zero", |v| {
        let v = Vector6::from_column_slice(&v);
        (v.norm() > 1e-3).then(|| v / v.norm())
    })
}

/// An actuator column: a direction, a lever arm up to 0.6 m, a magnitude across a decade, a
/// maximum and one- or two-way.
pub fn column() -> impl Strategy<Value = (Vector6<f64>, f64, bool)> {
    (
        proptest::collection::vec(-1.0..1.0f64, 6),
        0.2..5.0f64,
        0.3..3.0f64,
        any::<bool>(),
    )
        .prop_filter_map("a direction", |(v, lever, max, two_way)| {
            let d = nalgebra::Vector3::new(v[0], v[1], v[2]);
            let p = nalgebra::Vector3::new(v[3], v[4], v[5]) * 0.6;
            (d.norm() > 0.1).then(|| {
                let d = d / d.norm() * lever;
                let t = p.cross(&d);
                (Vector6::new(d.x, d.y, d.z, t.x, t.y, t.z), max, two_way)
            })
        })
}

/// `A` and `b` formed here from the case (not from the problem's own fields).
pub fn least_squares(c: &Case) -> (DMatrix<f64>, DVector<f64>) {
    let e = &c.effectiveness;
    let k = e.len();
    let wu: Vec<f64> = if c.weights.actuator.is_empty() {
        (0..k).map(|j| 1.0 / (e.upper[j] - e.lower[j])).collect()
    } else {
        c.weights.actuator.clone()
    };
    let pref: Vec<f64> = (0..k)
        .map(|j| 0.0f64.clamp(e.lower[j], e.upper[j]))
        .collect();
    let se = c.weights.regularization.sqrt();
    let a = DMatrix::from_fn(6 + k, k, |i, j| {
        if i < 6 {
            c.weights.axis[i] * e.matrix[(i, j)]
        } else if i - 6 == j {
            se * wu[j]
        } else {
            0.0
        }
    });
    let b = DVector::from_fn(6 + k, |i, _| {
        if i < 6 {
            c.weights.axis[i] * c.wrench[i]
        } else {
            se * wu[i - 6] * pref[i - 6]
        }
    });
    (a, b)
}

/// `J(u) = ‖A u − b‖²` from [`least_squares`].
pub fn objective(c: &Case, u: &DVector<f64>) -> f64 {
    let (a, b) = least_squares(c);
    (&a * u - &b).norm_squared()
}
