//! Referee: judges every flight step against the world's rules, independently of the planner
//! and of the navigator's own collision queries.
//!
//! [`RapierReferee`] is the mission's judge: rapier's collision pipeline over the world's rapier
//! sets ([`RapierWorld`]), the drone's swept capsule against fixed obstacles and moving vehicles,
//! its swept centre against the no-fly sensors active at the step's end. [`SceneReferee`] is the
//! parry scene's exact ball test at the new pose; the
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
        scene_verdict(self.scene, to, t_s)
    }
}

/// The scene's verdict on the drone ball at `to` at mission time `t_s`: an obstacle touched,
/// else the active no-fly volume its centre is in.
pub fn scene_verdict(scene: &Scene, to: Point3, t_s: f64) -> Option<ViolationKind> {
    if scene.intersects_obstacle(to) {
        Some(ViolationKind::Collision)
    } else {
        scene.in_no_fly(to, t_s).map(|k| ViolationKind::NoFly(scene.no_fly()[k].name.clone()))
    }
}

/// Rapier's verdict on the swept step: a collision with an obstacle or a vehicle, else the
/// first active no-fly volume the drone's centre passed through.
///
/// It owns its rapier sets and the no-fly volumes' names, and borrows nothing, so a mission
/// that owns its setup (a Python session) can own its referee too.
#[derive(Debug)]
pub struct RapierReferee {
    world: RapierWorld,
    no_fly_names: Vec<String>,
}

impl RapierReferee {
    /// A referee of `world` (built from the same `scene`), the drone starting at `start`.
    pub fn new(world: &World, scene: &Scene, start: Point3) -> Self {
        Self { world: RapierWorld::build(world, scene, start), no_fly_names: scene.no_fly().iter().map(|v| v.name.clone()).collect() }
    }
}

impl Referee for RapierReferee {
    fn check(&mut self, from: Point3, to: Point3, t_s: f64) -> Option<ViolationKind> {
        let v = self.world.judge(from, to, t_s);
        if v.obstacle.is_some() || v.vehicle.is_some() {
            Some(ViolationKind::Collision)
        } else {
            v.no_fly.map(|k| ViolationKind::NoFly(self.no_fly_names.get(k).cloned().unwrap_or_else(|| format!("no-fly volume {k}"))))
        }
    }
}
