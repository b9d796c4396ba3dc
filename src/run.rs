//! Drives a case: output folder, time loop with samplers, checkpoints,
//! progress bar, clean stop on a signal, diagnosis of an unstable run.
//!
//! The output folder holds `case.toml` (the resolved case), `history.csv`
//! (one row per `history_interval`, appended a whole row at a time),
//! `frames/frame_NNNNN.vtu` and `frames.pvd` (ParaView opens the series,
//! written atomically), `checkpoints/` (see [`crate::checkpoint`]) and, for
//! a finished droplet case, `summary.json`, `report.md` and `plots/`.
//!
//! **Folder safety.** A run takes the lock `.dropsph.lock` in its folder
//! for as long as it writes there (an OS file lock: a killed run releases
//! it), so two runs into one folder are refused. A fresh run refuses a
//! folder that holds another run unless told to overwrite it or resume it.
//!
//! **Resume.** [`Start::Resume`] rebuilds the case from the folder's
//! `case.toml`, takes the newest checkpoint that passes its checks
//! (skipping, with a warning, a truncated or corrupt one), cuts
//! history.csv back to the checkpoint's length and continues: the files it
//! writes are byte-identical to those of the run that was never stopped.
//!
//! **Instability.** When the simulation stops as unstable (a non-finite
//! value, a density out of bounds, a time step below its floor, a particle
//! far outside the domain) the state is written to `diverged.vtu`, the
//! checkpoints are left as they are, and [`RunError::Unstable`] says what,
//! where and when.

use crate::case::{Resolved, build};
use crate::checkpoint::{self, CheckpointError, Decoder, Encoder};
use crate::measure::droplet::DropletMonitor;
use crate::output::{csv::HistoryWriter, pvd::PvdWriter, vtu};
use crate::sim::Simulation;
use crate::vector::to3;
use anyhow::{Context, Result};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};

/// How a run ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Ending {
    Finished,
    /// Stopped by a signal after writing the current frame and a
    /// checkpoint.
    Interrupted,
}

/// What to do with the output folder.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Start {
    /// A new run; refused if the folder holds another run.
    Fresh,
    /// A new run, removing the files of the run the folder holds.
    Overwrite,
    /// Continue the run in the folder from its newest valid checkpoint
    /// (from the beginning if it has none). `case_changed`: the case was
    /// changed on purpose (`--set` on resume), so its hash is not checked.
    Resume { case_changed: bool },
}

#[derive(Clone, Debug)]
pub struct RunOptions {
    pub out: PathBuf,
    /// The progress bar (drawn only on a terminal).
    pub progress: bool,
    /// A plain progress line every this many seconds of wall time (0:
    /// none): for logs (Slurm, nohup, CI), where the bar is not drawn.
    pub log_interval: f64,
    /// Set by a signal handler; the run stops after the current step.
    pub stop: &'static AtomicBool,
    pub start: Start,
}

impl RunOptions {
    /// A fresh run into `out` without a progress bar and never stopped.
    pub fn quiet(out: &Path) -> Self {
        static NEVER: AtomicBool = AtomicBool::new(false);
        RunOptions {
            out: out.to_path_buf(),
            progress: false,
            log_interval: 0.0,
            stop: &NEVER,
            start: Start::Fresh,
        }
    }
}

/// Errors with their own exit status.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    /// The simulation became unstable (message: what, where, when, and
    /// where the diagnostic frame and the last checkpoint are).
    #[error("{0}")]
    Unstable(String),
    /// The output folder is in use or holds another run.
    #[error("{0}")]
    Folder(String),
}

#[derive(Clone, Debug)]
pub struct RunSummary {
    pub ending: Ending,
    pub steps: u64,
    pub t: f64,
    /// All particles (fluid and wall).
    pub particles: usize,
    pub wall_particles: usize,
    pub frames: usize,
    pub wall_s: f64,
    /// The checkpoint the run resumed from, if any.
    pub resumed_from: Option<PathBuf>,
    /// The newest checkpoint written.
    pub last_checkpoint: Option<PathBuf>,
}

/// The files a run writes into its folder (what `--overwrite` removes).
pub const RUN_FILES: [&str; 9] = [
    "case.toml",
    "history.csv",
    "frames.pvd",
    "frames",
    "checkpoints",
    "summary.json",
    "report.md",
    "plots",
    "diverged.vtu",
];

/// Whether a folder holds (part of) a run.
pub fn holds_run(dir: &Path) -> bool {
    ["case.toml", "history.csv", "checkpoints"]
        .iter()
        .any(|f| dir.join(f).exists())
}

/// The name of the lock file in a run folder.
pub const LOCK_FILE: &str = ".dropsph.lock";

/// Creates the folder and takes its lock (held until the file is dropped).
fn lock_folder(out: &Path) -> Result<std::fs::File> {
    std::fs::create_dir_all(out.join("frames"))
        .with_context(|| format!("cannot create the output folder {}", out.display()))?;
    let path = out.join(LOCK_FILE);
    let f = std::fs::OpenOptions::new()
        .create(true)
        .truncate(false)
        .write(true)
        .open(&path)
        .with_context(|| format!("cannot create the lock file {}", path.display()))?;
    match f.try_lock() {
        Ok(()) => {}
        Err(std::fs::TryLockError::WouldBlock) => {
            return Err(RunError::Folder(format!(
                "another dropsph run is writing into {} (it holds {}); wait for it or choose another --out",
                out.display(),
                path.display()
            ))
            .into());
        }
        Err(std::fs::TryLockError::Error(e)) => {
            return Err(e).with_context(|| format!("cannot lock {}", path.display()));
        }
    }
    let _ = f.set_len(0);
    let _ = std::io::Write::write_all(&mut &f, format!("{}\n", std::process::id()).as_bytes());
    Ok(f)
}

/// Runs a resolved case into `opts.out`.
pub fn run_case(case: &Resolved, file: &str, opts: &RunOptions) -> Result<RunSummary> {
    let r = match case.case.dim {
        2 => run_d::<2>(case, file, opts),
        3 => run_d::<3>(case, file, opts),
        d => anyhow::bail!("{file}: key `case.dim`: must be 2 or 3 (got {d})"),
    };
    r.map_err(|e| {
        // a full disk: say so, and what is left to continue from
        let full = e.chain().any(|c| {
            c.downcast_ref::<std::io::Error>().is_some_and(|io| {
                io.kind() == std::io::ErrorKind::StorageFull
                    || io.kind() == std::io::ErrorKind::FileTooLarge
                    || matches!(io.raw_os_error(), Some(27 | 28))
            })
        });
        if full {
            let last = checkpoint::list(&opts.out)
                .first()
                .map_or("none".into(), |(_, p)| p.display().to_string());
            e.context(format!(
                "the disk is full (or a file-size limit was reached) while writing into {}; the last checkpoint is intact ({last}): make room, then continue with `dropsph run --resume {}`",
                opts.out.display(),
                opts.out.display()
            ))
        } else {
            e
        }
    })
}

/// Column names of history.csv after `t` and `step`.
pub fn history_columns(case: &Resolved) -> Vec<String> {
    let mut c: Vec<String> = [
        "step",
        "dt",
        "kinetic_energy",
        "total_mass",
        "momentum_x",
        "momentum_y",
        "momentum_z",
        "max_speed",
        "fluid_particles",
        "wall_crossings",
        "mass_in",
        "mass_out",
        "mass_flux_in",
        "mass_flux_out",
        "particles_created",
        "particles_removed",
        "inlet_backflow",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    for f in &case.fluid {
        c.push(format!("{}_removed", f.name));
    }
    // the force on each obstacle: total, pressure and viscous parts
    for (w, wd) in case.wall.iter().zip(&case.walls) {
        if w.face.is_none() {
            let name = &wd.name;
            for part in ["f", "fp", "fv"] {
                for ax in ["x", "y", "z"] {
                    c.push(format!("{name}_{part}{ax}"));
                }
            }
        }
    }
    for f in &case.fluid {
        for q in [
            "volume",
            "mass",
            "x_c",
            "y_c",
            "z_c",
            "u_c",
            "v_c",
            "w_c",
            "kinetic_energy",
            "mean_pressure",
        ] {
            c.push(format!("{}_{q}", f.name));
        }
    }
    c
}

/// The previous row's time and cumulative masses, for the flux columns.
#[derive(Clone, Copy, Debug, Default)]
struct FluxMeter {
    t: f64,
    mass_in: f64,
    mass_out: f64,
}

/// One row of history.csv; the mass fluxes are averages since `prev`.
fn history_row<const D: usize>(sim: &Simulation<D>, prev: &mut FluxMeter) -> Vec<f64> {
    let d = sim.diagnostics();
    let st = &sim.open.global_stats();
    let span = sim.t - prev.t;
    let rate = |now: f64, before: f64| {
        if span > 0.0 {
            (now - before) / span
        } else {
            0.0
        }
    };
    let (flux_in, flux_out) = (
        rate(st.mass_in, prev.mass_in),
        rate(st.mass_out, prev.mass_out),
    );
    *prev = FluxMeter {
        t: sim.t,
        mass_in: st.mass_in,
        mass_out: st.mass_out,
    };
    let mut r = vec![
        sim.t,
        sim.step as f64,
        sim.dt,
        d.kinetic_energy,
        d.mass,
        d.momentum[0],
        d.momentum[1],
        d.momentum[2],
        d.max_speed,
        d.per_phase.iter().map(|p| p.count).sum::<usize>() as f64,
        {
            let mut wc = [sim.wall_crossings as f64];
            crate::parallel::world().sum_f64(&mut wc);
            wc[0]
        },
        st.mass_in,
        st.mass_out,
        flux_in,
        flux_out,
        st.created as f64,
        st.removed as f64,
        st.inlet_backflow as f64,
    ];
    for k in 0..sim.p.nphase {
        r.push(st.removed_per_fluid[k] as f64);
    }
    for (w, s) in sim.walls.specs.iter().enumerate() {
        if s.geometry.is_obstacle() {
            let f = sim.obstacle_force.get(w).copied().unwrap_or_default();
            r.extend_from_slice(&f.total());
            r.extend_from_slice(&f.pressure);
            r.extend_from_slice(&f.viscous);
        }
    }
    for ph in &d.per_phase {
        r.extend_from_slice(&[ph.volume, ph.mass]);
        r.extend_from_slice(&ph.centroid);
        r.extend_from_slice(&ph.velocity);
        r.extend_from_slice(&[ph.kinetic_energy, ph.mean_pressure]);
    }
    r
}

/// The point fields of a frame: (name, VTK type, components), as
/// [`write_frame`] writes them.
const FRAME_FIELDS: [(&str, &str, usize); 8] = [
    ("velocity", "Float64", 3),
    ("density", "Float64", 1),
    ("pressure", "Float64", 1),
    ("fluid", "Int32", 1),
    ("kind", "Int32", 1),
    ("normal", "Float64", 3),
    ("curvature", "Float64", 1),
    ("id", "Int32", 1),
];

/// The `.pvtu` index of a frame written as one piece per rank (ParaView
/// opens it as one dataset).
fn pvtu_text(pieces: &[String]) -> String {
    let mut s = String::from(
        "<?xml version=\"1.0\"?>\n<VTKFile type=\"PUnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">\n  <PUnstructuredGrid GhostLevel=\"0\">\n    <PPointData>\n",
    );
    for (name, ty, nc) in FRAME_FIELDS {
        s.push_str(&format!(
            "      <PDataArray type=\"{ty}\" Name=\"{name}\" NumberOfComponents=\"{nc}\"/>\n"
        ));
    }
    s.push_str("    </PPointData>\n    <PPoints>\n      <PDataArray type=\"Float64\" Name=\"Points\" NumberOfComponents=\"3\"/>\n    </PPoints>\n");
    for p in pieces {
        s.push_str(&format!("    <Piece Source=\"{p}\"/>\n"));
    }
    s.push_str("  </PUnstructuredGrid>\n</VTKFile>\n");
    s
}

/// Writes the owned particles of `sim` as a VTU file.
pub fn write_frame<const D: usize>(sim: &Simulation<D>, path: &Path) -> std::io::Result<()> {
    let p = &sim.p;
    let n = p.n_owned;
    let np = p.nphase;
    let pts: Vec<[f64; 3]> = p.x[..n].iter().map(to3).collect();
    let vel: Vec<f64> = p.v[..n].iter().flat_map(to3).collect();
    // walls show as fluid −1; kind: 0 fluid, 1 + wall index, 128 + open
    // boundary index (buffer particles)
    let fluid: Vec<i32> = (0..n)
        .map(|i| {
            if crate::particles::is_wall(p.kind[i]) {
                -1
            } else {
                p.phase[i] as i32
            }
        })
        .collect();
    let kind: Vec<i32> = p.kind[..n].iter().map(|&x| x as i32).collect();
    let id: Vec<i32> = p.id[..n].iter().map(|&x| x as i32).collect();
    let normal: Vec<f64> = (0..n)
        .flat_map(|i| {
            let q = p.dominant[i];
            if q == 255 {
                [0.0; 3]
            } else {
                to3(&p.normal[i * np + q as usize])
            }
        })
        .collect();
    let level: Vec<i32> = p.level[..n].iter().map(|&l| l as i32).collect();
    use vtu::{Field, FieldValues::*};
    let mut fields = vec![
        Field {
            name: "velocity",
            ncomp: 3,
            values: F64(&vel),
        },
        Field {
            name: "density",
            ncomp: 1,
            values: F64(&p.rho[..n]),
        },
        Field {
            name: "pressure",
            ncomp: 1,
            values: F64(&p.p[..n]),
        },
        Field {
            name: "fluid",
            ncomp: 1,
            values: I32(&fluid),
        },
        Field {
            name: "kind",
            ncomp: 1,
            values: I32(&kind),
        },
        Field {
            name: "normal",
            ncomp: 3,
            values: F64(&normal),
        },
        Field {
            name: "curvature",
            ncomp: 1,
            values: F64(&p.curv[..n]),
        },
        Field {
            name: "id",
            ncomp: 1,
            values: I32(&id),
        },
    ];
    // the resolution level, with levels (see physics::levels)
    if sim.model.levels.multi() {
        fields.push(Field {
            name: "level",
            ncomp: 1,
            values: I32(&level),
        });
    }
    vtu::write_vtu(path, &pts, &fields)
}

/// The driver's schedule: what a checkpoint needs beyond the simulation.
#[derive(Clone, Debug)]
struct Schedule {
    next_hist: f64,
    next_frame: f64,
    next_checkpoint: f64,
    frames: usize,
    meter: FluxMeter,
}

impl Schedule {
    /// After a step: writes the history row and the frame that are due
    /// (advancing their next times past `sim.t`) and says whether a
    /// checkpoint is due by simulated time (advancing its next time too).
    fn write_due<const D: usize>(
        &mut self,
        o: &mut Outputs,
        sim: &Simulation<D>,
        iv: &Intervals,
    ) -> Result<bool> {
        let close = |a: f64, b: f64| b.is_finite() && (a - b).abs() <= 1e-9 * b.abs().max(1e-300);
        if sim.t >= self.next_hist || close(sim.t, self.next_hist) || close(sim.t, iv.t_end) {
            o.row(sim, &mut self.meter)?;
            while self.next_hist <= sim.t * (1.0 + 1e-9) {
                self.next_hist += iv.hist;
            }
        }
        if sim.t >= self.next_frame || close(sim.t, self.next_frame) {
            o.frame(sim, &mut self.frames)?;
            while self.next_frame <= sim.t * (1.0 + 1e-9) {
                self.next_frame += iv.frame;
            }
        }
        let by_time = sim.t >= self.next_checkpoint;
        if by_time {
            while self.next_checkpoint <= sim.t {
                self.next_checkpoint += iv.ckpt;
            }
        }
        Ok(by_time)
    }

    /// On a resume whose case changed: an output interval made shorter
    /// (`--set case.frame_interval=…`) takes effect from now, not after the
    /// next output of the old schedule (the next time becomes the earlier
    /// of the two). An unchanged interval leaves the schedule as saved (the
    /// saved next time lies within one interval of `t`), so the run goes on
    /// bit for bit.
    fn retime(&mut self, t: f64, iv: &Intervals) {
        let sooner = |next: &mut f64, every: f64| {
            if every > 0.0 && t + every < *next {
                *next = t + every;
            }
        };
        sooner(&mut self.next_hist, iv.hist);
        sooner(&mut self.next_frame, iv.frame);
        sooner(&mut self.next_checkpoint, iv.ckpt);
    }

    fn save(&self, e: &mut Encoder, hist_bytes: u64, pvd: &[(f64, String)]) {
        e.tag("driver");
        e.f64(self.next_hist);
        e.f64(self.next_frame);
        e.f64(self.next_checkpoint);
        e.u64(self.frames as u64);
        e.f64(self.meter.t);
        e.f64(self.meter.mass_in);
        e.f64(self.meter.mass_out);
        e.u64(hist_bytes);
        e.u64(pvd.len() as u64);
        for (t, name) in pvd {
            e.f64(*t);
            e.str(name);
        }
    }

    /// The schedule, the history length and the `.pvd` entries.
    #[allow(clippy::type_complexity)]
    fn load(d: &mut Decoder) -> Result<(Self, u64, Vec<(f64, String)>), CheckpointError> {
        d.tag("driver")?;
        let s = Schedule {
            next_hist: d.f64()?,
            next_frame: d.f64()?,
            next_checkpoint: d.f64()?,
            frames: d.u64()? as usize,
            meter: FluxMeter {
                t: d.f64()?,
                mass_in: d.f64()?,
                mass_out: d.f64()?,
            },
        };
        let hist_len = d.u64()?;
        let n = d.len(16)?;
        let mut entries = Vec::with_capacity(n);
        for _ in 0..n {
            entries.push((d.f64()?, d.str()?));
        }
        Ok((s, hist_len, entries))
    }
}

/// One run's output files and samplers.
struct Outputs {
    out: PathBuf,
    /// history.csv and frames.pvd: written by rank 0 alone.
    hist: Option<HistoryWriter>,
    pvd: Option<PvdWriter>,
    /// Time of the last frame written.
    last_frame: f64,
    monitor: Option<DropletMonitor>,
    case_hash: u64,
    keep: usize,
}

impl Outputs {
    /// The end of a run: the final frame, and the final checkpoint unless
    /// the last step's is written (`saved_at`); a finished droplet run also
    /// writes summary.json and report.md. An interrupted run writes its
    /// checkpoint before the frame, which it does not list (a resumed run
    /// then writes the frames the uninterrupted one would). Returns the
    /// checkpoint written, if any.
    fn close<const D: usize>(
        &mut self,
        sim: &Simulation<D>,
        sched: &mut Schedule,
        ending: Ending,
        saved_at: u64,
    ) -> Result<Option<PathBuf>> {
        let mut saved = None;
        if ending == Ending::Interrupted {
            // the checkpoint first (it does not list the frame below, so a
            // resumed run writes the frames the uninterrupted one would)
            if saved_at != sim.step {
                saved = Some(self.checkpoint(sim, sched)?);
            }
            let mut n = sched.frames;
            if self.last_frame < sim.t {
                self.frame(sim, &mut n)?;
            }
        } else {
            // the final state is always a frame and a checkpoint (so that
            // `--resume --set case.end_time=<later>` goes on from exactly here)
            if self.last_frame < sim.t {
                self.frame(sim, &mut sched.frames)?;
            }
            if saved_at != sim.step {
                saved = Some(self.checkpoint(sim, sched)?);
            }
            if let Some(m) = self
                .monitor
                .as_ref()
                .filter(|_| crate::parallel::world().is_root())
            {
                let json = serde_json::to_string_pretty(&m.summary())?;
                crate::output::atomic::write_atomic(
                    &self.out.join("summary.json"),
                    json.as_bytes(),
                )?;
                crate::report::run_report(&self.out, None)?;
            }
        }
        Ok(saved)
    }

    fn row<const D: usize>(&mut self, sim: &Simulation<D>, meter: &mut FluxMeter) -> Result<()> {
        let mut r = vec![sim.t];
        if let Some(m) = self.monitor.as_mut() {
            r.extend(m.row(sim));
        }
        r.extend(&history_row(sim, meter)[1..]);
        // rank 0 writes; every rank stops if it cannot
        let w = self.hist.as_mut().map_or(Ok(()), |h| h.append(&r));
        agree(crate::parallel::world(), w.map_err(anyhow::Error::from))
    }

    /// A frame: one `.vtu`, or with several ranks one piece per rank and
    /// a `.pvtu` index (rank 0).
    fn frame<const D: usize>(&mut self, sim: &Simulation<D>, frames: &mut usize) -> Result<()> {
        let comm = crate::parallel::world();
        let stem = format!("frame_{:05}", *frames);
        let file = if comm.is_parallel() {
            let piece = |r: usize| format!("{stem}_r{r:04}.vtu");
            let w = write_frame(sim, &self.out.join("frames").join(piece(comm.rank())));
            agree(comm, w.map_err(anyhow::Error::from))?;
            format!("frames/{stem}.pvtu")
        } else {
            write_frame(sim, &self.out.join("frames").join(format!("{stem}.vtu")))?;
            format!("frames/{stem}.vtu")
        };
        // rank 0: the pieces' index and the time series; every rank stops
        // if it cannot write them
        let dir = self.out.join("frames");
        let index = |pvd: &mut PvdWriter| -> Result<()> {
            if comm.is_parallel() {
                let pieces: Vec<String> = (0..comm.size())
                    .map(|r| format!("{stem}_r{r:04}.vtu"))
                    .collect();
                crate::output::atomic::write_atomic(
                    &dir.join(format!("{stem}.pvtu")),
                    pvtu_text(&pieces).as_bytes(),
                )?;
            }
            pvd.add(sim.t, &file)?;
            Ok(())
        };
        let w = self.pvd.as_mut().map_or(Ok(()), index);
        agree(comm, w)?;
        self.last_frame = sim.t;
        *frames += 1;
        Ok(())
    }

    /// Writes a checkpoint (a collective call with several ranks: rank 0
    /// gathers the state and writes the one file).
    fn checkpoint<const D: usize>(&self, sim: &Simulation<D>, sched: &Schedule) -> Result<PathBuf> {
        let comm = crate::parallel::world();
        let synced = self.hist.as_ref().map_or(Ok(()), |h| h.sync());
        agree(comm, synced.map_err(anyhow::Error::from))?;
        let mut e = Encoder::default();
        sched.save(
            &mut e,
            self.hist.as_ref().map_or(0, |h| h.bytes()),
            self.pvd.as_ref().map_or(&[][..], |p| p.entries()),
        );
        sim.save_state(&mut e);
        e.bool(self.monitor.is_some());
        if let Some(m) = &self.monitor {
            m.save_state(&mut e);
        }
        let h = checkpoint::Header {
            version: checkpoint::VERSION,
            dim: D as u32,
            case_hash: self.case_hash,
            step: sim.step,
            t: sim.t,
        };
        let written = if comm.is_root() {
            checkpoint::write(&self.out, &h, &e.buf, self.keep)
                .with_context(|| format!("cannot write the checkpoint at step {}", sim.step))
        } else {
            Ok(checkpoint::folder(&self.out).join(format!("ckpt_{:012}.bin", sim.step)))
        };
        agree(comm, written)
    }
}

/// The newest checkpoint in the run folder that can be resumed (a corrupt
/// or mismatched one is skipped with a warning), with its state; None,
/// with a warning, where none can.
fn newest_usable<const D: usize>(
    case: &Resolved,
    file: &str,
    columns: &[String],
    outs: (&Path, u64, usize, bool),
) -> Option<(PathBuf, (Simulation<D>, Schedule, Outputs))> {
    let out = outs.0;
    for (_, path) in checkpoint::list(out) {
        match resume_from::<D>(case, file, &path, columns, outs) {
            Ok(s) => return Some((path, s)),
            Err(e) => eprintln!(
                "warning: checkpoint {} cannot be used ({e:#}); trying the one before",
                path.display()
            ),
        }
    }
    eprintln!(
        "warning: no usable checkpoint in {}; the run starts from the beginning",
        checkpoint::folder(out).display()
    );
    None
}

/// Builds the simulation from the checkpoint at `path` and reopens the
/// outputs where it left them.
fn resume_from<const D: usize>(
    case: &Resolved,
    file: &str,
    path: &Path,
    columns: &[String],
    outs: (&Path, u64, usize, bool),
) -> Result<(Simulation<D>, Schedule, Outputs)> {
    let (out, case_hash, keep, check_hash) = outs;
    let bytes = std::fs::read(path)?;
    let (h, payload) = checkpoint::decode_file(&bytes)?;
    if h.dim != D as u32 {
        return Err(CheckpointError::Dim(h.dim, D as u32).into());
    }
    if check_hash && h.case_hash != case_hash {
        return Err(CheckpointError::Case(h.case_hash, case_hash).into());
    }
    let mut sim = build::simulation::<D>(case, file)?;
    let mut d = Decoder::of_version(payload, h.version);
    let (sched, hist_len, entries) = Schedule::load(&mut d)?;
    sim.restore_state(&mut d)?;
    let mut monitor = DropletMonitor::new(case);
    if d.bool()? != monitor.is_some() {
        return Err(CheckpointError::Payload("the droplet monitor".into()).into());
    }
    if let Some(m) = monitor.as_mut() {
        m.load_state(&mut d)?;
    }
    d.finish()?;
    let last_frame = entries.last().map_or(f64::NEG_INFINITY, |e| e.0);
    let comm = crate::parallel::world();
    let files = if comm.is_root() {
        HistoryWriter::resume(&out.join("history.csv"), columns, hist_len)
            .and_then(|h| {
                Ok((
                    h,
                    PvdWriter::with_entries(&out.join("frames.pvd"), entries)?,
                ))
            })
            .map(Some)
            .map_err(anyhow::Error::from)
    } else {
        Ok(None)
    };
    let (hist, pvd) = agree(comm, files)?.unzip();
    Ok((
        sim,
        sched,
        Outputs {
            out: out.to_path_buf(),
            hist,
            last_frame,
            pvd,
            monitor,
            case_hash,
            keep,
        },
    ))
}

/// Stops every rank when one failed (a collective call): the failing rank
/// returns its own error, the others say where to look.
fn agree<T>(comm: &crate::parallel::Comm, r: Result<T>) -> Result<T> {
    if comm.any(r.is_err()) {
        r.and_then(|_| {
            Err(anyhow::anyhow!(
                "stopped: another MPI rank failed (see its message)"
            ))
        })
    } else {
        r
    }
}

/// Takes the folder's lock and applies `start` to what it holds.
fn prepare_folder(out: &Path, start: Start) -> Result<std::fs::File> {
    let lock = lock_folder(out)?;
    match start {
        Start::Fresh if holds_run(out) => {
            return Err(RunError::Folder(format!(
                "{0} holds another run (case.toml, history.csv or checkpoints/): `dropsph run --resume {0}` continues it, `--overwrite` replaces it, or choose another --out",
                out.display()
            ))
            .into());
        }
        Start::Overwrite => {
            for f in RUN_FILES {
                let p = out.join(f);
                if p.is_dir() {
                    std::fs::remove_dir_all(&p)
                } else if p.exists() {
                    std::fs::remove_file(&p)
                } else {
                    Ok(())
                }
                .with_context(|| format!("cannot remove {} (--overwrite)", p.display()))?;
            }
            // the diagnostic frames of a parallel run: diverged_rNNNN.vtu
            for e in std::fs::read_dir(out)?.flatten() {
                let name = e.file_name().to_string_lossy().into_owned();
                if name.starts_with("diverged_r") && name.ends_with(".vtu") {
                    std::fs::remove_file(e.path())
                        .with_context(|| format!("cannot remove {name} (--overwrite)"))?;
                }
            }
            std::fs::create_dir_all(out.join("frames"))?;
        }
        _ => {}
    }
    Ok(lock)
}

/// The output and checkpoint intervals of a case (`case.*`, their
/// defaults filled in), with the end time.
struct Intervals {
    t_end: f64,
    hist: f64,
    frame: f64,
    ckpt: f64,
    wall_ckpt: f64,
    keep: usize,
}

impl Intervals {
    fn of(case: &Resolved) -> Self {
        let o = &case.output;
        Intervals {
            t_end: case.case.end_time,
            hist: o.history_interval,
            frame: o.frame_interval,
            ckpt: o.checkpoint_interval,
            wall_ckpt: o.checkpoint_wall_interval,
            keep: o.checkpoints_kept,
        }
    }
}

/// A new run: the simulation built from the case, history.csv created,
/// the first row, frame and checkpoint written.
fn start_fresh<const D: usize>(
    case: &Resolved,
    file: &str,
    out: &Path,
    columns: &[String],
    iv: &Intervals,
    case_hash: u64,
) -> Result<(Simulation<D>, Schedule, Outputs, PathBuf)> {
    let comm = crate::parallel::world();
    let root = comm.is_root();
    let infinite_if_zero = |x: f64| if x > 0.0 { x } else { f64::INFINITY };
    let sim = build::simulation::<D>(case, file)?;
    let mut sched = Schedule {
        next_hist: iv.hist,
        next_frame: infinite_if_zero(iv.frame),
        next_checkpoint: infinite_if_zero(iv.ckpt),
        frames: 0,
        meter: FluxMeter::default(),
    };
    let hist = if root {
        HistoryWriter::create(&out.join("history.csv"), columns)
            .map(Some)
            .map_err(anyhow::Error::from)
    } else {
        Ok(None)
    };
    let hist = agree(comm, hist)?;
    let mut o = Outputs {
        out: out.to_path_buf(),
        hist,
        pvd: root.then(|| PvdWriter::new(&out.join("frames.pvd"))),
        last_frame: f64::NEG_INFINITY,
        monitor: DropletMonitor::new(case),
        case_hash,
        keep: iv.keep,
    };
    o.row(&sim, &mut sched.meter)?;
    o.frame(&sim, &mut sched.frames)?;
    let first = o.checkpoint(&sim, &sched)?;
    Ok((sim, sched, o, first))
}

/// The error of a run that diverged: the message of `e`, the fluids, the
/// diagnostic frame written (per rank in a parallel run) and how to go on
/// from the last good checkpoint.
fn diverged<const D: usize>(
    sim: &Simulation<D>,
    case: &Resolved,
    file: &str,
    out: &Path,
    e: crate::sim::SimError,
    last_checkpoint: &Option<PathBuf>,
) -> anyhow::Error {
    let comm = crate::parallel::world();
    let diag = if comm.is_parallel() {
        out.join(format!("diverged_r{:04}.vtu", comm.rank()))
    } else {
        out.join("diverged.vtu")
    };
    let frame = match write_frame(sim, &diag) {
        Ok(()) => format!("the state as it diverged: {}", diag.display()),
        Err(w) => format!("the diagnostic frame could not be written: {w}"),
    };
    let names: Vec<String> = case
        .fluid
        .iter()
        .enumerate()
        .map(|(i, f)| format!("{i} = {}", f.name))
        .collect();
    // the regions of the levels are not `case.*` or `numerics.*`: a resume
    // cannot change them
    let next = if matches!(e, crate::sim::SimError::LeftFineLevel { .. }) {
        "run the case again with a larger region of level 0 (`droplet.fine_region` or `refinement.region`; with following boxes, a longer channel, the drop farther from the outlet or more room in the fixed box, `droplet.drift`)".to_string()
    } else {
        format!(
            "to continue from it with other numerics: dropsph run --resume {} --set numerics.cfl=<smaller>",
            out.display()
        )
    };
    RunError::Unstable(format!(
        "{file}: {e}\n  fluids: {}\n  {frame}\n  last good checkpoint: {}\n  {next}",
        names.join(", "),
        last_checkpoint
            .as_ref()
            .map_or("none".into(), |p| p.display().to_string()),
    ))
    .into()
}

/// The terminal's progress bar (rank 0, when asked for) with the step
/// rate it shows.
struct Bar {
    bar: Option<indicatif::ProgressBar>,
    last: (std::time::Instant, u64),
    rate: f64,
}

impl Bar {
    fn new(opts: &RunOptions, root: bool, step: u64) -> Self {
        let bar = (opts.progress && root).then(|| {
            let b = indicatif::ProgressBar::new(1000);
            b.set_style(
                indicatif::ProgressStyle::with_template(
                    "{bar:40} {percent:>3}% t = {msg} [{elapsed_precise} < {eta_precise}]",
                )
                .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
            );
            b
        });
        Bar {
            bar,
            last: (std::time::Instant::now(), step),
            rate: 0.0,
        }
    }

    fn update(&mut self, t: f64, t_end: f64, step: u64) {
        if let Some(b) = &self.bar {
            let el = self.last.0.elapsed().as_secs_f64();
            if el > 0.5 {
                self.rate = (step - self.last.1) as f64 / el;
                self.last = (std::time::Instant::now(), step);
            }
            b.set_position((1000.0 * t / t_end) as u64);
            b.set_message(format!(
                "{t:.4e} s of {t_end:.4e} s, step {step}, {:.0} steps/s",
                self.rate
            ));
        }
    }
}

fn run_d<const D: usize>(case: &Resolved, file: &str, opts: &RunOptions) -> Result<RunSummary> {
    let wall = std::time::Instant::now();
    let out = &opts.out;
    let comm = crate::parallel::world();
    let root = comm.is_root();
    let lock = if root {
        prepare_folder(out, opts.start).map(Some)
    } else {
        Ok(None)
    };
    let _lock = agree(comm, lock)?;
    let case_text = case.to_toml();
    let case_hash = checkpoint::fnv1a(case_text.as_bytes());
    let written = if root {
        crate::output::atomic::write_atomic(&out.join("case.toml"), case_text.as_bytes())
            .map_err(anyhow::Error::from)
    } else {
        Ok(())
    };
    agree(comm, written)?;
    // a droplet case's columns come first (fixed names, see measure::droplet)
    let mut columns = DropletMonitor::new(case)
        .map(|m| m.columns())
        .unwrap_or_default();
    columns.extend(history_columns(case));
    let iv = Intervals::of(case);
    let (t_end, wall_ckpt, keep) = (iv.t_end, iv.wall_ckpt, iv.keep);

    let (resumed_from, state) = match opts.start {
        Start::Resume { case_changed } => {
            match newest_usable::<D>(case, file, &columns, (out, case_hash, keep, !case_changed)) {
                Some((path, s)) => (Some(path), Some(s)),
                None => (None, None),
            }
        }
        _ => (None, None),
    };
    if let Some((sim, _, _)) = &state
        && sim.t >= t_end * (1.0 - 1e-12)
    {
        return Err(RunError::Folder(format!(
            "the run in {0} has finished (t = {1:e} s = case.end_time); nothing to continue. To run it further: dropsph run --resume {0} --set case.end_time=<later>",
            out.display(),
            sim.t
        ))
        .into());
    }
    let mut last_checkpoint = resumed_from.clone();
    let (mut sim, mut sched, mut o) = match state {
        Some(mut s) => {
            if matches!(opts.start, Start::Resume { case_changed: true }) {
                s.1.retime(s.0.t, &iv);
            }
            s
        }
        None => {
            let (sim, sched, o, first) = start_fresh(case, file, out, &columns, &iv, case_hash)?;
            last_checkpoint = Some(first);
            (sim, sched, o)
        }
    };
    if root {
        let _ = std::fs::remove_file(out.join("diverged.vtu"));
    }
    let mut bar = Bar::new(opts, root, sim.step);
    let mut log = ProgressLog::new(&sim, opts.log_interval);
    let mut last_wall_ckpt = std::time::Instant::now();
    let mut ending = Ending::Finished;
    let mut saved_at = sim.step;
    while sim.t < t_end * (1.0 - 1e-12) {
        let target = sched.next_hist.min(sched.next_frame).min(t_end);
        if let Err(e) = sim.step(Some(target)) {
            if let Some(b) = &bar.bar {
                b.abandon();
            }
            return Err(diverged(&sim, case, file, out, e, &last_checkpoint));
        }
        let by_time = sched.write_due(&mut o, &sim, &iv)?;
        // every rank decides with rank 0's clock
        let by_wall = comm
            .any(root && wall_ckpt > 0.0 && last_wall_ckpt.elapsed().as_secs_f64() >= wall_ckpt);
        if by_time || by_wall {
            last_checkpoint = Some(o.checkpoint(&sim, &sched)?);
            last_wall_ckpt = std::time::Instant::now();
            saved_at = sim.step;
        }
        bar.update(sim.t, t_end, sim.step);
        log.maybe_print(&sim, t_end);
        if comm.any(opts.stop.load(Ordering::SeqCst)) {
            if root {
                eprintln!(
                    "\nsignal: stopping after this step, writing a checkpoint and the current frame (again: exit at once)"
                );
            }
            ending = Ending::Interrupted;
            break;
        }
    }
    if let Some(p) = o.close(&sim, &mut sched, ending, saved_at)? {
        last_checkpoint = Some(p);
    }
    if let Some(b) = bar.bar {
        b.finish();
    }
    let mut counts = [
        sim.p.n_owned as i64,
        (sim.p.n_owned - sim.p.n_fluid()) as i64,
    ];
    comm.sum_i64(&mut counts);
    Ok(RunSummary {
        ending,
        steps: sim.step,
        t: sim.t,
        particles: counts[0] as usize,
        wall_particles: counts[1] as usize,
        frames: sched.frames,
        wall_s: wall.elapsed().as_secs_f64(),
        resumed_from,
        last_checkpoint,
    })
}

/// The plain progress line of a run whose stderr is not a terminal: every
/// `interval` seconds of wall time, rank 0's clock deciding for all (the
/// sums are collective). The mass error is that of the fluid mass against
/// what crossed the open faces since this process started.
struct ProgressLog {
    interval: f64,
    last: std::time::Instant,
    start: (std::time::Instant, u64, f64),
    /// The step and the neighbour-list rebuilds at the last line.
    counts: (u64, u64),
    mass_ref: f64,
}

impl ProgressLog {
    fn new<const D: usize>(sim: &Simulation<D>, interval: f64) -> Self {
        let mass_ref = if interval > 0.0 {
            Self::balance(sim, sim.diagnostics().mass)
        } else {
            0.0
        };
        let now = std::time::Instant::now();
        ProgressLog {
            interval,
            last: now,
            start: (now, sim.step, sim.t),
            counts: (sim.step, sim.search.rebuilds),
            mass_ref,
        }
    }

    /// Fluid mass minus what came in plus what went out, given the fluid
    /// mass (collective).
    fn balance<const D: usize>(sim: &Simulation<D>, mass: f64) -> f64 {
        let st = sim.open.global_stats();
        mass - st.mass_in + st.mass_out
    }

    fn maybe_print<const D: usize>(&mut self, sim: &Simulation<D>, t_end: f64) {
        if self.interval <= 0.0 {
            return;
        }
        let comm = crate::parallel::world();
        if !comm.any(comm.is_root() && self.last.elapsed().as_secs_f64() >= self.interval) {
            return;
        }
        self.last = std::time::Instant::now();
        let d = sim.diagnostics();
        let max_v = d.max_speed;
        let err = (Self::balance(sim, d.mass) - self.mass_ref) / self.mass_ref.abs().max(1e-300);
        if !comm.is_root() {
            return;
        }
        let wall = self.start.0.elapsed().as_secs_f64();
        let steps_s = (sim.step - self.start.1) as f64 / wall.max(1e-9);
        let eta = (t_end - sim.t) * wall / (sim.t - self.start.2).max(1e-300);
        let hms = |s: f64| {
            let s = s.max(0.0).round() as u64;
            format!("{}:{:02}:{:02}", s / 3600, s / 60 % 60, s % 60)
        };
        // steps per neighbour-list rebuild since the last line
        let per =
            (sim.step - self.counts.0) as f64 / (sim.search.rebuilds - self.counts.1).max(1) as f64;
        self.counts = (sim.step, sim.search.rebuilds);
        eprintln!(
            "t = {:.4e} s ({:.1} %), step {}, {:.1} steps/s, {:.1} steps per list rebuild, ETA {}, dt {:.3e} s, max |v| {:.4e} m/s, mass error {:.1e}",
            sim.t,
            100.0 * sim.t / t_end,
            sim.step,
            steps_s,
            per,
            hms(eta),
            sim.dt_last(),
            max_v,
            err
        );
    }
}
