//! User planners: a user's own [`Planner`] flown in a 3D comparison next to the built-in ones.

use crate::mission::MissionSetup;
use sarbox_planner::{Planner, PlannerError};

/// What builds a user planner for one mission: called once per job with the world's setup
/// (grid, scene, world, prior), so the planner can size itself to the world.
pub type BuildPlanner = dyn Fn(&MissionSetup) -> Result<Box<dyn Planner + Send>, PlannerError> + Send + Sync;

/// A user's own [`Planner`] entered into the comparison next to the built-in ones: paired on
/// the same worlds and seeds, flown by the same mission loop (fallback, planning-cost clock,
/// referee), reported in the same tables under `name`.
///
/// ```
/// use sarbox_planner::{Lawnmower, PlannerConfig, PlannerKind, Planner};
/// use sarbox_sim::experiments::mission3d::{Compare3dSpec, UserPlanner};
/// use sarbox_sim::world::World;
///
/// let world = World::from_str(include_str!("../../../../worlds/small.ron"), "small.ron")?;
/// // A user planner that is the built-in lawnmower under another name: it must fly exactly
/// // as the built-in one does, seed for seed.
/// let mine = UserPlanner::new("my_lawnmower", |setup| {
///     let cfg = PlannerConfig { kind: PlannerKind::Lawnmower, ..setup.world().planner_config() };
///     Ok(Box::new(Lawnmower::new(cfg)) as Box<dyn Planner + Send>)
/// });
/// let mut spec = Compare3dSpec::new(vec![("small".into(), world)], 2);
/// spec.planners = vec![PlannerKind::Lawnmower];
/// spec.user_planners = vec!["my_lawnmower".into()];
/// let records = sarbox_sim::experiments::mission3d::run_with(&spec, &[mine], &|_| {}, &sarbox_sim::experiments::engine::NoStore)?;
/// assert_eq!(records.len(), 4);
/// assert_eq!(records[2].arm, "my_lawnmower");
/// assert_eq!(records[0].fingerprint, records[2].fingerprint, "same planner, same seed, same flight");
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub struct UserPlanner {
    pub(super) name: String,
    pub(super) build: Box<BuildPlanner>,
}

impl UserPlanner {
    /// A user planner called `name` (its arm label), built for each mission by `build`.
    pub fn new(
        name: impl Into<String>,
        build: impl Fn(&MissionSetup) -> Result<Box<dyn Planner + Send>, PlannerError> + Send + Sync + 'static,
    ) -> Self {
        Self { name: name.into(), build: Box::new(build) }
    }
    /// The planner's name (arm label, `user_planners` entry).
    pub fn name(&self) -> &str {
        &self.name
    }
}

impl std::fmt::Debug for UserPlanner {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("UserPlanner").field("name", &self.name).finish_non_exhaustive()
    }
}

/// The names of `users`, for an error message.
pub(super) fn names_of(users: &[UserPlanner]) -> String {
    if users.is_empty() { "none".into() } else { users.iter().map(|u| format!("{:?}", u.name)).collect::<Vec<_>>().join(", ") }
}
