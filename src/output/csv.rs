//! `history.csv`: one row of global diagnostics per sampled step.
//!
//! ```text
//! t,step,kinetic_energy,max_speed
//! 0e0,0e0,0e0,0e0
//! 1.25e-4,1e1,3.0517578125e-5,1.2e-2
//! ```
//!
//! The first column is always `t`; the caller names the rest (dropsph puts
//! `step` next, or the droplet columns first in a droplet case). Every number (including `step`) is written with Rust's `{:e}`
//! formatting, the shortest string that parses back to the identical `f64`,
//! so output is deterministic and round-trips exactly (including `-0e0` and
//! subnormals). Non-finite values are written as `nan`, `inf` and `-inf`
//! (the sign and payload of a NaN are not preserved).
//!
//! Each row is a single `write_all` of a complete `\n`-terminated line, so a
//! killed run leaves complete rows plus at most one partial trailing line
//! without a newline, which [`read_history`] ignores.

use std::fs::{File, OpenOptions};
use std::io::{self, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};

use super::atomic::with_path;

/// The fixed leading columns of every history file.
const LEADING: [&str; 1] = ["t"];

/// Appends rows to a `history.csv`.
#[derive(Debug)]
pub struct HistoryWriter {
    path: PathBuf,
    file: File,
    /// Total number of columns, including `t` and `step`.
    ncols: usize,
    /// Bytes in the file (header and complete rows).
    len: u64,
}

fn invalid_input(path: &Path, msg: String) -> io::Error {
    io::Error::new(
        io::ErrorKind::InvalidInput,
        format!("{}: {}", path.display(), msg),
    )
}

/// Formats one value for the history file.
fn format_value(x: f64) -> String {
    if x.is_nan() {
        "nan".to_string()
    } else if x == f64::INFINITY {
        "inf".to_string()
    } else if x == f64::NEG_INFINITY {
        "-inf".to_string()
    } else {
        format!("{x:e}")
    }
}

impl HistoryWriter {
    /// Creates (truncating) `path` and writes the header line
    /// `t,<columns...>`.
    ///
    /// `columns` are the diagnostic columns *after* the implicit leading
    /// `t`; each row passed to [`append`](Self::append) then has
    /// `columns.len() + 1` values. Column names must be non-empty, unique,
    /// must not be `t`, and must not contain `,`, `"`, `\r` or
    /// `\n`; otherwise [`io::ErrorKind::InvalidInput`] is returned.
    pub fn create(path: &Path, columns: &[String]) -> io::Result<Self> {
        for (i, c) in columns.iter().enumerate() {
            if c.is_empty() {
                return Err(invalid_input(
                    path,
                    format!("history column #{i} has an empty name"),
                ));
            }
            if LEADING.contains(&c.as_str()) {
                return Err(invalid_input(
                    path,
                    format!(
                        "history column {c:?} is implicit: `columns` lists only the columns after t"
                    ),
                ));
            }
            if c.contains([',', '"', '\r', '\n']) {
                return Err(invalid_input(
                    path,
                    format!("history column name {c:?} contains a comma, quote or newline"),
                ));
            }
            if columns[..i].contains(c) {
                return Err(invalid_input(
                    path,
                    format!("duplicate history column {c:?}"),
                ));
            }
        }

        let mut header = LEADING.join(",");
        for c in columns {
            header.push(',');
            header.push_str(c);
        }
        header.push('\n');

        let mut file = File::create(path).map_err(|e| with_path(path, "", e))?;
        file.write_all(header.as_bytes())
            .and_then(|()| file.flush())
            .map_err(|e| with_path(path, "", e))?;
        Ok(HistoryWriter {
            path: path.to_path_buf(),
            file,
            ncols: LEADING.len() + columns.len(),
            len: header.len() as u64,
        })
    }

    /// Reopens the history of a resumed run: the header must be the one
    /// `columns` give, and the file is cut to its first `len` bytes (the
    /// rows up to the checkpoint; rows a killed run wrote after it, and a
    /// partial last line, are dropped). Appends continue from there.
    pub fn resume(path: &Path, columns: &[String], len: u64) -> io::Result<Self> {
        let mut header = LEADING.join(",");
        for c in columns {
            header.push(',');
            header.push_str(c);
        }
        header.push('\n');
        let text = std::fs::read(path).map_err(|e| with_path(path, "", e))?;
        if !text.starts_with(header.as_bytes()) {
            return Err(invalid_input(
                path,
                "its header is not the one of this case's columns".into(),
            ));
        }
        if (text.len() as u64) < len || len < header.len() as u64 {
            return Err(invalid_input(
                path,
                format!(
                    "holds {} bytes, the checkpoint expects at least {len}",
                    text.len()
                ),
            ));
        }
        let file = OpenOptions::new()
            .write(true)
            .open(path)
            .map_err(|e| with_path(path, "", e))?;
        file.set_len(len).map_err(|e| with_path(path, "", e))?;
        let mut w = HistoryWriter {
            path: path.to_path_buf(),
            file,
            ncols: LEADING.len() + columns.len(),
            len,
        };
        w.file
            .seek(SeekFrom::Start(len))
            .map_err(|e| with_path(path, "", e))?;
        Ok(w)
    }

    /// Bytes written so far (the length a checkpoint records).
    pub fn bytes(&self) -> u64 {
        self.len
    }

    /// Forces the rows written so far to disk (before a checkpoint that
    /// refers to them).
    pub fn sync(&self) -> io::Result<()> {
        self.file
            .sync_data()
            .map_err(|e| with_path(&self.path, "", e))
    }

    /// Appends one row `[t, values...]` (length `columns.len() + 1`)
    /// as a single complete line, then flushes.
    ///
    /// A row of the wrong length gives [`io::ErrorKind::InvalidInput`] and
    /// writes nothing.
    pub fn append(&mut self, row: &[f64]) -> io::Result<()> {
        if row.len() != self.ncols {
            return Err(invalid_input(
                &self.path,
                format!(
                    "history row has {} values, expected {} (t, step and {} columns)",
                    row.len(),
                    self.ncols,
                    self.ncols - LEADING.len()
                ),
            ));
        }
        let mut line = String::with_capacity(24 * row.len());
        for (i, &x) in row.iter().enumerate() {
            if i > 0 {
                line.push(',');
            }
            line.push_str(&format_value(x));
        }
        line.push('\n');
        match self
            .file
            .write_all(line.as_bytes())
            .and_then(|()| self.file.flush())
        {
            Ok(()) => {
                self.len += line.len() as u64;
                Ok(())
            }
            Err(e) => {
                // a partial row (disk full) is cut off again
                let _ = self.file.set_len(self.len);
                let _ = self.file.seek(SeekFrom::Start(self.len));
                Err(with_path(&self.path, "", e))
            }
        }
    }
}

/// Parses a history file: returns the header column names (including `t`
/// and `step`) and the rows. A trailing partial line without a newline (from
/// a run killed mid-write) is ignored, as are blank lines; `\r\n` line
/// endings are accepted. Malformed content gives
/// [`io::ErrorKind::InvalidData`] naming the path and line.
pub fn read_history(path: &Path) -> io::Result<(Vec<String>, Vec<Vec<f64>>)> {
    let text = std::fs::read_to_string(path).map_err(|e| with_path(path, "", e))?;
    let bad = |line: usize, msg: String| {
        io::Error::new(
            io::ErrorKind::InvalidData,
            format!("{}:{}: {}", path.display(), line, msg),
        )
    };

    // Only newline-terminated lines are complete.
    let complete = match text.rfind('\n') {
        Some(i) => &text[..i],
        None => return Err(bad(1, "missing or incomplete header line".to_string())),
    };
    let mut lines = complete
        .split('\n')
        .map(|l| l.strip_suffix('\r').unwrap_or(l))
        .enumerate();

    let (_, header) = lines
        .next()
        .ok_or_else(|| bad(1, "missing header line".to_string()))?;
    let columns: Vec<String> = header.split(',').map(|s| s.trim().to_string()).collect();

    let mut rows = Vec::new();
    for (idx, line) in lines {
        let lineno = idx + 1;
        if line.trim().is_empty() {
            continue;
        }
        let row = line
            .split(',')
            .map(|s| {
                let s = s.trim();
                s.parse::<f64>()
                    .map_err(|e| bad(lineno, format!("bad number {s:?}: {e}")))
            })
            .collect::<io::Result<Vec<f64>>>()?;
        if row.len() != columns.len() {
            return Err(bad(
                lineno,
                format!(
                    "row has {} values, header has {} columns",
                    row.len(),
                    columns.len()
                ),
            ));
        }
        rows.push(row);
    }
    Ok((columns, rows))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn formatting() {
        assert_eq!(format_value(0.0), "0e0");
        assert_eq!(format_value(-0.0), "-0e0");
        assert_eq!(format_value(1e-300), "1e-300");
        assert_eq!(format_value(12345.0), "1.2345e4");
        assert_eq!(format_value(f64::NAN), "nan");
        assert_eq!(format_value(f64::INFINITY), "inf");
        assert_eq!(format_value(f64::NEG_INFINITY), "-inf");
        for s in ["nan", "inf", "-inf"] {
            assert!(s.parse::<f64>().is_ok());
        }
    }

    #[test]
    fn partial_trailing_line_ignored() {
        let d = std::env::temp_dir().join(format!("dropsph_csv_partial_{}", std::process::id()));
        std::fs::create_dir_all(&d).expect("mkdir");
        let p = d.join("history.csv");
        std::fs::write(&p, "t,step,e\n0e0,0e0,1e0\n1e-3,1e0,2.").expect("write");
        let (cols, rows) = read_history(&p).expect("read");
        assert_eq!(cols, ["t", "step", "e"]);
        assert_eq!(rows, vec![vec![0.0, 0.0, 1.0]]);
        let _ = std::fs::remove_dir_all(&d);
    }

    #[test]
    fn rejects_implicit_column_names() {
        let p = std::env::temp_dir().join("dropsph_csv_never_created.csv");
        let e = HistoryWriter::create(&p, &["t".to_string()]).expect_err("must fail");
        assert_eq!(e.kind(), io::ErrorKind::InvalidInput);
        assert!(!p.exists());
    }
}
