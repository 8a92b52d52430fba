//! Arbitrary bytes through the state-file loader (`Engine::load_state`, the entry point of
//! `tsolid rerun`), as they are and resealed (header length and checksum rewritten, so that
//! mutations of a seed's payload reach the decoder); an accepted state must be a fixpoint of
//! save/load. The oracle is `tests/regressions/state_oracle.rs`.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    tsolid_fuzz::check_state_input(data);
});
