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
