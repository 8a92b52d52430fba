//! Diagnostics of the T-spline stages on one mesh (zone size, conflicts, per-stage times).
//!
//! `cargo run --release --example spline_diag -- MESH [STATE_FILE]`: runs the pipeline up to
//! `optimize_quality` (or loads the state file if it exists, else writes it), then the three
//! spline stages, and prints the zone and timing figures.

use std::path::PathBuf;
use std::time::Instant;

use tsolid::{Config, Engine, InputMesh, StageId};

fn main() -> anyhow::Result<()> {
    let mut args = std::env::args().skip(1);
    let path = PathBuf::from(
        args.next()
            .unwrap_or_else(|| "tests/data/meshes/paper/duck_319.obj".into()),
    );
    let state = args.next().map(PathBuf::from);
    let mut engine = match state.as_ref().filter(|s| s.exists()) {
        Some(s) => Engine::load_state(std::fs::File::open(s)?)?,
        None => {
            let raw = tsolid::io::read_mesh(&path)?;
            let (mesh, _) = InputMesh::from_raw(raw)?;
            let mut c = Config::paper_defaults();
            c.optimize.max_sweeps = 5;
            c.optimize.allow_inverted = true;
            c.spline.enabled = true;
            let mut e = Engine::new(mesh, c)?;
            e.run_until(StageId::OptimizeQuality)?;
            if let Some(s) = &state {
                e.save_state(std::fs::File::create(s)?)?;
            }
            e
        }
    };
    for st in [
        StageId::BuildTspline,
        StageId::ExtractBezier,
        StageId::CertifyJacobians,
    ] {
        let t = Instant::now();
        engine.run_stage(st)?;
        println!("{}: {:.3} s", st.name(), t.elapsed().as_secs_f64());
        if st == StageId::BuildTspline {
            let m = engine.resources().tspline.as_ref().expect("tspline");
            println!("{:?}", m.summary);
        }
    }
    let res = engine.resources();
    let model = res.tspline.as_ref().expect("tspline");
    println!("{:?}", model.summary);
    let mut hist = std::collections::BTreeMap::new();
    for c in &model.topology.conflicts {
        *hist.entry(c.feature_distance).or_insert(0usize) += 1;
    }
    println!("conflict feature distance histogram: {hist:?}");
    let t = &model.topology;
    let els = t.placement.elements();
    let mut sides = vec![false; els.len()];
    for c in &t.conflicts {
        for &e in &c.face.elements {
            sides[e as usize] = true;
        }
    }
    println!(
        "elements on a conflicting face: {}",
        sides.iter().filter(|&&x| x).count()
    );
    let mut zh = std::collections::BTreeMap::new();
    for (e, el) in els.iter().enumerate() {
        let d = tsolid::tspline::cube_edge_distance(el.lo, el.hi, t.placement.side());
        let size = el.hi[0] - el.lo[0];
        let key = (
            format!("{:?}", el.chart).starts_with("Cube"),
            size.max(el.hi[1] - el.lo[1]).max(el.hi[2] - el.lo[2]),
            d,
        );
        let x = zh.entry(key).or_insert((0usize, 0usize));
        x.0 += 1;
        x.1 += usize::from(sides[e]);
    }
    for (k, v) in &zh {
        println!(
            "  cube {} size {} dist {}: {} elements, {} on a conflicting face",
            k.0, k.1, k.2, v.0, v.1
        );
    }
    let mut shown = 100;
    for c in &t.conflicts {
        if c.feature_distance < 131072 || shown >= 4 {
            continue;
        }
        shown += 1;
        let [a, b] = c.face.elements.map(|e| e as usize);
        println!(
            "face {:?} axis {} lo {:?} hi {:?} xf {:?} dist {}",
            c.face.elements, c.face.axis, c.face.lo, c.face.hi, c.face.xform, c.feature_distance
        );
        println!(
            "  A {:?} {:?} {:?}   B {:?} {:?} {:?}",
            els[a].chart, els[a].lo, els[a].hi, els[b].chart, els[b].lo, els[b].hi
        );
        for f in c.functions.iter().take(3) {
            let nd = &t.nodes[f.node as usize];
            println!(
                "  fn {} {:?} kind {:?} {:?} pos {:?} iv {:?}",
                f.node, f.kind, nd.kind, nd.chart, nd.position, t.intervals[f.node as usize]
            );
            for &e in &[a, b] {
                if let Some(x) = t.ien[e].iter().find(|x| x.node == f.node) {
                    println!("     in {e}: knots {:?} xf {:?}", x.knots, x.xform);
                }
            }
        }
    }
    println!("{:?}", res.extraction_stats);
    let mut bad = 0;
    for (c, g) in engine
        .world()
        .query::<(
            &tsolid::components::BezierCell,
            &tsolid::components::BezierGeometry,
        )>()
        .iter()
    {
        let b = g.to_rational();
        if b.cancel_zero_faces().is_err() {
            bad += 1;
            if bad <= 3 {
                let zeros: Vec<usize> = (0..64).filter(|&j| b.weights[j] <= 0.0).collect();
                println!(
                    "zero-weight cell {} element {} {:?} lo {:?} hi {:?} reconciled {} zero slots {:?}",
                    c.order, c.element, c.chart, c.lo, c.hi, c.reconciled, zeros
                );
                let t = &model.topology;
                let el = &t.placement.elements()[c.element as usize];
                println!("   element box {:?} {:?}", el.lo, el.hi);
                for a in &t.ien[c.element as usize] {
                    let nd = &t.nodes[a.node as usize];
                    let odd = (0..3).any(|k| {
                        let kn = a.knots[k];
                        (kn[0] < el.lo[k] && el.lo[k] == -t.placement.c_units())
                            || (kn[0] == kn[3] && kn[3] < kn[4])
                            || (kn[1] == kn[4] && kn[0] < kn[1])
                    });
                    if odd {
                        println!(
                            "   fn {} {:?} {:?} pos {:?} knots {:?} xf {:?}",
                            a.node, nd.kind, nd.chart, nd.position, a.knots, a.xform
                        );
                    }
                }
            }
        }
    }
    println!("cells failing boundary cancellation: {bad}");
    let mut neg = [[0usize; 2]; 2];
    for (c, q) in engine
        .world()
        .query::<(
            &tsolid::components::BezierCell,
            &tsolid::components::BezierQuality,
        )>()
        .iter()
    {
        neg[usize::from(c.reconciled)][usize::from(q.gauss_min < 0.0)] += 1;
    }
    println!("[outside zone, zone] x [gauss >= 0, gauss < 0]: {neg:?}");
    if let Some(r) = &res.bezier_report {
        println!(
            "bezier: {} elements, worst {:.4}, best {:.4}, negative {}, certified {} / not {} / inverted {}, zone {}",
            r.elements, r.worst, r.best, r.negative, r.certified_positive, r.not_certified, r.proven_inverted, r.irregular_zone
        );
    }
    Ok(())
}
