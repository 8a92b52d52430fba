//! Wavefront OBJ through tobj (f64 positions), polygons fan-triangulated.
//!
//! tobj renumbers the vertices of each object in order of first use and drops unreferenced
//! ones; the reader counts the `v` records itself so that the dropped ones are still reported.
//! When tobj rejects a file, the file is scanned again (on the error path only) to name the
//! offending line.

use std::path::Path;

use glam::DVec3;

use super::text::{as_text, head_non_text, snippet};
use super::{Format, Location, RawMesh, ReadError};

/// Reads an OBJ file; returns the mesh and the number of `v` records no face used.
pub(super) fn read(path: &Path, bytes: &[u8]) -> Result<(RawMesh, usize), ReadError> {
    if let Some(offset) = head_non_text(bytes) {
        return Err(ReadError::NotText {
            path: path.to_path_buf(),
            format: Format::Obj,
            location: Location::Byte(offset as u64),
        });
    }
    check_last_line(path, bytes)?;
    check_attribute_indices(path, bytes)?;
    let options = tobj::LoadOptions {
        single_index: false,
        triangulate: false,
        ignore_points: true,
        ignore_lines: true,
    };
    let mut reader = bytes;
    let (models, _materials) = tobj::load_obj_buf(&mut reader, &options, |_| {
        Ok((Vec::new(), std::collections::HashMap::new()))
    })
    .map_err(|e| locate_error(path, bytes, &e))?;

    let n_faces: usize = models
        .iter()
        .map(|m| {
            if m.mesh.face_arities.is_empty() {
                m.mesh.indices.len() / 3
            } else {
                m.mesh
                    .face_arities
                    .iter()
                    .map(|&a| (a as usize).saturating_sub(2))
                    .sum()
            }
        })
        .sum();
    let n_positions: usize = models.iter().map(|m| m.mesh.positions.len() / 3).sum();
    let mut raw = RawMesh {
        positions: Vec::with_capacity(n_positions),
        triangles: Vec::with_capacity(n_faces),
    };
    for model in &models {
        let mesh = &model.mesh;
        let base = raw.positions.len() as u64;
        raw.positions.extend(
            mesh.positions
                .chunks_exact(3)
                .map(|p| DVec3::new(p[0], p[1], p[2])),
        );
        if mesh.face_arities.is_empty() {
            raw.triangles.extend(mesh.indices.chunks_exact(3).map(|t| {
                [
                    base + u64::from(t[0]),
                    base + u64::from(t[1]),
                    base + u64::from(t[2]),
                ]
            }));
            continue;
        }
        let mut start = 0usize;
        for &arity in &mesh.face_arities {
            let end = (start + arity as usize).min(mesh.indices.len());
            let face = &mesh.indices[start..end];
            for k in 1..face.len().saturating_sub(1) {
                raw.triangles.push([
                    base + u64::from(face[0]),
                    base + u64::from(face[k]),
                    base + u64::from(face[k + 1]),
                ]);
            }
            start = end;
        }
    }
    // Exact for a single object; with several objects tobj duplicates shared vertices, so
    // this is a lower bound.
    let dropped = count_vertex_records(bytes).saturating_sub(raw.positions.len());
    Ok((raw, dropped))
}

/// Whether the text looks like OBJ (its first record is a known OBJ keyword).
pub(super) fn looks_obj(bytes: &[u8]) -> bool {
    let (text, _) = as_text(&bytes[..bytes.len().min(super::text::SNIFF_BYTES)]);
    text.lines()
        .map(str::trim)
        .find(|l| !l.is_empty() && !l.starts_with('#'))
        .and_then(|l| l.split_whitespace().next())
        .is_some_and(|k| {
            matches!(
                k,
                "v" | "vt" | "vn" | "f" | "o" | "g" | "s" | "mtllib" | "usemtl"
            )
        })
}

/// Number of `v` records (lines whose first word is `v`).
fn count_vertex_records(bytes: &[u8]) -> usize {
    let mut count = 0;
    let mut at_line_start = true;
    let mut i = 0;
    let n = bytes.len();
    while i < n {
        let b = bytes[i];
        if at_line_start {
            if b == b'v' && i + 1 < n && (bytes[i + 1] == b' ' || bytes[i + 1] == b'\t') {
                count += 1;
            }
            if b != b' ' && b != b'\t' {
                at_line_start = false;
            }
        }
        if b == b'\n' {
            at_line_start = true;
        }
        i += 1;
    }
    count
}

/// A last line without a newline that is an incomplete `v` or `f` record means the file was
/// cut (tobj would silently drop a cut face).
fn check_last_line(path: &Path, bytes: &[u8]) -> Result<(), ReadError> {
    if bytes.ends_with(b"\n") {
        return Ok(());
    }
    let start = bytes.iter().rposition(|&b| b == b'\n').map_or(0, |p| p + 1);
    let Ok(last) = std::str::from_utf8(&bytes[start..]) else {
        return Ok(());
    };
    let mut words = last.split_whitespace();
    let record = words.next();
    let rest: Vec<&str> = words.take_while(|w| !w.starts_with('#')).collect();
    let expected = match record {
        Some("v") if rest.len() < 3 => "3 coordinates in the last vertex record",
        Some("f") if rest.len() < 3 => "at least 3 vertices in the last face record",
        _ => return Ok(()),
    };
    let line = bytes[..start].iter().filter(|&&b| b == b'\n').count() + 1;
    Err(ReadError::Truncated {
        path: path.to_path_buf(),
        format: Format::Obj,
        location: Location::Line(line),
        expected: format!("{expected}, found {:?}", snippet(last)),
    })
}

/// Refuses face corners `v/vt/vn` whose texture or normal index names no record (when the
/// file has such records; tobj ignores the indices otherwise). tobj resolves them to `usize`
/// unchecked and multiplies by 2 or 3, which overflows for indices before the first record
/// (a panic in builds with overflow checks, a wrong read in release). Only files with a `/`
/// pay for the scan.
fn check_attribute_indices(path: &Path, bytes: &[u8]) -> Result<(), ReadError> {
    if !bytes.contains(&b'/') {
        return Ok(());
    }
    let (text, _) = as_text(bytes);
    let total = |keyword: &str| {
        text.lines()
            .filter(|l| l.split_whitespace().next() == Some(keyword))
            .count()
    };
    let totals = [total("vt"), total("vn")];
    if totals == [0, 0] {
        return Ok(());
    }
    const NAMES: [&str; 2] = ["texture coordinate", "normal"];
    let mut seen = [0usize; 2];
    for (i, line) in text.lines().enumerate() {
        let mut words = line.split_whitespace();
        match words.next() {
            Some("vt") => seen[0] += 1,
            Some("vn") => seen[1] += 1,
            Some("f") => {
                for word in words {
                    for (k, field) in word.split('/').skip(1).take(2).enumerate() {
                        // Unparsable fields are tobj's (and `locate_error`'s) to report.
                        let Ok(index) = field.parse::<i64>() else {
                            continue;
                        };
                        let resolved = if index < 0 {
                            seen[k] as i64 + index
                        } else {
                            index - 1
                        };
                        if totals[k] > 0 && !(0..totals[k] as i64).contains(&resolved) {
                            let relative = match seen[k] {
                                0 => "no relative index, none precedes this line".to_string(),
                                n => format!("or a relative index -1..=-{n}"),
                            };
                            return Err(ReadError::Syntax {
                                path: path.to_path_buf(),
                                format: Format::Obj,
                                location: Location::Line(i + 1),
                                expected: format!(
                                    "a {name} index naming one of the {count} {name} records: 1..={count} ({relative})",
                                    name = NAMES[k],
                                    count = totals[k],
                                ),
                                found: snippet(word),
                            });
                        }
                    }
                }
            }
            _ => {}
        }
    }
    Ok(())
}

/// Turns a tobj error into a specific [`ReadError`] by finding the offending line.
fn locate_error(path: &Path, bytes: &[u8], error: &tobj::LoadError) -> ReadError {
    let (text, non_text) = as_text(bytes);
    if let Some(offset) = non_text {
        return ReadError::NotText {
            path: path.to_path_buf(),
            format: Format::Obj,
            location: Location::Byte(offset as u64),
        };
    }
    let syntax = |line: usize, expected: &str, found: &str| ReadError::Syntax {
        path: path.to_path_buf(),
        format: Format::Obj,
        location: Location::Line(line),
        expected: expected.to_string(),
        found: snippet(found),
    };
    let floats = |words: &[&str]| words.iter().all(|w| w.parse::<f64>().is_ok());
    let mut n_vertices = 0usize;
    // Face corners that may be out of range: (line, index as written, resolved 0-based index).
    let mut suspects: Vec<(usize, i64, i64)> = Vec::new();
    for (i, line) in text.lines().enumerate() {
        let number = i + 1;
        let words: Vec<&str> = line.split_whitespace().collect();
        let Some((&keyword, rest)) = words.split_first() else {
            continue;
        };
        match keyword {
            "v" => {
                if rest.len() < 3 || !floats(&rest[..3]) {
                    return syntax(number, "a vertex record `v x y z`", line);
                }
                let ok_tail = match rest.len() {
                    3 => true,
                    4 => rest[3].parse::<f64>().is_ok_and(|w| w != 0.0),
                    6 => true,
                    _ => false,
                };
                if !ok_tail {
                    return syntax(
                        number,
                        "`v x y z`, `v x y z w` (w ≠ 0) or `v x y z r g b`",
                        line,
                    );
                }
                n_vertices += 1;
            }
            "vt" if rest.len() < 2 || !floats(&rest[..2]) => {
                return syntax(number, "a texture coordinate record `vt u v`", line);
            }
            "vn" if rest.len() < 3 || !floats(&rest[..3]) => {
                return syntax(number, "a normal record `vn x y z`", line);
            }
            "f" => {
                for word in rest {
                    let first = word.split('/').next().unwrap_or("");
                    let Ok(index) = first.parse::<i64>() else {
                        return syntax(number, "face vertex indices `f i j k …`", line);
                    };
                    let resolved = if index < 0 {
                        n_vertices as i64 + index
                    } else {
                        index - 1
                    };
                    if resolved < 0 || resolved >= n_vertices as i64 {
                        suspects.push((number, index, resolved));
                    }
                }
            }
            _ => {}
        }
    }
    let out_of_range = suspects
        .into_iter()
        .find(|&(_, _, r)| r < 0 || r >= n_vertices as i64);
    if let Some((line, index, _)) = out_of_range {
        return ReadError::IndexOutOfRange {
            path: path.to_path_buf(),
            location: Location::Line(line),
            index,
            vertices: n_vertices,
        };
    }
    ReadError::Obj {
        path: path.to_path_buf(),
        reason: error.to_string(),
    }
}
