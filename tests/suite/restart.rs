//! Long runs that survive: checkpoint and resume bit for bit, signals,
//! SIGKILL at random moments, corrupt checkpoints, an unstable run, a full
//! disk, a folder already in use. Each test drives the `dropsph` binary as
//! a user would.

use crate::channels::{CHANNEL_2D, CHANNEL_3D, with};
use dropsph::output::csv::read_history;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

fn bin() -> &'static str {
    env!("CARGO_BIN_EXE_dropsph")
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("dropsph-restart-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

/// The 2D droplet channel (walls, inlet, outlet, the sudden load at
/// 6e-6 s) at 8 particles per diameter: ~800 steps, a checkpoint every
/// 2e-6 s.
fn channel_2d() -> Vec<String> {
    with(
        CHANNEL_2D,
        &[
            "droplet.relax_time=6e-6",
            "case.end_time=1.2e-5",
            "case.checkpoint_interval=2e-6",
            "case.checkpoints_kept=10",
        ],
    )
}

/// The same channel with the load at 2.3e-5 s (t*): ~2000 steps, a
/// checkpoint every 5e-6 s; the tests that need a long run (the SIGKILL
/// trials, the full disks, which are sized for its frames and checkpoints).
fn channel_2d_long() -> Vec<String> {
    with(
        CHANNEL_2D,
        &[
            "case.end_time=3e-5",
            "case.checkpoint_interval=5e-6",
            "case.checkpoints_kept=10",
        ],
    )
}

/// The 3D quarter channel to 3.5e-6 s: ~250 steps.
fn channel_3d() -> Vec<String> {
    with(
        CHANNEL_3D,
        &[
            "case.end_time=3.5e-6",
            "case.checkpoint_interval=1e-6",
            "case.checkpoints_kept=10",
        ],
    )
}

fn start(args: &[String], out: &Path) -> std::process::Child {
    Command::new(bin())
        .arg("run")
        .args(args)
        .arg("--out")
        .arg(out)
        .arg("--quiet")
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap()
}

fn run(args: &[String], out: &Path) -> Output {
    start(args, out).wait_with_output().unwrap()
}

fn resume(out: &Path) -> Output {
    // not --quiet: the tests read its "resumed from" message
    Command::new(bin())
        .args(["run", "--resume"])
        .arg(out)
        .output()
        .unwrap()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// history.csv, summary.json, frames.pvd and every frame of `b` are the
/// bytes of `a`.
fn assert_same_outputs(a: &Path, b: &Path) {
    // summary.json: droplet cases only
    let summary = a.join("summary.json").exists();
    for f in ["history.csv", "frames.pvd", "summary.json"] {
        if f == "summary.json" && !summary {
            continue;
        }
        let (x, y) = (std::fs::read(a.join(f)).unwrap(), std::fs::read(b.join(f)));
        assert!(
            y.as_ref().is_ok_and(|y| *y == x),
            "{f} of {} differs from {}",
            b.display(),
            a.display()
        );
    }
    let mut n = 0;
    for e in std::fs::read_dir(a.join("frames")).unwrap() {
        let name = e.unwrap().file_name();
        let x = std::fs::read(a.join("frames").join(&name)).unwrap();
        let y = std::fs::read(b.join("frames").join(&name)).unwrap();
        assert!(x == y, "frame {name:?} differs");
        n += 1;
    }
    assert!(n >= 2, "frames compared: {n}");
}

fn rows(dir: &Path) -> usize {
    read_history(&dir.join("history.csv")).map_or(0, |(_, r)| r.len())
}

fn signal(child: &std::process::Child, sig: i32) {
    // SAFETY: kill(2) on a child we spawned and have not reaped.
    unsafe {
        libc::kill(child.id() as i32, sig);
    }
}

/// Interrupts a run with SIGINT once a third of its rows are written,
/// resumes it, and compares every output with the uninterrupted run.
fn interrupt_and_resume(args: &[String], name: &str) {
    let a = tmp(&format!("{name}-a"));
    let o = run(args, &a);
    assert!(o.status.success(), "{}", stderr(&o));
    let total = rows(&a);
    let b = tmp(&format!("{name}-b"));
    let child = start(args, &b);
    let t0 = Instant::now();
    while rows(&b) < total / 3 && t0.elapsed() < Duration::from_secs(120) {
        std::thread::sleep(Duration::from_millis(10));
    }
    signal(&child, libc::SIGINT);
    let o = child.wait_with_output().unwrap();
    assert_eq!(o.status.code(), Some(130), "{}", stderr(&o));
    assert!(rows(&b) < total, "the run was stopped before its end");
    assert!(
        !b.join("summary.json").exists(),
        "an interrupted run has no summary"
    );
    let o = resume(&b);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stderr(&o).contains("resumed from"), "{}", stderr(&o));
    assert_same_outputs(&a, &b);
    for d in [a, b] {
        let _ = std::fs::remove_dir_all(d);
    }
}

#[test]
fn interrupted_and_resumed_2d_channel_is_byte_identical() {
    interrupt_and_resume(&channel_2d(), "sigint2d");
}

#[test]
fn interrupted_and_resumed_3d_channel_is_byte_identical() {
    interrupt_and_resume(&channel_3d(), "sigint3d");
}

/// A 3D run with two fluids written before the default density of such
/// runs became `continuity-gas` (stop 29) has no `numerics.density` in its
/// case.toml: it resumes with the summation it started with, bit for bit.
/// Runs `args` with the key `set` (`numerics.…=value`), then resumes a
/// copy from its first checkpoint with the line `line` taken out of its
/// case.toml (as an older binary wrote it): the resumed run must say
/// `note` and give the same outputs.
fn resumes_as_written_before(args: Vec<String>, set: &str, line: &str, note: &str, name: &str) {
    let mut args = args;
    args.extend(["--set".to_string(), set.to_string()]);
    let a = tmp(&format!("{name}-a"));
    let o = run(&args, &a);
    assert!(o.status.success(), "{}", stderr(&o));
    let b = tmp(&format!("{name}-b"));
    std::fs::create_dir_all(b.join("checkpoints")).unwrap();
    std::fs::create_dir_all(b.join("frames")).unwrap();
    for f in ["history.csv", "frames.pvd"] {
        std::fs::copy(a.join(f), b.join(f)).unwrap();
    }
    for e in std::fs::read_dir(a.join("frames")).unwrap() {
        let e = e.unwrap();
        std::fs::copy(e.path(), b.join("frames").join(e.file_name())).unwrap();
    }
    let text = std::fs::read_to_string(a.join("case.toml")).unwrap();
    assert!(text.contains(line), "{text}");
    std::fs::write(b.join("case.toml"), text.replace(line, "")).unwrap();
    // only the first checkpoint: the rest of the run is made again
    let mut ck: Vec<_> = std::fs::read_dir(a.join("checkpoints"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    ck.sort();
    assert!(ck.len() >= 3, "checkpoints: {ck:?}");
    std::fs::copy(
        &ck[0],
        b.join("checkpoints").join(ck[0].file_name().unwrap()),
    )
    .unwrap();
    let o = resume(&b);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stderr(&o).contains(note), "{}", stderr(&o));
    assert_same_outputs(&a, &b);
    for d in [a, b] {
        let _ = std::fs::remove_dir_all(d);
    }
}

#[test]
fn a_3d_run_from_before_the_continuity_gas_default_resumes_with_summation() {
    resumes_as_written_before(
        channel_3d(),
        "numerics.density=summation",
        "density = \"summation\"\n",
        "goes on with \"summation\"",
        "legacy",
    );
}

/// A 3D run written before `numerics.interface_relaxation` (stop 41) goes
/// on without the relaxation, as it started: the same outputs as the run
/// with it off throughout.
#[test]
fn a_3d_run_from_before_the_interface_relaxation_resumes_without_it() {
    resumes_as_written_before(
        channel_3d(),
        "numerics.interface_relaxation=0",
        "interface_relaxation = 0.0\n",
        "has no `numerics.interface_relaxation`",
        "unrelaxed",
    );
}

/// A run written before `numerics.csf_balance` (stop 38) goes on without
/// the balance, as it started: the same outputs as the run with the
/// balance off throughout.
#[test]
fn a_run_from_before_the_csf_balance_resumes_without_it() {
    resumes_as_written_before(
        channel_2d(),
        "numerics.csf_balance=false",
        "csf_balance = false\n",
        "goes on without",
        "unbalanced",
    );
}

/// A frame interval shortened on resume (`--set case.frame_interval=…`)
/// takes effect at once, not after the frame the old interval had
/// scheduled: a run whose next frame lay past its end, resumed to a later
/// end with frames every 1e-6 s, writes them every 1e-6 s from the resume.
#[test]
fn a_frame_interval_shortened_on_resume_applies_at_once() {
    let mut args = channel_2d();
    args.extend(
        [
            "--set",
            "case.end_time=4e-6",
            "--set",
            "case.frame_interval=1e-3",
        ]
        .map(String::from),
    );
    let a = tmp("reframe");
    let o = run(&args, &a);
    assert!(o.status.success(), "{}", stderr(&o));
    let o = Command::new(bin())
        .args(["run", "--quiet", "--resume"])
        .arg(&a)
        .args([
            "--set",
            "case.end_time=8e-6",
            "--set",
            "case.frame_interval=1e-6",
        ])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    let pvd = std::fs::read_to_string(a.join("frames.pvd")).unwrap();
    let times: Vec<f64> = pvd
        .split("timestep=\"")
        .skip(1)
        .map(|s| s[..s.find('"').unwrap()].parse().unwrap())
        .filter(|&t| t > 4.0e-6 * (1.0 + 1e-9))
        .collect();
    let want = [5e-6, 6e-6, 7e-6, 8e-6];
    assert!(
        times.len() >= want.len(),
        "frames after the resume: {times:?}"
    );
    for (t, w) in times.iter().zip(want) {
        assert!(
            (t - w).abs() < 1e-9 * w,
            "frame at {t:e} s, expected {w:e}: {times:?}"
        );
    }
    let _ = std::fs::remove_dir_all(a);
}

/// Writes `text` as `file` in a fresh folder `stem`, runs
/// [`interrupt_and_resume`] on it with `tag`, and removes the folder.
fn resume_case_text(stem: &str, file: &str, tag: &str, text: &str) {
    let dir = tmp(stem);
    std::fs::create_dir_all(&dir).unwrap();
    let case = dir.join(file);
    std::fs::write(&case, text).unwrap();
    interrupt_and_resume(&[case.display().to_string()], tag);
    let _ = std::fs::remove_dir_all(dir);
}

/// A run with resolution levels resumes bit for bit: the continuity
/// density is state, carried by the checkpoint (issue 20).
#[test]
fn interrupted_and_resumed_run_with_levels_is_byte_identical() {
    resume_case_text(
        "levels-case",
        "band.toml",
        "levels",
        r#"[case]
name = "band"
dim = 2
end_time = 2.0
frame_interval = 0.5
history_interval = 0.01
checkpoint_interval = 0.1
checkpoints_kept = 10
[domain]
lo = [0.0, 0.0]
hi = [2.0, 0.5]
periodic = [true, true]
[resolution]
dx = 0.025
[numerics]
velocity_scale = 1.0
[[fluid]]
name = "air"
density = 1.0
viscosity = 0.01
[initial]
fluid = "air"
velocity = [1.0, 0.0]
[refinement]
levels = 2
[[refinement.region]]
level = 0
lo = [0.5, 0.0]
hi = [1.5, 0.5]
"#,
    );
}

/// A run whose boxes follow a moving drop resumes bit for bit: the boxes
/// are set from the particles at each step, so the checkpoint needs no
/// more (issue 20, `refinement.follow`).
#[test]
fn interrupted_and_resumed_run_with_following_levels_is_byte_identical() {
    resume_case_text(
        "follow-case",
        "follow.toml",
        "follow",
        r#"[case]
name = "follow"
dim = 2
end_time = 0.5
frame_interval = 0.25
history_interval = 0.005
checkpoint_interval = 0.05
checkpoints_kept = 10
[domain]
lo = [0.0, 0.0]
hi = [2.2, 1.5]
[resolution]
dx = 0.025
[numerics]
velocity_scale = 1.0
[[fluid]]
name = "air"
density = 1.0
viscosity = 0.01
[[fluid]]
name = "oil"
density = 10.0
viscosity = 0.05
[surface_tension]
"air-oil" = 0.01
[initial]
fluid = "air"
[[region]]
fluid = "oil"
shape = "sphere"
center = [1.05, 0.75]
radius = 0.1
velocity = [0.2, 0.0]
[[wall]]
face = "x-"
[[wall]]
face = "x+"
[[wall]]
face = "y-"
[[wall]]
face = "y+"
[refinement]
levels = 2
transition = 2.0
follow = "x"
[[refinement.region]]
level = 0
lo = [0.45, 0.25]
hi = [1.65, 1.25]
"#,
    );
}

/// xorshift64* for the kill moments (deterministic).
fn rng(s: &mut u64) -> u64 {
    *s ^= *s >> 12;
    *s ^= *s << 25;
    *s ^= *s >> 27;
    s.wrapping_mul(0x2545_f491_4f6c_dd1d)
}

#[test]
fn sigkill_at_random_moments_always_resumes_and_history_always_parses() {
    let mut args = channel_2d_long();
    args.extend(["--set".into(), "case.checkpoint_interval=1e-6".into()]);
    args.extend(["--set".into(), "case.checkpoints_kept=2".into()]);
    let a = tmp("kill-a");
    assert!(run(&args, &a).status.success());
    let b = tmp("kill-b");
    let mut seed = 0x1234_5678_9abc_def0u64;
    let mut last_rows = 0;
    let mut kills = 0;
    for trial in 0..24 {
        // on a fast machine the run may end before the last trial
        if b.join("summary.json").exists() {
            break;
        }
        kills += 1;
        let child = if trial == 0 {
            start(&args, &b)
        } else {
            Command::new(bin())
                .args(["run", "--quiet", "--resume"])
                .arg(&b)
                .stdout(Stdio::null())
                .stderr(Stdio::piped())
                .spawn()
                .unwrap()
        };
        // the first kill only once the case is written (before that
        // there is nothing to resume: the user reruns the command); every
        // kill once the run has written a row past those it started with
        // (at most 10 s), so that a slow, loaded host still makes progress
        // between kills (fixed delays alone once let no resume write a row)
        let rows = |b: &Path| read_history(&b.join("history.csv")).map_or(0, |(_, r)| r.len());
        let before = rows(&b);
        let t0 = Instant::now();
        while rows(&b) <= before && t0.elapsed() < Duration::from_secs(10) {
            std::thread::sleep(Duration::from_millis(5));
        }
        let wait = if trial == 0 { 300 } else { 20 } + rng(&mut seed) % 400;
        std::thread::sleep(Duration::from_millis(wait));
        signal(&child, libc::SIGKILL);
        let o = child.wait_with_output().unwrap();
        let (_, r) = read_history(&b.join("history.csv"))
            .unwrap_or_else(|e| panic!("trial {trial}: history.csv does not parse: {e}"));
        assert!(!r.is_empty(), "trial {trial}: no rows");
        assert!(
            r.windows(2).all(|w| w[1][0] > w[0][0]),
            "trial {trial}: times not increasing"
        );
        assert!(
            o.status.code().is_none() || o.status.success(),
            "trial {trial}: {}",
            stderr(&o)
        );
        last_rows = r.len();
    }
    assert!(last_rows > 1);
    assert!(kills >= 8, "only {kills} kills before the run ended");
    if !b.join("summary.json").exists() {
        let o = resume(&b);
        assert!(o.status.success(), "{}", stderr(&o));
    }
    assert_same_outputs(&a, &b);
    for d in [a, b] {
        let _ = std::fs::remove_dir_all(d);
    }
}

#[test]
fn corrupt_newest_checkpoints_are_skipped_and_the_previous_one_is_used() {
    let a = tmp("corrupt-a");
    assert!(run(&channel_2d(), &a).status.success());
    let b = tmp("corrupt-b");
    assert!(run(&channel_2d(), &b).status.success());
    let list = dropsph::checkpoint::list(&b);
    assert!(list.len() >= 4, "{} checkpoints", list.len());
    // newest: truncated; second: one flipped byte; third: a flipped bit in
    // the payload's last byte before the checksum
    let f0 = std::fs::read(&list[0].1).unwrap();
    std::fs::write(&list[0].1, &f0[..f0.len() / 2]).unwrap();
    let mut f1 = std::fs::read(&list[1].1).unwrap();
    let mid = f1.len() / 2;
    f1[mid] ^= 0x5a;
    std::fs::write(&list[1].1, &f1).unwrap();
    let mut f2 = std::fs::read(&list[2].1).unwrap();
    let end = f2.len() - 9;
    f2[end] ^= 1;
    std::fs::write(&list[2].1, &f2).unwrap();
    let o = resume(&b);
    let err = stderr(&o);
    assert!(o.status.success(), "{err}");
    for (_, p) in &list[..3] {
        let name = p.file_name().unwrap().to_string_lossy().into_owned();
        assert!(
            err.contains(&format!("{name} cannot be used")),
            "no warning for {name}: {err}"
        );
    }
    assert!(err.contains("truncated"), "{err}");
    assert!(err.contains("checksum"), "{err}");
    let used = list[3]
        .1
        .file_name()
        .unwrap()
        .to_string_lossy()
        .into_owned();
    assert!(err.contains("resumed from") && err.contains(&used), "{err}");
    assert_same_outputs(&a, &b);
    for d in [a, b] {
        let _ = std::fs::remove_dir_all(d);
    }
}

#[test]
fn an_unstable_run_stops_with_a_diagnosis_and_keeps_its_checkpoint() {
    let mut args = channel_2d();
    // six times the acoustic limit
    args.extend(["--set".into(), "numerics.fixed_dt=1e-7".into()]);
    let out = tmp("unstable");
    let o = run(&args, &out);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(4), "{err}");
    assert!(err.contains("exceeds the acoustic limit"), "warned: {err}");
    assert!(err.contains("became unstable"), "{err}");
    assert!(
        err.contains("particle ") && err.contains(" at ["),
        "where: {err}"
    );
    assert!(err.contains("fluids: 0 = air, 1 = fuel"), "{err}");
    let step: u64 = err
        .split("(step ")
        .nth(1)
        .and_then(|r| r.split(')').next())
        .and_then(|n| n.parse().ok())
        .unwrap_or_else(|| panic!("no step in: {err}"));
    assert!(step < 1000, "stopped after {step} steps");
    assert!(out.join("diverged.vtu").is_file());
    let newest = dropsph::checkpoint::list(&out);
    assert!(!newest.is_empty());
    let bytes = std::fs::read(&newest[0].1).unwrap();
    let (h, _) = dropsph::checkpoint::decode_file(&bytes).unwrap();
    assert!(
        h.step <= step,
        "the last checkpoint is from before the divergence"
    );
    assert!(err.contains("last good checkpoint"), "{err}");
    let _ = std::fs::remove_dir_all(out);
}

/// Runs the 2D channel (with `extra` keys) on a 3 MB tmpfs until the disk
/// is full; checks the error, the checkpoints left, and that the run
/// resumed from them on a disk with room ends as the run that never
/// stopped. `what` names the file that fills the disk.
fn full_disk(extra: &[&str], what: &str) {
    let mut case = channel_2d_long();
    for e in extra {
        case.extend(["--set".to_string(), e.to_string()]);
    }
    let a = tmp(&format!("disk-a-{what}"));
    assert!(run(&case, &a).status.success());
    let work = tmp(&format!("disk-{what}"));
    let (mnt, copy) = (work.join("mnt"), work.join("copy"));
    std::fs::create_dir_all(&mnt).unwrap();
    // a 3 MB tmpfs in a private mount namespace (user namespace: no root
    // needed): the case, a few frames and two checkpoints fit, then it is
    // full. The run folder is copied out before the namespace goes.
    let args: Vec<String> = case.iter().map(|s| format!("'{s}'")).collect();
    let script = format!(
        "mount -t tmpfs -o size=3m tmpfs '{m}' && '{bin}' run {args} --out '{m}/run' --quiet 2> '{w}/stderr'; echo $? > '{w}/rc'; cp -r '{m}/run' '{c}'",
        m = mnt.display(),
        bin = bin(),
        args = args.join(" "),
        w = work.display(),
        c = copy.display()
    );
    let o = Command::new("unshare")
        .args(["-rm", "sh", "-c", &script])
        .output()
        .expect("unshare (util-linux) runs");
    assert!(o.status.success(), "{}", stderr(&o));
    let rc = std::fs::read_to_string(work.join("rc")).unwrap();
    let err = std::fs::read_to_string(work.join("stderr")).unwrap();
    assert_eq!(rc.trim(), "1", "{err}");
    assert!(
        err.contains("No space left on device")
            && err.contains("the disk is full")
            && err.contains("the last checkpoint is intact")
            && err.contains(what),
        "a clear error: {err}"
    );
    let list = dropsph::checkpoint::list(&copy);
    assert!(!list.is_empty(), "{err}");
    assert!(list[0].0 > 0, "a checkpoint after the first survived");
    for (_, p) in &list {
        let bytes = std::fs::read(p).unwrap();
        assert!(
            dropsph::checkpoint::decode_file(&bytes).is_ok(),
            "{}",
            p.display()
        );
    }
    let stray: Vec<_> = std::fs::read_dir(copy.join("checkpoints"))
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .filter(|n| n.to_string_lossy().contains(".tmp."))
        .collect();
    assert!(stray.is_empty(), "temporary files left: {stray:?}");
    // the run goes on from it, on a disk with room, to the same end
    let o = resume(&copy);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_same_outputs(&a, &copy);
    for d in [a, work] {
        let _ = std::fs::remove_dir_all(d);
    }
}

#[test]
fn a_full_disk_while_writing_a_frame_gives_a_clear_error_and_keeps_the_checkpoints() {
    full_disk(&[], "frame_");
}

#[test]
fn a_full_disk_while_writing_a_checkpoint_gives_a_clear_error_and_keeps_the_previous_one() {
    // frames only at the start and the end: the checkpoints fill the disk
    full_disk(&["case.frame_interval=0"], "ckpt_");
}

#[test]
fn a_folder_in_use_or_holding_a_run_is_refused() {
    let args = channel_2d();
    let out = tmp("folder");
    let child = start(&args, &out);
    let t0 = Instant::now();
    while rows(&out) < 2 && t0.elapsed() < Duration::from_secs(60) {
        std::thread::sleep(Duration::from_millis(10));
    }
    // a second run into the same folder while the first writes
    for extra in [vec![], vec!["--overwrite".to_string()]] {
        let mut a2 = args.clone();
        a2.extend(extra);
        let o = run(&a2, &out);
        assert_eq!(o.status.code(), Some(5), "{}", stderr(&o));
        assert!(
            stderr(&o).contains("another dropsph run is writing"),
            "{}",
            stderr(&o)
        );
    }
    let o = resume(&out);
    assert_eq!(o.status.code(), Some(5), "{}", stderr(&o));
    let o = child.wait_with_output().unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    let before = std::fs::read(out.join("history.csv")).unwrap();
    // a finished run's folder: refused without --overwrite, untouched
    let o = run(&args, &out);
    assert_eq!(o.status.code(), Some(5));
    assert!(stderr(&o).contains("holds another run"), "{}", stderr(&o));
    assert_eq!(std::fs::read(out.join("history.csv")).unwrap(), before);
    // --overwrite replaces it (the same case: the same bytes)
    let mut a2 = args.clone();
    a2.push("--overwrite".into());
    let o = run(&a2, &out);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(std::fs::read(out.join("history.csv")).unwrap(), before);
    // --resume on the finished run: refused, untouched; with a later end
    // time it goes on from the final checkpoint
    let o = resume(&out);
    assert_eq!(o.status.code(), Some(5), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("has finished") && stderr(&o).contains("case.end_time=<later>"),
        "{}",
        stderr(&o)
    );
    assert_eq!(std::fs::read(out.join("history.csv")).unwrap(), before);
    let o = Command::new(bin())
        .args([
            "run",
            "--quiet",
            "--set",
            "case.end_time=1.4e-5",
            "--resume",
        ])
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    let after = std::fs::read(out.join("history.csv")).unwrap();
    assert!(after.len() > before.len() && after.starts_with(&before));
    let _ = std::fs::remove_dir_all(out);
}

#[test]
fn a_log_gets_progress_lines_and_quiet_prints_nothing() {
    let out = tmp("log");
    let o = Command::new(bin())
        .arg("run")
        .args(channel_2d())
        .args([
            "--set",
            "case.end_time=8e-6",
            "--log-interval",
            "0.05",
            "--out",
        ])
        .arg(&out)
        .output()
        .unwrap();
    let err = stderr(&o);
    assert!(o.status.success(), "{err}");
    let lines: Vec<&str> = err.lines().filter(|l| l.starts_with("t = ")).collect();
    assert!(!lines.is_empty(), "no progress line: {err}");
    for l in &lines {
        for part in [
            "step ",
            "steps/s",
            "steps per list rebuild",
            "ETA ",
            "dt ",
            "max |v| ",
            "mass error ",
        ] {
            assert!(l.contains(part), "{l}");
        }
    }
    assert!(err.contains("finished at t"), "{err}");
    let out2 = tmp("quiet");
    let o = Command::new(bin())
        .arg("run")
        .args(channel_2d())
        .args(["--set", "case.end_time=2e-6", "--quiet", "--out"])
        .arg(&out2)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    let err = stderr(&o);
    assert!(
        err.lines().all(|l| l.starts_with("warning:")),
        "--quiet prints only warnings on success: {err}"
    );
    let _ = std::fs::remove_dir_all(out);
    let _ = std::fs::remove_dir_all(out2);
}

#[test]
fn a_second_signal_exits_at_once() {
    let out = tmp("twice");
    let child = start(&channel_2d(), &out);
    let t0 = Instant::now();
    while rows(&out) < 2 && t0.elapsed() < Duration::from_secs(60) {
        std::thread::sleep(Duration::from_millis(10));
    }
    signal(&child, libc::SIGINT);
    signal(&child, libc::SIGINT);
    let o = child.wait_with_output().unwrap();
    assert_eq!(o.status.code(), Some(130), "{}", stderr(&o));
    let _ = std::fs::remove_dir_all(out);
}
