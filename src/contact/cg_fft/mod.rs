//! The fast non-Hertz solver: constrained conjugate gradients with the influence-matrix
//! product done by FFT.
//!
//! - [`operator`]: [`FftInfluence`], the product u = A p as a zero-padded FFT convolution
//!   (O(N log N) per product, O(N) memory) and the circulant preconditioner C^-1;
//! - [`solve`]: [`solve_cg`], the constrained CG iteration of Polonsky & Keer (1999) for a
//!   prescribed approach, force, or approach in series with a compliance;
//! - [`masked`]: [`solve_masked`], plain CG on a fixed contact set (the tangent stiffness);
//! - `lanes`: the CG's passes over the grid as fixed-order multi-lane sums (vectorised, AVX2
//!   when the CPU has it, the same bits either way);
//! - `pack`: the inverse transform's pack of row pairs, a transpose (AVX2 when the CPU has
//!   it, the same bits either way).

mod lanes;
pub mod masked;
pub mod operator;
mod pack;
pub mod solve;

pub use masked::solve_masked;
pub use operator::{FftInfluence, FftPlans};
pub use solve::{CgWorkspace, GridOutcome, IterativeSettings, solve_cg};
