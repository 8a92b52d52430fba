//! Shared code of the fuzz targets: the oracle lives in `tests/regressions/oracle.rs` so that
//! the regression tests and the smoke test check exactly what the fuzzer checks.

#[path = "../../tests/regressions/oracle.rs"]
mod oracle;

pub use oracle::{check, Outcome};
