//! PLY, ASCII and binary (little and big endian). Reads `vertex` x, y, z of any scalar type
//! and the `face` list `vertex_indices` (or `vertex_index`) of any count and index type;
//! every other property and element is skipped by its declared layout.

use std::path::Path;

use glam::DVec3;

use super::text::{last_line, snippet, Words};
use super::{Format, Location, RawMesh, ReadError};

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Scalar {
    I8,
    U8,
    I16,
    U16,
    I32,
    U32,
    F32,
    F64,
}

impl Scalar {
    fn parse(name: &str) -> Option<Scalar> {
        Some(match name {
            "char" | "int8" => Scalar::I8,
            "uchar" | "uint8" => Scalar::U8,
            "short" | "int16" => Scalar::I16,
            "ushort" | "uint16" => Scalar::U16,
            "int" | "int32" => Scalar::I32,
            "uint" | "uint32" => Scalar::U32,
            "float" | "float32" => Scalar::F32,
            "double" | "float64" => Scalar::F64,
            _ => return None,
        })
    }

    fn size(self) -> usize {
        match self {
            Scalar::I8 | Scalar::U8 => 1,
            Scalar::I16 | Scalar::U16 => 2,
            Scalar::I32 | Scalar::U32 | Scalar::F32 => 4,
            Scalar::F64 => 8,
        }
    }

    fn is_integer(self) -> bool {
        !matches!(self, Scalar::F32 | Scalar::F64)
    }

    /// Decodes one value (`bytes.len() == self.size()`).
    fn decode(self, b: &[u8], little: bool) -> f64 {
        macro_rules! num {
            ($t:ty, $n:expr) => {{
                let mut a = [0u8; $n];
                a.copy_from_slice(&b[..$n]);
                if little {
                    <$t>::from_le_bytes(a) as f64
                } else {
                    <$t>::from_be_bytes(a) as f64
                }
            }};
        }
        match self {
            Scalar::I8 => num!(i8, 1),
            Scalar::U8 => num!(u8, 1),
            Scalar::I16 => num!(i16, 2),
            Scalar::U16 => num!(u16, 2),
            Scalar::I32 => num!(i32, 4),
            Scalar::U32 => num!(u32, 4),
            Scalar::F32 => num!(f32, 4),
            Scalar::F64 => num!(f64, 8),
        }
    }
}

#[derive(Debug, Clone)]
enum Property {
    Scalar(Scalar),
    List { count: Scalar, item: Scalar },
}

#[derive(Debug, Clone)]
struct Element {
    name: String,
    count: usize,
    properties: Vec<(String, Property)>,
}

/// The format named by the header, if the file starts with the `ply` magic line.
pub(super) fn sniff(bytes: &[u8]) -> Option<Format> {
    if !(bytes.starts_with(b"ply\n") || bytes.starts_with(b"ply\r\n")) {
        return None;
    }
    let head = &bytes[..bytes.len().min(4096)];
    let head = String::from_utf8_lossy(head);
    let format = head
        .lines()
        .find_map(|l| l.trim().strip_prefix("format "))
        .and_then(|f| f.split_whitespace().next());
    Some(match format {
        Some("binary_little_endian") => Format::PlyBinaryLe,
        Some("binary_big_endian") => Format::PlyBinaryBe,
        _ => Format::PlyAscii,
    })
}

struct Header {
    format: Format,
    elements: Vec<Element>,
    /// Byte offset of the first data byte.
    data_start: usize,
    /// Lines in the header (ASCII data starts on the next line).
    lines: usize,
}

fn parse_header(path: &Path, bytes: &[u8]) -> Result<Header, ReadError> {
    let syntax = |line: usize, expected: &str, found: &str| ReadError::Syntax {
        path: path.to_path_buf(),
        format: Format::PlyAscii,
        location: Location::Line(line),
        expected: expected.to_string(),
        found: snippet(found),
    };
    let mut offset = 0usize;
    let mut line_no = 0usize;
    let mut format = None;
    let mut elements: Vec<Element> = Vec::new();
    loop {
        let Some(len) = bytes[offset..].iter().position(|&b| b == b'\n') else {
            return Err(ReadError::Truncated {
                path: path.to_path_buf(),
                format: format.unwrap_or(Format::PlyAscii),
                location: Location::Line(line_no.max(1)),
                expected: "a header ending in `end_header`".to_string(),
            });
        };
        line_no += 1;
        let raw_line = &bytes[offset..offset + len];
        offset += len + 1;
        let line = String::from_utf8_lossy(raw_line);
        let line = line.trim();
        let words: Vec<&str> = line.split_whitespace().collect();
        if line_no == 1 {
            if line != "ply" {
                return Err(syntax(1, "the magic line `ply`", line));
            }
            continue;
        }
        match words.first().copied() {
            Some("format") => {
                format = Some(match words.get(1).copied() {
                    Some("ascii") => Format::PlyAscii,
                    Some("binary_little_endian") => Format::PlyBinaryLe,
                    Some("binary_big_endian") => Format::PlyBinaryBe,
                    _ => {
                        return Err(syntax(
                            line_no,
                            "`format ascii|binary_little_endian|binary_big_endian 1.0`",
                            line,
                        ))
                    }
                });
            }
            Some("comment") | Some("obj_info") | None => {}
            Some("element") => {
                let (Some(name), Some(Ok(count))) =
                    (words.get(1), words.get(2).map(|c| c.parse::<usize>()))
                else {
                    return Err(syntax(line_no, "`element NAME COUNT`", line));
                };
                elements.push(Element {
                    name: name.to_string(),
                    count,
                    properties: Vec::new(),
                });
            }
            Some("property") => {
                let Some(element) = elements.last_mut() else {
                    return Err(syntax(line_no, "an `element` line before `property`", line));
                };
                let property = if words.get(1) == Some(&"list") {
                    match (
                        words.get(2).and_then(|t| Scalar::parse(t)),
                        words.get(3).and_then(|t| Scalar::parse(t)),
                        words.get(4),
                    ) {
                        (Some(count), Some(item), Some(name)) if count.is_integer() => {
                            (name.to_string(), Property::List { count, item })
                        }
                        _ => return Err(syntax(
                            line_no,
                            "`property list COUNT_TYPE ITEM_TYPE NAME` with an integer count type",
                            line,
                        )),
                    }
                } else {
                    match (words.get(1).and_then(|t| Scalar::parse(t)), words.get(2)) {
                        (Some(t), Some(name)) => (name.to_string(), Property::Scalar(t)),
                        _ => return Err(syntax(line_no, "`property TYPE NAME`", line)),
                    }
                };
                element.properties.push(property);
            }
            Some("end_header") => break,
            Some(_) => return Err(syntax(line_no, "a PLY header line", line)),
        }
    }
    let Some(format) = format else {
        return Err(syntax(
            line_no,
            "a `format` line in the header",
            "end_header",
        ));
    };
    Ok(Header {
        format,
        elements,
        data_start: offset,
        lines: line_no,
    })
}

/// What to do with each property of the vertex and face elements.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Role {
    Skip,
    Coordinate(usize),
    Indices,
}

pub(super) fn read(path: &Path, bytes: &[u8]) -> Result<RawMesh, ReadError> {
    let header = parse_header(path, bytes)?;
    let format = header.format;
    let unsupported = |what: String| ReadError::Unsupported {
        path: path.to_path_buf(),
        format,
        what,
    };
    let Some(vertex) = header.elements.iter().position(|e| e.name == "vertex") else {
        return Err(unsupported("no `vertex` element".to_string()));
    };
    let mut coordinate_found = [false; 3];
    for (name, property) in &header.elements[vertex].properties {
        if let Some(axis) = ["x", "y", "z"].iter().position(|a| a == name) {
            if matches!(property, Property::List { .. }) {
                return Err(unsupported(format!("vertex property {name} is a list")));
            }
            coordinate_found[axis] = true;
        }
    }
    if coordinate_found.contains(&false) {
        return Err(unsupported(
            "the `vertex` element lacks one of the properties x, y, z".to_string(),
        ));
    }
    let face = header.elements.iter().position(|e| e.name == "face");
    let Some(face) = face else {
        return Err(unsupported("no `face` element".to_string()));
    };
    let has_indices = header.elements[face].properties.iter().any(|(name, p)| {
        matches!(p, Property::List { item, .. } if item.is_integer())
            && (name == "vertex_indices" || name == "vertex_index")
    });
    if !has_indices {
        return Err(unsupported(
            "the `face` element has no integer list `vertex_indices` or `vertex_index`".to_string(),
        ));
    }
    let roles: Vec<Vec<Role>> = header
        .elements
        .iter()
        .enumerate()
        .map(|(e, element)| {
            let mut indices_taken = false;
            element
                .properties
                .iter()
                .map(|(name, property)| {
                    if e == vertex {
                        if let Some(axis) = ["x", "y", "z"].iter().position(|a| a == name) {
                            return Role::Coordinate(axis);
                        }
                    }
                    if e == face
                        && !indices_taken
                        && matches!(property, Property::List { item, .. } if item.is_integer())
                        && (name == "vertex_indices" || name == "vertex_index")
                    {
                        indices_taken = true;
                        return Role::Indices;
                    }
                    Role::Skip
                })
                .collect()
        })
        .collect();
    let n_vertices = header.elements[vertex].count;
    let mut sink = Sink {
        raw: RawMesh {
            positions: Vec::with_capacity(n_vertices.min(bytes.len() / 3)),
            triangles: Vec::with_capacity(header.elements[face].count.min(bytes.len() / 4)),
        },
        n_vertices,
        point: [0.0; 3],
        corners: Vec::new(),
    };
    match format {
        Format::PlyAscii => read_ascii(path, bytes, &header, &roles, vertex, face, &mut sink)?,
        _ => read_binary(path, bytes, &header, &roles, vertex, face, &mut sink)?,
    }
    Ok(sink.raw)
}

struct Sink {
    raw: RawMesh,
    n_vertices: usize,
    point: [f64; 3],
    corners: Vec<u64>,
}

impl Sink {
    /// Adds the current polygon; an error message when it is bad.
    fn finish_face(&mut self) -> Result<(), (i64, &'static str)> {
        if self.corners.len() < 3 {
            return Err((self.corners.len() as i64, "a face with at least 3 vertices"));
        }
        let c = &self.corners;
        for j in 1..c.len() - 1 {
            self.raw.triangles.push([c[0], c[j], c[j + 1]]);
        }
        Ok(())
    }

    /// Checks and records one face index.
    fn index(&mut self, value: f64) -> Result<(), i64> {
        let index = value as i64;
        if value < 0.0 || index as u64 >= self.n_vertices as u64 {
            return Err(index);
        }
        self.corners.push(index as u64);
        Ok(())
    }
}

#[allow(clippy::too_many_arguments)]
fn read_ascii(
    path: &Path,
    bytes: &[u8],
    header: &Header,
    roles: &[Vec<Role>],
    vertex: usize,
    face: usize,
    sink: &mut Sink,
) -> Result<(), ReadError> {
    let body = &bytes[header.data_start..];
    let text = match std::str::from_utf8(body) {
        Ok(t) => t,
        Err(e) => {
            return Err(ReadError::NotText {
                path: path.to_path_buf(),
                format: Format::PlyAscii,
                location: Location::Byte((header.data_start + e.valid_up_to()) as u64),
            })
        }
    };
    let mut words = Words::new(text);
    let last = header.lines + last_line(text);
    let cut = !text.ends_with('\n');
    let syntax = |line: usize, expected: &str, found: &str| {
        if cut && header.lines + line == last {
            return ReadError::Truncated {
                path: path.to_path_buf(),
                format: Format::PlyAscii,
                location: Location::Line(last),
                expected: format!(
                    "{expected}, found {:?} at the end of the file",
                    snippet(found)
                ),
            };
        }
        ReadError::Syntax {
            path: path.to_path_buf(),
            format: Format::PlyAscii,
            location: Location::Line(header.lines + line),
            expected: expected.to_string(),
            found: snippet(found),
        }
    };
    for (e, element) in header.elements.iter().enumerate() {
        if element.properties.is_empty() {
            // Records without properties hold no words: nothing to read, however large the
            // declared count (looping over it would take time proportional to a header number).
            continue;
        }
        for i in 0..element.count {
            let missing = |what: &str| ReadError::Truncated {
                path: path.to_path_buf(),
                format: Format::PlyAscii,
                location: Location::Line(last),
                expected: format!(
                    "{} `{}` elements, the file ends in element {i} at {what}",
                    element.count, element.name
                ),
            };
            let mut line_of_face = 0;
            for ((name, property), role) in element.properties.iter().zip(&roles[e]) {
                let mut number = |t: Scalar| -> Result<(usize, f64), ReadError> {
                    let Some((line, w)) = words.next_word() else {
                        return Err(missing(&format!("property {name}")));
                    };
                    let value = if t.is_integer() {
                        w.parse::<i64>().map(|v| v as f64).ok()
                    } else {
                        w.parse::<f64>().ok()
                    };
                    match value {
                        Some(v) => Ok((line, v)),
                        None => Err(syntax(line, &format!("a number for property {name}"), w)),
                    }
                };
                match property {
                    Property::Scalar(t) => {
                        let (_, v) = number(*t)?;
                        if let Role::Coordinate(axis) = role {
                            sink.point[*axis] = v;
                        }
                    }
                    Property::List { count, item } => {
                        let (line, n) = number(*count)?;
                        line_of_face = line;
                        if n < 0.0 {
                            return Err(syntax(line, "a non-negative list length", &n.to_string()));
                        }
                        if *role == Role::Indices {
                            sink.corners.clear();
                        }
                        for _ in 0..n as usize {
                            let (line, v) = number(*item)?;
                            if *role == Role::Indices {
                                sink.index(v).map_err(|index| ReadError::IndexOutOfRange {
                                    path: path.to_path_buf(),
                                    location: Location::Line(header.lines + line),
                                    index,
                                    vertices: sink.n_vertices,
                                })?;
                            }
                        }
                    }
                }
            }
            if e == vertex {
                sink.raw.positions.push(DVec3::from_array(sink.point));
            } else if e == face {
                sink.finish_face()
                    .map_err(|(n, expected)| syntax(line_of_face, expected, &n.to_string()))?;
            }
        }
    }
    Ok(())
}

#[allow(clippy::too_many_arguments)]
fn read_binary(
    path: &Path,
    bytes: &[u8],
    header: &Header,
    roles: &[Vec<Role>],
    vertex: usize,
    face: usize,
    sink: &mut Sink,
) -> Result<(), ReadError> {
    let little = header.format == Format::PlyBinaryLe;
    let mut at = header.data_start;
    for (e, element) in header.elements.iter().enumerate() {
        if element.properties.is_empty() {
            // Zero-byte records: nothing to read, however large the declared count.
            continue;
        }
        for i in 0..element.count {
            let mut face_start = at;
            for ((name, property), role) in element.properties.iter().zip(&roles[e]) {
                let take = |t: Scalar, at: &mut usize| -> Result<f64, ReadError> {
                    let end = *at + t.size();
                    if end > bytes.len() {
                        return Err(ReadError::Truncated {
                            path: path.to_path_buf(),
                            format: header.format,
                            location: Location::Byte(bytes.len() as u64),
                            expected: format!(
                                "{} `{}` elements, the file ends in element {i} at property {name} (byte {})",
                                element.count, element.name, *at
                            ),
                        });
                    }
                    let v = t.decode(&bytes[*at..end], little);
                    *at = end;
                    Ok(v)
                };
                match property {
                    Property::Scalar(t) => {
                        let v = take(*t, &mut at)?;
                        if let Role::Coordinate(axis) = role {
                            sink.point[*axis] = v;
                        }
                    }
                    Property::List { count, item } => {
                        face_start = at;
                        let n = take(*count, &mut at)?;
                        if n < 0.0 {
                            return Err(ReadError::Syntax {
                                path: path.to_path_buf(),
                                format: header.format,
                                location: Location::Byte(face_start as u64),
                                expected: "a non-negative list length".to_string(),
                                found: n.to_string(),
                            });
                        }
                        let n = n as usize;
                        if *role != Role::Indices {
                            // Skip without decoding (bounds checked at once).
                            let end = at.saturating_add(n.saturating_mul(item.size()));
                            if end > bytes.len() {
                                return Err(ReadError::Truncated {
                                    path: path.to_path_buf(),
                                    format: header.format,
                                    location: Location::Byte(bytes.len() as u64),
                                    expected: format!(
                                        "{} `{}` elements, the file ends in element {i} in list {name} of {n} items (byte {at})",
                                        element.count, element.name
                                    ),
                                });
                            }
                            at = end;
                            continue;
                        }
                        sink.corners.clear();
                        for _ in 0..n {
                            let v = take(*item, &mut at)?;
                            sink.index(v).map_err(|index| ReadError::IndexOutOfRange {
                                path: path.to_path_buf(),
                                location: Location::Byte(face_start as u64),
                                index,
                                vertices: sink.n_vertices,
                            })?;
                        }
                    }
                }
            }
            if e == vertex {
                sink.raw.positions.push(DVec3::from_array(sink.point));
            } else if e == face {
                sink.finish_face()
                    .map_err(|(n, expected)| ReadError::Syntax {
                        path: path.to_path_buf(),
                        format: header.format,
                        location: Location::Byte(face_start as u64),
                        expected: expected.to_string(),
                        found: format!("{n} vertices"),
                    })?;
            }
        }
    }
    Ok(())
}
