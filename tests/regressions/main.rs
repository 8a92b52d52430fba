//! Regression tests for inputs the fuzzers found (see FUZZING.md). Every file in
//! `tests/regressions/data/` goes through the fuzzing oracle (reader, validation,
//! `screen_mesh`, invariants of what is accepted); each finding also has a test naming the
//! typed error it must now produce.

mod oracle;

use std::path::{Path, PathBuf};

use tsolid::io::{read_bytes, Location, ReadError};

fn data(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/regressions/data")
        .join(name)
}

fn read(name: &str) -> Result<tsolid::io::ReadMesh, ReadError> {
    let path = data(name);
    let bytes = std::fs::read(&path).expect("invariant: regression data is committed");
    read_bytes(&path, &bytes)
}

/// Every committed crash input runs through the whole oracle without a panic.
#[test]
fn every_regression_input_passes_the_oracle() {
    let dir = data("");
    let mut names: Vec<PathBuf> = std::fs::read_dir(&dir)
        .expect("invariant: tests/regressions/data exists")
        .map(|e| e.expect("invariant: readable directory entry").path())
        .collect();
    names.sort();
    assert!(names.len() >= 3, "regression inputs: {names:?}");
    for path in names {
        let bytes = std::fs::read(&path).expect("invariant: regression data is readable");
        let outcome = oracle::check(&path, &bytes);
        assert!(
            !matches!(outcome, oracle::Outcome::Valid { .. }),
            "{}: every committed crash input is malformed, got {outcome:?}",
            path.display()
        );
    }
}

/// Fuzzer finding 1 (target `obj`): a relative normal index past the start (`1//-3` with one
/// `vn`) made tobj compute `3 * index` on a wrapped `usize` — "attempt to multiply with
/// overflow" in builds with overflow checks (debug, tests), a silent wrong read in release.
#[test]
fn obj_normal_index_before_the_first_normal_is_a_syntax_error() {
    match read("obj_normal_index_overflow.obj") {
        Err(ReadError::Syntax {
            location: Location::Line(5),
            expected,
            found,
            ..
        }) => {
            assert!(expected.contains("normal index"), "{expected}");
            assert!(expected.contains("1 normal"), "{expected}");
            assert_eq!(found, "1//-3");
        }
        other => panic!("expected a syntax error at line 5, got {other:?}"),
    }
}

/// The same finding as the fuzzer produced it (a mutated octahedron with `2/1/-3`).
#[test]
fn obj_fuzzer_input_with_wrapped_normal_index_is_a_syntax_error() {
    match read("obj_normal_index_overflow_fuzzer.obj") {
        Err(ReadError::Syntax { expected, .. }) => {
            assert!(expected.contains("normal index"), "{expected}")
        }
        other => panic!("expected a syntax error, got {other:?}"),
    }
}

/// Index `0` names no texture coordinate (OBJ indices start at 1); tobj silently took it for
/// a missing index, the reader now says so.
#[test]
fn obj_texture_index_zero_is_a_syntax_error() {
    match read("obj_texcoord_index_zero.obj") {
        Err(ReadError::Syntax {
            location: Location::Line(5),
            expected,
            found,
            ..
        }) => {
            assert!(expected.contains("texture coordinate index"), "{expected}");
            assert_eq!(found, "1/0");
        }
        other => panic!("expected a syntax error at line 5, got {other:?}"),
    }
}

/// The texture-coordinate twin of finding 1: `1/-3` with one `vt` wraps, and tobj's
/// `2 * index` overflows.
#[test]
fn obj_texture_index_before_the_first_texture_coordinate_is_a_syntax_error() {
    match read("obj_texcoord_index_overflow.obj") {
        Err(ReadError::Syntax {
            location: Location::Line(5),
            expected,
            found,
            ..
        }) => {
            assert!(expected.contains("texture coordinate index"), "{expected}");
            assert!(expected.contains("1 texture coordinate"), "{expected}");
            assert_eq!(found, "1/-3");
        }
        other => panic!("expected a syntax error at line 5, got {other:?}"),
    }
}

/// Valid attribute indices (absolute and relative) still read.
#[test]
fn obj_valid_texture_and_normal_indices_still_read() {
    let text = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nvt 0 0\nvt 1 0\nvn 0 0 1\n\
                f 1/1/1 3/2/1 2/-1/-1\nf 1/-2/1 2/1/1 4/2/1\nf 1//1 4//1 3//1\nf 2 3 4\n";
    let read = read_bytes(Path::new("ok.obj"), text.as_bytes()).expect("valid OBJ");
    assert_eq!(read.raw.positions.len(), 4);
    assert_eq!(read.raw.triangles.len(), 4);
    let outcome = oracle::check(Path::new("ok.obj"), text.as_bytes());
    assert!(
        matches!(
            outcome,
            oracle::Outcome::Valid {
                vertices: 4,
                triangles: 4,
                screen: Some(Ok(())),
                ..
            }
        ),
        "{outcome:?}"
    );
}

/// Fuzzer finding 2 (target `sniff`, a libFuzzer timeout): a PLY element without properties
/// (`element vervex 66666661` in the fuzzer's input) made the reader loop once per declared
/// record while reading nothing — time proportional to a header number, unbounded for counts
/// near 2⁶⁴. Such elements are now skipped; the fuzzer's input is a syntax error in its face
/// data at once.
#[test]
fn ply_fuzzer_input_with_a_huge_empty_element_is_a_syntax_error() {
    match read("ply_empty_element_huge_count_fuzzer.ply") {
        Err(ReadError::Syntax { expected, .. }) => {
            assert!(expected.contains("at least 3 vertices"), "{expected}")
        }
        other => panic!("expected a syntax error, got {other:?}"),
    }
}

/// A valid tetrahedron with a property-less element of count 10¹⁸ before its faces, in ASCII
/// and both binary encodings, reads as the tetrahedron (without the fix this never returns).
#[test]
fn ply_empty_element_with_a_huge_count_is_skipped() {
    let positions: [[f32; 3]; 4] = [
        [1.0, 1.0, 1.0],
        [1.0, -1.0, -1.0],
        [-1.0, 1.0, -1.0],
        [-1.0, -1.0, 1.0],
    ];
    let faces: [[i32; 3]; 4] = [[0, 1, 2], [0, 3, 1], [0, 2, 3], [1, 3, 2]];
    for format in ["ascii", "binary_little_endian", "binary_big_endian"] {
        let mut bytes = format!(
            "ply\nformat {format} 1.0\nelement vertex 4\nproperty float x\nproperty float y\n\
             property float z\nelement nothing 1000000000000000000\nelement face 4\n\
             property list uchar int vertex_indices\nend_header\n"
        )
        .into_bytes();
        let little = format == "binary_little_endian";
        let f32_bytes = |x: f32| {
            if little {
                x.to_le_bytes()
            } else {
                x.to_be_bytes()
            }
        };
        let i32_bytes = |x: i32| {
            if little {
                x.to_le_bytes()
            } else {
                x.to_be_bytes()
            }
        };
        for p in positions {
            if format == "ascii" {
                bytes.extend(format!("{} {} {}\n", p[0], p[1], p[2]).bytes());
            } else {
                p.iter().for_each(|&x| bytes.extend(f32_bytes(x)));
            }
        }
        for f in faces {
            if format == "ascii" {
                bytes.extend(format!("3 {} {} {}\n", f[0], f[1], f[2]).bytes());
            } else {
                bytes.push(3);
                f.iter().for_each(|&v| bytes.extend(i32_bytes(v)));
            }
        }
        let read =
            read_bytes(Path::new("tet.ply"), &bytes).unwrap_or_else(|e| panic!("{format}: {e}"));
        assert_eq!(read.raw.positions.len(), 4, "{format}");
        assert_eq!(read.raw.triangles.len(), 4, "{format}");
        let outcome = oracle::check(Path::new("tet.ply"), &bytes);
        assert!(
            matches!(
                outcome,
                oracle::Outcome::Valid {
                    vertices: 4,
                    triangles: 4,
                    ..
                }
            ),
            "{format}: {outcome:?}"
        );
    }
}
