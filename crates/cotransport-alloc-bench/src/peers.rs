//! The peers as [`Allocator`]s, so that the suite runs them through the same calls as ours:
//!
//! - [`WlsAlloc`]: `wls-alloc` 0.4 (crates.io), an f32, const-generic port of ActiveSetCtlAlloc's
//!   weighted-least-squares active set, on the same QP in normalised commands
//!   `ũ = (u − u_min) / (u_max − u_min)`: `min ‖Ã ũ − b̃‖²`, `Ã = [W_w B D; √(ε W_u²) D]`,
//!   `b̃ = [W_w (w − B u_min); √(ε W_u²) (u_pref − u_min)]`, `D = diag(u_max − u_min)`, which is
//!   our objective term for term. A solve forms `b̃` from the wrench (f64 → f32), solves
//!   warm-started from its previous working set (at most 100 iterations) and maps the commands
//!   back to f64 in our units. Its commands are not clamped: they keep wls-alloc's own
//!   feasibility tolerance (`1e-4` of the range), which the suite measures.
//! - [`DaqpAllocator`]: DAQP 0.11 (C, dual active set; `cotransport-daqp`, after
//!   `scripts/setup-daqp.sh`) on the same QP in the same normalised commands:
//!   `min ½ tᵀ H̃ t + f̃ᵀ t`, `0 ≤ t ≤ 1`, `H̃ = D H D` (`H = AᵀA`) factored at setup,
//!   `f̃ = D (H u_min − Aᵀ b)` formed from the wrench in the call, warm-started from its last
//!   working set, and `u = u_min + D t`. In our units (rad²/s² against newtons) its absolute
//!   tolerances stopped it far from the optimum on the octorotor (objective 4 to 55 times the
//!   optimum's on every interior wrench); normalised, it is exact there. It keeps its primal
//!   tolerance, `1e-6` of the range, by which its commands may leave their bounds.

use cotransport_alloc::allocator::solve_by_into;
use cotransport_alloc::{AllocError, AllocationProblem, Allocator, Status};
use cotransport_daqp::{Daqp, Start};
use nalgebra::{DVector, Vector6};

/// One wls-alloc instance of a fixed size behind a trait object.
trait WlsSolve: Send {
    /// Solves for `w` into `u` (our units): wls-alloc's exit and iterations.
    fn solve(&mut self, w: &Vector6<f64>, u: &mut DVector<f64>) -> (wls_alloc::ExitCode, usize);
}

/// Defines `Wls<k>` types (wls-alloc's const generics are concrete per size) and the dispatch
/// from a problem's actuator count to one of them.
macro_rules! wls_sizes {
    ($($name:ident: $k:literal, $nc:literal;)*) => {
        $(
            struct $name {
                a: wls_alloc::MatA<$nc, $k>,
                b: wls_alloc::VecN<$nc>,
                umin: wls_alloc::VecN<$k>,
                umax: wls_alloc::VecN<$k>,
                us: wls_alloc::VecN<$k>,
                ws: [i8; $k],
                lower: [f64; $k],
                range: [f64; $k],
                axis: [f64; 6],
                offset: Vector6<f64>,
            }

            impl $name {
                fn new(p: &AllocationProblem) -> Self {
                    let e = &p.effectiveness;
                    let lower: [f64; $k] = std::array::from_fn(|j| e.lower[j]);
                    let range: [f64; $k] = std::array::from_fn(|j| e.upper[j] - e.lower[j]);
                    let axis: [f64; 6] = std::array::from_fn(|i| p.axis_weight_sq[i].sqrt());
                    // √(ε W_u²) per actuator in normalised commands.
                    let reg: [f64; $k] =
                        std::array::from_fn(|j| p.reg_weight_sq[j].sqrt() * range[j]);
                    let a = wls_alloc::MatA::<$nc, $k>::from_fn(|i, j| {
                        let v = if i < 6 {
                            axis[i] * e.matrix[(i, j)] * range[j]
                        } else if i - 6 == j {
                            reg[j]
                        } else {
                            0.0
                        };
                        v as f32
                    });
                    let mut b = wls_alloc::VecN::<$nc>::zeros();
                    for j in 0..$k {
                        b[6 + j] = (reg[j] * (p.preferred[j] - lower[j]) / range[j]) as f32;
                    }
                    Self {
                        a,
                        b,
                        umin: wls_alloc::VecN::<$k>::zeros(),
                        umax: wls_alloc::VecN::<$k>::from_element(1.0),
                        us: wls_alloc::VecN::<$k>::zeros(),
                        ws: [0; $k],
                        lower,
                        range,
                        axis,
                        offset: &e.matrix * &e.lower,
                    }
                }
            }

            impl WlsSolve for $name {
                fn solve(
                    &mut self,
                    w: &Vector6<f64>,
                    u: &mut DVector<f64>,
                ) -> (wls_alloc::ExitCode, usize) {
                    for i in 0..6 {
                        self.b[i] = (self.axis[i] * (w[i] - self.offset[i])) as f32;
                    }
                    let stats = wls_alloc::raw::solve::<$k, 6, $nc>(
                        &self.a, &self.b, &self.umin, &self.umax, &mut self.us, &mut self.ws, 100,
                    );
                    u.resize_vertically_mut($k, 0.0);
                    for j in 0..$k {
                        u[j] = self.lower[j] + self.range[j] * f64::from(self.us[j]);
                    }
                    (stats.exit_code, stats.iterations)
                }
            }
        )*

        /// The sizes wls-alloc is instantiated for.
        pub const WLS_SIZES: &[usize] = &[$($k),*];

        fn wls_for(p: &AllocationProblem) -> Option<Box<dyn WlsSolve>> {
            match p.len() {
                $($k => Some(Box::new($name::new(p))),)*
                _ => None,
            }
        }
    };
}

wls_sizes! {
    Wls4: 4, 10;
    Wls5: 5, 11;
    Wls6: 6, 12;
    Wls7: 7, 13;
    Wls8: 8, 14;
    Wls9: 9, 15;
    Wls10: 10, 16;
    Wls11: 11, 17;
    Wls12: 12, 18;
    Wls13: 13, 19;
    Wls14: 14, 20;
    Wls15: 15, 21;
    Wls16: 16, 22;
}

/// `wls-alloc` on an allocation problem (module docs).
pub struct WlsAlloc {
    problem: AllocationProblem,
    inner: Box<dyn WlsSolve>,
}

impl WlsAlloc {
    /// Sets it up for `problem`; refused when wls-alloc is not instantiated for its actuator
    /// count ([`WLS_SIZES`]).
    pub fn new(problem: AllocationProblem) -> Result<Self, AllocError> {
        let inner = wls_for(&problem).ok_or_else(|| AllocError::Invalid {
            field: "wls-alloc".into(),
            reason: format!(
                "is built here for {}–{} actuators, not {}",
                WLS_SIZES[0],
                WLS_SIZES[WLS_SIZES.len() - 1],
                problem.len()
            ),
        })?;
        Ok(Self { problem, inner })
    }
}

impl Allocator for WlsAlloc {
    fn name(&self) -> &'static str {
        "wls_alloc"
    }
    fn problem(&self) -> &AllocationProblem {
        &self.problem
    }
    fn solve(&mut self, desired: &Vector6<f64>) -> (DVector<f64>, Status, u32) {
        solve_by_into(self, desired)
    }
    fn solve_into(&mut self, desired: &Vector6<f64>, u: &mut DVector<f64>) -> (Status, u32) {
        let (exit, iterations) = self.inner.solve(desired, u);
        let iterations = u32::try_from(iterations).unwrap_or(u32::MAX);
        let status = match exit {
            wls_alloc::ExitCode::Success => Status::Solved,
            wls_alloc::ExitCode::IterLimit => Status::IterationLimit,
            other => {
                // NaN in its factorization: the clipped pseudo-inverse stands in, within bounds.
                *u = self.problem.clipped_unconstrained(desired);
                Status::FellBack(format!("wls-alloc exit {other:?}"))
            }
        };
        (status, iterations)
    }
}

/// DAQP on an allocation problem (module docs).
pub struct DaqpAllocator {
    problem: AllocationProblem,
    daqp: Daqp,
    /// `D Bᵀ W_w²` (k × 6, row-major) and `D (H u_min − ε W_u² u_pref)`: `f̃ = −D Aᵀ b + D H u_min`
    /// from the wrench, in normalised commands.
    wrench_to_f: Vec<f64>,
    offset: Vec<f64>,
    f: Vec<f64>,
}

impl DaqpAllocator {
    /// Sets DAQP up for `problem` in normalised commands `t = (u − u_min)/(u_max − u_min)`:
    /// `H̃ = D H D`, bounds `[0, 1]`; refused when this build has no DAQP
    /// (`bash scripts/setup-daqp.sh`) or DAQP's set-up fails.
    pub fn new(problem: AllocationProblem) -> Result<Self, AllocError> {
        let k = problem.len();
        let e = &problem.effectiveness;
        let d: Vec<f64> = (0..k).map(|j| e.upper[j] - e.lower[j]).collect();
        let h = &problem.hessian;
        let hessian: Vec<f64> = (0..k * k)
            .map(|ij| d[ij / k] * h[(ij / k, ij % k)] * d[ij % k])
            .collect();
        let daqp =
            Daqp::new(&hessian, &vec![0.0; k], &vec![1.0; k]).map_err(|e| AllocError::Invalid {
                field: "daqp".into(),
                reason: e.to_string(),
            })?;
        let wrench_to_f = (0..k * 6)
            .map(|ij| {
                let (j, i) = (ij / 6, ij % 6);
                d[j] * e.matrix[(i, j)] * problem.axis_weight_sq[i]
            })
            .collect();
        let h_lo = h * &e.lower;
        let offset = (0..k)
            .map(|j| d[j] * (h_lo[j] - problem.reg_weight_sq[j] * problem.preferred[j]))
            .collect();
        Ok(Self {
            problem,
            daqp,
            wrench_to_f,
            offset,
            f: vec![0.0; k],
        })
    }
}

impl Allocator for DaqpAllocator {
    fn name(&self) -> &'static str {
        "daqp"
    }
    fn problem(&self) -> &AllocationProblem {
        &self.problem
    }
    fn solve(&mut self, desired: &Vector6<f64>) -> (DVector<f64>, Status, u32) {
        solve_by_into(self, desired)
    }
    fn solve_into(&mut self, desired: &Vector6<f64>, u: &mut DVector<f64>) -> (Status, u32) {
        let k = self.problem.len();
        for (j, f) in self.f.iter_mut().enumerate() {
            let row = &self.wrench_to_f[6 * j..6 * j + 6];
            *f = self.offset[j]
                - row
                    .iter()
                    .zip(desired.iter())
                    .map(|(r, w)| r * w)
                    .sum::<f64>();
        }
        u.resize_vertically_mut(k, 0.0);
        let e = &self.problem.effectiveness;
        match self.daqp.solve(&self.f, Start::Warm) {
            Ok((t, iterations)) => {
                for j in 0..k {
                    u[j] = e.lower[j] + (e.upper[j] - e.lower[j]) * t[j];
                }
                (Status::Solved, iterations)
            }
            Err(err) => {
                *u = self.problem.clipped_unconstrained(desired);
                (Status::FellBack(format!("daqp: {err}")), 0)
            }
        }
    }
}
