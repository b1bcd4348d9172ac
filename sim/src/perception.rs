//! perception (to be written).
