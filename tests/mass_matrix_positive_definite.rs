//! The mass matrix about the measurement point, `M(R) = T M_b Tᵀ`, is symmetric positive definite
//! for every orientation: the kinetic energy `½ ξᵀ M ξ` is positive for every non-zero twist, and
//! `½ sᵀ M s` is a valid first term of the Lyapunov function. The paper's printed `M`, whose
//! lower-left block has the wrong sign, is not symmetric and must be reported.

use crate::common;

use common::{config, paper_body, random_body};
use cotransport::verify::motion::motion;
use cotransport::verify::{
    Check, MassMatrixPositiveDefinite, PaperPrinted, sample_motions, verify_model,
};
use proptest::prelude::*;

proptest! {
    #![proptest_config(config())]

    #[test]
    fn paper_payload_mass_matrix_is_spd(body in paper_body(), m in motion()) {
        let out = MassMatrixPositiveDefinite.evaluate(&body, &m);
        prop_assert!(out.ok, "{out:?}");
        prop_assert!(out.value > 0.0);
    }

    #[test]
    fn random_body_mass_matrix_is_spd(body in random_body(), m in motion()) {
        let out = MassMatrixPositiveDefinite.evaluate(&body, &m);
        prop_assert!(out.ok, "{out:?}");
    }

    /// The kinetic energy is positive for every non-zero twist.
    #[test]
    fn kinetic_energy_is_positive(body in random_body(), m in motion()) {
        prop_assume!(m.twist.norm() > 0.0);
        prop_assert!(body.kinetic_energy(&m.rotation, &m.twist) > 0.0);
    }
}

#[test]
fn printed_mass_matrix_is_reported_as_not_symmetric() {
    let payload = cotransport::model::paper::payload().unwrap();
    let body = cotransport::model::RigidBody::new(&payload, cotransport::model::Gravity::EARTH);
    let motions = sample_motions(200, 7).unwrap();
    let report = verify_model("printed M", &PaperPrinted::mass_only(body), &motions);
    let e = &report.evidence[0];
    assert_eq!(e.check, "mass_matrix_spd");
    assert!(!e.passed);
    assert_eq!(e.violations, 200);
    assert!(e.figures["largest asymmetry |M-Mᵀ|/|M|"] > 0.1, "{e:?}");
}

#[test]
fn an_indefinite_mass_matrix_is_reported() {
    // A non-physical estimate: negative mass makes M indefinite; Cholesky must fail too.
    let mut a = cotransport::model::paper::payload().unwrap().to_vector();
    a[0] = -1.0;
    let body = cotransport::model::RigidBody::from_vector(&a, cotransport::model::Gravity::EARTH);
    let motions = sample_motions(50, 3).unwrap();
    let e = &verify_model("negative mass", &body, &motions).evidence[0];
    assert!(!e.passed);
    assert!(e.worst < 0.0);
    assert_eq!(e.figures["Cholesky failures"], 50.0);
}
