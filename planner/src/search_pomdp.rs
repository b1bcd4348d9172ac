//! The paper search POMDP.
