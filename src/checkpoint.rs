//! Checkpoints: the whole dynamic state of a run in one versioned binary
//! file with a checksum, written atomically, the last N kept.
//!
//! # File format (version 5, little-endian)
//!
//! | bytes | content |
//! |---|---|
//! | 8 | magic `DSPHCKPT` |
//! | 4 | format version (u32) |
//! | 4 | dimension (u32) |
//! | 8 | hash of the resolved case text (FNV-1a 64) |
//! | 8 | step (u64) |
//! | 8 | simulated time t (f64) |
//! | 8 | payload length L (u64) |
//! | L | payload: the state, as written by the `save_state` methods |
//! | 8 | FNV-1a 64 of every byte before it |
//!
//! FNV-1a is a bijection of its state for each input byte, so any single
//! changed byte changes the checksum; a truncated file fails the length
//! check. The payload is a flat sequence written by [`Encoder`] and read
//! back in the same order by [`Decoder`]; each section starts with a tag
//! so a mismatch is reported where it happens.
//!
//! # Exactness
//!
//! A checkpoint only observes the run: writing one changes nothing in the
//! state, so a run with checkpoints is the run without them. It holds every
//! owned particle field, the positions of the last neighbour-list rebuild
//! (the resumed run rebuilds the same list from them, see
//! [`crate::sim::Simulation::restore_state`]), the open boundaries' queue,
//! counters and markers, the load, and the driver's schedule (next history
//! row, next frame, the `.pvd` entries and the length of history.csv).
//! A resumed run therefore continues bit for bit. The payload ends with a
//! flag saying whether the list can be rebuilt exactly: a checkpoint of a
//! run on several MPI ranks holds every rank's particles (gathered on rank
//! 0, which writes the one file) and is resumed, on any number of ranks or
//! serially, with a fresh list (the same state, summed in another order:
//! within 1e-9 of the uninterrupted run rather than bit for bit). Version 2
//! added that flag, version 3 the adaptive skin's width and the list's age
//! before it (see [`crate::neighbors::skin`]), version 4 each particle's
//! resolution level (see [`crate::physics::levels`]), version 5 (with
//! levels only) the h factors of the last rebuild after the flag, on which
//! the list's pair radii depend; version-3 and -4 files are still read
//! (every particle at level 0 from version 3; a version-4 file with levels
//! rebuilds its list from the current h factors), so a run resumes across
//! the upgrade, bit for bit (checked on the default case).
//!
//! # Files
//!
//! `DIR/checkpoints/ckpt_<step>.bin`, written through
//! [`crate::output::atomic::write_atomic`] (temporary file, fsync, rename),
//! so a kill or a full disk leaves the previous checkpoints intact.

use crate::output::atomic::write_atomic;
use std::io;
use std::path::{Path, PathBuf};

const MAGIC: &[u8; 8] = b"DSPHCKPT";
/// The format version this build writes and reads (5: with resolution
/// levels, the h factors at the last list rebuild follow the reference
/// positions).
pub const VERSION: u32 = 5;

/// The oldest format version this build still reads (a version-3 file has
/// no particle levels: every particle is read at level 0).
pub const OLDEST: u32 = 3;
const HEADER: usize = 8 + 4 + 4 + 8 + 8 + 8 + 8;

/// FNV-1a 64 of `bytes`.
pub fn fnv1a(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in bytes {
        h ^= b as u64;
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

/// Appends values to a payload.
#[derive(Default)]
pub struct Encoder {
    pub buf: Vec<u8>,
}

impl Encoder {
    /// A section tag (checked on reading).
    pub fn tag(&mut self, t: &str) {
        self.u32(t.len() as u32);
        self.buf.extend_from_slice(t.as_bytes());
    }
    pub fn u8(&mut self, x: u8) {
        self.buf.push(x);
    }
    pub fn u32(&mut self, x: u32) {
        self.buf.extend_from_slice(&x.to_le_bytes());
    }
    pub fn u64(&mut self, x: u64) {
        self.buf.extend_from_slice(&x.to_le_bytes());
    }
    pub fn f64(&mut self, x: f64) {
        self.buf.extend_from_slice(&x.to_le_bytes());
    }
    pub fn bool(&mut self, x: bool) {
        self.u8(x as u8);
    }
    pub fn str(&mut self, s: &str) {
        self.u64(s.len() as u64);
        self.buf.extend_from_slice(s.as_bytes());
    }
    pub fn opt_f64(&mut self, x: Option<f64>) {
        self.bool(x.is_some());
        self.f64(x.unwrap_or(0.0));
    }
    pub fn f64s(&mut self, v: &[f64]) {
        self.u64(v.len() as u64);
        self.buf.reserve(8 * v.len());
        for x in v {
            self.f64(*x);
        }
    }
    pub fn vecs<const D: usize>(&mut self, v: &[[f64; D]]) {
        self.u64(v.len() as u64);
        self.buf.reserve(8 * D * v.len());
        for a in v {
            for x in a {
                self.f64(*x);
            }
        }
    }
    pub fn bytes(&mut self, v: &[u8]) {
        self.u64(v.len() as u64);
        self.buf.extend_from_slice(v);
    }
    pub fn u32s(&mut self, v: &[u32]) {
        self.u64(v.len() as u64);
        for x in v {
            self.u32(*x);
        }
    }
}

/// Why a checkpoint cannot be used.
#[derive(Debug, thiserror::Error)]
pub enum CheckpointError {
    #[error("{0}")]
    Io(#[from] io::Error),
    #[error("not a dropsph checkpoint (bad magic)")]
    Magic,
    #[error("format version {0}, this build reads versions {OLDEST} to {VERSION}")]
    Version(u32),
    #[error("truncated: {have} bytes, the header announces {want}")]
    Truncated { have: usize, want: usize },
    #[error("checksum mismatch (the file is corrupt)")]
    Checksum,
    #[error("written for a {0}D case, this case is {1}D")]
    Dim(u32, u32),
    #[error("written for another case (case hash {0:016x}, this case {1:016x})")]
    Case(u64, u64),
    #[error("payload: {0}")]
    Payload(String),
}

/// Reads values back in the order they were encoded.
pub struct Decoder<'a> {
    buf: &'a [u8],
    pos: usize,
    /// The format version of what is read (fields added later are absent
    /// from older files).
    pub version: u32,
}

impl<'a> Decoder<'a> {
    /// A decoder of this build's format.
    pub fn new(buf: &'a [u8]) -> Self {
        Decoder {
            buf,
            pos: 0,
            version: VERSION,
        }
    }

    /// A decoder of a file's payload in format `version`.
    pub fn of_version(buf: &'a [u8], version: u32) -> Self {
        Decoder {
            buf,
            pos: 0,
            version,
        }
    }
    fn take(&mut self, n: usize) -> Result<&'a [u8], CheckpointError> {
        if self.buf.len() - self.pos < n {
            return Err(CheckpointError::Payload(format!(
                "ends at byte {} while reading {n} more",
                self.pos
            )));
        }
        let s = &self.buf[self.pos..self.pos + n];
        self.pos += n;
        Ok(s)
    }
    pub fn tag(&mut self, t: &str) -> Result<(), CheckpointError> {
        let n = self.u32()? as usize;
        let s = self.take(n.min(64))?;
        if s != t.as_bytes() {
            return Err(CheckpointError::Payload(format!(
                "expected section `{t}`, found `{}`",
                String::from_utf8_lossy(s)
            )));
        }
        Ok(())
    }
    pub fn u8(&mut self) -> Result<u8, CheckpointError> {
        Ok(self.take(1)?[0])
    }
    pub fn u32(&mut self) -> Result<u32, CheckpointError> {
        Ok(u32::from_le_bytes(self.take(4)?.try_into().unwrap()))
    }
    pub fn u64(&mut self) -> Result<u64, CheckpointError> {
        Ok(u64::from_le_bytes(self.take(8)?.try_into().unwrap()))
    }
    pub fn f64(&mut self) -> Result<f64, CheckpointError> {
        Ok(f64::from_le_bytes(self.take(8)?.try_into().unwrap()))
    }
    pub fn bool(&mut self) -> Result<bool, CheckpointError> {
        Ok(self.u8()? != 0)
    }
    pub fn str(&mut self) -> Result<String, CheckpointError> {
        let n = self.len(1)?;
        String::from_utf8(self.take(n)?.to_vec())
            .map_err(|_| CheckpointError::Payload("a string is not UTF-8".into()))
    }
    pub fn opt_f64(&mut self) -> Result<Option<f64>, CheckpointError> {
        let some = self.bool()?;
        let x = self.f64()?;
        Ok(some.then_some(x))
    }
    /// A length prefix, checked against the bytes left (`size` per item).
    pub fn len(&mut self, size: usize) -> Result<usize, CheckpointError> {
        let n = self.u64()?;
        let left = (self.buf.len() - self.pos) as u64;
        if n.saturating_mul(size as u64) > left {
            return Err(CheckpointError::Payload(format!(
                "an array of {n} items at byte {} overruns the payload",
                self.pos
            )));
        }
        Ok(n as usize)
    }
    pub fn f64s(&mut self) -> Result<Vec<f64>, CheckpointError> {
        let n = self.len(8)?;
        (0..n).map(|_| self.f64()).collect()
    }
    pub fn vecs<const D: usize>(&mut self) -> Result<Vec<[f64; D]>, CheckpointError> {
        let n = self.len(8 * D)?;
        let mut v = Vec::with_capacity(n);
        for _ in 0..n {
            let mut a = [0.0; D];
            for x in a.iter_mut() {
                *x = self.f64()?;
            }
            v.push(a);
        }
        Ok(v)
    }
    pub fn bytes(&mut self) -> Result<Vec<u8>, CheckpointError> {
        let n = self.len(1)?;
        Ok(self.take(n)?.to_vec())
    }
    pub fn u32s(&mut self) -> Result<Vec<u32>, CheckpointError> {
        let n = self.len(4)?;
        (0..n).map(|_| self.u32()).collect()
    }
    /// Whether every byte was read.
    pub fn is_done(&self) -> bool {
        self.pos == self.buf.len()
    }

    /// Fails unless every byte was read.
    pub fn finish(&self) -> Result<(), CheckpointError> {
        if self.pos != self.buf.len() {
            return Err(CheckpointError::Payload(format!(
                "{} bytes left over",
                self.buf.len() - self.pos
            )));
        }
        Ok(())
    }
}

/// What the header of a checkpoint says.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Header {
    /// The format version (written: [`VERSION`]).
    pub version: u32,
    pub dim: u32,
    pub case_hash: u64,
    pub step: u64,
    pub t: f64,
}

/// The whole file for a header and a payload.
pub fn encode_file(h: &Header, payload: &[u8]) -> Vec<u8> {
    let mut b = Vec::with_capacity(HEADER + payload.len() + 8);
    b.extend_from_slice(MAGIC);
    b.extend_from_slice(&VERSION.to_le_bytes());
    b.extend_from_slice(&h.dim.to_le_bytes());
    b.extend_from_slice(&h.case_hash.to_le_bytes());
    b.extend_from_slice(&h.step.to_le_bytes());
    b.extend_from_slice(&h.t.to_le_bytes());
    b.extend_from_slice(&(payload.len() as u64).to_le_bytes());
    b.extend_from_slice(payload);
    let sum = fnv1a(&b);
    b.extend_from_slice(&sum.to_le_bytes());
    b
}

/// Checks a whole file; returns its header and payload.
pub fn decode_file(bytes: &[u8]) -> Result<(Header, &[u8]), CheckpointError> {
    if bytes.len() < 8 || &bytes[..8] != MAGIC {
        return Err(CheckpointError::Magic);
    }
    if bytes.len() < HEADER {
        return Err(CheckpointError::Truncated {
            have: bytes.len(),
            want: HEADER + 8,
        });
    }
    let u32_at = |o: usize| u32::from_le_bytes(bytes[o..o + 4].try_into().unwrap());
    let u64_at = |o: usize| u64::from_le_bytes(bytes[o..o + 8].try_into().unwrap());
    let version = u32_at(8);
    if !(OLDEST..=VERSION).contains(&version) {
        return Err(CheckpointError::Version(version));
    }
    let h = Header {
        version,
        dim: u32_at(12),
        case_hash: u64_at(16),
        step: u64_at(24),
        t: f64::from_bits(u64_at(32)),
    };
    let len = u64_at(40);
    let want = (HEADER as u64).saturating_add(len).saturating_add(8);
    if bytes.len() as u64 != want {
        return Err(CheckpointError::Truncated {
            have: bytes.len(),
            want: want.min(usize::MAX as u64) as usize,
        });
    }
    let end = HEADER + len as usize;
    if fnv1a(&bytes[..end]) != u64_at(end) {
        return Err(CheckpointError::Checksum);
    }
    Ok((h, &bytes[HEADER..end]))
}

/// The checkpoint folder of a run folder.
pub fn folder(run: &Path) -> PathBuf {
    run.join("checkpoints")
}

/// The checkpoint files of a run folder, newest (highest step) first.
pub fn list(run: &Path) -> Vec<(u64, PathBuf)> {
    let mut v: Vec<(u64, PathBuf)> = std::fs::read_dir(folder(run))
        .into_iter()
        .flatten()
        .flatten()
        .filter_map(|e| {
            let name = e.file_name().into_string().ok()?;
            let step = name.strip_prefix("ckpt_")?.strip_suffix(".bin")?;
            Some((step.parse().ok()?, e.path()))
        })
        .collect();
    v.sort_by_key(|e| std::cmp::Reverse(e.0));
    v
}

/// Writes a checkpoint for `step` atomically and deletes all but the
/// newest `keep` (only once the new one is safely in place). Temporary
/// files of an earlier killed write are removed.
pub fn write(run: &Path, h: &Header, payload: &[u8], keep: usize) -> io::Result<PathBuf> {
    let dir = folder(run);
    std::fs::create_dir_all(&dir).map_err(|e| {
        io::Error::new(
            e.kind(),
            format!("cannot create the checkpoint folder {}: {e}", dir.display()),
        )
    })?;
    let path = dir.join(format!("ckpt_{:012}.bin", h.step));
    write_atomic(&path, &encode_file(h, payload))?;
    for (_, old) in list(run).into_iter().skip(keep.max(1)) {
        let _ = std::fs::remove_file(old);
    }
    remove_temporaries(&dir);
    Ok(path)
}

/// Removes `.ckpt_*.tmp.*` files left by a write that was killed.
fn remove_temporaries(dir: &Path) {
    for e in std::fs::read_dir(dir).into_iter().flatten().flatten() {
        if let Ok(name) = e.file_name().into_string()
            && name.starts_with(".ckpt_")
            && name.contains(".tmp.")
        {
            let _ = std::fs::remove_file(e.path());
        }
    }
}

/// A valid checkpoint read back.
pub struct Loaded {
    pub path: PathBuf,
    pub header: Header,
    pub payload: Vec<u8>,
}

/// The newest checkpoint of `run` that passes every check for this
/// dimension and case; `warn` is told about each one skipped, and why.
/// `payload_ok` is a further check (decoding the state).
pub fn newest_valid(
    run: &Path,
    dim: u32,
    case_hash: Option<u64>,
    mut warn: impl FnMut(&Path, &CheckpointError),
) -> Option<Loaded> {
    for (_, path) in list(run) {
        let check = || -> Result<Loaded, CheckpointError> {
            let bytes = std::fs::read(&path)?;
            let (h, payload) = decode_file(&bytes)?;
            if h.dim != dim {
                return Err(CheckpointError::Dim(h.dim, dim));
            }
            if let Some(c) = case_hash
                && h.case_hash != c
            {
                return Err(CheckpointError::Case(h.case_hash, c));
            }
            Ok(Loaded {
                path: path.clone(),
                header: h,
                payload: payload.to_vec(),
            })
        };
        match check() {
            Ok(l) => return Some(l),
            Err(e) => warn(&path, &e),
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    fn header() -> Header {
        Header {
            version: VERSION,
            dim: 2,
            case_hash: 42,
            step: 7,
            t: 0.5,
        }
    }

    #[test]
    fn round_trip_and_every_flipped_byte_is_detected() {
        let mut e = Encoder::default();
        e.tag("x");
        e.f64s(&[1.0, -2.5, f64::MIN_POSITIVE]);
        e.vecs(&[[1.0, 2.0], [3.0, 4.0]]);
        e.str("fuel");
        e.opt_f64(None);
        let file = encode_file(&header(), &e.buf);
        let (h, p) = decode_file(&file).unwrap();
        assert_eq!(h, header());
        let mut d = Decoder::new(p);
        d.tag("x").unwrap();
        assert_eq!(d.f64s().unwrap(), vec![1.0, -2.5, f64::MIN_POSITIVE]);
        assert_eq!(d.vecs::<2>().unwrap(), vec![[1.0, 2.0], [3.0, 4.0]]);
        assert_eq!(d.str().unwrap(), "fuel");
        assert_eq!(d.opt_f64().unwrap(), None);
        d.finish().unwrap();
        for i in 0..file.len() {
            for bit in [0u8, 3, 7] {
                let mut bad = file.clone();
                bad[i] ^= 1 << bit;
                assert!(decode_file(&bad).is_err(), "flip of bit {bit} in byte {i}");
            }
        }
        for n in 0..file.len() {
            assert!(decode_file(&file[..n]).is_err(), "truncated to {n}");
        }
    }

    #[test]
    fn bad_lengths_are_errors_not_panics() {
        let mut e = Encoder::default();
        e.u64(u64::MAX);
        let mut d = Decoder::new(&e.buf);
        assert!(d.f64s().is_err());
        let mut d = Decoder::new(&e.buf[..3]);
        assert!(d.u64().is_err());
    }
}
