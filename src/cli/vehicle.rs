//! `cotransport vehicle`: what allocation researchers compute about one vehicle (rank and
//! conditioning, hover margin, per-axis limits, torque authority against thrust, the attainable
//! sets' facets), as a table or JSON, and the attainable roll–pitch torque as SVG.

use std::path::PathBuf;

use comfy_table::Table;
use cotransport::alloc::analysis::{
    self, AnalysisOptions, AxisLimit, Conditioning, Signed, VehicleAnalysis,
};
use cotransport::alloc::files::write_atomic;

/// Options of `cotransport vehicle`.
#[derive(clap::Args)]
pub struct VehicleArgs {
    /// A vehicle preset (hexarotor, hexarotor-wide, octorotor, space-tug, space-tug-12, quadrotor) or a JSON
    /// file holding a vehicle (the shape `cotransport allocate` reads).
    vehicle: String,
    /// Gravity (m/s², ≥ 0): the hover wrench is [0, 0, m g, 0, 0, 0] in the vehicle frame; 0 for
    /// a space vehicle at rest.
    #[arg(long, default_value_t = analysis::STANDARD_GRAVITY)]
    gravity: f64,
    /// Thrusts f_z (N, comma-separated) at which to give the roll / pitch / yaw authority
    /// [default: the hover thrust and 25, 50, 75 % of the largest +f_z].
    #[arg(long, value_delimiter = ',', allow_negative_numbers = true)]
    thrust: Option<Vec<f64>>,
    /// Print the analyses as JSON.
    #[arg(long)]
    json: bool,
    /// Write the attainable roll–pitch torque at hover thrust and zero yaw torque as SVG.
    #[arg(long, value_name = "PATH")]
    svg: Option<PathBuf>,
}

/// A number for the tables: fixed point in the middle range, scientific outside it.
fn num(x: f64) -> String {
    if x == 0.0 || (1e-2..1e6).contains(&x.abs()) {
        format!("{x:.3}")
    } else {
        format!("{x:.3e}")
    }
}

fn maybe(x: Option<f64>) -> String {
    x.map_or_else(|| "unattainable".into(), num)
}

fn table(header: &[&str]) -> Table {
    let mut t = Table::new();
    t.load_style(comfy_table::presets::UTF8_FULL_CONDENSED);
    t.set_header(header.to_vec());
    t
}

fn conditioning_table(raw: &Conditioning, per_range: &Conditioning) -> Table {
    let mut t = table(&[
        "conditioning",
        "B (per command unit)",
        "B diag(u_max − u_min) (per range)",
    ]);
    t.add_row(vec![
        "rank".to_owned(),
        raw.rank.to_string(),
        per_range.rank.to_string(),
    ]);
    for (name, f) in [
        (
            "σ_max (N, N m)",
            (|c: &Conditioning| c.sigma_max) as fn(&Conditioning) -> f64,
        ),
        ("σ_min (N, N m)", |c| c.sigma_min),
        ("condition σ_max/σ_min", |c| c.condition),
    ] {
        t.add_row(vec![name.to_owned(), num(f(raw)), num(f(per_range))]);
    }
    t
}

fn limits_table(limits: &[AxisLimit]) -> Table {
    let mut t = table(&[
        "axis",
        "unit",
        "largest, other components free",
        "largest, others at the hover wrench",
    ]);
    for l in limits {
        t.add_row(vec![
            l.axis.clone(),
            l.unit.to_owned(),
            num(l.free),
            maybe(l.held),
        ]);
    }
    t
}

fn authority_table(a: &VehicleAnalysis) -> Table {
    let mut t = table(&[
        "f_z (N)",
        "+τ_x (N m)",
        "−τ_x (N m)",
        "+τ_y (N m)",
        "−τ_y (N m)",
        "+τ_z (N m)",
        "−τ_z (N m)",
    ]);
    for p in &a.authority {
        let mut row = vec![num(p.thrust)];
        for s in [p.roll, p.pitch, p.yaw] {
            let Signed { positive, negative } = s;
            row.push(maybe(positive));
            row.push(maybe(negative));
        }
        t.add_row(row);
    }
    t
}

fn text(a: &VehicleAnalysis) -> String {
    let mut out = format!(
        "{}: {} actuators, {} kg, g = {} m/s² (vehicle frame, about the centre of mass)\n{}\n",
        a.vehicle,
        a.actuators,
        num(a.mass),
        a.gravity,
        conditioning_table(&a.conditioning, &a.conditioning_per_range)
    );
    match &a.hover {
        Some(h) => {
            out += &format!(
                "hover at {} N: best margin {:.2} % of every range (tightest actuator {}); \
             minimum-norm commands {:.2} % (actuator {})\n",
                num(h.thrust),
                100.0 * h.best.margin,
                h.best.tightest,
                100.0 * h.minimum_norm.margin,
                h.minimum_norm.tightest
            )
        }
        None => out += "hover: not attainable (see notes)\n",
    }
    out += &format!(
        "force and torque limits along each axis\n{}\n",
        limits_table(&a.axis_limits)
    );
    out += &format!(
        "torque authority with force [0, 0, f_z] and no other torque\n{}\n",
        authority_table(a)
    );
    if let Some(c) = &a.facet_counts {
        out += &format!(
            "attainable sets: wrench set {} facets; torque projection (attainable moment set) {} facets",
            c.wrench, c.torque_projection
        );
        if let Some(s) = &a.torque_at_hover {
            out += &format!(
                "; torque set at the hover force {} facets, {} vertices",
                s.facets.len(),
                s.vertices.len()
            );
        }
        if let Some(s) = &a.roll_pitch_at_hover {
            out += &format!(
                "; roll–pitch section at hover {} vertices, area {} N² m²",
                s.vertices.len(),
                num(s.area())
            );
        }
        out.push('\n');
    }
    for n in &a.notes {
        out += &format!("note: {n}\n");
    }
    out.trim_end().to_owned()
}

/// Analyses one vehicle and prints the result. `Ok(true)` on success.
pub fn run(args: &VehicleArgs) -> Result<bool, String> {
    if !(args.gravity.is_finite() && args.gravity >= 0.0) {
        return Err(format!(
            "--gravity must be finite and >= 0 m/s², got {}",
            args.gravity
        ));
    }
    if let Some(t) = &args.thrust
        && let Some((i, f)) = t.iter().enumerate().find(|(_, f)| !f.is_finite())
    {
        return Err(format!("--thrust[{i}] must be finite, got {f}"));
    }
    let vehicle = super::allocate::load_vehicle(&args.vehicle)?;
    let options = AnalysisOptions {
        gravity: args.gravity,
        thrusts: args.thrust.clone(),
    };
    let a = analysis::analyse(&vehicle, &options).map_err(|e| e.to_string())?;
    if let Some(path) = &args.svg {
        let svg = a.torque_svg().map_err(|e| format!("--svg: {e}"))?;
        write_atomic(path, svg.as_bytes()).map_err(|e| format!("--svg: {e}"))?;
    }
    if args.json {
        super::emit(&serde_json::to_string_pretty(&a).map_err(|e| format!("json: {e}"))?)?;
    } else {
        super::emit(&text(&a))?;
    }
    Ok(true)
}
