//! Throughput benchmark: a 3D drop of fuel in air (surface tension on) in a
//! periodic box, timed over a number of steps after a warm-up. Prints
//! particle-steps per second, per core and the thread count; the last line
//! is `particle_steps_per_s_per_core: N`.

use crate::case::{Case, build};
use anyhow::Result;

/// The benchmark case: a liquid sphere of diameter L/2 in a periodic cube
/// with `n` particles per side (n³ particles), fuel/air density ratio 83.
pub fn case_text(n: usize) -> String {
    // diameter 1 at n/2 particles per diameter in a box of side 2: n per side
    crate::verify::cases::drop_case_text("bench", 3, n as f64 / 2.0, 82.9, 2.0, 0.05, 1.0, None)
}

pub struct BenchResult {
    pub particles: usize,
    pub steps: u64,
    pub seconds: f64,
    pub threads: usize,
    /// Neighbour-list rebuilds during set-up, warm-up and the timed steps.
    pub rebuilds: u64,
    /// Wall time of one rebuild.
    pub rebuild_seconds: f64,
    /// Wall time of the density, normal and force passes.
    pub pass_seconds: [f64; 3],
    /// Mean neighbour-list entries per particle.
    pub list_entries: f64,
}

impl BenchResult {
    pub fn per_s(&self) -> f64 {
        self.particles as f64 * self.steps as f64 / self.seconds
    }
    pub fn per_s_per_core(&self) -> f64 {
        self.per_s() / self.threads as f64
    }
}

/// Runs the benchmark; `overrides` are `--set key=value` strings applied to
/// the benchmark case (e.g. `numerics.skin=0.05`).
pub fn run(n: usize, steps: u64, overrides: &[String]) -> Result<BenchResult> {
    let case = Case::parse(&case_text(n), "bench", overrides)?.resolve();
    let mut sim = build::simulation::<3>(&case, "bench")?;
    for _ in 0..3 {
        sim.step(None)?;
    }
    let t0 = std::time::Instant::now();
    for _ in 0..steps {
        sim.step(None)?;
    }
    let seconds = t0.elapsed().as_secs_f64();
    let rebuilds = sim.search.rebuilds;
    // cost of one neighbour-list rebuild (sort, halo, list), for judging the skin
    let t1 = std::time::Instant::now();
    for _ in 0..3 {
        sim.search.rebuild(&mut sim.p, &sim.domain)?;
    }
    let rebuild_seconds = t1.elapsed().as_secs_f64() / 3.0;
    // time of each pass, averaged over 3 evaluations
    use crate::particles::HaloFields;
    use crate::physics::{density, forces, surface};
    let mut passes = [0.0f64; 3];
    for _ in 0..3 {
        let t = std::time::Instant::now();
        density::density_pass(&mut sim.p, &sim.search.list, &sim.model);
        sim.p.refresh_halo(HaloFields::Thermo);
        passes[0] += t.elapsed().as_secs_f64() / 3.0;
        let t = std::time::Instant::now();
        surface::normal_pass(&mut sim.p, &sim.search.list, &sim.model);
        sim.p.refresh_halo(HaloFields::Normals);
        passes[1] += t.elapsed().as_secs_f64() / 3.0;
        let t = std::time::Instant::now();
        forces::force_pass(&mut sim.p, &sim.search.list, &sim.model);
        passes[2] += t.elapsed().as_secs_f64() / 3.0;
    }
    let list_entries = sim.search.list.entries() as f64 / sim.p.n_owned as f64;
    Ok(BenchResult {
        particles: sim.p.n_owned,
        steps,
        seconds,
        threads: rayon::current_num_threads(),
        rebuilds,
        rebuild_seconds,
        pass_seconds: passes,
        list_entries,
    })
}
