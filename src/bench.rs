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
    /// Of those, the rebuilds during the timed steps.
    pub timed_rebuilds: u64,
    /// The Verlet skin at the end, as a fraction of the kernel support
    /// (adaptive, see `neighbors::skin`).
    pub skin_fraction: f64,
    /// Wall time of one rebuild.
    pub rebuild_seconds: f64,
    /// Wall time per timed step of each [`crate::physics::Pass`].
    pub pass_seconds: [f64; 5],
    /// Mean neighbour-list entries per particle.
    pub list_entries: f64,
    /// Mean entries within the kernel support per particle (the sub-list
    /// the passes after the density pass read).
    pub near_entries: f64,
    /// MPI ranks (1 without MPI); `threads` counts all ranks' threads.
    pub ranks: usize,
    /// Share of the timed steps' wall time in ghost exchange between ranks
    /// (refreshes, migration and ghost building; the largest over ranks).
    pub halo_share: f64,
    /// Ghosts per owned particle (largest over ranks).
    pub ghosts_per_particle: f64,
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
    let comm = crate::parallel::world();
    use crate::parallel::ghosts::{EXCHANGE_NS, REBUILD_COMM_NS};
    use std::sync::atomic::Ordering::Relaxed;
    comm.barrier();
    let (e0, r0) = (EXCHANGE_NS.load(Relaxed), REBUILD_COMM_NS.load(Relaxed));
    let rebuilds0 = sim.search.rebuilds;
    use crate::physics::{PASS_NS, Pass};
    let pass0: [u64; 5] = std::array::from_fn(|k| PASS_NS[k].load(Relaxed));
    let t0 = std::time::Instant::now();
    for _ in 0..steps {
        sim.step(None)?;
    }
    let mut m = [t0.elapsed().as_secs_f64()];
    comm.max_f64(&mut m);
    let seconds = m[0];
    let comm_s =
        (EXCHANGE_NS.load(Relaxed) - e0 + REBUILD_COMM_NS.load(Relaxed) - r0) as f64 * 1e-9;
    let ghosts = sim
        .p
        .halo_src
        .iter()
        .filter(|&&s| s == crate::parallel::ghosts::REMOTE)
        .count();
    let mut g = [
        comm_s / seconds,
        ghosts as f64 / sim.p.n_owned.max(1) as f64,
    ];
    comm.max_f64(&mut g);
    let rebuilds = sim.search.rebuilds;
    let timed_rebuilds = rebuilds - rebuilds0;
    let skin_fraction = sim.search.skin / sim.search.support;
    // cost of one neighbour-list rebuild (sort, halo, list), for judging the skin
    let t1 = std::time::Instant::now();
    for _ in 0..3 {
        sim.search.rebuild(&mut sim.p, &sim.domain)?;
    }
    let rebuild_seconds = t1.elapsed().as_secs_f64() / 3.0;
    // each pass's share of the timed steps (the slowest rank's)
    let mut passes = [0.0f64; 5];
    for (k, pass) in Pass::ALL.into_iter().enumerate() {
        passes[k] = (PASS_NS[pass as usize].load(Relaxed) - pass0[k]) as f64 * 1e-9 / steps as f64;
    }
    comm.max_f64(&mut passes);
    let list_entries = sim.search.list.entries() as f64 / sim.p.n_owned.max(1) as f64;
    let near_entries = sim.search.near.entries() as f64 / sim.p.n_owned.max(1) as f64;
    let mut n = [sim.p.n_owned as f64];
    comm.sum_f64(&mut n);
    Ok(BenchResult {
        particles: n[0] as usize,
        steps,
        seconds,
        threads: rayon::current_num_threads() * comm.size(),
        ranks: comm.size(),
        halo_share: g[0],
        ghosts_per_particle: g[1],
        rebuilds,
        timed_rebuilds,
        skin_fraction,
        rebuild_seconds,
        pass_seconds: passes,
        list_entries,
        near_entries,
    })
}

/// The CPU's model name (`/proc/cpuinfo`; "unknown" elsewhere).
pub fn cpu_model() -> String {
    std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|t| {
            t.lines()
                .find(|l| l.starts_with("model name"))
                .and_then(|l| l.split_once(':'))
                .map(|(_, v)| v.trim().to_string())
        })
        .unwrap_or_else(|| "unknown".into())
}

/// The vector features the lanes care about that this CPU has.
pub fn cpu_features() -> String {
    let mut f: Vec<&str> = Vec::new();
    #[cfg(target_arch = "x86_64")]
    {
        for (name, has) in [
            ("sse4.2", std::is_x86_feature_detected!("sse4.2")),
            ("avx", std::is_x86_feature_detected!("avx")),
            ("avx2", std::is_x86_feature_detected!("avx2")),
            ("fma", std::is_x86_feature_detected!("fma")),
            ("avx512f", std::is_x86_feature_detected!("avx512f")),
            ("avx512vl", std::is_x86_feature_detected!("avx512vl")),
        ] {
            if has {
                f.push(name);
            }
        }
    }
    if f.is_empty() {
        "none detected".into()
    } else {
        f.join(" ")
    }
}
