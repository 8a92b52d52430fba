//! Reading meshes from files and writing outputs atomically.

pub mod iga;
mod obj;
pub mod vtu;

use std::path::{Path, PathBuf};

use glam::DVec3;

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

/// Why a mesh file could not be read.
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
    /// The OBJ parser rejected the file.
    #[error("cannot parse {path} as OBJ: {reason}")]
    Obj {
        /// The file.
        path: PathBuf,
        /// What tobj said.
        reason: String,
    },
}

/// Reads a mesh file.
pub fn read_mesh(path: &Path) -> Result<RawMesh, ReadError> {
    obj::read_obj(path)
}

/// Writes `bytes` to `path` atomically: a temporary file in the same folder, then a rename, so
/// that a reader never sees a partial file.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let dir = path.parent().filter(|d| !d.as_os_str().is_empty());
    if let Some(dir) = dir {
        std::fs::create_dir_all(dir)?;
    }
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "output".to_string());
    let tmp = path.with_file_name(format!(".{name}.tmp{}", std::process::id()));
    let result = std::fs::write(&tmp, bytes).and_then(|()| std::fs::rename(&tmp, path));
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result
}
