//! The wrench classes: where each problem's desired wrenches lie relative to the attainable set
//! `{B u : u_min ≤ u ≤ u_max}` of the case's working actuators. All are wrenches the allocator
//! receives (the faulted actuator's fixed wrench already taken off), N and N m, vehicle frame,
//! about the vehicle's centre of mass.
//!
//! - [`Class::Interior`]: `B u` with `u = u_c + 0.9 (t − u_c)`, `t` uniform in the box, `u_c` its
//!   centre: inside the set, at least a tenth of the way from every facet toward the centre.
//! - [`Class::Facet`]: on a facet drawn uniformly from the list: the generators off the facet at
//!   the bound their sign gives, the facet's own uniform in their ranges.
//! - [`Class::Outside`]: a facet point moved out along the facet's normal by `δ h`, `δ`
//!   log-uniform in `[1e-9, 1e-3]` and `h` the set's width along the normal: just out of reach.
//! - [`Class::Far`]: from the centre's wrench along a random direction (uniform on the sphere in
//!   6-D), 2 to 10 times as far as the set's boundary in that direction's part within the span.
//! - [`Class::Ticks`]: consecutive ticks' desired wrenches recorded from a mission the vehicle
//!   flies whole ([`record_ticks`]): what a control loop asks, warm start by warm start.
//!
//! Each class of each case draws from its own ChaCha8 stream, seeded by the suite's seed and the
//! case and class names, so adding a case or a class leaves the others' wrenches unchanged.

use std::sync::{Arc, Mutex};

use cotransport_alloc::{AllocationProblem, Allocator, Method, Status, Vehicle};
use cotransport_sim::{Mission, Scenario, SimError, Tick};
use nalgebra::{DVector, Vector6};
use rand_chacha::ChaCha8Rng;
use rand_chacha::rand_core::SeedableRng;
use rand_distr::{Distribution, StandardNormal, Uniform};

use crate::BenchError;
use crate::cases::Case;

/// Where a class's wrenches lie (module docs).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Class {
    /// Strictly inside the attainable set.
    Interior,
    /// On a facet.
    Facet,
    /// Just outside a facet.
    Outside,
    /// Far beyond the set.
    Far,
    /// Consecutive ticks of a mission.
    Ticks,
}

impl Class {
    /// Every class, in table order.
    pub const ALL: [Self; 5] = [
        Self::Interior,
        Self::Facet,
        Self::Outside,
        Self::Far,
        Self::Ticks,
    ];

    /// The class's name in tables and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Self::Interior => "interior",
            Self::Facet => "facet",
            Self::Outside => "outside",
            Self::Far => "far",
            Self::Ticks => "ticks",
        }
    }

    /// What the class holds, one line (the suite's description file).
    pub fn description(self) -> &'static str {
        match self {
            Self::Interior => {
                "B u, u = u_c + 0.9 (t - u_c), t uniform in the box: inside the attainable set"
            }
            Self::Facet => "on a facet of the attainable set drawn uniformly from its facets",
            Self::Outside => {
                "a facet point moved out along its normal by 1e-9 to 1e-3 (log-uniform) of the set's width: just out of reach"
            }
            Self::Far => {
                "2 to 10 times as far from the centre as the boundary, along a uniform random direction"
            }
            Self::Ticks => {
                "consecutive control ticks recorded from a mission the vehicle flies (warm starts)"
            }
        }
    }
}

/// FNV-1a of the text: a stable stream id for a case and class.
fn stream(text: &str) -> u64 {
    text.bytes().fold(0xcbf2_9ce4_8422_2325, |h, b| {
        (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3)
    })
}

fn unit(rng: &mut ChaCha8Rng) -> f64 {
    Uniform::new(0.0, 1.0).map_or(0.0, |d| d.sample(rng))
}

/// `n` wrenches of `class` (not [`Class::Ticks`]) for `case`, from the suite's `seed`.
pub fn draw(case: &Case, class: Class, n: usize, seed: u64) -> Vec<Vector6<f64>> {
    let mut rng =
        ChaCha8Rng::seed_from_u64(seed ^ stream(&format!("{}\u{0}{}", case.name, class.name())));
    let e = &case.problem.effectiveness;
    let k = e.len();
    let box_point = |rng: &mut ChaCha8Rng| {
        DVector::from_fn(k, |j, _| e.lower[j] + unit(rng) * (e.upper[j] - e.lower[j]))
    };
    let on_facet = |rng: &mut ChaCha8Rng| {
        let face = &case.faces[(unit(rng) * case.faces.len() as f64) as usize % case.faces.len()];
        // Off-facet generators at the bound the sign of n·b_j gives, the facet's own free.
        let scale = e.matrix.column_iter().map(|c| c.norm()).fold(0.0, f64::max);
        let u = DVector::from_fn(k, |j, _| {
            let a = face.normal.dot(&e.matrix.column(j));
            if a > 1e-9 * scale {
                e.upper[j]
            } else if a < -1e-9 * scale {
                e.lower[j]
            } else {
                e.lower[j] + unit(rng) * (e.upper[j] - e.lower[j])
            }
        });
        (face, &e.matrix * u)
    };
    (0..n)
        .map(|_| match class {
            Class::Interior => {
                let centre = (&e.lower + &e.upper) * 0.5;
                let u = &centre + (box_point(&mut rng) - &centre) * 0.9;
                &e.matrix * u
            }
            Class::Facet => on_facet(&mut rng).1,
            Class::Outside => {
                let (face, w) = on_facet(&mut rng);
                let width = face.offset + support(case, &(-face.normal));
                let delta = 10f64.powf(-9.0 + 6.0 * unit(&mut rng));
                w + face.normal * (delta * width)
            }
            Class::Far => {
                let d = Vector6::from_fn(|_, _| StandardNormal.sample(&mut rng)).normalize();
                let reach = boundary_distance(case, &d);
                case.centre + d * (reach * (2.0 + 8.0 * unit(&mut rng)))
            }
            Class::Ticks => Vector6::zeros(),
        })
        .collect()
}

/// `max n · B u` over the box.
fn support(case: &Case, n: &Vector6<f64>) -> f64 {
    let e = &case.problem.effectiveness;
    (0..e.len())
        .map(|j| {
            let a = n.dot(&e.matrix.column(j));
            (a * e.lower[j]).max(a * e.upper[j])
        })
        .sum()
}

/// How far the boundary is from the centre's wrench along `d`'s part within the span, in units
/// of `|d|` (for a full-rank case, the distance along `d`).
fn boundary_distance(case: &Case, d: &Vector6<f64>) -> f64 {
    let within = &case.span * (case.span.transpose() * d);
    let within = Vector6::from_iterator(within.iter().copied());
    let length = within.norm();
    let t = case
        .faces
        .iter()
        .filter_map(|f| {
            let rate = f.normal.dot(&within);
            (rate > 1e-12 * length).then(|| (f.offset - f.normal.dot(&case.centre)) / rate)
        })
        .fold(f64::INFINITY, f64::min);
    if t.is_finite() { t * length } else { 1.0 }
}

/// Wraps the scenario's allocator of one agent and keeps every wrench it is asked for.
struct Recorder {
    inner: Box<dyn Allocator + Send>,
    seen: Arc<Mutex<Vec<Vector6<f64>>>>,
}

impl Allocator for Recorder {
    fn name(&self) -> &'static str {
        self.inner.name()
    }
    fn problem(&self) -> &AllocationProblem {
        self.inner.problem()
    }
    fn solve(&mut self, desired: &Vector6<f64>) -> (DVector<f64>, Status, u32) {
        if let Ok(mut seen) = self.seen.lock() {
            seen.push(*desired);
        }
        self.inner.solve(desired)
    }
    fn solve_into(&mut self, desired: &Vector6<f64>, commands: &mut DVector<f64>) -> (Status, u32) {
        if let Ok(mut seen) = self.seen.lock() {
            seen.push(*desired);
        }
        self.inner.solve_into(desired, commands)
    }
}

/// The mission a vehicle's ticks come from: `paper-hexarotor` for a vehicle that hovers on
/// Earth, else `paper-tug` (zero gravity).
pub fn mission_for(vehicle: &Vehicle) -> &'static str {
    if vehicle
        .check_hover(cotransport_model::Gravity::EARTH.0)
        .is_ok()
    {
        "paper-hexarotor"
    } else {
        "paper-tug"
    }
}

/// `n` consecutive desired wrenches (vehicle frame, N and N m) that the last agent's allocator
/// receives when a team of `vehicle` flies [`mission_for`]'s built-in mission with its own gains,
/// from two seconds before the first event (the loss) on; the mission is stepped only as far as
/// those ticks need. Returns the mission's name and the
/// wrenches.
pub fn record_ticks(
    vehicle: &Vehicle,
    n: usize,
) -> Result<(String, Vec<Vector6<f64>>), BenchError> {
    let mission = mission_for(vehicle);
    let fail = |e: SimError| BenchError::Invalid {
        field: format!("ticks[{}]", vehicle.name),
        reason: format!("mission {mission}: {e}"),
    };
    let mut scenario = Scenario::builtin(mission).map_err(fail)?;
    let key = format!("bench-{}", vehicle.name);
    scenario.vehicles.insert(key.clone(), vehicle.clone());
    for a in &mut scenario.agents {
        a.vehicle.clone_from(&key);
    }
    let period = scenario.control_period;
    let first_event = scenario
        .events
        .iter()
        .map(|e| e.at)
        .fold(f64::INFINITY, f64::min);
    let start = if first_event.is_finite() {
        ((first_event - 2.0).max(0.0) / period).round() as usize
    } else {
        0
    };
    let last = scenario.agents.len() - 1;
    let seen = Arc::new(Mutex::new(Vec::with_capacity(start + n + 1)));
    let factory = {
        let seen = Arc::clone(&seen);
        move |agent: usize, problem: AllocationProblem| {
            let inner = Method::ActiveSet
                .build(problem)
                .map_err(|e| SimError::invalid("allocator", e.to_string()))?;
            Ok(if agent == last {
                Box::new(Recorder {
                    inner,
                    seen: Arc::clone(&seen),
                }) as Box<dyn Allocator + Send>
            } else {
                inner
            })
        }
    };
    let mut flight = Mission::with_options(&scenario, None, Some(&factory)).map_err(fail)?;
    let mut tick = Tick::empty();
    let recorded = || seen.lock().map_or(0, |s| s.len());
    while recorded() < start + n && !flight.finished() {
        flight.step_into(&mut tick).map_err(fail)?;
    }
    let seen = seen.lock().map(|s| s.clone()).unwrap_or_default();
    if seen.len() < start + n {
        return Err(BenchError::Invalid {
            field: format!("ticks[{}]", vehicle.name),
            reason: format!(
                "mission {mission} gave {} ticks, {} needed",
                seen.len(),
                start + n
            ),
        });
    }
    Ok((mission.to_owned(), seen[start..start + n].to_vec()))
}
