//! Regression tests for inputs the fuzzers found (see FUZZING.md). Every file in
//! `tests/regressions/data/` goes through the fuzzing oracle (reader, validation,
//! `screen_mesh`, invariants of what is accepted); each finding also has a test naming the
//! typed error it must now produce. State files (`*.tsolid`) go through the state oracle
//! instead (`state_oracle.rs`: load, and save/load fixpoint of what is accepted).

mod oracle;
mod state_oracle;

use std::path::{Path, PathBuf};

use tsolid::io::{read_bytes, Location, ReadError};
use tsolid::{Engine, Error, StateError};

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
    names.retain(|p| p.extension().is_none_or(|e| e != "tsolid"));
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

/// Every committed state-file input runs through the state oracle (as the `state` target
/// does: as it is and resealed) and is rejected.
#[test]
fn every_state_regression_input_passes_the_state_oracle() {
    let mut names: Vec<PathBuf> = std::fs::read_dir(data(""))
        .expect("invariant: tests/regressions/data exists")
        .map(|e| e.expect("invariant: readable directory entry").path())
        .filter(|p| p.extension().is_some_and(|e| e == "tsolid"))
        .collect();
    names.sort();
    assert!(names.len() >= 2, "state regression inputs: {names:?}");
    for path in names {
        let bytes = std::fs::read(&path).expect("invariant: regression data is readable");
        let outcome = state_oracle::check_state_input(&bytes);
        assert!(
            matches!(outcome, state_oracle::StateOutcome::Rejected(_)),
            "{}: {outcome:?}",
            path.display()
        );
    }
}

fn state_error(name: &str) -> StateError {
    let bytes = std::fs::read(data(name)).expect("invariant: regression data is committed");
    match Engine::load_state(bytes.as_slice()) {
        Err(Error::State(e)) => e,
        Err(other) => panic!("{name}: expected a state error, got {other}"),
        Ok(_) => panic!("{name}: loaded"),
    }
}

/// State finding 1: the state of an unrun engine (the octahedron) whose world claims one
/// archetype of 2³²−2 entities. hecs's column reader reserved 8 bytes per claimed entity
/// (32 GiB) before reading any; the world reader now rejects a count whose entity handles
/// alone would need more bytes than remain.
#[test]
fn state_with_a_huge_entity_count_is_malformed() {
    match state_error("state_world_huge_entity_count.tsolid") {
        StateError::Malformed {
            part,
            offset,
            message,
        } => {
            assert_eq!(part, "world");
            assert!(offset > 0);
            assert!(
                message.contains("claims 4294967294 entities, which need 34359738352 bytes"),
                "{message}"
            );
        }
        other => panic!("expected Malformed, got {other:?}"),
    }
}

/// State finding 2: one entity at index 2³²−16. hecs spawned it there, growing its entity
/// table to 4·10⁹ slots (about 50 GB); the world reader now refuses indices beyond one per
/// payload byte (at least 2¹⁶).
#[test]
fn state_with_a_huge_entity_index_is_malformed() {
    match state_error("state_world_huge_entity_index.tsolid") {
        StateError::Malformed { part, message, .. } => {
            assert_eq!(part, "world");
            assert!(
                message.contains("entity index 4294967280 is out of range (at most 65535"),
                "{message}"
            );
        }
        other => panic!("expected Malformed, got {other:?}"),
    }
}

/// State finding 3 (code review while writing the target): every distinct diagnostic code
/// in a state file was leaked to keep `Diagnostic::code` a `&'static str`, so a stream of
/// crafted files grew the process without bound. Codes must now look like codes, this
/// crate's codes are not leaked at all, and at most `MAX_INTERNED_CODES` others are.
#[test]
fn diagnostic_codes_from_state_files_are_bounded() {
    use tsolid::stage::{KNOWN_CODES, MAX_INTERNED_CODES};
    use tsolid::state::codec;
    use tsolid::Diagnostic;
    // A diagnostic is encoded as its two strings.
    let decode = |code: &str| {
        let bytes = codec::to_bytes(&(code, "message")).expect("invariant: encodable");
        codec::from_bytes::<Diagnostic>(&bytes)
    };
    for &known in KNOWN_CODES {
        let d = decode(known).expect("known codes decode");
        assert!(
            std::ptr::eq(d.code, known),
            "{known} was not mapped to its literal"
        );
    }
    let err = decode("Not A Code!").unwrap_err();
    assert!(
        err.message.contains("is not 1 to 64 bytes"),
        "{}",
        err.message
    );
    let err = decode(&"x".repeat(10_000)).unwrap_err();
    assert!(err.message.contains("(10000 bytes)"), "{}", err.message);
    let mut accepted = 0;
    let mut refused = None;
    for i in 0..MAX_INTERNED_CODES + 10 {
        match decode(&format!("crafted_code_{i}")) {
            Ok(d) => {
                assert_eq!(d.code, format!("crafted_code_{i}"));
                accepted += 1;
            }
            Err(e) => {
                refused.get_or_insert(e.message);
            }
        }
    }
    assert!(accepted <= MAX_INTERNED_CODES, "{accepted} codes interned");
    assert!(
        accepted >= MAX_INTERNED_CODES - 16,
        "only {accepted} codes interned"
    );
    let refused = refused.expect("codes beyond the cap are refused");
    assert!(
        refused.contains("already holds 256 unknown codes"),
        "{refused}"
    );
    // Codes seen before are still accepted, and so are the known ones.
    assert!(decode("crafted_code_0").is_ok());
    assert!(decode("welded_vertices").is_ok());
}
