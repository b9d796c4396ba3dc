//! A running simulation: particles, model, neighbour search and the time
//! loop (see [`crate::integrate`] for the scheme).

use crate::boundary::{OpenBoundaries, Walls};
use crate::integrate::{self, DtControl, DtLimit};
use crate::neighbors::skin::Decision;
use crate::neighbors::{Domain, NeighborSearch, SearchError};
use crate::particles::{HaloFields, Particles, is_wall};
use crate::physics::{self, Model};
use crate::vector::norm2;
use rayon::prelude::*;

#[derive(Debug, thiserror::Error)]
pub enum SimError {
    #[error("neighbour search failed at t = {t:e} (step {step}): {source}")]
    Search {
        t: f64,
        step: u64,
        #[source]
        source: SearchError,
    },
    #[error(
        "the run became unstable at t = {t:e} (step {step}): particle {id} (fluid {phase}) at {pos:?} has {what}"
    )]
    Unstable {
        t: f64,
        step: u64,
        id: u32,
        phase: u8,
        pos: Vec<f64>,
        what: String,
    },
    #[error(
        "the time step collapsed to {dt:e} s at t = {t:e} (step {step}), below the floor {floor:e} s (`numerics.dt_floor` × the first step), limited by {limit:?}; the largest acceleration, {accel:e} m/s², is particle {id} (fluid {phase}) at {pos:?}"
    )]
    DtCollapse {
        t: f64,
        step: u64,
        dt: f64,
        floor: f64,
        limit: DtLimit,
        id: u32,
        phase: u8,
        pos: Vec<f64>,
        accel: f64,
    },
    #[error(
        "particle {id} (fluid {phase}) at {pos:?} came within {depth:e} m of the edge of the finest resolution level at t = {t:e} (step {step}); every fluid but the gas must stay {margin:e} m (the h ramp and two supports) inside a box of level 0: enlarge `refinement.region`"
    )]
    LeftFineLevel {
        t: f64,
        step: u64,
        id: u32,
        phase: u8,
        pos: Vec<f64>,
        depth: f64,
        margin: f64,
    },
}

/// Whole-system diagnostics, one sample.
#[derive(Clone, Debug, Default)]
pub struct Diagnostics {
    pub kinetic_energy: f64,
    pub mass: f64,
    pub momentum: [f64; 3],
    /// Σ m |v| (scale for judging momentum drift).
    pub abs_momentum: f64,
    pub max_speed: f64,
    pub per_phase: Vec<PhaseDiagnostics>,
}

#[derive(Clone, Debug, Default)]
pub struct PhaseDiagnostics {
    pub count: usize,
    pub volume: f64,
    pub mass: f64,
    pub centroid: [f64; 3],
    pub velocity: [f64; 3],
    pub kinetic_energy: f64,
    pub mean_pressure: f64,
}

/// A sudden load: at `time`, every particle of fluid `phase` is set to
/// `velocity` (the droplet experiment sets the air in motion at once).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Load<const D: usize> {
    /// The load time (the latest, when `below_ke` may trigger it earlier).
    pub time: f64,
    pub phase: u8,
    pub velocity: [f64; D],
    /// Load as soon as the kinetic energy of the other fluids falls below
    /// this [J] (the relaxed drop); walls and inlets switched with it.
    pub below_ke: Option<f64>,
    /// The largest kinetic energy of the other fluids seen so far: the
    /// load comes when it has risen above `below_ke` and fallen below again
    /// (a stamp starts at rest, its spurious currents rise, then decay).
    pub ke_peak: f64,
    pub done: bool,
}

pub struct Simulation<const D: usize> {
    pub p: Particles<D>,
    pub model: Model,
    pub domain: Domain<D>,
    pub search: NeighborSearch<D>,
    pub ctl: DtControl,
    pub t: f64,
    pub step: u64,
    pub dt: f64,
    pub dt_limit: DtLimit,
    /// A time step below this stops the run.
    pub dt_floor: f64,
    /// A fluid density with |ρ/ρ0 − 1| above this stops the run.
    pub density_bound: f64,
    /// Wall geometry and velocity schedule.
    pub walls: Walls<D>,
    /// Fluid particles found inside a wall (and put back) so far.
    pub wall_crossings: u64,
    /// Inlets and outlets.
    pub open: OpenBoundaries<D>,
    /// Resolution levels' regions: particles split and merged where they
    /// cross an edge ([`crate::refine`]); None with one level.
    pub refiner: Option<crate::refine::Refiner<D>>,
    /// Splits and merges so far.
    pub refined: crate::refine::Changes,
    /// The sudden load, if any.
    pub load: Option<Load<D>>,
    /// The force of the fluid on each wall at the last evaluation (zero
    /// for the faces of the domain; index = wall), see
    /// [`physics::drag`].
    pub obstacle_force: Vec<physics::drag::BodyForce>,
    /// Time of the state being evaluated.
    t_eval: f64,
    /// The step over which `evaluate` advances a continuity density (0:
    /// an evaluation of the state as it is).
    dt_eval: f64,
    /// Size of the last step.
    dt_taken: f64,
}

impl<const D: usize> Simulation<D> {
    /// Sets up neighbours, evaluates the initial forces and the first dt.
    /// `skin` is the Verlet skin (absolute length); with `adaptive_skin`
    /// the largest the adaptive skin takes (see [`crate::neighbors::skin`]).
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        p: Particles<D>,
        model: Model,
        domain: Domain<D>,
        ctl: DtControl,
        skin: f64,
        adaptive_skin: bool,
        walls: Walls<D>,
        open: OpenBoundaries<D>,
    ) -> Result<Self, SimError> {
        let search = if adaptive_skin {
            NeighborSearch::adaptive(model.levels.max_support(), skin)
        } else {
            NeighborSearch::new(model.levels.max_support(), skin)
        };
        let mut search = search;
        search.pair_support = model.levels.multi().then_some(model.levels.base.support);
        let mut model = model;
        model.walls = walls.states_at(0.0);
        let mut s = Simulation {
            walls,
            wall_crossings: 0,
            open,
            refiner: None,
            refined: Default::default(),
            t_eval: 0.0,
            dt_eval: 0.0,
            load: None,
            obstacle_force: Vec::new(),
            dt_taken: 0.0,
            p,
            model,
            domain,
            search,
            ctl,
            t: 0.0,
            step: 0,
            dt: 0.0,
            dt_limit: DtLimit::Acoustic,
            dt_floor: 0.0,
            density_bound: 0.5,
        };
        s.rebuild_search()?;
        s.evaluate();
        let (dt, lim) = integrate::stable_dt(&s.p, &s.model, &s.ctl);
        s.dt = dt;
        s.dt_limit = lim;
        s.dt_floor = dt * 1e-4;
        Ok(s)
    }

    /// Advances one time step of size `self.dt` (optionally clipped so as
    /// not to step past `t_stop`).
    pub fn step(&mut self, t_stop: Option<f64>) -> Result<(), SimError> {
        self.apply_load();
        let mut dt = self.dt;
        // land exactly on the stop time and on the load
        let load_at = self.load.as_ref().filter(|l| !l.done).map(|l| l.time);
        for ts in [t_stop, load_at].into_iter().flatten() {
            if self.t + dt > ts && ts > self.t {
                dt = ts - self.t;
            }
        }
        integrate::kick(&mut self.p, 0.5 * dt);
        integrate::rigid(&mut self.p, &self.model.rigid);
        integrate::drift(&mut self.p, dt);
        self.domain.reflect(&mut self.p);
        self.wall_crossings += self.walls.enforce(&mut self.p, self.t + dt);
        if !self.walls.specs.is_empty() {
            self.model.walls = self.walls.states_at(self.t + dt);
        }
        self.open.transfer(&mut self.p, self.t + dt, dt);
        if let Some(r) = &mut self.refiner {
            r.follow(&self.p);
            r.set_h(&mut self.p);
        }
        let mut decision = self.search.check(&self.p, dt);
        if matches!(decision, Decision::Keep)
            && self.refiner.as_ref().is_some_and(|r| r.due(&self.p))
        {
            decision = Decision::Rebuild(self.search.skin);
        }
        if let Decision::Rebuild(skin) = decision {
            self.search.skin = skin;
            self.p.clear_halo();
            self.open
                .apply_pending(&mut self.p, &self.model, self.t + dt);
            if let Some(r) = &self.refiner {
                // ahead by the new list's half skin: no particle moves
                // farther before the next rebuild, so none comes deeper
                // than the thresholds of `due`, which then rarely forces
                // one (see refine.rs)
                let c = r.apply(&mut self.p, &mut self.open.next_id, 0.5 * skin);
                self.refined.split += c.split;
                self.refined.merged += c.merged;
                if let Some((i, depth)) = r.outside_fine(&self.p) {
                    return Err(SimError::LeftFineLevel {
                        t: self.t + dt,
                        step: self.step,
                        id: self.p.id[i],
                        phase: self.p.phase[i],
                        pos: self.p.x[i].to_vec(),
                        depth,
                        margin: r.fine_margin(),
                    });
                }
            }
            self.rebuild_search()?;
        } else {
            crate::parallel::refresh_halo(&mut self.p, HaloFields::Kinematics);
        }
        self.t_eval = self.t + dt;
        self.dt_eval = dt;
        self.evaluate();
        integrate::kick(&mut self.p, 0.5 * dt);
        integrate::rigid(&mut self.p, &self.model.rigid);
        physics::shifting::shift(&mut self.p, &self.model, dt);
        self.domain.reflect(&mut self.p);
        self.wall_crossings += self.walls.enforce(&mut self.p, self.t + dt);
        self.t += dt;
        self.dt_taken = dt;
        self.step += 1;
        self.check()?;
        let (dt_new, lim) = integrate::stable_dt(&self.p, &self.model, &self.ctl);
        if dt_new > 1.05 * self.dt {
            self.dt *= 1.05;
            self.dt_limit = DtLimit::Growth;
        } else {
            self.dt = dt_new;
            self.dt_limit = lim;
        }
        if self.dt < self.dt_floor {
            let p = &self.p;
            let worst = (0..p.n_owned)
                .filter(|&i| p.is_fluid(i))
                .max_by(|&i, &j| norm2(&p.a[i]).total_cmp(&norm2(&p.a[j])))
                .unwrap_or(0);
            return Err(SimError::DtCollapse {
                t: self.t,
                step: self.step,
                dt: self.dt,
                floor: self.dt_floor,
                limit: self.dt_limit,
                id: p.id.get(worst).copied().unwrap_or(0),
                phase: p.phase.get(worst).copied().unwrap_or(0),
                pos: p.x.get(worst).map(|x| x.to_vec()).unwrap_or_default(),
                accel: p.a.get(worst).map(|a| norm2(a).sqrt()).unwrap_or(0.0),
            });
        }
        Ok(())
    }

    /// After particles were edited by hand (a verification case moving
    /// them or changing a fluid): rebuilds the neighbour list and
    /// re-evaluates the state and the time step at the current time.
    pub fn rebuild_and_evaluate(&mut self) -> Result<(), SimError> {
        self.p.clear_halo();
        self.rebuild_search()?;
        self.t_eval = self.t;
        self.dt_eval = 0.0;
        self.evaluate();
        let (dt, lim) = integrate::stable_dt(&self.p, &self.model, &self.ctl);
        self.dt = dt;
        self.dt_limit = lim;
        Ok(())
    }

    /// Sorts the particles and rebuilds the neighbour list (halo cleared).
    fn rebuild_search(&mut self) -> Result<(), SimError> {
        self.search
            .rebuild(&mut self.p, &self.domain)
            .map_err(|e| SimError::Search {
                t: self.t,
                step: self.step,
                source: e,
            })
    }

    /// Evaluates ρ, p, the boundary values, normals and accelerations at
    /// time `t_eval`.
    fn evaluate(&mut self) {
        let (open, model, t) = (&mut self.open, &self.model, self.t_eval);
        let search = &mut self.search;
        let dt = self.dt_eval;
        physics::evaluate_with(
            &mut self.p,
            &search.list,
            &mut search.near,
            model,
            |p, near| {
                physics::density::continuity_pass(p, near, model, dt);
                open.open_pass(p, model, t)
            },
        );
        let obstacle: Vec<bool> = self
            .walls
            .specs
            .iter()
            .map(|s| s.geometry.is_obstacle())
            .collect();
        if obstacle.iter().any(|&o| o) {
            self.obstacle_force =
                physics::drag::obstacle_forces(&self.p, &search.near, model, &obstacle);
        }
    }

    /// The sudden load: once `t` reaches its time, every fluid and buffer
    /// particle of its fluid takes its velocity (the walls and inlets switch
    /// by their own schedules). The halo is refreshed by the next step.
    fn apply_load(&mut self) {
        let Some(l) = self.load.as_mut() else {
            return;
        };
        if l.done {
            return;
        }
        if self.t < l.time * (1.0 - 1e-12) {
            let Some(limit) = l.below_ke else {
                return;
            };
            let p = &self.p;
            let mut ke = [(0..p.n_owned)
                .filter(|&i| p.is_fluid(i) && p.phase[i] != l.phase)
                .map(|i| 0.5 * p.m[i] * crate::vector::norm2(&p.v[i]))
                .sum::<f64>()];
            crate::parallel::world().sum_f64(&mut ke);
            let ke = ke[0];
            l.ke_peak = l.ke_peak.max(ke);
            if !(l.ke_peak > limit && ke < limit) {
                return;
            }
            // the drop has relaxed: load now, walls and inlets with it
            let planned = l.time;
            l.time = self.t;
            let close = |a: f64| (a - planned).abs() <= 1e-12 * planned.abs().max(1e-300);
            for w in self.walls.specs.iter_mut() {
                if let Some((tc, _)) = w.change.as_mut()
                    && close(*tc)
                {
                    *tc = self.t;
                }
            }
            for o in self.open.specs.iter_mut() {
                if let Some((tc, _)) = o.change.as_mut()
                    && close(*tc)
                {
                    *tc = self.t;
                }
            }
            self.model.walls = self.walls.states_at(self.t);
        }
        l.done = true;
        let p = &mut self.p;
        for i in 0..p.n_owned {
            if !crate::particles::is_wall(p.kind[i]) && p.phase[i] == l.phase {
                p.v[i] = l.velocity;
            }
        }
    }

    /// Writes the whole dynamic state (see [`crate::checkpoint`]); what the
    /// case fixes (model, domain, wall geometry) is rebuilt from the case.
    pub fn save_state(&self, e: &mut crate::checkpoint::Encoder) {
        e.tag("simulation");
        e.f64(self.t);
        e.u64(self.step);
        e.f64(self.dt);
        e.u8(self.dt_limit as u8);
        e.f64(self.dt_floor);
        let comm = crate::parallel::world();
        let mut wc = [self.wall_crossings as i64];
        comm.sum_i64(&mut wc);
        e.u64(wc[0] as u64);
        e.f64(self.t_eval);
        e.f64(self.dt_taken);
        e.bool(self.load.is_some());
        if let Some(l) = &self.load {
            e.f64(l.time);
            e.f64(l.ke_peak);
            e.bool(l.done);
        }
        e.u64(self.walls.specs.len() as u64);
        for w in &self.walls.specs {
            e.opt_f64(w.change.map(|c| c.0));
        }
        self.open.save_state(e);
        if comm.is_parallel() {
            // every rank's particles, in rank order; the list is rebuilt
            // on resume (on any number of ranks)
            let mut mine = crate::checkpoint::Encoder::default();
            self.p.save_owned(&mut mine);
            let mut all = self.p.subset(&[]);
            for bytes in comm.allgatherv(mine.buf) {
                let mut d = crate::checkpoint::Decoder::new(&bytes);
                if let Ok(q) = Particles::<D>::load_owned(&mut d) {
                    all.append_owned(q);
                }
            }
            all.save_owned(e);
            e.vecs(&all.x);
            e.f64(self.search.skin);
            e.u64(self.search.age());
            e.bool(false);
        } else {
            self.p.save_owned(e);
            e.vecs(self.search.reference_positions());
            e.f64(self.search.skin);
            e.u64(self.search.age());
            e.bool(true);
        }
        // version 5: with levels, the h factors of the last rebuild
        if self.search.pair_support.is_some() {
            e.f64s(self.search.reference_h());
        }
    }

    /// Puts the state [`save_state`](Self::save_state) wrote into a
    /// simulation freshly built from the same case: the particles, and the
    /// neighbour list rebuilt as it was (so the run continues bit for bit).
    pub fn restore_state(
        &mut self,
        d: &mut crate::checkpoint::Decoder,
    ) -> Result<(), crate::checkpoint::CheckpointError> {
        use crate::checkpoint::CheckpointError;
        d.tag("simulation")?;
        self.t = d.f64()?;
        self.step = d.u64()?;
        self.dt = d.f64()?;
        self.dt_limit = match d.u8()? {
            0 => DtLimit::Acoustic,
            1 => DtLimit::Viscous,
            2 => DtLimit::Capillary,
            3 => DtLimit::Acceleration,
            4 => DtLimit::Growth,
            5 => DtLimit::User,
            k => return Err(CheckpointError::Payload(format!("time-step limit {k}"))),
        };
        self.dt_floor = d.f64()?;
        self.wall_crossings = d.u64()?;
        let comm = crate::parallel::world();
        if comm.rank() > 0 {
            // the count lives on rank 0 (the history sums over ranks)
            self.wall_crossings = 0;
        }
        self.t_eval = d.f64()?;
        self.dt_taken = d.f64()?;
        let has_load = d.bool()?;
        if has_load != self.load.is_some() {
            return Err(CheckpointError::Payload(
                "the case's load differs from the checkpoint's".into(),
            ));
        }
        if let Some(l) = self.load.as_mut() {
            l.time = d.f64()?;
            l.ke_peak = d.f64()?;
            l.done = d.bool()?;
        }
        if d.u64()? != self.walls.specs.len() as u64 {
            return Err(CheckpointError::Payload(
                "the number of walls differs from the case".into(),
            ));
        }
        for w in self.walls.specs.iter_mut() {
            let tc = d.opt_f64()?;
            if let (Some(c), Some(t)) = (w.change.as_mut(), tc) {
                c.0 = t;
            }
        }
        self.open.load_state(d)?;
        let p = Particles::<D>::load_owned(d)?;
        if p.nphase != self.p.nphase {
            return Err(CheckpointError::Payload(format!(
                "{} fluids, the case has {}",
                p.nphase, self.p.nphase
            )));
        }
        if p.kind
            .iter()
            .any(|&k| is_wall(k) && k as usize > self.walls.specs.len())
        {
            return Err(CheckpointError::Payload(
                "a wall particle of a wall the case does not have".into(),
            ));
        }
        let x_ref = d.vecs::<D>()?;
        if x_ref.len() != p.n_owned {
            return Err(CheckpointError::Payload(
                "reference positions for every particle".into(),
            ));
        }
        // the adaptive skin's state (version 3)
        let skin = d.f64()?;
        let age = d.u64()?;
        if !(skin > 0.0 && skin.is_finite()) {
            return Err(CheckpointError::Payload(format!("a skin of {skin}")));
        }
        self.search.set_state(skin, 0);
        // written by a serial run: the list as it was (bit for bit); by
        // a parallel one, or read by several ranks: rebuilt
        let exact = d.bool()?;
        let hs_ref = if self.search.pair_support.is_some() && d.version >= 5 {
            Some(d.f64s()?)
        } else {
            None
        };
        self.model.walls = self.walls.states_at(self.t);
        if exact && !comm.is_parallel() {
            self.p = p;
            self.search
                .rebuild_as_at(&mut self.p, &self.domain, x_ref, hs_ref)
                .map_err(|e| CheckpointError::Payload(e.to_string()))?;
            self.search.set_state(skin, age);
        } else {
            let keep: Vec<u32> = (0..p.n_owned as u32)
                .filter(|&i| i as usize % comm.size() == comm.rank())
                .collect();
            self.p = p.subset(&keep);
            self.search
                .rebuild(&mut self.p, &self.domain)
                .map_err(|e| CheckpointError::Payload(e.to_string()))?;
        }
        Ok(())
    }

    /// The size of the step just taken.
    pub fn dt_last(&self) -> f64 {
        self.dt_taken
    }

    /// Runs until `t_end` (exactly).
    pub fn run_until(&mut self, t_end: f64) -> Result<(), SimError> {
        while self.t < t_end * (1.0 - 1e-12) {
            self.step(Some(t_end))?;
        }
        Ok(())
    }

    /// Stops an unstable run: a non-finite value, a density outside the
    /// bound, or a particle far outside the domain (beyond two kernel
    /// supports of a face that is neither periodic nor a symmetry plane).
    /// The first offending particle (in storage order, so deterministic)
    /// is reported.
    fn check(&self) -> Result<(), SimError> {
        let p = &self.p;
        let n = p.n_owned;
        let dom = &self.domain;
        let margin = 2.0 * self.model.levels.max_support();
        let bound = self.density_bound;
        let what = |i: usize| -> Option<String> {
            if !p.is_fluid(i) {
                return None;
            }
            let (a, v, rho) = (norm2(&p.a[i]), norm2(&p.v[i]), p.rho[i]);
            if !(a.is_finite() && v.is_finite() && rho.is_finite()) {
                return Some(format!(
                    "a non-finite value (v = {:?}, a = {:?}, rho = {})",
                    p.v[i], p.a[i], rho
                ));
            }
            let rho0 = self.model.eos[p.phase[i] as usize].rho0;
            if (rho / rho0 - 1.0).abs() > bound {
                return Some(format!(
                    "density {rho:.6e} kg/m³, outside [{:.6e}, {:.6e}] (ρ0 = {rho0:e} ± {:.0} %, `numerics.density_bound`)",
                    rho0 * (1.0 - bound),
                    rho0 * (1.0 + bound),
                    100.0 * bound
                ));
            }
            for k in 0..D {
                if dom.periodic[k] || dom.mirror[k][0] || dom.mirror[k][1] {
                    continue;
                }
                let x = p.x[i][k];
                if x < dom.lo[k] - margin || x > dom.hi[k] + margin {
                    return Some(format!(
                        "left the domain along axis {k} (x = {x:e}, domain {:e} … {:e})",
                        dom.lo[k], dom.hi[k]
                    ));
                }
            }
            None
        };
        let bad = (0..n).into_par_iter().find_first(|&i| what(i).is_some());
        // every rank stops when one finds a bad particle
        let comm = crate::parallel::world();
        if comm.any(bad.is_some()) && bad.is_none() {
            return Err(SimError::Unstable {
                t: self.t,
                step: self.step,
                id: u32::MAX,
                phase: 0,
                pos: Vec::new(),
                what: "a bad value on another MPI rank (its message names the particle)".into(),
            });
        }
        if let Some(i) = bad {
            return Err(SimError::Unstable {
                t: self.t,
                step: self.step,
                id: p.id[i],
                phase: p.phase[i],
                pos: p.x[i].to_vec(),
                what: what(i).unwrap_or_default(),
            });
        }
        Ok(())
    }

    /// Whole-system and per-phase diagnostics of the owned fluid particles.
    pub fn diagnostics(&self) -> Diagnostics {
        let p = &self.p;
        let np = p.nphase;
        let mut d = Diagnostics {
            per_phase: vec![PhaseDiagnostics::default(); np],
            ..Default::default()
        };
        for i in 0..p.n_owned {
            if !p.is_fluid(i) {
                continue;
            }
            let m = p.m[i];
            let v2 = norm2(&p.v[i]);
            d.kinetic_energy += 0.5 * m * v2;
            d.mass += m;
            d.abs_momentum += m * v2.sqrt();
            d.max_speed = d.max_speed.max(v2.sqrt());
            let ph = &mut d.per_phase[p.phase[i] as usize];
            ph.count += 1;
            ph.volume += p.vol[i];
            ph.mass += m;
            ph.kinetic_energy += 0.5 * m * v2;
            ph.mean_pressure += p.p[i];
            for k in 0..D {
                d.momentum[k] += m * p.v[i][k];
                ph.velocity[k] += m * p.v[i][k];
                ph.centroid[k] += m * p.x[i][k];
            }
        }
        // sums over all ranks
        let comm = crate::parallel::world();
        if comm.is_parallel() {
            let mut v = vec![d.kinetic_energy, d.mass, d.abs_momentum];
            v.extend(d.momentum);
            for ph in &d.per_phase {
                v.extend([ph.count as f64, ph.volume, ph.mass, ph.kinetic_energy]);
                v.push(ph.mean_pressure);
                v.extend(ph.centroid);
                v.extend(ph.velocity);
            }
            comm.sum_f64(&mut v);
            let mut mx = [d.max_speed];
            comm.max_f64(&mut mx);
            d.max_speed = mx[0];
            let mut it = v.into_iter();
            let mut next = || it.next().unwrap_or(0.0);
            d.kinetic_energy = next();
            d.mass = next();
            d.abs_momentum = next();
            for m in d.momentum.iter_mut() {
                *m = next();
            }
            for ph in d.per_phase.iter_mut() {
                ph.count = next() as usize;
                ph.volume = next();
                ph.mass = next();
                ph.kinetic_energy = next();
                ph.mean_pressure = next();
                for c in ph.centroid.iter_mut() {
                    *c = next();
                }
                for c in ph.velocity.iter_mut() {
                    *c = next();
                }
            }
        }
        for ph in d.per_phase.iter_mut() {
            if ph.mass > 0.0 {
                for k in 0..3 {
                    ph.centroid[k] /= ph.mass;
                    ph.velocity[k] /= ph.mass;
                }
                ph.mean_pressure /= ph.count as f64;
            }
        }
        d
    }
}
