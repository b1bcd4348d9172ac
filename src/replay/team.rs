//! The replay page of a team run: every drone's path, camera footprint and current plan in its
//! own colour (a legend names them), over the one fused belief, with the team's COP.
//!
//! The data is the single-drone layout ([`super::data`], version [`super::DATA_VERSION`]) with
//! the one drone's `traj`, `fov` and `epochs` replaced by `drones`: one entry per drone, counted
//! from 1, each with its planner, trajectory (thinned to [`MAX_TRAJECTORY`] / K samples, at
//! least [`MIN_TEAM_TRAJECTORY`]), camera footprints, epochs, distance and violations.
//! Detections and COP reports of every drone are merged in time order, each tagged with its
//! drone; `team` holds the separation, its breaches and the duplicated coverage. The belief,
//! success curve and completeness are the team's (one world model fuses every camera).

use super::{
    BeliefFrames, MAX_TRAJECTORY, ReplayError, completeness_json, cop_json, detection_json, end_text, epochs_json, page_with_data, r1, r2,
    report_json, script_json, track,
};
use sarbox_sim::mission::{
    MissionError, MissionOptions, MissionSetup, TeamError, TeamMission, TeamOptions, TeamReport, team_planners, team_starts,
};
use sarbox_sim::sensing::camera::Camera;
use sarbox_sim::world::World;
use serde_json::{Value, json};

/// Trajectory samples kept per drone at least, whatever K.
pub const MIN_TEAM_TRAJECTORY: usize = 600;

/// Flies a team as [`MissionSetup::fly_team`] does (the same report), also recording the fused
/// belief every simulation step into dense frames for the replay.
pub fn fly_team_with_frames(
    setup: &MissionSetup,
    opts: &MissionOptions,
    team: &TeamOptions,
) -> Result<(TeamReport, BeliefFrames), TeamError> {
    let starts = team_starts(setup, team.drones)?;
    let mut planners = team_planners(setup, team.planner, &starts, opts)?;
    let names: Vec<String> = planners.iter().map(|p| p.name().to_string()).collect();
    let names: Vec<&str> = names.iter().map(String::as_str).collect();
    let mut mission = TeamMission::new(setup, opts, &starts, team.planner, &names)?;
    let mut frames = BeliefFrames::for_world(setup.world());
    // The frames only read the belief between steps: the flight is `fly_team`'s. With the
    // decentralised team belief there is no fused belief: the page shows drone 1's own.
    while mission.step(&mut planners).is_none() {
        frames.step_at(mission.time_s(), mission.belief(0).values());
    }
    frames.end_at(mission.time_s(), mission.belief(0).values());
    Ok((mission.finish(), frames))
}

/// The page's data for a team run (see the module doc).
pub fn team_data(world: &World, report: &TeamReport, frames: Option<&BeliefFrames>) -> Result<Value, ReplayError> {
    let first = report
        .members
        .first()
        .ok_or_else(|| ReplayError::Job { job: 0, message: "a team report without drones has nothing to replay".into() })?;
    let mut d = super::data(world, first, frames)?;
    let cap = (MAX_TRAJECTORY / report.members.len()).max(MIN_TEAM_TRAJECTORY);
    let mut cam = Camera::new(&world.camera).map_err(|e| ReplayError::Mission(MissionError::from(e)))?;
    let mut detections: Vec<(f64, Value)> = Vec::new();
    let mut reports: Vec<(f64, Value)> = Vec::new();
    let mut drones = Vec::with_capacity(report.members.len());
    for (k, m) in report.members.iter().enumerate() {
        let (traj, fov) = track(&mut cam, &m.trajectory, cap);
        drones.push(json!({
            "k": k + 1, "planner": m.planner, "traj": traj, "fov": fov, "epochs": epochs_json(m),
            "distance": r1(m.distance_m), "violations": m.violations.len(),
        }));
        for det in &m.detections {
            let mut v = detection_json(det);
            if let Some(a) = v.as_array_mut() {
                a.push(json!(k + 1));
            }
            detections.push((det.time_s, v));
        }
        for r in &m.reports {
            let mut v = report_json(r);
            v["drone"] = json!(k + 1);
            reports.push((r.time_s, v));
        }
    }
    // Stable: equal times keep the drones' turn order, as the world model received them.
    detections.sort_by(|a, b| a.0.total_cmp(&b.0));
    reports.sort_by(|a, b| a.0.total_cmp(&b.0));
    let breaches: Vec<Value> = report
        .separation_breaches
        .iter()
        .map(|b| json!({"pair": [b.drones.0 + 1, b.drones.1 + 1], "from": r2(b.t_s), "to": r2(b.end_t_s), "closest": r1(b.closest_m)}))
        .collect();
    let o = d.as_object_mut().ok_or_else(|| ReplayError::Job { job: 0, message: "replay data is not an object".into() })?;
    for key in ["traj", "fov", "epochs"] {
        o.remove(key);
    }
    o.insert("drones".into(), Value::Array(drones));
    o.insert("detections".into(), Value::Array(detections.into_iter().map(|(_, v)| v).collect()));
    o.insert("reports".into(), Value::Array(reports.into_iter().map(|(_, v)| v).collect()));
    o.insert("completeness".into(), Value::Array(completeness_json(&report.cop)));
    o.insert("cop".into(), cop_json(&report.cop));
    o.insert("planner".into(), json!(report.planner));
    o.insert("end".into(), json!(end_text(report.end)));
    o.insert("duration".into(), json!(r2(report.duration_s)));
    o.insert("distance".into(), json!(r1(report.distance_per_drone_m().iter().sum::<f64>())));
    o.insert("violations".into(), json!(report.violations()));
    o.insert(
        "team".into(),
        json!({"separation_m": report.separation_m, "breaches": breaches, "duplicated": r2(report.duplicated_coverage), "seen": report.seen_cells}),
    );
    Ok(d)
}

/// The whole replay page of a team run.
pub fn team_page(world: &World, report: &TeamReport, frames: Option<&BeliefFrames>) -> Result<String, ReplayError> {
    let d = team_data(world, report, frames)?;
    let title = format!("{} · {} drones, {} · seed {}", report.world, report.drones, report.planner, report.seed);
    Ok(page_with_data(&title, &script_json(&d)))
}
