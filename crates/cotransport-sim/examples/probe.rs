//! Temporary probe.
use cotransport_sim::{Mission, Scenario, output};
fn main() {
    let name = std::env::args().nth(1).unwrap_or("paper-hexarotor".into());
    let s = Scenario::builtin(&name).unwrap();
    for _ in 0..3 {
        let t0 = std::time::Instant::now();
        let out = Mission::new(&s).unwrap().run(&mut |_, _| {}).unwrap();
        let t1 = t0.elapsed().as_secs_f64();
        let summary = output::summarise(&s, "rigid", &out);
        let t2 = t0.elapsed().as_secs_f64();
        let csv = output::trajectory_csv(&out).unwrap();
        let t3 = t0.elapsed().as_secs_f64();
        let figs = cotransport_sim::plot::figures(&s, &out).unwrap();
        let t4 = t0.elapsed().as_secs_f64();
        output::write(std::path::Path::new("/tmp/probe"), &s, &summary, &out, None).unwrap();
        let t6 = std::time::Instant::now(); let r = cotransport_sim::run(&s, Some(std::path::Path::new("/tmp/probe2")), &mut |_, _| {}).unwrap(); eprintln!("run() {:.4} s, rtf {:.0}", t6.elapsed().as_secs_f64(), r.timing.real_time_factor);
        let t5 = t0.elapsed().as_secs_f64();
        eprintln!("mission {t1:.4} summary {:.4} csv {:.4} ({} B) plots {:.4} ({}) write-all {:.4}", t2-t1, t3-t2, csv.len(), t4-t3, figs.len(), t5-t4);
    }
}
