//! `bezier.vtu`: rational Bézier hexahedra (VTK_BEZIER_HEXAHEDRON = 79) for VTK 9 / ParaView
//! (docs/formats.md §1).
//!
//! Points are Cartesian Bézier points in VTK 9 order, the point array `RationalWeights` and the
//! cell array `HigherOrderDegrees` are flagged as such, and boundary cells whose weights vanish
//! on a face are written after exact cancellation of that factor, at reduced degree, so every
//! written weight is > 0. Bit-identical (point, weight) pairs are shared between cells.

use std::collections::HashMap;
use std::path::Path;

use super::element::{BezierError, RationalBezier};
use super::jacobian::CertificateClass;
use super::vtk_order::vtk_point_order;
use crate::io::vtu::{DataArray, UnstructuredGrid, Values};

/// VTK cell type of a Bézier hexahedron.
pub const VTK_BEZIER_HEXAHEDRON: u8 = 79;

/// Name of the flagged point array of weights.
pub const RATIONAL_WEIGHTS: &str = "RationalWeights";
/// Name of the flagged cell array of degrees.
pub const HIGHER_ORDER_DEGREES: &str = "HigherOrderDegrees";

/// Per-cell data written beside the geometry.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BezierCellData {
    /// Smallest Gauss-point scaled Jacobian (`scaled_jacobian_min`).
    pub scaled_jacobian_min: f64,
    /// Certificate class (`certificate`: 0 certified positive, 1 not certified, 2 inverted).
    pub certificate: CertificateClass,
    /// Index of the parent T-mesh element (`parent_element`, ≥ 0; file type Int32).
    pub parent_element: i32,
    /// Whether the element touches an irregular zone (`irregular_zone`, 0/1).
    pub irregular_zone: bool,
}

/// Why `bezier.vtu` could not be built or written.
#[derive(Debug, thiserror::Error)]
pub enum VtkError {
    /// Elements and cell data differ in number.
    #[error("{elements} elements but {cell_data} cell data records")]
    CountMismatch {
        /// Elements.
        elements: usize,
        /// Cell data records.
        cell_data: usize,
    },
    /// A cell still has a non-positive weight after boundary cancellation.
    #[error("cell {cell}: {source}")]
    Cell {
        /// The cell.
        cell: usize,
        /// What went wrong.
        source: BezierError,
    },
    /// A cell has a zero degree (not a hexahedron).
    #[error("cell {cell} has degrees {degrees:?} after cancellation")]
    DegenerateDegrees {
        /// The cell.
        cell: usize,
        /// Its degrees.
        degrees: [usize; 3],
    },
    /// Writing the file failed.
    #[error("cannot write {path}: {source}")]
    Io {
        /// The file.
        path: std::path::PathBuf,
        /// The OS error.
        source: std::io::Error,
    },
}

/// The cells as written: each element after boundary cancellation (degrees as in the file).
pub fn written_cells(elements: &[RationalBezier]) -> Result<Vec<RationalBezier>, VtkError> {
    elements
        .iter()
        .enumerate()
        .map(|(cell, e)| {
            let (c, _) = e
                .cancel_zero_faces()
                .map_err(|source| VtkError::Cell { cell, source })?;
            if c.degrees.contains(&0) {
                return Err(VtkError::DegenerateDegrees {
                    cell,
                    degrees: c.degrees,
                });
            }
            Ok(c)
        })
        .collect()
}

/// The unstructured grid of `bezier.vtu`.
pub fn bezier_grid(
    elements: &[RationalBezier],
    cell_data: &[BezierCellData],
) -> Result<UnstructuredGrid, VtkError> {
    if elements.len() != cell_data.len() {
        return Err(VtkError::CountMismatch {
            elements: elements.len(),
            cell_data: cell_data.len(),
        });
    }
    let cells = written_cells(elements)?;
    let mut grid = UnstructuredGrid::default();
    let mut weights = Vec::new();
    let mut shared: HashMap<[u64; 4], u32> = HashMap::new();
    let mut degrees = Vec::with_capacity(3 * cells.len());
    for cell in &cells {
        let points = cell.points();
        let p = cell.degrees;
        let mut nodes = Vec::with_capacity(points.len());
        for [i, j, k] in vtk_point_order(p) {
            let flat = i + (p[0] + 1) * (j + (p[1] + 1) * k);
            let (x, w) = (points[flat], cell.weights[flat]);
            let key = [x.x.to_bits(), x.y.to_bits(), x.z.to_bits(), w.to_bits()];
            let id = *shared.entry(key).or_insert_with(|| {
                grid.points.push(x);
                weights.push(w);
                (grid.points.len() - 1) as u32
            });
            nodes.push(id);
        }
        grid.push_cell(VTK_BEZIER_HEXAHEDRON, &nodes);
        degrees.extend(p.map(|d| d as i32));
    }
    grid.point_data
        .push(DataArray::f64(RATIONAL_WEIGHTS, weights));
    grid.rational_weights = Some(RATIONAL_WEIGHTS.to_string());
    grid.cell_data.push(DataArray {
        name: HIGHER_ORDER_DEGREES.to_string(),
        components: 3,
        values: Values::I32(degrees),
    });
    grid.higher_order_degrees = Some(HIGHER_ORDER_DEGREES.to_string());
    grid.cell_data.push(DataArray::f64(
        "scaled_jacobian_min",
        cell_data.iter().map(|c| c.scaled_jacobian_min).collect(),
    ));
    grid.cell_data.push(DataArray::i32(
        "certificate",
        cell_data.iter().map(|c| c.certificate.code()).collect(),
    ));
    grid.cell_data.push(DataArray::i32(
        "parent_element",
        cell_data.iter().map(|c| c.parent_element).collect(),
    ));
    grid.cell_data.push(DataArray::u8(
        "irregular_zone",
        cell_data
            .iter()
            .map(|c| u8::from(c.irregular_zone))
            .collect(),
    ));
    Ok(grid)
}

/// Builds and writes `bezier.vtu` atomically.
pub fn write_bezier_vtu(
    path: &Path,
    elements: &[RationalBezier],
    cell_data: &[BezierCellData],
) -> Result<(), VtkError> {
    let grid = bezier_grid(elements, cell_data)?;
    crate::io::write_atomic(path, grid.to_xml().as_bytes()).map_err(|source| VtkError::Io {
        path: path.to_path_buf(),
        source,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::DVec3;

    fn cube(offset: f64) -> RationalBezier {
        let points: Vec<DVec3> = (0..64)
            .map(|j| {
                DVec3::new(
                    (j % 4) as f64 / 3.0 + offset,
                    ((j / 4) % 4) as f64 / 3.0,
                    (j / 16) as f64 / 3.0,
                )
            })
            .collect();
        RationalBezier::from_points([3, 3, 3], &points, &[1.0; 64]).expect("valid lattice")
    }

    fn data() -> BezierCellData {
        BezierCellData {
            scaled_jacobian_min: 1.0,
            certificate: CertificateClass::CertifiedPositive,
            parent_element: 0,
            irregular_zone: false,
        }
    }

    #[test]
    fn bit_identical_points_are_shared_between_cells() {
        let grid = bezier_grid(&[cube(0.0), cube(1.0)], &[data(), data()]).expect("valid");
        assert_eq!(grid.n_cells(), 2);
        assert_eq!(grid.points.len(), 64 + 48);
        assert_eq!(grid.types, vec![VTK_BEZIER_HEXAHEDRON; 2]);
        assert_eq!(grid.connectivity[1], grid.connectivity[64]); // corner (3,0,0) = (0,0,0) of the next
        let xml = grid.to_xml();
        assert!(xml.contains("<PointData RationalWeights=\"RationalWeights\">"));
        assert!(xml.contains("<CellData HigherOrderDegrees=\"HigherOrderDegrees\">"));
    }

    #[test]
    fn mismatched_counts_and_poles_are_errors() {
        assert!(matches!(
            bezier_grid(&[cube(0.0)], &[]),
            Err(VtkError::CountMismatch {
                elements: 1,
                cell_data: 0
            })
        ));
        let mut pole = cube(0.0);
        pole.weights[0] = 0.0;
        assert!(matches!(
            bezier_grid(&[pole], &[data()]),
            Err(VtkError::Cell {
                cell: 0,
                source: BezierError::NonPositiveWeight { index: 0, .. }
            })
        ));
    }
}
