//! VTK XML `UnstructuredGrid` (`.vtu`) snapshots of the particle set.
//!
//! Layout written by [`write_vtu`]:
//!
//! ```text
//! <?xml version="1.0"?>
//! <VTKFile type="UnstructuredGrid" version="1.0" byte_order="LittleEndian" header_type="UInt64">
//!   <UnstructuredGrid>
//!     <Piece NumberOfPoints="N" NumberOfCells="N">
//!       <PointData>
//!         <DataArray type="Float64|Int32" Name=".." NumberOfComponents="k" format="appended" offset=".."/>
//!         ...
//!       </PointData>
//!       <Points>
//!         <DataArray type="Float64" Name="Points" NumberOfComponents="3" format="appended" offset=".."/>
//!       </Points>
//!       <Cells>
//!         <DataArray type="Int64" Name="connectivity" format="appended" offset=".."/>
//!         <DataArray type="Int64" Name="offsets" format="appended" offset=".."/>
//!         <DataArray type="UInt8" Name="types" format="appended" offset=".."/>
//!       </Cells>
//!     </Piece>
//!   </UnstructuredGrid>
//!   <AppendedData encoding="raw">
//!    _<blocks>
//!   </AppendedData>
//! </VTKFile>
//! ```
//!
//! `NumberOfComponents` is omitted for scalar fields (as VTK itself does), so
//! readers such as meshio return them as flat `(N,)` arrays.
//!
//! Each block in the appended section is a little-endian `u64` byte count
//! followed by that many bytes of little-endian, component-interleaved values;
//! an array's `offset` is the position of its block relative to the byte just
//! after the `_` marker. No compression. Each point `i` is its own
//! `VTK_VERTEX` (type 1) cell with connectivity `[i]`.
//!
//! The readers in this module ([`read_vtu_points`], [`read_vtu_field_f64`],
//! [`read_vtu_field_i32`]) understand exactly this flavour of the format
//! (appended raw data, `UInt64` headers, little-endian, uncompressed) and are
//! meant for tests and restart tooling, not for arbitrary VTK files.

use std::io;
use std::path::Path;

use super::atomic::{with_path, write_atomic};
use super::xml::{escape_attr, parse_tags};

/// VTK cell type id of a single-point cell.
const VTK_VERTEX: u8 = 1;

/// Per-point values of one output field, interleaved by component
/// (`[x0, y0, z0, x1, y1, z1, ...]` for a 3-vector).
#[derive(Debug, Clone, Copy)]
pub enum FieldValues<'a> {
    /// Written as VTK `Float64`.
    F64(&'a [f64]),
    /// Written as VTK `Int32`.
    I32(&'a [i32]),
}

impl FieldValues<'_> {
    fn len(&self) -> usize {
        match self {
            FieldValues::F64(v) => v.len(),
            FieldValues::I32(v) => v.len(),
        }
    }

    fn vtk_type(&self) -> &'static str {
        match self {
            FieldValues::F64(_) => "Float64",
            FieldValues::I32(_) => "Int32",
        }
    }
}

/// One named point-data array.
#[derive(Debug, Clone, Copy)]
pub struct Field<'a> {
    /// Array name as shown in ParaView.
    pub name: &'a str,
    /// Number of components per point (1 for scalars, 3 for vectors, ...).
    pub ncomp: usize,
    /// `ncomp * npoints` interleaved values.
    pub values: FieldValues<'a>,
}

fn invalid_input(msg: String) -> io::Error {
    io::Error::new(io::ErrorKind::InvalidInput, msg)
}

fn invalid_data(path: &Path, msg: impl std::fmt::Display) -> io::Error {
    io::Error::new(
        io::ErrorKind::InvalidData,
        format!("{}: {}", path.display(), msg),
    )
}

/// Appends one raw block (u64 byte count + payload) produced by `fill`.
fn push_block(blob: &mut Vec<u8>, nbytes: usize, fill: impl FnOnce(&mut Vec<u8>)) {
    blob.extend_from_slice(&(nbytes as u64).to_le_bytes());
    let start = blob.len();
    fill(blob);
    debug_assert_eq!(blob.len() - start, nbytes);
}

/// Writes `points` and the point `fields` to `path` as a `.vtu` file
/// (see the module docs for the exact layout). The file is assembled in
/// memory and then written with [`write_atomic`], so `path` is never left
/// half-written.
///
/// Returns [`io::ErrorKind::InvalidInput`] (naming the field) if a field has
/// an empty or duplicate name, `ncomp == 0`, or `values.len() != ncomp *
/// points.len()`. I/O errors name `path`.
pub fn write_vtu(path: &Path, points: &[[f64; 3]], fields: &[Field<'_>]) -> io::Result<()> {
    let bytes = encode_vtu(points, fields).map_err(|e| with_path(path, "", e))?;
    write_atomic(path, &bytes)
}

fn encode_vtu(points: &[[f64; 3]], fields: &[Field<'_>]) -> io::Result<Vec<u8>> {
    let n = points.len();
    for (i, f) in fields.iter().enumerate() {
        if f.name.is_empty() {
            return Err(invalid_input(format!("field #{i} has an empty name")));
        }
        if fields[..i].iter().any(|g| g.name == f.name) {
            return Err(invalid_input(format!("duplicate field name {:?}", f.name)));
        }
        if f.ncomp == 0 {
            return Err(invalid_input(format!(
                "field {:?}: ncomp must be at least 1",
                f.name
            )));
        }
        let expected = f.ncomp.checked_mul(n);
        if expected != Some(f.values.len()) {
            return Err(invalid_input(format!(
                "field {:?}: has {} values, expected ncomp ({}) * npoints ({})",
                f.name,
                f.values.len(),
                f.ncomp,
                n
            )));
        }
    }

    // Payload sizes; the lengths were validated above, so these cannot
    // overflow for anything that fits in memory.
    let field_bytes = |f: &Field<'_>| match f.values {
        FieldValues::F64(v) => v.len() * 8,
        FieldValues::I32(v) => v.len() * 4,
    };
    let blob_len = fields.iter().map(|f| 8 + field_bytes(f)).sum::<usize>()
        + (8 + 24 * n)
        + (8 + 8 * n)
        + (8 + 8 * n)
        + (8 + n);

    let mut header = String::with_capacity(1024 + 160 * fields.len());
    let mut offset: usize = 0;
    let mut array =
        |header: &mut String, vtk_type: &str, name: &str, ncomp: Option<usize>, nbytes: usize| {
            header.push_str("        <DataArray type=\"");
            header.push_str(vtk_type);
            header.push_str("\" Name=\"");
            header.push_str(&escape_attr(name));
            header.push('"');
            if let Some(k) = ncomp {
                header.push_str(&format!(" NumberOfComponents=\"{k}\""));
            }
            header.push_str(&format!(" format=\"appended\" offset=\"{offset}\"/>\n"));
            offset += 8 + nbytes;
        };

    header.push_str("<?xml version=\"1.0\"?>\n");
    header.push_str(
        "<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" \
         byte_order=\"LittleEndian\" header_type=\"UInt64\">\n",
    );
    header.push_str("  <UnstructuredGrid>\n");
    header.push_str(&format!(
        "    <Piece NumberOfPoints=\"{n}\" NumberOfCells=\"{n}\">\n"
    ));
    header.push_str("      <PointData>\n");
    for f in fields {
        array(
            &mut header,
            f.values.vtk_type(),
            f.name,
            (f.ncomp > 1).then_some(f.ncomp),
            field_bytes(f),
        );
    }
    header.push_str("      </PointData>\n");
    header.push_str("      <Points>\n");
    array(&mut header, "Float64", "Points", Some(3), 24 * n);
    header.push_str("      </Points>\n");
    header.push_str("      <Cells>\n");
    array(&mut header, "Int64", "connectivity", None, 8 * n);
    array(&mut header, "Int64", "offsets", None, 8 * n);
    array(&mut header, "UInt8", "types", None, n);
    header.push_str("      </Cells>\n");
    header.push_str("    </Piece>\n");
    header.push_str("  </UnstructuredGrid>\n");
    header.push_str("  <AppendedData encoding=\"raw\">\n   _");
    debug_assert_eq!(offset, blob_len);

    const TRAILER: &str = "\n  </AppendedData>\n</VTKFile>\n";
    let mut out = Vec::with_capacity(header.len() + blob_len + TRAILER.len());
    out.extend_from_slice(header.as_bytes());

    for f in fields {
        push_block(&mut out, field_bytes(f), |b| match f.values {
            FieldValues::F64(v) => v.iter().for_each(|x| b.extend_from_slice(&x.to_le_bytes())),
            FieldValues::I32(v) => v.iter().for_each(|x| b.extend_from_slice(&x.to_le_bytes())),
        });
    }
    push_block(&mut out, 24 * n, |b| {
        for p in points {
            for c in p {
                b.extend_from_slice(&c.to_le_bytes());
            }
        }
    });
    push_block(&mut out, 8 * n, |b| {
        (0..n as i64).for_each(|i| b.extend_from_slice(&i.to_le_bytes()));
    });
    push_block(&mut out, 8 * n, |b| {
        (1..=n as i64).for_each(|i| b.extend_from_slice(&i.to_le_bytes()));
    });
    push_block(&mut out, n, |b| b.resize(b.len() + n, VTK_VERTEX));

    out.extend_from_slice(TRAILER.as_bytes());
    Ok(out)
}

// ---------------------------------------------------------------------------
// Reader
// ---------------------------------------------------------------------------

/// Which element of the `<Piece>` a `<DataArray>` belongs to.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Section {
    PointData,
    CellData,
    Points,
    Cells,
    Other,
}

#[derive(Debug, Clone)]
struct ArrayInfo {
    section: Section,
    name: String,
    vtk_type: String,
    ncomp: usize,
    offset: usize,
}

/// A parsed `.vtu` file of the flavour written by [`write_vtu`].
struct VtuFile {
    bytes: Vec<u8>,
    /// Index in `bytes` of the first byte after the `_` marker.
    data_start: usize,
    npoints: usize,
    arrays: Vec<ArrayInfo>,
}

fn find_bytes(hay: &[u8], needle: &[u8]) -> Option<usize> {
    hay.windows(needle.len()).position(|w| w == needle)
}

fn parse_usize(path: &Path, what: &str, s: Option<&str>) -> io::Result<usize> {
    let s = s.ok_or_else(|| invalid_data(path, format!("missing attribute {what}")))?;
    s.trim()
        .parse::<usize>()
        .map_err(|e| invalid_data(path, format!("bad {what} {s:?}: {e}")))
}

impl VtuFile {
    fn open(path: &Path) -> io::Result<Self> {
        let bytes = std::fs::read(path).map_err(|e| with_path(path, "", e))?;

        // The header is everything before <AppendedData; the binary payload
        // follows it, so the first textual match is the real tag.
        let ad = find_bytes(&bytes, b"<AppendedData")
            .ok_or_else(|| invalid_data(path, "no <AppendedData> section"))?;
        let ad_end = ad
            + bytes[ad..]
                .iter()
                .position(|&c| c == b'>')
                .ok_or_else(|| invalid_data(path, "unterminated <AppendedData> tag"))?;
        let header = std::str::from_utf8(&bytes[..=ad_end])
            .map_err(|e| invalid_data(path, format!("header is not UTF-8: {e}")))?;
        let mut data_start = ad_end + 1;
        while data_start < bytes.len() && bytes[data_start].is_ascii_whitespace() {
            data_start += 1;
        }
        if bytes.get(data_start) != Some(&b'_') {
            return Err(invalid_data(path, "appended data does not start with '_'"));
        }
        data_start += 1;

        let tags = parse_tags(header).map_err(|e| invalid_data(path, e))?;
        let mut npoints = None;
        let mut arrays = Vec::new();
        let mut section = Section::Other;
        for t in &tags {
            match (t.name.as_str(), t.closing) {
                ("VTKFile", false) => {
                    let check = |key: &str, want: &str| -> io::Result<()> {
                        match t.attr(key) {
                            Some(v) if v == want => Ok(()),
                            v => Err(invalid_data(
                                path,
                                format!("unsupported VTKFile {key}={v:?} (expected {want:?})"),
                            )),
                        }
                    };
                    check("type", "UnstructuredGrid")?;
                    check("byte_order", "LittleEndian")?;
                    check("header_type", "UInt64")?;
                    if let Some(c) = t.attr("compressor") {
                        return Err(invalid_data(
                            path,
                            format!("compressed files are not supported (compressor={c:?})"),
                        ));
                    }
                }
                ("Piece", false) => {
                    if npoints.is_some() {
                        return Err(invalid_data(path, "multiple <Piece> elements"));
                    }
                    npoints = Some(parse_usize(
                        path,
                        "NumberOfPoints",
                        t.attr("NumberOfPoints"),
                    )?);
                }
                ("AppendedData", false) if t.attr("encoding") != Some("raw") => {
                    return Err(invalid_data(
                        path,
                        format!("unsupported AppendedData encoding {:?}", t.attr("encoding")),
                    ));
                }
                ("PointData" | "CellData" | "Points" | "Cells", false) if !t.self_closing => {
                    section = match t.name.as_str() {
                        "PointData" => Section::PointData,
                        "CellData" => Section::CellData,
                        "Points" => Section::Points,
                        _ => Section::Cells,
                    };
                }
                ("PointData" | "CellData" | "Points" | "Cells", true) => section = Section::Other,
                ("DataArray", false) => {
                    let name = t.attr("Name").unwrap_or("").to_string();
                    if t.attr("format") != Some("appended") {
                        return Err(invalid_data(
                            path,
                            format!(
                                "DataArray {name:?}: unsupported format {:?}",
                                t.attr("format")
                            ),
                        ));
                    }
                    let ncomp = match t.attr("NumberOfComponents") {
                        None => 1,
                        s => parse_usize(path, "NumberOfComponents", s)?,
                    };
                    arrays.push(ArrayInfo {
                        section,
                        name,
                        vtk_type: t.attr("type").unwrap_or("").to_string(),
                        ncomp,
                        offset: parse_usize(path, "offset", t.attr("offset"))?,
                    });
                }
                _ => {}
            }
        }
        let npoints = npoints.ok_or_else(|| invalid_data(path, "no <Piece> element"))?;
        Ok(VtuFile {
            bytes,
            data_start,
            npoints,
            arrays,
        })
    }

    fn find(&self, path: &Path, section: Section, name: Option<&str>) -> io::Result<&ArrayInfo> {
        self.arrays
            .iter()
            .find(|a| a.section == section && name.is_none_or(|n| a.name == n))
            .ok_or_else(|| match name {
                Some(n) => io::Error::new(
                    io::ErrorKind::NotFound,
                    format!("{}: no point field named {n:?}", path.display()),
                ),
                None => invalid_data(path, format!("no DataArray in <{section:?}>")),
            })
    }

    /// Returns the payload of `a`, checking it holds `npoints * ncomp`
    /// values of `elem_size` bytes.
    fn payload(&self, path: &Path, a: &ArrayInfo, elem_size: usize) -> io::Result<&[u8]> {
        let oob = || invalid_data(path, format!("DataArray {:?}: block out of bounds", a.name));
        let hdr_start = self.data_start.checked_add(a.offset).ok_or_else(oob)?;
        let hdr_end = hdr_start.checked_add(8).ok_or_else(oob)?;
        let hdr: [u8; 8] = self
            .bytes
            .get(hdr_start..hdr_end)
            .ok_or_else(oob)?
            .try_into()
            .map_err(|_| oob())?;
        let nbytes = usize::try_from(u64::from_le_bytes(hdr)).map_err(|_| oob())?;
        let expected = self
            .npoints
            .checked_mul(a.ncomp)
            .and_then(|v| v.checked_mul(elem_size));
        if expected != Some(nbytes) {
            return Err(invalid_data(
                path,
                format!(
                    "DataArray {:?}: block has {nbytes} bytes, expected {} points * {} components * {elem_size}",
                    a.name, self.npoints, a.ncomp
                ),
            ));
        }
        let end = hdr_end.checked_add(nbytes).ok_or_else(oob)?;
        self.bytes.get(hdr_end..end).ok_or_else(oob)
    }

    fn read_f64(&self, path: &Path, a: &ArrayInfo) -> io::Result<Vec<f64>> {
        if a.vtk_type != "Float64" {
            return Err(invalid_data(
                path,
                format!(
                    "DataArray {:?} has type {:?}, expected Float64",
                    a.name, a.vtk_type
                ),
            ));
        }
        let raw = self.payload(path, a, 8)?;
        Ok(raw
            .chunks_exact(8)
            .map(|c| f64::from_le_bytes([c[0], c[1], c[2], c[3], c[4], c[5], c[6], c[7]]))
            .collect())
    }

    fn read_i32(&self, path: &Path, a: &ArrayInfo) -> io::Result<Vec<i32>> {
        if a.vtk_type != "Int32" {
            return Err(invalid_data(
                path,
                format!(
                    "DataArray {:?} has type {:?}, expected Int32",
                    a.name, a.vtk_type
                ),
            ));
        }
        let raw = self.payload(path, a, 4)?;
        Ok(raw
            .chunks_exact(4)
            .map(|c| i32::from_le_bytes([c[0], c[1], c[2], c[3]]))
            .collect())
    }
}

/// Reads the point coordinates of a `.vtu` file written by [`write_vtu`].
pub fn read_vtu_points(path: &Path) -> io::Result<Vec<[f64; 3]>> {
    let f = VtuFile::open(path)?;
    let a = f.find(path, Section::Points, None)?;
    if a.ncomp != 3 {
        return Err(invalid_data(
            path,
            format!("Points have {} components, expected 3", a.ncomp),
        ));
    }
    let flat = f.read_f64(path, a)?;
    Ok(flat.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect())
}

/// Reads the `Float64` point field `name` (interleaved components) from a
/// `.vtu` file written by [`write_vtu`]. A missing field gives
/// [`io::ErrorKind::NotFound`]; a field of another type gives
/// [`io::ErrorKind::InvalidData`].
pub fn read_vtu_field_f64(path: &Path, name: &str) -> io::Result<Vec<f64>> {
    let f = VtuFile::open(path)?;
    let a = f.find(path, Section::PointData, Some(name))?;
    f.read_f64(path, a)
}

/// Reads the `Int32` point field `name` (interleaved components) from a
/// `.vtu` file written by [`write_vtu`]. Errors as for [`read_vtu_field_f64`].
pub fn read_vtu_field_i32(path: &Path, name: &str) -> io::Result<Vec<i32>> {
    let f = VtuFile::open(path)?;
    let a = f.find(path, Section::PointData, Some(name))?;
    f.read_i32(path, a)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rejects_bad_length_naming_field() {
        let pts = [[0.0; 3]; 4];
        let v = [1.0; 11];
        let e = encode_vtu(
            &pts,
            &[Field {
                name: "velocity",
                ncomp: 3,
                values: FieldValues::F64(&v),
            }],
        )
        .expect_err("must fail");
        assert_eq!(e.kind(), io::ErrorKind::InvalidInput);
        assert!(e.to_string().contains("velocity"), "{e}");
    }

    #[test]
    fn rejects_duplicate_and_zero_ncomp() {
        let pts = [[0.0; 3]; 2];
        let v = [1.0; 2];
        let f = Field {
            name: "p",
            ncomp: 1,
            values: FieldValues::F64(&v),
        };
        assert!(encode_vtu(&pts, &[f, f]).is_err());
        let z = Field { ncomp: 0, ..f };
        assert!(encode_vtu(&pts, &[z]).is_err());
    }

    #[test]
    fn empty_point_set_roundtrips() {
        let d = std::env::temp_dir().join(format!("dropsph_vtu_empty_{}", std::process::id()));
        std::fs::create_dir_all(&d).expect("mkdir");
        let p = d.join("empty.vtu");
        write_vtu(
            &p,
            &[],
            &[Field {
                name: "rho",
                ncomp: 1,
                values: FieldValues::F64(&[]),
            }],
        )
        .expect("write");
        assert!(read_vtu_points(&p).expect("points").is_empty());
        assert!(read_vtu_field_f64(&p, "rho").expect("rho").is_empty());
        let _ = std::fs::remove_dir_all(&d);
    }
}
