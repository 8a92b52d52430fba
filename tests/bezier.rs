//! Bézier kernels and file formats: tensor-grid extraction against Borden's operators and the
//! direct NURBS, boundary-factor cancellation under the zero-weight convention, the det-J
//! certificate, `bezier.vtu` read back by VTK's own reader, and the `.iga` round trip.

use std::path::PathBuf;
use std::process::Command;

use glam::{DMat3, DVec3};
use proptest::prelude::*;
use tsolid::bezier::jacobian::{self, CertificateClass};
use tsolid::bezier::vtk::{self, BezierCellData};
use tsolid::bezier::{self, element, tensor_row, RationalBezier};
use tsolid::io::iga::{self, IgaElement, IgaSet, IgaVolume, SetKind};
use tsolid::math::bspline::{self, Side};

/// splitmix64: a small deterministic generator for test data.
struct Rng(u64);

impl Rng {
    fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    fn unit(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }
    fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.unit()
    }
    fn vec3(&mut self, a: f64) -> DVec3 {
        DVec3::new(self.range(-a, a), self.range(-a, a), self.range(-a, a))
    }
}

// ---------------------------------------------------------------------------------------------
// A tensor-product NURBS solid (the T-spline on a full tensor grid).

struct TensorSolid {
    knots: [Vec<f64>; 3],
    /// Control points, index a + na·(b + nb·c).
    points: Vec<DVec3>,
    weights: Vec<f64>,
}

impl TensorSolid {
    fn n(&self) -> [usize; 3] {
        self.knots.clone().map(|u| u.len() - 4)
    }
    fn index(&self, abc: [usize; 3]) -> usize {
        let n = self.n();
        abc[0] + n[0] * (abc[1] + n[1] * abc[2])
    }
    fn local(&self, dir: usize, f: usize) -> [f64; 5] {
        std::array::from_fn(|t| self.knots[dir][f + t])
    }
    /// N_a(t) of direction `dir` by Cox–de Boor, left limit at the end of the domain.
    fn basis_1d(&self, dir: usize, f: usize, t: f64) -> f64 {
        let u = &self.knots[dir];
        let side = if t == u[u.len() - 1] {
            Side::Left
        } else {
            Side::Right
        };
        bspline::eval(&self.local(dir, f), t, side)[0]
    }
    /// The rational map at parameter t, directly.
    fn eval(&self, t: DVec3) -> DVec3 {
        let n = self.n();
        let (mut num, mut den) = (DVec3::ZERO, 0.0);
        for c in 0..n[2] {
            let nc = self.basis_1d(2, c, t.z);
            for b in 0..n[1] {
                let nb = self.basis_1d(1, b, t.y);
                for a in 0..n[0] {
                    let i = self.index([a, b, c]);
                    let r = self.weights[i] * self.basis_1d(0, a, t.x) * nb * nc;
                    num += r * self.points[i];
                    den += r;
                }
            }
        }
        num / den
    }
    fn random(rng: &mut Rng, knots: [Vec<f64>; 3]) -> TensorSolid {
        let mut s = TensorSolid {
            knots,
            points: Vec::new(),
            weights: Vec::new(),
        };
        let n = s.n();
        for c in 0..n[2] {
            for b in 0..n[1] {
                for a in 0..n[0] {
                    let greville = DVec3::new(
                        s.local(0, a)[1..4].iter().sum::<f64>() / 3.0,
                        s.local(1, b)[1..4].iter().sum::<f64>() / 3.0,
                        s.local(2, c)[1..4].iter().sum::<f64>() / 3.0,
                    );
                    s.points.push(greville + rng.vec3(0.05));
                    s.weights.push(rng.range(0.7, 1.3));
                }
            }
        }
        s
    }
}

/// One Bézier element of a tensor solid: span triple, functions, Kronecker Borden operator and
/// the row-wise (T-spline style) operator.
struct GridElement {
    lo: DVec3,
    hi: DVec3,
    functions: Vec<usize>,
    borden: Vec<f64>,
    row_wise: Vec<f64>,
}

fn grid_elements(solid: &TensorSolid) -> Vec<GridElement> {
    let ops = solid
        .knots
        .clone()
        .map(|u| bspline::borden_operators(&u, 3).expect("open knot vector"));
    let mut out = Vec::new();
    for oz in &ops[2] {
        for oy in &ops[1] {
            for ox in &ops[0] {
                let o = [ox, oy, oz];
                let mut functions = Vec::new();
                let mut borden = Vec::new();
                let mut row_wise = Vec::new();
                for c in 0..4 {
                    for b in 0..4 {
                        for a in 0..4 {
                            let abc = [a, b, c];
                            let f: [usize; 3] =
                                std::array::from_fn(|d| o[d].first_function + abc[d]);
                            functions.push(solid.index(f));
                            // Kronecker C^ζ ⊗ C^η ⊗ C^ξ, ξ fastest.
                            let rows: [[f64; 4]; 3] = std::array::from_fn(|d| {
                                std::array::from_fn(|k| o[d].c[abc[d] * 4 + k])
                            });
                            borden.extend(tensor_row(&rows[0], &rows[1], &rows[2]));
                            let knots: [[f64; 5]; 3] =
                                std::array::from_fn(|d| solid.local(d, f[d]));
                            let lo = DVec3::new(ox.interval[0], oy.interval[0], oz.interval[0]);
                            let hi = DVec3::new(ox.interval[1], oy.interval[1], oz.interval[1]);
                            assert!(bezier::support_meets_box(&knots, lo, hi));
                            row_wise.extend(
                                bezier::function_row(&knots, lo, hi)
                                    .expect("span of the knot vector"),
                            );
                        }
                    }
                }
                out.push(GridElement {
                    lo: DVec3::new(ox.interval[0], oy.interval[0], oz.interval[0]),
                    hi: DVec3::new(ox.interval[1], oy.interval[1], oz.interval[1]),
                    functions,
                    borden,
                    row_wise,
                });
            }
        }
    }
    out
}

fn sample_solid(rng: &mut Rng) -> TensorSolid {
    let knots = [
        vec![0.0, 0.0, 0.0, 0.0, 1.0, 2.0, 2.0, 3.0, 4.5, 4.5, 4.5, 4.5],
        vec![0.0, 0.0, 0.0, 0.0, 0.5, 1.5, 1.5, 1.5, 2.0, 2.0, 2.0, 2.0],
        vec![0.0, 0.0, 0.0, 0.0, 0.7, 1.0, 1.0, 1.0, 1.0],
    ];
    TensorSolid::random(rng, knots)
}

#[test]
fn borden_kronecker_equals_row_wise_extraction_and_the_direct_nurbs() {
    let mut rng = Rng(7);
    let solid = sample_solid(&mut rng);
    let elements = grid_elements(&solid);
    assert_eq!(elements.len(), 4 * 3 * 2);
    let mut worst_geometry = 0.0f64;
    for e in &elements {
        for (x, y) in e.borden.iter().zip(&e.row_wise) {
            assert!((x - y).abs() <= 1e-13, "Borden {x} vs row-wise {y}");
        }
        let w: Vec<f64> = e.functions.iter().map(|&f| solid.weights[f]).collect();
        let p: Vec<DVec3> = e.functions.iter().map(|&f| solid.points[f]).collect();
        let bez = RationalBezier::from_extraction(&e.row_wise, &w, &p).expect("valid element");
        for _ in 0..10 {
            let s = DVec3::new(rng.unit(), rng.unit(), rng.unit());
            let t = e.lo + s * (e.hi - e.lo);
            // B_t = M B_b (seed Eq. 7): each row against the direct tensor B-spline.
            let basis = element::extracted_basis(&e.row_wise, s);
            for (row, value) in basis.iter().enumerate() {
                let f = e.functions[row];
                let n = solid.n();
                let abc = [f % n[0], (f / n[0]) % n[1], f / (n[0] * n[1])];
                let direct: f64 = (0..3).map(|d| solid.basis_1d(d, abc[d], t[d])).product();
                assert!((value - direct).abs() <= 1e-13, "{value} vs {direct}");
            }
            worst_geometry = worst_geometry.max((bez.eval(s) - solid.eval(t)).length());
        }
    }
    // Model size ≈ 5: ≤ 1e-12 × size.
    assert!(worst_geometry <= 5e-12, "geometry error {worst_geometry}");
}

// ---------------------------------------------------------------------------------------------
// Boundary layer under the zero-interval convention (docs/tspline-theory.md §2.4).

/// ζ local knot vectors of the functions active on the boundary element [0.75, 1] with
/// b = 1, pillow interval c = 0.25, h = h' = 0.25: deeper node, pillow-inner node, boundary node.
const ZETA_BOUNDARY: [[f64; 5]; 3] = [
    [0.0, 0.25, 0.5, 0.75, 1.0],
    [0.25, 0.5, 0.75, 1.0, 1.0],
    [0.5, 0.75, 1.0, 1.0, 1.0],
];

/// A boundary-layer element: uniform cubic in ξ (and in η unless `eta_boundary`, when η uses
/// the mirrored boundary knots at its low end), boundary face at ζ = 1.
/// Returns the element and the control points of the boundary nodes (ζ index 2), a + 4b.
fn boundary_element(
    rng: &mut Rng,
    eta_boundary: bool,
    offset: DVec3,
) -> (RationalBezier, Vec<DVec3>) {
    let uniform: [[f64; 5]; 4] =
        std::array::from_fn(|a| std::array::from_fn(|t| (a + t) as f64 - 3.0));
    let eta_low: [[f64; 5]; 3] = std::array::from_fn(|b| {
        let z = ZETA_BOUNDARY[2 - b];
        std::array::from_fn(|t| 1.0 - z[4 - t])
    });
    let eta: Vec<([f64; 5], f64)> = if eta_boundary {
        // Boundary at η = 0, element [0, 0.25]: knots mirrored from ZETA_BOUNDARY.
        eta_low.iter().map(|k| (*k, 0.25)).collect()
    } else {
        uniform.iter().map(|k| (*k, 1.0)).collect()
    };
    let mut m = Vec::new();
    let mut weights = Vec::new();
    let mut points = Vec::new();
    let mut boundary = Vec::new();
    for (c, kz) in ZETA_BOUNDARY.iter().enumerate() {
        let rz = bspline::extraction_row(kz, 0.75, 1.0).expect("valid");
        for (ky, hy) in &eta {
            let ry = bspline::extraction_row(ky, 0.0, *hy).expect("valid");
            for kx in &uniform {
                let rx = bspline::extraction_row(kx, 0.0, 1.0).expect("valid");
                m.extend(tensor_row(&rx, &ry, &rz));
                let greville = |k: &[f64; 5]| (k[1] + k[2] + k[3]) / 3.0;
                let p =
                    DVec3::new(greville(kx), greville(ky), greville(kz)) + rng.vec3(0.03) + offset;
                points.push(p);
                weights.push(1.0);
                if c == 2 {
                    boundary.push(p);
                }
            }
        }
    }
    let e = RationalBezier::from_extraction(&m, &weights, &points).expect("valid element");
    (e, boundary)
}

#[test]
fn boundary_cancellation_reproduces_the_map_inside_and_its_limit_on_the_face() {
    let mut rng = Rng(11);
    let (e, boundary) = boundary_element(&mut rng, false, DVec3::ZERO);
    // The face ζ = 1 has exactly zero weights (and zero homogeneous points).
    for j in 0..16 {
        assert_eq!(e.weights[48 + j], 0.0);
        assert_eq!(e.weighted_points[48 + j], DVec3::ZERO);
    }
    let (r, faces) = e.cancel_zero_faces().expect("cancellable");
    assert_eq!(r.degrees, [3, 3, 2]);
    assert_eq!(faces, [[false, false], [false, false], [false, true]]);
    assert!(r.weights.iter().all(|&w| w > 0.0));
    for _ in 0..50 {
        let s = DVec3::new(rng.unit(), rng.unit(), rng.range(0.01, 0.99));
        let (x0, j0) = e.eval_with_jacobian(s);
        let (x1, j1) = r.eval_with_jacobian(s);
        assert!((x0 - x1).length() <= 1e-13);
        assert!((j0 - j1).abs_diff_eq(DMat3::ZERO, 1e-12));
    }
    // On the face: the boundary surface of the boundary nodes (uniform cubic, unit weights:
    // polynomial), and the limit of the uncancelled map.
    for _ in 0..20 {
        let (u, v) = (rng.unit(), rng.unit());
        let (bu, _) = tsolid::math::bernstein::cubic_with_derivative(u);
        let (bv, _) = tsolid::math::bernstein::cubic_with_derivative(v);
        // Uniform B-spline values on [0,1] through the extraction rows.
        let rows: [[f64; 4]; 4] = std::array::from_fn(|a| {
            let k: [f64; 5] = std::array::from_fn(|t| (a + t) as f64 - 3.0);
            bspline::extraction_row(&k, 0.0, 1.0).expect("valid")
        });
        let nu: Vec<f64> = rows
            .iter()
            .map(|r| (0..4).map(|k| r[k] * bu[k]).sum())
            .collect();
        let nv: Vec<f64> = rows
            .iter()
            .map(|r| (0..4).map(|k| r[k] * bv[k]).sum())
            .collect();
        let mut surface = DVec3::ZERO;
        for b in 0..4 {
            for a in 0..4 {
                surface += nu[a] * nv[b] * boundary[a + 4 * b];
            }
        }
        let on_face = r.eval(DVec3::new(u, v, 1.0));
        assert!(
            (on_face - surface).length() <= 1e-13,
            "{on_face} vs {surface}"
        );
        assert!(
            e.eval(DVec3::new(u, v, 1.0)).is_nan(),
            "uncancelled 0/0 on the face"
        );
        let near = e.eval(DVec3::new(u, v, 1.0 - 1e-7));
        assert!((near - surface).length() <= 1e-6);
        // The normal derivative does not vanish: det J > 0 on the face.
        let (_, j) = r.eval_with_jacobian(DVec3::new(u, v, 1.0));
        assert!(j.determinant() > 0.0);
    }
    // The certificate cancels the factor itself and certifies the element.
    assert_eq!(
        jacobian::certify(&e, 3).class,
        CertificateClass::CertifiedPositive
    );
}

// ---------------------------------------------------------------------------------------------
// Certificate.

fn lattice(weights: &[f64], f: impl Fn(usize, usize, usize) -> DVec3) -> RationalBezier {
    let mut points = Vec::new();
    for k in 0..4 {
        for j in 0..4 {
            for i in 0..4 {
                points.push(f(i, j, k));
            }
        }
    }
    RationalBezier::from_points([3, 3, 3], &points, weights).expect("valid lattice")
}

fn curved(rng: &mut Rng, amplitude: f64) -> RationalBezier {
    let bumps: Vec<DVec3> = (0..64).map(|_| rng.vec3(amplitude)).collect();
    let weights: Vec<f64> = (0..64).map(|_| rng.range(0.8, 1.25)).collect();
    lattice(&weights, |i, j, k| {
        let s = DVec3::new(i as f64, j as f64, k as f64) / 3.0;
        // A bent brick: sheared and curved, plus random bumps.
        DVec3::new(
            2.0 * s.x + 0.3 * s.y * s.y,
            s.y + 0.2 * s.x * s.z,
            0.5 * s.z + 0.1 * s.x,
        ) + bumps[i + 4 * j + 16 * k]
    })
}

#[test]
fn mildly_curved_rational_elements_are_certified() {
    let mut rng = Rng(3);
    for _ in 0..5 {
        let e = curved(&mut rng, 0.02);
        let q = jacobian::element_quality(&e, 3);
        assert!(q.min_scaled_jacobian() > 0.5, "{}", q.min_scaled_jacobian());
        assert_eq!(q.certificate.class, CertificateClass::CertifiedPositive);
    }
}

/// An element whose det J is det J = x'(s₀) with x' having Bernstein coefficients
/// [1, b, 1] (control x-values 0, 1/3, 1/3 + b/3, 2/3 + b/3), y = s₁, z = s₂.
fn one_dimensional(b: f64) -> RationalBezier {
    let xs = [0.0, 1.0 / 3.0, (1.0 + b) / 3.0, (2.0 + b) / 3.0];
    lattice(&[1.0; 64], |i, j, k| {
        DVec3::new(xs[i], j as f64 / 3.0, k as f64 / 3.0)
    })
}

#[test]
fn positive_at_gauss_points_but_inverted_inside_is_not_certified_and_proven_inverted() {
    // x' = 1 − 5s + 5s²: positive at the Gauss points and corners, −¼ at s = ½.
    let e = one_dimensional(-1.5);
    let q = jacobian::element_quality(&e, 0);
    assert!(q.min_scaled_jacobian() > 0.1, "{}", q.min_scaled_jacobian());
    assert_eq!(q.certificate.class, CertificateClass::NotCertified);
    assert!(q.certificate.min_coefficient < 0.0);
    let c = jacobian::certify(&e, 2);
    assert_eq!(c.class, CertificateClass::ProvenInverted);
    assert_eq!(c.depth, 1);
}

#[test]
fn positive_element_with_negative_coefficients_is_certified_after_subdivision() {
    // x' = 1 − 3.8s + 3.8s² ≥ 0.05: some degree-11 coefficients are negative.
    let e = one_dimensional(-0.9);
    let c0 = jacobian::certify(&e, 0);
    assert_eq!(c0.class, CertificateClass::NotCertified);
    assert!(c0.min_coefficient < 0.0);
    let c = jacobian::certify(&e, 5);
    assert_eq!(c.class, CertificateClass::CertifiedPositive);
    assert!(c.depth >= 1);
}

#[test]
fn an_inverted_element_is_proven_inverted() {
    let mut rng = Rng(5);
    let base = curved(&mut rng, 0.01);
    let mirrored = RationalBezier {
        weighted_points: base
            .weighted_points
            .iter()
            .map(|p| DVec3::new(-p.x, p.y, p.z))
            .collect(),
        ..base
    };
    let q = jacobian::element_quality(&mirrored, 3);
    assert!(q.max_scaled_jacobian() < 0.0);
    assert_eq!(q.certificate.class, CertificateClass::ProvenInverted);
    assert_eq!(q.certificate.depth, 0);
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(24))]

    #[test]
    fn det_numerator_equals_finite_difference_det_j(
        seed in 0u64..1_000_000,
        s in prop::array::uniform3(0.05f64..0.95),
    ) {
        let mut rng = Rng(seed);
        let e = curved(&mut rng, 0.05);
        let s = DVec3::from_array(s);
        let num = jacobian::det_numerator(&e);
        prop_assert_eq!(num.degrees, [11, 11, 11]);
        let w = e.weight(s);
        let det = num.eval(s.to_array()) / w.powi(4);
        let (_, j) = e.eval_with_jacobian(s);
        prop_assert!((det - j.determinant()).abs() <= 1e-12 * j.determinant().abs().max(1.0));
        let h = 1e-5;
        let col = |d: usize| {
            let mut dp = s;
            let mut dm = s;
            dp[d] += h;
            dm[d] -= h;
            (e.eval(dp) - e.eval(dm)) / (2.0 * h)
        };
        let fd = DMat3::from_cols(col(0), col(1), col(2)).determinant();
        prop_assert!((det - fd).abs() <= 1e-9 * fd.abs(), "numerator {} vs finite difference {}", det, fd);
    }
}

// ---------------------------------------------------------------------------------------------
// bezier.vtu read back by VTK.

fn scratch_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("tsolid-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir is writable");
    dir
}

fn data_array<'a>(xml: &'a str, name: &str) -> Vec<&'a str> {
    let tag = format!("Name=\"{name}\"");
    let start = xml.find(&tag).expect("array present");
    let body_start = start + xml[start..].find('>').expect("tag closes") + 1;
    let body_end = body_start
        + xml[body_start..]
            .find("</DataArray>")
            .expect("array closes");
    xml[body_start..body_end].split_whitespace().collect()
}

#[test]
fn bezier_vtu_is_read_by_vtk_with_rational_weights_and_degrees() {
    let mut rng = Rng(21);
    let mut elements = Vec::new();
    for c in 0..3 {
        let mut e = curved(&mut rng, 0.03);
        let shift = DVec3::new(3.0 * c as f64, 0.0, 0.0);
        for (p, w) in e.weighted_points.iter_mut().zip(&e.weights) {
            *p += shift * *w;
        }
        elements.push(e);
    }
    // Boundary cells with zero weights: one face (→ 3,3,2) and two faces (→ 3,2,2).
    elements.push(boundary_element(&mut rng, false, DVec3::new(0.0, 3.0, 0.0)).0);
    elements.push(boundary_element(&mut rng, true, DVec3::new(3.0, 3.0, 0.0)).0);
    let written = vtk::written_cells(&elements).expect("cancellable");
    let degrees: Vec<[usize; 3]> = written.iter().map(|c| c.degrees).collect();
    assert_eq!(
        degrees,
        vec![[3, 3, 3], [3, 3, 3], [3, 3, 3], [3, 3, 2], [3, 2, 2]]
    );
    let cell_data: Vec<BezierCellData> = elements
        .iter()
        .enumerate()
        .map(|(i, e)| {
            let q = jacobian::element_quality(e, 3);
            BezierCellData {
                scaled_jacobian_min: q.min_scaled_jacobian(),
                certificate: q.certificate.class,
                parent_element: i as i32,
                irregular_zone: i % 2 == 1,
            }
        })
        .collect();
    assert!(cell_data
        .iter()
        .all(|c| c.certificate == CertificateClass::CertifiedPositive));
    let dir = scratch_dir("vtk");
    let vtu = dir.join("bezier.vtu");
    vtk::write_bezier_vtu(&vtu, &elements, &cell_data).expect("written");

    // Samples: interior points plus points on the cancelled faces, evaluated by tsolid.
    let mut all_points = Vec::new();
    let mut cells_json = Vec::new();
    for (e, w) in elements.iter().zip(&written) {
        let mut samples = Vec::new();
        let mut expected = Vec::new();
        for t in 0..12 {
            let mut s = DVec3::new(rng.unit(), rng.unit(), rng.unit());
            if t >= 9 {
                s.z = 1.0; // on the boundary face of the boundary cells
            }
            if t == 11 {
                s.y = 0.0;
            }
            let x = w.eval(s);
            assert!(x.is_finite());
            if s.z < 1.0 && s.y > 0.0 {
                assert!((x - e.eval(s)).length() <= 1e-12);
            }
            samples.push(s.to_array());
            expected.push(x.to_array());
            all_points.push(x);
        }
        cells_json.push(serde_json::json!({
            "degrees": w.degrees,
            "samples": samples,
            "expected": expected,
        }));
    }
    let (lo, hi) = all_points.iter().fold(
        (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY)),
        |(lo, hi), p| (lo.min(*p), hi.max(*p)),
    );
    let size = (hi - lo).length();
    let samples_path = dir.join("samples.json");
    let json = serde_json::json!({ "size": size, "tolerance": 1e-9, "cells": cells_json });
    std::fs::write(&samples_path, json.to_string()).expect("samples written");

    // Rust-side structure checks.
    let xml = std::fs::read_to_string(&vtu).expect("file readable");
    assert!(xml.contains("version=\"2.2\""));
    assert!(xml.contains("<PointData RationalWeights=\"RationalWeights\">"));
    assert!(xml.contains("<CellData HigherOrderDegrees=\"HigherOrderDegrees\">"));
    let types = data_array(&xml, "types");
    assert_eq!(types, vec!["79"; 5]);
    let weights: Vec<f64> = data_array(&xml, "RationalWeights")
        .iter()
        .map(|t| t.parse().expect("number"))
        .collect();
    assert!(!weights.is_empty() && weights.iter().all(|&w| w > 0.0));
    let degree_tokens = data_array(&xml, "HigherOrderDegrees");
    assert_eq!(degree_tokens[9..15], ["3", "3", "2", "3", "2", "2"]);
    let offsets = data_array(&xml, "offsets");
    assert_eq!(offsets, ["64", "128", "192", "240", "276"]);

    // VTK's own reader.
    let script = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/vtk_check.py");
    let ci = std::env::var_os("CI").is_some();
    match Command::new("python3")
        .arg(&script)
        .arg(&vtu)
        .arg(&samples_path)
        .output()
    {
        Err(err) => {
            assert!(!ci, "CI is set but python3 cannot be run: {err}");
            eprintln!("warning: python3 not available ({err}); VTK check skipped, Rust-side checks passed");
        }
        Ok(out) => {
            let stderr = String::from_utf8_lossy(&out.stderr);
            match out.status.code() {
                Some(0) => eprintln!("{}", String::from_utf8_lossy(&out.stdout).trim()),
                Some(3) => {
                    assert!(
                        !ci,
                        "CI is set but the vtk Python package is missing: {stderr}"
                    );
                    eprintln!("warning: vtk Python package missing; VTK check skipped ({stderr})");
                }
                _ => panic!("vtk_check.py failed ({:?}): {stderr}", out.status),
            }
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
}

// ---------------------------------------------------------------------------------------------
// .iga round trip.

#[test]
fn iga_round_trip_is_bit_exact_and_reproduces_the_basis() {
    let mut rng = Rng(9);
    let solid = sample_solid(&mut rng);
    let elements = grid_elements(&solid);
    let volume = IgaVolume {
        nodes: solid.points.clone(),
        weights: solid.weights.clone(),
        elements: elements
            .iter()
            .map(|e| IgaElement {
                degrees: [3, 3, 3],
                nodes: e.functions.clone(),
                operator: e.row_wise.clone(),
            })
            .collect(),
        sets: vec![IgaSet {
            kind: SetKind::Elem,
            name: "pillow".into(),
            ids: vec![0, 5, 7],
        }],
    };
    let text = iga::write_iga(&volume);
    assert!(text.starts_with("# "));
    assert!(text.contains("boundary integrals must first cancel"));
    let parsed = iga::parse_iga(&text).expect("parses");
    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    assert_eq!(parsed.nodes.len(), volume.nodes.len());
    for (a, b) in parsed.nodes.iter().zip(&volume.nodes) {
        assert_eq!(bits(&a.to_array()), bits(&b.to_array()));
    }
    assert_eq!(bits(&parsed.weights), bits(&volume.weights));
    assert_eq!(parsed.elements.len(), volume.elements.len());
    for (a, b) in parsed.elements.iter().zip(&volume.elements) {
        assert_eq!(a.nodes, b.nodes);
        assert_eq!(a.degrees, b.degrees);
        assert_eq!(bits(&a.operator), bits(&b.operator));
    }
    assert_eq!(parsed.sets, volume.sets);
    // The basis and geometry from the parsed file equal the original T-spline (direct NURBS).
    for (pe, e) in parsed.elements.iter().zip(&elements) {
        let w: Vec<f64> = pe.nodes.iter().map(|&n| parsed.weights[n]).collect();
        let p: Vec<DVec3> = pe.nodes.iter().map(|&n| parsed.nodes[n]).collect();
        let bez = RationalBezier::from_extraction(&pe.operator, &w, &p).expect("valid");
        let s = DVec3::new(rng.unit(), rng.unit(), rng.unit());
        let t = e.lo + s * (e.hi - e.lo);
        let basis = element::extracted_basis(&pe.operator, s);
        let den: f64 = basis.iter().zip(&w).map(|(n, w)| n * w).sum();
        for (row, &f) in pe.nodes.iter().enumerate() {
            let n = solid.n();
            let abc = [f % n[0], (f / n[0]) % n[1], f / (n[0] * n[1])];
            let direct: f64 = (0..3).map(|d| solid.basis_1d(d, abc[d], t[d])).product();
            assert!((basis[row] - direct).abs() <= 1e-13);
            assert!(basis[row] * w[row] / den >= -1e-15);
        }
        assert!((bez.eval(s) - solid.eval(t)).length() <= 5e-12);
    }
}
