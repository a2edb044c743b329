//! Prints a summary of the ALV-1 nominal flight: dynamic pressure peak,
//! pitch at the horizon and coefficients every 10 s.
use vsc_plants::launch::{Nominal, PitchProgram, Vehicle};

fn main() {
    let nom =
        Nominal::compute(&Vehicle::default(), &PitchProgram::default()).expect("default vehicle is valid");
    let pmax = nom
        .points()
        .iter()
        .max_by(|a, b| a.qbar.total_cmp(&b.qbar))
        .expect("non-empty");
    println!(
        "max qbar {:.0} Pa at t = {:.1} s, Mach {:.2}",
        pmax.qbar, pmax.t, pmax.mach
    );
    for p in nom.points().iter().step_by((10.0 / nom.dt()).round() as usize) {
        let c = p.coeffs;
        println!(
            "t {:5.1} V {:7.1} h {:7.0} M {:4.2} th {:6.2} qc {:7.4} | Zv {:8.4} Zd {:6.2} Mvz {:8.5} Mq {:8.4} Md {:6.3} n0/Md {:8.4}",
            p.t, p.v, p.h, p.mach, p.theta_c.to_degrees(), p.q_c.to_degrees(), c.zv, c.zdelta, c.mvz, c.mq, c.mdelta,
            (c.mvz * c.zdelta - c.mdelta * c.zv) / c.mdelta
        );
    }
}
