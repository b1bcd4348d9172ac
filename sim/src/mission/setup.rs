//! Everything a mission needs that depends on the world only, built once and shared by every
//! seed and planner that flies it.

use super::error::MissionError;
use super::flight::Mission;
use super::report::{MissionReport, ReportRecorder};
use super::session::SearchSession;
use super::{EndReason, MissionSink};
use crate::clock::PlanningClock;
use crate::metrics::cop::Cop;
use crate::physics::navigator::NavigatorConfig;
use crate::physics::quadrotor::QuadrotorLimits;
use crate::physics::scene::Scene;
use crate::sensing::camera::{Camera, CoverageSampling};
use crate::sensing::perception::PerceptionModel;
use crate::world::World;
use crate::worldmodel::{FrameNoise, WorldModelConfig};
use sarbox_planner::geom::AtHeight;
use sarbox_planner::{Belief, DistanceCache, Grid, Planner, PlannerConfig, PlannerKind, Point3, build_planner_sharing};
use serde::{Deserialize, Serialize};
use std::sync::Arc;

/// Options of one mission run that are not part of the world.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MissionOptions {
    /// Master seed of the run.
    pub seed: u64,
    /// Trajectory sample period, seconds; 0 (the default) = every simulation step, so an
    /// export's legs are the very steps the referee judged (see `sarbox::export`).
    pub trajectory_every_s: f64,
    /// Number of belief snapshots kept (start and end included).
    pub belief_snapshots: usize,
    /// Camera ground-coverage sampling.
    pub coverage: CoverageSampling,
    /// The planning-cost clock of this run instead of the world's (None = the world's).
    /// Its anytime budget applies to planners built by [`MissionSetup::planner_with_clock`].
    #[serde(default)]
    pub planning: Option<PlanningClock>,
}

impl Default for MissionOptions {
    fn default() -> Self {
        Self { seed: 0, trajectory_every_s: 0.0, belief_snapshots: 4, coverage: CoverageSampling::default(), planning: None }
    }
}

/// A world prepared for flying: validated once, with its collision scene, grid, prior belief,
/// sensors, COP ground truth and the planners' shortest-path cache.
///
/// ```no_run
/// use sarbox_sim::mission::{MissionOptions, MissionSetup};
/// use sarbox_sim::world::World;
/// let world = World::load("worlds/small.ron")?;
/// let setup = MissionSetup::new(&world)?;
/// for seed in 0..3 {
///     let mut planner = setup.planner(None)?;
///     let report = setup.fly(planner.as_mut(), &MissionOptions { seed, ..Default::default() }, &mut ())?;
///     println!("seed {seed}: completeness {:?}", report.cop.completeness);
/// }
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Debug)]
pub struct MissionSetup {
    pub(super) world: World,
    pub(super) scene: Scene,
    pub(super) grid: Grid,
    pub(super) prior: Belief,
    pub(super) world_model: WorldModelConfig,
    pub(super) limits: QuadrotorLimits,
    pub(super) start: Point3,
    pub(super) camera: Camera,
    pub(super) perception: PerceptionModel,
    /// The detector the world model believes it has (`mission.assumed_perception`, else the true one).
    pub(super) assumed_perception: PerceptionModel,
    pub(super) noise: FrameNoise,
    pub(super) cop: Cop,
    pub(super) expected_targets: usize,
    pub(super) navigator: NavigatorConfig,
    pub(super) planning: PlanningClock,
    pub(super) fallback: PlannerConfig,
    /// How far the wind may push the drone off its legs ([`crate::physics::wind::drift_bound_m`];
    /// 0 in still air): the scene's clearance, which the planner and the navigator keep, is
    /// widened by it, while the referee judges the world's own `mission.clearance_m`.
    pub(super) wind_drift_m: f64,
    /// The map's edge, the ground and the ceiling, refereed every step.
    pub(super) bounds: super::bounds::AirspaceBounds,
    distances: Arc<DistanceCache>,
    /// The targets' motion ([`crate::worldmodel::motion`]): the world model's walk graph and
    /// the planner's kernel (None = static targets, or no motion model asked for).
    motion: super::motion::MissionMotion,
}

impl MissionSetup {
    /// Validates the world and builds everything a mission of it needs; errors name the component.
    pub fn new(world: &World) -> Result<Self, MissionError> {
        world.validate()?;
        let limits = QuadrotorLimits::from(&world.quadrotor);
        limits.validate()?;
        let wind_drift_m = world.wind.as_ref().map_or(0.0, |w| crate::physics::wind::drift_bound_m(w, &limits, world.mission.sim_dt_s));
        let scene = Scene::build(world)?;
        let scene = if wind_drift_m > 0.0 { scene.with_clearance(world.mission.clearance_m + wind_drift_m)? } else { scene };
        let camera = Camera::new(&world.camera)?;
        let perception = PerceptionModel::new(&world.perception)?;
        let assumed_perception = match &world.mission.assumed_perception {
            Some(a) => PerceptionModel::new(a)?,
            None => perception.clone(),
        };
        let noise = {
            let p = assumed_perception.params();
            FrameNoise {
                false_positives_per_frame: p.false_positives_per_frame,
                class_confusion: p.class_confusion,
                colour_confusion: p.colour_confusion,
            }
        };
        Ok(Self {
            grid: world.grid(),
            prior: world.belief_prior()?,
            world_model: WorldModelConfig {
                report_threshold: world.mission.report_threshold,
                target_speed_mps: world.mission.target_speed_mps,
                ..WorldModelConfig::default()
            },
            limits,
            start: world.start.position.at_height(world.mission.h_init_m),
            camera,
            perception,
            assumed_perception,
            noise,
            cop: Cop::for_world(world)?,
            expected_targets: world.targets().count(),
            navigator: NavigatorConfig::of_world(world),
            planning: world.planning_clock()?,
            fallback: PlannerConfig { kind: PlannerKind::Lawnmower, height: world.height_params(), ..world.planner_config() },
            // A clock that reads the planning thread's CPU time must see the field work too.
            distances: Arc::new(if world.mission.planning_cost.is_deterministic() {
                DistanceCache::new()
            } else {
                DistanceCache::sequential()
            }),
            wind_drift_m,
            bounds: super::bounds::AirspaceBounds::of_world(world),
            motion: super::motion::MissionMotion::of_world(world),
            scene,
            world: world.clone(),
        })
    }

    /// The world (validated).
    pub fn world(&self) -> &World {
        &self.world
    }

    /// The collision scene.
    pub fn scene(&self) -> &Scene {
        &self.scene
    }

    /// How far the wind may push the drone off its planned legs, metres (0 in still air); the
    /// planner's and the navigator's clearance is `mission.clearance_m` plus this.
    pub fn wind_drift_m(&self) -> f64 {
        self.wind_drift_m
    }

    /// The planning grid.
    pub fn grid(&self) -> &Grid {
        &self.grid
    }

    /// The prior belief every mission starts from.
    pub fn prior(&self) -> &Belief {
        &self.prior
    }

    /// The world's own planner (or `kind` instead), sharing this world's shortest-path cache.
    pub fn planner(&self, kind: Option<PlannerKind>) -> Result<Box<dyn Planner + Send>, MissionError> {
        let mut cfg = self.world.planner_config();
        if let Some(k) = kind {
            cfg.kind = k;
        }
        self.planner_with(&cfg)
    }

    /// A planner of any configuration, sharing this world's shortest-path cache (the cache keys
    /// on the raster and lattice, so a config with other values simply gets its own tables).
    pub fn planner_with(&self, cfg: &PlannerConfig) -> Result<Box<dyn Planner + Send>, MissionError> {
        let mut p = build_planner_sharing(cfg, &self.grid, &self.distances)?;
        p.set_target_motion(self.motion.kernel.clone());
        Ok(p)
    }

    /// A fresh world model of this world: the prior belief, the interest, and the targets'
    /// motion model in its prediction step.
    pub fn world_model(&self) -> crate::worldmodel::WorldModel {
        let wm = crate::worldmodel::WorldModel::new(self.prior.clone(), self.world.interest.clone(), self.world_model.clone());
        match &self.motion.graph {
            Some(g) => wm.with_walk(g.clone(), self.motion.stay_put),
            None => wm,
        }
    }

    /// The targets' motion over one planning step that the planners are handed (None = static).
    pub fn target_kernel(&self) -> Option<&Arc<sarbox_planner::TargetKernel>> {
        self.motion.kernel.as_ref()
    }

    /// [`planner_with`](Self::planner_with), with the anytime budget of `clock` (a run's own
    /// clock) in place of the config's iteration count.
    pub fn planner_with_clock(&self, cfg: &PlannerConfig, clock: &PlanningClock) -> Result<Box<dyn Planner + Send>, MissionError> {
        let mut cfg = cfg.clone();
        clock.apply_budget(&mut cfg)?;
        self.planner_with(&cfg)
    }

    /// The world's planning-cost clock (cost resolved, plan-while-flying, anytime budget).
    pub fn planning_clock(&self) -> &PlanningClock {
        &self.planning
    }

    /// A mission of this world, ready to [`advance`](Mission::advance); its caller plans.
    pub fn start(&self, opts: &MissionOptions) -> Result<Mission<'_>, MissionError> {
        Mission::borrowed(self, opts)
    }

    /// A search of this world whose drone someone else flies (a MAVLink vehicle): it senses at
    /// the poses it is told and plans when asked, with `planner` the name its report gives.
    pub fn session(&self, planner: &str, opts: &MissionOptions) -> Result<SearchSession<'_>, MissionError> {
        SearchSession::new(self, planner, opts)
    }

    /// [`start`](Self::start) for a caller that keeps the mission between calls (a Python
    /// session): the mission holds the setup through the `Arc`.
    pub fn start_shared(self: Arc<Self>, opts: &MissionOptions) -> Result<Mission<'static>, MissionError> {
        Mission::shared(self, opts)
    }

    /// Flies a whole mission with `planner`; `sink` sees every event as well. Returns the mission's report.
    pub fn fly(&self, planner: &mut dyn Planner, opts: &MissionOptions, sink: &mut dyn MissionSink) -> Result<MissionReport, MissionError> {
        let mut mission = self.start(opts)?;
        let mut recorder = ReportRecorder::new(&mission, planner.name(), opts);
        let _: EndReason = mission.run(planner, &mut (&mut recorder, sink));
        Ok(recorder.finish())
    }
}
