//! Gather and scatter of per-node position columns between the world and the dense arrays
//! of the quality kernels (architecture.md "dense arrays"): one read of the predecessor's
//! column, one write of the stage's own.

use glam::DVec3;
use hecs::{Component, Entity, World};

use crate::error::StageError;

/// The positions of `nodes` (in order) from component `T`.
pub fn gather<T: Component>(
    world: &World,
    nodes: &[Entity],
    get: impl Fn(&T) -> DVec3,
) -> Result<Vec<DVec3>, StageError> {
    nodes
        .iter()
        .map(|&e| {
            world
                .get::<&T>(e)
                .map(|c| get(&c))
                .map_err(|_| StageError::Missing {
                    what: std::any::type_name::<T>(),
                })
        })
        .collect()
}

/// Writes `positions` to `nodes` (in order) as component `T` (added or replaced).
pub fn scatter<T: Component>(
    world: &mut World,
    nodes: &[Entity],
    positions: &[DVec3],
    make: impl Fn(DVec3) -> T,
) -> Result<(), StageError> {
    for (&e, &p) in nodes.iter().zip(positions) {
        world
            .insert_one(e, make(p))
            .map_err(|_| StageError::Missing {
                what: "node entity",
            })?;
    }
    Ok(())
}
