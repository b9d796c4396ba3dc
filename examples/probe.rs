use dropsph::verify::{cases, table};
fn main() {
    let args: Vec<String> = std::env::args().collect();
    let t0 = std::time::Instant::now();
    let checks = match args[1].as_str() {
        "kernel" => cases::kernel_consistency(),
        "tg" => cases::taylor_green(args[2].parse().unwrap(), args[3].parse().unwrap(), 0.02),
        "static" => cases::static_drop(args[2].parse().unwrap(), args[3].parse().unwrap(), args[4].parse().unwrap(), 0.02),
        "osc" => cases::oscillating_drop(args[2].parse().unwrap(), args[3].parse().unwrap(), args[4].parse().unwrap(), 0.03),
        _ => panic!(),
    };
    print!("{}", table(&checks));
    println!("wall {:.1}s", t0.elapsed().as_secs_f64());
}
#[allow(dead_code)]
fn unused() {}
