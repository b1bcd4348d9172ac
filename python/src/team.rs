//! Teams from Python: `run_mission(world, drones=K)` flies K drones searching one shared belief
//! (`sarbox run WORLD --drones K`), with a team planner by name or one Python planner for every
//! drone.
//!
//! A Python planner in a team is called once per decision epoch of each drone, through the same
//! mission loop as alone; its observation also says which drone it plans for (`drone`,
//! `drones`) and every other drone's last plan (`others`: the cells that drone chose at its last
//! epoch, when and from where). The drones' own visited cells and the cells any drone visited
//! are `visited`, as the independent team planner sees them; nothing is claimed for it: what it
//! makes of the others' plans is the planner's choice. Each drone's waypoints keep to its
//! altitude band (`altitude_band`), as the built-in team planners' do.

use crate::pyplanner::{OtherPlan, PyPlanner, TeamView};
use crate::{mission_err, request_err, world_arg};
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use sarbox_planner::{Cell, Observation, Plan, Planner, PlannerError, SimRng, TeamPlannerKind};
use sarbox_sim::mission::{MissionSetup, TeamError, TeamMission, TeamOptions, TeamReport, altitude_band, team_starts};
use std::sync::{Arc, Mutex};

/// Every drone's last plan, shared by the team's Python planners: drone k writes its own after
/// planning and reads the others' before.
type Board = Arc<Mutex<Vec<Option<OtherPlan>>>>;

/// A team drone's Python planner: the shared object, told the others' last plans.
struct TeamPyPlanner {
    inner: PyPlanner,
    drone: usize,
    board: Board,
}

impl Planner for TeamPyPlanner {
    fn name(&self) -> &str {
        self.inner.name()
    }

    fn plan(&mut self, obs: &Observation<'_>, _rng: &mut SimRng) -> Result<Plan, PlannerError> {
        let (drones, others) = {
            let b = self.board.lock().unwrap_or_else(|e| e.into_inner());
            (b.len(), b.iter().enumerate().filter(|(j, _)| *j != self.drone).filter_map(|(_, p)| p.clone()).collect())
        };
        let plan = self.inner.plan_in_team(obs, &TeamView { drone: self.drone, drones, others })?;
        let cells: Vec<Cell> = plan.steps.iter().map(|s| s.cell).collect();
        let mut b = self.board.lock().unwrap_or_else(|e| e.into_inner());
        b[self.drone] = Some(OtherPlan { drone: self.drone, time_s: obs.time_s, position: obs.position, cells });
        Ok(plan)
    }
}

fn team_err(py: Python<'_>, e: &TeamError) -> PyErr {
    match e {
        TeamError::Mission(m) => mission_err(py, m),
        TeamError::Size(_) => PyValueError::new_err(e.to_string().replace("--drones", "drones=")),
        other => crate::MissionError::new_err(other.to_string()),
    }
}

/// Flies `planner`'s Python planner on every drone of the team taking off from `starts`.
fn fly_python_team(
    setup: &MissionSetup,
    opts: &sarbox_sim::mission::MissionOptions,
    user: &PyPlanner,
    drones: usize,
) -> Result<TeamReport, TeamError> {
    let starts = team_starts(setup, drones)?;
    let board: Board = Arc::new(Mutex::new(vec![None; starts.len()]));
    let mut planners: Vec<Box<dyn Planner + Send>> = Python::attach(|py| {
        (0..starts.len())
            .map(|k| {
                let mut h = setup.world().height_params();
                (h.h_init_m, h.h_max_m) = altitude_band(setup, k, starts.len());
                Box::new(TeamPyPlanner { inner: user.for_drone(py, h), drone: k, board: board.clone() }) as Box<dyn Planner + Send>
            })
            .collect()
    });
    let names: Vec<String> = planners.iter().map(|p| p.name().to_string()).collect();
    let names: Vec<&str> = names.iter().map(String::as_str).collect();
    // Independent: the observation carries the cells any drone visited and claims nothing.
    let mut mission = TeamMission::new(setup, opts, &starts, TeamPlannerKind::Independent, &names)?;
    mission.run(&mut planners);
    let mut report = mission.finish();
    report.planner = user.name().to_string();
    Ok(report)
}

/// Flies a team; returns (team report as JSON text, summary text, each drone's epochs' fallback
/// reasons, each drone's planner time in seconds). `planner`: None (coordinated), a team
/// planner's name or a Python object with `plan(observation)` flying every drone.
#[pyfunction]
#[pyo3(signature = (world, drones, planner = None, seed = 0, **options))]
#[allow(clippy::type_complexity)]
pub(crate) fn run_team_json(
    py: Python<'_>,
    world: &Bound<'_, PyAny>,
    drones: usize,
    planner: Option<&Bound<'_, PyAny>>,
    seed: u64,
    options: Option<&Bound<'_, PyDict>>,
) -> PyResult<(String, String, Vec<Vec<Option<String>>>, Vec<f64>)> {
    let (mut world, _) = world_arg(world)?;
    let mut opts = sarbox::runfolder::RunConfig::new(world.clone(), seed).options();
    crate::apply_options(&mut world, &mut opts, options)?;
    let mut kind = TeamPlannerKind::Coordinated;
    let mut user: Option<PyPlanner> = None;
    match planner {
        None => {}
        Some(p) if p.is_none() => {}
        Some(p) => match p.extract::<String>() {
            Ok(name) => {
                kind = TeamPlannerKind::parse(&name).ok_or_else(|| {
                    PyValueError::new_err(format!("unknown team planner {name:?}; team planners: {}", TeamPlannerKind::names()))
                })?
            }
            Err(_) => user = Some(PyPlanner::new(p, &world)?),
        },
    }
    let setup = py.detach(|| sarbox::request::prepare(&world)).map_err(|e| request_err(py, &e, None))?.setup;
    let report = py
        .detach(|| match &user {
            Some(u) => fly_python_team(&setup, &opts, u, drones),
            None => setup.fly_team(&opts, &TeamOptions { drones, planner: kind }),
        })
        .map_err(|e| team_err(py, &e))?;
    let json = serde_json::to_string(&report).map_err(|e| PyRuntimeError::new_err(format!("report serialisation: {e}")))?;
    let fallbacks = report.members.iter().map(|m| m.epochs.iter().map(|e| e.fallback.as_ref().map(|f| f.to_string())).collect()).collect();
    Ok((json, sarbox::team_export::team_summary(&report), fallbacks, report.planning_s_per_drone()))
}
