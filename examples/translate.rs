use dropsph::case::{Case, build};
fn main() {
    let args: Vec<String> = std::env::args().collect();
    let text = dropsph::verify::cases::taylor_green_text(50, 100.0, 0.5).replace("field = { kind = \"taylor-green\", amplitude = 1.0 }", "velocity = [1.0, 0.5]");
    let case = Case::parse(&text, "tr", &args[1..].to_vec()).unwrap().resolve();
    let mut sim = build::simulation::<2>(&case, "tr").unwrap();
    let e0 = sim.diagnostics().kinetic_energy;
    for s in 1..=10 {
        sim.run_until(0.1 * s as f64).unwrap();
        let d = sim.diagnostics();
        let vmaxdev = sim.p.v[..sim.p.n_owned].iter().map(|v| ((v[0]-1.0).powi(2)+(v[1]-0.5).powi(2)).sqrt()).fold(0.0, f64::max);
        println!("t {:.2} E/E0 {:.8} maxdev {:.3e} rebuilds {}", sim.t, d.kinetic_energy / e0, vmaxdev, sim.search.rebuilds);
    }
}
