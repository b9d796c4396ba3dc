//! The droplet channels that the restart and MPI tests drive through the
//! `dropsph run` command line, written once.

/// The default case's 2D channel at 8 particles per diameter, 4 d0 across
/// and 8 d0 long (2960 particles; the default has 8 × 12 d0; the 3 MB disk
/// of the full-disk tests holds two checkpoints of it). These tests run
/// the machinery, not the drop, and stop before the blockage matters.
pub const CHANNEL_2D: &[&str] = &[
    "--resolution",
    "8",
    "--set",
    "droplet.channel_length=8",
    "--set",
    "droplet.channel_height=4",
];

/// The channel in 3D: a quarter (symmetry planes y- and z-), shortened,
/// walls, inlet, outlet, the load at 2e-6 s (6698 particles).
pub const CHANNEL_3D: &[&str] = &[
    "--dim",
    "3",
    "--resolution",
    "8",
    "--set",
    "droplet.symmetry=quarter",
    "--set",
    "droplet.channel_length=3.0",
    "--set",
    "droplet.channel_height=2.5",
    "--set",
    "droplet.position=1.2",
    "--set",
    "droplet.relax_time=2e-6",
];

/// `base` followed by `--set KEY=VALUE` for each of `sets` (a later key
/// wins over an earlier one).
pub fn with(base: &[&str], sets: &[&str]) -> Vec<String> {
    let mut a: Vec<String> = base.iter().map(|s| s.to_string()).collect();
    for s in sets {
        a.extend(["--set".to_string(), s.to_string()]);
    }
    a
}
