//! The implicit solver: centred box scheme in space, generalized-α in time (paper §3).

pub mod numerics;

pub use numerics::Numerics;
