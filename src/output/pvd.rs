//! ParaView Collection (`.pvd`) index of the snapshot time series.
//!
//! ```text
//! <?xml version="1.0"?>
//! <VTKFile type="Collection" version="0.1" byte_order="LittleEndian">
//!   <Collection>
//!     <DataSet timestep="2.5e-3" group="" part="0" file="frames/frame_000001.vtu"/>
//!   </Collection>
//! </VTKFile>
//! ```
//!
//! Times are written with Rust's `{:e}` formatting (shortest representation
//! that parses back to the identical `f64`), so [`PvdWriter::from_existing`]
//! recovers them exactly. File names are stored as given, normally relative
//! to the directory containing the `.pvd`.

use std::io;
use std::path::{Path, PathBuf};

use super::atomic::{with_path, write_atomic};
use super::xml::{escape_attr, parse_tags};

/// Maintains a `.pvd` file, rewriting it atomically on every [`add`](Self::add).
#[derive(Debug, Clone)]
pub struct PvdWriter {
    path: PathBuf,
    entries: Vec<(f64, String)>,
}

impl PvdWriter {
    /// A writer with no entries for `path`. Nothing is written until the
    /// first [`add`](Self::add).
    pub fn new(path: &Path) -> Self {
        PvdWriter {
            path: path.to_path_buf(),
            entries: Vec::new(),
        }
    }

    /// Loads the entries of an existing `.pvd` (e.g. one written by this
    /// type) so that a resumed run keeps appending to it. Only the
    /// `timestep` and `file` attributes of each `<DataSet>` are kept.
    pub fn from_existing(path: &Path) -> io::Result<Self> {
        let text = std::fs::read_to_string(path).map_err(|e| with_path(path, "", e))?;
        let bad = |msg: String| {
            io::Error::new(
                io::ErrorKind::InvalidData,
                format!("{}: {}", path.display(), msg),
            )
        };
        let tags = parse_tags(&text).map_err(&bad)?;
        let root = tags
            .iter()
            .find(|t| t.name == "VTKFile" && !t.closing)
            .ok_or_else(|| bad("no <VTKFile> element".to_string()))?;
        if root.attr("type") != Some("Collection") {
            return Err(bad(format!(
                "VTKFile type is {:?}, expected \"Collection\"",
                root.attr("type")
            )));
        }
        let mut entries = Vec::new();
        for t in tags.iter().filter(|t| t.name == "DataSet" && !t.closing) {
            let ts = t
                .attr("timestep")
                .ok_or_else(|| bad("DataSet without timestep".to_string()))?;
            let time = ts
                .trim()
                .parse::<f64>()
                .map_err(|e| bad(format!("bad timestep {ts:?}: {e}")))?;
            let file = t
                .attr("file")
                .ok_or_else(|| bad("DataSet without file".to_string()))?;
            entries.push((time, file.to_string()));
        }
        Ok(PvdWriter {
            path: path.to_path_buf(),
            entries,
        })
    }

    /// A writer holding `entries` (a resumed run's), written out at once
    /// so the file on disk matches them.
    pub fn with_entries(path: &Path, entries: Vec<(f64, String)>) -> io::Result<Self> {
        write_atomic(path, render(&entries).as_bytes())?;
        Ok(PvdWriter {
            path: path.to_path_buf(),
            entries,
        })
    }

    /// Appends a snapshot (`file`, normally relative to the `.pvd`'s
    /// directory, e.g. `frames/frame_000012.vtu`) at physical time `time`
    /// and atomically rewrites the whole `.pvd`.
    ///
    /// A non-finite `time` gives [`io::ErrorKind::InvalidInput`]. If writing
    /// fails the entry is not recorded, so the in-memory list keeps matching
    /// the file on disk.
    pub fn add(&mut self, time: f64, file: &str) -> io::Result<()> {
        if !time.is_finite() {
            return Err(io::Error::new(
                io::ErrorKind::InvalidInput,
                format!(
                    "{}: non-finite snapshot time {time} for {file:?}",
                    self.path.display()
                ),
            ));
        }
        self.entries.push((time, file.to_string()));
        let result = write_atomic(&self.path, render(&self.entries).as_bytes());
        if result.is_err() {
            self.entries.pop();
        }
        result
    }

    /// The `(time, file)` entries, in insertion order.
    pub fn entries(&self) -> &[(f64, String)] {
        &self.entries
    }
}

fn render(entries: &[(f64, String)]) -> String {
    let mut s = String::with_capacity(160 + 96 * entries.len());
    s.push_str("<?xml version=\"1.0\"?>\n");
    s.push_str("<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"LittleEndian\">\n");
    s.push_str("  <Collection>\n");
    for (t, f) in entries {
        s.push_str(&format!(
            "    <DataSet timestep=\"{t:e}\" group=\"\" part=\"0\" file=\"{}\"/>\n",
            escape_attr(f)
        ));
    }
    s.push_str("  </Collection>\n");
    s.push_str("</VTKFile>\n");
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn render_format() {
        let s = render(&[(0.0, "frames/a.vtu".into()), (2.5e-3, "b&c.vtu".into())]);
        assert!(s.contains(r#"<DataSet timestep="0e0" group="" part="0" file="frames/a.vtu"/>"#));
        assert!(s.contains(r#"timestep="2.5e-3" group="" part="0" file="b&amp;c.vtu""#));
    }

    #[test]
    fn rejects_non_finite_time() {
        let mut w = PvdWriter::new(Path::new("/nonexistent_dir_dropsph/x.pvd"));
        let e = w.add(f64::NAN, "a.vtu").expect_err("must fail");
        assert_eq!(e.kind(), io::ErrorKind::InvalidInput);
        assert!(w.entries().is_empty());
    }

    #[test]
    fn failed_write_does_not_record_entry() {
        let mut w = PvdWriter::new(Path::new("/nonexistent_dir_dropsph/x.pvd"));
        assert!(w.add(1.0, "a.vtu").is_err());
        assert!(w.entries().is_empty());
    }
}
