//! Reading meshes from files and writing outputs atomically.
//!
//! [`read_mesh`] reads Wavefront OBJ (through tobj, f64 positions), OFF (ASCII), STL (ASCII and
//! binary) and PLY (ASCII, binary little and big endian) into a [`RawMesh`]: positions and
//! fan-triangulated faces, not yet validated (that is `InputMesh::from_raw`; [`load_mesh`] does
//! both). The format is chosen from the content where the content is unambiguous (a `ply`
//! magic line, a binary STL whose size matches its facet count, an ASCII STL `solid … facet`,
//! an `OFF` header) and from the extension otherwise, so an STL named `.obj` still reads as
//! STL. Every failure is a [`ReadError`] naming the file and where (line or byte offset) and
//! what was expected; no input makes a reader panic. Face indices past the vertex list are a
//! read error here ([`ReadError::IndexOutOfRange`]), with the line or byte offset.

pub mod iga;
mod obj;
mod off;
mod ply;
pub mod spline;
mod stl;
mod text;
pub use spline::{spline_iga, spline_outputs, write_spline_iga};
pub mod tmesh;
pub mod vtu;

use std::fmt;
use std::path::{Path, PathBuf};

use glam::DVec3;

use crate::mesh::{InputMesh, MeshReport};

/// A mesh as read from a file: positions and fan-triangulated faces, not yet validated.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct RawMesh {
    /// Vertex positions as read.
    pub positions: Vec<DVec3>,
    /// Triangles (polygons fan-triangulated); indices are 0-based and may be out of range.
    pub triangles: Vec<[u64; 3]>,
}

impl RawMesh {
    /// A raw mesh from plain arrays.
    pub fn new(positions: Vec<[f64; 3]>, triangles: Vec<[u32; 3]>) -> Self {
        RawMesh {
            positions: positions.into_iter().map(DVec3::from_array).collect(),
            triangles: triangles.into_iter().map(|t| t.map(u64::from)).collect(),
        }
    }
}

/// The file formats tsolid reads.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
pub enum Format {
    /// Wavefront OBJ (`v` and `f` records; everything else ignored).
    Obj,
    /// Object File Format, ASCII (`OFF`, `COFF`, `NOFF`, `CNOFF`, `STOFF` headers).
    Off,
    /// STL, ASCII (`solid … facet … endsolid`).
    StlAscii,
    /// STL, binary (80-byte header, u32 facet count, 50 bytes per facet).
    StlBinary,
    /// PLY, ASCII.
    PlyAscii,
    /// PLY, binary little endian.
    PlyBinaryLe,
    /// PLY, binary big endian.
    PlyBinaryBe,
}

impl Format {
    /// Whether the format stores shared vertices (STL does not: every facet has its own three
    /// corners, so welding is expected rather than a finding).
    pub fn shares_vertices(self) -> bool {
        !matches!(self, Format::StlAscii | Format::StlBinary)
    }
}

impl fmt::Display for Format {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Format::Obj => "OBJ",
            Format::Off => "OFF",
            Format::StlAscii => "ASCII STL",
            Format::StlBinary => "binary STL",
            Format::PlyAscii => "ASCII PLY",
            Format::PlyBinaryLe => "binary little-endian PLY",
            Format::PlyBinaryBe => "binary big-endian PLY",
        })
    }
}

/// Where in a file a problem is: a 1-based line of a text format or a 0-based byte offset.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Location {
    /// 1-based line number.
    Line(usize),
    /// 0-based byte offset.
    Byte(u64),
}

impl fmt::Display for Location {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Location::Line(l) => write!(f, "line {l}"),
            Location::Byte(b) => write!(f, "byte {b}"),
        }
    }
}

/// Default of [`ReadOptions::max_bytes`]: 2 GiB (a 2 GiB OBJ is about 30 million triangles,
/// far beyond what the pipeline is sized for).
pub const DEFAULT_MAX_BYTES: u64 = 2 << 30;

/// Limits applied before a file is read.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ReadOptions {
    /// Files larger than this are refused with [`ReadError::TooLarge`] before any byte is
    /// read. Default [`DEFAULT_MAX_BYTES`].
    pub max_bytes: u64,
}

impl Default for ReadOptions {
    fn default() -> Self {
        ReadOptions {
            max_bytes: DEFAULT_MAX_BYTES,
        }
    }
}

/// Why a mesh file could not be read. Every variant names the file.
#[derive(Debug, thiserror::Error)]
pub enum ReadError {
    /// The file could not be opened or read.
    #[error("cannot read {path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The OS error.
        source: std::io::Error,
    },
    /// The file is larger than [`ReadOptions::max_bytes`].
    #[error("{path} has {bytes} bytes, more than the limit of {max_bytes} bytes")]
    TooLarge {
        /// The file.
        path: PathBuf,
        /// Its size.
        bytes: u64,
        /// The limit.
        max_bytes: u64,
    },
    /// The file has no bytes at all.
    #[error("{path} is empty (0 bytes)")]
    Empty {
        /// The file.
        path: PathBuf,
    },
    /// Neither the content nor the extension names a format tsolid reads.
    #[error("{path}: unrecognised mesh format (extension {extension:?}, content starts with {starts_with:?}); tsolid reads .obj, .off, .stl and .ply")]
    UnknownFormat {
        /// The file.
        path: PathBuf,
        /// The extension (lower case, may be empty).
        extension: String,
        /// The first few bytes, escaped.
        starts_with: String,
    },
    /// A text format holds bytes that are not text (binary data, invalid UTF-8 or NUL).
    #[error("{path} is not a text {format} file: binary data at {location}")]
    NotText {
        /// The file.
        path: PathBuf,
        /// The format the extension or sniff chose.
        format: Format,
        /// The first non-text byte.
        location: Location,
    },
    /// A record that does not parse.
    #[error("{path}: {format} syntax error at {location}: expected {expected}, found {found:?}")]
    Syntax {
        /// The file.
        path: PathBuf,
        /// The format.
        format: Format,
        /// Where.
        location: Location,
        /// What should be there.
        expected: String,
        /// What is there (truncated to a few dozen characters).
        found: String,
    },
    /// The file ends before the data its header (or the record being read) announces.
    #[error("{path}: {format} file is truncated at {location}: expected {expected}")]
    Truncated {
        /// The file.
        path: PathBuf,
        /// The format.
        format: Format,
        /// Where the data ends (the last line, or the file length for binary formats).
        location: Location,
        /// What is missing, with counts.
        expected: String,
    },
    /// A face names a vertex that does not exist.
    #[error("{path}: face at {location} uses vertex index {index}, but the file has {vertices} vertices")]
    IndexOutOfRange {
        /// The file.
        path: PathBuf,
        /// The face record.
        location: Location,
        /// The index as written in the file (1-based for OBJ, negative for OBJ relative indices).
        index: i64,
        /// Number of vertices in the file.
        vertices: usize,
    },
    /// A valid file of a kind tsolid does not handle (binary OFF, PLY without faces, …).
    #[error("{path}: unsupported {format} content: {what}")]
    Unsupported {
        /// The file.
        path: PathBuf,
        /// The format.
        format: Format,
        /// What is unsupported.
        what: String,
    },
    /// The OBJ parser (tobj) rejected the file and no specific record could be blamed.
    #[error("cannot parse {path} as OBJ: {reason}")]
    Obj {
        /// The file.
        path: PathBuf,
        /// What tobj said.
        reason: String,
    },
}

/// A raw mesh plus what the reader learned about the file.
#[derive(Debug, Clone, PartialEq)]
pub struct ReadMesh {
    /// The mesh.
    pub raw: RawMesh,
    /// The format that was read.
    pub format: Format,
    /// Vertices in the file that no face references and that the reader already dropped
    /// (tobj drops them from OBJ files; the other readers keep them for validation to drop).
    pub dropped_unreferenced: usize,
}

/// Reads a mesh file with the default [`ReadOptions`].
pub fn read_mesh(path: &Path) -> Result<RawMesh, ReadError> {
    read_mesh_with(path, &ReadOptions::default())
}

/// Reads a mesh file with explicit limits.
pub fn read_mesh_with(path: &Path, options: &ReadOptions) -> Result<RawMesh, ReadError> {
    read_mesh_detailed(path, options).map(|r| r.raw)
}

/// Reads a mesh file and says which format it was and what the reader dropped.
pub fn read_mesh_detailed(path: &Path, options: &ReadOptions) -> Result<ReadMesh, ReadError> {
    let io_error = |source| ReadError::Io {
        path: path.to_path_buf(),
        source,
    };
    let bytes_on_disk = std::fs::metadata(path).map_err(io_error)?.len();
    if bytes_on_disk > options.max_bytes {
        return Err(ReadError::TooLarge {
            path: path.to_path_buf(),
            bytes: bytes_on_disk,
            max_bytes: options.max_bytes,
        });
    }
    let bytes = std::fs::read(path).map_err(io_error)?;
    if bytes.len() as u64 > options.max_bytes {
        // The file grew between the two calls.
        return Err(ReadError::TooLarge {
            path: path.to_path_buf(),
            bytes: bytes.len() as u64,
            max_bytes: options.max_bytes,
        });
    }
    read_bytes(path, &bytes)
}

/// Parses the bytes of a mesh file; `path` names the file in errors and its extension is the
/// fallback when the content is ambiguous.
pub fn read_bytes(path: &Path, bytes: &[u8]) -> Result<ReadMesh, ReadError> {
    if bytes.is_empty() {
        return Err(ReadError::Empty {
            path: path.to_path_buf(),
        });
    }
    let format = sniff(path, bytes)?;
    let (raw, dropped_unreferenced) = match format {
        Format::Obj => obj::read(path, bytes)?,
        Format::Off => (off::read(path, bytes)?, 0),
        Format::StlAscii => (stl::read_ascii(path, bytes)?, 0),
        Format::StlBinary => (stl::read_binary(path, bytes)?, 0),
        Format::PlyAscii | Format::PlyBinaryLe | Format::PlyBinaryBe => {
            (ply::read(path, bytes)?, 0)
        }
    };
    Ok(ReadMesh {
        raw,
        format,
        dropped_unreferenced,
    })
}

/// Reads and validates a mesh file (the CLI's and the benchmark's entry point).
pub fn load_mesh(path: &Path) -> Result<(InputMesh, MeshReport), crate::Error> {
    load_mesh_with(path, &ReadOptions::default())
}

/// [`load_mesh`] with explicit read limits.
pub fn load_mesh_with(
    path: &Path,
    options: &ReadOptions,
) -> Result<(InputMesh, MeshReport), crate::Error> {
    let read = read_mesh_detailed(path, options)?;
    let hints = crate::mesh::ReadHints {
        dropped_unreferenced: read.dropped_unreferenced,
        shares_vertices: read.format.shares_vertices(),
    };
    Ok(InputMesh::from_raw_with(read.raw, hints)?)
}

/// Chooses the format: unambiguous content first, then the extension.
fn sniff(path: &Path, bytes: &[u8]) -> Result<Format, ReadError> {
    let extension = path
        .extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase())
        .unwrap_or_default();
    if let Some(format) = ply::sniff(bytes) {
        return Ok(format);
    }
    if stl::is_binary_by_size(bytes) {
        return Ok(Format::StlBinary);
    }
    if stl::looks_ascii(bytes) {
        return Ok(Format::StlAscii);
    }
    if off::looks_off(bytes) {
        return Ok(Format::Off);
    }
    // Not one of the self-identifying formats: OBJ content wins over another extension.
    let text_obj = || text::head_non_text(bytes).is_none() && obj::looks_obj(bytes);
    match extension.as_str() {
        "obj" => Ok(Format::Obj),
        _ if text_obj() => Ok(Format::Obj),
        // Read as the extension says so that the error says what is wrong or missing.
        "off" => Ok(Format::Off),
        "stl" => Ok(Format::StlBinary),
        "ply" => Ok(Format::PlyAscii),
        _ => Err(ReadError::UnknownFormat {
            path: path.to_path_buf(),
            extension,
            starts_with: bytes
                .iter()
                .take(16)
                .flat_map(|b| std::ascii::escape_default(*b))
                .map(char::from)
                .collect(),
        }),
    }
}

/// Writes a file next to `path` through `render` (buffered) and returns the temporary path;
/// the temporary file is removed again when `render` or the write fails.
fn stage_file(
    path: &Path,
    render: impl FnOnce(&mut dyn std::io::Write) -> std::io::Result<()>,
) -> std::io::Result<PathBuf> {
    use std::io::Write as _;
    let dir = path.parent().filter(|d| !d.as_os_str().is_empty());
    if let Some(dir) = dir {
        std::fs::create_dir_all(dir)?;
    }
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "output".to_string());
    let tmp = path.with_file_name(format!(".{name}.tmp{}", std::process::id()));
    let result = std::fs::File::create(&tmp).and_then(|file| {
        let mut out = std::io::BufWriter::with_capacity(1 << 20, file);
        render(&mut out)?;
        out.flush()
    });
    match result {
        Ok(()) => Ok(tmp),
        Err(e) => {
            let _ = std::fs::remove_file(&tmp);
            Err(e)
        }
    }
}

/// Writes `bytes` to `path` atomically: a temporary file in the same folder, then a rename, so
/// that a reader never sees a partial file.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let tmp = stage_file(path, |out| out.write_all(bytes))?;
    std::fs::rename(&tmp, path).inspect_err(|_| {
        let _ = std::fs::remove_file(&tmp);
    })
}

/// Writes every file of `files` atomically and all or none of them: each is written to a
/// temporary file in its folder first, and only when all are written are they renamed into
/// place (in order). A failure names the file and leaves no temporary file behind (a rename
/// that fails after earlier ones succeeded leaves those earlier files in place).
pub fn write_files_atomic(
    files: &[(PathBuf, OutputBody<'_>)],
) -> Result<(), (PathBuf, std::io::Error)> {
    let mut staged: Vec<PathBuf> = Vec::with_capacity(files.len());
    let clean = |staged: &[PathBuf]| {
        for tmp in staged {
            let _ = std::fs::remove_file(tmp);
        }
    };
    for (path, body) in files {
        match stage_file(path, |out| body.write_to(out)) {
            Ok(tmp) => staged.push(tmp),
            Err(e) => {
                clean(&staged);
                return Err((path.clone(), e));
            }
        }
    }
    for (i, ((path, _), tmp)) in files.iter().zip(&staged).enumerate() {
        if let Err(e) = std::fs::rename(tmp, path) {
            clean(&staged[i..]);
            return Err((path.clone(), e));
        }
    }
    Ok(())
}

/// What an output file holds: bytes rendered already, or `tspline.iga`, streamed from the
/// engine when it is written ([`write_spline_iga`]; hundreds of MB to GB).
pub enum OutputBody<'a> {
    /// The file's bytes.
    Bytes(Vec<u8>),
    /// `tspline.iga` of this engine.
    SplineIga(&'a crate::Engine),
}

impl fmt::Debug for OutputBody<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            OutputBody::Bytes(bytes) => write!(f, "Bytes({} bytes)", bytes.len()),
            OutputBody::SplineIga(_) => f.write_str("SplineIga"),
        }
    }
}

impl OutputBody<'_> {
    /// Writes the file's contents to `out`.
    pub fn write_to<W: std::io::Write + ?Sized>(&self, out: &mut W) -> std::io::Result<()> {
        match self {
            OutputBody::Bytes(bytes) => out.write_all(bytes),
            OutputBody::SplineIga(engine) => write_spline_iga(engine, out).map(|_| ()),
        }
    }

    /// The file's contents in memory.
    pub fn to_bytes(&self) -> Vec<u8> {
        let mut bytes = Vec::new();
        // Writing into a `Vec` cannot fail.
        let _ = self.write_to(&mut bytes);
        bytes
    }
}

/// The model files of a run, in writing order, by file name (`tsolid build` and `tsolid rerun`
/// add `report.json` and the state file): `patches.vtu` and `cube_map.obj` once the map
/// exists, `tmesh.vtu` (pillowed once the quality mesh exists, else the octree T-mesh), and
/// `bezier.vtu` and `tspline.iga` once the spline is extracted. [`write_files_atomic`]
/// writes them.
#[derive(Debug, Default)]
pub struct RunOutputs<'a> {
    /// File name and contents.
    pub files: Vec<(&'static str, OutputBody<'a>)>,
    /// Files that cannot be written for this model, and why.
    pub skipped: Vec<String>,
}

/// Renders [`RunOutputs`] from what `engine` has computed.
pub fn run_outputs(engine: &crate::Engine) -> Result<RunOutputs<'_>, crate::Error> {
    let mut out = RunOutputs::default();
    let res = engine.resources();
    if let Some(map) = &res.patch_map {
        out.files.push((
            "patches.vtu",
            OutputBody::Bytes(crate::mapping::output::patches_vtu(map).into_bytes()),
        ));
        out.files.push((
            "cube_map.obj",
            OutputBody::Bytes(crate::mapping::output::cube_map_obj(map).into_bytes()),
        ));
    }
    let pillowed = res
        .quality_mesh
        .as_ref()
        .and_then(|qm| tmesh::pillowed_tmesh_grid(engine.world(), qm));
    if let Some(grid) = pillowed {
        out.files
            .push(("tmesh.vtu", OutputBody::Bytes(grid.to_xml().into_bytes())));
    } else if res.octree_index.is_some() {
        let grid = tmesh::tmesh_grid(engine.world());
        out.files
            .push(("tmesh.vtu", OutputBody::Bytes(grid.to_xml().into_bytes())));
    }
    if let Some(spline) = spline_outputs(engine)? {
        match spline.bezier_vtu {
            Ok(vtu) => out
                .files
                .push(("bezier.vtu", OutputBody::Bytes(vtu.into_bytes()))),
            Err(why) => out.skipped.push(format!("bezier.vtu not written: {why}")),
        }
        out.files
            .push(("tspline.iga", OutputBody::SplineIga(engine)));
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn names(dir: &Path) -> Vec<String> {
        let mut v: Vec<String> = std::fs::read_dir(dir)
            .map(|r| {
                r.filter_map(|e| e.ok())
                    .map(|e| e.file_name().to_string_lossy().into_owned())
                    .collect()
            })
            .unwrap_or_default();
        v.sort();
        v
    }

    #[test]
    fn write_files_atomic_writes_all_or_none() {
        let dir = std::env::temp_dir().join(format!("tsolid_atomic_{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).expect("temp dir");
        // "blocked" is a file, so no file can be created below it.
        let blocked = dir.join("blocked");
        std::fs::write(&blocked, b"x").expect("write");
        let (a, b) = (dir.join("a.txt"), dir.join("b.txt"));
        let bad = blocked.join("c.txt");
        let body = |s: &str| OutputBody::Bytes(s.as_bytes().to_vec());
        let files = [(a.clone(), body("one")), (bad.clone(), body("two"))];
        let err = write_files_atomic(&files).expect_err("the second file cannot be created");
        assert_eq!(err.0, bad);
        assert_eq!(
            names(&dir),
            ["blocked"],
            "no file and no temporary file is left"
        );
        let files = [(a.clone(), body("one")), (b.clone(), body("two"))];
        write_files_atomic(&files).expect("both are written");
        assert_eq!(names(&dir), ["a.txt", "b.txt", "blocked"]);
        assert_eq!(std::fs::read(&a).ok().as_deref(), Some(&b"one"[..]));
        assert_eq!(std::fs::read(&b).ok().as_deref(), Some(&b"two"[..]));
        assert_eq!(files[1].1.to_bytes(), b"two");
        let _ = std::fs::remove_dir_all(&dir);
    }
}
