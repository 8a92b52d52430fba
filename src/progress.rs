//! Progress reporting hook: stages tick, the embedder (the CLI) draws.
//!
//! The engine calls [`Progress::stage_started`] and [`Progress::stage_finished`] around every
//! stage; a stage announces a long loop with [`Progress::start`] (`len` steps), ticks it with
//! [`Progress::inc`] (from any thread) and closes it with [`Progress::finish`]. Every method
//! defaults to doing nothing, so the library depends on no terminal crate: the `tsolid` binary
//! installs an indicatif implementation with [`crate::Engine::set_progress`]. Progress never
//! changes results.

use crate::stage::StageId;

/// Receiver of progress events (all methods default to no-ops; must be callable from any
/// thread, since stages tick inside parallel loops).
pub trait Progress: Send + Sync {
    /// `stage` begins.
    fn stage_started(&self, _stage: StageId) {}
    /// `stage` ended (successfully or not).
    fn stage_finished(&self, _stage: StageId) {}
    /// A loop of `len` steps named `what` begins inside the current stage.
    fn start(&self, _what: &'static str, _len: u64) {}
    /// `n` more steps of the current loop are done.
    fn inc(&self, _n: u64) {}
    /// The current loop is done.
    fn finish(&self) {}
}

/// The default: ignores every event.
#[derive(Debug, Clone, Copy, Default)]
pub struct NoProgress;

impl Progress for NoProgress {}
