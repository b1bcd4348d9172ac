//! Leaf evaluations (rollouts) of the search POMDP.
