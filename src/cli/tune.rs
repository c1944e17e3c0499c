//! `cotransport tune`: a scenario with its gains derived from its team, as commented TOML.

use cotransport::sim::Scenario;
use cotransport::sim::oracle::{hover_split, single_loss_margins};

/// Arguments of `cotransport tune`.
#[derive(clap::Args)]
pub struct TuneArgs {
    /// A built-in scenario's name or a scenario file.
    pub scenario: String,
}

/// Prints the scenario with every key of `scenario::DERIVED_KEYS` derived from its
/// team (docs/tuning.md), each marked `# derived`, the figures the rule used above them and,
/// where the file gave other numbers, those as comments. `Ok(true)` on success.
pub fn run(args: &TuneArgs) -> Result<bool, String> {
    let given = Scenario::load(&args.scenario).map_err(|e| e.to_string())?;
    let tuned = given.with_derived_gains().map_err(|e| e.to_string())?;
    let text = tuned.to_toml().map_err(|e| e.to_string())?;
    let (g, t) = (&given.controller, &tuned.controller);
    let differing: Vec<String> = [
        ("beta", format!("{:?}", g.beta), g.beta == t.beta),
        ("k", format!("{:?}", g.k), g.k == t.k),
        (
            "gamma_a",
            format!("{:?}", g.gamma_a),
            g.gamma_a == t.gamma_a,
        ),
        (
            "gamma_d",
            format!("{:?}", g.gamma_d),
            g.gamma_d == t.gamma_d,
        ),
        (
            "initial_a",
            format!("{:?}", g.initial_a),
            g.initial_a == t.initial_a,
        ),
        (
            "mass_max",
            format!("{:?}", g.mass_max),
            g.mass_max == t.mass_max,
        ),
        (
            "grasp_error_max",
            format!("{:?}", g.grasp_error_max),
            g.grasp_error_max == t.grasp_error_max,
        ),
    ]
    .into_iter()
    .filter(|(key, _, same)| !same && !g.derived.contains(key))
    .map(|(key, value, _)| format!("# the file's {key} = {value}"))
    .collect();
    let load = hover_load(&tuned)?;
    let mut out = String::new();
    for line in text.lines() {
        if line.trim() == "[controller]" {
            out.push_str(&load);
            for d in &differing {
                out.push_str(d);
                out.push('\n');
            }
        }
        out.push_str(line);
        out.push('\n');
    }
    super::emit(out.trim_end())?;
    Ok(true)
}

/// The hover load before and after the worst single loss, as comment lines: the share of the
/// living team's authority that holding the composite still takes (`1/λ` of the team oracle's
/// hover margin), or that the team cannot hold it at all. Empty in zero gravity.
fn hover_load(scenario: &Scenario) -> Result<String, String> {
    let Some(m) = single_loss_margins(scenario).map_err(|e| e.to_string())? else {
        if scenario.gravity.0 <= 0.0 {
            return Ok(String::new());
        }
        return Ok(
            "# Hover load: above 1, the whole team cannot hold the composite still \
                   (the team oracle's hover test)\n"
                .to_owned(),
        );
    };
    let after = match m.worst() {
        None => String::new(),
        Some((i, Some(l))) => format!(
            ",\n# {:.2} after losing agent {i} (the worst single loss)",
            1.0 / l
        ),
        Some((i, None)) => {
            format!(",\n# and after losing agent {i} the survivors cannot hold it")
        }
    };
    let split = match m.worst() {
        Some((i, Some(_))) => split_lines(scenario, i)?,
        _ => String::new(),
    };
    Ok(format!(
        "# Hover load (the share of the living team's authority that holding the composite still\n\
         # takes; docs/sweeps.md, \"Against the physical limit\"): {:.2} with the whole team{after}\n\
         {split}",
        1.0 / m.whole
    ))
}

/// The team oracle's hover split after losing agent `lost`, as comment lines: each survivor's
/// force and local torque (payload frame) and how far into its range its busiest command is.
fn split_lines(scenario: &Scenario, lost: usize) -> Result<String, String> {
    let Some(split) = hover_split(scenario, Some(lost)).map_err(|e| e.to_string())? else {
        return Ok(String::new());
    };
    let mut out = format!(
        "# The oracle's hover split after losing agent {lost} (one of the splits that hold it; \
         payload frame):\n"
    );
    // Rounded first, so that a small negative figure prints as 0, not -0.
    let at = |x: f64, digits: i32| {
        let scale = 10f64.powi(digits);
        (x * scale).round() / scale + 0.0
    };
    for p in split.iter().filter(|p| p.alive) {
        let [fx, fy, fz] = p.force.map(|x| at(x, 0));
        let [tx, ty, tz] = p.torque.map(|x| at(x, 1));
        out.push_str(&format!(
            "#   agent {}: force ({fx:.0}, {fy:.0}, {fz:.0}) N, local torque ({tx:.1}, {ty:.1}, \
             {tz:.1}) N m about its centre of mass, busiest command at {:.0} % of its range\n",
            p.agent,
            at(100.0 * p.command_fraction, 0)
        ));
    }
    Ok(out)
}
