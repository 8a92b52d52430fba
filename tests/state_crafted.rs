//! Crafted state files: payload values edited structurally, the file resealed (payload length
//! and checksum recomputed), loaded, and — when the load accepts it — re-run from a stage
//! that reads the edited data, with the outputs `tsolid rerun` writes, under `catch_unwind`.
//! A panic anywhere is a finding; every finding class has a regression test below that
//! asserts the error variant and its numbers.
//!
//! The mutator knows the layout: `tsolid::state::payload_scalars` lists every number of a
//! payload (offset, kind, struct/field path), so an edit replaces one number by another of the
//! same width (an index ± 1, 0, the maximum, a flipped bit; a float by NaN, ±∞, 1e300, its
//! negation; an enum variant by its neighbour) and the rest of the file still decodes.

mod common;

#[path = "regressions/state_oracle.rs"]
mod state_oracle;

use std::collections::BTreeMap;
use std::panic::{self, AssertUnwindSafe};
use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Mutex, Once, OnceLock};
use std::time::Instant;

use common::Rng;
use tsolid::report::InputInfo;
use tsolid::state::codec::{Scalar, ScalarKind};
use tsolid::state::{self, HEADER_LEN};
use tsolid::{Config, Engine, Error, MeshReport, StageId, StateError};

/// A state to mutate: its header, payload and the numbers in the payload grouped by path.
struct Base {
    name: String,
    header: Vec<u8>,
    payload: Vec<u8>,
    scalars: Vec<Scalar>,
    /// Indices into `scalars` per (path, kind), in path order (deterministic).
    groups: Vec<Vec<usize>>,
    /// Re-runs start here or later (the T-spline stages are too slow to run after every
    /// edit of upstream data).
    min_from: StageId,
}

impl Base {
    fn new(name: &str, bytes: &[u8], min_from: StageId) -> Base {
        let engine = Engine::load_state(bytes).expect("base state loads");
        let (payload, scalars) = state::payload_scalars(&engine).expect("scalars");
        assert!(
            payload == bytes[HEADER_LEN..],
            "{name}: the traced payload differs from the file"
        );
        let mut by_path: BTreeMap<(String, String), Vec<usize>> = BTreeMap::new();
        for (i, s) in scalars.iter().enumerate() {
            if s.kind == ScalarKind::Tag {
                continue; // a changed option tag shifts the layout; never decodes
            }
            by_path
                .entry((s.path.clone(), format!("{:?}", s.kind)))
                .or_default()
                .push(i);
        }
        Base {
            name: name.to_string(),
            header: bytes[..HEADER_LEN].to_vec(),
            payload,
            scalars,
            groups: by_path.into_values().collect(),
            min_from,
        }
    }
}

fn read_uint(bytes: &[u8], at: usize, width: usize) -> u64 {
    let mut b = [0u8; 8];
    b[..width].copy_from_slice(&bytes[at..at + width]);
    u64::from_le_bytes(b)
}

fn write_uint(bytes: &mut [u8], at: usize, width: usize, v: u64) {
    bytes[at..at + width].copy_from_slice(&v.to_le_bytes()[..width]);
}

/// A new value for the number `s` (same width), and a label of the edit.
fn mutate_scalar(payload: &mut [u8], s: &Scalar, rng: &mut Rng) -> &'static str {
    let at = s.offset;
    match s.kind {
        ScalarKind::F64 => {
            let v = f64::from_bits(read_uint(payload, at, 8));
            let (label, new) = match rng.below(8) {
                0 => ("nan", f64::NAN),
                1 => ("+inf", f64::INFINITY),
                2 => ("-inf", f64::NEG_INFINITY),
                3 => ("1e300", 1e300),
                4 => ("negated", -v),
                5 => ("zero", 0.0),
                6 => ("times 1e6", v * 1e6),
                _ => ("plus 1", v + 1.0),
            };
            write_uint(payload, at, 8, new.to_bits());
            label
        }
        ScalarKind::F32 => {
            let v = f32::from_bits(read_uint(payload, at, 4) as u32);
            let (label, new) = match rng.below(3) {
                0 => ("nan", f32::NAN),
                1 => ("+inf", f32::INFINITY),
                _ => ("negated", -v),
            };
            write_uint(payload, at, 4, u64::from(new.to_bits()));
            label
        }
        ScalarKind::Bool => {
            payload[at] ^= 1;
            "flipped"
        }
        ScalarKind::Tag => "none",
        ScalarKind::Unsigned(_) | ScalarKind::Signed(_) | ScalarKind::Variant | ScalarKind::Len => {
            let width = s.kind.width().min(8);
            let max = if width == 8 {
                u64::MAX
            } else {
                (1u64 << (8 * width)) - 1
            };
            let v = read_uint(payload, at, width);
            let (label, new) = match rng.below(8) {
                0 => ("plus 1", v.wrapping_add(1)),
                1 => ("minus 1", v.wrapping_sub(1)),
                2 => ("zero", 0),
                3 => ("max", max),
                4 => ("bit flip", v ^ (1 << rng.below(8 * width))),
                5 => ("plus small", v.wrapping_add(2 + rng.below(64) as u64)),
                6 => ("doubled", v.wrapping_mul(2).wrapping_add(1)),
                _ => ("max - 1", max - 1),
            };
            write_uint(payload, at, width, new & max);
            label
        }
    }
}

/// The earliest stage that reads data stored under `path` (the stage after its producer):
/// a re-run from there uses the edited value instead of recomputing it. `None` for data only
/// the outputs read.
fn first_reader(path: &str) -> Option<StageId> {
    let resource = path.strip_prefix("resources.ResourcesRef.");
    let stage = match resource.map(|r| r.split('.').next().unwrap_or("")) {
        Some("input_mesh") => StageId::ScreenMesh,
        Some("surface_stats") => StageId::SelectCorners,
        Some("corners") => StageId::TraceCubeEdges,
        Some("cube_edge_paths") => StageId::PartitionPatches,
        Some("patches") => StageId::MapPatches,
        Some("surface_map" | "patch_map") => StageId::SubdivideOctree,
        Some("octree_index") => StageId::ProjectBoundary,
        Some("octree_report") => StageId::Pillow,
        Some("quality_mesh") => StageId::Smooth,
        Some("smooth_report") => StageId::OptimizeQuality,
        Some("quality_report") => StageId::BuildTspline,
        Some("tspline") => StageId::ExtractBezier,
        Some("extraction_stats" | "spline_fit") => StageId::CertifyJacobians,
        Some(_) => return None,
        None if path.starts_with("world") => StageId::ProjectBoundary,
        None if path.starts_with("config") || path.starts_with("revisions") => StageId::ScreenMesh,
        None => return None,
    };
    Some(stage)
}

/// The cheap quality phases every re-run uses (the tests are about robustness, not quality).
fn cheap(config: &Config) -> Config {
    let mut c = config.clone();
    c.untangle.max_rounds = c.untangle.max_rounds.min(2);
    c.optimize.max_sweeps = c.optimize.max_sweeps.min(2);
    c.optimize.allow_inverted = true;
    c.optimize.retries = 0;
    c
}

/// What `tsolid rerun --from FROM` does after the load: the re-run, then every output
/// (report, map files, T-mesh grid, spline outputs, the state). With `to`, only the stages
/// up to `to` run and no output is written (the later stages would be stale, which
/// `tsolid rerun` never leaves them): the edited data reaches its first readers at a
/// fraction of the cost.
fn rerun(engine: &mut Engine, from: Option<StageId>, to: Option<StageId>) -> Result<(), Error> {
    engine.set_config(cheap(engine.config()))?;
    match (from, to) {
        (Some(from), Some(to)) => return engine.run_span(from, to),
        (Some(from), None) => engine.run_from(from)?,
        (None, _) => {}
    }
    let info = engine.input_info().cloned().unwrap_or_else(|| InputInfo {
        file: String::new(),
        mesh_report: MeshReport::default(),
    });
    let report = tsolid::report::build(engine, &info);
    let _ = serde_json::to_string_pretty(&report);
    for (name, body) in tsolid::io::run_outputs(engine)?.files {
        body.write_to(&mut std::io::sink())
            .map_err(|source| Error::Write {
                path: name.into(),
                source,
            })?;
    }
    let mut bytes = Vec::new();
    engine.save_state(&mut bytes)?;
    Ok(())
}

/// Set while a crafted state runs (one at a time: `CAMPAIGN` serialises them); the panic
/// hook records the first panic of any thread (rayon workers included) in `CAUGHT` instead
/// of printing it.
static CAPTURING: AtomicBool = AtomicBool::new(false);
static CAUGHT: Mutex<Option<String>> = Mutex::new(None);
static CAMPAIGN: Mutex<()> = Mutex::new(());

fn install_hook() {
    static HOOK: Once = Once::new();
    HOOK.call_once(|| {
        let default = panic::take_hook();
        panic::set_hook(Box::new(move |info| {
            if !CAPTURING.load(Ordering::SeqCst) {
                return default(info);
            }
            let location = info
                .location()
                .map(|l| format!("{}:{}", l.file(), l.line()))
                .unwrap_or_default();
            let message = info
                .payload()
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| info.payload().downcast_ref::<String>().cloned())
                .unwrap_or_default();
            let mut caught = CAUGHT.lock().unwrap_or_else(|e| e.into_inner());
            caught.get_or_insert(format!("{location}: {message}"));
        }));
    });
}

/// Runs `f`, returning the first panic (location and message) if it panicked.
fn catch<T>(f: impl FnOnce() -> T) -> Result<T, String> {
    install_hook();
    *CAUGHT.lock().unwrap_or_else(|e| e.into_inner()) = None;
    CAPTURING.store(true, Ordering::SeqCst);
    let result = panic::catch_unwind(AssertUnwindSafe(f));
    CAPTURING.store(false, Ordering::SeqCst);
    let caught = CAUGHT.lock().unwrap_or_else(|e| e.into_inner()).take();
    result.map_err(|_| caught.unwrap_or_else(|| "panic".to_string()))
}

/// The outcome figures of a campaign.
#[derive(Debug, Default)]
struct Figures {
    tried: usize,
    accepted: usize,
    reruns: usize,
    /// Error of a re-run → (count, first mutation that gave it).
    rerun_errors: BTreeMap<String, (usize, String)>,
    /// Panic location → (count, first mutation that triggered it).
    panics: BTreeMap<String, (usize, String)>,
}

fn campaign(base: &Base, mutations: usize, seed: u64, figures: &mut Figures) {
    let mut rng = Rng(seed);
    for _ in 0..mutations {
        let mut payload = base.payload.clone();
        let mut edits = Vec::new();
        let mut from: Option<StageId> = None;
        let mut outputs_only = true;
        for _ in 0..1 + usize::from(rng.below(4) == 0) {
            let group = &base.groups[rng.below(base.groups.len())];
            // Lengths shift the layout and almost never decode: one edit in ten.
            let s = &base.scalars[group[rng.below(group.len())]];
            if s.kind == ScalarKind::Len && rng.below(10) != 0 {
                continue;
            }
            let label = mutate_scalar(&mut payload, s, &mut rng);
            edits.push(format!("{} @{} ({:?}) {label}", s.path, s.offset, s.kind));
            if let Some(stage) = first_reader(&s.path) {
                outputs_only = false;
                from = Some(from.map_or(stage, |f: StageId| f.min(stage)));
            }
        }
        if edits.is_empty() {
            continue;
        }
        // Re-run from the first reader or (one time in three) a later stage.
        let from = from.map(|f| {
            let f = f.max(base.min_from);
            let later = &StageId::ALL[f.index()..];
            if rng.below(3) == 0 {
                later[rng.below(later.len())]
            } else {
                f
            }
        });
        // One time in four the whole rest of the pipeline and the outputs, else three stages.
        let last = StageId::ALL.len() - 1;
        let to = match from {
            Some(f) if rng.below(4) != 0 => Some(StageId::ALL[(f.index() + 2).min(last)]),
            _ => None,
        };
        let mut bytes = base.header.clone();
        bytes.extend_from_slice(&payload);
        let bytes = state_oracle::reseal(&bytes).expect("full header");
        figures.tried += 1;
        let what = format!(
            "{}: {}; from {from:?} to {to:?}",
            base.name,
            edits.join(" + ")
        );
        let outcome = catch(|| {
            let mut engine = match Engine::load_state(bytes.as_slice()) {
                Ok(engine) => engine,
                Err(e) => return (false, Err(e)),
            };
            (true, rerun(&mut engine, from, to))
        });
        match outcome {
            Ok((loaded, result)) => {
                if loaded {
                    figures.accepted += 1;
                    if !outputs_only {
                        figures.reruns += 1;
                    }
                }
                if let (true, Err(e)) = (loaded, result) {
                    let mut text = e.to_string();
                    let mut source = std::error::Error::source(&e);
                    while let Some(s) = source {
                        text += &format!(": {s}");
                        source = s.source();
                    }
                    let key = format!("exit {}: {}", e.exit_code(), short(&text));
                    figures.rerun_errors.entry(key).or_insert((0, what)).0 += 1;
                }
            }
            Err(panic) => {
                figures.accepted += 1;
                let entry = figures.panics.entry(short(&panic)).or_insert((0, what));
                entry.0 += 1;
            }
        }
    }
}

fn short(s: &str) -> String {
    s.chars().take(160).collect()
}

fn seed(name: &str) -> Vec<u8> {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("fuzz/seeds/state")
        .join(name);
    std::fs::read(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// A coarse full run of the duck with the T-spline stages enabled (the seeds run without).
fn spline_state() -> &'static [u8] {
    static STATE: OnceLock<Vec<u8>> = OnceLock::new();
    STATE.get_or_init(|| {
        let mut c = Config::paper_defaults();
        c.refine.eps = 0.2;
        c.refine.max_level = 2;
        c.untangle.max_rounds = 2;
        c.optimize.max_sweeps = 2;
        c.optimize.allow_inverted = true;
        c.optimize.retries = 0;
        c.spline.enabled = true;
        let mut e = Engine::new(common::load("paper/duck_319.obj"), c).expect("valid config");
        e.run().expect("coarse duck runs");
        let mut bytes = Vec::new();
        e.save_state(&mut bytes).expect("saves");
        bytes
    })
}

fn report(figures: &Figures) -> String {
    let mut out = format!(
        "{} crafted states, {} loaded, {} re-runs, {} panic classes\n",
        figures.tried,
        figures.accepted,
        figures.reruns,
        figures.panics.len()
    );
    for (at, (n, first)) in &figures.panics {
        out += &format!("  PANIC ×{n} {at}\n      first: {first}\n");
    }
    for (e, (n, first)) in &figures.rerun_errors {
        out += &format!("  error ×{n} {e}\n      first: {first}\n");
    }
    out
}

#[test]
fn crafted_states_are_errors_or_rerun_without_panics() {
    let _serial = CAMPAIGN.lock().unwrap_or_else(|e| e.into_inner());
    let t = Instant::now();
    let corners = seed("duck_corners.tsolid");
    let full = seed("duck_full.tsolid");
    let bases = [
        (
            Base::new("duck_corners", &corners, StageId::ScreenMesh),
            150,
        ),
        (Base::new("duck_full", &full, StageId::ScreenMesh), 400),
        (
            Base::new("duck_spline", spline_state(), StageId::ExtractBezier),
            250,
        ),
    ];
    eprintln!("bases: {:.1} s", t.elapsed().as_secs_f64());
    // `TSOLID_CRAFTED_SCALE=k` runs k times as many mutations, `TSOLID_CRAFTED_SEED=s` other
    // ones (longer campaigns by hand).
    let env = |name: &str, default: u64| -> u64 {
        std::env::var(name)
            .ok()
            .and_then(|s| s.parse().ok())
            .unwrap_or(default)
    };
    let scale = env("TSOLID_CRAFTED_SCALE", 1) as usize;
    let seed0 = 0x5eed_0000 + env("TSOLID_CRAFTED_SEED", 0) * 16;
    let mut figures = Figures::default();
    for (i, (base, n)) in bases.iter().enumerate() {
        campaign(base, n * scale, seed0 + i as u64, &mut figures);
        eprintln!("{}: {:.1} s", base.name, t.elapsed().as_secs_f64());
    }
    let text = report(&figures);
    eprintln!("{text}");
    assert!(figures.panics.is_empty(), "{text}");
}

// ---------------------------------------------------------------------------------------
// Regression tests: one per panic class the campaign found before `state::validate` (the
// mutation that triggered it, then the named error it gives now).

/// `bytes` with the `nth` number of kind `kind` under `path` (exact) replaced by `value`,
/// resealed, loaded: the error (the load must fail).
fn crafted_error(bytes: &[u8], path: &str, kind: ScalarKind, nth: usize, value: u64) -> StateError {
    let engine = Engine::load_state(bytes).expect("base state loads");
    let (mut payload, scalars) = state::payload_scalars(&engine).expect("scalars");
    let s = scalars
        .iter()
        .filter(|s| s.path == path && s.kind == kind)
        .nth(nth)
        .unwrap_or_else(|| panic!("no number {nth} of kind {kind:?} at {path}"));
    write_uint(&mut payload, s.offset, kind.width(), value);
    let mut file = bytes[..HEADER_LEN].to_vec();
    file.extend_from_slice(&payload);
    let file = state_oracle::reseal(&file).expect("full header");
    match Engine::load_state(file.as_slice()) {
        Err(Error::State(e)) => {
            assert!(e.is_bad_file(), "{e}");
            assert_eq!(Error::State(e.clone()).exit_code(), 1, "{e}");
            e
        }
        Err(e) => panic!("not a state error: {e}"),
        Ok(_) => panic!("the crafted state {path}[{nth}] = {value} loads"),
    }
}

/// The value of the `nth` number of kind `kind` under `path`.
fn value_at(bytes: &[u8], path: &str, kind: ScalarKind, nth: usize) -> u64 {
    let engine = Engine::load_state(bytes).expect("base state loads");
    let (payload, scalars) = state::payload_scalars(&engine).expect("scalars");
    let s = scalars
        .iter()
        .filter(|s| s.path == path && s.kind == kind)
        .nth(nth)
        .expect("number present");
    read_uint(&payload, s.offset, kind.width())
}

fn inconsistent(e: &StateError) -> (&'static str, &'static str, u64, &str) {
    match e {
        StateError::Inconsistent {
            resource,
            field,
            index,
            message,
        } => (resource, field, *index, message.as_str()),
        other => panic!("expected Inconsistent, got {other:?}"),
    }
}

const RES: &str = "resources.ResourcesRef.";
const U32: ScalarKind = ScalarKind::Unsigned(4);

#[test]
fn input_mesh_triangle_index_out_of_range_is_inconsistent() {
    // Was: src/mesh/mod.rs:71 index out of bounds (screen_mesh).
    let path = format!("{RES}input_mesh.InputMesh.triangles");
    let e = crafted_error(&seed("duck_corners.tsolid"), &path, U32, 0, 0xffff_fffe);
    let (resource, field, _, message) = inconsistent(&e);
    assert_eq!((resource, field), ("input_mesh", "triangles"));
    assert!(message.contains("4294967294"), "{message}");
}

#[test]
fn input_mesh_topology_offsets_are_checked() {
    // Was: src/mesh/topology.rs:134 slice index starts at 1786 but ends at 1727
    // (select_corners), src/mapping/curves.rs:203 (trace_cube_edges).
    let bytes = seed("duck_corners.tsolid");
    for (field, nth) in [
        ("vertex_triangle_offsets", 100),
        ("vertex_neighbor_offsets", 7),
        ("vertex_neighbors", 40),
    ] {
        let path = format!("{RES}input_mesh.InputMesh.topology.MeshTopology.{field}");
        let old = value_at(&bytes, &path, U32, nth);
        let e = crafted_error(&bytes, &path, U32, nth, old + 5);
        let (resource, f, index, message) = inconsistent(&e);
        assert_eq!(resource, "input_mesh");
        assert_eq!(f, format!("topology.{field}"));
        assert_eq!(index, nth as u64, "{e}");
        assert!(
            message.starts_with(&format!(
                "Some({}) where the triangles give Some({old})",
                old + 5
            )),
            "{message}"
        );
    }
}

#[test]
fn corner_out_of_range_is_inconsistent() {
    // Was: src/mapping/curves.rs:419 index out of bounds: the len is 319 but the index is
    // 4294967295 (trace_cube_edges).
    let path = format!("{RES}corners.Corners.vertices");
    let e = crafted_error(&seed("duck_corners.tsolid"), &path, U32, 3, u32::MAX.into());
    assert_eq!(
        inconsistent(&e),
        (
            "corners",
            "corners",
            3,
            "4294967295 is out of range (there are 319)"
        )
    );
}

#[test]
fn curves_off_the_mesh_edges_are_inconsistent() {
    // Was: src/mapping/patches.rs:70 "invariant: consecutive curve vertices share an edge"
    // (partition_patches), src/mapping/curves.rs:600 (map_patches).
    let bytes = seed("duck_full.tsolid");
    let traced = format!("{RES}cube_edge_paths.CubeEdgePaths.traced.TracedCurves.curves");
    let second = value_at(&bytes, &traced, U32, 1);
    let replacement = if second > 100 {
        second - 100
    } else {
        second + 100
    };
    let e = crafted_error(&bytes, &traced, U32, 1, replacement);
    let (resource, field, index, message) = inconsistent(&e);
    assert_eq!((resource, field, index), ("cube_edge_paths", "curves", 0));
    let start = value_at(&bytes, &traced, U32, 0);
    assert_eq!(
        message,
        format!("curve 0: vertices {start} and {replacement} share no edge")
    );
    let layout = format!("{RES}patches.Patches.layout.PatchLayout.curves");
    let e = crafted_error(&bytes, &layout, U32, 5, 0xffff_fffe);
    let (resource, field, index, message) = inconsistent(&e);
    assert_eq!((resource, field, index), ("patches", "curves", 0));
    assert!(
        message.starts_with("4294967294 is out of range (there are "),
        "{message}"
    );
}

#[test]
fn working_mesh_triangles_out_of_range_are_inconsistent() {
    // Was: src/mapping/patches.rs:170 (partition_patches), src/mapping/harmonic.rs:74
    // (map_patches), src/resources/patch_map.rs:332 (subdivide_octree).
    let bytes = seed("duck_full.tsolid");
    for (resource, prefix) in [
        (
            "cube_edge_paths",
            "cube_edge_paths.CubeEdgePaths.traced.TracedCurves",
        ),
        ("patches", "patches.Patches.layout.PatchLayout"),
        ("patch_map", "patch_map.PatchMap"),
    ] {
        let path = format!("{RES}{prefix}.mesh.WorkingMesh.triangles");
        let e = crafted_error(&bytes, &path, U32, 30, u32::MAX.into());
        let (r, field, index, message) = inconsistent(&e);
        assert_eq!((r, field, index), (resource, "mesh.triangles", 10));
        assert!(
            message.starts_with("4294967295 is out of range (there are "),
            "{message}"
        );
    }
    // n_input_vertices = 2⁶⁴−1 (was: src/mapping/working.rs:78 range end index out of range).
    let path = format!("{RES}patches.Patches.layout.PatchLayout.mesh.WorkingMesh.n_input_vertices");
    let e = crafted_error(&bytes, &path, ScalarKind::Unsigned(8), 0, u64::MAX);
    let (r, field, _, message) = inconsistent(&e);
    assert_eq!((r, field), ("patches", "mesh.n_input_vertices"));
    assert!(
        message.starts_with("18446744073709551615 input vertices in a mesh of "),
        "{message}"
    );
}

#[test]
fn patch_map_curves_and_corners_out_of_range_are_inconsistent() {
    // Was: src/resources/patch_map.rs:280 and :347 index out of bounds (subdivide_octree).
    let bytes = seed("duck_full.tsolid");
    let path = format!("{RES}patch_map.PatchMap.corners");
    let e = crafted_error(&bytes, &path, U32, 2, 0xffff_fffe);
    assert_eq!(
        inconsistent(&e),
        (
            "patch_map",
            "corners",
            2,
            "4294967294 is out of range (there are 319)"
        )
    );
    let path = format!("{RES}patch_map.PatchMap.curves.CurveParams.vertices");
    let e = crafted_error(&bytes, &path, U32, 3, u32::MAX.into());
    let (r, field, index, message) = inconsistent(&e);
    assert_eq!((r, field, index), ("patch_map", "curves", 0));
    assert!(
        message.starts_with("4294967295 is out of range (there are "),
        "{message}"
    );
}

#[test]
fn octree_leaves_that_do_not_tile_the_cube_are_inconsistent() {
    // Was: src/octree/relocate.rs:88 "invariant: every node of a split cell is a T-mesh
    // node" (relocate_interior).
    let bytes = seed("duck_full.tsolid");
    let path = format!("{RES}octree_index.OctreeIndex.leaves.CellKey.level");
    let level = value_at(&bytes, &path, ScalarKind::Unsigned(1), 0);
    let e = crafted_error(&bytes, &path, ScalarKind::Unsigned(1), 0, level + 1);
    let (r, field, index, message) = inconsistent(&e);
    // Leaf 0 one level finer leaves a gap: the tiling through the leaves differs at leaf 1.
    assert_eq!((r, field, index), ("octree_index", "leaves", 1));
    assert!(message.contains("do not tile the unit cube"), "{message}");
    let e = crafted_error(&bytes, &path, ScalarKind::Unsigned(1), 0, 200);
    let (_, _, _, message) = inconsistent(&e);
    assert!(
        message.ends_with("at level 200 is outside the cube (at most level 20)"),
        "{message}"
    );
}

#[test]
fn quality_mesh_copy_out_of_range_is_inconsistent() {
    // Was: src/io/tmesh.rs:118 index out of bounds: the len is 333 but the index is
    // 4294967294 (the tmesh.vtu writer).
    let bytes = seed("duck_full.tsolid");
    let engine = Engine::load_state(bytes.as_slice()).expect("loads");
    let octree_nodes = engine
        .resources()
        .quality_mesh
        .as_ref()
        .expect("pillowed")
        .n_octree_nodes;
    let path = format!("{RES}quality_mesh.QualityMesh.copy_of");
    let e = crafted_error(&bytes, &path, U32, 4, 0xffff_fffe);
    assert_eq!(
        inconsistent(&e),
        (
            "quality_mesh",
            "copy_of",
            4,
            format!("4294967294 is out of range (there are {octree_nodes})").as_str()
        )
    );
}

#[test]
fn tspline_topology_not_built_from_its_placement_is_inconsistent() {
    // Was: src/tspline/extract.rs:622 (an IEN node past the node array) and :253 (a
    // conflicting face naming an element past the element array), extract_bezier.
    let bytes = spline_state();
    let topo = format!("{RES}tspline.TSplineModel.topology.TSplineTopology");
    let engine = Engine::load_state(bytes).expect("loads");
    let t = &engine
        .resources()
        .tspline
        .as_ref()
        .expect("spline built")
        .topology;
    let (nodes, ien) = (t.nodes.len(), t.ien.len());
    let path = format!("{topo}.ien.IenEntry.node");
    let e = crafted_error(bytes, &path, U32, 0, 0xffff_fffe);
    assert_eq!(
        inconsistent(&e),
        (
            "tspline",
            "topology",
            0,
            format!("ien ({ien} stored, {ien} built) is not the topology of its placement")
                .as_str()
        )
    );
    assert!(nodes > 0);
    let path = format!("{topo}.conflicts.FaceConflict.face.InteriorFace.elements");
    if t.conflicts.is_empty() {
        return;
    }
    let e = crafted_error(bytes, &path, U32, 0, 0xffff_fffe);
    let (r, field, _, message) = inconsistent(&e);
    assert_eq!((r, field), ("tspline", "topology"));
    assert!(message.starts_with("conflicts ("), "{message}");
}

#[test]
fn world_with_nan_positions_or_dead_references_is_inconsistent() {
    // Not a panic the campaign found (NaN positions give NaN outputs), but the rule: a
    // non-finite stored position or a reference to a missing entity is named on load.
    let bytes = seed("duck_full.tsolid");
    let e = crafted_error(
        &bytes,
        "world.PhysCoord.DVec3",
        ScalarKind::F64,
        7,
        f64::NAN.to_bits(),
    );
    let (r, field, _, message) = inconsistent(&e);
    assert_eq!((r, field), ("world", "PhysCoord"));
    assert!(message.contains("NaN"), "{message}");
}

#[test]
fn placement_with_more_octree_elements_than_elements_is_inconsistent() {
    // Was: "capacity overflow" in the first version of the placement check itself
    // (n_octree = 2⁶⁴−1 reserved before it was compared with the element count).
    let bytes = spline_state();
    let engine = Engine::load_state(bytes).expect("loads");
    let placement = &engine
        .resources()
        .tspline
        .as_ref()
        .expect("spline built")
        .topology
        .placement;
    let elements = placement.elements().len();
    let path =
        format!("{RES}tspline.TSplineModel.topology.TSplineTopology.placement.Placement.n_octree");
    let e = crafted_error(bytes, &path, ScalarKind::Unsigned(8), 0, u64::MAX);
    assert_eq!(
        inconsistent(&e),
        (
            "tspline",
            "topology.placement",
            0,
            format!("18446744073709551615 octree elements of {elements}").as_str()
        )
    );
}

#[test]
fn triangle_faces_that_are_not_the_curves_partition_are_inconsistent() {
    // Was: map_patches "sparse cholesky factorisation of patch 2 (54 unknowns) failed:
    // NonPositivePivot" (exit code 3, an internal error) after one triangle of the stored
    // partition was moved to another cube face.
    let bytes = seed("duck_full.tsolid");
    let engine = Engine::load_state(bytes.as_slice()).expect("loads");
    let faces = &engine
        .resources()
        .patches
        .as_ref()
        .expect("partitioned")
        .layout
        .triangle_face;
    let t = 40;
    let new = u64::from((faces[t] + 1) % 6);
    for (resource, path) in [
        (
            "patches",
            format!("{RES}patches.Patches.layout.PatchLayout.triangle_face"),
        ),
        (
            "patch_map",
            format!("{RES}patch_map.PatchMap.triangle_face"),
        ),
    ] {
        let e = crafted_error(&bytes, &path, ScalarKind::Unsigned(1), t, new);
        let (r, field, _, message) = inconsistent(&e);
        assert_eq!((r, field), (resource, "triangle_face"));
        assert!(
            message.contains(&format!("on faces {new} and "))
                || message.ends_with(&format!(" and {new}")),
            "{message}"
        );
    }
}

#[test]
fn patch_map_without_surface_map_is_inconsistent() {
    // Was: subdivide_octree "no surface map: the SURFACE_MAP resource is empty" (exit code 3)
    // after the stored surface-map kind was changed from "the patch map" to "absent".
    let path = format!("{RES}surface_map");
    let e = crafted_error(&seed("duck_full.tsolid"), &path, ScalarKind::Variant, 0, 0);
    assert_eq!(
        inconsistent(&e),
        (
            "surface_map",
            "surface_map",
            0,
            "absent, but a patch map is stored (map_patches writes both)"
        )
    );
}

#[test]
fn working_vertices_off_their_origin_are_inconsistent() {
    // Was: src/mapping/working.rs:109 "invariant: a working vertex lies in the closure of its
    // triangles' parent" (partition_patches) after a vertex's origin triangle + k, and
    // map_patches "sparse cholesky factorisation … NonPositivePivot" (exit code 3) after a
    // working position → 1e300.
    let bytes = seed("duck_full.tsolid");
    let mesh = "cube_edge_paths.CubeEdgePaths.traced.TracedCurves.mesh.WorkingMesh";
    let path = format!("{RES}{mesh}.origin.SurfacePoint.triangle");
    let v = 20;
    let old = value_at(&bytes, &path, U32, v);
    let e = crafted_error(&bytes, &path, U32, v, old + 7);
    let (r, field, index, message) = inconsistent(&e);
    assert_eq!(
        (r, field, index),
        ("cube_edge_paths", "mesh.positions", v as u64)
    );
    assert!(
        message.contains(&format!(
            " from its origin on input triangle {} (tolerance ",
            old + 7
        )),
        "{message}"
    );
    let path = format!("{RES}patches.Patches.layout.PatchLayout.mesh.WorkingMesh.positions.DVec3");
    let e = crafted_error(
        &bytes,
        &path,
        ScalarKind::F64,
        3 * v + 1,
        1e300f64.to_bits(),
    );
    let (r, field, index, message) = inconsistent(&e);
    assert_eq!((r, field, index), ("patches", "mesh.positions", v as u64));
    assert!(message.contains(", 1e300, "), "{message}");
    assert!(message.contains(" is inf from its origin"), "{message}");
}
