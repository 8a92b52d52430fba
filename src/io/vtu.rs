//! A small writer of VTK XML UnstructuredGrid files (`.vtu`, ASCII, file version 2.2).
//!
//! Written by hand because vtkio cannot flag the `RationalWeights` / `HigherOrderDegrees`
//! designations that VTK 9 needs for rational Bézier cells (docs/formats.md §1).

use std::fmt::Write as _;

use glam::DVec3;

/// Values of one data array.
#[derive(Debug, Clone, PartialEq)]
pub enum Values {
    /// 64-bit floats, written with shortest round-trip formatting.
    F64(Vec<f64>),
    /// 32-bit signed integers.
    I32(Vec<i32>),
    /// Bytes (flags, kinds).
    U8(Vec<u8>),
}

impl Values {
    fn len(&self) -> usize {
        match self {
            Values::F64(v) => v.len(),
            Values::I32(v) => v.len(),
            Values::U8(v) => v.len(),
        }
    }
}

/// A named point or cell data array.
#[derive(Debug, Clone, PartialEq)]
pub struct DataArray {
    /// Array name.
    pub name: String,
    /// Components per tuple (1 for scalars, 3 for vectors).
    pub components: usize,
    /// The values, tuple-major.
    pub values: Values,
}

impl DataArray {
    /// A scalar float array.
    pub fn f64(name: &str, values: Vec<f64>) -> Self {
        DataArray {
            name: name.to_string(),
            components: 1,
            values: Values::F64(values),
        }
    }
    /// A scalar integer array.
    pub fn i32(name: &str, values: Vec<i32>) -> Self {
        DataArray {
            name: name.to_string(),
            components: 1,
            values: Values::I32(values),
        }
    }
    /// A scalar byte array.
    pub fn u8(name: &str, values: Vec<u8>) -> Self {
        DataArray {
            name: name.to_string(),
            components: 1,
            values: Values::U8(values),
        }
    }
}

/// An unstructured grid ready to be written.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct UnstructuredGrid {
    /// Point coordinates.
    pub points: Vec<DVec3>,
    /// Concatenated point indices of all cells.
    pub connectivity: Vec<u32>,
    /// End offset of each cell in `connectivity`.
    pub offsets: Vec<u32>,
    /// VTK cell type of each cell (12 hexahedron, 79 Bézier hexahedron, 5 triangle, 3 line).
    pub types: Vec<u8>,
    /// Point data arrays.
    pub point_data: Vec<DataArray>,
    /// Cell data arrays.
    pub cell_data: Vec<DataArray>,
    /// Name of the point array flagged as `RationalWeights`, if any.
    pub rational_weights: Option<String>,
    /// Name of the cell array flagged as `HigherOrderDegrees`, if any.
    pub higher_order_degrees: Option<String>,
}

impl UnstructuredGrid {
    /// Appends one cell.
    pub fn push_cell(&mut self, cell_type: u8, nodes: &[u32]) {
        self.connectivity.extend_from_slice(nodes);
        self.offsets.push(self.connectivity.len() as u32);
        self.types.push(cell_type);
    }

    /// Number of cells.
    pub fn n_cells(&self) -> usize {
        self.types.len()
    }

    /// The file contents. Panics only on a broken invariant (array lengths not matching the
    /// point or cell count), which is a bug of the caller inside tsolid.
    pub fn to_xml(&self) -> String {
        let mut s = String::with_capacity(64 * (self.points.len() + self.connectivity.len()));
        s.push_str("<?xml version=\"1.0\"?>\n");
        s.push_str("<VTKFile type=\"UnstructuredGrid\" version=\"2.2\" byte_order=\"LittleEndian\" header_type=\"UInt64\">\n");
        s.push_str("<UnstructuredGrid>\n");
        let _ = writeln!(
            s,
            "<Piece NumberOfPoints=\"{}\" NumberOfCells=\"{}\">",
            self.points.len(),
            self.n_cells()
        );
        write_section(
            &mut s,
            "PointData",
            "RationalWeights",
            self.rational_weights.as_deref(),
            &self.point_data,
            self.points.len(),
        );
        write_section(
            &mut s,
            "CellData",
            "HigherOrderDegrees",
            self.higher_order_degrees.as_deref(),
            &self.cell_data,
            self.n_cells(),
        );
        s.push_str(
            "<Points>\n<DataArray type=\"Float64\" NumberOfComponents=\"3\" format=\"ascii\">\n",
        );
        for p in &self.points {
            let _ = writeln!(s, "{} {} {}", p.x, p.y, p.z);
        }
        s.push_str("</DataArray>\n</Points>\n<Cells>\n");
        s.push_str("<DataArray type=\"Int64\" Name=\"connectivity\" format=\"ascii\">\n");
        write_list(&mut s, self.connectivity.iter());
        s.push_str("</DataArray>\n<DataArray type=\"Int64\" Name=\"offsets\" format=\"ascii\">\n");
        write_list(&mut s, self.offsets.iter());
        s.push_str("</DataArray>\n<DataArray type=\"UInt8\" Name=\"types\" format=\"ascii\">\n");
        write_list(&mut s, self.types.iter());
        s.push_str("</DataArray>\n</Cells>\n</Piece>\n</UnstructuredGrid>\n</VTKFile>\n");
        s
    }
}

fn write_section(
    s: &mut String,
    tag: &str,
    designation: &str,
    flagged: Option<&str>,
    arrays: &[DataArray],
    n_tuples: usize,
) {
    match flagged {
        Some(name) => {
            let _ = writeln!(s, "<{tag} {designation}=\"{name}\">");
        }
        None => {
            let _ = writeln!(s, "<{tag}>");
        }
    }
    for a in arrays {
        assert_eq!(
            a.values.len(),
            a.components * n_tuples,
            "invariant: array {} has one tuple per {tag} entry",
            a.name
        );
        let ty = match a.values {
            Values::F64(_) => "Float64",
            Values::I32(_) => "Int32",
            Values::U8(_) => "UInt8",
        };
        let _ = writeln!(
            s,
            "<DataArray type=\"{ty}\" Name=\"{}\" NumberOfComponents=\"{}\" format=\"ascii\">",
            a.name, a.components
        );
        match &a.values {
            Values::F64(v) => write_list(s, v.iter()),
            Values::I32(v) => write_list(s, v.iter()),
            Values::U8(v) => write_list(s, v.iter()),
        }
        s.push_str("</DataArray>\n");
    }
    let _ = writeln!(s, "</{tag}>");
}

fn write_list<T: std::fmt::Display>(s: &mut String, values: impl Iterator<Item = T>) {
    for (i, v) in values.enumerate() {
        let _ = write!(s, "{v}");
        s.push(if i % 12 == 11 { '\n' } else { ' ' });
    }
    s.push('\n');
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_hexahedron_writes_flagged_sections() {
        let mut grid = UnstructuredGrid::default();
        for i in 0..8u8 {
            grid.points.push(crate::math::cube::corner_position(i));
        }
        grid.push_cell(12, &[0, 1, 2, 3, 4, 5, 6, 7]);
        grid.point_data
            .push(DataArray::f64("RationalWeights", vec![1.0; 8]));
        grid.rational_weights = Some("RationalWeights".into());
        grid.cell_data.push(DataArray {
            name: "HigherOrderDegrees".into(),
            components: 3,
            values: Values::I32(vec![1, 1, 1]),
        });
        grid.higher_order_degrees = Some("HigherOrderDegrees".into());
        let xml = grid.to_xml();
        assert!(xml.contains("version=\"2.2\""));
        assert!(xml.contains("<PointData RationalWeights=\"RationalWeights\">"));
        assert!(xml.contains("<CellData HigherOrderDegrees=\"HigherOrderDegrees\">"));
        assert!(xml.contains("NumberOfPoints=\"8\" NumberOfCells=\"1\""));
    }
}
