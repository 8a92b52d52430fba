//! Bounded, deterministic fuzz smoke test: the seed corpora of `fuzz/seeds/` (small closed
//! meshes in every format and encoding) and the committed crash inputs, then a fixed number
//! of seeded random mutations of each seed (byte flips, insertions, deletions, truncations,
//! splices, numbers replaced by extreme values), all through the fuzzing oracle: reader,
//! validation, `screen_mesh` for small valid meshes, and the invariants of what is accepted.
//! Runs in a few seconds; the real fuzzing is `fuzz/run_all.sh` (see FUZZING.md).

#[path = "regressions/oracle.rs"]
mod oracle;

use std::path::{Path, PathBuf};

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

/// xorshift64*: deterministic, no dependency.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_f491_4f6c_dd1d)
    }

    fn below(&mut self, n: usize) -> usize {
        (self.next() % n.max(1) as u64) as usize
    }
}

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
        let dir = root.join("fuzz/seeds").join(target);
        let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
            .expect("invariant: fuzz/seeds is committed")
            .map(|e| e.expect("invariant: readable directory entry").path())
            .collect();
        files.sort();
        for file in files {
            let bytes = std::fs::read(&file).expect("invariant: seed is readable");
            out.push((file, bytes));
        }
    }
    out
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
