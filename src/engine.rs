//! The engine: world, resources, config, revisions, profile, and the stage runner.

use std::sync::Arc;
use std::time::Instant;

use hecs::World;

use crate::access::{Data, Revisions};
use crate::config::Config;
use crate::error::Error;
use crate::mesh::InputMesh;
use crate::profile::Profile;
use crate::progress::{NoProgress, Progress};
use crate::report::InputInfo;
use crate::resources::Resources;
use crate::stage::{Ctx, Diagnostic, StageDesc, StageId};
use crate::systems;

/// Owns the T-mesh world and everything beside it, and runs the stages.
///
/// ```
/// # use tsolid::{Config, Engine, InputMesh, StageId};
/// # let mesh = tsolid::mesh::fixtures::icosphere(2);
/// let mut engine = Engine::new(mesh, Config::paper_defaults())?;
/// engine.run()?;
/// // Nothing changed: a stale run does nothing.
/// engine.run_stale()?;
/// assert_eq!(engine.profile().stats(StageId::ScreenMesh).runs, 1);
/// # Ok::<(), tsolid::Error>(())
/// ```
pub struct Engine {
    pub(crate) world: World,
    pub(crate) res: Resources,
    pub(crate) config: Config,
    pub(crate) revisions: Revisions,
    pub(crate) profile: Profile,
    pub(crate) pool: Option<Arc<rayon::ThreadPool>>,
    pub(crate) diagnostics: Vec<(StageId, Diagnostic)>,
    pub(crate) progress: Arc<dyn Progress>,
    pub(crate) input_info: Option<InputInfo>,
}

impl Engine {
    /// An engine for a validated mesh; the config is validated here.
    pub fn new(mesh: InputMesh, config: Config) -> Result<Engine, Error> {
        config.validate()?;
        Ok(Engine {
            world: World::new(),
            res: Resources::new(mesh),
            config,
            revisions: Revisions::new(),
            profile: Profile::default(),
            pool: None,
            diagnostics: Vec::new(),
            progress: Arc::new(NoProgress),
            input_info: None,
        })
    }

    /// Runs every stage inside `pool` (host tools keep control of their threads). Without a
    /// pool the caller's current rayon pool is used.
    pub fn with_thread_pool(mut self, pool: Arc<rayon::ThreadPool>) -> Engine {
        self.pool = Some(pool);
        self
    }

    /// [`Engine::with_thread_pool`] on an existing engine (e.g. one loaded from a state file).
    pub fn set_thread_pool(&mut self, pool: Arc<rayon::ThreadPool>) {
        self.pool = Some(pool);
    }

    /// Runs `f` inside the engine's thread pool (the caller's current pool without one):
    /// what a host does beside the stages, such as writing the outputs, keeps to the threads
    /// the stages have.
    pub fn install<R: Send>(&self, f: impl FnOnce() -> R + Send) -> R {
        in_pool(self.pool.as_deref(), f)
    }

    /// Installs a progress receiver (the CLI's progress bars); the default ignores progress.
    pub fn set_progress(&mut self, progress: Arc<dyn Progress>) {
        self.progress = progress;
    }

    /// Records where the input came from, for `report.json` and state files.
    pub fn set_input_info(&mut self, info: InputInfo) {
        self.input_info = Some(info);
    }

    /// Where the input came from, if the embedder said so (kept in state files).
    pub fn input_info(&self) -> Option<&InputInfo> {
        self.input_info.as_ref()
    }

    /// Runs every stage in order, stale or not.
    pub fn run(&mut self) -> Result<(), Error> {
        for desc in systems::STAGES {
            self.execute(desc)?;
        }
        Ok(())
    }

    /// Runs the stale stages in order up to and including `stage`.
    pub fn run_until(&mut self, stage: StageId) -> Result<(), Error> {
        for desc in systems::STAGES {
            if self.is_stale(desc.id) {
                self.execute(desc)?;
            }
            if desc.id == stage {
                break;
            }
        }
        Ok(())
    }

    /// Runs `from` (stale or not), then every stale stage after it up to and including `to`.
    /// Stages before `from` are left alone even when stale: their data comes from an earlier
    /// run, a state file, or an embedder's [`Engine::edit`] (e.g. an analytic surface map
    /// written into `Data::SURFACE_MAP` in place of the §3.1 mapping).
    pub fn run_span(&mut self, from: StageId, to: StageId) -> Result<(), Error> {
        for desc in systems::STAGES {
            if desc.id < from {
                continue;
            }
            if desc.id == from || self.is_stale(desc.id) {
                self.execute(desc)?;
            }
            if desc.id == to {
                break;
            }
        }
        Ok(())
    }

    /// [`Engine::run_span`] from `from` to the last stage.
    pub fn run_from(&mut self, from: StageId) -> Result<(), Error> {
        let last = StageId::ALL[StageId::ALL.len() - 1];
        self.run_span(from, last)
    }

    /// Runs exactly `stage` once, whether stale or not; fails with [`Error::NotComputed`] when
    /// data it reads has never been computed.
    pub fn run_stage(&mut self, stage: StageId) -> Result<(), Error> {
        self.execute(systems::desc(stage))
    }

    /// Runs, in order, exactly the stages whose inputs or config section changed since their
    /// last run (staleness cascades: a re-run stage bumps what it writes).
    pub fn run_stale(&mut self) -> Result<(), Error> {
        for desc in systems::STAGES {
            if self.is_stale(desc.id) {
                self.execute(desc)?;
            }
        }
        Ok(())
    }

    /// Replaces the config; stages whose section changed become stale.
    pub fn set_config(&mut self, config: Config) -> Result<(), Error> {
        config.validate()?;
        for desc in systems::STAGES {
            if (desc.config_changed)(&self.config, &config) {
                self.revisions.config_dirty[desc.id.index()] = true;
            }
        }
        self.config = config;
        Ok(())
    }

    /// Lets an embedder change data; every stage that reads a bit of `writes` becomes stale,
    /// so the next [`Engine::run_stale`] re-runs exactly the stages that depend on the change
    /// (and, through what they write, the stages after them). `writes` must name every bit
    /// whose data `f` changes.
    ///
    /// Moving one T-mesh node re-runs only the stages that read `NODE_PHYS`:
    ///
    /// ```
    /// # use tsolid::{Config, Data, Engine, StageId};
    /// # use tsolid::components::{BoundaryFlags, PhysCoord};
    /// # let mesh = tsolid::mesh::fixtures::icosphere(2);
    /// let mut engine = Engine::new(mesh, Config::paper_defaults())?;
    /// engine.run()?;
    /// // Nudge the physical position of the first interior node.
    /// engine.edit(Data::NODE_PHYS, |world, _resources| {
    ///     let mut query = world.query::<(&mut PhysCoord, &BoundaryFlags)>();
    ///     if let Some((p, _)) = query.iter().find(|(_, b)| b.is_empty()) {
    ///         p.0.x += 1e-3;
    ///     }
    /// });
    /// engine.run_stale()?;
    /// let runs = |s: StageId| engine.profile().stats(s).runs;
    /// // Upstream stages and the boundary projection (which does not read NODE_PHYS) kept
    /// // their results; relocation and the error measurement ran again.
    /// assert_eq!(runs(StageId::MapPatches), 1);
    /// assert_eq!(runs(StageId::SubdivideOctree), 1);
    /// assert_eq!(runs(StageId::ProjectBoundary), 1);
    /// assert_eq!(runs(StageId::RelocateInterior), 2);
    /// assert_eq!(runs(StageId::MeasureError), 2);
    /// # Ok::<(), tsolid::Error>(())
    /// ```
    pub fn edit<R>(&mut self, writes: Data, f: impl FnOnce(&mut World, &mut Resources) -> R) -> R {
        let out = f(&mut self.world, &mut self.res);
        self.revisions.mark_written(writes);
        out
    }

    /// Whether `stage` must run again.
    pub fn is_stale(&self, stage: StageId) -> bool {
        self.revisions.is_stale(stage, systems::desc(stage).reads)
    }

    /// The world (read-only; change it through [`Engine::edit`]).
    pub fn world(&self) -> &World {
        &self.world
    }

    /// The resources (read-only; change them through [`Engine::edit`]).
    pub fn resources(&self) -> &Resources {
        &self.res
    }

    /// The current config.
    pub fn config(&self) -> &Config {
        &self.config
    }

    /// The revision counters.
    pub fn revisions(&self) -> &Revisions {
        &self.revisions
    }

    /// Per-stage timing.
    pub fn profile(&self) -> &Profile {
        &self.profile
    }

    /// Clears the per-stage timing.
    pub fn reset_profile(&mut self) {
        self.profile = Profile::default();
    }

    /// Diagnostics of the last run of each stage, in pipeline order.
    pub fn diagnostics(&self) -> &[(StageId, Diagnostic)] {
        &self.diagnostics
    }

    fn execute(&mut self, desc: &StageDesc) -> Result<(), Error> {
        let missing = self.revisions.missing(desc.reads);
        if !missing.is_empty() {
            return Err(Error::NotComputed {
                stage: desc.id,
                missing,
            });
        }
        let start = Instant::now();
        let progress = Arc::clone(&self.progress);
        let mut ctx = Ctx {
            world: &mut self.world,
            res: &mut self.res,
            config: &self.config,
            progress: progress.as_ref(),
        };
        progress.stage_started(desc.id);
        let body = |ctx: &mut Ctx<'_>| {
            #[cfg(feature = "trace")]
            let _span = tracing::info_span!("stage", name = desc.id.name()).entered();
            ((desc.run)(ctx), crate::par::current_threads())
        };
        let (result, threads) = in_pool(self.pool.as_deref(), || body(&mut ctx));
        let wall = start.elapsed();
        progress.stage_finished(desc.id);
        let report = result.map_err(|source| Error::Stage {
            stage: desc.id,
            source,
        })?;
        self.profile.record(desc.id, wall, report.n_items, threads);
        self.profile.record_phases(desc.id, report.phases);
        self.revisions.mark_ran(desc.id, desc.writes);
        self.diagnostics.retain(|(s, _)| *s != desc.id);
        let at = self
            .diagnostics
            .iter()
            .position(|(s, _)| *s > desc.id)
            .unwrap_or(self.diagnostics.len());
        self.diagnostics
            .splice(at..at, report.diagnostics.into_iter().map(|d| (desc.id, d)));
        Ok(())
    }
}

/// Runs `f` inside `pool`, or on the caller's current pool without one: the stages and
/// [`Engine::install`] alike.
fn in_pool<R: Send>(pool: Option<&rayon::ThreadPool>, f: impl FnOnce() -> R + Send) -> R {
    match pool {
        Some(pool) => pool.install(f),
        None => f(),
    }
}
