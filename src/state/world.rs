//! Reading the hecs world of a state file without trusting its numbers.
//!
//! The layout is hecs's column serialization (`hecs::serialize::column::serialize`, written by
//! [`super::payload`]): a sequence of archetypes, each a 4-tuple of the entity count (`u32`),
//! the component count (`u32`), the component ids, and the entity handles (`u64` each)
//! followed by one column per component. hecs's own reader reserves memory for the entity
//! count and spawns entities at the stored indices before anything checks them, so a flipped
//! count or index makes it allocate gigabytes (a count of 2³²−2 reserves 32 GiB; an index of
//! 2³²−1 grows the entity table to 4·10⁹ slots). This reader checks first:
//!
//! - an archetype of `n` entities needs `8n` bytes for its handles: `n` is rejected when
//!   fewer bytes remain, before any allocation;
//! - the component count is at most the registry's size, and a component is listed once;
//! - an entity index must be below [`max_entity_index`] (proportional to the payload size;
//!   hecs allocates a slot for every index up to the largest), its generation must be
//!   non-zero, and no entity appears twice;
//! - the columns are read into vectors that grow with the values actually read; the
//!   archetype's storage (entity count × component sizes) is allocated only after all of
//!   them decoded.

use std::collections::HashSet;

use hecs::{ColumnBatchBuilder, ColumnBatchType, Component, Entity, World};

use super::codec::{CodecError, Decoder};
use super::{ComponentId, REGISTERED_COMPONENTS};

/// The largest entity index accepted in a payload of `payload_len` bytes: one index per
/// payload byte, at least 2¹⁶. (hecs reuses freed indices, so the largest index of a saved
/// world is below the peak number of live entities; every live entity takes more than 8 bytes
/// of the file.)
pub fn max_entity_index(payload_len: usize) -> u64 {
    (payload_len as u64).max(1 << 16)
}

/// Moves a decoded column into the archetype's batch.
pub(super) type Fill = Box<dyn FnOnce(&mut ColumnBatchBuilder) -> Result<(), &'static str>>;

/// Reads one column of `n` components of type `T`. The column grows as its values are read
/// (serde's capped size hint), so memory follows the bytes actually present; the batch is
/// allocated only once every column of the archetype has been read.
pub(super) fn decode_column<T>(d: &mut Decoder<'_>, n: u32) -> Result<Fill, CodecError>
where
    T: Component + serde::de::DeserializeOwned,
{
    let mut column: Vec<T> = Vec::new();
    for _ in 0..n {
        column.push(d.value()?);
    }
    Ok(Box::new(move |batch: &mut ColumnBatchBuilder| {
        let mut writer = batch
            .writer::<T>()
            .expect("invariant: the batch type holds every listed component");
        for value in column {
            if writer.push(value).is_err() {
                return Err("column longer than the archetype");
            }
        }
        Ok(())
    }))
}

/// Reads the world from `d` (the payload of `payload_len` bytes).
pub(super) fn decode(d: &mut Decoder<'_>, payload_len: usize) -> Result<World, CodecError> {
    let archetypes = d.seq_len()?;
    let max_index = max_entity_index(payload_len);
    let mut world = World::new();
    let mut seen: HashSet<u32> = HashSet::new();
    let mut entities: Vec<Entity> = Vec::new();
    for archetype in 0..archetypes {
        let n = d.u32()?;
        let needed = u64::from(n) * 8;
        if needed > d.remaining() as u64 {
            return Err(d.err(format!(
                "archetype {archetype} claims {n} entities, which need {needed} bytes; {} remain",
                d.remaining()
            )));
        }
        let components = d.u32()?;
        if components as usize > REGISTERED_COMPONENTS.len() {
            return Err(d.err(format!(
                "archetype {archetype} claims {components} component types; {} are registered",
                REGISTERED_COMPONENTS.len()
            )));
        }
        let mut ids: Vec<ComponentId> = Vec::with_capacity(components as usize);
        let mut ty = ColumnBatchType::new();
        for _ in 0..components {
            let id: ComponentId = d.value()?;
            if ids.contains(&id) {
                return Err(d.err(format!(
                    "component {id:?} listed twice in archetype {archetype}"
                )));
            }
            super::add_component(id, &mut ty);
            ids.push(id);
        }
        entities.clear();
        entities.reserve(n as usize);
        for _ in 0..n {
            let bits = d.u64()?;
            let entity = Entity::from_bits(bits)
                .ok_or_else(|| d.err(format!("entity handle {bits:#x} has generation 0")))?;
            let index = entity.id();
            if u64::from(index) >= max_index {
                return Err(d.err(format!(
                    "entity index {index} is out of range (at most {} in a payload of {payload_len} bytes)",
                    max_index - 1
                )));
            }
            if !seen.insert(index) {
                return Err(d.err(format!("entity index {index} stored twice")));
            }
            entities.push(entity);
        }
        let mut fills = Vec::with_capacity(ids.len());
        for &id in &ids {
            fills.push(super::decode_column(id, d, n)?);
        }
        let mut batch = ty.into_batch(n);
        for fill in fills {
            fill(&mut batch).map_err(|e| d.err(format!("archetype {archetype}: {e}")))?;
        }
        let batch = batch
            .build()
            .map_err(|_| d.err(format!("archetype {archetype} incomplete")))?;
        world.spawn_column_batch_at(&entities, batch);
    }
    Ok(world)
}
