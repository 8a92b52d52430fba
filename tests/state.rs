//! State files: round trips, re-runs from every stage after a load, corruption.

mod common;

use std::collections::BTreeMap;
use std::sync::OnceLock;

use proptest::prelude::*;
use tsolid::components::{NodeKey, PhysCoord};
use tsolid::report::InputInfo;
use tsolid::state::{self, HEADER_LEN};
use tsolid::{Config, Data, Engine, Error, MeshReport, StageId, StateError};

const DUCK: &str = "paper/duck_319.obj";

fn engine(mesh: &str, config: Config) -> Engine {
    let mut engine = Engine::new(common::load(mesh), config).unwrap();
    engine.set_input_info(InputInfo {
        file: mesh.to_string(),
        mesh_report: MeshReport::default(),
    });
    engine
}

/// The output files of a run, as `tsolid build` writes them; report.json without the
/// timing sections (`stages`, `total_seconds`).
fn outputs(engine: &Engine) -> BTreeMap<&'static str, Vec<u8>> {
    let mut out = BTreeMap::new();
    let res = engine.resources();
    let map = res.patch_map.as_ref().expect("map computed");
    out.insert(
        "patches.vtu",
        tsolid::mapping::output::patches_vtu(map).into_bytes(),
    );
    out.insert(
        "cube_map.obj",
        tsolid::mapping::output::cube_map_obj(map).into_bytes(),
    );
    out.insert(
        "tmesh.vtu",
        tsolid::io::tmesh::tmesh_grid(engine.world())
            .to_xml()
            .into_bytes(),
    );
    let mut report = tsolid::report::build(engine, engine.input_info().expect("input info set"));
    let obj = report.as_object_mut().expect("report is an object");
    obj.remove("stages");
    obj.remove("total_seconds");
    out.insert(
        "report.json",
        serde_json::to_string_pretty(&report).unwrap().into_bytes(),
    );
    out
}

fn save(engine: &Engine) -> Vec<u8> {
    let mut bytes = Vec::new();
    engine.save_state(&mut bytes).unwrap();
    bytes
}

/// The saved state of a full default run of the duck (shared by the corruption tests).
fn duck_state() -> &'static [u8] {
    static STATE: OnceLock<Vec<u8>> = OnceLock::new();
    STATE.get_or_init(|| {
        let mut e = engine(DUCK, test_config());
        e.run().unwrap();
        save(&e)
    })
}

fn assert_same_outputs(a: &Engine, b: &Engine, what: &str) {
    let (oa, ob) = (outputs(a), outputs(b));
    for (name, bytes) in &oa {
        assert!(
            ob[name] == *bytes,
            "{what}: {name} differs ({} vs {} bytes)",
            bytes.len(),
            ob[name].len()
        );
    }
}

/// (entities, component types) of every non-empty archetype, sorted.
fn archetype_shapes(world: &tsolid::hecs::World) -> Vec<(u32, usize)> {
    let mut shapes: Vec<(u32, usize)> = world
        .archetypes()
        .filter(|a| !a.is_empty())
        .map(|a| (a.len(), a.component_types().len()))
        .collect();
    shapes.sort_unstable();
    shapes
}

#[test]
fn round_trip_keeps_outputs_entities_and_staleness() {
    let mut original = engine("paper/bunny_4833.obj", test_config());
    original.run().unwrap();
    let bytes = save(&original);
    assert_eq!(&bytes[..8], b"TSOLIDST");
    let loaded = Engine::load_state(bytes.as_slice()).unwrap();
    assert_same_outputs(&original, &loaded, "bunny round trip");
    // Saving the loaded engine gives the same file (nothing lost or reordered).
    assert!(save(&loaded) == bytes, "re-saved state differs");
    assert_eq!(
        archetype_shapes(original.world()),
        archetype_shapes(loaded.world())
    );
    assert_eq!(loaded.revisions(), original.revisions());
    assert_eq!(loaded.config(), original.config());
    assert_eq!(loaded.diagnostics(), original.diagnostics());
    for stage in StageId::ALL {
        assert!(!loaded.is_stale(*stage), "{stage} stale after load");
        assert_eq!(loaded.profile().stats(*stage).runs, 0);
    }
    // The largest entity index is far below the loader's bound (one index per payload
    // byte): hecs reuses freed indices, so it stays below the peak live entity count.
    let max_index = loaded
        .world()
        .iter()
        .map(|e| e.entity().id())
        .max()
        .unwrap();
    let live = loaded.world().len();
    println!(
        "entities {live}, max index {max_index}, payload {} bytes",
        bytes.len() - HEADER_LEN
    );
    assert!(
        u64::from(max_index) * 8 < state::world::max_entity_index(bytes.len() - HEADER_LEN),
        "max entity index {max_index} of {live} entities, payload {} bytes",
        bytes.len() - HEADER_LEN
    );
    // Entity handles held by resources still name the same entities.
    let index = loaded.resources().octree_index.as_ref().unwrap();
    assert!(
        index.node_entities.len() > 5000,
        "{}",
        index.node_entities.len()
    );
    for (key, &e) in index.node_keys.iter().zip(&index.node_entities) {
        let node_key = loaded.world().get::<&NodeKey>(e).unwrap();
        assert_eq!(node_key.0, *key);
    }
    // The surface map is the patch map again (same Arc).
    let res = loaded.resources();
    let map = res.surface_map.as_ref().unwrap();
    let patch = res.patch_map.as_ref().unwrap();
    assert_eq!(
        std::sync::Arc::as_ptr(map) as *const u8,
        std::sync::Arc::as_ptr(patch) as *const u8
    );
}

#[test]
fn a_partial_run_resumes_where_it_stopped() {
    let mut partial = engine(DUCK, test_config());
    partial.run_until(StageId::MapPatches).unwrap();
    let mut loaded = Engine::load_state(save(&partial).as_slice()).unwrap();
    loaded.run_stale().unwrap();
    for stage in StageId::ALL {
        let expected = u32::from(*stage > StageId::MapPatches);
        assert_eq!(loaded.profile().stats(*stage).runs, expected, "{stage}");
    }
    let mut full = engine(DUCK, test_config());
    full.run().unwrap();
    assert_same_outputs(&full, &loaded, "resumed run");
}

/// The default config with a short optimiser run (these tests are about state, not quality).
fn test_config() -> Config {
    let mut config = Config::paper_defaults();
    config.optimize.max_sweeps = 4;
    config.optimize.allow_inverted = true;
    config.untangle.max_rounds = 3;
    config
}

/// What changes for a re-run from each stage: a config value of its section, or (for
/// stages without config) an embedder edit of data it reads.
enum Change {
    Set(&'static str, String),
    Edit(Data),
}

fn changes(saved: &Engine) -> Vec<(StageId, Change)> {
    let corners = saved.resources().corners.as_ref().unwrap().vertices;
    vec![
        (
            StageId::ScreenMesh,
            Change::Set("mesh.self_intersections", "warn".into()),
        ),
        (
            StageId::SelectCorners,
            Change::Set("corners.corners", format!("{corners:?}")),
        ),
        (
            StageId::TraceCubeEdges,
            Change::Set("curves.max_refinement_rounds", "9".into()),
        ),
        (
            StageId::PartitionPatches,
            Change::Edit(Data::CUBE_EDGE_PATHS),
        ),
        (StageId::MapPatches, Change::Edit(Data::PATCHES)),
        (
            StageId::SubdivideOctree,
            Change::Set("refine.eps", "0.01".into()),
        ),
        (StageId::ProjectBoundary, Change::Edit(Data::TMESH)),
        (StageId::RelocateInterior, Change::Edit(Data::NODE_PHYS)),
        (StageId::MeasureError, Change::Edit(Data::NODE_PHYS)),
        (StageId::Pillow, Change::Set("pillow.kappa", "0.3".into())),
        (StageId::Smooth, Change::Set("smooth.omega", "0.4".into())),
        (
            StageId::OptimizeQuality,
            Change::Set("untangle.max_rounds", "2".into()),
        ),
        // Off by default (spline.enabled): an edit of what each reads.
        (StageId::BuildTspline, Change::Edit(Data::PILLOW)),
        (StageId::ExtractBezier, Change::Edit(Data::TSPLINE)),
        (StageId::CertifyJacobians, Change::Edit(Data::BEZIER)),
    ]
}

#[test]
fn rerun_from_every_stage_after_load_matches_a_fresh_run() {
    let mut saved = engine(DUCK, test_config());
    saved.run().unwrap();
    let bytes = save(&saved);
    let changes = changes(&saved);
    assert_eq!(changes.len(), StageId::ALL.len(), "one change per stage");
    for (stage, change) in changes {
        let mut config = test_config();
        let mut loaded = Engine::load_state(bytes.as_slice()).unwrap();
        match &change {
            Change::Set(key, value) => {
                config.set(key, value).unwrap();
                loaded.set_config(config.clone()).unwrap();
                assert!(loaded.is_stale(stage), "{stage}: config change not seen");
            }
            Change::Edit(data) => loaded.edit(*data, |_, _| ()),
        }
        loaded.run_from(stage).unwrap();
        for s in StageId::ALL {
            let runs = loaded.profile().stats(*s).runs;
            if *s < stage {
                assert_eq!(runs, 0, "re-run from {stage}: {s} ran");
            } else if *s == stage {
                assert_eq!(runs, 1, "re-run from {stage}: it did not run");
            }
        }
        let mut fresh = engine(DUCK, config);
        fresh.run().unwrap();
        assert_same_outputs(&fresh, &loaded, &format!("re-run from {stage}"));
    }
}

#[test]
fn edit_then_run_stale_reruns_only_dependent_stages() {
    let mut e = engine(DUCK, test_config());
    e.run().unwrap();
    let mut loaded = Engine::load_state(save(&e).as_slice()).unwrap();
    let moved = loaded.edit(Data::NODE_PHYS, |world, _| {
        let mut query = world.query::<&mut PhysCoord>();
        let p = query.iter().next().expect("nodes exist");
        p.0.x += 1e-3;
        p.0
    });
    loaded.run_stale().unwrap();
    let runs: Vec<u32> = StageId::ALL
        .iter()
        .map(|s| loaded.profile().stats(*s).runs)
        .collect();
    // relocate_interior, measure_error and pillow read NODE_PHYS; smooth and optimize_quality
    // follow pillow; nothing before re-runs.
    // and the T-spline stages follow.
    assert_eq!(runs, [0, 0, 0, 0, 0, 0, 0, 1, 1, 1, 1, 1, 1, 1, 1]);
    assert!(moved.is_finite());
}

#[test]
fn unregistered_components_and_foreign_maps_cannot_be_saved() {
    let mut e = engine(DUCK, test_config());
    e.run_until(StageId::SelectCorners).unwrap();
    #[derive(Debug, Clone, Copy)]
    struct Unregistered;
    e.edit(Data::TMESH, |world, _| {
        world.spawn((NodeKey([0, 0, 0]), Unregistered));
    });
    let mut sink = Vec::new();
    match e.save_state(&mut sink) {
        Err(Error::State(StateError::UnregisteredComponent {
            entities,
            components,
            registered,
        })) => assert_eq!((entities, components, registered), (1, 2, 1)),
        other => panic!("expected UnregisteredComponent, got {other:?}"),
    }

    let mut e = engine(DUCK, test_config());
    let radial = tsolid::resources::RadialMap::new(
        glam::DVec3::ZERO,
        tsolid::resources::RadialShape::Ellipsoid {
            radii: glam::DVec3::ONE,
        },
        8,
    );
    e.edit(Data::SURFACE_MAP, |_, res| {
        res.surface_map = Some(std::sync::Arc::new(radial));
    });
    match e.save_state(&mut Vec::new()) {
        Err(Error::State(StateError::UnsavableSurfaceMap { map })) => {
            assert_eq!(map, "RadialMap")
        }
        other => panic!("expected UnsavableSurfaceMap, got {other:?}"),
    }
}

fn state_error(bytes: &[u8]) -> StateError {
    match Engine::load_state(bytes) {
        Err(Error::State(e)) => e,
        Err(other) => panic!("expected a state error, got {other}"),
        Ok(_) => panic!("corrupted state loaded"),
    }
}

/// Rewrites the header's length and checksum for `payload` (a crafted file that passes the
/// integrity checks).
fn reseal(payload: &[u8]) -> Vec<u8> {
    let mut out = duck_state()[..HEADER_LEN].to_vec();
    out[24..32].copy_from_slice(&(payload.len() as u64).to_le_bytes());
    let sum = state::checksum(&out[..32], payload);
    out[32..40].copy_from_slice(&sum.to_le_bytes());
    out.extend_from_slice(payload);
    out
}

#[test]
fn corrupted_files_give_named_errors() {
    let good = duck_state();
    let n = good.len() as u64;
    assert!(matches!(
        state_error(b"not a state file"),
        StateError::BadMagic { .. }
    ));
    assert_eq!(
        state_error(&good[..100]),
        StateError::Truncated {
            expected: n,
            actual: 100
        }
    );
    let mut longer = good.to_vec();
    longer.push(0);
    assert_eq!(
        state_error(&longer),
        StateError::TrailingBytes {
            expected: n,
            actual: n + 1
        }
    );
    let mut version = good.to_vec();
    version[8..12].copy_from_slice(&99u32.to_le_bytes());
    match state_error(&version) {
        StateError::UnsupportedVersion {
            found, supported, ..
        } => assert_eq!((found, supported), (99, state::FORMAT_VERSION)),
        other => panic!("{other:?}"),
    }
    let mut flipped = good.to_vec();
    let at = good.len() / 2;
    flipped[at] ^= 0x10;
    match state_error(&flipped) {
        StateError::ChecksumMismatch { expected, actual } => {
            assert_ne!(expected, actual);
            assert_eq!(expected, state::checksum(&good[..32], &good[HEADER_LEN..]));
        }
        other => panic!("{other:?}"),
    }
    // A payload cut short but resealed passes the integrity checks and fails to decode.
    match state_error(&reseal(&good[HEADER_LEN..good.len() - 1000])) {
        StateError::Malformed { part, offset, .. } => {
            assert_eq!(part, "world");
            assert!(offset > 0);
        }
        other => panic!("{other:?}"),
    }
    let e = Engine::load_state(&good[..10]).err().unwrap();
    assert_eq!(e.exit_code(), 1);
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn truncations_are_errors(cut in 0usize..1_000_000_000) {
        let good = duck_state();
        let cut = cut % good.len();
        let e = state_error(&good[..cut]);
        let named = matches!(e, StateError::Truncated { .. } | StateError::BadMagic { .. });
        prop_assert!(named, "{:?}", e);
    }

    #[test]
    fn bit_flips_are_errors(at in 0usize..1_000_000_000, bit in 0u8..8) {
        let good = duck_state();
        let mut bytes = good.to_vec();
        let at = at % bytes.len();
        bytes[at] ^= 1 << bit;
        let e = state_error(&bytes);
        let named = match at {
            0..=7 => matches!(e, StateError::BadMagic { .. }),
            8..=11 => matches!(e, StateError::UnsupportedVersion { .. }),
            24..=31 => matches!(e, StateError::Truncated { .. } | StateError::TrailingBytes { .. }),
            _ => matches!(e, StateError::ChecksumMismatch { .. }),
        };
        prop_assert!(named, "flip at {}: {:?}", at, e);
    }

    #[test]
    fn random_bytes_are_errors(bytes in proptest::collection::vec(any::<u8>(), 0..256), keep_header in any::<bool>()) {
        let mut input = if keep_header { duck_state()[..12].to_vec() } else { Vec::new() };
        input.extend_from_slice(&bytes);
        let _ = state_error(&input);
    }

    #[test]
    fn resealed_truncated_payloads_are_malformed(cut in 0usize..1_000_000_000) {
        let payload = &duck_state()[HEADER_LEN..];
        let cut = cut % payload.len();
        let e = state_error(&reseal(&payload[..cut]));
        let malformed = matches!(e, StateError::Malformed { .. });
        prop_assert!(malformed, "{:?}", e);
    }
}

/// A small real state file: the duck saved after `screen_mesh` (64 KB; the exhaustive
/// corruption tests below load it once per offset).
fn small_state() -> &'static [u8] {
    static STATE: OnceLock<Vec<u8>> = OnceLock::new();
    STATE.get_or_init(|| {
        let mut e = engine(DUCK, test_config());
        e.run_until(StageId::ScreenMesh).unwrap();
        save(&e)
    })
}

fn u64_at(bytes: &[u8], at: usize) -> u64 {
    u64::from_le_bytes(bytes[at..at + 8].try_into().unwrap())
}

/// Cutting the file at every offset gives `Truncated` with the exact byte counts: the header
/// length while the header is incomplete, the announced file length after.
#[test]
fn truncation_at_every_offset_is_truncated() {
    let good = small_state();
    let n = good.len() as u64;
    assert!(n > 50_000, "{n}");
    for cut in 0..good.len() {
        let expected = if cut < HEADER_LEN {
            HEADER_LEN as u64
        } else {
            n
        };
        let e = state_error(&good[..cut]);
        assert_eq!(
            e,
            StateError::Truncated {
                expected,
                actual: cut as u64
            },
            "cut at {cut}"
        );
    }
}

/// A payload cut short and resealed (length and checksum rewritten) fails in the decoder:
/// `Malformed`, in a part that never moves backwards as the cut moves on, at an offset not
/// past the cut. Every cut in the first 768 bytes (config, revisions, diagnostics, input
/// info), then every 97th, then every cut in the world.
#[test]
fn resealed_truncations_are_malformed_in_order() {
    let payload = &small_state()[HEADER_LEN..];
    let order = |part: &str| {
        state::PARTS
            .iter()
            .position(|p| *p == part)
            .unwrap_or_else(|| panic!("unknown part {part}"))
    };
    let mut last = 0;
    let mut parts_seen = std::collections::BTreeSet::new();
    // The last 8 bytes are the (empty) world's archetype count.
    let cuts = (0..768)
        .chain((768..payload.len() - 8).step_by(97))
        .chain(payload.len() - 8..payload.len());
    for cut in cuts {
        match state_error(&reseal(&payload[..cut])) {
            StateError::Malformed { part, offset, .. } => {
                let at = order(part);
                assert!(at >= last, "cut {cut}: {part} after part {last}");
                assert!(offset as usize <= cut, "cut {cut}: offset {offset}");
                last = at;
                parts_seen.insert(part);
            }
            other => panic!("cut {cut}: {other:?}"),
        }
    }
    // All six parts are reached (an empty world still ends the payload).
    assert_eq!(parts_seen.len(), 6, "{parts_seen:?}");
}

/// One bit flipped in every header byte (each bit in turn) and in every 89th payload byte:
/// the named error of the region, with its numbers.
#[test]
fn byte_flips_in_header_payload_and_checksum_are_named() {
    let good = small_state();
    let n = good.len() as u64;
    let sum = u64_at(good, 32);
    let header = (0..HEADER_LEN).flat_map(|at| (0..8).map(move |bit| (at, bit)));
    let body = (HEADER_LEN..good.len())
        .step_by(89)
        .chain([good.len() - 1])
        .map(|at| (at, at % 8));
    let mut cases = 0;
    for (at, bit) in header.chain(body) {
        let mut bytes = good.to_vec();
        bytes[at] ^= 1 << bit;
        let e = state_error(&bytes);
        let what = format!("flip bit {bit} of byte {at}: {e:?}");
        match at {
            0..=7 => assert_eq!(
                e,
                StateError::BadMagic {
                    found: bytes[..8].to_vec()
                },
                "{what}"
            ),
            8..=11 => match e {
                StateError::UnsupportedVersion {
                    found,
                    supported,
                    writer,
                    ..
                } => {
                    let flipped = u32::from_le_bytes(bytes[8..12].try_into().unwrap());
                    assert_eq!(
                        (found, supported),
                        (flipped, state::FORMAT_VERSION),
                        "{what}"
                    );
                    assert_eq!(writer, env!("CARGO_PKG_VERSION"), "{what}");
                }
                _ => panic!("{what}"),
            },
            24..=31 => {
                let expected = (HEADER_LEN as u64).saturating_add(u64_at(&bytes, 24));
                let want = if expected > n {
                    StateError::Truncated {
                        expected,
                        actual: n,
                    }
                } else {
                    StateError::TrailingBytes {
                        expected,
                        actual: n,
                    }
                };
                assert_eq!(e, want, "{what}");
            }
            32..=39 => assert_eq!(
                e,
                StateError::ChecksumMismatch {
                    expected: u64_at(&bytes, 32),
                    actual: sum
                },
                "{what}"
            ),
            // The crate version (12..24) and the payload are covered by the checksum.
            _ => match e {
                StateError::ChecksumMismatch { expected, actual } => {
                    assert_eq!(expected, sum, "{what}");
                    assert_ne!(actual, sum, "{what}");
                }
                _ => panic!("{what}"),
            },
        }
        cases += 1;
    }
    assert!(cases > 320 + 700, "{cases} cases");
}

/// Other format versions, with the header resealed or not, are `UnsupportedVersion` naming
/// both versions and the writer; other magics are `BadMagic` with the bytes found.
#[test]
fn wrong_versions_and_magics_are_named() {
    let good = small_state();
    let v = state::FORMAT_VERSION;
    for version in [0, 1, v - 1, v + 1, 0x0300_0000, u32::MAX] {
        let mut bytes = good.to_vec();
        bytes[8..12].copy_from_slice(&version.to_le_bytes());
        let resealed = {
            let mut b = bytes.clone();
            let sum = state::checksum(&b[..32], &b[HEADER_LEN..]);
            b[32..40].copy_from_slice(&sum.to_le_bytes());
            b
        };
        for input in [&bytes, &resealed] {
            let e = state_error(input);
            assert!(
                e.to_string().contains(&format!(
                    "format version {version} is not supported (this tsolid {} reads version {}",
                    env!("CARGO_PKG_VERSION"),
                    state::FORMAT_VERSION
                )),
                "{e}"
            );
            assert_eq!(
                e,
                StateError::UnsupportedVersion {
                    found: version,
                    supported: state::FORMAT_VERSION,
                    writer: env!("CARGO_PKG_VERSION").to_string(),
                    crate_version: env!("CARGO_PKG_VERSION"),
                }
            );
        }
    }
    // Only the first 12 bytes are needed to name the version; the writer is unknown then.
    let mut short = good[..12].to_vec();
    short[8..12].copy_from_slice(&(v + 1).to_le_bytes());
    match state_error(&short) {
        StateError::UnsupportedVersion { found, writer, .. } => {
            assert_eq!((found, writer.as_str()), (v + 1, "unknown"))
        }
        other => panic!("{other:?}"),
    }
    let obj = std::fs::read(common::data_path("meshes/paper/duck_319.obj")).unwrap();
    let mut wrong_case = good.to_vec();
    wrong_case[..8].copy_from_slice(b"tsolidst");
    let magics: [&[u8]; 5] = [
        b"TSOLIDSU rest",
        b"TSOL\x00",
        &obj,
        &wrong_case,
        b"\x89PNG\r\n\x1a\n....",
    ];
    for bytes in magics {
        let found = bytes[..bytes.len().min(8)].to_vec();
        assert_eq!(state_error(bytes), StateError::BadMagic { found });
    }
    // An empty file is a truncated header, not a wrong magic.
    assert_eq!(
        state_error(b""),
        StateError::Truncated {
            expected: HEADER_LEN as u64,
            actual: 0
        }
    );
}

/// A resealed state whose config decodes but is invalid (ε < 0) is `Malformed` in part
/// `config` (exit code 1, a bad file), not a config error of the user.
#[test]
fn resealed_invalid_config_is_malformed_config() {
    let good = small_state();
    let config = test_config();
    let encoded = state::codec::to_bytes(&config).unwrap();
    assert_eq!(&good[HEADER_LEN..HEADER_LEN + encoded.len()], &encoded[..]);
    let mut bad = config.clone();
    bad.refine.eps = -1e-3;
    let mut payload = state::codec::to_bytes(&bad).unwrap();
    payload.extend_from_slice(&good[HEADER_LEN + encoded.len()..]);
    let e = Engine::load_state(reseal(&payload).as_slice())
        .err()
        .unwrap();
    assert_eq!(e.exit_code(), 1);
    match e {
        Error::State(StateError::Malformed { part, message, .. }) => {
            assert_eq!(part, "config");
            assert!(message.contains("refine.eps"), "{message}");
        }
        other => panic!("{other:?}"),
    }
}
