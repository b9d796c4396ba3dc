//! Crash-safe whole-file writes.
//!
//! [`write_atomic`] writes the new contents to a temporary file next to the
//! target, flushes it to disk, and renames it over the target. On POSIX file
//! systems the rename is atomic, so readers (and a run that is killed midway)
//! see either the complete old file or the complete new one, never a mix.

use std::fs::{self, File, OpenOptions};
use std::io::{self, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

/// Distinguishes temporary files of concurrent writers within one process.
static TMP_COUNTER: AtomicU64 = AtomicU64::new(0);

/// Wraps `e` so that its message names `path` (and what was being done),
/// keeping the original [`io::ErrorKind`].
pub(crate) fn with_path(path: &Path, what: &str, e: io::Error) -> io::Error {
    if what.is_empty() {
        io::Error::new(e.kind(), format!("{}: {}", path.display(), e))
    } else {
        io::Error::new(e.kind(), format!("{}: {}: {}", path.display(), what, e))
    }
}

/// Atomically replaces the file at `path` with `bytes`.
///
/// The data is first written to `.{filename}.tmp.{pid}.{n}` in the same
/// directory, fsynced, and then renamed over `path`. Finally the directory is
/// fsynced (best effort; failures there are ignored) so the rename itself is
/// durable. On failure the temporary file is removed (best effort) and the
/// previous contents of `path`, if any, are left untouched.
///
/// Errors keep their [`io::ErrorKind`] and their message names `path`.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> io::Result<()> {
    let file_name = path.file_name().ok_or_else(|| {
        with_path(
            path,
            "",
            io::Error::new(io::ErrorKind::InvalidInput, "path has no file name"),
        )
    })?;
    let dir = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    };

    let mut tmp_name = std::ffi::OsString::from(".");
    tmp_name.push(file_name);
    tmp_name.push(format!(
        ".tmp.{}.{}",
        std::process::id(),
        TMP_COUNTER.fetch_add(1, Ordering::Relaxed)
    ));
    let tmp = dir.join(tmp_name);

    if let Err(e) = write_and_sync(&tmp, bytes) {
        let _ = fs::remove_file(&tmp);
        return Err(with_path(
            path,
            &format!("writing temporary file {}", tmp.display()),
            e,
        ));
    }
    if let Err(e) = fs::rename(&tmp, path) {
        let _ = fs::remove_file(&tmp);
        return Err(with_path(
            path,
            &format!("renaming {} into place", tmp.display()),
            e,
        ));
    }
    sync_dir(&dir);
    Ok(())
}

fn write_and_sync(tmp: &Path, bytes: &[u8]) -> io::Result<()> {
    let mut f = OpenOptions::new()
        .write(true)
        .create(true)
        .truncate(true)
        .open(tmp)?;
    f.write_all(bytes)?;
    f.sync_all()
}

/// Best-effort fsync of a directory so a completed rename survives a crash.
/// Not supported on every platform (e.g. Windows), hence errors are ignored.
fn sync_dir(dir: &Path) {
    if let Ok(d) = File::open(dir) {
        let _ = d.sync_all();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scratch(name: &str) -> PathBuf {
        let d =
            std::env::temp_dir().join(format!("dropsph_atomic_{}_{}", name, std::process::id()));
        let _ = fs::remove_dir_all(&d);
        fs::create_dir_all(&d).expect("create scratch dir");
        d
    }

    #[test]
    fn replaces_contents_and_leaves_no_temp() {
        let d = scratch("replace");
        let p = d.join("a.txt");
        write_atomic(&p, b"first").expect("write 1");
        write_atomic(&p, b"second").expect("write 2");
        assert_eq!(fs::read(&p).expect("read"), b"second");
        let names: Vec<_> = fs::read_dir(&d)
            .expect("readdir")
            .map(|e| e.expect("entry").file_name())
            .collect();
        assert_eq!(names, vec![std::ffi::OsString::from("a.txt")]);
        let _ = fs::remove_dir_all(&d);
    }

    #[test]
    fn error_names_path() {
        let d = scratch("err");
        let p = d.join("missing_dir").join("b.txt");
        let e = write_atomic(&p, b"x").expect_err("must fail");
        assert_eq!(e.kind(), io::ErrorKind::NotFound);
        assert!(e.to_string().contains(&p.display().to_string()), "{e}");
        let _ = fs::remove_dir_all(&d);
    }
}
