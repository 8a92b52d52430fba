//! Bounded, deterministic fuzz smoke test: the seed corpora of `fuzz/seeds/` (small closed
//! meshes in every format and encoding) and the committed crash inputs, then a fixed number
//! of seeded random mutations of each seed (byte flips, insertions, deletions, truncations,
//! splices, numbers replaced by extreme values), all through the fuzzing oracle: reader,
//! validation, `screen_mesh` for small valid meshes, and the invariants of what is accepted.
//! The state-file seeds (`fuzz/seeds/state/`, real state files of the duck) go through the
//! state oracle the same way: as they are and resealed, then seeded byte-level mutations.
//! Runs in a few seconds; the real fuzzing is `fuzz/run_all.sh` (see FUZZING.md).

mod common;
#[path = "regressions/oracle.rs"]
mod oracle;
#[path = "regressions/state_oracle.rs"]
mod state_oracle;

use std::path::{Path, PathBuf};

use common::Rng;
use oracle::Outcome;

/// Mutations per seed.
const MUTATIONS: usize = 1000;

/// File names of the `sniff` target, chosen by the first byte (as in `fuzz_targets/sniff.rs`).
const SNIFF_NAMES: [&str; 7] = [
    "fuzz", "fuzz.obj", "fuzz.off", "fuzz.stl", "fuzz.ply", "FUZZ.OBJ", "fuzz.txt",
];

/// Extreme tokens spliced over numbers.
const TOKENS: [&str; 14] = [
    "-1",
    "0",
    "4294967295",
    "4294967296",
    "18446744073709551615",
    "-9223372036854775808",
    "1e308",
    "-1e308",
    "1e-320",
    "nan",
    "inf",
    "-0",
    "3.4e38",
    "99999999999",
];

fn mutate(seed: &[u8], rng: &mut Rng) -> Vec<u8> {
    let mut bytes = seed.to_vec();
    for _ in 0..1 + rng.below(4) {
        let len = bytes.len();
        let at = rng.below(len + 1).min(len);
        match rng.below(7) {
            0 if len > 0 => bytes[at.min(len - 1)] ^= 1 << rng.below(8),
            1 => bytes.insert(at, rng.next() as u8),
            2 if at < len => {
                let end = (at + 1 + rng.below(16)).min(len);
                bytes.drain(at..end);
            }
            3 => bytes.truncate(at),
            4 if len > 0 => {
                // Duplicate a chunk elsewhere (repeats records, e.g. faces).
                let from = rng.below(len);
                let end = (from + 1 + rng.below(64)).min(len);
                let chunk = bytes[from..end].to_vec();
                bytes.splice(at..at, chunk);
            }
            _ => {
                // Replace the ASCII number (or byte run) at `at` by an extreme token.
                let mut end = at;
                while end < len && (bytes[end].is_ascii_digit() || b"+-.eE".contains(&bytes[end])) {
                    end += 1;
                }
                let token = TOKENS[rng.below(TOKENS.len())].as_bytes().to_vec();
                bytes.splice(at..end.max(at), token);
            }
        }
    }
    bytes
}

fn seeds() -> Vec<(PathBuf, Vec<u8>)> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut out = Vec::new();
    for target in ["obj", "off", "stl", "ply", "sniff"] {
        out.extend(seed_files(root, target));
    }
    out
}

fn seed_files(root: &Path, target: &str) -> Vec<(PathBuf, Vec<u8>)> {
    let dir = root.join("fuzz/seeds").join(target);
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .expect("invariant: fuzz/seeds is committed")
        .map(|e| e.expect("invariant: readable directory entry").path())
        .collect();
    files.sort();
    files
        .into_iter()
        .map(|file| {
            let bytes = std::fs::read(&file).expect("invariant: seed is readable");
            (file, bytes)
        })
        .collect()
}

/// The path and bytes the target of `seed_path` would feed to the oracle.
fn as_target_input(seed_path: &Path, bytes: &[u8]) -> (PathBuf, Vec<u8>) {
    let target = seed_path
        .parent()
        .and_then(Path::file_name)
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    if target == "sniff" {
        let Some((&first, rest)) = bytes.split_first() else {
            return (PathBuf::from("fuzz"), Vec::new());
        };
        let name = SNIFF_NAMES[usize::from(first) % SNIFF_NAMES.len()];
        return (PathBuf::from(name), rest.to_vec());
    }
    (PathBuf::from(format!("fuzz.{target}")), bytes.to_vec())
}

/// Every seed is a valid closed mesh that screens cleanly (so mutations start from inputs
/// that reach every stage).
#[test]
fn every_seed_is_a_valid_mesh() {
    let seeds = seeds();
    assert!(seeds.len() >= 40, "{} seeds", seeds.len());
    for (file, bytes) in &seeds {
        let (path, input) = as_target_input(file, bytes);
        let outcome = oracle::check(&path, &input);
        match outcome {
            Outcome::Valid {
                vertices,
                triangles,
                screen: Some(Ok(())),
                ..
            } => {
                assert!(
                    [(4, 4), (6, 8), (8, 12)].contains(&(vertices, triangles)),
                    "{}: {vertices} vertices, {triangles} triangles",
                    file.display()
                );
            }
            other => panic!("{}: {other:?}", file.display()),
        }
    }
}

/// Seeded mutations of every seed: no panic, a typed error or a valid mesh, and the
/// mutations reach all three outcomes.
#[test]
fn mutated_seeds_give_typed_errors_or_valid_meshes() {
    let mut rng = Rng(0x9e37_79b9_7f4a_7c15);
    let (mut read_errors, mut defects, mut valid) = (0usize, 0usize, 0usize);
    for (file, bytes) in seeds() {
        for _ in 0..MUTATIONS {
            let mutated = mutate(&bytes, &mut rng);
            let (path, input) = as_target_input(&file, &mutated);
            match oracle::check(&path, &input) {
                Outcome::ReadError(_) => read_errors += 1,
                Outcome::Defect(..) => defects += 1,
                Outcome::Valid { .. } => valid += 1,
            }
        }
    }
    let total = read_errors + defects + valid;
    println!("read errors {read_errors}, defects {defects}, valid {valid}");
    assert!(total >= 40 * MUTATIONS, "{total} inputs");
    for (what, n) in [
        ("read errors", read_errors),
        ("validation defects", defects),
        ("valid meshes", valid),
    ] {
        assert!(
            n >= total / 100,
            "only {n} {what} among {total} mutated inputs (read errors {read_errors}, defects {defects}, valid {valid})"
        );
    }
}

/// Mutations of the state seeds in all (the state oracle decodes, re-saves and re-loads what
/// it accepts, so each costs up to a few milliseconds).
const STATE_MUTATIONS: usize = 1000;

fn state_seeds() -> Vec<(String, Vec<u8>)> {
    seed_files(Path::new(env!("CARGO_MANIFEST_DIR")), "state")
        .into_iter()
        .map(|(file, bytes)| {
            let name = file
                .file_name()
                .map(|n| n.to_string_lossy().into_owned())
                .unwrap_or_default();
            (name, bytes)
        })
        .collect()
}

/// Little-endian values spliced over 4 or 8 bytes (counts, lengths, indices, tags, floats).
const BINARY_VALUES: [u64; 10] = [
    0,
    1,
    2,
    0xff,
    0x7fff_ffff,
    0xffff_fffe,
    0xffff_ffff,
    1 << 32,
    u64::MAX,
    0x7ff8_0000_0000_0000, // NaN
];

/// One to four byte-level mutations of a state file (its payload, mostly: the target
/// reseals the header).
fn mutate_state(seed: &[u8], rng: &mut Rng) -> Vec<u8> {
    let mut bytes = seed.to_vec();
    for _ in 0..1 + rng.below(4) {
        let len = bytes.len();
        let at = rng.below(len + 1).min(len);
        match rng.below(6) {
            0 if at < len => bytes[at] ^= 1 << rng.below(8),
            1 if at < len => bytes[at] = rng.next() as u8,
            2 => {
                let width = if rng.below(2) == 0 { 4 } else { 8 };
                let value = BINARY_VALUES[rng.below(BINARY_VALUES.len())].to_le_bytes();
                let end = (at + width).min(len);
                bytes[at..end].copy_from_slice(&value[..end - at]);
            }
            3 => bytes.truncate(at),
            4 if at < len => {
                let end = (at + 1 + rng.below(64)).min(len);
                bytes.drain(at..end);
            }
            _ => {
                let chunk: Vec<u8> = (0..1 + rng.below(16)).map(|_| rng.next() as u8).collect();
                bytes.splice(at..at, chunk);
            }
        }
    }
    bytes
}

/// The state seeds: the real files load and are canonical (saving the loaded engine gives
/// the same bytes); the variants fail with the error they were made for, and resealed they
/// reach the decoder.
#[test]
fn state_seeds_load_or_fail_as_designed() {
    use state_oracle::StateOutcome;
    use tsolid::{Engine, Error, StateError};
    let seeds = state_seeds();
    let names: Vec<&str> = seeds.iter().map(|(n, _)| n.as_str()).collect();
    assert_eq!(
        names,
        [
            "duck_corners.tsolid",
            "duck_corners_cut_header.tsolid",
            "duck_corners_cut_payload.tsolid",
            "duck_corners_flipped.tsolid",
            "duck_full.tsolid"
        ]
    );
    let total: usize = seeds.iter().map(|(_, b)| b.len()).sum();
    assert!(total < 2_000_000, "state seeds hold {total} bytes");
    for (name, bytes) in &seeds {
        let raw = Engine::load_state(bytes.as_slice());
        match name.as_str() {
            "duck_corners.tsolid" | "duck_full.tsolid" => {
                let engine = raw.unwrap_or_else(|e| panic!("{name}: {e}"));
                let res = engine.resources();
                assert!(res.corners.is_some(), "{name}: no corners");
                let full = name.contains("full");
                assert_eq!(res.octree_index.is_some(), full, "{name}");
                assert_eq!(res.quality_report.is_some(), full, "{name}");
                assert_eq!(engine.world().len() > 1000, full, "{name}");
                assert_eq!(
                    state_oracle::check_state_input(bytes),
                    StateOutcome::Loaded { canonical: true },
                    "{name}"
                );
            }
            "duck_corners_cut_header.tsolid" => assert!(
                matches!(
                    raw,
                    Err(Error::State(StateError::Truncated {
                        expected: 40,
                        actual: 30
                    }))
                ),
                "{name}"
            ),
            "duck_corners_cut_payload.tsolid" => {
                assert!(
                    matches!(raw, Err(Error::State(StateError::Truncated { .. }))),
                    "{name}"
                );
                let resealed = state_oracle::reseal(bytes).expect("a full header");
                assert!(
                    matches!(
                        Engine::load_state(resealed.as_slice()),
                        Err(Error::State(StateError::Malformed { .. }))
                    ),
                    "{name}"
                );
            }
            "duck_corners_flipped.tsolid" => {
                assert!(
                    matches!(raw, Err(Error::State(StateError::ChecksumMismatch { .. }))),
                    "{name}"
                );
                state_oracle::check_state_input(bytes);
            }
            other => panic!("unexpected seed {other}"),
        }
    }
}

/// Seeded mutations of the state seeds (the small ones 9 times as often as the full run):
/// no panic, every error named, every accepted state a save/load fixpoint; the mutations
/// reach both outcomes.
#[test]
fn mutated_state_seeds_are_named_errors_or_fixpoints() {
    use state_oracle::StateOutcome;
    let seeds = state_seeds();
    let mut rng = Rng(0x5eed_0f57_a7e5_0001);
    let (mut rejected, mut loaded, mut canonical) = (0usize, 0usize, 0usize);
    let mut inconsistent = 0usize;
    for i in 0..STATE_MUTATIONS {
        let (_, seed) = if i % 10 == 9 {
            &seeds[seeds.len() - 1]
        } else {
            &seeds[rng.below(seeds.len() - 1)]
        };
        let mutated = mutate_state(seed, &mut rng);
        match state_oracle::check_state_input(&mutated) {
            StateOutcome::Rejected(message) => {
                rejected += 1;
                inconsistent += usize::from(message.contains(" is inconsistent at "));
            }
            StateOutcome::Loaded { canonical: c } => {
                loaded += 1;
                canonical += usize::from(c);
            }
        }
    }
    println!(
        "rejected {rejected} ({inconsistent} by the consistency checks), loaded {loaded} (canonical {canonical})"
    );
    assert_eq!(rejected + loaded, STATE_MUTATIONS);
    assert!(rejected >= STATE_MUTATIONS / 4, "only {rejected} rejected");
    // Most byte edits that decode are caught by `state::validate` (before it, 125 of the
    // 1,000 loaded); what still loads are edits of report numbers and in-range values.
    assert!(
        inconsistent >= STATE_MUTATIONS / 20,
        "only {inconsistent} inconsistent"
    );
    assert!(loaded >= 1, "none loaded");
}
