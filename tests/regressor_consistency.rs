//! The dynamics are linear in the ten inertial parameters: `Y(R, ξ, ξ_r, ξ̇_r) a = M ξ̇_r + C ξ_r + g`
//! for every state, reference twist and parameter vector. The adaptive law relies on this to
//! move its estimate along `Yᵀ s`. The check must hold to round-off and must fail when `C` is the
//! paper's printed one.

use crate::common;

use common::{config, paper_body, random_body};
use cotransport::model::strategies::param_vector;
use cotransport::model::{Gravity, RigidBody, paper};
use cotransport::verify::consistency::{ROUND_OFF_TOL, regressor_residual};
use cotransport::verify::motion::motion;
use cotransport::verify::{PaperPrinted, sample_motions, verify_model};
use proptest::prelude::*;

proptest! {
    #![proptest_config(config())]

    #[test]
    fn paper_payload_regressor_is_consistent(body in paper_body(), m in motion()) {
        let r = regressor_residual(&body, &m);
        prop_assert!(r <= ROUND_OFF_TOL, "residual {r:e}");
    }

    #[test]
    fn random_body_regressor_is_consistent(body in random_body(), m in motion()) {
        let r = regressor_residual(&body, &m);
        prop_assert!(r <= ROUND_OFF_TOL, "residual {r:e}");
    }

    /// Linearity holds for any parameter vector, physical or not (the agents' estimates).
    #[test]
    fn estimate_regressor_is_consistent(a in param_vector(), g in common::gravity(), m in motion()) {
        let r = regressor_residual(&RigidBody::from_vector(&a, g), &m);
        prop_assert!(r <= ROUND_OFF_TOL, "residual {r:e}");
    }
}

#[test]
fn printed_coriolis_breaks_the_regressor() {
    let body = RigidBody::new(&paper::payload().unwrap(), Gravity::EARTH);
    let motions = sample_motions(200, 5).unwrap();
    let e = verify_model("printed C", &PaperPrinted::coriolis_only(body), &motions)
        .evidence
        .into_iter()
        .find(|e| e.check == "regressor")
        .unwrap();
    assert!(!e.passed);
    assert!(e.worst > 1e-3, "{e:?}");
}
