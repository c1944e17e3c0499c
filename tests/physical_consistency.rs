//! A rigid body has positive mass and an inertia about its centre of mass that is positive
//! definite and obeys the triangle inequalities `I_a + I_b ≥ I_c`. Bodies that break any of these
//! are refused at construction, from code and from JSON, with an error that names the violation;
//! every body the composite construction produces from consistent parts is consistent.

use cotransport::model::strategies::composite;
use cotransport::model::{InertiaError, InertialParams};
use nalgebra::{Matrix3, Vector3};
use proptest::prelude::*;

fn body(mass: f64, principal: [f64; 3]) -> Result<InertialParams, InertiaError> {
    InertialParams::with_principal_inertia(
        mass,
        Vector3::new(0.74, 0.1, -0.2),
        Vector3::from(principal),
    )
}

#[test]
fn negative_mass_is_refused() {
    let e = body(-5.0, [1.4255, 1.4255, 0.8411]).unwrap_err();
    assert_eq!(e, InertiaError::NonPositiveMass { mass: -5.0 });
    assert_eq!(e.to_string(), "mass must be positive, got -5 kg");
}

#[test]
fn non_positive_definite_inertia_is_refused() {
    let e = body(5.0, [1.4255, -0.1, 0.8411]).unwrap_err();
    assert!(matches!(e, InertiaError::NotPositiveDefinite { .. }));
    assert!(
        e.to_string()
            .starts_with("inertia_com is not positive definite"),
        "{e}"
    );
}

#[test]
fn inertia_breaking_the_triangle_inequality_is_refused() {
    let e = body(5.0, [0.3, 0.4, 0.8411]).unwrap_err();
    assert!(matches!(e, InertiaError::TriangleInequality { .. }));
    assert!(e.to_string().contains("triangle inequality"), "{e}");
    // The same principal moments about rotated axes are refused the same way.
    let r = nalgebra::Rotation3::from_euler_angles(0.4, -1.1, 2.0);
    let j = r.matrix()
        * Matrix3::from_diagonal(&Vector3::new(0.3, 0.4, 0.8411))
        * r.matrix().transpose();
    let e = InertialParams::new(5.0, Vector3::zeros(), j).unwrap_err();
    assert!(matches!(e, InertiaError::TriangleInequality { .. }), "{e}");
}

#[test]
fn json_bodies_are_validated_when_read() {
    let text = r#"{"mass": 5.0, "com": [0.74, 0.1, -0.2],
                   "inertia_com": [[1.4255, 0, 0], [0, 1.4255, 0], [0, 0, 3.0]]}"#;
    let e = serde_json::from_str::<InertialParams>(text).unwrap_err();
    assert!(e.to_string().contains("triangle inequality"), "{e}");
    let unknown =
        r#"{"mass": 5.0, "com": [0, 0, 0], "inertia_com": [[1,0,0],[0,1,0],[0,0,1]], "mas": 1}"#;
    let e = serde_json::from_str::<InertialParams>(unknown).unwrap_err();
    assert!(e.to_string().contains("unknown field `mas`"), "{e}");
}

proptest! {
    #![proptest_config(proptest::test_runner::Config { cases: 500, ..Default::default() })]

    /// A payload with up to twelve consistent vehicles attached is a consistent body.
    #[test]
    fn composites_of_consistent_parts_are_consistent(body in composite(0..13)) {
        let p = body.params();
        prop_assert!(p.is_ok(), "{p:?}");
    }
}
