//! Droplet-experiment checks (issue 4): the stamp, the relaxation and the
//! response to the sudden load of a small 2D fuel drop.

use super::cases::setup;
use crate::measure::droplet::{DropletMonitor, Summary};

/// A 2D fuel drop (Table 1) in air at Weber number `we` (u0 from We, d0 =
/// 57 µm) in a channel 5 × 8 d0, drop centre 2.5 d0 from the inlet, `ppd`
/// particles per diameter, relaxing for `relax` s, then followed for
/// `load` t*. Returns the case text.
pub fn fuel_drop_2d_text(we: f64, ppd: f64, relax: f64, load: f64) -> String {
    let (rho_g, sigma, d0) = (9.95, 0.028, 57e-6);
    let u0 = (we * sigma / (rho_g * d0)).sqrt();
    format!(
        r#"[case]
name = "fuel drop 2D We {we}"
dim = 2
frame_interval = 0.0

[droplet]
liquid = "fuel"
gas = "air"
d0 = {d0:?}
u0 = {u0:?}
channel_height = 5.0
channel_length = 8.0
position = 2.5
resolution = {ppd:?}
relax_time = {relax:?}
load_duration = {load:?}

[[fluid]]
name = "air"
density = 9.95
viscosity = 3.4e-5

[[fluid]]
name = "fuel"
density = 825.0
viscosity = 2.93e-3

[surface_tension]
"air-fuel" = 0.028
"#
    )
}

/// Runs a 2D droplet case text to its end, sampling the monitor every
/// `samples`-th of the run; returns the summary and the rows
/// (t_over_tstar, d_str/d0, d_cross/d0).
pub fn run_droplet_2d(text: &str, samples: usize) -> (Summary, Vec<[f64; 3]>) {
    let case = crate::case::Case::parse(text, "droplet", &[])
        .unwrap_or_else(|e| panic!("droplet case invalid: {e}"))
        .resolve();
    let mut mon = DropletMonitor::new(&case).expect("a droplet case");
    let mut sim = setup::<2>(text, "droplet");
    let t_end = case.case.end_time;
    let mut rows = Vec::new();
    let r = mon.row(&sim);
    rows.push([r[0], r[2], r[3]]);
    for s in 1..=samples {
        sim.run_until(t_end * s as f64 / samples as f64)
            .unwrap_or_else(|e| panic!("droplet run failed: {e}"));
        let r = mon.row(&sim);
        rows.push([r[0], r[2], r[3]]);
    }
    (mon.summary(), rows)
}
