//! Build a vehicle from its geometry, allocate one wrench with each allocator, and print what
//! each realised. Run: `cargo run --example allocate_wrench`.

#![allow(clippy::print_stdout)]

use cotransport::alloc::{
    ActiveSet, Actuator, AllocationProblem, Allocator, ClarabelQp, ClippedPseudoInverse, Vehicle,
    Weights,
};
use cotransport::model::InertialParams;
use nalgebra::{Rotation3, Unit, Vector3, Vector6};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    // A hexarotor with rotors tilted ±25° about their 0.4 m arms (the docs/model.md §5 convention).
    let actuators = (0..6)
        .map(|j| {
            let yaw = Rotation3::from_axis_angle(
                &Vector3::z_axis(),
                j as f64 * std::f64::consts::FRAC_PI_3,
            );
            let sign = if j % 2 == 0 { 1.0 } else { -1.0 };
            let tilt = Rotation3::from_axis_angle(&Vector3::x_axis(), sign * 25f64.to_radians());
            Actuator::Rotor {
                position: yaw * Vector3::new(0.4, 0.0, 0.0),
                axis: Unit::new_normalize(yaw * tilt * Vector3::z()),
                k_f: 1.5e-5,
                k_m: 2.4e-7,
                spin: sign,
                speed: [100.0, 1000.0],
            }
        })
        .collect();
    let vehicle = Vehicle {
        name: "example hexarotor".into(),
        body: InertialParams::with_principal_inertia(
            3.0,
            Vector3::zeros(),
            Vector3::new(0.08, 0.08, 0.15),
        )?,
        actuators,
        gripper_offset: Vector3::new(0.0, 0.0, -0.3),
        mounting: Rotation3::identity(),
    };
    let effectiveness = vehicle.effectiveness()?;
    println!(
        "rank {}, condition number {:.1}",
        effectiveness.rank, effectiveness.condition
    );
    let problem = AllocationProblem::new(effectiveness, &Weights::default())?;

    // Hover with a roll torque this vehicle cannot fully make.
    let desired = Vector6::new(0.0, 0.0, 3.0 * 9.81, 8.0, 0.0, 0.0);
    let allocators: Vec<Box<dyn Allocator>> = vec![
        Box::new(ActiveSet::new(problem.clone())?),
        Box::new(ClarabelQp::new(problem.clone())?),
        Box::new(ClippedPseudoInverse::new(problem)?),
    ];
    for mut a in allocators {
        let r = a.allocate(&desired)?;
        println!(
            "{:>15}: status {:?}, objective {:.4e}, realised [{}], on a bound {:?}",
            a.name(),
            r.status,
            r.objective,
            r.realised
                .iter()
                .map(|x| format!("{x:.3}"))
                .collect::<Vec<_>>()
                .join(", "),
            r.bounds
                .iter()
                .enumerate()
                .filter(|(_, b)| **b != cotransport::alloc::BoundState::Free)
                .map(|(i, _)| i)
                .collect::<Vec<_>>(),
        );
    }
    Ok(())
}
