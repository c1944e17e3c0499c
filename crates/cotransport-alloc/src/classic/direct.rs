//! Direct allocation (Durham 1993, "Constrained control allocation", JGCD 16(4) 717–725; the
//! facet construction of Durham 1994, "Constrained control allocation: three-moment problem",
//! JGCD 17(2) 330–336), here on the 6-D
//! attainable wrench set `Φ = {B u : u_min ≤ u ≤ u_max}` of [`Zonotope::wrench_set`]:
//!
//! - the largest `a ≥ 0` with `p₀ + a (w − p₀)` in `Φ` is found from the facets of `Φ`, listed
//!   once at construction: `a = min over facets with n·d > 0 of (h − n·p₀)/(n·d)`,
//!   `d = w − p₀`;
//! - the facet the ray leaves through fixes every generator not in it at the bound the sign of
//!   `n·b_j` gives (upper where positive), and the facet's own generators solve the in-facet
//!   part, `B_F u_F = p − B_X u_X` (`X` the others): the boundary commands `u_b`;
//! - if `a ≥ 1`, `w` is attainable and `u = u₀ + (u_b − u₀)/a` realises it exactly (on the
//!   segment from `u₀` to `u_b`, so within bounds); else `u = u_b`, which keeps the direction of
//!   `w − p₀` and reaches a fraction `a` of it.
//!
//! **The scaling point.** Durham scales about the origin: `p₀ = 0`, `u₀ = 0`, as QCAT's
//! `dir_alloc_linprog` does (`max a` subject to `Bu = a v`, then `u/a` when `a > 1`). That
//! needs the zero command in the box, which rotors with an idle speed (`u_min > 0`) do not have:
//! there `u/a` leaves the box. So the origin is used when `0` is in the command box (the tugs),
//! and otherwise the box centre `u₀ = (u_min + u_max)/2`, `p₀ = B u₀` (the hexarotors): the
//! direction kept is that of `w − B u₀`, not of `w`. Neither depends on the QP weights: direct
//! allocation ignores `W_w`, `ε`, `W_u` and `u_pref` (its problem is kept for
//! [`Allocator::problem`] and the objective reported).
//!
//! **Degenerate facets.** Durham assumes no `d` generators lie in one hyperplane (QCAT's
//! `iscoplanar` tests for it). Where a facet holds more than five generators (parallel or
//! coplanar actuators: both tugs), its in-facet commands are not unique: the solution nearest
//! the centre of their ranges (a pseudo-inverse of the facet's columns, precomputed) is used
//! when it is within bounds, and otherwise a small linear program on the facet's own columns
//! ([`crate::analysis::lp::margin`], which allocates) finds commands in range.
//!
//! Refused at construction: an effectiveness of rank below 6 (the attainable set has no facets
//! in 6-D) and one with more than [`MAX_SUBSETS`](crate::analysis::zonotope::MAX_SUBSETS) generator subsets to enumerate (more than 16
//! actuators).
//!
//! Its failure mode: outside `Φ` the direction-preserving answer can have a much larger `J`
//! than the QP optimum, which gives up some of the direction to realise more of the wrench.

use nalgebra::{DMatrix, DVector, Matrix6xX, Vector6};

use crate::analysis::zonotope::Zonotope;
use crate::{AllocError, AllocationProblem, Allocator, Effectiveness, Status};

/// A generator counts as in a facet when `|n · b_j| ≤` this times `‖b_j‖`.
pub const IN_FACET_RTOL: f64 = 1e-9;

/// One facet of the attainable wrench set, with what the commands on it need.
#[derive(Debug, Clone)]
struct FacetData {
    /// Outward unit normal (mixed N / N m coordinates).
    normal: Vector6<f64>,
    /// `h − n · p₀ ≥ 0`.
    slack: f64,
    /// Per generator: `1` at the upper bound, `−1` at the lower, `0` in the facet.
    side: Vec<i8>,
    /// The generators in the facet.
    inside: Vec<usize>,
    /// `B_F⁺` (|F| × 6): `u_F = c_F + B_F⁺ (t − B_F c_F)`, `c_F` the centre of their ranges.
    pinv: DMatrix<f64>,
    /// Whether the in-facet solution is unique (|F| = 5).
    unique: bool,
}

/// Durham's direct allocation from the facets of the attainable wrench set: see the module
/// documentation.
#[derive(Debug, Clone)]
pub struct DirectAllocation {
    problem: AllocationProblem,
    facets: Vec<FacetData>,
    /// `u₀`: zero if the zero command is in the box, else the box centre.
    origin: DVector<f64>,
    /// `p₀ = B u₀`.
    origin_wrench: Vector6<f64>,
    /// The boundary commands of the last solve.
    boundary: DVector<f64>,
    /// The last solve's `a`.
    scale: f64,
}

impl DirectAllocation {
    /// Lists the facets of the attainable wrench set and, for each, the generators it fixes
    /// and the pseudo-inverse of its own. Refuses a rank below 6 or too many facets to list.
    pub fn new(problem: AllocationProblem) -> Result<Self, AllocError> {
        let e = &problem.effectiveness;
        let k = e.len();
        let zonotope = Zonotope::wrench_set(e);
        let listed = zonotope.facets().map_err(|err| AllocError::Invalid {
            field: "effectiveness".into(),
            reason: format!("direct allocation needs the attainable set's facets: {err}"),
        })?;
        let in_box = (0..k).all(|j| e.lower[j] <= 0.0 && 0.0 <= e.upper[j]);
        let origin = if in_box {
            DVector::zeros(k)
        } else {
            (&e.lower + &e.upper) * 0.5
        };
        let origin_wrench = e.wrench(&origin);
        let norms: Vec<f64> = e.matrix.column_iter().map(|c| c.norm()).collect();
        let mut facets = Vec::with_capacity(listed.len());
        for f in &listed {
            let normal = Vector6::from_column_slice(&f.normal);
            let mut side = vec![0i8; k];
            let mut inside = Vec::new();
            for j in 0..k {
                let a = normal.dot(&e.matrix.column(j));
                if a.abs() <= IN_FACET_RTOL * norms[j] {
                    inside.push(j);
                } else {
                    side[j] = if a > 0.0 { 1 } else { -1 };
                }
            }
            let columns = Matrix6xX::from_fn(inside.len(), |i, c| e.matrix[(i, inside[c])]);
            let pinv = DMatrix::from_column_slice(6, inside.len(), columns.as_slice())
                .pseudo_inverse(crate::vehicle::RANK_RTOL * columns.amax().max(f64::MIN_POSITIVE))
                .map_err(|m| AllocError::Solver(format!("facet pseudo-inverse: {m}")))?;
            facets.push(FacetData {
                normal,
                slack: (f.offset - normal.dot(&origin_wrench)).max(0.0),
                unique: inside.len() == 5,
                side,
                inside,
                pinv,
            });
        }
        Ok(Self {
            boundary: origin.clone(),
            origin,
            origin_wrench,
            facets,
            scale: f64::INFINITY,
            problem,
        })
    }

    /// The number of facets listed.
    pub fn facet_count(&self) -> usize {
        self.facets.len()
    }

    /// `u₀`, the commands the scaling is about (zero or the box centre, command units).
    pub fn origin(&self) -> &DVector<f64> {
        &self.origin
    }

    /// `p₀ = B u₀`, N and N m.
    pub fn origin_wrench(&self) -> &Vector6<f64> {
        &self.origin_wrench
    }

    /// The last solve's `a`: the largest scale of `w − p₀` attainable from `p₀` (infinite when
    /// `w = p₀`). `a ≥ 1` means `w` was realised.
    pub fn scale(&self) -> f64 {
        self.scale
    }

    /// The last solve's boundary commands `u_b` (`B u_b = p₀ + a (w − p₀)`).
    pub fn boundary(&self) -> &DVector<f64> {
        &self.boundary
    }

    /// `a` and the boundary commands for `desired` (kept for [`Self::scale`] and
    /// [`Self::boundary`]); `Err` with the reason when no facet stops the ray or the in-facet
    /// commands were not found (the boundary is then `u₀`).
    pub fn ray(&mut self, desired: &Vector6<f64>) -> Result<f64, String> {
        let e = &self.problem.effectiveness;
        let d = desired - self.origin_wrench;
        let length = d.norm();
        self.boundary.copy_from(&self.origin);
        if length == 0.0 {
            self.scale = f64::INFINITY;
            return Ok(self.scale);
        }
        let mut exit: Option<(f64, usize)> = None;
        for (i, f) in self.facets.iter().enumerate() {
            let rate = f.normal.dot(&d);
            if rate > 1e-12 * length {
                let t = f.slack / rate;
                if exit.is_none_or(|(best, _)| t < best) {
                    exit = Some((t, i));
                }
            }
        }
        let Some((a, i)) = exit else {
            self.scale = 0.0;
            return Err(format!("no facet stops the ray along {d:?}"));
        };
        self.scale = a;
        let f = &self.facets[i];
        let point = self.origin_wrench + d * a;
        let mut target = point;
        for j in 0..e.len() {
            match f.side[j] {
                1 => self.boundary[j] = e.upper[j],
                -1 => self.boundary[j] = e.lower[j],
                _ => self.boundary[j] = 0.5 * (e.lower[j] + e.upper[j]),
            }
            target -= e.matrix.column(j) * self.boundary[j];
        }
        // target = B_F (u_F − c_F): the nearest solution to the centre, unique for |F| = 5.
        let within = |u: &DVector<f64>, j: usize| {
            let tol = 1e-9 * (e.upper[j] - e.lower[j]);
            u[j] >= e.lower[j] - tol && u[j] <= e.upper[j] + tol
        };
        for (c, &j) in f.inside.iter().enumerate() {
            let step: f64 = (0..6).map(|r| f.pinv[(c, r)] * target[r]).sum();
            self.boundary[j] += step;
        }
        if !f.unique && !f.inside.iter().all(|&j| within(&self.boundary, j)) {
            // Coplanar generators: commands in range from a linear program on the facet's own
            // columns (the point lies on the facet, so one exists).
            let sub = Effectiveness {
                matrix: Matrix6xX::from_fn(f.inside.len(), |r, c| e.matrix[(r, f.inside[c])]),
                lower: DVector::from_fn(f.inside.len(), |c, _| e.lower[f.inside[c]]),
                upper: DVector::from_fn(f.inside.len(), |c, _| e.upper[f.inside[c]]),
                rank: 5,
                condition: f64::NAN,
            };
            let centre = f.inside.iter().fold(target, |t, &j| {
                t + e.matrix.column(j) * (0.5 * (e.lower[j] + e.upper[j]))
            });
            let solved = crate::analysis::lp::margin(&sub, &centre)
                .map_err(|err| format!("in-facet commands: {err}"))?;
            for (c, &j) in f.inside.iter().enumerate() {
                self.boundary[j] = solved.commands[c];
            }
        }
        for j in 0..e.len() {
            self.boundary[j] = self.boundary[j].clamp(e.lower[j], e.upper[j]);
        }
        Ok(a)
    }
}

impl Allocator for DirectAllocation {
    fn name(&self) -> &'static str {
        "direct"
    }

    fn problem(&self) -> &AllocationProblem {
        &self.problem
    }

    fn solve(&mut self, desired: &Vector6<f64>) -> (DVector<f64>, Status, u32) {
        crate::allocator::solve_by_into(self, desired)
    }

    fn solve_into(&mut self, desired: &Vector6<f64>, u: &mut DVector<f64>) -> (Status, u32) {
        if u.len() != self.problem.len() {
            *u = DVector::zeros(self.problem.len());
        }
        match self.ray(desired) {
            Ok(a) if a >= 1.0 => {
                // u₀ + (u_b − u₀)/a: on the segment, so within bounds.
                let e = &self.problem.effectiveness;
                for j in 0..u.len() {
                    let v = self.origin[j] + (self.boundary[j] - self.origin[j]) / a;
                    u[j] = v.clamp(e.lower[j], e.upper[j]);
                }
                (Status::Solved, 0)
            }
            Ok(_) => {
                u.copy_from(&self.boundary);
                (Status::Solved, 0)
            }
            Err(reason) => {
                u.copy_from(&self.origin);
                (Status::FellBack(reason), 0)
            }
        }
    }
}
