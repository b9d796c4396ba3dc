//! `dropsph sweep`: many runs of one base case (or of a base file per
//! case), in parallel processes,
//! resumable, with one combined CSV.
//!
//! ```toml
//! [sweep]
//! name = "hsiang-faeth"
//! base = "../paper/fuel-u22.5.toml"   # relative to this file
//! set = ["case.dim=2"]                # overrides for every case
//!
//! [[sweep.case]]
//! name = "we2-oh0.1"
//! we = 2.0          # sets droplet.u0 from We = ρ_g u0² d0 / σ
//! oh = 0.1          # sets the liquid's viscosity from Oh = μ / sqrt(ρ σ d0)
//! set = []          # more overrides for this case
//! base = "../paper/water-u22.5.toml"  # optional: this case's own base file
//! ```
//!
//! Each case runs as `dropsph run BASE --out DIR/<name> --set …` in its own
//! process (`--jobs` at once, the cores shared between them), so a crash
//! of one leaves the others. A case whose folder holds a `summary.json`
//! is finished and is not run again; an interrupted one is run from the
//! start. At the end `DIR/sweep.csv` holds one row per finished case: its
//! name, We, Oh and the numbers of its `summary.json`.

use crate::case::Case;
use anyhow::{Context, Result, bail};
use serde::Deserialize;
use std::path::{Path, PathBuf};

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SweepFile {
    pub sweep: Sweep,
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Sweep {
    pub name: String,
    pub base: String,
    #[serde(default)]
    pub set: Vec<String>,
    pub case: Vec<SweepCase>,
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SweepCase {
    pub name: String,
    /// This case's base case file (relative to the sweep file), instead of
    /// `sweep.base`.
    #[serde(default)]
    pub base: Option<String>,
    #[serde(default)]
    pub we: Option<f64>,
    #[serde(default)]
    pub oh: Option<f64>,
    #[serde(default)]
    pub set: Vec<String>,
}

/// A case of the sweep, ready to run.
#[derive(Clone, Debug)]
pub struct Job {
    pub name: String,
    /// The case file it runs.
    pub base: PathBuf,
    pub sets: Vec<String>,
    pub out: PathBuf,
}

/// Reads a sweep file and turns every case into the overrides of its run;
/// `extra` are applied to every case first. Errors name the file and key.
pub fn plan(path: &Path, out: &Path, extra: &[String]) -> Result<(PathBuf, Vec<Job>)> {
    let file = path.display().to_string();
    let text = std::fs::read_to_string(path).with_context(|| format!("cannot read {file}"))?;
    let sf: SweepFile =
        toml::from_str(&text).map_err(|e| anyhow::anyhow!("{file}: {}", e.to_string().trim()))?;
    let dir = path.parent().unwrap_or_else(|| Path::new("."));
    let sweep_base = dir.join(&sf.sweep.base);
    if sf.sweep.case.is_empty() {
        bail!("{file}: table `sweep.case`: at least one case is needed");
    }
    let mut jobs = Vec::new();
    for (i, c) in sf.sweep.case.iter().enumerate() {
        if c.name.is_empty() || c.name.contains(['/', '\\']) || c.name.starts_with('.') {
            bail!(
                "{file}: key `sweep.case[{i}].name`: must be a plain folder name (got {:?})",
                c.name
            );
        }
        if sf.sweep.case[..i].iter().any(|o| o.name == c.name) {
            bail!(
                "{file}: key `sweep.case[{i}].name`: {:?} is used twice",
                c.name
            );
        }
        let base = c.base.as_ref().map_or(sweep_base.clone(), |b| dir.join(b));
        let mut sets: Vec<String> = sf.sweep.set.clone();
        sets.extend(extra.iter().cloned());
        // the base case as this case sees it, for We and Oh
        let probe =
            Case::load(&base, &sets).map_err(|e| anyhow::anyhow!("{file}: the base case: {e}"))?;
        let d = probe.droplet.as_ref().ok_or_else(|| {
            anyhow::anyhow!(
                "{file}: key `sweep.base` (or the case's `base`): {} has no [droplet] table",
                base.display()
            )
        })?;
        let liquid = probe.fluid_index(&d.liquid).unwrap_or(0);
        let gas = probe.fluid_index(&d.gas).unwrap_or(0);
        let sigma = probe.sigma(liquid, gas).unwrap_or(0.0);
        let (rho_g, rho_l) = (probe.fluid[gas].density, probe.fluid[liquid].density);
        if let Some(we) = c.we {
            if !(we > 0.0 && we.is_finite()) || sigma <= 0.0 {
                bail!(
                    "{file}: key `sweep.case[{i}].we`: must be positive (and σ of the drop positive)"
                );
            }
            let u0 = (we * sigma / (rho_g * d.d0)).sqrt();
            sets.push(format!("droplet.u0={u0:?}"));
        }
        if let Some(oh) = c.oh {
            if !(oh > 0.0 && oh.is_finite()) || sigma <= 0.0 {
                bail!("{file}: key `sweep.case[{i}].oh`: must be positive");
            }
            let mu = oh * (rho_l * sigma * d.d0).sqrt();
            sets.push(format!("fluid.{liquid}.viscosity={mu:?}"));
        }
        sets.extend(c.set.iter().cloned());
        sets.push(format!("case.name=\"{}\"", c.name));
        // validate now, not hours later
        Case::load(&base, &sets).map_err(|e| anyhow::anyhow!("{file}: case {:?}: {e}", c.name))?;
        jobs.push(Job {
            name: c.name.clone(),
            base,
            sets,
            out: out.join(&c.name),
        });
    }
    Ok((sweep_base, jobs))
}

/// Whether a case's folder holds a finished run.
pub fn finished(job: &Job) -> bool {
    job.out.join("summary.json").is_file()
}

/// The defaults that the finished run in `dir` predates: for each, what
/// it ran with, and the `--set` that keeps it for all the sweep's cases.
/// A case.toml written before a default changed lacks the key (the run
/// went on as it started, `run --resume`).
fn predated_defaults(dir: &Path) -> Vec<(&'static str, &'static str)> {
    let Ok(c) = Case::load(&dir.join("case.toml"), &[]) else {
        return Vec::new();
    };
    let rules: [(bool, &str, &str); 3] = [
        (
            c.summed_before_continuity_gas(),
            "the summed gas density (no `numerics.density`: before 3D runs with several fluids took \"continuity-gas\" by default, stop 29)",
            "numerics.density=summation",
        ),
        (
            c.unbalanced_before_csf_balance(),
            "no CSF balance (no `numerics.csf_balance`: before the surface force's net was taken off by default, stop 38, which lowers a 3D drop's early drag by 12-16 % at 8-12 per d0)",
            "numerics.csf_balance=false",
        ),
        (
            // (a run that predates continuity-gas summed the gas: no relaxation)
            c.unrelaxed_before_interface_relaxation() && !c.summed_before_continuity_gas(),
            "the gas's continued density next to the liquid (no `numerics.interface_relaxation`: before it relaxed to its number density by default, stop 41, which changes a 3D drop's early drag by up to 40 % at 12 per d0)",
            "numerics.interface_relaxation=0",
        ),
    ];
    rules
        .into_iter()
        .filter(|r| r.0)
        .map(|(_, what, set)| (what, set))
        .collect()
}

/// How a sweep's runs ended.
#[derive(Debug, Default)]
pub struct Outcome {
    /// Cases whose run failed.
    pub failed: Vec<String>,
    /// Cases stopped by a signal (they continue from their checkpoint
    /// when the sweep is run again).
    pub stopped: Vec<String>,
}

/// Runs the unfinished jobs, `parallel` processes at once, each with
/// `threads` rayon threads. Once `stop` is set (SIGINT or SIGTERM to the
/// sweep) no case is started, each running case gets one SIGINT and ends
/// after writing its checkpoint, and the sweep waits for them. The cases
/// run in their own process groups, so a Ctrl-C in the terminal reaches
/// them only through the sweep, once (a second signal would make a case
/// exit without its checkpoint).
pub fn run_all(
    jobs: &[Job],
    parallel: usize,
    threads: usize,
    stop: &std::sync::atomic::AtomicBool,
) -> Result<Outcome> {
    use std::os::unix::process::CommandExt;
    use std::sync::atomic::Ordering;
    let exe = std::env::current_exe().context("cannot find the dropsph executable")?;
    let mut pending: Vec<&Job> = jobs.iter().filter(|j| !finished(j)).collect();
    for j in jobs.iter().filter(|j| finished(j)) {
        eprintln!("sweep: {} finished before, skipped", j.name);
        for (what, set) in predated_defaults(&j.out) {
            eprintln!(
                "sweep: warning: {} ran with {what}; the cases started now take the new default. Delete {} to run it again with it, or add {set} to the sweep's set for all",
                j.name,
                j.out.display()
            );
        }
    }
    pending.reverse();
    let mut running: Vec<(String, std::process::Child)> = Vec::new();
    let mut out = Outcome::default();
    let mut forwarded = false;
    while !pending.is_empty() || !running.is_empty() {
        if stop.load(Ordering::SeqCst) {
            pending.clear();
            if !forwarded {
                forwarded = true;
                for (name, child) in &running {
                    eprintln!("sweep: stopping {name} (it writes a checkpoint)");
                    // SAFETY: kill(2) on our own child's pid
                    unsafe {
                        libc::kill(child.id() as libc::pid_t, libc::SIGINT);
                    }
                }
            }
        }
        while running.len() < parallel.max(1)
            && !stop.load(Ordering::SeqCst)
            && let Some(j) = pending.pop()
        {
            std::fs::create_dir_all(&j.out)?;
            let log = std::fs::OpenOptions::new()
                .create(true)
                .append(true)
                .open(j.out.join("run.log"))?;
            let mut cmd = std::process::Command::new(&exe);
            if crate::checkpoint::list(&j.out).is_empty() {
                // nothing to continue: a new run (replacing a partial one)
                cmd.arg("run")
                    .arg(&j.base)
                    .arg("--out")
                    .arg(&j.out)
                    .arg("--overwrite");
                for s in &j.sets {
                    cmd.arg("--set").arg(s);
                }
            } else {
                // a case stopped earlier continues from its checkpoint
                cmd.arg("run").arg("--resume").arg(&j.out);
            }
            cmd.env("RAYON_NUM_THREADS", threads.max(1).to_string())
                .process_group(0)
                .stdout(log.try_clone()?)
                .stderr(log);
            eprintln!("sweep: {} started", j.name);
            running.push((j.name.clone(), cmd.spawn()?));
        }
        std::thread::sleep(std::time::Duration::from_millis(200));
        let mut k = 0;
        while k < running.len() {
            if let Some(status) = running[k].1.try_wait()? {
                let (name, _) = running.remove(k);
                if status.success() {
                    eprintln!("sweep: {name} finished");
                } else if forwarded && matches!(status.code(), Some(130) | Some(143)) {
                    eprintln!("sweep: {name} stopped at its checkpoint");
                    out.stopped.push(name);
                } else {
                    eprintln!("sweep: {name} FAILED ({status}); see its run.log");
                    out.failed.push(name);
                }
            } else {
                k += 1;
            }
        }
    }
    Ok(out)
}

/// Writes `sweep.csv` from the finished cases' summary.json (numbers and
/// booleans, in the order of the first summary's keys).
pub fn combine(jobs: &[Job], path: &Path) -> Result<usize> {
    let mut header: Vec<String> = Vec::new();
    let mut rows = Vec::new();
    for j in jobs.iter().filter(|j| finished(j)) {
        let text = std::fs::read_to_string(j.out.join("summary.json"))?;
        let v: serde_json::Value = serde_json::from_str(&text)
            .with_context(|| format!("{}: not valid JSON", j.out.join("summary.json").display()))?;
        let obj = v.as_object().cloned().unwrap_or_default();
        if header.is_empty() {
            header = obj
                .iter()
                .filter(|(_, x)| x.is_number() || x.is_boolean() || x.is_null())
                .map(|(k, _)| k.clone())
                .collect();
        }
        let mut row = vec![j.name.clone()];
        for k in &header {
            row.push(match obj.get(k) {
                Some(serde_json::Value::Number(n)) => n
                    .as_f64()
                    .map_or_else(|| n.to_string(), |f| format!("{f:e}")),
                Some(serde_json::Value::Bool(b)) => b.to_string(),
                _ => "nan".into(),
            });
        }
        rows.push(row);
    }
    // RFC 4180: a case name with a comma or a quote is quoted
    let mut w = csv::Writer::from_writer(Vec::new());
    w.write_record(std::iter::once("case").chain(header.iter().map(String::as_str)))?;
    for r in &rows {
        w.write_record(r)?;
    }
    let out = w
        .into_inner()
        .map_err(|e| anyhow::anyhow!("sweep.csv: {e}"))?;
    crate::output::atomic::write_atomic(path, &out)?;
    Ok(rows.len())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The keys that `predated_defaults` finds missing in a case.toml.
    fn predated(dir: &Path, text: &str) -> Vec<&'static str> {
        std::fs::write(dir.join("case.toml"), text).unwrap();
        assert!(Case::load(&dir.join("case.toml"), &[]).is_ok(), "{text}");
        predated_defaults(dir).into_iter().map(|r| r.1).collect()
    }

    #[test]
    fn a_run_without_a_later_default_key_is_told_apart() {
        let dir = std::env::temp_dir().join(format!("dropsph-legacy-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        let base = include_str!("../cases/default.toml");
        let d3 = base.replace("dim = 2", "dim = 3");
        let (density, balance, relax) = (
            "numerics.density=summation",
            "numerics.csf_balance=false",
            "numerics.interface_relaxation=0",
        );
        for (text, keys) in [
            // 2D, summed: only the balance applies
            (base.to_string(), vec![balance]),
            (
                base.to_string() + "\n[numerics]\ncsf_balance = false\n",
                vec![],
            ),
            (
                base.to_string() + "\n[numerics]\ncsf_balance = true\n",
                vec![],
            ),
            // 3D without a density key: it summed, as before stop 29
            (d3.clone(), vec![density, balance]),
            (
                d3.clone() + "\n[numerics]\ndensity = \"summation\"\ncsf_balance = true\n",
                vec![],
            ),
            (
                d3.clone() + "\n[numerics]\ndensity = \"continuity-gas\"\ncsf_balance = true\n",
                vec![relax],
            ),
            (
                d3.clone()
                    + "\n[numerics]\ndensity = \"continuity-gas\"\ncsf_balance = true\ninterface_relaxation = 0.0\n",
                vec![],
            ),
            (
                d3.clone()
                    + "\n[numerics]\ndensity = \"continuity-gas\"\ncsf_balance = true\ninterface_diffusion = true\n",
                vec![],
            ),
        ] {
            assert_eq!(predated(&dir, &text), keys, "{text}");
        }
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn sweep_csv_quotes_a_case_name_with_a_comma() {
        let dir = std::env::temp_dir().join(format!("dropsph-combine-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let mut jobs = Vec::new();
        for (name, we) in [("We 2, Oh 0.05", 2.0), ("plain \"q\"", 3.0)] {
            let out = dir.join(name);
            std::fs::create_dir_all(&out).unwrap();
            std::fs::write(
                out.join("summary.json"),
                format!("{{\"we\": {we}, \"note\": \"x\"}}"),
            )
            .unwrap();
            jobs.push(Job {
                name: name.into(),
                base: PathBuf::new(),
                sets: Vec::new(),
                out,
            });
        }
        let path = dir.join("sweep.csv");
        assert_eq!(combine(&jobs, &path).unwrap(), 2);
        let mut r = csv::Reader::from_path(&path).unwrap();
        assert_eq!(r.headers().unwrap(), vec!["case", "we"]);
        let rows: Vec<csv::StringRecord> = r.records().map(|x| x.unwrap()).collect();
        assert_eq!(&rows[0][0], "We 2, Oh 0.05");
        assert_eq!(rows[0][1].parse::<f64>().unwrap(), 2.0);
        assert_eq!(&rows[1][0], "plain \"q\"");
        let _ = std::fs::remove_dir_all(&dir);
    }
}
