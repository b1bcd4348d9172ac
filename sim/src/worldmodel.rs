//! worldmodel (to be written).
