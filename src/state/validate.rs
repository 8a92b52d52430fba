//! Consistency checks of a decoded state, run by [`super::from_bytes`] before the engine is
//! built: a state file whose payload was edited and resealed (checksum recomputed) decodes,
//! but its resources may contradict each other. Every check returns
//! [`StateError::Inconsistent`] naming the resource, the field, the element index and the
//! offending numbers, so that `tsolid rerun` on a crafted file is a named error (exit code 1)
//! instead of a panic in a later stage.
//!
//! What is checked (each resource only when present):
//!
//! - `input_mesh`: the stored positions and triangles pass the input validation
//!   ([`InputMesh::from_raw`]: indices in range, finite coordinates, closed oriented genus-0
//!   manifold) and give back exactly the stored mesh (topology and bounding box included);
//! - `corners`: 8 distinct input vertices;
//! - the working meshes of `cube_edge_paths`, `patches` and `patch_map`: finite positions,
//!   triangles in range forming a closed oriented manifold whose topology is the stored one,
//!   parents and vertex origins on input triangles; their 12 curves: vertices in range, from
//!   the edge's first corner to its second, consecutive vertices joined by a mesh edge;
//! - `patches`: one cube face (< 6) per triangle forming the partition the curves cut (the
//!   triangles of an edge of curve k on the two faces of cube edge k, of any other edge on one
//!   face), the curve masks recomputed;
//! - `patch_map`: cube positions finite in \[0,1\]³, curve parameters, the 6 face patches
//!   (indices, uv, the point-location grid rebuilt and compared), the input triangles, and its
//!   samples and fingerprint recomputed, its faces the partition of its curves; with a patch
//!   map the surface map must be present (it is the patch map: `map_patches` writes both);
//! - `octree_index`: the leaves tile the unit cube and are strongly balanced; the nodes,
//!   faces and edges are those of the T-mesh built from the leaves; the entity lists are as
//!   long as their keys, the entities are alive and carry those keys;
//! - `quality_mesh`: node entities alive, hex, hanging-node and copy indices in range, one
//!   level and chart per element and node, finite chart numbers;
//! - `tspline`: control indices and IEN node indices in range;
//! - the world: every entity a component refers to is alive; positions and knot intervals
//!   are finite.
//!
//! Not checked: the numbers of the reports (they are only printed), and whether values that
//! are in range are the ones the stages would compute (e.g. a moved node position, a changed
//! harmonic uv inside the square): those give other outputs, not panics.

use std::collections::HashSet;

use glam::{DVec2, DVec3};
use hecs::{Entity, World};

use super::StateError;
use crate::components::{
    ControlPoint, EdgeCell, EdgeNodes, ElementHanging, ElementNodes, FaceCell, FaceElements,
    FaceHanging, FaceNodes, HangingOn, KnotInterval, NodeKey, OctreeCell, ParamCoord, PhysCoord,
    PillowCopy, PillowHex, PillowPos, SmoothPos, MAX_LEVEL,
};
use crate::io::RawMesh;
use crate::mapping::locate::TriangleGrid;
use crate::mapping::WorkingMesh;
use crate::math::cube::{CubeFace, EDGES};
use crate::mesh::{InputMesh, MeshTopology};
use crate::octree::topology::Topology;
use crate::octree::tree::Octree;
use crate::octree::CellKey;
use crate::resources::{OctreeIndex, PatchMap, QualityMesh, Resources, TSplineModel};
use crate::tspline::TSplineTopology;

fn bad(
    resource: &'static str,
    field: &'static str,
    index: usize,
    message: impl Into<String>,
) -> StateError {
    StateError::Inconsistent {
        resource,
        field,
        index: index as u64,
        message: message.into(),
    }
}

type Check = Result<(), StateError>;

/// A point in scientific notation (1e300 prints as `1e300`, not 301 digits).
fn p3(p: DVec3) -> String {
    format!("({:e}, {:e}, {:e})", p.x, p.y, p.z)
}

/// Every check of the module docs, in pipeline order.
pub(super) fn check(res: &Resources, world: &World) -> Check {
    let input = &res.input_mesh;
    input_mesh(input)?;
    if let Some(c) = &res.corners {
        corners("corners", &c.vertices, input.n_vertices())?;
    }
    if let Some(p) = &res.cube_edge_paths {
        let r = "cube_edge_paths";
        let mesh = &p.traced.mesh;
        working_mesh(r, mesh, input)?;
        curves(
            r,
            &p.traced.curves,
            mesh,
            res.corners.as_ref().map(|c| c.vertices),
        )?;
        finite(r, "lengths", p.lengths.iter().copied())?;
    }
    if let Some(p) = &res.patches {
        let r = "patches";
        let l = &p.layout;
        working_mesh(r, &l.mesh, input)?;
        curves(
            r,
            &l.curves,
            &l.mesh,
            res.corners.as_ref().map(|c| c.vertices),
        )?;
        triangle_faces(r, &l.triangle_face, l.mesh.n_triangles())?;
        partition(r, &l.triangle_face, &l.mesh, &l.curves)?;
        let mask = crate::mapping::patches::curve_masks(l.mesh.n_vertices(), &l.curves);
        if l.curve_mask != mask {
            let i = first_difference(&l.curve_mask, &mask);
            return Err(bad(
                r,
                "curve_mask",
                i,
                format!(
                    "{} masks for {} vertices, mask {:?} where the curves give {:?}",
                    l.curve_mask.len(),
                    mask.len(),
                    l.curve_mask.get(i),
                    mask.get(i)
                ),
            ));
        }
    }
    if let Some(map) = &res.patch_map {
        patch_map(map, input)?;
        if res.surface_map.is_none() {
            return Err(bad(
                "surface_map",
                "surface_map",
                0,
                "absent, but a patch map is stored (map_patches writes both)",
            ));
        }
    }
    if let Some(index) = &res.octree_index {
        octree_index(index, world)?;
    }
    if let Some(qm) = &res.quality_mesh {
        quality_mesh(qm, world)?;
    }
    if let Some(t) = &res.tspline {
        tspline(t, res.quality_mesh.as_ref())?;
    }
    if let Some(fit) = &res.spline_fit {
        let n = res.tspline.as_ref().map_or(0, |t| t.topology.nodes.len());
        same_len("spline_fit", "control", fit.control.len(), n)?;
        finite3("spline_fit", "control", &fit.control)?;
    }
    world_refs(world)
}

fn first_difference<T: PartialEq>(a: &[T], b: &[T]) -> usize {
    a.iter()
        .zip(b)
        .position(|(x, y)| x != y)
        .unwrap_or(a.len().min(b.len()))
}

fn finite(r: &'static str, field: &'static str, values: impl Iterator<Item = f64>) -> Check {
    for (i, v) in values.enumerate() {
        if !v.is_finite() {
            return Err(bad(r, field, i, format!("{v} is not finite")));
        }
    }
    Ok(())
}

fn finite3(r: &'static str, field: &'static str, values: &[DVec3]) -> Check {
    for (i, p) in values.iter().enumerate() {
        if !p.is_finite() {
            return Err(bad(r, field, i, format!("{} is not finite", p3(*p))));
        }
    }
    Ok(())
}

fn below(r: &'static str, field: &'static str, index: usize, value: u64, limit: usize) -> Check {
    if value >= limit as u64 {
        return Err(bad(
            r,
            field,
            index,
            format!("{value} is out of range (there are {limit})"),
        ));
    }
    Ok(())
}

fn same_len(r: &'static str, field: &'static str, len: usize, expected: usize) -> Check {
    if len != expected {
        return Err(bad(
            r,
            field,
            len.min(expected),
            format!("{len} entries, expected {expected}"),
        ));
    }
    Ok(())
}

fn input_mesh(mesh: &InputMesh) -> Check {
    let r = "input_mesh";
    let raw = RawMesh {
        positions: mesh.positions.clone(),
        triangles: mesh.triangles.iter().map(|t| t.map(u64::from)).collect(),
    };
    let (valid, _) = InputMesh::from_raw(raw).map_err(|e| bad(r, "triangles", 0, e.to_string()))?;
    if valid.positions != mesh.positions {
        let i = first_difference(&valid.positions, &mesh.positions);
        return Err(bad(
            r,
            "positions",
            i,
            "the input validation changes the positions (duplicate vertices)",
        ));
    }
    if valid.triangles != mesh.triangles {
        let i = first_difference(&valid.triangles, &mesh.triangles);
        return Err(bad(
            r,
            "triangles",
            i,
            "the input validation changes the triangles",
        ));
    }
    topology(r, &mesh.topology, &valid.topology)?;
    if valid.bbox != mesh.bbox {
        return Err(bad(
            r,
            "bbox",
            0,
            format!("{:?}, the vertices give {:?}", mesh.bbox, valid.bbox),
        ));
    }
    Ok(())
}

/// `stored` against `built`: the first differing entry, or the lengths.
fn same<T: PartialEq + std::fmt::Debug>(
    r: &'static str,
    field: &'static str,
    stored: &[T],
    built: &[T],
) -> Check {
    if stored != built {
        let i = first_difference(stored, built);
        return Err(bad(
            r,
            field,
            i,
            format!(
                "{:?} where the triangles give {:?} ({} vs {} entries)",
                stored.get(i),
                built.get(i),
                stored.len(),
                built.len()
            ),
        ));
    }
    Ok(())
}

/// The stored topology against the one built from the triangles.
fn topology(r: &'static str, stored: &MeshTopology, built: &MeshTopology) -> Check {
    same(
        r,
        "topology.vertex_triangle_offsets",
        &stored.vertex_triangle_offsets,
        &built.vertex_triangle_offsets,
    )?;
    same(
        r,
        "topology.vertex_triangles",
        &stored.vertex_triangles,
        &built.vertex_triangles,
    )?;
    same(
        r,
        "topology.vertex_neighbor_offsets",
        &stored.vertex_neighbor_offsets,
        &built.vertex_neighbor_offsets,
    )?;
    same(
        r,
        "topology.vertex_neighbors",
        &stored.vertex_neighbors,
        &built.vertex_neighbors,
    )?;
    same(
        r,
        "topology.vertex_neighbor_edges",
        &stored.vertex_neighbor_edges,
        &built.vertex_neighbor_edges,
    )?;
    same(r, "topology.edges", &stored.edges, &built.edges)?;
    same(
        r,
        "topology.edge_triangles",
        &stored.edge_triangles,
        &built.edge_triangles,
    )?;
    same(
        r,
        "topology.triangle_edges",
        &stored.triangle_edges,
        &built.triangle_edges,
    )
}

fn corners(r: &'static str, vertices: &[u32; 8], n_vertices: usize) -> Check {
    for (i, &v) in vertices.iter().enumerate() {
        below(r, "corners", i, u64::from(v), n_vertices)?;
        if let Some(j) = vertices[..i].iter().position(|&w| w == v) {
            return Err(bad(
                r,
                "corners",
                i,
                format!("vertex {v} is also corner {j}"),
            ));
        }
    }
    Ok(())
}

/// Triangles in range forming a closed, consistently oriented manifold that uses every
/// vertex (the precondition of [`MeshTopology::build`]).
fn closed_manifold(r: &'static str, n_vertices: usize, triangles: &[[u32; 3]]) -> Check {
    let mut half: Vec<(u32, u32, usize)> = Vec::with_capacity(triangles.len() * 3);
    let mut used = vec![false; n_vertices];
    for (t, tri) in triangles.iter().enumerate() {
        for k in 0..3 {
            below(r, "mesh.triangles", t, u64::from(tri[k]), n_vertices)?;
            used[tri[k] as usize] = true;
            let (a, b) = (tri[k], tri[(k + 1) % 3]);
            if a == b {
                return Err(bad(
                    r,
                    "mesh.triangles",
                    t,
                    format!("{tri:?} repeats vertex {a}"),
                ));
            }
            half.push((a, b, t));
        }
    }
    if let Some(v) = used.iter().position(|u| !u) {
        return Err(bad(
            r,
            "mesh.positions",
            v,
            format!("vertex {v} is in no triangle"),
        ));
    }
    half.sort_unstable();
    for w in half.windows(2) {
        if (w[0].0, w[0].1) == (w[1].0, w[1].1) {
            return Err(bad(
                r,
                "mesh.triangles",
                w[1].2,
                format!(
                    "edge {}→{} is in triangles {} and {} in the same direction",
                    w[0].0, w[0].1, w[0].2, w[1].2
                ),
            ));
        }
    }
    for &(a, b, t) in &half {
        if half.binary_search_by(|h| (h.0, h.1).cmp(&(b, a))).is_err() {
            return Err(bad(
                r,
                "mesh.triangles",
                t,
                format!("edge {a}→{b} has no opposite (the mesh is not closed)"),
            ));
        }
    }
    Ok(())
}

fn working_mesh(r: &'static str, mesh: &WorkingMesh, input: &InputMesh) -> Check {
    let n = mesh.n_vertices();
    finite3(r, "mesh.positions", &mesh.positions)?;
    if !mesh.offset.is_finite() {
        return Err(bad(
            r,
            "mesh.offset",
            0,
            format!("{} is not finite", p3(mesh.offset)),
        ));
    }
    if mesh.n_input_vertices > n || mesh.n_input_vertices != input.n_vertices() {
        return Err(bad(
            r,
            "mesh.n_input_vertices",
            0,
            format!(
                "{} input vertices in a mesh of {n} vertices; the input has {}",
                mesh.n_input_vertices,
                input.n_vertices()
            ),
        ));
    }
    closed_manifold(r, n, &mesh.triangles)?;
    topology(r, &mesh.topology, &MeshTopology::build(n, &mesh.triangles))?;
    same_len(r, "mesh.parent", mesh.parent.len(), mesh.n_triangles())?;
    for (t, &p) in mesh.parent.iter().enumerate() {
        below(r, "mesh.parent", t, u64::from(p), input.n_triangles())?;
    }
    same_len(r, "mesh.origin", mesh.origin.len(), n)?;
    // A working vertex is the point of the input surface its origin names (to rounding).
    let tolerance = 1e-9 * (input.diagonal() + mesh.offset.length());
    for (v, o) in mesh.origin.iter().enumerate() {
        below(
            r,
            "mesh.origin",
            v,
            u64::from(o.triangle),
            input.n_triangles(),
        )?;
        if o.bary.iter().any(|b| !b.is_finite()) {
            return Err(bad(
                r,
                "mesh.origin",
                v,
                format!("barycentric {:?} is not finite", o.bary),
            ));
        }
        let tri = input.triangles[o.triangle as usize];
        let on_surface: DVec3 = (0..3)
            .map(|k| input.positions[tri[k] as usize] * o.bary[k])
            .sum::<DVec3>()
            - mesh.offset;
        let off = (mesh.positions[v] - on_surface).length();
        if off.is_nan() || off > tolerance {
            return Err(bad(
                r,
                "mesh.positions",
                v,
                format!(
                    "{} is {off:e} from its origin on input triangle {} (tolerance {tolerance:e})",
                    p3(mesh.positions[v]),
                    o.triangle
                ),
            ));
        }
    }
    // Every vertex of a triangle lies in the closure of the triangle's parent (what
    // `WorkingMesh::bary_in` relies on).
    for (t, (tri, &p)) in mesh.triangles.iter().zip(&mesh.parent).enumerate() {
        let parent = input.triangles[p as usize];
        for &v in tri {
            let o = mesh.origin[v as usize];
            let src = input.triangles[o.triangle as usize];
            let outside = (0..3).find(|&k| o.bary[k] != 0.0 && !parent.contains(&src[k]));
            if let Some(k) = outside {
                return Err(bad(
                    r,
                    "mesh.origin",
                    v as usize,
                    format!("vertex {v} of triangle {t} depends on input vertex {} (origin triangle {}), which is not a corner of the parent {p} {parent:?}", src[k], o.triangle),
                ));
            }
        }
    }
    Ok(())
}

fn curves(
    r: &'static str,
    curves: &[Vec<u32>],
    mesh: &WorkingMesh,
    corners: Option<[u32; 8]>,
) -> Check {
    same_len(r, "curves", curves.len(), 12)?;
    for (k, curve) in curves.iter().enumerate() {
        if curve.len() < 2 {
            return Err(bad(
                r,
                "curves",
                k,
                format!("curve {k} has {} vertices", curve.len()),
            ));
        }
        for &v in curve {
            below(r, "curves", k, u64::from(v), mesh.n_vertices())?;
        }
        if let Some(c) = corners {
            let [a, b] = EDGES[k];
            let ends = (curve[0], curve[curve.len() - 1]);
            if ends != (c[a as usize], c[b as usize]) {
                return Err(bad(
                    r,
                    "curves",
                    k,
                    format!(
                        "curve {k} runs {}→{}, the corners are {}→{}",
                        ends.0, ends.1, c[a as usize], c[b as usize]
                    ),
                ));
            }
        }
        for w in curve.windows(2) {
            if mesh.topology.edge_between(w[0], w[1]).is_none() {
                return Err(bad(
                    r,
                    "curves",
                    k,
                    format!("curve {k}: vertices {} and {} share no edge", w[0], w[1]),
                ));
            }
        }
    }
    Ok(())
}

fn triangle_faces(r: &'static str, faces: &[u8], n_triangles: usize) -> Check {
    same_len(r, "triangle_face", faces.len(), n_triangles)?;
    for (t, &f) in faces.iter().enumerate() {
        below(r, "triangle_face", t, u64::from(f), 6)?;
    }
    Ok(())
}

/// The cube faces of the triangles are the partition the curves cut: the two triangles of
/// an edge of curve k lie on the two cube faces of cube edge k, the two triangles of any
/// other edge on one face. (Run after [`triangle_faces`] and [`curves`].)
fn partition(r: &'static str, faces: &[u8], mesh: &WorkingMesh, curves: &[Vec<u32>]) -> Check {
    let mut edge_curve: Vec<Option<usize>> = vec![None; mesh.topology.n_edges()];
    for (k, curve) in curves.iter().enumerate() {
        for w in curve.windows(2) {
            if let Some(e) = mesh.topology.edge_between(w[0], w[1]) {
                edge_curve[e as usize] = Some(k);
            }
        }
    }
    let mut cube_edge_faces = [[usize::MAX; 2]; 12];
    for f in CubeFace::ALL {
        for (e, _) in f.edges() {
            let slot = &mut cube_edge_faces[usize::from(e)];
            let i = usize::from(slot[0] != usize::MAX);
            slot[i] = f.index();
        }
    }
    for (e, (&[t0, t1], curve)) in mesh
        .topology
        .edge_triangles
        .iter()
        .zip(&edge_curve)
        .enumerate()
    {
        let (f0, f1) = (
            usize::from(faces[t0 as usize]),
            usize::from(faces[t1 as usize]),
        );
        let ok = match curve {
            Some(k) => {
                let [a, b] = cube_edge_faces[*k];
                (f0, f1) == (a, b) || (f0, f1) == (b, a)
            }
            None => f0 == f1,
        };
        if !ok {
            let [a, b] = mesh.topology.edges[e];
            let expected = match curve {
                Some(k) => format!("on curve {k}, between faces {:?}", cube_edge_faces[*k]),
                None => "on no curve, inside one face".to_string(),
            };
            return Err(bad(
                r,
                "triangle_face",
                t0 as usize,
                format!(
                    "edge {a}–{b} ({expected}) has triangles {t0} and {t1} on faces {f0} and {f1}"
                ),
            ));
        }
    }
    Ok(())
}

fn patch_map(map: &PatchMap, input: &InputMesh) -> Check {
    let r = "patch_map";
    let mesh = &map.mesh;
    working_mesh(r, mesh, input)?;
    triangle_faces(r, &map.triangle_face, mesh.n_triangles())?;
    same_len(r, "cube", map.cube.len(), mesh.n_vertices())?;
    for (v, p) in map.cube.iter().enumerate() {
        if !(p.is_finite() && p.cmpge(DVec3::ZERO).all() && p.cmple(DVec3::ONE).all()) {
            return Err(bad(
                r,
                "cube",
                v,
                format!("{} is not in the unit cube", p3(*p)),
            ));
        }
    }
    corners(r, &map.corners, input.n_vertices())?;
    let curve_vertices: Vec<Vec<u32>> = map.curves.iter().map(|c| c.vertices.clone()).collect();
    curves(r, &curve_vertices, mesh, Some(map.corners))?;
    partition(r, &map.triangle_face, mesh, &curve_vertices)?;
    for (k, c) in map.curves.iter().enumerate() {
        same_len(r, "curves.params", c.params.len(), c.vertices.len())?;
        let mut last = 0.0;
        for &t in &c.params {
            if !(t.is_finite() && (last..=1.0).contains(&t)) {
                return Err(bad(
                    r,
                    "curves.params",
                    k,
                    format!("curve {k}: parameter {t} after {last}"),
                ));
            }
            last = t;
        }
    }
    same_len(r, "faces", map.faces.len(), 6)?;
    for (f, fp) in map.faces.iter().enumerate() {
        let s = &fp.solution;
        if s.face.index() != f {
            return Err(bad(
                r,
                "faces.solution.face",
                f,
                format!("face {} stored as patch {f}", s.face.index()),
            ));
        }
        if s.triangles.is_empty() {
            return Err(bad(
                r,
                "faces.solution.triangles",
                f,
                "a patch without triangles",
            ));
        }
        for &t in &s.triangles {
            below(
                r,
                "faces.solution.triangles",
                f,
                u64::from(t),
                mesh.n_triangles(),
            )?;
        }
        for &v in &s.vertices {
            below(
                r,
                "faces.solution.vertices",
                f,
                u64::from(v),
                mesh.n_vertices(),
            )?;
        }
        same_len(r, "faces.solution.uv", s.uv.len(), s.vertices.len())?;
        for uv in &s.uv {
            if !(uv.is_finite() && uv.cmpge(DVec2::ZERO).all() && uv.cmple(DVec2::ONE).all()) {
                return Err(bad(
                    r,
                    "faces.solution.uv",
                    f,
                    format!("({:e}, {:e}) is not in the unit square", uv.x, uv.y),
                ));
            }
        }
        same_len(
            r,
            "faces.solution.local_triangles",
            s.local_triangles.len(),
            s.triangles.len(),
        )?;
        for tri in &s.local_triangles {
            for &v in tri {
                below(
                    r,
                    "faces.solution.local_triangles",
                    f,
                    u64::from(v),
                    s.vertices.len(),
                )?;
            }
        }
        if s.n_interior > s.vertices.len() {
            return Err(bad(
                r,
                "faces.solution.n_interior",
                f,
                format!("{} interior of {} vertices", s.n_interior, s.vertices.len()),
            ));
        }
        if fp.grid != TriangleGrid::build(&s.uv, &s.local_triangles) {
            return Err(bad(r, "faces.grid", f, format!("the locator grid (resolution {}, {} items, {} trees) is not the one of the patch's triangles", fp.grid.resolution, fp.grid.items.len(), fp.grid.trees.len())));
        }
    }
    if map.input_triangles != input.triangles {
        let i = first_difference(&map.input_triangles, &input.triangles);
        return Err(bad(
            r,
            "input_triangles",
            i,
            "not the input mesh's triangles",
        ));
    }
    let rebuilt = PatchMap::new(
        map.input_triangles.clone(),
        map.mesh.clone(),
        map.triangle_face.clone(),
        map.cube.clone(),
        map.corners,
        map.curves.clone(),
        map.faces.clone(),
        map.report.clone(),
    );
    if rebuilt != *map {
        return Err(bad(
            r,
            "samples",
            0,
            "the samples or the fingerprint are not those of the map",
        ));
    }
    Ok(())
}

fn alive(r: &'static str, field: &'static str, i: usize, e: Entity, world: &World) -> Check {
    if !world.contains(e) {
        return Err(bad(
            r,
            field,
            i,
            format!(
                "entity {} (index {}) is not in the world",
                e.to_bits(),
                e.id()
            ),
        ));
    }
    Ok(())
}

fn component<T: hecs::Component + Copy + PartialEq + std::fmt::Debug>(
    r: &'static str,
    field: &'static str,
    i: usize,
    e: Entity,
    world: &World,
    expected: T,
) -> Check {
    alive(r, field, i, e, world)?;
    match world.get::<&T>(e) {
        Ok(c) if *c == expected => Ok(()),
        Ok(c) => Err(bad(
            r,
            field,
            i,
            format!(
                "entity {} has {:?}, the index says {expected:?}",
                e.id(),
                *c
            ),
        )),
        Err(_) => Err(bad(
            r,
            field,
            i,
            format!("entity {} has no {}", e.id(), std::any::type_name::<T>()),
        )),
    }
}

fn octree_index(index: &OctreeIndex, world: &World) -> Check {
    let r = "octree_index";
    for (i, leaf) in index.leaves.iter().enumerate() {
        let side = 1u64 << leaf.level.min(MAX_LEVEL);
        if leaf.level > MAX_LEVEL || leaf.ijk.iter().any(|&x| u64::from(x) >= side) {
            return Err(bad(
                r,
                "leaves",
                i,
                format!(
                    "cell {:?} at level {} is outside the cube (at most level {MAX_LEVEL})",
                    leaf.ijk, leaf.level
                ),
            ));
        }
    }
    let tree = Octree::from_leaves(index.leaves.iter().copied());
    let leaves = tree.sorted_leaves();
    if leaves != index.leaves {
        let i = first_difference(&leaves, &index.leaves);
        return Err(bad(
            r,
            "leaves",
            i,
            format!("{} leaves do not tile the unit cube (a tiling through them has {}; first difference {:?})", index.leaves.len(), leaves.len(), index.leaves.get(i)),
        ));
    }
    if !tree.is_strongly_balanced() {
        return Err(bad(r, "leaves", 0, "the octree is not strongly balanced"));
    }
    let topo = Topology::build(&tree);
    if topo.nodes != index.node_keys {
        let i = first_difference(&topo.nodes, &index.node_keys);
        return Err(bad(
            r,
            "node_keys",
            i,
            format!(
                "{} nodes, the leaves give {}; key {:?} where the leaves give {:?}",
                index.node_keys.len(),
                topo.nodes.len(),
                index.node_keys.get(i),
                topo.nodes.get(i)
            ),
        ));
    }
    if topo.lookup != *index.node_lookup() {
        return Err(bad(
            r,
            "lookup",
            0,
            "the node lookup is not the one of the node keys",
        ));
    }
    let faces: Vec<FaceCell> = topo.faces.iter().map(|f| f.cell).collect();
    if faces != index.face_cells {
        let i = first_difference(&faces, &index.face_cells);
        return Err(bad(
            r,
            "face_cells",
            i,
            format!(
                "{} faces, the leaves give {}",
                index.face_cells.len(),
                faces.len()
            ),
        ));
    }
    let edges: Vec<EdgeCell> = topo.edges.iter().map(|e| e.cell).collect();
    if edges != index.edge_cells {
        let i = first_difference(&edges, &index.edge_cells);
        return Err(bad(
            r,
            "edge_cells",
            i,
            format!(
                "{} edges, the leaves give {}",
                index.edge_cells.len(),
                edges.len()
            ),
        ));
    }
    same_len(
        r,
        "node_entities",
        index.node_entities.len(),
        index.node_keys.len(),
    )?;
    same_len(
        r,
        "element_entities",
        index.element_entities.len(),
        index.leaves.len(),
    )?;
    same_len(
        r,
        "face_entities",
        index.face_entities.len(),
        index.face_cells.len(),
    )?;
    same_len(
        r,
        "edge_entities",
        index.edge_entities.len(),
        index.edge_cells.len(),
    )?;
    let mut seen: HashSet<Entity> = HashSet::new();
    let lists: [(&'static str, &[Entity]); 4] = [
        ("node_entities", &index.node_entities),
        ("element_entities", &index.element_entities),
        ("face_entities", &index.face_entities),
        ("edge_entities", &index.edge_entities),
    ];
    for (field, list) in lists {
        for (i, &e) in list.iter().enumerate() {
            if !seen.insert(e) {
                return Err(bad(
                    r,
                    field,
                    i,
                    format!("entity {} is listed twice", e.id()),
                ));
            }
        }
    }
    for (i, (&e, &key)) in index.node_entities.iter().zip(&index.node_keys).enumerate() {
        component(r, "node_entities", i, e, world, NodeKey(key))?;
    }
    for (i, (&e, leaf)) in index.element_entities.iter().zip(&index.leaves).enumerate() {
        alive(r, "element_entities", i, e, world)?;
        let cell = world.get::<&OctreeCell>(e).map(|c| CellKey::of_cell(*c));
        if cell.as_ref().ok() != Some(leaf) {
            return Err(bad(
                r,
                "element_entities",
                i,
                format!("entity {} is not the element of leaf {leaf:?}", e.id()),
            ));
        }
    }
    for (i, (&e, &cell)) in index
        .face_entities
        .iter()
        .zip(&index.face_cells)
        .enumerate()
    {
        component(r, "face_entities", i, e, world, cell)?;
    }
    for (i, (&e, &cell)) in index
        .edge_entities
        .iter()
        .zip(&index.edge_cells)
        .enumerate()
    {
        component(r, "edge_entities", i, e, world, cell)?;
    }
    Ok(())
}

fn quality_mesh(qm: &QualityMesh, world: &World) -> Check {
    let r = "quality_mesh";
    let n = qm.nodes.len();
    for (i, &e) in qm.nodes.iter().enumerate() {
        alive(r, "nodes", i, e, world)?;
    }
    if qm.n_octree_nodes > n || qm.n_octree_nodes + qm.copy_of.len() != n {
        return Err(bad(
            r,
            "n_octree_nodes",
            0,
            format!(
                "{} octree nodes and {} copies, {n} nodes",
                qm.n_octree_nodes,
                qm.copy_of.len()
            ),
        ));
    }
    for (i, &c) in qm.copy_of.iter().enumerate() {
        below(r, "copy_of", i, u64::from(c), qm.n_octree_nodes)?;
    }
    for (h, hex) in qm.hexes.iter().enumerate() {
        for &v in hex {
            below(r, "hexes", h, u64::from(v), n)?;
        }
    }
    same_len(r, "hanging", qm.hanging.len(), qm.hexes.len())?;
    for (h, hang) in qm.hanging.iter().enumerate() {
        for v in hang.nodes() {
            below(r, "hanging", h, u64::from(v), n)?;
        }
    }
    same_len(r, "levels", qm.levels.len(), qm.hexes.len())?;
    if qm.first_pillow_hex as usize > qm.hexes.len() {
        return Err(bad(
            r,
            "first_pillow_hex",
            0,
            format!("{} of {} hexes", qm.first_pillow_hex, qm.hexes.len()),
        ));
    }
    same_len(r, "charts", qm.charts.len(), n)?;
    for (i, c) in qm.charts.iter().enumerate() {
        if !(c.u0.is_finite() && c.h.is_finite()) || c.axes.iter().any(|&a| a > 2) {
            return Err(bad(
                r,
                "charts",
                i,
                format!("u0 {}, h {}, axes {:?}", p3(c.u0), c.h, c.axes),
            ));
        }
    }
    if !(qm.c.is_finite() && qm.c > 0.0) {
        return Err(bad(r, "c", 0, format!("pillow knot interval {}", qm.c)));
    }
    Ok(())
}

fn tspline(t: &TSplineModel, qm: Option<&QualityMesh>) -> Check {
    let r = "tspline";
    let placement = t
        .topology
        .placement
        .rebuilt()
        .map_err(|e| bad(r, "topology.placement", 0, e))?;
    if placement != t.topology.placement {
        return Err(bad(
            r,
            "topology.placement",
            0,
            "the pillow elements are not those of the octree leaves",
        ));
    }
    let built =
        TSplineTopology::build(&placement).map_err(|e| bad(r, "topology", 0, e.to_string()))?;
    if built != t.topology {
        let what = [
            (
                "nodes",
                built.nodes != t.topology.nodes,
                built.nodes.len(),
                t.topology.nodes.len(),
            ),
            (
                "intervals",
                built.intervals != t.topology.intervals,
                built.intervals.len(),
                t.topology.intervals.len(),
            ),
            (
                "ien",
                built.ien != t.topology.ien,
                built.ien.len(),
                t.topology.ien.len(),
            ),
            (
                "bezier",
                built.bezier != t.topology.bezier,
                built.bezier.len(),
                t.topology.bezier.len(),
            ),
            (
                "faces",
                built.faces != t.topology.faces,
                built.faces.len(),
                t.topology.faces.len(),
            ),
            (
                "holonomy",
                built.holonomy != t.topology.holonomy,
                built.holonomy.len(),
                t.topology.holonomy.len(),
            ),
            (
                "conflicts",
                built.conflicts != t.topology.conflicts,
                built.conflicts.len(),
                t.topology.conflicts.len(),
            ),
        ];
        let (field, _, n_built, n_stored) = what
            .into_iter()
            .find(|w| w.1)
            .unwrap_or(("topology", true, 0, 0));
        return Err(bad(
            r,
            "topology",
            0,
            format!(
                "{field} ({n_stored} stored, {n_built} built) is not the topology of its placement"
            ),
        ));
    }
    let nodes = t.topology.nodes.len();
    same_len(r, "control_index", t.control_index.len(), nodes)?;
    if let Some(qm) = qm {
        for (i, &c) in t.control_index.iter().enumerate() {
            below(r, "control_index", i, u64::from(c), qm.nodes.len())?;
        }
    }
    for (e, ien) in t.topology.ien.iter().enumerate() {
        for entry in ien {
            below(r, "topology.ien", e, u64::from(entry.node), nodes)?;
        }
    }
    Ok(())
}

/// Every entity a component names is alive; positions and knot intervals are finite.
fn world_refs(world: &World) -> Check {
    let r = "world";
    let check = |field: &'static str, owner: Entity, e: Entity| -> Check {
        if world.contains(e) {
            Ok(())
        } else {
            Err(bad(
                r,
                field,
                owner.id() as usize,
                format!(
                    "entity {} names entity {} (index {}), which is not in the world",
                    owner.id(),
                    e.to_bits(),
                    e.id()
                ),
            ))
        }
    };
    for (owner, c) in world.query::<(Entity, &ElementNodes)>().iter() {
        c.0.iter()
            .try_for_each(|&e| check("ElementNodes", owner, e))?;
    }
    for (owner, c) in world.query::<(Entity, &ElementHanging)>().iter() {
        c.edges
            .iter()
            .chain(&c.faces)
            .flatten()
            .try_for_each(|&e| check("ElementHanging", owner, e))?;
    }
    for (owner, c) in world.query::<(Entity, &FaceNodes)>().iter() {
        c.0.iter().try_for_each(|&e| check("FaceNodes", owner, e))?;
    }
    for (owner, c) in world.query::<(Entity, &FaceElements)>().iter() {
        c.0.iter()
            .flatten()
            .try_for_each(|&e| check("FaceElements", owner, e))?;
    }
    for (owner, c) in world.query::<(Entity, &FaceHanging)>().iter() {
        c.0.iter()
            .flatten()
            .try_for_each(|&e| check("FaceHanging", owner, e))?;
    }
    for (owner, c) in world.query::<(Entity, &HangingOn)>().iter() {
        c.0.iter().try_for_each(|&e| check("HangingOn", owner, e))?;
    }
    for (owner, c) in world.query::<(Entity, &EdgeNodes)>().iter() {
        c.0.iter().try_for_each(|&e| check("EdgeNodes", owner, e))?;
    }
    for (owner, c) in world.query::<(Entity, &PillowCopy)>().iter() {
        check("PillowCopy", owner, c.0)?;
    }
    for (owner, c) in world.query::<(Entity, &PillowHex)>().iter() {
        c.nodes
            .iter()
            .try_for_each(|&e| check("PillowHex", owner, e))?;
        check("PillowHex", owner, c.face)?;
    }
    fn positions<T: hecs::Component>(
        world: &World,
        field: &'static str,
        get: fn(&T) -> DVec3,
    ) -> Check {
        for (e, c) in world.query::<(Entity, &T)>().iter() {
            let p = get(c);
            if !p.is_finite() {
                return Err(bad(
                    "world",
                    field,
                    e.id() as usize,
                    format!("entity {}: {} is not finite", e.id(), p3(p)),
                ));
            }
        }
        Ok(())
    }
    positions::<ParamCoord>(world, "ParamCoord", |c| c.0)?;
    positions::<PhysCoord>(world, "PhysCoord", |c| c.0)?;
    positions::<PillowPos>(world, "PillowPos", |c| c.0)?;
    positions::<SmoothPos>(world, "SmoothPos", |c| c.0)?;
    positions::<ControlPoint>(world, "ControlPoint", |c| c.0)?;
    for (e, k) in world.query::<(Entity, &KnotInterval)>().iter() {
        if !(k.0.is_finite() && k.0 >= 0.0) {
            return Err(bad(
                r,
                "KnotInterval",
                e.id() as usize,
                format!("entity {}: knot interval {}", e.id(), k.0),
            ));
        }
    }
    Ok(())
}
