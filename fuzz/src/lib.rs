//! Shared code of the fuzz targets: the oracles live in `tests/regressions/oracle.rs` (mesh
//! readers) and `tests/regressions/state_oracle.rs` (state files) so that the regression
//! tests and the smoke test check exactly what the fuzzer checks.

#[path = "../../tests/regressions/oracle.rs"]
mod oracle;
#[path = "../../tests/regressions/state_oracle.rs"]
mod state_oracle;

pub use oracle::{check, Outcome};
pub use state_oracle::{check_state, check_state_input, reseal, StateOutcome};
