use dropsph::case::{Case, build};
fn main() {
    let args: Vec<String> = std::env::args().collect();
    let n: usize = args[1].parse().unwrap();
    let re: f64 = args[2].parse().unwrap();
    let text = dropsph::verify::cases::taylor_green_text(n, re, 0.5);
    let sets: Vec<String> = args[3..].to_vec();
    let case = Case::parse(&text, "tg", &sets).unwrap().resolve();
    let mut sim = build::simulation::<2>(&case, "tg").unwrap();
    let e0 = sim.diagnostics().kinetic_energy;
    println!("c = {:?} pbg {} dt {}", sim.model.eos.iter().map(|e| e.c).collect::<Vec<_>>(), sim.model.p_background, sim.dt);
    for s in 1..=20 {
        sim.run_until(0.01 * s as f64).unwrap();
        let e = sim.diagnostics().kinetic_energy;
        let nu = 1.0 / re;
        let k = 2.0 * std::f64::consts::PI;
        let n = sim.p.n_owned;
        let rmin = sim.p.rho[..n].iter().cloned().fold(f64::INFINITY, f64::min);
        let rmax = sim.p.rho[..n].iter().cloned().fold(0.0, f64::max);
        let vmax = sim.p.v[..n].iter().map(|v| (v[0]*v[0]+v[1]*v[1]).sqrt()).fold(0.0, f64::max);
        print!("rho [{rmin:.4},{rmax:.4}] vmax {vmax:.3} ");
        println!("t {:.3} E/E0 {:.5} exact {:.5} rate {:.4}", sim.t, e / e0, (-4.0 * nu * k * k * sim.t).exp(), -(e / e0).ln() / sim.t);
    }
}
