//! Round-trip tests for the output formats (VTU snapshots, PVD index,
//! history CSV).

use std::io;
use std::path::PathBuf;

use dropsph::output::csv::{HistoryWriter, read_history};
use dropsph::output::pvd::PvdWriter;
use dropsph::output::vtu::{
    Field, FieldValues, read_vtu_field_f64, read_vtu_field_i32, read_vtu_points, write_vtu,
};

/// A fresh, empty scratch directory for one test.
fn scratch(name: &str) -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(format!("output_roundtrip_{name}"));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("create scratch dir");
    dir
}

#[test]
fn vtu_roundtrip_exact() {
    let dir = scratch("vtu");
    let path = dir.join("frame.vtu");
    let n = 1000;
    let points: Vec<[f64; 3]> = (0..n)
        .map(|i| {
            let x = i as f64;
            [x.sin() * 1e-3, (x * 0.37).cos() + 1.0 / 3.0, -x * 1e12]
        })
        .collect();
    let mut vel = Vec::with_capacity(3 * n);
    for i in 0..n {
        let x = i as f64;
        vel.extend_from_slice(&[x / 7.0, -0.0, f64::MIN_POSITIVE * x]);
    }
    vel[5] = f64::NAN;
    vel[6] = f64::INFINITY;
    let ids: Vec<i32> = (0..n as i32).map(|i| i * 3 - 1500).collect();

    write_vtu(
        &path,
        &points,
        &[
            Field {
                name: "velocity",
                ncomp: 3,
                values: FieldValues::F64(&vel),
            },
            Field {
                name: "id",
                ncomp: 1,
                values: FieldValues::I32(&ids),
            },
        ],
    )
    .expect("write vtu");

    let p = read_vtu_points(&path).expect("read points");
    assert_eq!(p.len(), n);
    for (a, b) in p.iter().zip(&points) {
        for k in 0..3 {
            assert_eq!(a[k].to_bits(), b[k].to_bits());
        }
    }
    let v = read_vtu_field_f64(&path, "velocity").expect("read velocity");
    assert_eq!(v.len(), vel.len());
    assert!(v.iter().zip(&vel).all(|(a, b)| a.to_bits() == b.to_bits()));
    assert_eq!(read_vtu_field_i32(&path, "id").expect("read id"), ids);

    // Wrong type and missing names are reported, not misread.
    assert_eq!(
        read_vtu_field_f64(&path, "id").expect_err("type").kind(),
        io::ErrorKind::InvalidData
    );
    assert_eq!(
        read_vtu_field_f64(&path, "nope")
            .expect_err("missing")
            .kind(),
        io::ErrorKind::NotFound
    );

    // A field of the wrong length is rejected with its name in the message.
    let e = write_vtu(
        &dir.join("bad.vtu"),
        &points,
        &[Field {
            name: "pressure",
            ncomp: 1,
            values: FieldValues::F64(&vel),
        }],
    )
    .expect_err("length mismatch");
    assert_eq!(e.kind(), io::ErrorKind::InvalidInput);
    assert!(e.to_string().contains("pressure"), "{e}");
    assert!(!dir.join("bad.vtu").exists());
}

#[test]
fn pvd_add_and_parse_back() {
    let dir = scratch("pvd");
    let path = dir.join("run.pvd");
    let mut w = PvdWriter::new(&path);
    let n = 25;
    let times: Vec<f64> = (0..n).map(|i| i as f64 * 0.1 + 1e-17).collect();
    for (i, &t) in times.iter().enumerate() {
        w.add(t, &format!("frames/frame_{i:06}.vtu")).expect("add");
        assert_eq!(w.entries().len(), i + 1);
        let back = PvdWriter::from_existing(&path).expect("parse pvd");
        assert_eq!(back.entries(), w.entries());
    }
    let back = PvdWriter::from_existing(&path).expect("parse pvd");
    assert_eq!(back.entries().len(), n);
    for (i, (t, f)) in back.entries().iter().enumerate() {
        assert_eq!(t.to_bits(), times[i].to_bits());
        assert_eq!(f, &format!("frames/frame_{i:06}.vtu"));
    }

    // Resuming appends to the existing collection.
    let mut resumed = PvdWriter::from_existing(&path).expect("resume");
    resumed.add(100.0, "frames/frame_999999.vtu").expect("add");
    assert_eq!(
        PvdWriter::from_existing(&path)
            .expect("parse")
            .entries()
            .len(),
        n + 1
    );
}

#[test]
fn history_csv_roundtrip_exact() {
    let dir = scratch("csv");
    let path = dir.join("history.csv");
    let cols: Vec<String> = ["step", "kinetic_energy", "max_speed", "mass"]
        .iter()
        .map(ToString::to_string)
        .collect();
    let mut w = HistoryWriter::create(&path, &cols).expect("create");
    let rows = vec![
        vec![0.0, 0.0, 0.0, -0.0, 1e-300],
        vec![1.0 / 3.0, 1.0, 1.7976931348623157e308, 5e-324, -2.5e-310],
        vec![
            0.1 + 0.2,
            12345.0,
            6.02214076e23,
            -1e300,
            123_456_789.123_456_79,
        ],
        vec![
            1e-3,
            2.0_f64.powi(53),
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NAN,
        ],
    ];
    for r in &rows {
        w.append(r).expect("append");
    }

    // Row length mismatch errors and writes nothing.
    let e = w.append(&[1.0, 2.0]).expect_err("short row");
    assert_eq!(e.kind(), io::ErrorKind::InvalidInput);
    assert!(w.append(&[0.0; 6]).is_err());

    let (header, back) = read_history(&path).expect("read");
    assert_eq!(header, ["t", "step", "kinetic_energy", "max_speed", "mass"]);
    assert_eq!(back.len(), rows.len());
    for (a, b) in back.iter().zip(&rows) {
        assert_eq!(a.len(), b.len());
        for (x, y) in a.iter().zip(b) {
            if y.is_nan() {
                assert!(x.is_nan());
            } else {
                assert_eq!(x.to_bits(), y.to_bits(), "{x:e} vs {y:e}");
            }
        }
    }

    let text = std::fs::read_to_string(&path).expect("read text");
    assert!(text.contains(",-0e0,1e-300\n"), "{text}");
    assert!(text.ends_with(",inf,-inf,nan\n"), "{text}");
}

/// `dropsph report A B --out DIR` on two made-up finished runs whose
/// moment diameters grow linearly (1 + 0.5 t/t* and 1 + 0.6 t/t*): the
/// table reads each curve at every 0.1 t* with the change between them,
/// each run's early Cd from its summary, an extreme at the last sample
/// as none yet, and the figures carry both runs.
#[test]
fn report_compares_runs_value_by_value() {
    let dir = scratch("compare");
    let mut dirs = Vec::new();
    for (name, ppd, slope, cd) in [("r12", 12.0, 0.5, 1.25), ("r16", 16.0, 0.6, 1.5)] {
        let run = dir.join(name);
        std::fs::create_dir_all(&run).unwrap();
        let mut csv = String::from(
            "t,t_over_tstar,d_str_over_d0,d_cross_y_over_d0,u_c_over_u0,volume_ratio,d_str_moment_over_d0,d_cross_y_moment_over_d0\n",
        );
        for k in -2..=10 {
            let t = 0.05 * k as f64;
            let g = 1.0 + slope * t.max(0.0);
            csv += &format!(
                "{},{t},{},{g},{},1,{},{g}\n",
                1e-6 * (k + 2) as f64,
                1.0 / g,
                0.1 * t,
                1.0 / g
            );
        }
        std::fs::write(run.join("history.csv"), csv).unwrap();
        let summary = serde_json::json!({
            "dim": 3, "we": 10.0, "oh": 0.08, "particles_per_diameter": ppd,
            "drag_coefficient_early": cd, "early_drag_window_tstar": [0.1, 0.5],
            "d_cross_moment_max_over_d0": 1.0 + slope * 0.5, "t_cross_moment_max_over_tstar": 0.5,
            "d_str_moment_min_over_d0": 1.0 / (1.0 + slope * 0.5), "t_str_moment_min_over_tstar": 0.5,
            "t_first_not_whole_over_tstar": null,
        });
        std::fs::write(run.join("summary.json"), summary.to_string()).unwrap();
        dirs.push(run);
    }
    let out = dir.join("cmp");
    let paths: Vec<&std::path::Path> = dirs.iter().map(|d| d.as_path()).collect();
    dropsph::report::compare_report(&paths, &out).unwrap();
    let md = std::fs::read_to_string(out.join("compare.md")).unwrap();
    for want in [
        "| r12 | 3 | 10.0000 | 0.0800 | 12 | 1.2500 (0.1–0.5) | 1.2500 (the last sample: none yet) |",
        "| r16 | 3 | 10.0000 | 0.0800 | 16 | 1.5000 (0.1–0.5) | 1.3000 (the last sample: none yet) |",
        "| 0.3 | 1.1500 | 1.1800 (+0.0300) |",
        "| 0.5 | 1.2500 | 1.3000 (+0.0500) |",
        "| 0.2 | 0.9091 | 0.8929 (-0.0162) |",
    ] {
        assert!(md.contains(want), "compare.md lacks {want:?}:\n{md}");
    }
    // Hsiang & Faeth (11) at We 10: 1 + 0.19 We^0.5 = 1.6008 across
    assert!(
        md.contains("| Hsiang & Faeth (11) | | 10.0000 | | | | 1.6008 |"),
        "{md}"
    );
    for f in ["compare_cross", "compare_str", "compare_uc"] {
        let svg = std::fs::read_to_string(out.join(format!("{f}.svg"))).unwrap();
        assert!(
            svg.contains("r12 (12 per d0)") && svg.contains("r16 (16 per d0)"),
            "{f}"
        );
        assert!(out.join(format!("{f}.png")).is_file());
    }
    let _ = std::fs::remove_dir_all(&dir);
}
