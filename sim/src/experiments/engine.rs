//! The experiment engine: a job list run in parallel, in job order, sharded and merged.
//!
//! An [`Experiment`] supplies its jobs (the whole, unsharded list, in a fixed order) and how
//! one job becomes a [`Record`]. [`run`] runs the jobs of one [`Shard`] on the current rayon
//! pool and returns the records in job order, so the result is the same on any number of
//! threads; [`merge`] joins the [`Results`] of several shards into the result of the whole
//! experiment, refusing parts of another spec or sarbox version and jobs present twice with
//! different content.

use super::ExperimentError;
use super::seeds::Seeds;
use crate::VERSION;
use rayon::prelude::*;
use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};
use std::sync::atomic::{AtomicUsize, Ordering};
use thiserror::Error;

/// Shard `index` of `count`: the jobs whose global index is `index` mod `count`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Shard {
    /// Which shard, from 0.
    pub index: usize,
    /// How many shards.
    pub count: usize,
}

impl Shard {
    /// Shard `index` of `count` (needs `count >= 1` and `index < count`).
    pub fn new(index: usize, count: usize) -> Result<Self, ExperimentError> {
        if count == 0 || index >= count {
            return Err(ExperimentError::spec("shard", format!("{index}/{count} needs N >= 1 and 0 <= K < N (shards count from 0)")));
        }
        Ok(Self { index, count })
    }
    /// Parses `K/N`.
    pub fn parse(s: &str) -> Result<Self, ExperimentError> {
        let bad = |why: &str| ExperimentError::spec("shard", format!("`{s}`: {why}"));
        let (k, n) = s.split_once('/').ok_or_else(|| bad("expected K/N, e.g. 0/3"))?;
        let k = k.trim().parse().map_err(|_| bad("K is not a number"))?;
        let n = n.trim().parse().map_err(|_| bad("N is not a number"))?;
        Self::new(k, n)
    }
    /// True when job number `job` belongs to this shard.
    pub fn contains(&self, job: usize) -> bool {
        self.count > 0 && job % self.count == self.index
    }
}

/// The outcome of one job: small, serialisable, and enough to rebuild every table.
pub trait Record: Clone + Send + Serialize + DeserializeOwned {
    /// Global job index (in the unsharded job list).
    fn job(&self) -> usize;
    /// Hash of the record's deterministic content (the same job must always give the same).
    fn fingerprint(&self) -> u64;
    /// A short description for progress lines ("shrinking on one_peak, seed 3").
    fn describe(&self) -> String;
    /// The record with its wall-clock measurements zeroed (what must be equal across runs).
    fn without_timing(&self) -> Self;
}

/// An experiment kind: its jobs and how one job is run.
pub trait Experiment: Sync {
    /// One job's description.
    type Job: Sync;
    /// One job's outcome.
    type Record: Record;
    /// Every job of the whole experiment, in order (a job's index is its position).
    fn jobs(&self) -> Vec<Self::Job>;
    /// Runs job number `index`.
    fn run_job(&self, index: usize, job: &Self::Job) -> Result<Self::Record, ExperimentError>;
}

/// A finished job, as the progress callback sees it.
#[derive(Clone, Debug)]
pub struct JobDone {
    /// Jobs finished so far in this run (including this one).
    pub finished: usize,
    /// Jobs this run has in all.
    pub total: usize,
    /// [`Record::describe`] of the job.
    pub label: String,
}

/// Where the finished jobs of an experiment are kept as they finish, so an interrupted run can
/// resume without redoing them (the CLI keeps them in a file beside the output folder). Records
/// travel as JSON lines; a job is deterministic, so a kept record equals a recomputed one.
pub trait JobStore: Sync {
    /// The kept record of job `index` (JSON), if it finished in an earlier run.
    fn get(&self, index: usize) -> Option<String>;
    /// Keeps the record of job `index` (JSON).
    fn put(&self, index: usize, json: &str);
}

/// A [`JobStore`] that keeps nothing (every job runs).
#[derive(Clone, Copy, Debug, Default)]
pub struct NoStore;

impl JobStore for NoStore {
    fn get(&self, _index: usize) -> Option<String> {
        None
    }
    fn put(&self, _index: usize, _json: &str) {}
}

/// Runs the jobs of `shard` (all when None) in parallel on the current rayon pool; the
/// records come back in job order. `progress` is called from worker threads as jobs finish
/// (in completion order); the result does not depend on it.
pub fn run<E: Experiment>(exp: &E, shard: Option<Shard>, progress: &(dyn Fn(&JobDone) + Sync)) -> Result<Vec<E::Record>, ExperimentError> {
    run_stored(exp, shard, progress, &NoStore)
}

/// [`run`], taking the jobs `store` already holds from it and keeping every new one there.
pub fn run_stored<E: Experiment>(
    exp: &E,
    shard: Option<Shard>,
    progress: &(dyn Fn(&JobDone) + Sync),
    store: &dyn JobStore,
) -> Result<Vec<E::Record>, ExperimentError> {
    let jobs = exp.jobs();
    let mine: Vec<(usize, &E::Job)> = jobs.iter().enumerate().filter(|(i, _)| shard.is_none_or(|s| s.contains(*i))).collect();
    let total = mine.len();
    let finished = AtomicUsize::new(0);
    mine.par_iter()
        .map(|(i, job)| {
            let kept = store.get(*i).and_then(|j| serde_json::from_str::<E::Record>(&j).ok()).filter(|r| r.job() == *i);
            let r = match kept {
                Some(r) => r,
                None => {
                    let r = exp.run_job(*i, job)?;
                    if let Ok(j) = serde_json::to_string(&r) {
                        store.put(*i, &j);
                    }
                    r
                }
            };
            let n = finished.fetch_add(1, Ordering::Relaxed) + 1;
            progress(&JobDone { finished: n, total, label: r.describe() });
            Ok(r)
        })
        .collect()
}

/// What a spec must offer to be sharded and merged: its [`Seeds`], which hold the shard.
pub trait Spec: Clone + PartialEq + Serialize + DeserializeOwned {
    /// The seeds, seed base and shard.
    fn seeds(&self) -> &Seeds;
    /// The same, to change.
    fn seeds_mut(&mut self) -> &mut Seeds;
    /// The shard this spec runs (None = every job).
    fn shard(&self) -> Option<Shard> {
        self.seeds().shard
    }
    /// The same spec with another shard.
    fn with_shard(&self, shard: Option<Shard>) -> Self {
        let mut s = self.clone();
        s.seeds_mut().shard = shard;
        s
    }
}

/// What an experiment folder holds: the exact spec, the sarbox version and every record.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Results<S, R> {
    /// The sarbox version that produced the records.
    pub version: String,
    /// The exact spec (with its shard, if any).
    pub spec: S,
    /// Every record, in job order.
    pub records: Vec<R>,
}

impl<S, R: Record> Results<S, R> {
    /// Records of this sarbox version, sorted by job.
    pub fn new(spec: S, mut records: Vec<R>) -> Self {
        records.sort_by_key(|r| r.job());
        Self { version: VERSION.to_string(), spec, records }
    }
}

/// Why results cannot be merged.
#[derive(Debug, Error, PartialEq)]
pub enum MergeError {
    /// No results were given.
    #[error("nothing to merge")]
    Nothing,
    /// A part's spec differs from the first's in more than the shard.
    #[error("part {index} comes from a different spec (all but the shard must agree)")]
    DifferentSpec {
        /// Which part, from 0.
        index: usize,
    },
    /// A part was written by another sarbox version.
    #[error("part {index} has sarbox version {found}, part 0 has {expected}")]
    DifferentVersion {
        /// Which part, from 0.
        index: usize,
        /// Its version.
        found: String,
        /// The first part's version.
        expected: String,
    },
    /// One job appears twice with different content.
    #[error("job {job} is present twice with different results")]
    ConflictingJob {
        /// The job index.
        job: usize,
    },
}

/// Joins the results of shards of one experiment into the results of the unsharded spec.
/// A job present in several parts must have the same fingerprint (it is then kept once).
pub fn merge<S: Spec, R: Record>(parts: Vec<Results<S, R>>) -> Result<Results<S, R>, MergeError> {
    let first = parts.first().ok_or(MergeError::Nothing)?;
    let spec = first.spec.with_shard(None);
    let version = first.version.clone();
    let mut records = Vec::new();
    for (index, p) in parts.into_iter().enumerate() {
        if p.spec.with_shard(None) != spec {
            return Err(MergeError::DifferentSpec { index });
        }
        if p.version != version {
            return Err(MergeError::DifferentVersion { index, found: p.version, expected: version });
        }
        records.extend(p.records);
    }
    records.sort_by_key(|r: &R| r.job());
    for w in records.windows(2) {
        if w[0].job() == w[1].job() && w[0].fingerprint() != w[1].fingerprint() {
            return Err(MergeError::ConflictingJob { job: w[0].job() });
        }
    }
    records.dedup_by_key(|r| r.job());
    Ok(Results { version, spec, records })
}
