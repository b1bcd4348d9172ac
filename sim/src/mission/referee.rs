//! Referee: judges every flight step against the world's rules, independently of the planner.
//!
//! [`Referee`] is the seam for other judges (a rapier collision pipeline with no-fly sensors,
//! swept checks between poses); [`SceneReferee`] is today's: exact ball tests of the drone at
//! each new pose against the collision scene.

use super::events::ViolationKind;
use crate::physics::scene::Scene;
use sarbox_planner::Point3;

/// Judges the drone's motion after each flight step.
pub trait Referee {
    /// The rule the step from `from` to `to`, ending at mission time `t_s`, broke, if any.
    fn check(&mut self, from: Point3, to: Point3, t_s: f64) -> Option<ViolationKind>;
}

/// The drone ball at the new pose against the scene's obstacles, then its active no-fly volumes.
#[derive(Clone, Copy, Debug)]
pub struct SceneReferee<'a> {
    scene: &'a Scene,
}

impl<'a> SceneReferee<'a> {
    /// A referee of this scene.
    pub fn new(scene: &'a Scene) -> Self {
        Self { scene }
    }
}

impl Referee for SceneReferee<'_> {
    fn check(&mut self, _from: Point3, to: Point3, t_s: f64) -> Option<ViolationKind> {
        if self.scene.intersects_obstacle(to) {
            Some(ViolationKind::Collision)
        } else {
            self.scene.in_no_fly(to, t_s).map(|k| ViolationKind::NoFly(self.scene.no_fly()[k].name.clone()))
        }
    }
}
