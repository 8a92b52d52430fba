//! Pure numerical kernels and tables (no hecs).

pub mod bernstein;
pub mod bspline;
pub mod cube;
