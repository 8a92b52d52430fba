//! The `tsolid` command line: `build`, `rerun`, `check`, `stages`, `table1`.
//!
//! Exit codes: 0 success, 1 input defect (bad mesh or unreadable file, or a resource limit
//! such as `--max-elements` that this input exceeds), 2 usage or config error, 3 internal error.

use std::io::IsTerminal as _;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::Arc;

use anyhow::Context as _;
use clap::{Parser, Subcommand};
use tsolid::io::OutputBody;
use tsolid::report::{self, InputInfo};
use tsolid::{Config, Engine, Error, InputMesh, MeshReport};

/// The bundled model `tsolid build` processes when no mesh is given: the closed Stanford
/// bunny at the paper's Table-1 size (4,833 vertices, 9,662 triangles).
const BUNDLED_MODEL: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/tests/data/meshes/paper/bunny_4833.obj"
);

#[derive(Parser)]
#[command(
    name = "tsolid",
    version,
    about = "Solid rational tricubic T-splines with Bézier extraction from closed genus-zero triangle meshes"
)]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
}

#[derive(Subcommand)]
enum Command {
    /// Run the pipeline on a mesh (default: the bundled bunny) and write the outputs.
    Build(BuildArgs),
    /// Load a state file written by `build --save-state`, change config values, re-run a
    /// stage and every stale stage after it, and write the same outputs as `build`.
    Rerun(RerunArgs),
    /// Validate a mesh and print its summary (exit 1 with the named defect on bad input).
    Check {
        /// OBJ, OFF, STL (ASCII or binary) or PLY (ASCII or binary) file.
        mesh: PathBuf,
    },
    /// List the stages in order with what each reads and writes.
    Stages,
    /// Reproduce the paper's Table 1: run the five paper-sized meshes of DIR with the spline
    /// stages on and print the measured figures beside the published ones (Markdown).
    Table1(Table1Args),
}

#[derive(clap::Args)]
struct Table1Args {
    /// Folder holding duck_319.obj, fish_2674.obj, egea_4500.obj, bunny_4833.obj and
    /// cow_3661.obj (e.g. tests/data/meshes/paper).
    dir: PathBuf,
    /// Set any config value for every run, e.g. `--set optimize.max_sweeps=3` (repeatable;
    /// `spline.enabled` is always true).
    #[arg(long = "set", value_name = "SECTION.KEY=VALUE")]
    set: Vec<String>,
    /// Also write the Markdown table to this file.
    #[arg(short, long, value_name = "OUT_MD")]
    out: Option<PathBuf>,
    /// Also write the table as JSON to this file.
    #[arg(long, value_name = "OUT_JSON")]
    json: Option<PathBuf>,
    /// Worker threads (default: all cores).
    #[arg(long)]
    threads: Option<usize>,
    /// No progress bars or per-model lines (the table is still printed).
    #[arg(long, short)]
    quiet: bool,
}

#[derive(clap::Args, Default)]
struct BuildArgs {
    /// Input mesh (OBJ, OFF, STL, PLY). Default: the bundled paper-sized bunny.
    mesh: Option<PathBuf>,
    /// Output directory.
    #[arg(short, long, default_value = "out")]
    out: PathBuf,
    /// Worker threads (default: all cores).
    #[arg(long)]
    threads: Option<usize>,
    /// Input-vertex indices (0-based, as `tsolid check` counts them) of the cube corners
    /// C0..C7 in VTK hexahedron order: (0,0,0) (1,0,0) (1,1,0) (0,1,0) (0,0,1) (1,0,1) (1,1,1)
    /// (0,1,1), comma-separated (`--corners 247,45,78,255,217,0,53,231`). Default: automatic
    /// selection.
    #[arg(long, value_name = "I0,..,I7", value_delimiter = ',', num_args = 1)]
    corners: Option<Vec<u32>>,
    /// Surface tolerance ε of the octree refinement, relative to the bounding-box diagonal
    /// (config `refine.eps`).
    #[arg(long, allow_hyphen_values = true)]
    eps: Option<f64>,
    /// Deepest octree level (config `refine.max_level`): a coarser T-mesh of the same
    /// construction.
    #[arg(long)]
    max_level: Option<u8>,
    /// Element budget of the octree refinement (config `refine.max_elements`): refinement
    /// stops with a named error when ε would need more.
    #[arg(long)]
    max_elements: Option<u64>,
    /// Refuse input files larger than this many bytes before reading them (default 2 GiB).
    #[arg(long, value_name = "BYTES")]
    max_input_bytes: Option<u64>,
    /// Print the per-stage profile table.
    #[arg(long)]
    profile: bool,
    /// Print nothing but errors.
    #[arg(long, short)]
    quiet: bool,
    /// Continue on self-intersecting input (reported as a diagnostic) instead of rejecting it.
    #[arg(long)]
    allow_self_intersections: bool,
    /// Write a Chrome/Perfetto timeline (one span per stage) to this file.
    #[cfg(feature = "trace")]
    #[arg(long, value_name = "FILE")]
    trace: Option<PathBuf>,
    /// Set any config value, e.g. `--set mesh.self_intersections=warn` (repeatable).
    #[arg(long = "set", value_name = "SECTION.KEY=VALUE")]
    set: Vec<String>,
    /// Also write the engine state after the run to this file (for `tsolid rerun`).
    #[arg(long, value_name = "FILE")]
    save_state: Option<PathBuf>,
}

#[derive(clap::Args)]
struct RerunArgs {
    /// State file written by `tsolid build --save-state`.
    state: PathBuf,
    /// The stage to re-run from (it always runs; later stages run when stale). Names as
    /// `tsolid stages` prints them.
    #[arg(long, value_name = "STAGE", value_parser = stage_parser())]
    from: String,
    /// Change a config value before re-running, e.g. `--set refine.eps=0.01` (repeatable).
    #[arg(long = "set", value_name = "SECTION.KEY=VALUE")]
    set: Vec<String>,
    /// Output directory.
    #[arg(short, long, default_value = "out")]
    out: PathBuf,
    /// Worker threads (default: all cores).
    #[arg(long)]
    threads: Option<usize>,
    /// Print the per-stage profile table (only the stages that re-ran have runs).
    #[arg(long)]
    profile: bool,
    /// Print nothing but errors.
    #[arg(long, short)]
    quiet: bool,
    /// Write the engine state after the re-run to this file.
    #[arg(long, value_name = "FILE")]
    save_state: Option<PathBuf>,
}

fn stage_parser() -> clap::builder::PossibleValuesParser {
    clap::builder::PossibleValuesParser::new(tsolid::StageId::ALL.iter().map(|s| s.name()))
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command.unwrap_or(Command::Build(BuildArgs::default())) {
        Command::Build(args) => build(&args),
        Command::Rerun(args) => rerun(&args),
        Command::Check { mesh } => check(&mesh),
        Command::Stages => {
            stages();
            Ok(())
        }
        Command::Table1(args) => table1(&args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(err) => {
            eprintln!("error: {err:#}");
            let code = err
                .chain()
                .find_map(|cause| {
                    cause
                        .downcast_ref::<Error>()
                        .map(Error::exit_code)
                        .or_else(|| {
                            cause
                                .downcast_ref::<tsolid::table1::Table1Error>()
                                .map(tsolid::table1::Table1Error::exit_code)
                        })
                })
                .unwrap_or(3);
            ExitCode::from(code as u8)
        }
    }
}

fn load(path: &Path, options: &tsolid::io::ReadOptions) -> anyhow::Result<(InputMesh, MeshReport)> {
    tsolid::io::load_mesh_with(path, options)
        .with_context(|| format!("{} is not a usable mesh", path.display()))
}

fn build(args: &BuildArgs) -> anyhow::Result<()> {
    let mesh_path = args
        .mesh
        .clone()
        .unwrap_or_else(|| PathBuf::from(BUNDLED_MODEL));
    let mut config = Config::paper_defaults();
    if args.allow_self_intersections {
        config.mesh.self_intersections = tsolid::config::SelfIntersectionPolicy::Warn;
    }
    if let Some(corners) = &args.corners {
        let corners: [u32; 8] = corners.as_slice().try_into().map_err(|_| {
            Error::Config(tsolid::ConfigError::BadCorners {
                reason: format!("--corners needs 8 vertex indices, got {}", corners.len()),
            })
        })?;
        config.corners.corners = Some(corners);
    }
    if let Some(eps) = args.eps {
        config.refine.eps = eps;
    }
    if let Some(level) = args.max_level {
        config.refine.max_level = level;
    }
    if let Some(n) = args.max_elements {
        config.refine.max_elements = n;
    }
    apply_sets(&mut config, &args.set)?;
    config.validate().map_err(Error::from)?;
    let read_options = tsolid::io::ReadOptions {
        max_bytes: args
            .max_input_bytes
            .unwrap_or(tsolid::io::DEFAULT_MAX_BYTES),
    };
    let (mesh, mesh_report) = load(&mesh_path, &read_options)?;
    if !args.quiet {
        println!(
            "{}: {} vertices, {} triangles, bbox diagonal {:.6}",
            mesh_path.display(),
            mesh.n_vertices(),
            mesh.n_triangles(),
            mesh.diagonal()
        );
        for d in &mesh_report.diagnostics {
            println!("  note: {d}");
        }
    }
    #[cfg(feature = "trace")]
    let _trace_guard = args.trace.as_ref().map(|path| {
        use tracing_subscriber::prelude::*;
        let (layer, guard) = tracing_chrome::ChromeLayerBuilder::new()
            .file(path)
            .include_args(true)
            .build();
        tracing_subscriber::registry().with(layer).init();
        guard
    });
    let mut engine = Engine::new(mesh, config)?;
    engine.set_input_info(InputInfo {
        file: mesh_path.display().to_string(),
        mesh_report,
    });
    configure(&mut engine, args.threads, args.quiet)?;
    let run = engine.run();
    noted(&engine, args.quiet, run)
        .with_context(|| format!("{} could not be processed", mesh_path.display()))?;
    finish(
        &engine,
        &Outputs {
            dir: &args.out,
            save_state: args.save_state.as_deref(),
            quiet: args.quiet,
            profile: args.profile,
        },
    )
}

/// Applies `section.key=value` assignments (validated).
fn apply_sets(config: &mut Config, sets: &[String]) -> anyhow::Result<()> {
    for assignment in sets {
        let (key, value) = assignment.split_once('=').ok_or_else(|| {
            Error::Config(tsolid::ConfigError::UnknownKey {
                key: assignment.clone(),
            })
        })?;
        config.set(key, value).map_err(Error::from)?;
    }
    Ok(())
}

/// Thread pool and progress bars.
fn configure(engine: &mut Engine, threads: Option<usize>, quiet: bool) -> anyhow::Result<()> {
    if let Some(n) = threads {
        let pool = tsolid::par::thread_pool(n).context("cannot start the thread pool")?;
        engine.set_thread_pool(pool);
    }
    if !quiet && std::io::stderr().is_terminal() {
        engine.set_progress(Arc::new(bars::Bars::default()));
    }
    Ok(())
}

/// Where and what [`finish`] writes.
struct Outputs<'a> {
    dir: &'a Path,
    save_state: Option<&'a Path>,
    quiet: bool,
    profile: bool,
}

/// Writes the outputs of a run (`build` and `rerun` alike), each atomically: patches.vtu and
/// cube_map.obj once the map exists, tmesh.vtu once the T-mesh exists, report.json, and the
/// state file when asked; then prints the summary.
fn finish(engine: &Engine, out: &Outputs<'_>) -> anyhow::Result<()> {
    let info = engine.input_info().cloned().unwrap_or_else(|| InputInfo {
        file: String::new(),
        mesh_report: MeshReport::default(),
    });
    let report = report::build(engine, &info);
    let text = serde_json::to_string_pretty(&report).context("cannot serialise the report")?;
    let rendered = tsolid::io::run_outputs(engine)?;
    let skipped = rendered.skipped;
    let mut outputs: Vec<(PathBuf, OutputBody<'_>)> = rendered
        .files
        .into_iter()
        .map(|(name, body)| (out.dir.join(name), body))
        .collect();
    outputs.push((
        out.dir.join("report.json"),
        OutputBody::Bytes(text.into_bytes()),
    ));
    if let Some(path) = out.save_state {
        let mut bytes = Vec::new();
        engine.save_state(&mut bytes)?;
        outputs.push((path.to_path_buf(), OutputBody::Bytes(bytes)));
    }
    // All or none: every file is written to a temporary file first, then all are renamed
    // (inside the engine's pool: `tspline.iga` is formatted in parallel).
    engine
        .install(|| tsolid::io::write_files_atomic(&outputs))
        .map_err(|(path, source)| Error::Write { path, source })?;
    for why in &skipped {
        eprintln!("warning: {why}");
    }
    if !out.quiet {
        print_notes(engine);
        if let Some(stats) = &engine.resources().surface_stats {
            println!(
                "  surface: area {:.6e}, volume {:.6e}, edges {:.3e}..{:.3e}, min triangle quality {:.4}",
                stats.area, stats.volume, stats.edge_length[0], stats.edge_length[1], stats.min_quality
            );
        }
        for (path, _) in &outputs {
            println!("wrote {}", path.display());
        }
    }
    if out.profile {
        println!("{}", engine.profile());
    }
    Ok(())
}

/// Prints the stages' diagnostics (on stdout; after a failure they say what the stages before
/// it noticed, e.g. the octree's `refine_level_cap` before an inverted T-mesh).
fn print_notes(engine: &Engine) {
    for (stage, d) in engine.diagnostics() {
        println!("  note ({stage}): {d}");
    }
}

/// `run` as it is; when it failed (and not `quiet`), the notes of the stages before the
/// failure are printed first.
fn noted(engine: &Engine, quiet: bool, run: Result<(), Error>) -> Result<(), Error> {
    if run.is_err() && !quiet {
        print_notes(engine);
    }
    run
}

fn rerun(args: &RerunArgs) -> anyhow::Result<()> {
    let from = tsolid::StageId::from_name(&args.from)
        .ok_or_else(|| anyhow::anyhow!("unknown stage {:?}", args.from))?;
    let file = std::fs::File::open(&args.state)
        .map_err(|e| Error::State(tsolid::StateError::Io(e.to_string())))
        .with_context(|| format!("cannot open {}", args.state.display()))?;
    let mut engine = Engine::load_state(std::io::BufReader::new(file))
        .with_context(|| format!("{} is not a usable state file", args.state.display()))?;
    let mut config = engine.config().clone();
    apply_sets(&mut config, &args.set)?;
    engine.set_config(config)?;
    configure(&mut engine, args.threads, args.quiet)?;
    let stale_before: Vec<&str> = tsolid::StageId::ALL
        .iter()
        .filter(|&&s| s < from && engine.is_stale(s))
        .map(|s| s.name())
        .collect();
    if !stale_before.is_empty() {
        eprintln!(
            "warning: stages before {from} are stale and will not run: {} (re-run from the first of them for consistent outputs)",
            stale_before.join(", ")
        );
    }
    if !args.quiet {
        println!("{}: re-running from {from}", args.state.display());
    }
    let run = engine.run_from(from);
    noted(&engine, args.quiet, run)?;
    finish(
        &engine,
        &Outputs {
            dir: &args.out,
            save_state: args.save_state.as_deref(),
            quiet: args.quiet,
            profile: args.profile,
        },
    )
}

fn check(path: &Path) -> anyhow::Result<()> {
    let (mesh, mesh_report) = load(path, &tsolid::io::ReadOptions::default())?;
    let mut config = Config::paper_defaults();
    // `check` reports intersections instead of stopping at them.
    config.mesh.self_intersections = tsolid::config::SelfIntersectionPolicy::Warn;
    let mut engine = Engine::new(mesh, config)?;
    engine.run_until(tsolid::StageId::ScreenMesh)?;
    let res = engine.resources();
    let mesh = &res.input_mesh;
    let euler =
        mesh.n_vertices() as i64 - mesh.topology.n_edges() as i64 + mesh.n_triangles() as i64;
    println!("file:      {}", path.display());
    println!("vertices:  {}", mesh.n_vertices());
    println!("edges:     {}", mesh.topology.n_edges());
    println!("triangles: {}", mesh.n_triangles());
    println!(
        "genus:     {} (Euler characteristic {euler})",
        (2 - euler) / 2
    );
    println!(
        "bbox:      [{:.6}, {:.6}, {:.6}] .. [{:.6}, {:.6}, {:.6}] (diagonal {:.6})",
        mesh.bbox[0].x,
        mesh.bbox[0].y,
        mesh.bbox[0].z,
        mesh.bbox[1].x,
        mesh.bbox[1].y,
        mesh.bbox[1].z,
        mesh.diagonal()
    );
    if let Some(stats) = &res.surface_stats {
        println!("area:      {:.6e}", stats.area);
        println!("volume:    {:.6e}", stats.volume);
        println!("quality:   min {:.4}", stats.min_quality);
        println!(
            "self-intersecting triangle pairs: {}",
            stats.self_intersecting_pairs
        );
    }
    for d in &mesh_report.diagnostics {
        println!("note: {d}");
    }
    for (stage, d) in engine.diagnostics() {
        println!("note ({stage}): {d}");
    }
    let rejected = res
        .surface_stats
        .as_ref()
        .is_some_and(|s| s.self_intersecting_pairs > 0);
    if rejected {
        let stats = res.surface_stats.as_ref().map(|s| {
            (
                s.self_intersecting_pairs,
                s.first_intersecting_pairs.clone(),
            )
        });
        if let Some((count, first)) = stats {
            return Err(Error::InvalidInput(tsolid::InputDefect::SelfIntersections {
                count,
                first,
            })
            .into());
        }
    }
    println!("ok: closed genus-0 2-manifold, outward oriented");
    Ok(())
}

/// `tsolid table1`: exit 0 when every model ran, 3 when some failed (their rows say why, the
/// table is still printed and written), 1 when a mesh file is missing, 2 for a bad `--set`.
fn table1(args: &Table1Args) -> anyhow::Result<()> {
    let mut config = Config::paper_defaults();
    config.spline.enabled = true;
    apply_sets(&mut config, &args.set)?;
    let pool = args
        .threads
        .map(tsolid::par::thread_pool)
        .transpose()
        .context("cannot start the thread pool")?;
    let bars = !args.quiet && std::io::stderr().is_terminal();
    let mut prepare = |engine: &mut Engine| {
        if let Some(pool) = &pool {
            engine.set_thread_pool(Arc::clone(pool));
        }
        if bars {
            engine.set_progress(Arc::new(bars::Bars::default()));
        }
        if !args.quiet {
            if let Some(info) = engine.input_info() {
                eprintln!("table1: running {}", info.file);
            }
        }
    };
    let table = tsolid::table1::run(
        &args.dir,
        &tsolid::table1::PAPER_TABLE_1,
        &config,
        &mut prepare,
    )?;
    let markdown = table.to_markdown();
    print!("{markdown}");
    if let Some(path) = &args.out {
        tsolid::io::write_atomic(path, markdown.as_bytes()).map_err(|source| Error::Write {
            path: path.clone(),
            source,
        })?;
    }
    if let Some(path) = &args.json {
        let text =
            serde_json::to_string_pretty(&table.to_json()).context("cannot serialise the table")?;
        tsolid::io::write_atomic(path, text.as_bytes()).map_err(|source| Error::Write {
            path: path.clone(),
            source,
        })?;
    }
    let failed = table.failures();
    if failed > 0 {
        anyhow::bail!("{failed} of {} models failed", table.rows.len());
    }
    Ok(())
}

fn stages() {
    println!("{:<20} {:<10} {:<40} writes", "stage", "kind", "reads");
    for desc in tsolid::systems::STAGES {
        println!(
            "{:<20} {:<10} {:<40} {}",
            desc.id.name(),
            format!("{:?}", desc.kind).to_lowercase(),
            desc.reads.names().join(","),
            desc.writes.names().join(",")
        );
        println!("{:<20} {}", "", desc.summary);
    }
}

/// indicatif progress bars on stderr: a spinner per stage that shows up only once the stage
/// has run for [`bars::DELAY`], turned into a bar while the stage reports a loop.
mod bars {
    use std::sync::atomic::{AtomicBool, Ordering};
    use std::sync::{Arc, Mutex};
    use std::thread::JoinHandle;
    use std::time::Duration;

    use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
    use tsolid::{Progress, StageId};

    /// Stages shorter than this never draw.
    pub const DELAY: Duration = Duration::from_millis(500);

    struct Current {
        bar: ProgressBar,
        done: Arc<AtomicBool>,
        reveal: JoinHandle<()>,
    }

    /// The CLI's [`Progress`] receiver.
    #[derive(Default)]
    pub struct Bars {
        current: Mutex<Option<Current>>,
    }

    fn spinner(bar: &ProgressBar) {
        if let Ok(style) = ProgressStyle::with_template("{spinner} {prefix:<18} {msg} {elapsed}") {
            bar.set_style(style);
        }
    }

    impl Bars {
        fn bar(&self) -> Option<ProgressBar> {
            let current = self.current.lock().unwrap_or_else(|p| p.into_inner());
            current.as_ref().map(|c| c.bar.clone())
        }
    }

    impl Progress for Bars {
        fn stage_started(&self, stage: StageId) {
            let bar = ProgressBar::with_draw_target(None, ProgressDrawTarget::hidden());
            spinner(&bar);
            bar.set_prefix(stage.name());
            let done = Arc::new(AtomicBool::new(false));
            let reveal = {
                let (bar, done) = (bar.clone(), Arc::clone(&done));
                std::thread::spawn(move || {
                    std::thread::park_timeout(DELAY);
                    if !done.load(Ordering::Acquire) {
                        bar.set_draw_target(ProgressDrawTarget::stderr());
                        bar.enable_steady_tick(Duration::from_millis(100));
                    }
                })
            };
            let mut current = self.current.lock().unwrap_or_else(|p| p.into_inner());
            *current = Some(Current { bar, done, reveal });
        }

        fn stage_finished(&self, _stage: StageId) {
            let taken = self
                .current
                .lock()
                .unwrap_or_else(|p| p.into_inner())
                .take();
            if let Some(c) = taken {
                c.done.store(true, Ordering::Release);
                c.reveal.thread().unpark();
                let _ = c.reveal.join();
                c.bar.finish_and_clear();
            }
        }

        fn start(&self, what: &'static str, len: u64) {
            if let Some(bar) = self.bar() {
                if let Ok(style) = ProgressStyle::with_template(
                    "{spinner} {prefix} {msg} [{wide_bar}] {pos}/{len} {elapsed}",
                ) {
                    bar.set_style(style.progress_chars("=> "));
                }
                bar.set_position(0);
                bar.set_length(len);
                bar.set_message(what);
            }
        }

        fn inc(&self, n: u64) {
            if let Some(bar) = self.bar() {
                bar.inc(n);
            }
        }

        fn finish(&self) {
            if let Some(bar) = self.bar() {
                spinner(&bar);
                bar.set_message("");
            }
        }
    }
}
