//! The baseline many flight stacks use: the weighted pseudo-inverse, then each command clipped to
//! its range. Clipping ignores the coupling between actuators, so a saturated solve realises a
//! wrench in the wrong direction; this is what the QP allocators are measured against.

use nalgebra::{DVector, Vector6};

use crate::{AllocError, AllocationProblem, Allocator, Status};

/// `u = clip(A⁺ b)` (`= clip(−H⁻¹ c)`): the unconstrained QP minimizer (the weighted pseudo-inverse solution,
/// regularized toward `u_pref`), clipped to the box.
#[derive(Debug, Clone)]
pub struct ClippedPseudoInverse {
    problem: AllocationProblem,
}

impl ClippedPseudoInverse {
    /// Wraps the problem (its QR-based closed form, [`AllocationProblem::unconstrained`], is reused).
    pub fn new(problem: AllocationProblem) -> Result<Self, AllocError> {
        Ok(Self { problem })
    }
}

impl Allocator for ClippedPseudoInverse {
    fn name(&self) -> &'static str {
        "pseudo_inverse"
    }
    fn problem(&self) -> &AllocationProblem {
        &self.problem
    }
    fn solve(&mut self, desired: &Vector6<f64>) -> (DVector<f64>, Status, u32) {
        (
            self.problem.clipped_unconstrained(desired),
            Status::Solved,
            0,
        )
    }
}
