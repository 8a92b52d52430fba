//! The state-file fuzzing oracle, shared by the `state` fuzz target (`fuzz/src/lib.rs`
//! includes this file), the regression tests (`tests/regressions/main.rs`) and the smoke test
//! (`tests/fuzz_smoke.rs`).
//!
//! [`check_state`] loads bytes with `Engine::load_state` (the entry point of `tsolid rerun`).
//! A panic is a finding; so is an error with an empty message or one that blames the engine
//! instead of the file (exit code other than 1), and an accepted state that is not a fixpoint
//! of save/load: saving it must succeed, the saved bytes must load, and saving that engine
//! must give the same bytes again; its revision counters must have one entry per stage and no
//! stage has run in the fresh profile.
//!
//! A random mutation of a state file almost always fails the checksum, so
//! [`check_state_input`] also feeds a *resealed* copy (header length and checksum rewritten
//! for the bytes after the header) whenever the input starts with the magic and the current
//! format version: that copy reaches the payload decoder.

#![allow(dead_code)]

use tsolid::state::{self, FORMAT_VERSION, HEADER_LEN, MAGIC};
use tsolid::{Engine, Error, StageId};

/// What happened to one state input.
#[derive(Debug, Clone, PartialEq)]
pub enum StateOutcome {
    /// Rejected (the error's message).
    Rejected(String),
    /// Loaded; `canonical` says whether saving it again gave exactly the input bytes.
    Loaded {
        /// Re-saving reproduced the input byte for byte.
        canonical: bool,
    },
}

/// Loads `bytes` as a state file and checks the outcome; panics on any broken invariant.
pub fn check_state(bytes: &[u8]) -> StateOutcome {
    let engine = match Engine::load_state(bytes) {
        Ok(engine) => engine,
        Err(e) => {
            let message = e.to_string();
            assert!(!message.is_empty(), "empty state error message: {e:?}");
            assert!(
                matches!(e, Error::State(_)),
                "a bad state file must give a StateError, got {e:?}"
            );
            assert_eq!(e.exit_code(), 1, "a bad state file is exit code 1: {e}");
            return StateOutcome::Rejected(message);
        }
    };
    let revisions = engine.revisions();
    assert_eq!(revisions.ran_at.len(), StageId::ALL.len());
    for stage in StageId::ALL {
        let _ = engine.is_stale(*stage);
        assert_eq!(
            engine.profile().stats(*stage).runs,
            0,
            "{stage} ran on load"
        );
    }
    let mut saved = Vec::new();
    if let Err(e) = engine.save_state(&mut saved) {
        panic!("a loaded state cannot be saved again: {e}");
    }
    let again = match Engine::load_state(saved.as_slice()) {
        Ok(again) => again,
        Err(e) => panic!("a re-saved state does not load: {e}"),
    };
    let mut saved_again = Vec::new();
    if let Err(e) = again.save_state(&mut saved_again) {
        panic!("a twice-loaded state cannot be saved: {e}");
    }
    assert!(
        saved_again == saved,
        "save/load is not a fixpoint ({} vs {} bytes)",
        saved.len(),
        saved_again.len()
    );
    StateOutcome::Loaded {
        canonical: saved == bytes,
    }
}

/// `bytes` with the header's payload length and checksum rewritten for the bytes after the
/// header, when they start with the magic and this build's format version.
pub fn reseal(bytes: &[u8]) -> Option<Vec<u8>> {
    if bytes.len() < HEADER_LEN
        || bytes[..8] != MAGIC
        || bytes[8..12] != FORMAT_VERSION.to_le_bytes()
    {
        return None;
    }
    let mut out = bytes.to_vec();
    let payload_len = (bytes.len() - HEADER_LEN) as u64;
    out[24..32].copy_from_slice(&payload_len.to_le_bytes());
    let sum = state::checksum(&out[..32], &out[HEADER_LEN..]);
    out[32..40].copy_from_slice(&sum.to_le_bytes());
    Some(out)
}

/// What the `state` fuzz target does with one input: [`check_state`] on the bytes as they
/// are, then on the resealed copy (if any). Returns the outcome of the last check.
pub fn check_state_input(bytes: &[u8]) -> StateOutcome {
    let raw = check_state(bytes);
    match reseal(bytes) {
        Some(resealed) if resealed != bytes => check_state(&resealed),
        _ => raw,
    }
}
