//! `cotransport allocate`: one desired wrench through one vehicle's allocator.

use std::io::Read;

use cotransport::alloc::request::{self, Request};
use cotransport::alloc::{Actuator, AllocationProblem, BoundState, Method, Vehicle, Weights};
use nalgebra::Vector6;

/// Options of `cotransport allocate`.
#[derive(clap::Args)]
pub struct AllocateArgs {
    /// A vehicle preset (hexarotor, hexarotor-wide, octorotor, space-tug, space-tug-12, quadrotor) or a JSON
    /// file holding a vehicle.
    #[arg(long, default_value = "hexarotor")]
    vehicle: String,
    /// The desired wrench in the vehicle frame about its centre of mass: fx,fy,fz,tx,ty,tz (N, N m).
    #[arg(long, value_delimiter = ',', allow_negative_numbers = true)]
    wrench: Option<Vec<f64>>,
    /// The allocation method: active-set, clarabel, pseudo-inverse, redistributed-pseudo-inverse
    /// (also cascaded-generalized-inverse), direct or fixed-point.
    #[arg(long, default_value_t = Method::ActiveSet)]
    solver: Method,
    /// Axis weights W_w: six values, comma-separated.
    #[arg(long, value_delimiter = ',')]
    axis_weights: Option<Vec<f64>>,
    /// Regularization weight ε (> 0).
    #[arg(long)]
    regularization: Option<f64>,
    /// Read the request as JSON on standard input instead:
    /// {"vehicle": NAME or {…}, "wrench": [6 numbers], "solver": "active-set", "weights": {…}}.
    #[arg(long, conflicts_with_all = ["wrench", "axis_weights", "regularization"])]
    stdin: bool,
    /// Print the result as JSON.
    #[arg(long)]
    json: bool,
}

pub(crate) fn load_vehicle(spec: &str) -> Result<Vehicle, String> {
    request::load_vehicle(spec).map_err(|e| e.to_string())
}

/// Runs one allocation and prints it. `Ok(true)` on success.
pub fn run(args: &AllocateArgs) -> Result<bool, String> {
    let (vehicle, wrench, solver, weights) = if args.stdin {
        let mut text = String::new();
        std::io::stdin()
            .read_to_string(&mut text)
            .map_err(|e| format!("stdin: {e}"))?;
        let r = Request::from_json(&text).map_err(|e| e.to_string())?;
        (r.vehicle, r.wrench, r.solver, r.weights)
    } else {
        let wrench = args
            .wrench
            .as_ref()
            .ok_or("--wrench fx,fy,fz,tx,ty,tz is required (or --stdin)")?;
        if wrench.len() != 6 {
            return Err(format!(
                "--wrench needs 6 comma-separated values, got {}",
                wrench.len()
            ));
        }
        let mut weights = Weights::default();
        if let Some(w) = &args.axis_weights {
            if w.len() != 6 {
                return Err(format!(
                    "--axis-weights needs 6 comma-separated values, got {}",
                    w.len()
                ));
            }
            weights.axis.copy_from_slice(w);
        }
        if let Some(eps) = args.regularization {
            weights.regularization = eps;
        }
        (
            load_vehicle(&args.vehicle)?,
            Vector6::from_column_slice(wrench),
            args.solver,
            weights,
        )
    };
    let effectiveness = vehicle.effectiveness().map_err(|e| e.to_string())?;
    let problem = AllocationProblem::new(effectiveness, &weights).map_err(|e| e.to_string())?;
    let mut allocator = solver.build(problem).map_err(|e| e.to_string())?;
    let a = allocator.allocate(&wrench).map_err(|e| e.to_string())?;
    request::check_objective(&a, &wrench).map_err(|e| e.to_string())?;
    let speeds = request::rotor_speeds(&vehicle, &a.commands);
    if args.json {
        let out = request::Reply {
            vehicle: &vehicle.name,
            solver,
            allocation: &a,
            speeds,
        };
        super::emit(&serde_json::to_string_pretty(&out).map_err(|e| format!("json: {e}"))?)?;
        return Ok(true);
    }
    let mut t = comfy_table::Table::new();
    t.load_style(comfy_table::presets::UTF8_FULL_CONDENSED);
    t.set_header([
        "actuator",
        "kind",
        "command",
        "unit",
        "speed (rad/s)",
        "bound",
    ]);
    for (i, (act, u)) in vehicle.actuators.iter().zip(a.commands.iter()).enumerate() {
        let kind = match act {
            Actuator::Rotor { .. } => "rotor",
            Actuator::Thruster { .. } => "thruster",
            Actuator::ReactionWheel { .. } => "wheel",
        };
        let bound = match a.bounds[i] {
            BoundState::Free => "",
            BoundState::Lower => "at min",
            BoundState::Upper => "at max",
        };
        let speed = speeds[i].map(|s| format!("{s:.2}")).unwrap_or_default();
        t.add_row([
            i.to_string(),
            kind.into(),
            format!("{u:.6}"),
            act.command_unit().into(),
            speed,
            bound.into(),
        ]);
    }
    let mut w = comfy_table::Table::new();
    w.load_style(comfy_table::presets::UTF8_FULL_CONDENSED);
    w.set_header([
        "",
        "f_x (N)",
        "f_y (N)",
        "f_z (N)",
        "τ_x (N m)",
        "τ_y (N m)",
        "τ_z (N m)",
    ]);
    for (name, v) in [
        ("desired", wrench),
        ("realised", a.realised),
        ("residual", a.residual),
    ] {
        let mut row = vec![name.to_owned()];
        row.extend(v.iter().map(|x| format!("{x:.6}")));
        w.add_row(row);
    }
    super::emit(&format!(
        "{} with {}: {:?} after {} iterations, objective {:.6e}\n{t}\n{w}",
        vehicle.name,
        allocator.name(),
        a.status,
        a.iterations,
        a.objective
    ))?;
    Ok(true)
}
