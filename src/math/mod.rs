//! Pure numerical kernels and tables (no hecs).

pub mod cube;
