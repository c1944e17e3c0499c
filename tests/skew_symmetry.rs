//! `Ṁ − 2C` is skew-symmetric for every state: `sᵀ(½Ṁ − C)s = 0`, which the proof uses to cancel
//! the inertial terms in `V̇`. `Ṁ` here comes from linearizing `M` along the motion (a central
//! difference of `M(exp(tω×)R)`), independently of the closed form `ΩM − MΩ` it is cross-checked
//! against. The paper's printed `C` is not skew in this sense and must be reported.

use crate::common;

use common::{config, paper_body, random_body};
use cotransport::model::{Gravity, RigidBody, paper};
use cotransport::verify::motion::motion;
use cotransport::verify::skew::{SKEW_TOL, skew_figures};
use cotransport::verify::{PaperPrinted, sample_motions, verify_model};
use proptest::prelude::*;

proptest! {
    #![proptest_config(config())]

    #[test]
    fn paper_payload_mdot_minus_2c_is_skew(body in paper_body(), m in motion()) {
        let f = skew_figures(&body, &m);
        prop_assert!(f.skew_ratio <= SKEW_TOL, "{f:?}");
        prop_assert!(f.mdot_error <= SKEW_TOL, "{f:?}");
    }

    #[test]
    fn random_body_mdot_minus_2c_is_skew(body in random_body(), m in motion()) {
        let f = skew_figures(&body, &m);
        prop_assert!(f.skew_ratio <= SKEW_TOL, "{f:?}");
        prop_assert!(f.mdot_error <= SKEW_TOL, "{f:?}");
    }

    /// The printed `C` violates the property at every motion with a non-zero twist.
    #[test]
    fn printed_coriolis_is_caught(body in random_body(), m in motion()) {
        prop_assume!(m.twist.norm() > 1e-3);
        let f = skew_figures(&PaperPrinted::coriolis_only(body), &m);
        prop_assert!(f.skew_ratio > 1e3 * SKEW_TOL, "{f:?}");
    }
}

#[test]
fn printed_coriolis_fails_the_report() {
    let body = RigidBody::new(&paper::payload().unwrap(), Gravity::EARTH);
    let motions = sample_motions(200, 11).unwrap();
    let report = verify_model("printed C", &PaperPrinted::coriolis_only(body), &motions);
    let e = report
        .evidence
        .iter()
        .find(|e| e.check == "skew_symmetry")
        .unwrap();
    assert!(!e.passed);
    assert_eq!(e.violations, 200);
    assert!(e.worst > 0.1, "{e:?}");
    // The printed M alone, with the correct C, still has Ṁ = ΩM − MΩ and fails only through its
    // asymmetry, so the skew check must not blame the correct C.
    let mass_only = verify_model("printed M", &PaperPrinted::mass_only(body), &motions);
    let skew = mass_only
        .evidence
        .iter()
        .find(|e| e.check == "skew_symmetry")
        .unwrap();
    assert!(skew.figures["largest |Ṁ_fd − (ΩM − MΩ)| / |ΩM − MΩ|"] <= SKEW_TOL);
}
