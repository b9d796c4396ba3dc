//! The droplet's extents, centroid, velocity and volume, measured as the
//! paper does (and as experiments do): the liquid is projected onto the
//! x–y observation plane; `d_str` is its extent along the stream (x),
//! `d_cross` across it (y; in 3D also z, reported separately).
//!
//! **Particle-size correction.** A particle stands for a cell of side dx
//! around its centre, so the extent of the liquid is that of the union of
//! its cells: `max − min + dx` (the span of the centres alone would make a
//! resting drop of N particles across measure (N − 1)/N of its diameter).
//! Along an axis mirrored by a symmetry plane the drop is whole only with
//! its image: extent `2 (max − plane + dx/2)`, and the volume counts twice.
//!
//! **The drop is its largest connected body** ([`main_body`]: particles
//! closer than 1.5 dx linked): single particles torn off the surface would
//! otherwise set the extents (measured: at We = 1, 10 per diameter, a few
//! stray particles made d_str and d_cross grow to 5 d0 while the drop
//! itself oscillated about 1.3 d0). The particles outside it are counted
//! (`detached_liquid_particles`).
//!
//! **Moment diameters.** The extent is set by the outermost particle, so a
//! single rim particle about to leave moves it by a spacing. The history
//! also carries the diameters of the uniform ellipsoid (2D: ellipse) with
//! the body's second moments, `D_k = 2 sqrt((d + 2) (⟨(x_k − c_k)²⟩ +
//! dx²/12))` (volume-weighted; dx²/12 is a particle cell's own moment;
//! about the plane along a mirrored axis): 1 for the sphere at any
//! resolution, the axes for an ellipsoid, and a particle at the rim moves
//! them by its volume's share only.
//!
//! The monitor ([`DropletMonitor`]) turns these into the history columns of
//! a droplet case, keeps the extrema after the load, and writes
//! `summary.json` (see `run.rs`).

use super::numbers::{self, Numbers};
use crate::case::Case;
use crate::neighbors::NeighborList;
use crate::particles::Particles;
use crate::sim::Simulation;
use serde::Serialize;

/// Extents and moments of a set of particles.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Extents {
    /// Extent along x (the stream).
    pub d_str: f64,
    /// Extent along y.
    pub d_cross_y: f64,
    /// Extent along z (NaN in 2D).
    pub d_cross_z: f64,
    /// Mass-weighted centroid (3 components; z = 0 in 2D).
    pub centroid: [f64; 3],
    /// Mass-weighted velocity.
    pub velocity: [f64; 3],
    /// Total volume Σ V (images included).
    pub volume: f64,
    pub count: usize,
    /// Diameters along x, y, z of the uniform ellipsoid (2D: ellipse) with
    /// the set's second moments (see the module doc; z NaN in 2D).
    pub moment_diameter: [f64; 3],
}

/// Measures the particles `sel` of a set: positions `x`, velocities `v`,
/// masses `m`, volumes `vol`, spacing `dx`, symmetry planes `mirror`
/// (axis, plane coordinate; the simulated part lies above the plane).
/// `None` when no particle is selected.
pub fn extents<const D: usize>(
    x: &[[f64; D]],
    v: &[[f64; D]],
    m: &[f64],
    vol: &[f64],
    sel: impl Fn(usize) -> bool,
    dx: f64,
    mirror: &[(usize, f64)],
) -> Option<Extents> {
    let mut lo = [f64::INFINITY; D];
    let mut hi = [f64::NEG_INFINITY; D];
    let (mut mass, mut volume, mut count) = (0.0, 0.0, 0usize);
    let mut c = [0.0; 3];
    let mut u = [0.0; 3];
    // volume-weighted first moments, for the second moments about them
    let mut g = [0.0; 3];
    for i in 0..x.len() {
        if !sel(i) {
            continue;
        }
        count += 1;
        mass += m[i];
        volume += vol[i];
        for k in 0..D {
            lo[k] = lo[k].min(x[i][k]);
            hi[k] = hi[k].max(x[i][k]);
            c[k] += m[i] * x[i][k];
            u[k] += m[i] * v[i][k];
            g[k] += vol[i] * x[i][k];
        }
    }
    if count == 0 {
        return None;
    }
    let planes: [Option<f64>; 3] =
        std::array::from_fn(|k| mirror.iter().find(|(a, _)| *a == k).map(|&(_, p)| p));
    for k in 0..D {
        g[k] = planes[k].unwrap_or(g[k] / volume);
    }
    let mut var = [0.0; 3];
    for i in (0..x.len()).filter(|&i| sel(i)) {
        for k in 0..D {
            var[k] += vol[i] * (x[i][k] - g[k]).powi(2);
        }
    }
    let mut ext = [0.0; 3];
    let mut moment_diameter = [f64::NAN; 3];
    for k in 0..D {
        c[k] /= mass;
        u[k] /= mass;
        ext[k] = hi[k] - lo[k] + dx;
        moment_diameter[k] = 2.0 * ((D as f64 + 2.0) * (var[k] / volume + dx * dx / 12.0)).sqrt();
        if let Some(plane) = planes[k] {
            ext[k] = 2.0 * (hi[k] - plane + 0.5 * dx);
            c[k] = plane;
            u[k] = 0.0;
        }
    }
    // an image per symmetry plane
    volume *= 2f64.powi(planes.iter().flatten().count() as i32);
    Some(Extents {
        d_str: ext[0],
        d_cross_y: ext[1],
        d_cross_z: if D == 3 { ext[2] } else { f64::NAN },
        centroid: c,
        velocity: u,
        volume,
        count,
        moment_diameter,
    })
}

/// The fluid particles of `phases` of every rank, on every rank, with a
/// neighbour list of their own (for measuring a drop that spans slabs).
fn gather<const D: usize>(
    sim: &Simulation<D>,
    phases: &[u8],
) -> (Particles<D>, crate::neighbors::NeighborSearch<D>) {
    let comm = crate::parallel::world();
    let p = &sim.p;
    let mine: Vec<u32> = (0..p.n_owned as u32)
        .filter(|&i| p.is_fluid(i as usize) && phases.contains(&p.phase[i as usize]))
        .collect();
    let mut e = crate::checkpoint::Encoder::default();
    p.subset(&mine).save_owned(&mut e);
    let mut all = p.subset(&[]);
    for (r, bytes) in comm.allgatherv(e.buf).into_iter().enumerate() {
        let mut d = crate::checkpoint::Decoder::new(&bytes);
        match Particles::<D>::load_owned(&mut d) {
            Ok(q) => all.append_owned(q),
            Err(e) => {
                eprintln!("error: the drop's particles from rank {r} cannot be read: {e}");
                crate::parallel::abort(1);
            }
        }
    }
    let mut search =
        crate::neighbors::NeighborSearch::new(sim.model.levels.max_support(), sim.search.skin);
    if let Err(e) = search.rebuild_local(&mut all, &sim.domain) {
        eprintln!("error: the drop's neighbour list: {e}");
        crate::parallel::abort(1);
    }
    (all, search)
}

/// Which owned particles of the given fluids belong to the largest body
/// connected by pairs closer than `link` (union–find over the neighbour
/// list; halo copies count as their owned originals, so a body is whole
/// across periodic and symmetry boundaries).
pub fn main_body<const D: usize>(
    p: &Particles<D>,
    list: &NeighborList,
    phases: &[u8],
    link: f64,
) -> Vec<bool> {
    let n = p.n_owned;
    let sel = |i: usize| p.is_fluid(i) && phases.contains(&p.phase[i]);
    let mut parent: Vec<u32> = (0..n as u32).collect();
    fn find(parent: &mut [u32], mut i: u32) -> u32 {
        while parent[i as usize] != i {
            parent[i as usize] = parent[parent[i as usize] as usize];
            i = parent[i as usize];
        }
        i
    }
    let l2 = link * link;
    for i in 0..n {
        if !sel(i) {
            continue;
        }
        for &j in list.of(i) {
            let j = j as usize;
            if !(p.is_fluid(j) && phases.contains(&p.phase[j])) {
                continue;
            }
            let d: f64 = (0..D).map(|k| (p.x[i][k] - p.x[j][k]).powi(2)).sum();
            if d >= l2 {
                continue;
            }
            let jo = if j < n { j } else { p.halo_src[j - n] as usize };
            let (a, b) = (find(&mut parent, i as u32), find(&mut parent, jo as u32));
            if a != b {
                parent[a.max(b) as usize] = a.min(b);
            }
        }
    }
    let mut size = vec![0u32; n];
    for i in 0..n {
        if sel(i) {
            let r = find(&mut parent, i as u32);
            size[r as usize] += 1;
        }
    }
    let best = (0..n).max_by_key(|&r| (size[r], std::cmp::Reverse(r)));
    let mut out = vec![false; n];
    if let Some(b) = best
        && size[b] > 0
    {
        for i in 0..n {
            out[i] = sel(i) && find(&mut parent, i as u32) == b as u32;
        }
    }
    out
}

/// Column names of a droplet case's history.csv, after `t`.
pub const COLUMNS: [&str; 12] = [
    "t_over_tstar",
    "t_over_T",
    "d_str_over_d0",
    "d_cross_y_over_d0",
    "d_cross_z_over_d0",
    "x_c_over_d0",
    "u_c_over_u0",
    "volume_ratio",
    "detached_liquid_particles",
    "d_str_moment_over_d0",
    "d_cross_y_moment_over_d0",
    "d_cross_z_moment_over_d0",
];

/// Inclusion columns (present when the case has an inclusion).
/// `rotation_rate_z_times_tstar` is the drop's rigid rotation rate about z,
/// ω = Σ m (r × v)_z / Σ m |r|² in the x–y plane about its centroid, times
/// t* (the paper's ±y placements rotate).
pub const INCLUSION_COLUMNS: [&str; 6] = [
    "inclusion_d_str_over_d0",
    "inclusion_d_cross_y_over_d0",
    "inclusion_offset_x_over_d0",
    "inclusion_offset_y_over_d0",
    "inclusion_volume_ratio",
    "rotation_rate_z_times_tstar",
];

/// Rigid rotation rate about z of the selected particles about their
/// centroid `c` moving at `u`: Σ m (r × (v − u))_z / Σ m (r_x² + r_y²).
pub fn rotation_rate<const D: usize>(
    x: &[[f64; D]],
    v: &[[f64; D]],
    m: &[f64],
    sel: impl Fn(usize) -> bool,
    c: &[f64; 3],
    u: &[f64; 3],
) -> f64 {
    let (mut l, mut j) = (0.0, 0.0);
    for i in 0..x.len() {
        if !sel(i) {
            continue;
        }
        let (rx, ry) = (x[i][0] - c[0], x[i][1] - c[1]);
        let (vx, vy) = (v[i][0] - u[0], v[i][1] - u[1]);
        l += m[i] * (rx * vy - ry * vx);
        j += m[i] * (rx * rx + ry * ry);
    }
    if j > 0.0 { l / j } else { f64::NAN }
}

/// The fit window of the early drag coefficient, in t* after the load.
pub const EARLY_DRAG_WINDOW: [f64; 2] = [0.1, 0.5];

/// `factor · slope/(1 − ū)²` of a straight-line fit of (t/t*, u_c/u0)
/// samples, ū their mean velocity; NaN with fewer than three samples.
pub fn early_drag(samples: &[(f64, f64)], factor: f64) -> f64 {
    let k = samples.len() as f64;
    if k < 3.0 {
        return f64::NAN;
    }
    let mt = samples.iter().map(|e| e.0).sum::<f64>() / k;
    let mu = samples.iter().map(|e| e.1).sum::<f64>() / k;
    let cov: f64 = samples.iter().map(|e| (e.0 - mt) * (e.1 - mu)).sum();
    let var: f64 = samples.iter().map(|e| (e.0 - mt).powi(2)).sum();
    factor * (cov / var) / (1.0 - mu).powi(2)
}

/// What `summary.json` holds.
#[derive(Clone, Debug, Serialize)]
pub struct Summary {
    pub dim: usize,
    pub we: f64,
    pub oh: f64,
    pub re: f64,
    pub tstar_s: f64,
    pub t_char_s: f64,
    pub d0_m: f64,
    pub u0_m_per_s: f64,
    pub particles_per_diameter: f64,
    pub load_time_s: f64,
    pub aspect_ratio_at_load: f64,
    pub volume_ratio_at_load: f64,
    /// The cross-stream maximum *while the drop is whole* (≥ 95 % of its
    /// volume in one body): the extent compared with (11).
    pub d_cross_max_over_d0: f64,
    pub t_cross_max_over_tstar: f64,
    pub t_cross_max_over_t_char: f64,
    pub d_str_min_over_d0: f64,
    pub t_str_min_over_tstar: f64,
    pub t_str_min_over_t_char: f64,
    /// The extrema of the moment diameters (module doc; across: along y,
    /// as the extents) while the drop is whole: the width and flattening
    /// of the body rather than of its outermost particle.
    pub d_cross_moment_max_over_d0: f64,
    pub t_cross_moment_max_over_tstar: f64,
    pub d_str_moment_min_over_d0: f64,
    pub t_str_moment_min_over_tstar: f64,
    /// The largest body's cross-stream maximum over the whole run, also
    /// after it shed (what the plot's curve peaks at).
    pub d_cross_max_overall_over_d0: f64,
    pub t_cross_max_overall_over_tstar: f64,
    /// The first sample with less than 95 % of the drop in its largest
    /// body (shed, broken up or gone through the outlet; it may join up
    /// again); null if it stayed whole.
    pub t_first_not_whole_over_tstar: f64,
    pub hsiang_faeth_d_cross_max_over_d0: f64,
    pub hsiang_faeth_d_str_min_over_d0: f64,
    pub deviation_d_cross_max: f64,
    pub deviation_d_str_min: f64,
    /// Drag coefficient from the centroid's acceleration over the first t*
    /// after the load (3D: sphere, 2D: cylinder per unit depth).
    pub drag_coefficient: f64,
    /// Early drag coefficient: a straight-line fit of u_c/u0 against t/t*
    /// over `early_drag_window_tstar` after the load, `Cd = (4/3)
    /// sqrt(ρl/ρg) slope/(1 − ū)²` (2D: π/2 for 4/3), ū the mean of u_c/u0
    /// over the window: the drag before the drop has deformed much, to
    /// compare with a rigid sphere's.
    pub drag_coefficient_early: f64,
    pub early_drag_window_tstar: [f64; 2],
    /// Whether the maximum was reached before the run ended (a maximum at
    /// the last sample may be no maximum).
    pub cross_max_is_interior: bool,
    pub note: String,
}

/// Follows a droplet case through its run.
#[derive(Clone, Debug)]
pub struct DropletMonitor {
    pub numbers: Numbers,
    d0: f64,
    u0: f64,
    ppd: f64,
    dim: usize,
    rho_l: f64,
    rho_g: f64,
    t_load: f64,
    v0: f64,
    v0_inclusion: f64,
    liquid: u8,
    inclusion: Option<u8>,
    mirror: Vec<(usize, f64)>,
    dx: f64,
    at_load: Option<(f64, f64)>,
    /// The extrema while the drop is whole (≥ 95 % of its volume at the
    /// load in its largest body), with their times after the load.
    cross_max: (f64, f64),
    str_min: (f64, f64),
    /// The same extrema of the moment diameters.
    cross_moment_max: (f64, f64),
    str_moment_min: (f64, f64),
    /// The largest body's cross-stream maximum over the whole run (also
    /// after shedding), and the first sample at which it was not whole.
    cross_max_all: (f64, f64),
    not_whole_at: Option<f64>,
    last_t: f64,
    /// (t − t_load, u_c) over the first t* after the load.
    early: Vec<(f64, f64)>,
}

impl DropletMonitor {
    /// For a resolved case with a `[droplet]` table.
    pub fn new(c: &Case) -> Option<Self> {
        let s = c.droplet.as_ref()?;
        let liquid = c.fluid_index(&s.liquid)?;
        let gas = c.fluid_index(&s.gas)?;
        let (fl, fg) = (&c.fluid[liquid], &c.fluid[gas]);
        let sigma = c.sigma(liquid, gas).unwrap_or(0.0);
        let numbers = Numbers::new(
            fg.density,
            fg.viscosity,
            fl.density,
            fl.viscosity,
            sigma,
            s.d0,
            s.u0,
        );
        let dim = c.case.dim;
        let ball = |d: f64| {
            if dim == 3 {
                std::f64::consts::PI * d.powi(3) / 6.0
            } else {
                std::f64::consts::PI * d * d / 4.0
            }
        };
        let mirror = c
            .symmetry_faces()
            .into_iter()
            .filter(|(_, up)| !up)
            .map(|(a, _)| (a, c.domain.lo[a]))
            .collect();
        let t_load = c.open.iter().find_map(|o| o.change_time).unwrap_or(0.0);
        Some(DropletMonitor {
            numbers,
            d0: s.d0,
            u0: s.u0,
            ppd: s.d0 / c.dx(),
            dim,
            rho_l: fl.density,
            rho_g: fg.density,
            t_load,
            v0: ball(s.d0),
            v0_inclusion: s.inclusion_diameter(dim).map_or(0.0, ball),
            liquid: liquid as u8,
            inclusion: s
                .inclusion
                .as_ref()
                .and_then(|i| c.fluid_index(&i.fluid))
                .map(|i| i as u8),
            mirror,
            dx: c.dx(),
            at_load: None,
            cross_max: (f64::NEG_INFINITY, 0.0),
            str_min: (f64::INFINITY, 0.0),
            cross_moment_max: (f64::NEG_INFINITY, 0.0),
            str_moment_min: (f64::INFINITY, 0.0),
            cross_max_all: (f64::NEG_INFINITY, 0.0),
            not_whole_at: None,
            last_t: 0.0,
            early: Vec::new(),
        })
    }

    /// Column names (after `t`).
    pub fn columns(&self) -> Vec<String> {
        let mut c: Vec<String> = COLUMNS.iter().map(|s| s.to_string()).collect();
        if self.inclusion.is_some() {
            c.extend(INCLUSION_COLUMNS.iter().map(|s| s.to_string()));
        }
        c
    }

    /// Extents of the largest connected body of the given fluids, and the
    /// number of their particles outside it.
    fn measure<const D: usize>(
        &self,
        p: &Particles<D>,
        list: &NeighborList,
        phases: &[u8],
    ) -> (Option<Extents>, usize, f64) {
        let n = p.n_owned;
        let member = main_body(p, list, phases, 1.5 * self.dx);
        let detached = (0..n)
            .filter(|&i| p.is_fluid(i) && phases.contains(&p.phase[i]) && !member[i])
            .count();
        let e = extents(
            &p.x[..n],
            &p.v[..n],
            &p.m[..n],
            &p.vol[..n],
            |i| member[i],
            self.dx,
            &self.mirror,
        );
        let omega = e.as_ref().map_or(f64::NAN, |e| {
            rotation_rate(
                &p.x[..n],
                &p.v[..n],
                &p.m[..n],
                |i| member[i],
                &e.centroid,
                &e.velocity,
            )
        });
        (e, detached, omega)
    }

    /// The row values after `t`, updating the extrema.
    pub fn row<const D: usize>(&mut self, sim: &Simulation<D>) -> Vec<f64> {
        let mut phases = vec![self.liquid];
        phases.extend(self.inclusion);
        if crate::parallel::world().is_parallel() {
            // the drop's particles of every rank, with their own
            // neighbour list (a collective call)
            let (p, search) = gather(sim, &phases);
            return self.row_of(sim, &p, &search.list, &phases);
        }
        self.row_of(sim, &sim.p, &sim.search.list, &phases)
    }

    fn row_of<const D: usize>(
        &mut self,
        sim: &Simulation<D>,
        p: &Particles<D>,
        list: &NeighborList,
        phases: &[u8],
    ) -> Vec<f64> {
        let (e, detached, omega) = self.measure(p, list, phases);
        // the load may come early (initial.load_below_ke)
        if let Some(l) = sim.load.as_ref().filter(|l| l.done) {
            self.t_load = l.time;
        }
        let tl = sim.t - self.t_load;
        let nan = f64::NAN;
        let d0 = self.d0;
        let mut r = vec![tl / self.numbers.tstar, tl / self.numbers.t_char];
        match e {
            Some(e) => {
                r.extend([
                    e.d_str / d0,
                    e.d_cross_y / d0,
                    e.d_cross_z / d0,
                    e.centroid[0] / d0,
                    e.velocity[0] / self.u0,
                    e.volume / self.v0,
                ]);
                if tl < 0.0 || (self.at_load.is_none() && tl >= 0.0) {
                    self.at_load = Some((e.d_str / e.d_cross_y, e.volume / self.v0));
                }
                // extrema only while the whole drop is in the channel (it
                // may be carried out through the outlet)
                let whole = e.volume >= 0.95 * self.v0 * self.at_load.map_or(1.0, |a| a.1);
                if tl > 0.0 {
                    if e.d_cross_y > self.cross_max_all.0 {
                        self.cross_max_all = (e.d_cross_y, tl);
                    }
                    if !whole && self.not_whole_at.is_none() {
                        self.not_whole_at = Some(tl);
                    }
                }
                if tl > 0.0 && whole {
                    if e.d_cross_y > self.cross_max.0 {
                        self.cross_max = (e.d_cross_y, tl);
                    }
                    if e.d_str < self.str_min.0 {
                        self.str_min = (e.d_str, tl);
                    }
                    let [ms, mc, _] = e.moment_diameter;
                    if mc > self.cross_moment_max.0 {
                        self.cross_moment_max = (mc, tl);
                    }
                    if ms < self.str_moment_min.0 {
                        self.str_moment_min = (ms, tl);
                    }
                    if tl <= self.numbers.tstar {
                        self.early.push((tl, e.velocity[0]));
                    }
                }
            }
            None => r.extend([nan; 6]),
        }
        self.last_t = tl;
        r.push(detached as f64);
        match e {
            Some(e) => r.extend(e.moment_diameter.map(|m| m / d0)),
            None => r.extend([nan; 3]),
        }
        if let Some(inc) = self.inclusion {
            let (ei, _, _) = self.measure(p, list, &[inc]);
            match (ei, e) {
                (Some(ei), Some(e)) => r.extend([
                    ei.d_str / d0,
                    ei.d_cross_y / d0,
                    (ei.centroid[0] - e.centroid[0]) / d0,
                    (ei.centroid[1] - e.centroid[1]) / d0,
                    ei.volume / self.v0_inclusion,
                    omega * self.numbers.tstar,
                ]),
                _ => r.extend([nan; 6]),
            }
        }
        r
    }

    /// The summary of the run so far.
    pub fn summary(&self) -> Summary {
        let n = &self.numbers;
        let hf_c = numbers::hsiang_faeth_cross_max(n.we);
        let hf_s = numbers::hsiang_faeth_str_min(n.we);
        // no sample after the load (a run that ended before it): no
        // extrema and no times, rather than ±inf next to times of 0
        let loaded = self.cross_max.0.is_finite();
        let after = |x: f64| if loaded { x } else { f64::NAN };
        let (cmax, tc) = (after(self.cross_max.0 / self.d0), after(self.cross_max.1));
        let (smin, ts) = (after(self.str_min.0 / self.d0), after(self.str_min.1));
        // least-squares slope of u_c(t) over the first t* after the load
        let k = self.early.len() as f64;
        let a = if k >= 3.0 {
            let mt = self.early.iter().map(|e| e.0).sum::<f64>() / k;
            let mu = self.early.iter().map(|e| e.1).sum::<f64>() / k;
            let cov: f64 = self.early.iter().map(|e| (e.0 - mt) * (e.1 - mu)).sum();
            let var: f64 = self.early.iter().map(|e| (e.0 - mt).powi(2)).sum();
            cov / var
        } else {
            f64::NAN
        };
        let u_rel = self.u0 - self.early.last().map_or(0.0, |e| 0.5 * e.1);
        let cd = if self.dim == 3 {
            4.0 / 3.0 * self.rho_l * self.d0 * a / (self.rho_g * u_rel * u_rel)
        } else {
            std::f64::consts::PI * self.rho_l * self.d0 * a / (2.0 * self.rho_g * u_rel * u_rel)
        };
        let (aspect, vol) = self.at_load.unwrap_or((f64::NAN, f64::NAN));
        // the fit takes the samples while the drop is whole: where it broke
        // up or the run ended inside the window, the window says so
        let broke = self.not_whole_at.map(|t| t / n.tstar);
        let ended = loaded.then_some(self.last_t / n.tstar);
        let end = [broke, ended]
            .into_iter()
            .flatten()
            .fold(EARLY_DRAG_WINDOW[1], f64::min);
        let cut = (end < EARLY_DRAG_WINDOW[1] && end > EARLY_DRAG_WINDOW[0]).then(|| {
            let why = if broke == Some(end) {
                "where less than 95 % of the drop was left in one body"
            } else {
                "where the run ended"
            };
            format!(
                "the early drag's fit ends at {end:.3} t*, {why}, not at {} t*",
                EARLY_DRAG_WINDOW[1]
            )
        });
        let window = if cut.is_some() {
            [EARLY_DRAG_WINDOW[0], end]
        } else {
            EARLY_DRAG_WINDOW
        };
        let samples: Vec<(f64, f64)> = self
            .early
            .iter()
            .map(|&(t, u)| (t / n.tstar, u / self.u0))
            .filter(|&(t, _)| t >= window[0] - 1e-9 && t <= window[1] + 1e-9)
            .collect();
        let shape = if self.dim == 3 {
            4.0 / 3.0
        } else {
            std::f64::consts::FRAC_PI_2
        };
        let cd_early = early_drag(&samples, shape * (self.rho_l / self.rho_g).sqrt());
        Summary {
            dim: self.dim,
            we: n.we,
            oh: n.oh,
            re: n.re,
            tstar_s: n.tstar,
            t_char_s: n.t_char,
            d0_m: self.d0,
            u0_m_per_s: self.u0,
            particles_per_diameter: self.ppd,
            load_time_s: self.t_load,
            aspect_ratio_at_load: aspect,
            volume_ratio_at_load: vol,
            d_cross_max_over_d0: cmax,
            t_cross_max_over_tstar: tc / n.tstar,
            t_cross_max_over_t_char: tc / n.t_char,
            d_str_min_over_d0: smin,
            t_str_min_over_tstar: ts / n.tstar,
            t_str_min_over_t_char: ts / n.t_char,
            d_cross_moment_max_over_d0: after(self.cross_moment_max.0 / self.d0),
            t_cross_moment_max_over_tstar: after(self.cross_moment_max.1 / n.tstar),
            d_str_moment_min_over_d0: after(self.str_moment_min.0 / self.d0),
            t_str_moment_min_over_tstar: after(self.str_moment_min.1 / n.tstar),
            d_cross_max_overall_over_d0: after(self.cross_max_all.0 / self.d0),
            t_cross_max_overall_over_tstar: after(self.cross_max_all.1 / n.tstar),
            t_first_not_whole_over_tstar: self.not_whole_at.map_or(f64::NAN, |t| t / n.tstar),
            hsiang_faeth_d_cross_max_over_d0: hf_c,
            hsiang_faeth_d_str_min_over_d0: hf_s,
            deviation_d_cross_max: cmax / hf_c - 1.0,
            deviation_d_str_min: smin / hf_s - 1.0,
            drag_coefficient: cd,
            drag_coefficient_early: cd_early,
            early_drag_window_tstar: window,
            cross_max_is_interior: loaded && tc < self.last_t * 0.98,
            note: if !loaded {
                "the run ended before the load: no extrema, times or drag".into()
            } else {
                let dim2 = (self.dim == 2).then(|| "2D: a planar drop is a liquid cylinder; Hsiang & Faeth (11) is a 3D law and is given for reference only".to_string());
                [dim2, cut]
                    .into_iter()
                    .flatten()
                    .collect::<Vec<_>>()
                    .join("; ")
            },
        }
    }
}

impl DropletMonitor {
    /// Writes what the monitor has gathered so far (extrema, the state at
    /// the load and the early velocities).
    pub fn save_state(&self, e: &mut crate::checkpoint::Encoder) {
        e.tag("droplet");
        e.f64(self.t_load);
        e.opt_f64(self.at_load.map(|a| a.0));
        e.f64(self.at_load.map_or(0.0, |a| a.1));
        e.f64(self.cross_max.0);
        e.f64(self.cross_max.1);
        e.f64(self.str_min.0);
        e.f64(self.str_min.1);
        e.f64(self.last_t);
        let (a, b): (Vec<f64>, Vec<f64>) = self.early.iter().copied().unzip();
        e.f64s(&a);
        e.f64s(&b);
        e.tag("droplet-overall");
        e.f64(self.cross_max_all.0);
        e.f64(self.cross_max_all.1);
        e.opt_f64(self.not_whole_at);
        e.tag("droplet-moments");
        e.f64(self.cross_moment_max.0);
        e.f64(self.cross_moment_max.1);
        e.f64(self.str_moment_min.0);
        e.f64(self.str_moment_min.1);
    }

    /// Reads what [`save_state`](Self::save_state) wrote.
    pub fn load_state(
        &mut self,
        d: &mut crate::checkpoint::Decoder,
    ) -> Result<(), crate::checkpoint::CheckpointError> {
        d.tag("droplet")?;
        self.t_load = d.f64()?;
        let a0 = d.opt_f64()?;
        let a1 = d.f64()?;
        self.at_load = a0.map(|a| (a, a1));
        self.cross_max = (d.f64()?, d.f64()?);
        self.str_min = (d.f64()?, d.f64()?);
        self.last_t = d.f64()?;
        let a = d.f64s()?;
        let b = d.f64s()?;
        if a.len() != b.len() {
            return Err(crate::checkpoint::CheckpointError::Payload(
                "the early-velocity series".into(),
            ));
        }
        self.early = a.into_iter().zip(b).collect();
        // checkpoints before stop 19 end here: the overall maximum then
        // starts from the one while whole
        if d.is_done() {
            self.cross_max_all = self.cross_max;
            self.not_whole_at = None;
        } else {
            d.tag("droplet-overall")?;
            self.cross_max_all = (d.f64()?, d.f64()?);
            self.not_whole_at = d.opt_f64()?;
        }
        // checkpoints before stop 36 end here: the moments' extrema then
        // start at the resume
        if !d.is_done() {
            d.tag("droplet-moments")?;
            self.cross_moment_max = (d.f64()?, d.f64()?);
            self.str_moment_min = (d.f64()?, d.f64()?);
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The early drag's fit window ends where the drop stopped being
    /// whole, or where the run ended, inside 0.1–0.5 t*, and the note says
    /// so; a drop whole past 0.5 t* keeps the whole window. The samples:
    /// u_c / u0 = 0.1 t/t* while whole, so `Cd = (4/3) √(ρl/ρg) 0.1 /
    /// (1 − ū)²` with ū the window's mean.
    #[test]
    fn early_drag_window_ends_where_the_drop_broke_or_the_run_ended() {
        let case = Case::parse(
            include_str!("../../cases/default.toml"),
            "default.toml",
            &["case.dim=3".into()],
        )
        .unwrap()
        .resolve();
        let base = DropletMonitor::new(&case).unwrap();
        let ts = base.numbers.tstar;
        let with = |broke: Option<f64>, last: f64| {
            let mut m = base.clone();
            m.cross_max = (1.2 * m.d0, 0.2 * ts);
            m.str_min = (0.8 * m.d0, 0.2 * ts);
            m.not_whole_at = broke.map(|t| t * ts);
            m.last_t = last * ts;
            let whole_to = broke.unwrap_or(last);
            m.early = (0..=100)
                .map(|k| 0.01 * k as f64)
                .filter(|&t| t < whole_to && t <= last)
                .map(|t| (t * ts, 0.1 * t * m.u0))
                .collect();
            m.summary()
        };
        let cd = |a: f64, b: f64| {
            let mean = 0.1 * 0.5 * (a + b);
            4.0 / 3.0 * (base.rho_l / base.rho_g).sqrt() * 0.1 / (1.0 - mean).powi(2)
        };
        let whole = with(None, 0.8);
        assert_eq!(whole.early_drag_window_tstar, [0.1, 0.5]);
        assert!(!whole.note.contains("fit ends"), "{}", whole.note);
        assert!((whole.drag_coefficient_early / cd(0.1, 0.5) - 1.0).abs() < 1e-9);
        let broke = with(Some(0.3), 0.8);
        assert_eq!(broke.early_drag_window_tstar, [0.1, 0.3]);
        assert!(
            broke
                .note
                .contains("ends at 0.300 t*, where less than 95 %"),
            "{}",
            broke.note
        );
        // the samples before 0.3 t*: 0.10 … 0.29
        assert!((broke.drag_coefficient_early / cd(0.1, 0.29) - 1.0).abs() < 1e-9);
        let ended = with(None, 0.4);
        assert_eq!(ended.early_drag_window_tstar, [0.1, 0.4]);
        assert!(ended.note.contains("where the run ended"), "{}", ended.note);
    }

    /// A lattice disc of diameter n dx measures n dx across: the
    /// particle-size correction.
    #[test]
    fn lattice_disc_measures_its_diameter() {
        let (n, dx) = (16, 0.1);
        let r = 0.5 * n as f64 * dx;
        let mut x = Vec::new();
        for i in 0..n {
            for j in 0..n {
                let p = [(i as f64 + 0.5) * dx - r, (j as f64 + 0.5) * dx - r];
                if p[0] * p[0] + p[1] * p[1] < r * r {
                    x.push(p);
                }
            }
        }
        let k = x.len();
        let e = extents(
            &x,
            &vec![[0.0; 2]; k],
            &vec![1.0; k],
            &vec![dx * dx; k],
            |_| true,
            dx,
            &[],
        )
        .unwrap();
        assert!((e.d_str - 2.0 * r).abs() < 1e-12, "{}", e.d_str);
        assert!((e.d_cross_y - 2.0 * r).abs() < 1e-12);
        assert!(e.d_cross_z.is_nan());
        assert!(e.centroid[0].abs() < 1e-12 && e.centroid[1].abs() < 1e-12);
        // the volume is the sum of the particle volumes
        assert!((e.volume - k as f64 * dx * dx).abs() < 1e-12);
        assert_eq!(e.count, k);
        // the disc's moment diameters (⟨x²⟩ = r²/4) are its diameter, to
        // the staircase: this one of 16 cells across has 3.4 % more area
        // than the disc (+1.9 %)
        for d in &e.moment_diameter[..2] {
            assert!((d / (2.0 * r) - 1.0).abs() < 2.5e-2, "{d}");
        }
        assert!(e.moment_diameter[2].is_nan());
    }

    /// A box of particles 3 × 5 × 2 cells, and its upper half with a
    /// symmetry plane: the same extents and volume.
    #[test]
    fn box_extents_and_mirror() {
        let dx = 0.5;
        let mut x = Vec::new();
        for i in 0..3 {
            for j in 0..5 {
                for k in 0..2 {
                    x.push([
                        (i as f64 + 0.5) * dx,
                        (j as f64 + 0.5) * dx,
                        (k as f64 + 0.5) * dx - 0.5,
                    ]);
                }
            }
        }
        let n = x.len();
        let v: Vec<[f64; 3]> = (0..n).map(|i| [1.0, 0.0, x[i][2]]).collect();
        let e = extents(&x, &v, &vec![2.0; n], &vec![0.125; n], |_| true, dx, &[]).unwrap();
        assert_eq!((e.d_str, e.d_cross_y, e.d_cross_z), (1.5, 2.5, 1.0));
        assert_eq!(e.count, 30);
        assert!((e.volume - 3.75).abs() < 1e-12);
        assert!((e.velocity[0] - 1.0).abs() < 1e-12);
        // only z > 0, mirrored at z = 0
        let m = extents(
            &x,
            &v,
            &vec![2.0; n],
            &vec![0.125; n],
            |i| x[i][2] > 0.0,
            dx,
            &[(2, 0.0)],
        )
        .unwrap();
        assert_eq!((m.d_str, m.d_cross_y, m.d_cross_z), (1.5, 2.5, 1.0));
        assert!((m.volume - 3.75).abs() < 1e-12);
        assert_eq!(m.centroid[2], 0.0);
        assert_eq!(m.velocity[2], 0.0);
    }

    /// A lattice ellipsoid with semi-axes (0.6, 0.4, 0.3), 20 to 40 cells
    /// across: its moment diameters are its axes (the uniform ellipsoid's
    /// ⟨x²⟩ = a²/5) to 0.5 %, whole and as the quarter above two symmetry
    /// planes; a stray particle 0.9 beyond the surface moves the extent by
    /// 0.9 and the moment diameter by its volume share only (< 0.3 %).
    #[test]
    fn lattice_ellipsoid_measures_its_axes_by_its_moments() {
        let (dx, a) = (0.02f64, [0.6f64, 0.4, 0.3]);
        let n: [i32; 3] = a.map(|s| (s / dx).round() as i32);
        let mut x = Vec::new();
        for i in -n[0]..n[0] {
            for j in -n[1]..n[1] {
                for k in -n[2]..n[2] {
                    let p = [i, j, k].map(|c| (c as f64 + 0.5) * dx);
                    let q: f64 = (0..3).map(|d| (p[d] / a[d]).powi(2)).sum();
                    if q < 1.0 {
                        x.push(p);
                    }
                }
            }
        }
        let k = x.len();
        let (v, m, vol) = (vec![[0.0; 3]; k], vec![1.0; k], vec![dx.powi(3); k]);
        let whole = extents(&x, &v, &m, &vol, |_| true, dx, &[]).unwrap();
        let quarter = extents(
            &x,
            &v,
            &m,
            &vol,
            |i| x[i][1] > 0.0 && x[i][2] > 0.0,
            dx,
            &[(1, 0.0), (2, 0.0)],
        )
        .unwrap();
        for e in [whole, quarter] {
            for d in 0..3 {
                let err = e.moment_diameter[d] / (2.0 * a[d]) - 1.0;
                assert!(err.abs() < 5e-3, "axis {d}: {:?}", e.moment_diameter);
            }
        }
        for d in 0..3 {
            assert!((whole.moment_diameter[d] - quarter.moment_diameter[d]).abs() < 1e-12);
        }
        // one stray particle 0.9 beyond the x-end
        let mut xs = x.clone();
        xs.push([a[0] + 0.9, 0.0, 0.0]);
        let k = xs.len();
        let (v, m, vol) = (vec![[0.0; 3]; k], vec![1.0; k], vec![dx.powi(3); k]);
        let s = extents(&xs, &v, &m, &vol, |_| true, dx, &[]).unwrap();
        assert!((s.d_str - whole.d_str - 0.9).abs() < dx);
        let moved = s.moment_diameter[0] / whole.moment_diameter[0] - 1.0;
        assert!(moved > 0.0 && moved < 3e-3, "{moved}");
    }

    #[test]
    fn rigid_rotation_rate_is_recovered() {
        // a translating disc of points rotating rigidly at ω = 3 about (1, 2)
        let (c, u, w) = ([1.0, 2.0, 0.0], [0.5, -0.2, 0.0], 3.0);
        let mut x = Vec::new();
        let mut v = Vec::new();
        for i in -5..=5 {
            for j in -5..=5 {
                let (rx, ry) = (0.1 * i as f64, 0.1 * j as f64);
                x.push([c[0] + rx, c[1] + ry]);
                v.push([u[0] - w * ry, u[1] + w * rx]);
            }
        }
        let m = vec![1.0; x.len()];
        let got = rotation_rate(&x, &v, &m, |_| true, &c, &u);
        assert!((got - w).abs() < 1e-12, "{got}");
    }
}
