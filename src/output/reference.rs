//! Reference curves a user supplies for the report's figures
//! (`dropsph report DIR --reference FILE`): a CSV with a header row whose
//! first column is the x quantity and whose other columns are y quantities,
//! named as in history.csv and summary.json:
//!
//! * x `t_over_tstar` or `t_over_T`, y `d_str_over_d0`, `d_cross_over_d0`
//!   (the same as `d_cross_y_over_d0`) or `d_cross_z_over_d0`: drawn on a
//!   run's `deformation` figure (t/t* only) and on the sweep's Figures 8
//!   and 9 against the same x;
//! * x `we`, y `d_cross_max_over_d0` or `d_str_min_over_d0`: drawn on
//!   Figures 7a and 7b (the latter as d0/d_str,min, as the figure shows).
//!
//! Empty cells are gaps. Any other name, a non-number or a file without
//! data is refused with the file, the line and the column.

use crate::output::plot::{Series, Style};
use anyhow::{Context, Result, bail};
use std::path::Path;

/// The y quantities drawn against time.
const OVER_TIME: &[&str] = &[
    "d_str_over_d0",
    "d_cross_over_d0",
    "d_cross_y_over_d0",
    "d_cross_z_over_d0",
];

/// The x quantities, each with the y quantities it may carry.
const ACCEPTED: [(&str, &[&str]); 3] = [
    ("t_over_tstar", OVER_TIME),
    ("t_over_T", OVER_TIME),
    ("we", &["d_cross_max_over_d0", "d_str_min_over_d0"]),
];

/// Markers of the reference curves (greys and a dark violet, distinct from
/// the run palette).
const COLOURS: [[u8; 3]; 4] = [
    [60, 60, 60],
    [110, 40, 120],
    [140, 140, 140],
    [30, 100, 110],
];

/// Reference curves read from one CSV file.
#[derive(Clone, Debug)]
pub struct Reference {
    /// The file's name without its folder, for the legend.
    pub label: String,
    /// The x quantity (the first column's name).
    pub x: String,
    /// Each y column's canonical name and its (x, y) points.
    pub columns: Vec<(String, Vec<(f64, f64)>)>,
}

/// `d_cross_over_d0` is the cross-stream extent along y.
fn canonical(y: &str) -> &str {
    if y == "d_cross_over_d0" {
        "d_cross_y_over_d0"
    } else {
        y
    }
}

impl Reference {
    /// Reads and checks `path` (see the module docs).
    pub fn load(path: &Path) -> Result<Reference> {
        let shown = path.display();
        let mut rd = csv::ReaderBuilder::new()
            .has_headers(true)
            .trim(csv::Trim::All)
            .from_path(path)
            .with_context(|| format!("--reference {shown}: cannot read the file"))?;
        let head: Vec<String> = rd
            .headers()
            .with_context(|| format!("--reference {shown}: cannot read the header row"))?
            .iter()
            .map(String::from)
            .collect();
        let xs: Vec<&str> = ACCEPTED.iter().map(|a| a.0).collect();
        let Some(&(x, ys)) = head
            .first()
            .and_then(|h| ACCEPTED.iter().find(|a| a.0 == h))
        else {
            bail!(
                "--reference {shown}: line 1: the first column must be the x quantity, one of {} (got `{}`)",
                xs.join(", "),
                head.first().map_or("", |s| s.as_str())
            );
        };
        if head.len() < 2 {
            bail!("--reference {shown}: line 1: no y column after `{x}`");
        }
        for h in &head[1..] {
            if !ys.contains(&h.as_str()) {
                bail!(
                    "--reference {shown}: line 1: column `{h}` is not a quantity drawn against `{x}` (accepted: {})",
                    ys.join(", ")
                );
            }
        }
        let mut columns: Vec<(String, Vec<(f64, f64)>)> = head[1..]
            .iter()
            .map(|h| (canonical(h).to_string(), Vec::new()))
            .collect();
        for (k, rec) in rd.records().enumerate() {
            let line = k + 2;
            let rec = rec.with_context(|| format!("--reference {shown}: line {line}"))?;
            let num = |c: usize| -> Result<Option<f64>> {
                let s = rec.get(c).unwrap_or("");
                if s.is_empty() {
                    return Ok(None);
                }
                match s.parse::<f64>() {
                    Ok(v) if v.is_finite() => Ok(Some(v)),
                    _ => bail!(
                        "--reference {shown}: line {line}: column `{}`: not a finite number: `{s}`",
                        head[c]
                    ),
                }
            };
            let Some(xv) = num(0)? else {
                continue;
            };
            for (c, col) in columns.iter_mut().enumerate() {
                if let Some(yv) = num(c + 1)? {
                    col.1.push((xv, yv));
                }
            }
        }
        if columns.iter().all(|c| c.1.is_empty()) {
            bail!("--reference {shown}: no data rows");
        }
        let label = path
            .file_name()
            .map_or_else(|| shown.to_string(), |n| n.to_string_lossy().into_owned());
        Ok(Reference {
            label,
            x: x.to_string(),
            columns,
        })
    }

    /// The marker series of the columns `wanted` (canonical names) against
    /// `x`; none when the file's x is another quantity. `map` turns a
    /// column's value into what the figure shows.
    pub fn series(&self, x: &str, wanted: &[&str], map: impl Fn(&str, f64) -> f64) -> Vec<Series> {
        if self.x != x {
            return Vec::new();
        }
        self.columns
            .iter()
            .filter(|(name, _)| wanted.contains(&name.as_str()))
            .enumerate()
            .map(|(k, (name, pts))| Series {
                label: format!("reference {}: {name}", self.label),
                points: pts.iter().map(|&(a, b)| (a, map(name, b))).collect(),
                colour: COLOURS[k % COLOURS.len()],
                style: Style::Markers,
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn file(name: &str, text: &str) -> std::path::PathBuf {
        let d = std::env::temp_dir().join(format!("dropsph_ref_{}", std::process::id()));
        std::fs::create_dir_all(&d).unwrap();
        let p = d.join(name);
        std::fs::write(&p, text).unwrap();
        p
    }

    #[test]
    fn a_reference_file_is_read_and_checked() {
        let p = file(
            "vof.csv",
            "t_over_tstar, d_cross_over_d0, d_str_over_d0\n0.0, 1.0, 1.0\n0.5, 1.2,\n1.0, 1.5, 0.6\n",
        );
        let r = Reference::load(&p).unwrap();
        assert_eq!(r.x, "t_over_tstar");
        assert_eq!(r.columns[0].0, "d_cross_y_over_d0");
        assert_eq!(r.columns[0].1, vec![(0.0, 1.0), (0.5, 1.2), (1.0, 1.5)]);
        assert_eq!(r.columns[1].1.len(), 2, "an empty cell is a gap");
        let s = r.series("t_over_tstar", &["d_str_over_d0"], |_, v| v);
        assert_eq!(s.len(), 1);
        assert!(s[0].label.contains("vof.csv") && s[0].label.contains("d_str_over_d0"));
        assert!(r.series("we", &["d_str_over_d0"], |_, v| v).is_empty());
        // refused, each naming what is wrong
        for (text, needle) in [
            ("time,d_str_over_d0\n0,1\n", "first column"),
            ("t_over_tstar,d_strr_over_d0\n0,1\n", "`d_strr_over_d0`"),
            (
                "t_over_tstar,d_str_over_d0\n0,abc\n",
                "line 2: column `d_str_over_d0`",
            ),
            ("t_over_tstar,d_str_over_d0\n", "no data rows"),
            ("we\n1\n", "no y column"),
            ("we,d_cross_max_over_d0\n1,nan\n", "not a finite number"),
        ] {
            let p = file("bad.csv", text);
            let e = format!("{:#}", Reference::load(&p).unwrap_err());
            assert!(e.contains(needle) && e.contains("bad.csv"), "{text:?}: {e}");
        }
        let e = format!(
            "{:#}",
            Reference::load(Path::new("/no/such.csv")).unwrap_err()
        );
        assert!(e.contains("/no/such.csv"), "{e}");
        let _ = std::fs::remove_dir_all(p.parent().unwrap());
    }
}
