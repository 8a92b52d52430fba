//! An analytic [`CubeSurfaceMap`] onto a star-shaped surface (tests, benchmarks, embedders).

use glam::DVec3;

use super::{CubeSurfaceMap, SurfaceSample};
use crate::access::Fingerprinter;
use crate::math::cube::CubeFace;
use crate::octree::topology::plane_axes;

/// The surface r(d) · d around a centre, for unit directions d.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum RadialShape {
    /// The ellipsoid with these semi-axes: r(d) = 1 / |d / radii|.
    Ellipsoid {
        /// Semi-axes.
        radii: DVec3,
    },
    /// A bumpy sphere: r(d) = radius · (1 + amplitude · sin(k d.x) sin(k d.y) sin(k d.z)),
    /// k = `frequency`; star-shaped for amplitude < 1.
    Bumpy {
        /// Mean radius.
        radius: f64,
        /// Relative bump height, in [0, 1).
        amplitude: f64,
        /// Angular frequency k.
        frequency: f64,
    },
}

impl RadialShape {
    fn radius(self, d: DVec3) -> f64 {
        match self {
            RadialShape::Ellipsoid { radii } => 1.0 / (d / radii).length(),
            RadialShape::Bumpy {
                radius,
                amplitude,
                frequency: k,
            } => radius * (1.0 + amplitude * (k * d.x).sin() * (k * d.y).sin() * (k * d.z).sin()),
        }
    }
}

/// The bijection ∂\[0,1\]³ → surface, p ↦ centre + r(d)·d with d = normalize(p − ½): central
/// projection of the cube boundary onto a star-shaped surface.
///
/// `samples()` are the map's values on a uniform grid of `n × n` cells on each cube face (the
/// grid nodes, playing the input vertices, and the cell centres, playing samples inside
/// mapped triangles).
#[derive(Debug, Clone)]
pub struct RadialMap {
    centre: DVec3,
    shape: RadialShape,
    samples: Vec<SurfaceSample>,
    fingerprint: u64,
}

impl RadialMap {
    /// The map onto `shape` around `centre`, sampled with `n` grid cells per cube-face side
    /// (at least 1).
    pub fn new(centre: DVec3, shape: RadialShape, n: usize) -> RadialMap {
        let mut map = RadialMap {
            centre,
            shape,
            samples: Vec::new(),
            fingerprint: 0,
        };
        let n = n.max(1);
        let mut samples = Vec::new();
        for face in CubeFace::ALL {
            let axis = face.axis();
            let [u, v] = plane_axes(axis);
            let mut push = |a: f64, b: f64| {
                let mut cube = DVec3::ZERO;
                cube[axis] = f64::from(face.side());
                cube[u] = a;
                cube[v] = b;
                samples.push(SurfaceSample {
                    cube,
                    surface: map.surface_point(cube),
                });
            };
            for j in 0..=n {
                for i in 0..=n {
                    push(i as f64 / n as f64, j as f64 / n as f64);
                    if i < n && j < n {
                        push((i as f64 + 0.5) / n as f64, (j as f64 + 0.5) / n as f64);
                    }
                }
            }
        }
        let mut h = Fingerprinter::new();
        for v in centre.to_array() {
            h.u64(v.to_bits());
        }
        match shape {
            RadialShape::Ellipsoid { radii } => {
                h.u64(0);
                for v in radii.to_array() {
                    h.u64(v.to_bits());
                }
            }
            RadialShape::Bumpy {
                radius,
                amplitude,
                frequency,
            } => {
                h.u64(1);
                for v in [radius, amplitude, frequency] {
                    h.u64(v.to_bits());
                }
            }
        }
        for s in &samples {
            for v in s.cube.to_array().into_iter().chain(s.surface.to_array()) {
                h.u64(v.to_bits());
            }
        }
        map.samples = samples;
        map.fingerprint = h.finish();
        map
    }

    /// The shape.
    pub fn shape(&self) -> RadialShape {
        self.shape
    }
}

impl CubeSurfaceMap for RadialMap {
    fn surface_point(&self, cube_point: DVec3) -> DVec3 {
        let d = (cube_point - DVec3::splat(0.5)).normalize();
        self.centre + self.shape.radius(d) * d
    }

    fn samples(&self) -> &[SurfaceSample] {
        &self.samples
    }

    fn fingerprint(&self) -> u64 {
        self.fingerprint
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ellipsoid_points_satisfy_the_ellipsoid_equation() {
        let radii = DVec3::new(1.0, 0.8, 0.6);
        let map = RadialMap::new(DVec3::ONE, RadialShape::Ellipsoid { radii }, 4);
        assert_eq!(map.samples().len(), 6 * (25 + 16));
        for s in map.samples() {
            let q = (s.surface - DVec3::ONE) / radii;
            assert!((q.length_squared() - 1.0).abs() < 1e-12);
        }
    }
}
