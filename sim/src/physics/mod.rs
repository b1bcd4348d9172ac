//! Physics: the collision scene built from a world, the kinematic quadrotor and the navigator
//! that flies it around obstacles. Geometry queries only; nothing here senses or plans.

pub mod navigator;
pub mod prism;
pub mod quadrotor;
pub mod scene;
