//! Writers of small mesh files in every supported format, for the input tests.

#![allow(dead_code)]

use std::path::PathBuf;

/// Positions and polygons (0-based).
pub struct Poly {
    /// Vertex positions.
    pub positions: Vec<[f64; 3]>,
    /// Faces (any number of corners).
    pub faces: Vec<Vec<usize>>,
}

impl Poly {
    /// From a raw mesh of the library.
    pub fn from_raw(raw: &tsolid::io::RawMesh) -> Poly {
        Poly {
            positions: raw.positions.iter().map(|p| p.to_array()).collect(),
            faces: raw
                .triangles
                .iter()
                .map(|t| t.iter().map(|&v| v as usize).collect())
                .collect(),
        }
    }

    /// The triangles of fan-triangulated faces.
    pub fn triangles(&self) -> Vec<[usize; 3]> {
        self.faces
            .iter()
            .flat_map(|f| (1..f.len() - 1).map(move |k| [f[0], f[k], f[k + 1]]))
            .collect()
    }
}

/// A fresh folder under the system temp dir for this test process.
pub fn scratch(test: &str) -> PathBuf {
    let dir = std::env::temp_dir()
        .join(format!("tsolid-input-{}", std::process::id()))
        .join(test);
    std::fs::create_dir_all(&dir).expect("temp dir is writable");
    dir
}

/// Writes `bytes` to `dir/name` and returns the path.
pub fn write(dir: &std::path::Path, name: &str, bytes: impl AsRef<[u8]>) -> PathBuf {
    let path = dir.join(name);
    std::fs::write(&path, bytes).expect("temp file is writable");
    path
}

pub fn obj(m: &Poly) -> String {
    let mut s = String::from("# written by tests/common\n");
    for p in &m.positions {
        s += &format!("v {:?} {:?} {:?}\n", p[0], p[1], p[2]);
    }
    for f in &m.faces {
        s += "f";
        for &v in f {
            s += &format!(" {}", v + 1);
        }
        s += "\n";
    }
    s
}

pub fn off(m: &Poly) -> String {
    let mut s = format!(
        "OFF\n# comment\n{} {} 0\n",
        m.positions.len(),
        m.faces.len()
    );
    for p in &m.positions {
        s += &format!("{:?} {:?} {:?}\n", p[0], p[1], p[2]);
    }
    for f in &m.faces {
        s += &f.len().to_string();
        for &v in f {
            s += &format!(" {v}");
        }
        s += "\n";
    }
    s
}

pub fn stl_ascii(m: &Poly) -> String {
    let mut s = String::from("solid test\n");
    for t in m.triangles() {
        s += "  facet normal 0 0 0\n    outer loop\n";
        for v in t {
            let p = m.positions[v];
            // f32 values, written so that they parse back to the same f32.
            s += &format!(
                "      vertex {:?} {:?} {:?}\n",
                p[0] as f32, p[1] as f32, p[2] as f32
            );
        }
        s += "    endloop\n  endfacet\n";
    }
    s + "endsolid test\n"
}

pub fn stl_binary(m: &Poly) -> Vec<u8> {
    let tris = m.triangles();
    let mut b = vec![0u8; 80];
    b[..5].copy_from_slice(b"solid"); // a header starting with "solid" must not fool the sniff
    b.extend((tris.len() as u32).to_le_bytes());
    for t in tris {
        b.extend([0u8; 12]); // zero normal
        for v in t {
            for c in m.positions[v] {
                b.extend((c as f32).to_le_bytes());
            }
        }
        b.extend([0u8; 2]);
    }
    b
}

fn ply_header(m: &Poly, format: &str) -> String {
    format!(
        "ply\nformat {format} 1.0\ncomment test\nelement vertex {}\nproperty float64 x\nproperty uchar red\nproperty double y\nproperty double z\nelement face {}\nproperty list uchar int vertex_indices\nproperty int flags\nelement edge 1\nproperty list ushort uint vertex_pair\nend_header\n",
        m.positions.len(),
        m.faces.len()
    )
}

pub fn ply_ascii(m: &Poly) -> String {
    let mut s = ply_header(m, "ascii");
    for p in &m.positions {
        s += &format!("{:?} 7 {:?} {:?}\n", p[0], p[1], p[2]);
    }
    for f in &m.faces {
        s += &f.len().to_string();
        for &v in f {
            s += &format!(" {v}");
        }
        s += " 0\n";
    }
    s + "2 0 1\n"
}

pub fn ply_binary(m: &Poly, little: bool) -> Vec<u8> {
    let format = if little {
        "binary_little_endian"
    } else {
        "binary_big_endian"
    };
    let mut b = ply_header(m, format).into_bytes();
    macro_rules! put {
        ($v:expr) => {
            if little {
                b.extend($v.to_le_bytes())
            } else {
                b.extend($v.to_be_bytes())
            }
        };
    }
    for p in &m.positions {
        put!(p[0]);
        b.push(7u8);
        put!(p[1]);
        put!(p[2]);
    }
    for f in &m.faces {
        b.push(f.len() as u8);
        for &v in f {
            put!(v as i32);
        }
        put!(0i32);
    }
    put!(2u16);
    put!(0u32);
    put!(1u32);
    b
}
