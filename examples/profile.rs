//! Load a mesh, run the pipeline, print the per-stage profile.
//!
//! `cargo run --release --example profile -- MESH [THREADS]`
//! (default: the paper-sized bunny in tests/data). Copy this into your own tool to see how
//! tsolid spends its time on your meshes.

use std::path::PathBuf;

use anyhow::Context as _;
use tsolid::{Config, Engine, InputMesh};

fn main() -> anyhow::Result<()> {
    let mut args = std::env::args().skip(1);
    let path = args.next().map(PathBuf::from).unwrap_or_else(|| {
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/data/meshes/paper/bunny_4833.obj")
    });
    let threads: usize = match args.next() {
        Some(t) => t.parse().context("THREADS must be a number")?,
        None => std::thread::available_parallelism().map_or(1, |n| n.get()),
    };
    let raw = tsolid::io::read_mesh(&path)?;
    let (mesh, _) = InputMesh::from_raw(raw)?;
    let mut engine = Engine::new(mesh, Config::paper_defaults())?
        .with_thread_pool(tsolid::par::thread_pool(threads)?);
    engine.run()?;
    println!("{} ({threads} threads)", path.display());
    println!("{}", engine.profile());
    Ok(())
}
