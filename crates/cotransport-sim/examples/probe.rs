//! Temporary probe.
use cotransport_sim::{Mission, Scenario};
fn main() {
    let name = std::env::args().nth(1).unwrap_or("paper-tug".into());
    let s = Scenario::builtin(&name).unwrap();
    let t0 = std::time::Instant::now();
    let out = Mission::new(&s).unwrap().run(&mut |_, _| {}).unwrap();
    let wall = t0.elapsed().as_secs_f64();
    eprintln!("wall {wall:.3} s, rtf {:.0}", s.duration / wall);
    for tick in out.ticks.iter().step_by(100) {
        let res: Vec<String> = tick.agents.iter().map(|a| format!("{:.1e}{}", (a.desired - a.realised).norm(), if a.exact {""} else {"*"})).collect();
        eprintln!("t {:5.2} ep {:.4} eR {:.4} V {:.4e} m̂Σ {:.2} / {:.2} res {}", tick.t, tick.tracking.position_error.norm(), tick.tracking.attitude_error.norm(), tick.lyapunov.value(),
            tick.agents.iter().filter(|a| a.alive).map(|a| a.estimates.a[0]).sum::<f64>(), tick.truth[0], res.join(" "));
    }
    for (i, r) in out.saturation.iter().enumerate() {
        eprintln!("agent {i}: saturated {} / {} ticks, worst {:?}", r.saturated_ticks, r.ticks, r.axes.iter().map(|a| format!("{:.2e}", a.worst)).collect::<Vec<_>>());
    }
}
