//! `M ξ̇ + C ξ + g` is the wrench about the moving body point `P_s`, so it must equal the direct
//! Newton–Euler equations written without `M` or `C`:
//! `f = m(a_P + α×r + ω×(ω×r)) − m g_W` and `τ_P = J_P α + ω×J_P ω + m r×a_P − r×m g_W`,
//! with `r = R c` and `J_P = R J Rᵀ`. Agreement to round-off, for every body, state and
//! acceleration, is an independent check of every block of `M`, `C` and `g`.

use crate::common;

use common::{config, paper_body, random_body};
use cotransport::model::{Gravity, RigidBody, paper};
use cotransport::verify::consistency::{ROUND_OFF_TOL, newton_euler_residual};
use cotransport::verify::motion::motion;
use cotransport::verify::{PaperPrinted, sample_motions, verify_model};
use proptest::prelude::*;

proptest! {
    #![proptest_config(config())]

    #[test]
    fn paper_payload_dynamics_are_newton_euler(body in paper_body(), m in motion()) {
        let r = newton_euler_residual(&body, &m);
        prop_assert!(r <= ROUND_OFF_TOL, "residual {r:e}");
    }

    #[test]
    fn random_body_dynamics_are_newton_euler(body in random_body(), m in motion()) {
        let r = newton_euler_residual(&body, &m);
        prop_assert!(r <= ROUND_OFF_TOL, "residual {r:e}");
    }
}

#[test]
fn printed_mass_matrix_breaks_newton_euler() {
    let body = RigidBody::new(&paper::payload().unwrap(), Gravity::EARTH);
    let motions = sample_motions(200, 9).unwrap();
    for model in [PaperPrinted::mass_only(body), PaperPrinted::new(body)] {
        let e = newton_euler(&model, &motions);
        assert!(!e.passed, "{model:?}");
        assert!(e.worst > 1e-3, "{e:?}");
    }
}

/// The printed `C` is a different factorization of the same Coriolis vector: `C_printed ξ = C ξ`
/// for every `ξ` (expand it: the `−m ω×(r×v)` and `−m ((r×v)×) ω` terms cancel). So
/// Newton–Euler, which only sees `C ξ`, cannot tell them apart; the skew-symmetry and regressor
/// checks, which see `C` itself or `C ξ_r` with `ξ_r ≠ ξ`, do (see `skew_symmetry.rs` and
/// `regressor_consistency.rs`). This pins that blind spot down so nobody relies on this check
/// to validate a factorization of `C`.
#[test]
fn printed_coriolis_gives_the_right_coriolis_vector() {
    let body = RigidBody::new(&paper::payload().unwrap(), Gravity::EARTH);
    let motions = sample_motions(200, 9).unwrap();
    assert!(newton_euler(&PaperPrinted::coriolis_only(body), &motions).passed);
}

fn newton_euler(
    model: &dyn cotransport::verify::DynamicsModel,
    motions: &[cotransport::verify::Motion],
) -> cotransport::verify::Evidence {
    verify_model("printed", model, motions)
        .evidence
        .into_iter()
        .find(|e| e.check == "newton_euler")
        .unwrap()
}
