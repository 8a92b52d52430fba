//! Wavefront OBJ through tobj (f64 positions), polygons fan-triangulated.

use std::path::Path;

use glam::DVec3;

use super::{RawMesh, ReadError};

pub(super) fn read_obj(path: &Path) -> Result<RawMesh, ReadError> {
    let options = tobj::LoadOptions {
        single_index: false,
        triangulate: false,
        ignore_points: true,
        ignore_lines: true,
    };
    let (models, _materials) = tobj::load_obj(path, &options).map_err(|e| match e {
        tobj::LoadError::OpenFileFailed | tobj::LoadError::ReadError => ReadError::Io {
            path: path.to_path_buf(),
            source: std::io::Error::other(e.to_string()),
        },
        other => ReadError::Obj {
            path: path.to_path_buf(),
            reason: other.to_string(),
        },
    })?;
    let mut raw = RawMesh::default();
    for model in models {
        let mesh = model.mesh;
        let base = raw.positions.len() as u64;
        raw.positions.extend(
            mesh.positions
                .chunks_exact(3)
                .map(|p| DVec3::new(p[0], p[1], p[2])),
        );
        let arities: Vec<u32> = if mesh.face_arities.is_empty() {
            vec![3; mesh.indices.len() / 3]
        } else {
            mesh.face_arities.clone()
        };
        let mut start = 0usize;
        for arity in arities {
            let face = &mesh.indices[start..start + arity as usize];
            for k in 1..face.len().saturating_sub(1) {
                raw.triangles.push([
                    base + u64::from(face[0]),
                    base + u64::from(face[k]),
                    base + u64::from(face[k + 1]),
                ]);
            }
            start += arity as usize;
        }
    }
    Ok(raw)
}
