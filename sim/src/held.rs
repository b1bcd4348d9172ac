//! A value a stepped run holds for its whole life: borrowed from the caller, or shared with it.

use std::ops::Deref;
use std::sync::Arc;

/// Borrowed (a run inside one call: the CLI, an experiment job) or shared through an `Arc`
/// (a session that keeps its run between calls, such as a Python environment, where a borrow
/// could not outlive the call that made it).
#[derive(Debug)]
pub(crate) enum Held<'a, T> {
    /// Borrowed for the run's lifetime.
    Borrowed(&'a T),
    /// Shared with the caller.
    Shared(Arc<T>),
}

impl<T> Deref for Held<'_, T> {
    type Target = T;
    fn deref(&self) -> &T {
        match self {
            Held::Borrowed(t) => t,
            Held::Shared(t) => t,
        }
    }
}
