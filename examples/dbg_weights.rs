use tsolid::components::{BezierCell, BezierGeometry};
use tsolid::bezier::RationalBezier;
fn main() {
    let path = std::env::args().nth(1).unwrap();
    let (mesh, _) = tsolid::io::load_mesh(std::path::Path::new(&path)).unwrap();
    let mut c = tsolid::Config::paper_defaults();
    c.optimize.max_sweeps = 2;
    let mut e = tsolid::Engine::new(mesh, c).unwrap();
    e.run_until(tsolid::StageId::ExtractBezier).unwrap();
    println!("{:?}", e.resources().extraction_stats);
    let mut bad = std::collections::BTreeMap::new();
    let mut total = 0;
    for (cell, g) in e.world().query::<(&BezierCell, &BezierGeometry)>().iter() {
        total += 1;
        let b = RationalBezier { degrees: [3,3,3], weights: g.weights.clone(), weighted_points: g.weighted_points.clone() };
        let minw = g.weights.iter().cloned().fold(f64::INFINITY, f64::min);
        let r = b.cancel_zero_faces();
        let key = (format!("{:?}", cell.chart), cell.reconciled, r.is_ok(), minw <= 1e-13);
        *bad.entry(key).or_insert(0) += 1;
        if r.is_err() && bad.len() < 50 {
            let zeros: Vec<usize> = g.weights.iter().enumerate().filter(|(_, w)| **w <= 1e-13).map(|(i, _)| i).collect();
            if total % 50 == 0 { println!("fail {:?} zeros {:?}", cell, zeros); }
        }
    }
    println!("total {total}");
    for (k, v) in bad { println!("{k:?}: {v}"); }
}
