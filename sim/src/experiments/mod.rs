//! Experiments: the 2D sweep and comparison, the 3D comparison and the soak.

pub mod grid2d;
pub mod mission3d;
pub mod soak;
