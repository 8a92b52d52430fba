//! Pure numerical kernels and tables (no hecs).

pub mod bernstein;
pub mod bspline;
pub mod cube;
pub mod hex;
pub mod jacobian;
pub mod lbfgs;
pub mod lp;
