//! Plots and reports of finished droplet runs and sweeps (PNG via
//! [`crate::output::plot`]), drawn from the files a run leaves behind
//! (history.csv, summary.json), so `dropsph report DIR` can redraw them.
//!
//! * a run: `plots/deformation.png` (d_str/d0 and d_cross/d0 over t/t*, the
//!   Hsiang & Faeth extrema dashed) and `report.md`;
//! * a sweep: `plots/fig7a_cross_max.png` and `plots/fig7b_str_min.png`
//!   (d_cross,max/d0 and d0/d_str,min against We with correlation (11)),
//!   `plots/fig8a_cross_tstar.png`, `fig8b_cross_T.png` (d_cross/d0 over
//!   t/t* and t/T), `fig9a_str_tstar.png`, `fig9b_str_T.png` (d_str/d0);
//!   with two-fluid drops also `fig11a_str_u<u0>.png`, `fig11b_cross_u<u0>.png`
//!   (d_str/d0 and d_cross,y/d0 over time, every case at the lowest inflow
//!   velocity) and `fig12…` for the next velocity.
//!
//! * several runs (`dropsph report A B … --out DIR`, [`compare_report`]):
//!   `compare_cross.png`, `compare_str.png`, `compare_uc.png` and
//!   `compare.md` (a resolution study at a glance).
//!
//! Every figure is written as PNG and as SVG beside it; reference curves
//! from a user's CSV ([`crate::output::reference`]) are drawn as markers
//! on the figures whose quantities they name.

use crate::measure::numbers;
use crate::output::csv::read_history;
use crate::output::plot::{Chart, PALETTE, Series, Style};
use crate::output::reference::Reference;
use anyhow::{Context, Result, bail};
use std::path::Path;

/// A finished run's history columns and summary.
struct RunData {
    name: String,
    columns: Vec<String>,
    rows: Vec<Vec<f64>>,
    summary: serde_json::Map<String, serde_json::Value>,
}

impl RunData {
    fn load(dir: &Path) -> Result<RunData> {
        let (columns, rows) = read_history(&dir.join("history.csv"))
            .with_context(|| format!("cannot read {}", dir.join("history.csv").display()))?;
        if !dir.join("summary.json").is_file() {
            let Some(k) = columns.iter().position(|c| c == "t_over_tstar") else {
                bail!(
                    "{} is not a droplet run (its history.csv has no t_over_tstar): `dropsph report` draws droplet runs and sweeps; the history is in {}",
                    dir.display(),
                    dir.join("history.csv").display()
                );
            };
            bail!(
                "the run in {0} has not finished (no summary.json; its history ends at t/t* = {1:.3}): continue it with `dropsph run --resume {0}`, then report",
                dir.display(),
                rows.last().map_or(0.0, |r| r[k])
            );
        }
        let text = std::fs::read_to_string(dir.join("summary.json"))
            .with_context(|| format!("cannot read {}", dir.join("summary.json").display()))?;
        let summary = serde_json::from_str::<serde_json::Value>(&text)?
            .as_object()
            .cloned()
            .unwrap_or_default();
        Ok(RunData {
            name: dir
                .file_name()
                .map(|n| n.to_string_lossy().to_string())
                .unwrap_or_default(),
            columns,
            rows,
            summary,
        })
    }
    fn col(&self, name: &str) -> Option<usize> {
        self.columns.iter().position(|c| c == name)
    }
    /// (x, y) of two columns over the rows after the load.
    fn curve(&self, x: &str, y: &str) -> Vec<(f64, f64)> {
        let (Some(i), Some(j), Some(t)) = (self.col(x), self.col(y), self.col("t_over_tstar"))
        else {
            return Vec::new();
        };
        self.rows
            .iter()
            .filter(|r| r[t] >= 0.0)
            .map(|r| (r[i], r[j]))
            .collect()
    }
    /// Like [`Self::curve`], ending where the drop's largest body first
    /// holds less than `min_volume` of the liquid (broken up or gone).
    fn curve_while_whole(&self, x: &str, y: &str, min_volume: f64) -> Vec<(f64, f64)> {
        let (Some(i), Some(j), Some(t), Some(v)) = (
            self.col(x),
            self.col(y),
            self.col("t_over_tstar"),
            self.col("volume_ratio"),
        ) else {
            return Vec::new();
        };
        self.rows
            .iter()
            .filter(|r| r[t] >= 0.0)
            .take_while(|r| r[v] >= min_volume)
            .map(|r| (r[i], r[j]))
            .collect()
    }
    /// The early drag's fit window in t* ("0.1–0.5"; shorter where the
    /// drop broke up or the run ended inside it), "–" where not given.
    fn early_window(&self) -> String {
        self.summary
            .get("early_drag_window_tstar")
            .and_then(|v| v.as_array())
            .map_or("–".to_string(), |a| {
                a.iter()
                    .filter_map(|x| x.as_f64())
                    .map(|x| {
                        let t = format!("{x:.3}");
                        t.trim_end_matches('0').trim_end_matches('.').to_string()
                    })
                    .collect::<Vec<_>>()
                    .join("–")
            })
    }
    fn num(&self, k: &str) -> f64 {
        self.summary
            .get(k)
            .and_then(|v| v.as_f64())
            .unwrap_or(f64::NAN)
    }
}

/// The time axis of the droplet figures.
const T_STAR_AXIS: &str = "t / t* after the load,  t* = (d0/u0) √(ρl/ρg)  [–]";

/// The distinct finite values of a summary number over the runs, in
/// increasing order (values within 1e-6 relative are one).
fn distinct(runs: &[RunData], key: &str) -> Vec<f64> {
    let mut v: Vec<f64> = runs.iter().map(|r| r.num(key)).collect();
    v.retain(|x| x.is_finite());
    v.sort_by(f64::total_cmp);
    v.dedup_by(|a, b| (*a - *b).abs() < 1e-6 * b.abs());
    v
}

fn hline(label: &str, y: f64, x0: f64, x1: f64, colour: [u8; 3]) -> Series {
    Series {
        label: label.into(),
        points: vec![(x0, y), (x1, y)],
        colour,
        style: Style::Dashed,
    }
}

/// Writes `plots/deformation.png` (and `.svg`) and `report.md` of a
/// finished droplet run, with the curves of `reference` against t/t*.
pub fn run_report(dir: &Path, reference: Option<&Reference>) -> Result<()> {
    let r = RunData::load(dir)?;
    let plots = dir.join("plots");
    std::fs::create_dir_all(&plots)?;
    let ds = r.curve("t_over_tstar", "d_str_over_d0");
    let dc = r.curve("t_over_tstar", "d_cross_y_over_d0");
    let tmax = ds.last().map_or(1.0, |p| p.0);
    let we = r.num("we");
    let mut series = vec![
        Series {
            label: "d_str/d0".into(),
            points: ds,
            colour: PALETTE[0],
            style: Style::Line,
        },
        Series {
            label: "d_cross,y/d0".into(),
            points: dc,
            colour: PALETTE[1],
            style: Style::Line,
        },
    ];
    // the moment diameters (runs since stop 36), in the extents' colours
    // a shade lighter
    for (label, col, c) in [
        ("d_str/d0 by moments", "d_str_moment_over_d0", PALETTE[5]),
        (
            "d_cross,y/d0 by moments",
            "d_cross_y_moment_over_d0",
            PALETTE[7],
        ),
    ] {
        let points = r.curve("t_over_tstar", col);
        if !points.is_empty() {
            series.push(Series {
                label: label.into(),
                points,
                colour: c,
                style: Style::Line,
            });
        }
    }
    if r.num("dim") == 3.0 {
        series.push(Series {
            label: "d_cross,z/d0".into(),
            points: r.curve("t_over_tstar", "d_cross_z_over_d0"),
            colour: PALETTE[3],
            style: Style::Line,
        });
    }
    series.push(hline(
        "Hsiang & Faeth d_cross,max",
        numbers::hsiang_faeth_cross_max(we),
        0.0,
        tmax,
        PALETTE[1],
    ));
    series.push(hline(
        "Hsiang & Faeth d_str,min",
        numbers::hsiang_faeth_str_min(we),
        0.0,
        tmax,
        PALETTE[0],
    ));
    // the first sample at which the drop was not whole (the extrema are
    // taken over the whole samples only)
    let t_nw = r.num("t_first_not_whole_over_tstar");
    if t_nw.is_finite() {
        let (lo, hi) = (0.0, r.num("d_cross_max_overall_over_d0").max(1.5));
        series.push(Series {
            label: format!("first not whole (t/t* = {t_nw:.2})"),
            points: vec![(t_nw, lo), (t_nw, hi)],
            colour: BLACK_LINE,
            style: Style::Dashed,
        });
    }
    if let Some(rf) = reference {
        series.extend(rf.series(
            "t_over_tstar",
            &["d_str_over_d0", "d_cross_y_over_d0", "d_cross_z_over_d0"],
            |_, v| v,
        ));
    }
    Chart {
        title: format!("{}: We {:.2}, Oh {:.3}", r.name, we, r.num("oh")),
        x_label: T_STAR_AXIS.into(),
        y_label: "extent / d0  [–]".into(),
        series,
    }
    .save(&plots.join("deformation.png"))?;
    let f = |k: &str| {
        let v = r.num(k);
        if v.is_finite() && v != 0.0 && v.abs() < 1e-2 {
            format!("{v:.4e}")
        } else if v.is_finite() {
            format!("{v:.4}")
        } else {
            "n/a".into()
        }
    };
    let md = format!(
        "# {name}\n\n![deformation](plots/deformation.png)\n\n\
         | quantity | value |\n|---|---|\n\
         | We | {we} |\n| Oh | {oh} |\n| Re | {re} |\n| t* [s] | {ts} |\n| T = We^0.4 t* [s] | {tc} |\n\
         | particles per diameter | {ppd} |\n| aspect ratio at the load | {ar} |\n| volume ratio at the load | {vr} |\n\
         | d_cross,max / d0 while the drop is whole | {cm} (at t/t* = {tcm}, t/T = {tcmT}){interior} |\n| Hsiang & Faeth (11) | {hfc} (deviation {dc}) |\n\
         | d_cross,max / d0 over the whole run (largest body) | {cmo} (at t/t* = {tcmo}) |\n| first sample with < 95 % of the drop in one body | {tnw} |\n\
         | d_str,min / d0 | {sm} (at t/t* = {tsm}, t/T = {tsmT}) |\n| Hsiang & Faeth (11) | {hfs} (deviation {dsd}) |\n\
         | moment diameters while whole: d_cross,max / d0 | {mcm} (at t/t* = {tmcm}) |\n| moment diameters while whole: d_str,min / d0 | {msm} (at t/t* = {tmsm}) |\n\
         | drag coefficient (first t*) | {cd} |\n| drag coefficient, early (fit of u_c over {win} t*) | {cde} |\n\n{note}\n",
        name = r.name,
        we = f("we"),
        oh = f("oh"),
        re = f("re"),
        ts = f("tstar_s"),
        tc = f("t_char_s"),
        ppd = f("particles_per_diameter"),
        ar = f("aspect_ratio_at_load"),
        vr = f("volume_ratio_at_load"),
        cm = f("d_cross_max_over_d0"),
        interior = if r
            .summary
            .get("cross_max_is_interior")
            .and_then(|v| v.as_bool())
            == Some(false)
        {
            ", the run's last sample: no maximum yet"
        } else {
            ""
        },
        cmo = f("d_cross_max_overall_over_d0"),
        tcmo = f("t_cross_max_overall_over_tstar"),
        tnw = if t_nw.is_finite() {
            format!("t/t* = {t_nw:.4}")
        } else {
            "stayed whole".into()
        },
        tcm = f("t_cross_max_over_tstar"),
        tcmT = f("t_cross_max_over_t_char"),
        hfc = f("hsiang_faeth_d_cross_max_over_d0"),
        dc = f("deviation_d_cross_max"),
        sm = f("d_str_min_over_d0"),
        tsm = f("t_str_min_over_tstar"),
        tsmT = f("t_str_min_over_t_char"),
        hfs = f("hsiang_faeth_d_str_min_over_d0"),
        dsd = f("deviation_d_str_min"),
        mcm = f("d_cross_moment_max_over_d0"),
        tmcm = f("t_cross_moment_max_over_tstar"),
        msm = f("d_str_moment_min_over_d0"),
        tmsm = f("t_str_moment_min_over_tstar"),
        cd = f("drag_coefficient"),
        cde = f("drag_coefficient_early"),
        win = r.early_window(),
        note = r
            .summary
            .get("note")
            .and_then(|v| v.as_str())
            .unwrap_or_default(),
    );
    crate::output::atomic::write_atomic(&dir.join("report.md"), md.as_bytes())?;
    Ok(())
}

/// The value of a curve at `t` by linear interpolation between its
/// samples (NaN outside it).
fn interpolate(curve: &[(f64, f64)], t: f64) -> f64 {
    curve
        .windows(2)
        .find(|w| w[0].0 <= t && t <= w[1].0)
        .map_or(f64::NAN, |w| {
            let (a, b) = (w[0], w[1]);
            if b.0 > a.0 {
                a.1 + (b.1 - a.1) * (t - a.0) / (b.0 - a.0)
            } else {
                a.1
            }
        })
}

/// Compares finished droplet runs (e.g. one case at several resolutions):
/// writes `compare_cross.png`, `compare_str.png` and `compare_uc.png` (each
/// with an SVG beside it) to `out`: d_cross,y/d0, d_str/d0 and u_c/u0 over
/// t/t* of every run, the diameters by the liquid's second moments where
/// every run has them (else the extents; the axis says which), Hsiang &
/// Faeth's extrema (11) dashed for each We; and `compare.md`: one row per
/// run (resolution, early Cd and its window, the extrema and their times,
/// the first sample not whole) and the d_cross and d_str of each run every
/// 0.1 t* with the change from the run before, so that a resolution study
/// reads as a table.
pub fn compare_report(dirs: &[&Path], out: &Path) -> Result<()> {
    let runs: Vec<RunData> = dirs
        .iter()
        .map(|d| RunData::load(d))
        .collect::<Result<_>>()?;
    std::fs::create_dir_all(out)
        .with_context(|| format!("cannot make the folder {}", out.display()))?;
    let moments = runs
        .iter()
        .all(|r| r.col("d_cross_y_moment_over_d0").is_some());
    let (cross, stream, by) = if moments {
        (
            "d_cross_y_moment_over_d0",
            "d_str_moment_over_d0",
            "by the second moments",
        )
    } else {
        ("d_cross_y_over_d0", "d_str_over_d0", "extent")
    };
    let label = |r: &RunData| format!("{} ({} per d0)", r.name, r.num("particles_per_diameter"));
    let tmax = runs
        .iter()
        .filter_map(|r| r.curve("t_over_tstar", cross).last().map(|p| p.0))
        .fold(0.0, f64::max);
    let wes = distinct(&runs, "we");
    for (file, col, y_label, extreme) in [
        (
            "compare_cross.png",
            cross,
            format!("d_cross,y / d0 ({by})  [–]"),
            Some(numbers::hsiang_faeth_cross_max as fn(f64) -> f64),
        ),
        (
            "compare_str.png",
            stream,
            format!("d_str / d0 ({by})  [–]"),
            Some(numbers::hsiang_faeth_str_min as fn(f64) -> f64),
        ),
        (
            "compare_uc.png",
            "u_c_over_u0",
            "u_c / u0  [–]".into(),
            None,
        ),
    ] {
        let mut series: Vec<Series> = runs
            .iter()
            .enumerate()
            .map(|(k, r)| Series {
                label: label(r),
                points: r.curve("t_over_tstar", col),
                colour: PALETTE[k % PALETTE.len()],
                style: Style::Line,
            })
            .collect();
        if let Some(f) = extreme {
            for we in &wes {
                series.push(hline(
                    &format!("Hsiang & Faeth (11), We {we:.2}"),
                    f(*we),
                    0.0,
                    tmax,
                    BLACK_LINE,
                ));
            }
        }
        Chart {
            title: format!("{} runs compared", runs.len()),
            x_label: T_STAR_AXIS.into(),
            y_label,
            series,
        }
        .save(&out.join(file))?;
    }
    let f = |v: f64| {
        if v.is_finite() {
            format!("{v:.4}")
        } else {
            "–".into()
        }
    };
    let mut md = format!(
        "# {} runs compared\n\n![d_cross](compare_cross.png)\n![d_str](compare_str.png)\n![u_c](compare_uc.png)\n\n\
         | run | dim | We | Oh | per d0 | early Cd (window, t/t*) | d_cross,max / d0 {by} (t/t*) | d_str,min / d0 {by} (t/t*) | first sample < 95 % in one body (t/t*) | last sample (t/t*) |\n\
         |---|---|---|---|---|---|---|---|---|---|\n",
        runs.len()
    );
    for r in &runs {
        let last = r
            .curve("t_over_tstar", cross)
            .last()
            .map_or(f64::NAN, |p| p.0);
        let window = r.early_window();
        // an extreme at the last sample is no extreme yet
        let extreme = |v: &str, t: &str| {
            let (v, t) = (r.num(v), r.num(t));
            if !v.is_finite() {
                "–".into()
            } else if (t - last).abs() < 1e-9 {
                format!("{} (the last sample: none yet)", f(v))
            } else {
                format!("{} ({})", f(v), f(t))
            }
        };
        let (cmax, smin) = if moments {
            (
                extreme(
                    "d_cross_moment_max_over_d0",
                    "t_cross_moment_max_over_tstar",
                ),
                extreme("d_str_moment_min_over_d0", "t_str_moment_min_over_tstar"),
            )
        } else {
            (
                extreme("d_cross_max_over_d0", "t_cross_max_over_tstar"),
                extreme("d_str_min_over_d0", "t_str_min_over_tstar"),
            )
        };
        md += &format!(
            "| {} | {} | {} | {} | {} | {} ({window}) | {cmax} | {smin} | {} | {} |\n",
            r.name,
            r.num("dim"),
            f(r.num("we")),
            f(r.num("oh")),
            r.num("particles_per_diameter"),
            f(r.num("drag_coefficient_early")),
            f(r.num("t_first_not_whole_over_tstar")),
            f(last),
        );
    }
    for we in &wes {
        md += &format!(
            "| Hsiang & Faeth (11) | | {} | | | | {} | {} | | |\n",
            f(*we),
            f(numbers::hsiang_faeth_cross_max(*we)),
            f(numbers::hsiang_faeth_str_min(*we))
        );
    }
    let steps = (tmax / 0.1 + 1e-9).floor() as usize;
    for (what, col) in [("d_cross,y / d0", cross), ("d_str / d0", stream)] {
        md += &format!(
            "\n{what} {by} every 0.1 t* (in brackets the change from the run to the left)\n\n| t/t* |"
        );
        for r in &runs {
            md += &format!(" {} |", r.name);
        }
        md += "\n|---|";
        md += &"---|".repeat(runs.len());
        md += "\n";
        let curves: Vec<_> = runs.iter().map(|r| r.curve("t_over_tstar", col)).collect();
        for k in 1..=steps {
            let t = 0.1 * k as f64;
            md += &format!("| {t:.1} |");
            let mut before = f64::NAN;
            for c in &curves {
                let v = interpolate(c, t);
                if before.is_finite() && v.is_finite() {
                    md += &format!(" {} ({:+.4}) |", f(v), v - before);
                } else {
                    md += &format!(" {} |", f(v));
                }
                before = v;
            }
            md += "\n";
        }
    }
    crate::output::atomic::write_atomic(&out.join("compare.md"), md.as_bytes())?;
    Ok(())
}

/// Draws the sweep figures from the finished cases (sub-folders with a
/// summary.json) of a sweep folder; returns how many cases it used.
pub fn sweep_report(dir: &Path, reference: Option<&Reference>) -> Result<usize> {
    let mut runs = Vec::new();
    let mut entries: Vec<_> = std::fs::read_dir(dir)
        .with_context(|| format!("cannot read the folder {}", dir.display()))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.join("summary.json").is_file())
        .collect();
    entries.sort();
    if entries.is_empty() {
        bail!(
            "{} holds neither a run (history.csv) nor finished sweep cases (sub-folders with a summary.json); no figures written",
            dir.display()
        );
    }
    for p in entries {
        runs.push(RunData::load(&p)?);
    }
    let plots = dir.join("plots");
    std::fs::create_dir_all(&plots)?;
    let we_max = runs.iter().map(|r| r.num("we")).fold(12.0, f64::max);
    let curve = |f: &dyn Fn(f64) -> f64| -> Vec<(f64, f64)> {
        (0..=60)
            .map(|k| {
                let we = we_max * k as f64 / 60.0;
                (we, f(we))
            })
            .collect()
    };
    // `interior`: Some(b) keeps the runs whose cross-stream maximum was
    // (b = true) or was not (false: the value at the end of the run, no
    // maximum) reached inside the run; a run without the value (it ended
    // before the load) is left out
    let scatter_where = |k: &str, inv: bool, interior: Option<bool>| -> Vec<(f64, f64)> {
        runs.iter()
            .filter(|r| {
                interior.is_none_or(|b| {
                    r.summary
                        .get("cross_max_is_interior")
                        .and_then(|v| v.as_bool())
                        .unwrap_or(false)
                        == b
                })
            })
            .map(|r| {
                let v = r.num(k);
                (r.num("we"), if inv { 1.0 / v } else { v })
            })
            .filter(|(x, y)| x.is_finite() && y.is_finite())
            .collect()
    };
    let scatter = |k: &str, inv: bool| scatter_where(k, inv, None);
    Chart {
        title: "maximum cross-stream extent (Fig. 7a)".into(),
        x_label: "We = ρg u0² d0 / σ  [–]".into(),
        y_label: "d_cross,max / d0  [–]".into(),
        series: with_we_reference(
            vec![
                Series {
                    label: "dropsph (maximum inside the run)".into(),
                    points: scatter_where("d_cross_max_over_d0", false, Some(true)),
                    colour: PALETTE[1],
                    style: Style::Markers,
                },
                Series {
                    label: "dropsph: end of run, no maximum yet".into(),
                    points: scatter_where("d_cross_max_over_d0", false, Some(false)),
                    colour: PALETTE[3],
                    style: Style::Markers,
                },
                Series {
                    label: "Hsiang & Faeth: 1 + 0.19 We^0.5".into(),
                    points: curve(&numbers::hsiang_faeth_cross_max),
                    colour: BLACK_LINE,
                    style: Style::Line,
                },
            ],
            reference,
            &["d_cross_max_over_d0"],
            false,
        ),
    }
    .save(&plots.join("fig7a_cross_max.png"))?;
    Chart {
        title: "minimum stream-wise extent (Fig. 7b)".into(),
        x_label: "We = ρg u0² d0 / σ  [–]".into(),
        y_label: "d0 / d_str,min  [–]".into(),
        series: with_we_reference(
            vec![
                Series {
                    label: "dropsph".into(),
                    points: scatter("d_str_min_over_d0", true),
                    colour: PALETTE[0],
                    style: Style::Markers,
                },
                Series {
                    label: "Hsiang & Faeth: (1 + 0.19 We^0.5)^2".into(),
                    points: curve(&|we| numbers::hsiang_faeth_cross_max(we).powi(2)),
                    colour: BLACK_LINE,
                    style: Style::Line,
                },
            ],
            reference,
            &["d_str_min_over_d0"],
            true,
        ),
    }
    .save(&plots.join("fig7b_str_min.png"))?;
    for (file, x, y, title, xl, yl) in [
        (
            "fig8a_cross_tstar.png",
            "t_over_tstar",
            "d_cross_y_over_d0",
            "cross-stream extent (Fig. 8a)",
            "t / t* after the load  [–]",
            "d_cross / d0  [–]",
        ),
        (
            "fig8b_cross_T.png",
            "t_over_T",
            "d_cross_y_over_d0",
            "cross-stream extent (Fig. 8b)",
            "t / T after the load,  T = We^0.4 t*  [–]",
            "d_cross / d0  [–]",
        ),
        (
            "fig9a_str_tstar.png",
            "t_over_tstar",
            "d_str_over_d0",
            "stream-wise extent (Fig. 9a)",
            "t / t* after the load  [–]",
            "d_str / d0  [–]",
        ),
        (
            "fig9b_str_T.png",
            "t_over_T",
            "d_str_over_d0",
            "stream-wise extent (Fig. 9b)",
            "t / T after the load,  T = We^0.4 t*  [–]",
            "d_str / d0  [–]",
        ),
    ] {
        let mut series: Vec<Series> = runs
            .iter()
            .enumerate()
            .map(|(k, r)| Series {
                label: format!("{} (We {:.1})", r.name, r.num("we")),
                points: r.curve(x, y),
                colour: PALETTE[k % PALETTE.len()],
                style: Style::Line,
            })
            .collect();
        if let Some(rf) = reference {
            series.extend(rf.series(x, &[y], |_, v| v));
        }
        Chart {
            title: title.into(),
            x_label: xl.into(),
            y_label: yl.into(),
            series,
        }
        .save(&plots.join(file))?;
    }
    two_fluid_figures(&runs, &plots)?;
    Ok(runs.len())
}

/// Figures 11 and 12: when the sweep holds drops with an inclusion, d_str
/// and d_cross,y over the time after the load [µs] of every case, grouped
/// by inflow velocity (ascending: fig11a/b, fig12a/b, …), pure and
/// two-fluid drops together, each curve ending where the drop's largest
/// body holds less than half the liquid. Physical time, not t/t*, because
/// t* differs between fuel and water.
fn two_fluid_figures(runs: &[RunData], plots: &Path) -> Result<()> {
    if !runs
        .iter()
        .any(|r| r.col("inclusion_volume_ratio").is_some())
    {
        return Ok(());
    }
    let speeds = distinct(runs, "u0_m_per_s");
    for (k, u0) in speeds.iter().enumerate() {
        let group: Vec<&RunData> = runs
            .iter()
            .filter(|r| (r.num("u0_m_per_s") - u0).abs() < 1e-6 * u0.abs())
            .collect();
        for (sub, y, yl, short) in [
            ("a", "d_str_over_d0", "d_str / d0  [–]", "str"),
            ("b", "d_cross_y_over_d0", "d_cross,y / d0  [–]", "cross"),
        ] {
            let series = group
                .iter()
                .enumerate()
                .map(|(c, r)| {
                    let ts = r.num("tstar_s") * 1e6;
                    Series {
                        label: r.name.clone(),
                        points: r
                            .curve_while_whole("t_over_tstar", y, 0.5)
                            .into_iter()
                            .map(|(t, v)| (t * ts, v))
                            .collect(),
                        colour: PALETTE[c % PALETTE.len()],
                        style: Style::Line,
                    }
                })
                .collect();
            let fig = 11 + k;
            Chart {
                title: format!("u0 = {u0} m/s (Fig. {fig}{sub})"),
                x_label: "time after the load  [µs]".into(),
                y_label: yl.into(),
                series,
            }
            .save(&plots.join(format!("fig{fig}{sub}_{short}_u{u0}.png")))?;
        }
    }
    Ok(())
}

const BLACK_LINE: [u8; 3] = [40, 40, 40];

/// `series` and the curves of `reference` against We among `wanted` (as
/// 1/v when `invert`: Figure 7b shows d0/d_str,min).
fn with_we_reference(
    mut series: Vec<Series>,
    reference: Option<&Reference>,
    wanted: &[&str],
    invert: bool,
) -> Vec<Series> {
    if let Some(rf) = reference {
        series.extend(rf.series("we", wanted, |_, v| if invert { 1.0 / v } else { v }));
    }
    series
}
