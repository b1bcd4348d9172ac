//! 3D experiments (to be written).
