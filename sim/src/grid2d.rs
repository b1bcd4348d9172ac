//! grid2d (to be written).
