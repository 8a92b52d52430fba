//! Object File Format, ASCII: `OFF` header (optionally `C`, `N`, `ST` prefixes), the counts
//! `V F E`, `V` vertex lines (`x y z` plus optional normal/colour/texture fields, ignored), `F`
//! face lines (`n i_1 … i_n` plus optional colour fields, ignored). `#` starts a comment.

use std::path::Path;

use glam::DVec3;

use super::text::{as_text, content_lines, last_line, snippet};
use super::{Format, Location, RawMesh, ReadError};

/// Whether the header keyword is an OFF variant tsolid reads (`[ST][C][N]OFF`).
fn is_off_keyword(word: &str) -> bool {
    let Some(prefix) = word.strip_suffix("OFF") else {
        return false;
    };
    let prefix = prefix.strip_prefix("ST").unwrap_or(prefix);
    let prefix = prefix.strip_prefix('C').unwrap_or(prefix);
    let prefix = prefix.strip_prefix('N').unwrap_or(prefix);
    prefix.is_empty()
}

/// Whether the first record of the file is an OFF header (including variants tsolid rejects
/// as unsupported, so that they get a clear error).
pub(super) fn looks_off(bytes: &[u8]) -> bool {
    let (text, _) = as_text(&bytes[..bytes.len().min(super::text::SNIFF_BYTES)]);
    content_lines(text)
        .next()
        .and_then(|(_, l)| l.split_whitespace().next())
        .is_some_and(|w| w.ends_with("OFF") && w.len() <= 8)
}

pub(super) fn read(path: &Path, bytes: &[u8]) -> Result<RawMesh, ReadError> {
    let (text, non_text) = as_text(bytes);
    let syntax = |line: usize, expected: &str, found: &str| ReadError::Syntax {
        path: path.to_path_buf(),
        format: Format::Off,
        location: Location::Line(line),
        expected: expected.to_string(),
        found: snippet(found),
    };
    let truncated = |expected: String| {
        if let Some(offset) = non_text {
            return ReadError::NotText {
                path: path.to_path_buf(),
                format: Format::Off,
                location: Location::Byte(offset as u64),
            };
        }
        ReadError::Truncated {
            path: path.to_path_buf(),
            format: Format::Off,
            location: Location::Line(last_line(text)),
            expected,
        }
    };
    let mut lines = content_lines(text);
    let Some((header_line, header)) = lines.next() else {
        return Err(truncated("an OFF header".to_string()));
    };
    let mut words = header.split_whitespace();
    let keyword = words.next().unwrap_or("");
    if !is_off_keyword(keyword) {
        if keyword.ends_with("OFF") {
            return Err(ReadError::Unsupported {
                path: path.to_path_buf(),
                format: Format::Off,
                what: format!("header {keyword:?} (only [ST][C][N]OFF in 3D is read)"),
            });
        }
        return Err(syntax(header_line, "the header keyword OFF", header));
    }
    if words.clone().next() == Some("BINARY") {
        return Err(ReadError::Unsupported {
            path: path.to_path_buf(),
            format: Format::Off,
            what: "binary OFF".to_string(),
        });
    }
    let mut counts: Vec<&str> = words.collect();
    let mut counts_line = header_line;
    if counts.is_empty() {
        let Some((l, c)) = lines.next() else {
            return Err(truncated(
                "the counts line `vertices faces edges`".to_string(),
            ));
        };
        counts_line = l;
        counts = c.split_whitespace().collect();
    }
    let parse_count = |w: Option<&&str>| w.and_then(|w| w.parse::<usize>().ok());
    let (Some(n_vertices), Some(n_faces)) =
        (parse_count(counts.first()), parse_count(counts.get(1)))
    else {
        return Err(syntax(
            counts_line,
            "the counts `vertices faces edges`",
            &counts.join(" "),
        ));
    };

    // Guard allocations against absurd counts: a vertex line has at least 6 bytes.
    let mut raw = RawMesh {
        positions: Vec::with_capacity(n_vertices.min(bytes.len() / 6)),
        triangles: Vec::with_capacity(n_faces.min(bytes.len() / 8)),
    };
    for k in 0..n_vertices {
        let Some((number, line)) = lines.next() else {
            return Err(truncated(format!("{n_vertices} vertex lines, found {k}")));
        };
        let mut xyz = [0.0; 3];
        let mut words = line.split_whitespace();
        for c in &mut xyz {
            match words.next().map(str::parse::<f64>) {
                Some(Ok(v)) => *c = v,
                _ => return Err(syntax(number, "a vertex line `x y z`", line)),
            }
        }
        raw.positions.push(DVec3::from_array(xyz));
    }
    let ends_without_newline = !text.ends_with('\n');
    let last = last_line(text);
    let mut corners: Vec<u64> = Vec::new();
    for k in 0..n_faces {
        let Some((number, line)) = lines.next() else {
            return Err(truncated(format!("{n_faces} face lines, found {k}")));
        };
        let mut words = line.split_whitespace();
        let n = match words.next().map(str::parse::<usize>) {
            Some(Ok(n)) if n >= 3 => n,
            _ => return Err(syntax(number, "a face line `n i_1 … i_n` with n ≥ 3", line)),
        };
        corners.clear();
        for _ in 0..n {
            match words.next().map(str::parse::<i64>) {
                Some(Ok(i)) if i >= 0 => {
                    if i as u64 >= n_vertices as u64 {
                        return Err(ReadError::IndexOutOfRange {
                            path: path.to_path_buf(),
                            location: Location::Line(number),
                            index: i,
                            vertices: n_vertices,
                        });
                    }
                    corners.push(i as u64);
                }
                None if number == last && ends_without_newline => {
                    return Err(truncated(format!(
                        "{n} vertex indices in the last face line, found {}",
                        corners.len()
                    )));
                }
                _ => {
                    return Err(syntax(
                        number,
                        &format!("{n} non-negative vertex indices"),
                        line,
                    ))
                }
            }
        }
        for j in 1..n - 1 {
            raw.triangles.push([corners[0], corners[j], corners[j + 1]]);
        }
    }
    if let Some(offset) = non_text {
        return Err(ReadError::NotText {
            path: path.to_path_buf(),
            format: Format::Off,
            location: Location::Byte(offset as u64),
        });
    }
    Ok(raw)
}
