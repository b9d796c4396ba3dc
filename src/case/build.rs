//! Builds the initial particle set, the physics model and the simulation
//! from a validated [`Resolved`] case (the defaults are chosen there).
//!
//! Particles start on a regular lattice (spacing dx, cell-centred, the
//! spacing stretched by less than half a cell per axis so that periodic
//! boxes tile exactly). Each lattice point takes the fluid of the last
//! region containing it, else the background fluid; its mass is
//! `ρ / Σ_j W_ij` so that it starts exactly at the density ρ of its
//! initial pressure: nominal, plus the Laplace pressure `σ (d−1)/R` of
//! every sphere it sits in (without it a drop starts out of equilibrium
//! and keeps breathing acoustically at ±20 % of the jump), or the
//! Taylor–Green pressure.

use super::{Case, CaseError, Resolved, Shape, VelocityField};
use crate::boundary::{OpenBoundaries, OpenKind, OpenSpec, WallGeometry, WallSpec, Walls};
use crate::integrate::DtControl;
use crate::kernel::Kernel;
use crate::neighbors::{Domain, NeighborSearch};
use crate::particles::{BUFFER0, FLUID, MAX_PHASES, Particles};
use crate::physics::{Model, Tait};
use crate::sim::Simulation;

/// Legendre polynomial P_n(x).
fn legendre(n: u32, x: f64) -> f64 {
    let (mut p0, mut p1) = (1.0, x);
    if n == 0 {
        return 1.0;
    }
    for k in 1..n {
        let k = k as f64;
        let p2 = ((2.0 * k + 1.0) * x * p1 - k * p0) / (k + 1.0);
        p0 = p1;
        p1 = p2;
    }
    p1
}

/// Whether point `x` lies in `shape`.
pub fn inside(shape: &Shape, x: &[f64]) -> bool {
    match shape {
        Shape::Sphere {
            center,
            radius,
            mode,
            amplitude,
        } => {
            let d: Vec<f64> = x.iter().zip(center).map(|(a, b)| a - b).collect();
            let r = d.iter().map(|v| v * v).sum::<f64>().sqrt();
            let rs = if *mode == 0 || *amplitude == 0.0 || r == 0.0 {
                *radius
            } else if x.len() == 2 {
                let th = d[1].atan2(d[0]);
                radius * (1.0 + amplitude * (*mode as f64 * th).cos())
            } else {
                radius * (1.0 + amplitude * legendre(*mode, d[0] / r))
            };
            r < rs
        }
        Shape::Box { lo, hi } => x.iter().enumerate().all(|(k, v)| *v >= lo[k] && *v < hi[k]),
    }
}

/// The model (fluids, σ, kernel, numerics) of a resolved case.
pub fn model(r: &Resolved) -> Model {
    let n = &r.numerics;
    let c: &Case = r;
    let dx = c.dx();
    let h = n.h_over_dx * dx;
    let kernel = Kernel::new(n.kernel, h, c.case.dim);
    let eos = c
        .fluid
        .iter()
        .zip(&r.fluids)
        .map(|(f, law)| Tait::new(f.density, law.sound_speed, law.gamma))
        .collect();
    let mu = c.fluid.iter().map(|f| f.viscosity).collect();
    let mut sigma = [[0.0; MAX_PHASES]; MAX_PHASES];
    let nf = c.fluid.len();
    for a in 0..nf {
        for b in 0..nf {
            if a != b {
                sigma[a][b] = c.sigma(a, b).unwrap_or(0.0);
            }
        }
    }
    let phase_sigma = phase_sigma(r, &sigma);
    Model {
        levels: crate::physics::levels::Levels::new(
            &kernel,
            c.refinement.as_ref().map_or(1, |r| r.levels),
            h / dx,
        ),
        kernel,
        eos,
        mu,
        surface_tension: sigma.iter().flatten().any(|s| *s > 0.0),
        sigma,
        p_background: n.background_pressure,
        continuity: n.density.continuity().then(|| {
            // continuity-gas: (4) in every fluid but the gas
            let mixed = n.density == crate::physics::DensityForm::ContinuityGas;
            crate::physics::density::Continuity {
                delta: n.density_diffusion,
                summed: std::array::from_fn(|k| mixed && k != r.gas),
                interface_corrected: n.interface_diffusion,
                // B = Σ W V0 on the lattice, V0 = dx^D (a continued fluid's)
                interface_relaxation: Some(n.interface_relaxation).filter(|&k| k > 0.0).map(|k| {
                    let v_lat = match c.case.dim {
                        2 => lattice_volume::<2>(&kernel, &[dx; 2]),
                        _ => lattice_volume::<3>(&kernel, &[dx; 3]),
                    };
                    (k, dx.powi(c.case.dim as i32) / v_lat)
                }),
            }
        }),
        eta2: 0.01 * dx * dx,
        visc_mean: n.viscosity_mean,
        body_force: n.body_force,
        shifting: n.shifting,
        interface_shifting: n.interface_shifting,
        partition: n.interface_density == crate::physics::density::InterfaceDensity::Partition,
        rigid: std::array::from_fn(|k| c.fluid.get(k).is_some_and(|f| f.rigid == Some(true))),
        walls: Vec::new(),
        wall_r0: n.wall_repulsion_distance * dx,
        wall_strength: n.wall_repulsion_strength,
        wetting: wetting(c),
        wetting_band: dx,
        contact_line: Box::new(contact_line(r, &sigma, phase_sigma.is_some())),
        phase_sigma,
        csf_balance: {
            let on = n.csf_balance && c.fluid.len() == 2;
            let sym = c.symmetry_faces();
            std::array::from_fn(|k| on && k < c.case.dim && !sym.iter().any(|&(a, _)| a == k))
        },
        plane_table: crate::kernel::plane_fraction_table(&kernel, 256),
        distance_correction: n.curvature_distance_correction,
        pressure_form: n.pressure_form,
    }
}

/// Per-fluid tensions σ_a = (σ_ab + σ_ac − σ_bc)/2 of three fluids with
/// all pair tensions set (σ_ab = σ_a + σ_b); None otherwise or when
/// `numerics.surface_form = "pairwise"`. One of them is negative when a
/// fluid spreads (no Neumann triangle).
fn phase_sigma(c: &Resolved, sigma: &[[f64; MAX_PHASES]; MAX_PHASES]) -> Option<[f64; MAX_PHASES]> {
    let pairwise = c.numerics.surface_form == crate::physics::surface::SurfaceForm::Pairwise;
    if c.fluid.len() != 3 || pairwise {
        return None;
    }
    if !(sigma[0][1] > 0.0 && sigma[0][2] > 0.0 && sigma[1][2] > 0.0) {
        return None;
    }
    let mut s = [0.0; MAX_PHASES];
    s[0] = 0.5 * (sigma[0][1] + sigma[0][2] - sigma[1][2]);
    s[1] = 0.5 * (sigma[0][1] + sigma[1][2] - sigma[0][2]);
    s[2] = 0.5 * (sigma[0][2] + sigma[1][2] - sigma[0][1]);
    Some(s)
}

/// The Neumann angles of every triple of distinct fluids with all three
/// tensions set (NaN elsewhere, or everywhere when the correction is off;
/// with `per_fluid`, NaN also for a triple without a Neumann triangle).
fn contact_line(
    c: &Resolved,
    sigma: &[[f64; MAX_PHASES]; MAX_PHASES],
    per_fluid: bool,
) -> [[[f64; MAX_PHASES]; MAX_PHASES]; MAX_PHASES] {
    let mut t = [[[f64::NAN; MAX_PHASES]; MAX_PHASES]; MAX_PHASES];
    if !c.numerics.contact_line {
        return t;
    }
    // in the per-fluid form a spreading triple (no triangle) gets no
    // correction: the negative tension of the spreading fluid drives its
    // film, and imposing the limiting angles stalls it (surface.rs docs)
    let nf = c.fluid.len();
    for a in 0..nf {
        for b in 0..nf {
            for d in 0..nf {
                let set = sigma[a][b] > 0.0 && sigma[a][d] > 0.0 && sigma[b][d] > 0.0;
                if a != b && a != d && b != d && set {
                    let ang = crate::physics::neumann::neumann_angles(
                        sigma[a][b],
                        sigma[a][d],
                        sigma[b][d],
                    );
                    if per_fluid && ang.spreading.is_some() {
                        continue;
                    }
                    t[a][b][d] = ang.theta[0];
                }
            }
        }
    }
    t
}

/// Static contact angles per wall and ordered pair of fluids [rad] (NaN:
/// none), or empty when no wall has any.
pub fn wetting(c: &Case) -> Vec<[[f64; MAX_PHASES]; MAX_PHASES]> {
    if c.wall
        .iter()
        .all(|w| w.contact_angle.as_ref().is_none_or(|m| m.is_empty()))
    {
        return Vec::new();
    }
    c.wall
        .iter()
        .map(|w| {
            let mut t = [[f64::NAN; MAX_PHASES]; MAX_PHASES];
            for (key, deg) in w.contact_angle.iter().flatten() {
                let mut it = key.split('-').map(|n| c.fluid_index(n));
                if let (Some(Some(a)), Some(Some(b))) = (it.next(), it.next()) {
                    t[a][b] = deg.to_radians();
                    t[b][a] = std::f64::consts::PI - deg.to_radians();
                }
            }
            t
        })
        .collect()
}

/// The walls of a resolved case.
pub fn walls<const D: usize>(c: &Resolved) -> Walls<D> {
    let arr = |v: &Option<Vec<f64>>| -> [f64; D] {
        std::array::from_fn(|k| v.as_ref().map_or(0.0, |v| v[k]))
    };
    let specs = c
        .wall
        .iter()
        .enumerate()
        .map(|(i, w)| {
            let geometry = match w.face() {
                Some((axis, upper)) => WallGeometry::Face {
                    axis,
                    upper,
                    pos: if upper {
                        c.domain.hi[axis]
                    } else {
                        c.domain.lo[axis]
                    },
                },
                None => match (&w.center, w.radius) {
                    (Some(_), Some(radius)) => WallGeometry::Ball {
                        center: arr(&w.center),
                        radius,
                    },
                    _ => WallGeometry::Box {
                        lo: arr(&w.lo),
                        hi: arr(&w.hi),
                    },
                },
            };
            WallSpec {
                name: c.walls[i].name.clone(),
                geometry,
                velocity: arr(&w.velocity),
                change: w.change_time.map(|t| (t, arr(&w.change_velocity))),
                slip: c.walls[i].slip,
            }
        })
        .collect();
    Walls { specs }
}

/// The open boundaries of a resolved case.
pub fn open_boundaries<const D: usize>(c: &Resolved, model: &Model) -> Vec<OpenSpec<D>> {
    let dx = c.dx();
    let lo: [f64; D] = std::array::from_fn(|k| c.domain.lo[k]);
    let hi: [f64; D] = std::array::from_fn(|k| c.domain.hi[k]);
    let counts: [usize; D] =
        std::array::from_fn(|k| (((hi[k] - lo[k]) / dx).round() as usize).max(1));
    // with levels an open face lies in the coarsest level (refinement.rs):
    // its lattice, kernel and particles
    let top = model.levels.count - 1;
    let scale = model.levels.scale[top];
    let counts: [usize; D] = std::array::from_fn(|k| (counts[k] as f64 / scale).round() as usize);
    let spacing: [f64; D] = std::array::from_fn(|k| (hi[k] - lo[k]) / counts[k] as f64);
    let kernel = model.levels.pair(scale, scale);
    // the lattice volume of a continuity density, or that of the sum (4)
    let v_lat = |fluid: usize| {
        if model.continued(fluid as u8) {
            spacing.iter().product()
        } else {
            lattice_volume(&kernel, &spacing)
        }
    };
    let arr = |v: &Option<Vec<f64>>| -> [f64; D] {
        std::array::from_fn(|k| v.as_ref().map_or(0.0, |v| v[k]))
    };
    c.open
        .iter()
        .zip(&c.opens)
        .map(|(o, od)| {
            let (axis, upper) = super::parse_face(&o.face).unwrap_or((0, false));
            let layers = (kernel.support / spacing[axis] - 1e-9).ceil().max(1.0) + 1.0;
            let fluid = od.fluid;
            let mut marker_n = counts;
            marker_n[axis] = 1;
            OpenSpec {
                name: od.name.clone(),
                kind: match o.kind {
                    super::OpenCaseKind::Inlet => OpenKind::Inlet,
                    super::OpenCaseKind::Outlet => OpenKind::Outlet,
                },
                axis,
                upper,
                plane: if upper { hi[axis] } else { lo[axis] },
                depth: layers * spacing[axis],
                fluid: fluid as u8,
                velocity: std::array::from_fn(|k| od.velocity[k]),
                change: o.change_time.map(|t| (t, arr(&o.change_velocity))),
                ramp: o.ramp_time.unwrap_or(0.0),
                profile: if o.profile == Some(super::OpenProfile::Parabolic) {
                    let periodic = c.periodic();
                    (0..D)
                        .filter(|&k| k != axis && !periodic[k])
                        .map(|k| (k, lo[k], hi[k]))
                        .collect()
                } else {
                    Vec::new()
                },
                pressure: model.p_background + od.pressure,
                mass: model.eos[fluid].rho0 * v_lat(fluid),
                marker_lo: lo,
                marker_dx: spacing,
                marker_n,
                level: top as u8,
                h_scale: scale,
            }
        })
        .collect()
}

/// `1 / Σ_j W_ij` of a particle in a full lattice of the given spacing.
pub fn lattice_volume<const D: usize>(kernel: &Kernel, spacing: &[f64; D]) -> f64 {
    let m: [i64; D] = std::array::from_fn(|k| (kernel.support / spacing[k]).ceil() as i64);
    let mut s = 0.0;
    let mut idx = [0i64; D];
    for k in 0..D {
        idx[k] = -m[k];
    }
    loop {
        let r2: f64 = (0..D).map(|k| (idx[k] as f64 * spacing[k]).powi(2)).sum();
        s += kernel.w(r2.sqrt());
        let mut k = 0;
        while k < D {
            idx[k] += 1;
            if idx[k] <= m[k] {
                break;
            }
            idx[k] = -m[k];
            k += 1;
        }
        if k == D {
            break;
        }
    }
    1.0 / s
}

/// The initial particles of a resolved case (fluid and wall particles).
/// `model` supplies the kernel and the equations of state (for initial
/// pressure fields).
pub fn particles<const D: usize>(r: &Resolved, model: &Model) -> (Particles<D>, Domain<D>) {
    let c: &Case = r;
    let dx = c.dx();
    let lo: [f64; D] = std::array::from_fn(|k| c.domain.lo[k]);
    let hi: [f64; D] = std::array::from_fn(|k| c.domain.hi[k]);
    let per = c.periodic();
    let periodic: [bool; D] = std::array::from_fn(|k| per[k]);
    let refine = c.refinement.as_ref().map(|r| r.refiner::<D>(c));
    let mut p = Particles::new(
        c.fluid.len(),
        Vec::new(),
        Vec::new(),
        Vec::new(),
        Vec::new(),
        Vec::new(),
    );
    let lx = hi[0] - lo[0];
    let mut next_id = 0u32;
    for level in 0..model.levels.count {
        // the level's lattice (one level: the case's), see physics::levels
        let scale = model.levels.scale[level];
        let kernel = &model.levels.pair(scale, scale);
        let counts: [usize; D] =
            std::array::from_fn(|k| (((hi[k] - lo[k]) / (dx * scale)).round() as usize).max(1));
        let spacing: [f64; D] = std::array::from_fn(|k| (hi[k] - lo[k]) / counts[k] as f64);
        let dv: f64 = spacing.iter().product();
        let walls = walls::<D>(r);
        // layers of wall particles behind each face wall, deep enough for
        // the largest h of the level's particles: 2^(l+1) in the ramp at
        // the edge of its region where a coarser level follows
        // (refine::Refiner::h_factor), where a region meets a wall
        let s_max = if level + 1 < model.levels.count {
            2.0 * scale
        } else {
            scale
        };
        let support = model.levels.pair(s_max, s_max).support;
        let layers: [usize; D] =
            std::array::from_fn(|k| (support / spacing[k] - 1e-9).ceil().max(1.0) as usize);
        let mut face_wall = [[None; 2]; D];
        for (w, s) in walls.specs.iter().enumerate() {
            if let WallGeometry::Face { axis, upper, .. } = s.geometry {
                face_wall[axis][upper as usize] = Some(w);
            }
        }
        let mut face_open = [[None; 2]; D];
        for (b, o) in c.open.iter().enumerate() {
            if let Some((axis, upper)) = super::parse_face(&o.face) {
                face_open[axis][upper as usize] = Some(b);
            }
        }
        // behind a face: a wall, an open boundary's buffer zone (one layer
        // deeper, see boundary::open), or nothing; walls continue alongside
        // the buffer zones
        let ext = |k: usize, side: usize| {
            if face_wall[k][side].is_some() {
                layers[k]
            } else if face_open[k][side].is_some() {
                layers[k] + 1
            } else {
                0
            }
        };
        let ext_lo: [usize; D] = std::array::from_fn(|k| ext(k, 0));
        let ext_hi: [usize; D] = std::array::from_fn(|k| ext(k, 1));
        let counts_ext: [usize; D] = std::array::from_fn(|k| counts[k] + ext_lo[k] + ext_hi[k]);
        let shapes: Vec<(usize, Shape, Option<Vec<f64>>)> = c
            .region
            .iter()
            .map(|r| {
                (
                    c.fluid_index(&r.fluid).unwrap_or(0),
                    r.shape(),
                    r.velocity.clone(),
                )
            })
            .collect();
        let bg = r.gas;
        let u0: Vec<f64> = r.initial_velocity.clone();
        let total: usize = counts_ext.iter().product();
        // exact-volume spheres: the lattice points (linear index) nearest the
        // centre, as many as fill the sphere's volume (halved by each symmetry
        // plane through the centre)
        let position_of = |lin: usize| -> Option<[f64; D]> {
            let mut rem = lin;
            let mut pos = [0.0; D];
            let mut inside_dom = true;
            for k in (0..D).rev() {
                let ik = (rem % counts_ext[k]) as i64 - ext_lo[k] as i64;
                rem /= counts_ext[k];
                pos[k] = lo[k] + (ik as f64 + 0.5) * spacing[k];
                inside_dom &= ik >= 0 && ik < counts[k] as i64;
            }
            inside_dom.then_some(pos)
        };
        let exact: Vec<Option<Vec<usize>>> = c
            .region
            .iter()
            .zip(&shapes)
            .map(|(r, (_, s, _))| {
                let Shape::Sphere {
                    center,
                    radius,
                    mode,
                    ..
                } = s
                else {
                    return None;
                };
                // with levels on the finest lattice, where every fluid but
                // the gas lies (refine::Refiner::fine_margin; checked after
                // the build)
                if !r.exact_volume.unwrap_or(false) || *mode != 0 || level > 0 {
                    return None;
                }
                let mut frac = 1.0;
                for k in 0..D {
                    for b in [lo[k], hi[k]] {
                        if (b - center[k]).abs() < 1e-9 * radius {
                            frac *= 0.5;
                        } else if (b - center[k]).abs() < *radius {
                            return None; // cut by the domain otherwise: no exact volume
                        }
                    }
                }
                let vol = if D == 3 {
                    4.0 / 3.0 * std::f64::consts::PI * radius.powi(3)
                } else {
                    std::f64::consts::PI * radius * radius
                };
                let n_target = (frac * vol / dv).round() as usize;
                let reach = (radius + 2.0 * spacing.iter().copied().fold(0.0, f64::max)).powi(2);
                let mut cand: Vec<(f64, usize)> = (0..total)
                    .filter_map(|lin| {
                        let p = position_of(lin)?;
                        let d2: f64 = (0..D).map(|k| (p[k] - center[k]).powi(2)).sum();
                        (d2 < reach).then_some((d2, lin))
                    })
                    .collect();
                cand.sort_by(|a, b| a.partial_cmp(b).unwrap_or(std::cmp::Ordering::Equal));
                let mut chosen: Vec<usize> = cand.iter().take(n_target).map(|c| c.1).collect();
                chosen.sort_unstable();
                Some(chosen)
            })
            .collect();
        let eos = &model.eos;
        // hydrostatic pressure: height s = x·e against g, from the domain's top
        let g: [f64; D] = std::array::from_fn(|k| model.body_force[k]);
        let gmag = crate::vector::norm2(&g).sqrt();
        let hydro = r.hydrostatic && gmag > 0.0;
        let up: [f64; D] = std::array::from_fn(|k| if gmag > 0.0 { -g[k] / gmag } else { 0.0 });
        let s_top: f64 = (0..D)
            .map(|k| {
                if up[k] > 0.0 {
                    up[k] * hi[k]
                } else {
                    up[k] * lo[k]
                }
            })
            .sum();
        let v_lat = lattice_volume(kernel, &spacing);
        for lin in 0..total {
            let mut rem = lin;
            let mut pos = [0.0; D];
            // the face wall this lattice point is deepest behind, if any, else
            // the open boundary
            let mut behind: Option<(usize, i64)> = None;
            let mut behind_open: Option<(usize, i64)> = None;
            for k in (0..D).rev() {
                let ik = (rem % counts_ext[k]) as i64 - ext_lo[k] as i64;
                rem /= counts_ext[k];
                pos[k] = lo[k] + (ik as f64 + 0.5) * spacing[k];
                let depth = if ik < 0 {
                    -ik
                } else {
                    ik - counts[k] as i64 + 1
                };
                if depth > 0 {
                    let side = (ik >= 0) as usize;
                    if let Some(w) = face_wall[k][side] {
                        if behind.is_none_or(|(_, d)| depth >= d) {
                            behind = Some((w, depth));
                        }
                    } else if let Some(b) = face_open[k][side]
                        && behind_open.is_none_or(|(_, d)| depth >= d)
                    {
                        behind_open = Some((b, depth));
                    }
                }
            }
            if let Some(r) = &refine
                && r.level_at(&pos, 0.0) as usize != level
            {
                continue;
            }
            if behind.is_none()
                && let Some((b, _)) = behind_open
            {
                let o = &c.open[b];
                let (fluid, vel) = match o.kind {
                    super::OpenCaseKind::Inlet => (r.opens[b].fluid, r.opens[b].velocity.clone()),
                    super::OpenCaseKind::Outlet => (bg, u0.clone()),
                };
                let r0 = eos[fluid].rho0;
                let vv: [f64; D] = std::array::from_fn(|k| vel[k]);
                p.push_owned(
                    pos,
                    vv,
                    r0 * v_lat,
                    r0,
                    fluid as u8,
                    BUFFER0 + b as u8,
                    next_id,
                );
                next_id += 1;
                continue;
            }
            let wall_of = behind
                .map(|(w, _)| w)
                .or_else(|| walls.specs.iter().position(|s| s.geometry.contains(&pos)));
            if let Some(w) = wall_of {
                let g = &walls.specs[w].geometry;
                // of an obstacle only the shell within one support of its surface
                if g.is_obstacle() && g.depth(&pos) > support {
                    continue;
                }
                let r0 = eos[bg].rho0;
                let vw = walls.specs[w].velocity_at(0.0);
                p.push_owned(pos, vw, r0 * v_lat, r0, bg as u8, w as u8 + 1, next_id);
                next_id += 1;
                continue;
            }
            let mut fluid = bg;
            let mut vel: Vec<f64> = u0.clone();
            // Laplace pressure of the spheres containing the point
            let mut p_lap = 0.0;
            for ((f, s, rv), ex) in shapes.iter().zip(&exact) {
                let is_in = match ex {
                    Some(set) => set.binary_search(&lin).is_ok(),
                    None => inside(s, &pos),
                };
                if is_in {
                    if let Shape::Sphere { radius, .. } = s
                        && *f != fluid
                    {
                        p_lap += c.sigma(fluid, *f).unwrap_or(0.0) * (D as f64 - 1.0) / radius;
                    }
                    fluid = *f;
                    vel = rv.clone().unwrap_or_else(|| u0.clone());
                }
            }
            if hydro {
                let s_here: f64 = (0..D).map(|k| up[k] * pos[k]).sum();
                p_lap += eos[fluid].rho0 * gmag * (s_top - s_here);
            }
            let mut vv: [f64; D] = std::array::from_fn(|k| vel[k]);
            let mut r0 = eos[fluid].density(p_lap);
            if let Some(VelocityField::TaylorGreen { amplitude }) = &c.initial.field {
                let kw = 2.0 * std::f64::consts::PI / lx;
                let (xx, yy) = (pos[0] - lo[0], pos[1] - lo[1]);
                vv[0] += amplitude * (kw * xx).sin() * (kw * yy).cos();
                vv[1] -= amplitude * (kw * xx).cos() * (kw * yy).sin();
                // the analytic pressure p = −ρU²/4 (cos 2kx + cos 2ky), carried
                // by the particle mass (density by summation is m_i Σ W_ij)
                let pr = -0.25
                    * r0
                    * amplitude
                    * amplitude
                    * ((2.0 * kw * xx).cos() + (2.0 * kw * yy).cos());
                r0 = eos[fluid].density(pr);
            }
            p.push_owned(pos, vv, r0 * dv, r0, fluid as u8, FLUID, next_id);
            next_id += 1;
        }
    }
    if let Some(r) = &refine {
        for i in 0..p.n_owned {
            p.level[i] = r.level_at(&p.x[i], 0.0);
            p.hs[i] = r.h_factor(&p.x[i], p.level[i]);
            p.level_dir[i] = r.edge_normal(&p.x[i]);
        }
    }
    let mut dom = Domain::new(lo, hi, periodic);
    for (a, up) in c.symmetry_faces() {
        dom.mirror[a][up as usize] = true;
    }
    (p, dom)
}

/// Builds the simulation of a resolved case, refusing a case in which two
/// fluids touch without a σ for their pair. `file` names the case in errors.
pub fn simulation<const D: usize>(c: &Resolved, file: &str) -> Result<Simulation<D>, CaseError> {
    let err = |msg: String| CaseError {
        line: None,
        file: file.to_string(),
        msg,
    };
    let model = model(c);
    let (mut p, dom) = particles::<D>(c, &model);
    // which pairs of fluids touch (within the kernel support)?
    let mut ns = NeighborSearch::<D>::new(model.levels.max_support(), 0.0);
    ns.rebuild_local(&mut p, &dom)
        .map_err(|e| err(format!("{e}")))?;
    let nf = c.fluid.len();
    let mut touch = [[false; MAX_PHASES]; MAX_PHASES];
    for i in 0..p.n_owned {
        if !p.is_fluid(i) {
            continue;
        }
        for &j in ns.list.of(i) {
            if !p.is_fluid(j as usize) {
                continue;
            }
            touch[p.phase[i] as usize][p.phase[j as usize] as usize] = true;
        }
    }
    for a in 0..nf {
        for b in a + 1..nf {
            if touch[a][b] && c.sigma(a, b).is_none() {
                let (na, nb) = (&c.fluid[a].name, &c.fluid[b].name);
                return Err(err(format!(
                    "table `surface_tension`: fluids {na:?} and {nb:?} touch but have no σ; add \"{na}-{nb}\" = <N/m> (0 is allowed)"
                )));
            }
        }
    }
    // with the continuity density the lattice's masses ρ_i V0_i stand
    // (V = m/ρ is then the lattice volume); by summation:
    // masses so that every particle starts at its target density exactly:
    // m_i = ρ_i / Σ_j W_ij on the initial lattice (Σ_j W_ij dV is 1.0105 for
    // Wendland C2 at h = 1.3 dx, and a 1 % density offset would be a
    // pressure offset of 7 % of ρc²)
    for i in 0..p.n_owned {
        if !p.is_fluid(i) || model.continued(p.phase[i]) {
            continue;
        }
        let xi = p.x[i];
        let (li, si) = (p.level[i], p.hs[i]);
        let lv = &model.levels;
        // with levels each neighbour counts by its lattice volume (levels.rs)
        let s: f64 = lv.pair(si, si).w(0.0)
            + ns.list
                .of(i)
                .iter()
                .map(|&j| {
                    let j = j as usize;
                    let r2 = crate::vector::norm2(&crate::vector::sub(&xi, &p.x[j]));
                    // the gather form of the density pass: i's own h
                    let w = lv.pair(si, si).w(r2.sqrt());
                    if lv.multi() {
                        w * lv.ratio[li as usize][p.level[j] as usize]
                    } else {
                        w
                    }
                })
                .sum::<f64>();
        // with levels, the density pass's lattice bias (levels.rs)
        let s = if lv.multi() {
            s / lv.lattice_bias(li, si)
        } else {
            s
        };
        p.m[i] = p.rho[i] / s;
    }
    p.clear_halo();
    // every rank made the whole set; with several ranks each keeps every
    // size-th particle, and the first rebuild moves them to their slabs
    let next_id = p.n_owned as u32;
    let comm = crate::parallel::world();
    if comm.is_parallel() {
        let keep: Vec<bool> = (0..p.n_owned)
            .map(|i| i % comm.size() == comm.rank())
            .collect();
        p.retain_owned(&keep);
    }
    let ctl = DtControl {
        cfl: c.numerics.cfl,
        max_dt: c.numerics.max_dt,
        fixed_dt: c.numerics.fixed_dt,
    };
    let skin = c.numerics.skin * model.kernel.support;
    let open = open_boundaries::<D>(c, &model);
    let load = match (c.initial.load_time, &c.initial.load_velocity) {
        (Some(time), Some(v)) => Some(crate::sim::Load {
            time,
            phase: c.gas as u8,
            velocity: std::array::from_fn(|k| v[k]),
            below_ke: c.initial.load_below_ke,
            ke_peak: 0.0,
            done: false,
        }),
        _ => None,
    };
    let mut sim = Simulation::new(
        p,
        model,
        dom,
        ctl,
        skin,
        c.numerics.adaptive_skin,
        walls::<D>(c),
        OpenBoundaries::new(open, next_id),
    )
    .map_err(|e| err(format!("the initial state is invalid: {e}")))?;
    sim.load = load;
    if let Some(r) = &c.refinement {
        if comm.is_parallel() {
            return Err(err(
                "table `refinement`: resolution levels cannot run on several MPI ranks yet (issue 20)"
                    .into(),
            ));
        }
        let mut refiner = r.refiner::<D>(c);
        refiner.follow = r.follower(c, &refiner, refiner.centroid(&sim.p));
        if let Some((i, depth)) = refiner.outside_fine(&sim.p) {
            let name = &c.fluid[sim.p.phase[i] as usize].name;
            return Err(err(format!(
                "table `refinement`: fluid \"{name}\" has a particle at {:?}, {depth:e} m inside the finest level's boxes; every fluid but `initial.fluid` must lie {:e} m (the h ramp and two kernel supports) inside a box of `refinement.region` with level = 0",
                sim.p.x[i],
                refiner.fine_margin()
            )));
        }
        sim.refiner = Some(refiner);
    }
    sim.density_bound = c.numerics.density_bound;
    sim.dt_floor = sim.dt * c.numerics.dt_floor;
    Ok(sim)
}
