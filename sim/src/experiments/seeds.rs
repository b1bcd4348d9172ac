//! What every experiment spec shares: how many seeds it runs, the seed of seed number 0, the
//! shard of the job list it runs ([`Seeds`]), and for the 3D specs a list of labelled worlds
//! ([`validate_worlds`]). One definition and one check, so no spec can accept what another refuses.

use super::ExperimentError;
use super::engine::Shard;
use crate::world::World;
use serde::{Deserialize, Serialize};

/// The seeds of an experiment and the shard of its job list this spec runs.
///
/// Seed number `s` (0-based) is the seed `base + s` (wrapping), the same for every arm and
/// group, so runs of different arms on the same seed pair up.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Seeds {
    /// Seeds per arm and group (at least 1).
    pub count: u32,
    /// Seed of seed number 0.
    #[serde(default)]
    pub base: u64,
    /// Run only this shard of the job list (None = every job).
    #[serde(default)]
    pub shard: Option<Shard>,
}

impl Seeds {
    /// `count` seeds from 0, every job.
    pub const fn new(count: u32) -> Self {
        Self { count, base: 0, shard: None }
    }
    /// The seed of seed number `index`.
    pub fn seed(&self, index: u32) -> u64 {
        self.base.wrapping_add(u64::from(index))
    }
    /// Every (seed number, seed), in order.
    pub fn iter(&self) -> impl Iterator<Item = (u32, u64)> + use<> {
        let base = self.base;
        (0..self.count).map(move |s| (s, base.wrapping_add(u64::from(s))))
    }
    /// Checks at least one seed and a valid shard (one read from a file may say anything).
    pub fn validate(&self) -> Result<(), ExperimentError> {
        if self.count == 0 {
            return Err(ExperimentError::spec("seeds", "must be at least 1"));
        }
        self.shard.map_or(Ok(()), |s| Shard::new(s.index, s.count).map(|_| ()))
    }
}

/// Checks a 3D spec's labelled worlds: at least one, every label non-empty and unique (labels
/// name the tables' groups and the overrides' worlds), every world valid.
pub fn validate_worlds(worlds: &[(String, World)]) -> Result<(), ExperimentError> {
    if worlds.is_empty() {
        return Err(ExperimentError::spec("worlds", "needs at least one world"));
    }
    for (i, (label, w)) in worlds.iter().enumerate() {
        if label.is_empty() {
            return Err(ExperimentError::spec(format!("worlds[{i}]"), "the label is empty"));
        }
        if worlds[..i].iter().any(|(l, _)| l == label) {
            return Err(ExperimentError::spec(format!("worlds[{i}]"), format!("label {label:?} is used twice; labels must be unique")));
        }
        w.validate().map_err(|e| ExperimentError::spec(format!("worlds[{i}] ({label})"), e.to_string()))?;
    }
    Ok(())
}
