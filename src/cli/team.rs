//! Handlers of the team commands: `run --drones K` and `compare --sim 3d --drones 1,2,4`.

use super::*;
use anyhow::{Context as _, anyhow};
use sarbox::bundled;
use sarbox::experiments;
use sarbox::runfolder::{self, RunFolderWriter};
use sarbox_sim::experiments::Seeds;
use sarbox_sim::experiments::team::{TeamCompareSpec, TeamRecord, pair_against, pairing_table, run_team_compare};
use sarbox_sim::mission::{MissionOptions, MissionSetup, TeamError, TeamOptions};
use std::path::PathBuf;
use std::time::Instant;

fn team_fail(e: TeamError) -> Fail {
    match e {
        TeamError::Mission(sarbox_sim::mission::MissionError::World(e)) => Fail::Input(e.into()),
        TeamError::Mission(e) => Fail::Run(anyhow!(e).context("the team could not be flown")),
        e => Fail::Input(e.into()),
    }
}

/// `sarbox run WORLD --drones K`: one team mission, its folder with team.json, summary.txt,
/// replay.html (every drone) and, for a world with a geographic origin, path-1.plan ... and
/// paths.geojson.
pub(super) fn run(a: &RunArgs, drones: usize) -> Res {
    if a.planner.is_some() {
        return Err(Fail::Input(anyhow!(
            "with --drones the team's planner is --team-planner (coordinated, independent, strips, greedy or dec-mcts), not --planner"
        )));
    }
    let arg = a.world.clone().unwrap_or_else(|| bundled::DEFAULT_WORLD.to_string());
    let mut world = bundled::load_world(&arg).input()?;
    if let Some(n) = a.iterations {
        world.planner.pomcp.iterations = n;
    }
    a.clock.apply(&mut world);
    if let Some(p) = a.assumed_perception {
        world.mission.assumed_perception = Some(p.spec(&world.perception));
    }
    if let Some(p) = a.perception {
        world.perception = p.spec(&world.perception);
    }
    let planner = a.team_planner.unwrap_or(TeamPlannerKind::Coordinated);
    let seed = a.seed.unwrap_or(0);
    let setup = sarbox::request::prepare(&world).map_err(|e| Fail::Input(e.into()))?.setup;
    let label = format!("team{drones}-{}", planner.name());
    let out = a.out.clone().unwrap_or_else(|| PathBuf::from("runs").join(runfolder::default_name(&world.name, &label, seed)));
    refuse_existing(&out, "team.json", a.force)?;
    let writer = RunFolderWriter::create_with_marker(&out, "team.json").map_err(folder_fail)?;
    eprintln!("flying `{}` with {drones} drone(s), {}, seed {seed}", world.name, planner.name());
    let wall = Instant::now();
    let (report, frames) = sarbox::replay::team::fly_team_with_frames(
        &setup,
        &MissionOptions { seed, ..Default::default() },
        &TeamOptions { drones, planner },
    )
    .map_err(team_fail)?;
    let wall_s = wall.elapsed().as_secs_f64();
    eprintln!("flown: {:.1} s sim time in {wall_s:.2} s wall ({:.0}x real time)", report.duration_s, report.duration_s / wall_s.max(1e-9));
    let json = serde_json::to_string_pretty(&report).context("cannot encode the team report").failed()?;
    writer.write("team.json", json.as_bytes()).map_err(folder_fail)?;
    let summary = sarbox::team_export::team_summary(&report);
    writer.write("summary.txt", summary.as_bytes()).map_err(folder_fail)?;
    match sarbox::replay::team::team_page(&world, &report, Some(&frames)) {
        Ok(html) => writer.write("replay.html", html.as_bytes()).map_err(folder_fail)?,
        Err(e) => eprintln!("warning: replay.html not written: {e}"),
    }
    if world.map.origin.is_some() {
        match sarbox::team_export::team_exports(&world, &report) {
            Ok(files) => {
                for (name, text) in files {
                    writer.write(&name, text.as_bytes()).map_err(folder_fail)?;
                }
            }
            Err(e) => eprintln!("warning: team exports skipped: {e}"),
        }
    }
    let dir = writer.commit().map_err(folder_fail)?;
    if report.violations() > 0 {
        eprintln!("warning: {} violation(s) recorded, separation breaches included (see team.json)", report.violations());
    }
    print!("{summary}");
    println!("run folder:  {}", dir.display());
    Ok(())
}

/// `sarbox compare --sim 3d --drones 1,2,4`: the team comparison, paired on the seeds across K
/// and team planners; writes records.csv (with the `drones` column), records.json, table.md and
/// the K-scaling figure k_scaling.png/.svg (latency and completeness against K).
pub(super) fn compare(a: &CompareArgs) -> Res {
    let c = &a.common;
    if c.spec.is_some()
        || c.shard.is_some()
        || !c.beliefs.is_empty()
        || !a.planners.is_empty()
        || a.baseline.is_some()
        || !a.perceptions.is_empty()
    {
        return Err(Fail::Input(anyhow!(
            "with --drones the comparison takes --worlds, --team-planners, --seeds, --seed-base, --iterations, the clock flags, --jobs and --out (not --spec, --shard, --beliefs, --planners, --baseline, --perceptions)"
        )));
    }
    let names: Vec<String> =
        if a.worlds.is_empty() { experiments::DEFAULT_WORLDS.iter().map(|s| s.to_string()).collect() } else { a.worlds.clone() };
    let mut worlds = experiments::load_worlds(&names).input()?;
    for (_, w) in &mut worlds {
        a.clock.apply(w);
        if let Some(n) = c.iterations {
            w.planner.pomcp.iterations = n;
        }
        if let Some(p) = a.assumed_perception {
            w.mission.assumed_perception = Some(p.spec(&w.perception));
        }
    }
    sarbox::request::check_worlds(&worlds)
        .map_err(|(label, e)| Fail::Input(anyhow!(e).context(format!("world `{label}` cannot be flown"))))?;
    let setups: Vec<MissionSetup> =
        worlds.iter().map(|(_, w)| MissionSetup::new(w)).collect::<Result<_, _>>().map_err(|e| Fail::Input(e.into()))?;
    let labelled: Vec<(String, &MissionSetup)> = worlds.iter().map(|(l, _)| l.clone()).zip(setups.iter()).collect();
    let planners =
        if a.team_planners.is_empty() { vec![TeamPlannerKind::Coordinated, TeamPlannerKind::Independent] } else { a.team_planners.clone() };
    let mut seeds = Seeds::new(c.seeds.unwrap_or(experiments::DEFAULT_SEEDS));
    if let Some(b) = c.seed_base {
        seeds.base = b;
    }
    seeds.validate().input()?;
    let spec = TeamCompareSpec { drones: a.drones.clone(), planners: planners.clone(), seeds, options: MissionOptions::default() };
    let out = c.out.clone().unwrap_or_else(|| PathBuf::from("runs").join(format!("team-compare-{}", runfolder::utc_timestamp())));
    refuse_existing(&out, "records.json", c.force)?;
    let writer = RunFolderWriter::create_with_marker(&out, "records.json").map_err(folder_fail)?;
    let threads = match c.jobs {
        Some(0) => return Err(Fail::Input(anyhow!("--jobs must be at least 1"))),
        Some(n) => n,
        None => std::thread::available_parallelism().map_or(1, |n| n.get()),
    };
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().context("cannot start the worker threads").failed()?;
    let jobs = worlds.len() * planners.len() * spec.drones.len() * seeds.count as usize;
    eprintln!("team compare: {jobs} team missions on {threads} thread(s)");
    let wall = Instant::now();
    let records = pool.install(|| run_team_compare(&labelled, &spec)).map_err(team_fail)?;
    eprintln!("flown in {:.1} s wall", wall.elapsed().as_secs_f64());
    let base_k = spec.drones.iter().copied().min().unwrap_or(1);
    let baseline = format!("{} K={base_k}", planners[0].name());
    let table = pairing_table(&pair_against(&records, planners[0].name(), base_k), &baseline);
    let mut csv = String::from(TeamRecord::CSV_HEADER);
    csv.push('\n');
    for r in &records {
        csv += &r.csv_row();
        csv.push('\n');
    }
    writer.write("records.csv", csv.as_bytes()).map_err(folder_fail)?;
    let json = serde_json::to_string_pretty(&records).context("cannot encode the records").failed()?;
    writer.write("records.json", json.as_bytes()).map_err(folder_fail)?;
    writer.write("table.md", table.as_bytes()).map_err(folder_fail)?;
    if !a.no_figures
        && let Err(e) = sarbox::plot::k_scaling_figure(&writer.dir().join("k_scaling"), &records)
    {
        eprintln!("warning: figures not drawn: {e}");
    }
    let dir = writer.commit().map_err(folder_fail)?;
    print!("{table}");
    println!("folder: {}", dir.display());
    Ok(())
}
