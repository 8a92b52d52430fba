//! Writes the seed corpus of the `state` fuzz target into `fuzz/seeds/state/`: real state
//! files of the duck (`tests/data/meshes/paper/duck_319.obj`) saved after corner selection
//! and after a full run with a coarse octree (ε = 0.05, max level 4) and short quality phases
//! (3 untangling rounds, 3 optimisation sweeps), plus truncated and bit-flipped variants of
//! the smaller one. (With `spline.enabled` the full-run state is 29 MB, too large for a seed;
//! with the default ε, 4 MB.) Run from the repository root:
//!
//! ```sh
//! cargo run --release --example state_seeds
//! ```
//!
//! The files are deterministic (same bytes on every run for a given format version), so
//! re-running after a format change shows the new seeds as a diff.

use std::path::Path;

use tsolid::{Config, Engine, InputMesh, StageId};

fn duck() -> Result<InputMesh, Box<dyn std::error::Error>> {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/meshes/paper/duck_319.obj");
    let raw = tsolid::io::read_mesh(&path)?;
    Ok(InputMesh::from_raw(raw)?.0)
}

fn state(until: Option<StageId>, config: &Config) -> Result<Vec<u8>, Box<dyn std::error::Error>> {
    let mut engine = Engine::new(duck()?, config.clone())?;
    match until {
        Some(stage) => engine.run_until(stage)?,
        None => engine.run()?,
    }
    let mut bytes = Vec::new();
    engine.save_state(&mut bytes)?;
    Ok(bytes)
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("fuzz/seeds/state");
    std::fs::create_dir_all(&dir)?;
    let mut short = Config::paper_defaults();
    short.set("untangle.max_rounds", "3")?;
    short.set("optimize.max_sweeps", "3")?;
    short.set("optimize.allow_inverted", "true")?;
    // A coarse octree keeps the files small (the default ε gives a 4 MB full-run state).
    short.set("refine.eps", "0.05")?;
    short.set("refine.max_level", "4")?;
    let corners = state(Some(StageId::SelectCorners), &short)?;
    let seeds = [
        ("duck_corners.tsolid", corners.clone()),
        ("duck_full.tsolid", state(None, &short)?),
        // Cut inside the header and inside the payload.
        ("duck_corners_cut_header.tsolid", corners[..30].to_vec()),
        (
            "duck_corners_cut_payload.tsolid",
            corners[..corners.len() * 2 / 3].to_vec(),
        ),
        ("duck_corners_flipped.tsolid", {
            let mut b = corners.clone();
            let at = b.len() / 2;
            b[at] ^= 0x40;
            b
        }),
    ];
    let mut total = 0;
    for (name, bytes) in &seeds {
        std::fs::write(dir.join(name), bytes)?;
        println!("{name}: {} bytes", bytes.len());
        total += bytes.len();
    }
    println!("total {total} bytes in {}", dir.display());
    Ok(())
}
