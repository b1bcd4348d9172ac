//! Referee: judges every flight step against the world's rules, independently of the planner
//! and of the navigator's own collision queries.
//!
//! [`RapierReferee`] is the mission's judge: rapier's collision pipeline over the world's rapier
//! sets ([`RapierWorld`]), the drone's swept capsule against fixed obstacles and moving vehicles,
//! its swept centre against the no-fly sensors active at the step's end. [`SceneReferee`] is the
//! parry scene's exact ball test at the new pose (what the first version of sarbox used); the
//! mission runs both and reports every step where they disagree, so a bug in either shows.

use super::events::ViolationKind;
use crate::physics::rapier_world::RapierWorld;
use crate::physics::scene::Scene;
use crate::world::World;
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

/// Rapier's verdict on the swept step: a collision with an obstacle or a vehicle, else the
/// first active no-fly volume the drone's centre passed through.
#[derive(Debug)]
pub struct RapierReferee<'a> {
    world: RapierWorld,
    scene: &'a Scene,
}

impl<'a> RapierReferee<'a> {
    /// A referee of `world` (built from the same `scene`), the drone starting at `start`.
    pub fn new(world: &World, scene: &'a Scene, start: Point3) -> Self {
        Self { world: RapierWorld::build(world, scene, start), scene }
    }
}

impl Referee for RapierReferee<'_> {
    fn check(&mut self, from: Point3, to: Point3, t_s: f64) -> Option<ViolationKind> {
        let v = self.world.judge(from, to, t_s);
        if v.obstacle.is_some() || v.vehicle.is_some() {
            Some(ViolationKind::Collision)
        } else {
            v.no_fly.map(|k| ViolationKind::NoFly(self.scene.no_fly()[k].name.clone()))
        }
    }
}
