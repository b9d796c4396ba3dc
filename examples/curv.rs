use dropsph::case::{Case, build};
fn main() {
    let args: Vec<String> = std::env::args().collect();
    let ratio: f64 = args[1].parse().unwrap();
    let text = dropsph::verify::cases::drop_case_text("d", 2, 30.0, ratio, 1.8, 0.1, 1.0, None);
    let case = Case::parse(&text, "d", &args[2..].to_vec()).unwrap().resolve();
    let sim = build::simulation::<2>(&case, "d").unwrap();
    let p = &sim.p;
    let c = 0.9;
    let h = sim.model.kernel.h;
    for ph in 0..2u8 {
        let mut bins = vec![(0.0, 0.0, 0usize); 20];
        for i in 0..p.n_owned {
            if p.phase[i] != ph || p.dominant[i] == 255 { continue; }
            let r = ((p.x[i][0]-c).powi(2) + (p.x[i][1]-c).powi(2)).sqrt();
            let b = (((r - 0.5) / h + 3.0) * 2.0) as usize;
            if b < 20 { bins[b].0 += p.curv[i]; bins[b].1 += p.nmag[i*2 + (1-ph as usize)]; bins[b].2 += 1; }
        }
        for (b, (k, m, n)) in bins.iter().enumerate() { if *n > 0 { println!("phase {ph} (r-R)/h {:.2} kappa {:.4} |n| {:.3} n {}", b as f64/2.0 - 3.0, k / *n as f64, m / *n as f64, n); } }
    }
    // integral of |n| V along radius: sum over particles of |n| V / (2 pi R)
    let mut s = 0.0;
    for i in 0..p.n_owned { let q = 1 - p.phase[i] as usize; s += p.nmag[i*2+q] * p.vol[i]; }
    println!("sum |n| V / (2 pi R) = {:.4}", s / (2.0 * std::f64::consts::PI * 0.5));
}
