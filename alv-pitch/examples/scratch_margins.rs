use alv_pitch::analysis::{analyse, instants};
use alv_pitch::{Law, Scenario, Study};
fn main() {
    let study = Study::new(Scenario::default()).unwrap();
    for law in [Law::Csm, Law::Dsm] {
        let t0 = std::time::Instant::now();
        let a = analyse(&study, law, &instants(&study, 0.0, 5.0)).unwrap();
        println!("{:?} {:.1} ms", law, t0.elapsed().as_secs_f64() * 1e3);
        for (t, e) in &a.skipped {
            println!("skip {t}: {}", alv_pitch::error::chain(e));
        }
        for f in &a.rows {
            let m = &f.margins;
            println!(
                "t={:5.1} gml={:?} gmh={:?} pm={:?} dm={:?} P={} ccw={} Z={} slow={:.3} held={} gc={} pc={}",
                f.t,
                m.gain_margin_low().map(|p| (p.gain_margin_db(), p.w)),
                m.gain_margin_high().map(|p| (p.gain_margin_db(), p.w)),
                m.phase_margin().map(|g| (g.phase_margin_deg, g.w)),
                m.delay_margin().map(|d| d.1 * 1e3),
                m.open_loop_unstable,
                m.nyquist_ccw,
                m.closed_loop_unstable,
                f.slowness(),
                f.design_held,
                m.gain_crossovers.len(),
                m.phase_crossovers.len()
            );
        }
        let f = &a.rows[a.rows.len() / 2];
        for p in &f.poles {
            print!("({:.3},{:.3}) ", p.s.re, p.s.im);
        }
        println!();
    }
}
