//! Temporary probe.
use cotransport_sim::{Mission, Scenario};
fn main() {
    for name in ["paper-tug", "paper-hexarotor", "tug-detumble"] {
        let s = Scenario::builtin(name).unwrap();
        let out = Mission::new(&s).unwrap().run(&mut |_, _| {}).unwrap();
        let events: Vec<f64> = out.events.iter().map(|e| e.0).collect();
        let (mut worst, mut worst_rel, mut at) = (f64::NEG_INFINITY, f64::NEG_INFINITY, 0.0);
        let mut n = 0;
        for w in out.ticks.windows(2) {
            let (a, b) = (&w[0], &w[1]);
            if events.iter().any(|e| *e > a.t + 1e-9 && *e <= b.t + 1e-9) { continue; }
            if !a.agents.iter().all(|x| !x.alive || x.exact) { continue; }
            n += 1;
            let dv = b.lyapunov.value() - a.lyapunov.value();
            let k = a.lyapunov.kinetic;
            if dv > worst { worst = dv; at = a.t; }
            worst_rel = f64::max(worst_rel, dv / (k.max(1e-300)));
        }
        eprintln!("{name}: {n} exact intervals, worst ΔV {worst:e} J at t={at}, worst ΔV/V_kin {worst_rel:e}");
    }
}
