//! The allocator interface: a desired wrench in, commands and what they realise out.

use nalgebra::{DVector, Vector6};
use serde::Serialize;

use crate::{AllocError, AllocationProblem};

/// Where a command sits relative to its bounds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum BoundState {
    /// Strictly inside its range.
    Free,
    /// On its lower bound.
    Lower,
    /// On its upper bound.
    Upper,
}

/// How the solve ended; reported every tick.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Status {
    /// Solved to the solver's tolerance.
    Solved,
    /// Solved to a reduced accuracy (Clarabel's `AlmostSolved`, or its answer when the polish
    /// did not end at the KKT conditions).
    SolvedInexactly,
    /// Stopped at the iteration cap; the commands are feasible but may not be optimal.
    IterationLimit,
    /// The solver failed; the commands are a feasible fallback (Clarabel: the clipped
    /// pseudo-inverse, polished to the exact optimum by the active-set solver when that
    /// succeeds, which the reason then says; the active set: its last feasible iterate, reachable
    /// only if its triangular factor meets a zero pivot). The reason is the solver's own status.
    FellBack(String),
}

/// The result of one allocation.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Allocation {
    /// Commands `u` (rotor: ω², rad²/s²; thruster: N; wheel: N m), within their bounds.
    #[serde(serialize_with = "as_list")]
    pub commands: DVector<f64>,
    /// The realised wrench `B u`, vehicle frame, N and N m.
    pub realised: Vector6<f64>,
    /// The unrealised wrench `w − B u`, N and N m.
    pub residual: Vector6<f64>,
    /// Which commands sit on a bound.
    pub bounds: Vec<BoundState>,
    /// How the solve ended.
    pub status: Status,
    /// Solver iterations (active-set changes, interior-point iterations; 0 for closed forms).
    pub iterations: u32,
    /// `J(u)`.
    pub objective: f64,
}

impl Allocation {
    /// An allocation of `k` actuators at zero commands, every one free, nothing realised: the
    /// buffer [`Allocator::allocate_into`] fills.
    pub fn empty(k: usize) -> Self {
        Self {
            commands: DVector::zeros(k),
            realised: Vector6::zeros(),
            residual: Vector6::zeros(),
            bounds: vec![BoundState::Free; k],
            status: Status::Solved,
            iterations: 0,
            objective: 0.0,
        }
    }

    /// Fills in what its `commands` give on `problem` for `desired`: each actuator's bound
    /// state, the realised wrench, the residual and the objective, with the solver's `status`
    /// and `iterations`. What [`Allocator::allocate_into`] does after solving; an allocator
    /// that overrides it (one whose commands come from elsewhere) ends the same way.
    pub fn record(
        &mut self,
        problem: &AllocationProblem,
        desired: &Vector6<f64>,
        status: Status,
        iterations: u32,
    ) {
        problem.bound_states_into(&self.commands, &mut self.bounds);
        self.realised = problem.effectiveness.wrench(&self.commands);
        self.residual = desired - self.realised;
        self.objective = problem.objective(&self.commands, desired);
        self.status = status;
        self.iterations = iterations;
    }
}

/// Refuses a desired wrench with a NaN or infinite entry, naming it
/// (`desired wrench[i]: is not finite`).
pub fn check_desired(desired: &Vector6<f64>) -> Result<(), AllocError> {
    match (0..6).find(|&i| !desired[i].is_finite()) {
        Some(i) => Err(AllocError::Invalid {
            field: format!("desired wrench[{i}]"),
            reason: format!("is not finite ({})", desired[i]),
        }),
        None => Ok(()),
    }
}

/// Serializes a vector as a plain list.
fn as_list<S: serde::Serializer>(v: &DVector<f64>, s: S) -> Result<S::Ok, S::Error> {
    s.collect_seq(v.iter())
}

/// The allocation methods, by name.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Method {
    /// [`crate::ActiveSet`]: the exact active-set solver (closed form when no bound is active).
    #[default]
    ActiveSet,
    /// [`crate::ClarabelQp`]: Clarabel's interior point on the same QP.
    Clarabel,
    /// [`crate::ClippedPseudoInverse`]: the weighted pseudo-inverse, clipped.
    PseudoInverse,
    /// [`crate::RedistributedPseudoInverse`]: the redistributed pseudo-inverse, which is also
    /// the cascaded generalized inverse (one algorithm; `cascaded-generalized-inverse` is
    /// accepted as its other name).
    #[serde(alias = "cascaded-generalized-inverse")]
    RedistributedPseudoInverse,
    /// [`crate::DirectAllocation`]: Durham's direct allocation from the attainable set's facets.
    Direct,
    /// [`crate::FixedPoint`]: the fixed-point (projected-gradient) iteration of Burken et al.
    FixedPoint,
}

impl Method {
    /// Every method, in the order of [`Self::name`]s listed in help texts.
    pub const ALL: [Self; 6] = [
        Self::ActiveSet,
        Self::Clarabel,
        Self::PseudoInverse,
        Self::RedistributedPseudoInverse,
        Self::Direct,
        Self::FixedPoint,
    ];

    /// Other names accepted for a method (in files and on the command line), with the method.
    pub const ALIASES: [(&'static str, Self); 1] = [(
        "cascaded-generalized-inverse",
        Self::RedistributedPseudoInverse,
    )];

    /// The method's name in files and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Self::ActiveSet => "active-set",
            Self::Clarabel => "clarabel",
            Self::PseudoInverse => "pseudo-inverse",
            Self::RedistributedPseudoInverse => "redistributed-pseudo-inverse",
            Self::Direct => "direct",
            Self::FixedPoint => "fixed-point",
        }
    }

    /// An allocator of this method for `problem` (`Send`, so that it can be moved to another
    /// thread, as the Python package does while it runs a batch without the GIL).
    pub fn build(
        self,
        problem: AllocationProblem,
    ) -> Result<Box<dyn Allocator + Send>, AllocError> {
        Ok(match self {
            Self::ActiveSet => Box::new(crate::ActiveSet::new(problem)?),
            Self::Clarabel => Box::new(crate::ClarabelQp::new(problem)?),
            Self::PseudoInverse => Box::new(crate::ClippedPseudoInverse::new(problem)?),
            Self::RedistributedPseudoInverse => {
                Box::new(crate::RedistributedPseudoInverse::new(problem)?)
            }
            Self::Direct => Box::new(crate::DirectAllocation::new(problem)?),
            Self::FixedPoint => Box::new(crate::FixedPoint::new(problem)?),
        })
    }
}

impl std::str::FromStr for Method {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Self::ALL
            .into_iter()
            .find(|m| m.name() == s)
            .or_else(|| Self::ALIASES.iter().find(|(a, _)| *a == s).map(|(_, m)| *m))
            .ok_or_else(|| {
                format!(
                    "unknown allocation method {s:?} (one of active-set, clarabel, \
                     pseudo-inverse, redistributed-pseudo-inverse (or \
                     cascaded-generalized-inverse), direct, fixed-point)"
                )
            })
    }
}

impl std::fmt::Display for Method {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// [`Allocator::solve`] for a solver that works in [`Allocator::solve_into`]: the commands into
/// a new vector of one entry per actuator. Its `solve` is then
/// `allocator::solve_by_into(self, desired)`.
pub fn solve_by_into<A: Allocator + ?Sized>(
    allocator: &mut A,
    desired: &Vector6<f64>,
) -> (DVector<f64>, Status, u32) {
    let mut u = DVector::zeros(allocator.problem().len());
    let (status, iterations) = allocator.solve_into(desired, &mut u);
    (u, status, iterations)
}

/// Commands within this fraction of the range from a bound count as on it.
pub const ON_BOUND_RTOL: f64 = 1e-7;

/// An allocation method for one vehicle: built once, then called every tick.
pub trait Allocator {
    /// A short name ("active_set", "clarabel", "pseudo_inverse").
    fn name(&self) -> &'static str;

    /// The QP data it was built for.
    fn problem(&self) -> &AllocationProblem;

    /// Solves for a finite desired wrench: commands within bounds, status, iterations.
    fn solve(&mut self, desired: &Vector6<f64>) -> (DVector<f64>, Status, u32);

    /// Solves as [`Self::solve`] into `commands` (its length set to the number of actuators).
    /// A solver that keeps its work on the stack writes in place, so a caller reusing
    /// `commands` tick after tick allocates nothing; the default calls [`Self::solve`].
    fn solve_into(&mut self, desired: &Vector6<f64>, commands: &mut DVector<f64>) -> (Status, u32) {
        let (solved, status, iterations) = self.solve(desired);
        *commands = solved;
        (status, iterations)
    }

    /// Validates the desired wrench, solves, and reports what was realised.
    fn allocate(&mut self, desired: &Vector6<f64>) -> Result<Allocation, AllocError> {
        let mut out = Allocation::empty(self.problem().len());
        self.allocate_into(desired, &mut out)?;
        Ok(out)
    }

    /// [`Self::allocate`] into `out`, reusing its commands and bounds: no heap allocation when
    /// they already have one entry per actuator and the solver writes in place
    /// ([`Self::solve_into`]). On an error `out` is left as it was.
    fn allocate_into(
        &mut self,
        desired: &Vector6<f64>,
        out: &mut Allocation,
    ) -> Result<(), AllocError> {
        check_desired(desired)?;
        let (status, iterations) = self.solve_into(desired, &mut out.commands);
        out.record(self.problem(), desired, status, iterations);
        Ok(())
    }

    /// Allocates a batch of desired wrenches (N and N m, vehicle frame), one [`Self::allocate`]
    /// after the other in order (a warm-started solver carries its state from row to row, as
    /// it would tick after tick), and returns the allocations in the same order. Stops at the
    /// first row refused, with an [`AllocError::Invalid`] whose field names the row:
    /// `rows[7]: desired wrench[2]`.
    fn allocate_many(&mut self, desired: &[Vector6<f64>]) -> Result<Vec<Allocation>, AllocError> {
        desired
            .iter()
            .enumerate()
            .map(|(row, w)| {
                self.allocate(w).map_err(|e| match e {
                    AllocError::Invalid { field, reason } => AllocError::Invalid {
                        field: format!("rows[{row}]: {field}"),
                        reason,
                    },
                    other => AllocError::Invalid {
                        field: format!("rows[{row}]"),
                        reason: other.to_string(),
                    },
                })
            })
            .collect()
    }
}
