//! STL, ASCII and binary. Coordinates are float32 in both (ASCII numbers are parsed as f32, so
//! that both encodings of a mesh read identically). Facet normals are read and ignored (zero
//! normals are fine). STL has
//! no shared vertices: every facet brings its own three corners, which validation welds.

use std::path::Path;

use glam::DVec3;

use super::text::{as_text, head_non_text, last_line, snippet, Words};
use super::{Format, Location, RawMesh, ReadError};

const HEADER: usize = 80;
const FACET: u64 = 50;

fn facet_count(bytes: &[u8]) -> Option<u64> {
    let count: [u8; 4] = bytes.get(HEADER..HEADER + 4)?.try_into().ok()?;
    Some(u64::from(u32::from_le_bytes(count)))
}

/// Whether the file is a binary STL whose size matches its facet count exactly.
pub(super) fn is_binary_by_size(bytes: &[u8]) -> bool {
    facet_count(bytes).is_some_and(|n| 84 + FACET * n == bytes.len() as u64)
}

/// Whether the file starts like an ASCII STL (`solid`, then `facet` or `endsolid`, all text).
pub(super) fn looks_ascii(bytes: &[u8]) -> bool {
    let start = bytes
        .iter()
        .position(|b| !b.is_ascii_whitespace())
        .unwrap_or(bytes.len());
    if !bytes[start..].starts_with(b"solid") || head_non_text(bytes).is_some() {
        return false;
    }
    let (head, _) = as_text(&bytes[..bytes.len().min(super::text::SNIFF_BYTES)]);
    head.contains("facet") || head.contains("endsolid")
}

pub(super) fn read_binary(path: &Path, bytes: &[u8]) -> Result<RawMesh, ReadError> {
    let len = bytes.len() as u64;
    let Some(n) = facet_count(bytes) else {
        return Err(ReadError::Truncated {
            path: path.to_path_buf(),
            format: Format::StlBinary,
            location: Location::Byte(len),
            expected: format!(
                "an 80-byte header and a 4-byte facet count (84 bytes), found {len} bytes"
            ),
        });
    };
    let needed = 84 + FACET * n;
    if len < needed {
        let complete = (len - 84) / FACET;
        return Err(ReadError::Truncated {
            path: path.to_path_buf(),
            format: Format::StlBinary,
            location: Location::Byte(len),
            expected: format!(
                "{n} facets ({needed} bytes), found {len} bytes: {complete} complete facets, facet {complete} is cut"
            ),
        });
    }
    let n = n as usize;
    let mut raw = RawMesh {
        positions: Vec::with_capacity(3 * n),
        triangles: Vec::with_capacity(n),
    };
    let f32_at = |o: usize| {
        f64::from(f32::from_le_bytes([
            bytes[o],
            bytes[o + 1],
            bytes[o + 2],
            bytes[o + 3],
        ]))
    };
    for facet in 0..n {
        let base = 84 + facet * FACET as usize + 12;
        for corner in 0..3 {
            let o = base + 12 * corner;
            raw.positions
                .push(DVec3::new(f32_at(o), f32_at(o + 4), f32_at(o + 8)));
        }
        let v = 3 * facet as u64;
        raw.triangles.push([v, v + 1, v + 2]);
    }
    Ok(raw)
}

pub(super) fn read_ascii(path: &Path, bytes: &[u8]) -> Result<RawMesh, ReadError> {
    let (text, non_text) = as_text(bytes);
    if let Some(offset) = non_text {
        return Err(ReadError::NotText {
            path: path.to_path_buf(),
            format: Format::StlAscii,
            location: Location::Byte(offset as u64),
        });
    }
    let truncated = |expected: &str| ReadError::Truncated {
        path: path.to_path_buf(),
        format: Format::StlAscii,
        location: Location::Line(last_line(text)),
        expected: expected.to_string(),
    };
    let cut = !text.ends_with('\n');
    let n_lines = last_line(text);
    let syntax = |line: usize, expected: &str, found: &str| {
        if cut && line == n_lines {
            // A word cut by the end of the file.
            return ReadError::Truncated {
                path: path.to_path_buf(),
                format: Format::StlAscii,
                location: Location::Line(line),
                expected: format!(
                    "{expected}, found {:?} at the end of the file",
                    snippet(found)
                ),
            };
        }
        ReadError::Syntax {
            path: path.to_path_buf(),
            format: Format::StlAscii,
            location: Location::Line(line),
            expected: expected.to_string(),
            found: snippet(found),
        }
    };
    let mut words = Words::new(text);
    let mut raw = RawMesh::default();
    let expect = |words: &mut Words<'_>, keyword: &str| -> Result<(), ReadError> {
        match words.next_word() {
            Some((_, w)) if w == keyword => Ok(()),
            Some((line, w)) => Err(syntax(line, &format!("`{keyword}`"), w)),
            None => Err(truncated(&format!("`{keyword}`"))),
        }
    };
    let floats = |words: &mut Words<'_>, what: &str| -> Result<DVec3, ReadError> {
        let mut xyz = [0.0; 3];
        for c in &mut xyz {
            match words.next_word() {
                // STL stores float32: parse as f32 so ASCII and binary STL agree bit for bit.
                Some((_, w)) if w.parse::<f32>().is_ok() => {
                    *c = w.parse::<f32>().map(f64::from).unwrap_or(0.0)
                }
                Some((line, w)) => {
                    return Err(syntax(line, &format!("3 numbers after `{what}`"), w))
                }
                None => return Err(truncated(&format!("3 numbers after `{what}`"))),
            }
        }
        Ok(DVec3::from_array(xyz))
    };
    expect(&mut words, "solid")?;
    words.skip_rest_of_line();
    let mut corners: Vec<u64> = Vec::new();
    loop {
        match words.next_word() {
            Some((_, "facet")) => {
                expect(&mut words, "normal")?;
                floats(&mut words, "facet normal")?;
                expect(&mut words, "outer")?;
                expect(&mut words, "loop")?;
                corners.clear();
                loop {
                    match words.next_word() {
                        Some((_, "vertex")) => {
                            let p = floats(&mut words, "vertex")?;
                            corners.push(raw.positions.len() as u64);
                            raw.positions.push(p);
                        }
                        Some((line, "endloop")) => {
                            if corners.len() < 3 {
                                return Err(syntax(
                                    line,
                                    "at least 3 vertices before `endloop`",
                                    "endloop",
                                ));
                            }
                            break;
                        }
                        Some((line, w)) => return Err(syntax(line, "`vertex` or `endloop`", w)),
                        None => return Err(truncated("`vertex` or `endloop`")),
                    }
                }
                expect(&mut words, "endfacet")?;
                for j in 1..corners.len() - 1 {
                    raw.triangles.push([corners[0], corners[j], corners[j + 1]]);
                }
            }
            Some((_, "endsolid")) => {
                words.skip_rest_of_line();
                // Several solids may follow each other.
                match words.next_word() {
                    None => break,
                    Some((_, "solid")) => words.skip_rest_of_line(),
                    Some((line, w)) => {
                        return Err(syntax(line, "`solid` or the end of the file", w))
                    }
                }
            }
            Some((line, w)) => return Err(syntax(line, "`facet` or `endsolid`", w)),
            None => return Err(truncated("`facet` or `endsolid`")),
        }
    }
    Ok(raw)
}
