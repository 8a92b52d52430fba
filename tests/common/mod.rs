//! Shared test helpers: fixtures from tests/data, access checking, assertions.
#![allow(dead_code)] // Each test binary uses a different subset of the helpers.

pub mod formats;
#[allow(unused_imports)] // Only the input tests use the format writers.
pub use formats::*;

use std::path::PathBuf;

use tsolid::access::{changed, fingerprints};
use tsolid::{Ctx, Data, Engine, InputMesh, StageDesc, StageReport};

/// Path of a file under tests/data.
pub fn data_path(rel: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data")
        .join(rel)
}

/// Loads and validates a mesh from tests/data/meshes.
pub fn load(rel: &str) -> InputMesh {
    let path = data_path(&format!("meshes/{rel}"));
    let raw = tsolid::io::read_mesh(&path).unwrap_or_else(|e| panic!("{e}"));
    InputMesh::from_raw(raw)
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()))
        .0
}

/// Runs one stage body on the engine's data directly, recording it as a write of
/// `desc.writes`, and returns which data bits actually changed.
pub fn run_checked(engine: &mut Engine, desc: &StageDesc) -> Result<(Data, StageReport), String> {
    let config = engine.config().clone();
    engine.edit(desc.writes, |world, res| {
        let before = fingerprints(world, res);
        let mut ctx = Ctx::new(world, res, &config);
        let report = (desc.run)(&mut ctx).map_err(|e| e.to_string())?;
        let after = fingerprints(world, res);
        Ok((changed(&before, &after), report))
    })
}

/// `assert!(|a - b| <= eps)` with a message.
#[macro_export]
macro_rules! assert_near {
    ($a:expr, $b:expr) => {
        $crate::assert_near!($a, $b, 1e-12)
    };
    ($a:expr, $b:expr, $eps:expr) => {{
        let (a, b, eps): (f64, f64, f64) = ($a, $b, $eps);
        assert!(
            (a - b).abs() <= eps,
            "|{a} - {b}| = {} > {eps}",
            (a - b).abs()
        );
    }};
}

/// xorshift64*: a deterministic random source with no dependency (the fuzz smoke and the
/// crafted-state tests).
pub struct Rng(pub u64);

impl Rng {
    /// The next 64 random bits.
    pub fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_f491_4f6c_dd1d)
    }

    /// A number in `0..n` (0 when `n` is 0).
    pub fn below(&mut self, n: usize) -> usize {
        (self.next() % n.max(1) as u64) as usize
    }
}
