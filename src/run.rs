//! Drives a case: output folder, time loop with samplers, progress bar,
//! clean stop on Ctrl-C.
//!
//! The output folder holds `case.toml` (the resolved case), `history.csv`
//! (one row per `history_interval`), `frames/frame_NNNNN.vtu` and
//! `frames.pvd` (ParaView opens the series), written atomically.

use crate::case::{Case, build};
use crate::measure::droplet::DropletMonitor;
use crate::output::{csv::HistoryWriter, pvd::PvdWriter, vtu};
use crate::sim::Simulation;
use crate::vector::to3;
use anyhow::{Context, Result};
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

/// How a run ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Ending {
    Finished,
    /// Stopped by a signal after writing the current frame.
    Interrupted,
}

#[derive(Clone, Debug)]
pub struct RunOptions {
    pub out: PathBuf,
    pub progress: bool,
    /// Set by a signal handler; the run stops at the next step.
    pub stop: Arc<AtomicBool>,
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
}

/// Runs a resolved case into `opts.out`.
pub fn run_case(case: &Case, file: &str, opts: &RunOptions) -> Result<RunSummary> {
    match case.case.dim {
        2 => run_d::<2>(case, file, opts),
        3 => run_d::<3>(case, file, opts),
        d => anyhow::bail!("{file}: key `case.dim`: must be 2 or 3 (got {d})"),
    }
}

/// Column names of history.csv after `t` and `step`.
pub fn history_columns(case: &Case) -> Vec<String> {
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
    let st = &sim.open.stats;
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
        sim.wall_crossings as f64,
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
    for ph in &d.per_phase {
        r.extend_from_slice(&[ph.volume, ph.mass]);
        r.extend_from_slice(&ph.centroid);
        r.extend_from_slice(&ph.velocity);
        r.extend_from_slice(&[ph.kinetic_energy, ph.mean_pressure]);
    }
    r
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
    use vtu::{Field, FieldValues::*};
    vtu::write_vtu(
        path,
        &pts,
        &[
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
        ],
    )
}

fn run_d<const D: usize>(case: &Case, file: &str, opts: &RunOptions) -> Result<RunSummary> {
    let wall = std::time::Instant::now();
    let out = &opts.out;
    std::fs::create_dir_all(out.join("frames"))
        .with_context(|| format!("cannot create the output folder {}", out.display()))?;
    crate::output::atomic::write_atomic(&out.join("case.toml"), case.to_toml().as_bytes())?;
    let mut sim = build::simulation::<D>(case, file)?;
    // a droplet case's columns come first (fixed names, see measure::droplet)
    let mut monitor = DropletMonitor::new(case);
    let mut columns = monitor.as_ref().map(|m| m.columns()).unwrap_or_default();
    columns.extend(history_columns(case));
    let mut hist = HistoryWriter::create(&out.join("history.csv"), &columns)?;
    let mut row = |sim: &Simulation<D>, meter: &mut FluxMeter| -> Vec<f64> {
        let mut r = vec![sim.t];
        if let Some(m) = monitor.as_mut() {
            r.extend(m.row(sim));
        }
        r.extend(&history_row(sim, meter)[1..]);
        r
    };
    let mut pvd = PvdWriter::new(&out.join("frames.pvd"));
    let t_end = case.case.end_time;
    let dt_hist = case.case.history_interval.unwrap_or(t_end / 200.0);
    let dt_frame = case.case.frame_interval.unwrap_or(t_end / 20.0);
    let mut frames = 0usize;
    let write = |sim: &Simulation<D>, pvd: &mut PvdWriter, frames: &mut usize| -> Result<()> {
        let name = format!("frame_{:05}.vtu", *frames);
        write_frame(sim, &out.join("frames").join(&name))?;
        pvd.add(sim.t, &format!("frames/{name}"))?;
        *frames += 1;
        Ok(())
    };
    let mut meter = FluxMeter::default();
    hist.append(&row(&sim, &mut meter))?;
    write(&sim, &mut pvd, &mut frames)?;
    let mut next_hist = dt_hist;
    let mut next_frame = if dt_frame > 0.0 {
        dt_frame
    } else {
        f64::INFINITY
    };
    let bar = if opts.progress {
        let b = indicatif::ProgressBar::new(1000);
        b.set_style(
            indicatif::ProgressStyle::with_template(
                "{bar:40} {percent:>3}% t = {msg} [{elapsed_precise} < {eta_precise}]",
            )
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
        );
        Some(b)
    } else {
        None
    };
    let mut last_steps = (std::time::Instant::now(), 0u64);
    let mut rate = 0.0;
    let mut ending = Ending::Finished;
    while sim.t < t_end * (1.0 - 1e-12) {
        let target = next_hist.min(next_frame).min(t_end);
        sim.step(Some(target))
            .map_err(|e| anyhow::anyhow!("{file}: {e}"))?;
        let close = |a: f64, b: f64| (a - b).abs() <= 1e-9 * b.abs().max(1e-300);
        if sim.t >= next_hist || close(sim.t, next_hist) || close(sim.t, t_end) {
            hist.append(&row(&sim, &mut meter))?;
            while next_hist <= sim.t * (1.0 + 1e-9) {
                next_hist += dt_hist;
            }
        }
        if sim.t >= next_frame || close(sim.t, next_frame) {
            write(&sim, &mut pvd, &mut frames)?;
            while next_frame <= sim.t * (1.0 + 1e-9) {
                next_frame += dt_frame;
            }
        }
        if let Some(b) = &bar {
            let el = last_steps.0.elapsed().as_secs_f64();
            if el > 0.5 {
                rate = (sim.step - last_steps.1) as f64 / el;
                last_steps = (std::time::Instant::now(), sim.step);
            }
            b.set_position((1000.0 * sim.t / t_end) as u64);
            b.set_message(format!(
                "{:.4e} s of {:.4e} s, step {}, {:.0} steps/s",
                sim.t, t_end, sim.step, rate
            ));
        }
        if opts.stop.load(Ordering::SeqCst) {
            ending = Ending::Interrupted;
            break;
        }
    }
    // the final state is always a frame
    if pvd.entries().last().is_none_or(|(t, _)| *t < sim.t) {
        write(&sim, &mut pvd, &mut frames)?;
    }
    if let Some(m) = &monitor {
        let json = serde_json::to_string_pretty(&m.summary())?;
        crate::output::atomic::write_atomic(&out.join("summary.json"), json.as_bytes())?;
        crate::report::run_report(out)?;
    }
    if let Some(b) = bar {
        b.finish();
    }
    Ok(RunSummary {
        ending,
        steps: sim.step,
        t: sim.t,
        particles: sim.p.n_owned,
        wall_particles: sim.p.n_owned - sim.p.n_fluid(),
        frames,
        wall_s: wall.elapsed().as_secs_f64(),
    })
}
