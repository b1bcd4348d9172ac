//! Handlers of the single-mission commands: run, check, worlds, plot, export, soak.

use super::*;
use anyhow::{Context as _, anyhow};
use indicatif::{ProgressBar, ProgressStyle};
use sarbox::bundled;
use sarbox::experiments;
use sarbox::export::{self, Format, MissionEnd, PathSource};
use sarbox::request;
use sarbox::runfolder::{self, RunConfig, RunFolderWriter, SavedRun};
use sarbox_sim::mission::MissionError;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

// ------------------------------------------------------------------------------------------
// run
// ------------------------------------------------------------------------------------------

pub(super) fn run(a: RunArgs) -> Res {
    if let Some(k) = a.drones {
        return super::team::run(&a, k);
    }
    let mut cfg = match &a.config {
        Some(p) => RunConfig::load(p).map_err(folder_fail)?,
        None => {
            let arg = a.world.clone().unwrap_or_else(|| bundled::DEFAULT_WORLD.to_string());
            let world = bundled::load_world(&arg).input()?;
            RunConfig::new(world, 0)
        }
    };
    if let Some(s) = a.seed {
        cfg.seed = s;
    }
    if let Some(p) = a.planner {
        cfg.world.planner.kind = p;
    }
    if let Some(n) = a.iterations {
        cfg.world.planner.pomcp.iterations = n;
    }
    a.clock.apply(&mut cfg.world);
    if let Some(p) = a.assumed_perception {
        cfg.world.mission.assumed_perception = Some(p.spec(&cfg.world.perception));
    }
    if let Some(p) = a.perception {
        cfg.world.perception = p.spec(&cfg.world.perception);
    }
    cfg.sarbox_version = sarbox::VERSION.to_string();
    let setup = request::prepare(&cfg.world).map_err(|e| Fail::Input(e.into()))?.setup;

    let planner = cfg.world.planner.kind.name();
    let out = a.out.clone().unwrap_or_else(|| PathBuf::from("runs").join(runfolder::default_name(&cfg.world.name, planner, cfg.seed)));
    refuse_existing(&out, "config.ron", a.force)?;
    let writer = RunFolderWriter::create(&out).map_err(folder_fail)?;

    // Fly in a worker thread; a spinner on stderr shows that it is alive.
    let spinner = ProgressBar::new_spinner();
    spinner.set_style(ProgressStyle::with_template("{spinner} {msg} [{elapsed}]").expect("valid template"));
    spinner.set_message(format!(
        "flying `{}` with {planner}, seed {} (mission limit {:.0} s sim time)",
        cfg.world.name, cfg.seed, cfg.world.mission.time_limit_s
    ));
    spinner.enable_steady_tick(Duration::from_millis(120));
    let wall = Instant::now();
    let opts = cfg.options();
    let live = spinner.clone();
    let name = cfg.world.name.clone();
    let result = std::thread::spawn(move || {
        sarbox::replay::fly_setup_with_frames(&setup, &opts, &mut |p| {
            live.set_message(format!(
                "flying `{name}` with {planner}: t = {:.0} s, epoch {}, {}/{} targets reported",
                p.t_s, p.epochs, p.reported, p.expected
            ));
        })
    })
    .join();
    spinner.finish_and_clear();
    let (report, frames) = match result {
        Ok(Ok(r)) => r,
        Ok(Err(MissionError::World(e))) => return Err(Fail::Input(e.into())),
        Ok(Err(e)) => return Err(Fail::Run(anyhow!(e).context("the mission could not be flown"))),
        Err(_) => return Err(Fail::Run(anyhow!("the mission panicked (a bug: please report it with the world and seed)"))),
    };
    let tracks: std::collections::BTreeSet<usize> = report.reports.iter().map(|r| r.track).collect();
    eprintln!(
        "flown: {:.1} s sim time in {:.2} s wall ({:.0}x real time), {} epochs, {}/{} targets reported",
        report.duration_s,
        wall.elapsed().as_secs_f64(),
        report.duration_s / wall.elapsed().as_secs_f64().max(1e-9),
        report.epochs.len(),
        tracks.len(),
        report.expected_targets
    );

    runfolder::write_results(&writer, &cfg, &report).map_err(folder_fail)?;
    if !a.no_figures
        && let Err(e) = sarbox::plot::run_figures(writer.dir(), &cfg.world, &report)
    {
        eprintln!("warning: figures not drawn: {e}");
    }
    match sarbox::replay::page(&cfg.world, &report, Some(&frames)) {
        Ok(html) => writer.write("replay.html", html.as_bytes()).map_err(folder_fail)?,
        Err(e) => eprintln!("warning: replay.html not written: {e}"),
    }
    if cfg.world.map.origin.is_some() {
        for f in [Format::Plan, Format::GeoJson] {
            match export::export_text(&cfg.world, &report, f, PathSource::Flown, MissionEnd::default()) {
                Ok(t) => writer.write(&format!("path.{}", f.extension()), t.as_bytes()).map_err(folder_fail)?,
                Err(e) => eprintln!("warning: {} export skipped: {e}", f.extension()),
            }
        }
    }
    let dir = writer.commit().map_err(folder_fail)?;
    if !report.violations.is_empty() {
        eprintln!("warning: {} invariant violation(s) recorded (see report.json `violations`)", report.violations.len());
    }
    if !report.clearance_breaches.is_empty() {
        eprintln!(
            "warning: {} clearance breach(es): flown closer than radius + clearance ({} m + {} m) to an obstacle (see report.json `clearance_breaches`)",
            report.clearance_breaches.len(),
            cfg.world.quadrotor.radius_m,
            cfg.world.mission.clearance_m
        );
    }
    print!("{}", std::fs::read_to_string(dir.join("summary.txt")).unwrap_or_else(|_| runfolder::summary_text(&report)));
    println!("run folder:  {}", dir.display());
    Ok(())
}

// ------------------------------------------------------------------------------------------
// check, worlds
// ------------------------------------------------------------------------------------------

pub(super) fn check(a: CheckArgs) -> Res {
    let mut bad = 0;
    for w in &a.worlds {
        let verdict: Result<String, (String, Vec<String>)> = match bundled::load_world(w) {
            Ok(world) => request::check_world(&world).map_err(|e| (e.check_text(w), e.fields())),
            Err(bundled::WorldArgError::World(e)) => {
                let paths = e.paths().iter().map(|p| p.to_string()).collect();
                Err((e.to_string(), paths))
            }
            Err(e) => Err((e.to_string(), Vec::new())),
        };
        if verdict.is_err() {
            bad += 1;
        }
        match (a.json, verdict) {
            (false, Ok(summary)) => println!("ok: {summary}"),
            (false, Err((text, _))) => eprintln!("{text}"),
            (true, Ok(summary)) => println!("{}", serde_json::json!({ "world": w, "ok": true, "summary": summary })),
            (true, Err((text, paths))) => println!("{}", serde_json::json!({ "world": w, "ok": false, "error": text, "paths": paths })),
        }
    }
    if bad > 0 {
        return Err(Fail::Input(anyhow!("{bad} of {} world file(s) invalid", a.worlds.len())));
    }
    Ok(())
}

pub(super) fn soak(a: SoakArgs) -> Res {
    use sarbox_sim::experiments::soak::{SoakSpec, soak_stored};
    use sarbox_sim::world::random::RandSize;
    let size = match a.size.as_str() {
        "small" => RandSize::Small,
        "full" => RandSize::Full,
        other => return Err(Fail::Input(anyhow!("unknown --size `{other}`; expected small or full"))),
    };
    let spec = SoakSpec { missions: a.missions, seed: a.seed, size, examples_per_kind: a.examples, ..SoakSpec::default() };
    if a.jobs == Some(0) {
        return Err(Fail::Input(anyhow!("--jobs must be at least 1")));
    }
    let threads = a.jobs.unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().context("cannot start the worker threads").failed()?;
    eprintln!("soak: {} random missions ({:?}) on {threads} thread(s)", a.missions, size);
    let plain = super::studies::PlainProgress::new("soak".into(), a.missions);
    let progress = |d: &sarbox_sim::experiments::JobDone| plain.tick(&d.label);
    let r = match &a.out {
        None => pool.install(|| soak_stored(&spec, &progress, &sarbox_sim::experiments::engine::NoStore)),
        Some(out) => {
            super::refuse_existing(out, "soak.json", a.force)?;
            // The journal's header names the spec: a journal of another soak starts afresh.
            let journal = experiments::JobJournal::open(out, &serde_json::json!({ "soak": &spec }))
                .context("cannot keep the finished missions beside the output folder")
                .input()?;
            if journal.resumed() > 0 {
                eprintln!(
                    "soak: resuming: {} of {} missions already finished ({})",
                    journal.resumed(),
                    a.missions,
                    journal.path().display()
                );
            }
            let r = pool.install(|| soak_stored(&spec, &progress, &journal));
            let w = RunFolderWriter::create_with_marker(out, "soak.json").map_err(super::folder_fail)?;
            let json = serde_json::to_string_pretty(&r).context("cannot encode the soak report").failed()?;
            w.write("soak.json", json.as_bytes()).map_err(super::folder_fail)?;
            w.write("summary.txt", soak_text(&r).as_bytes()).map_err(super::folder_fail)?;
            let dir = w.commit().map_err(super::folder_fail)?;
            journal.remove();
            eprintln!("soak: wrote {}", dir.display());
            r
        }
    };
    if a.json {
        println!("{}", serde_json::to_string(&r).context("cannot encode the soak report").failed()?);
        if r.collisions + r.no_fly_incursions + r.panics + r.nan + r.errors > 0 {
            return Err(Fail::Run(anyhow!("the soak found invariant violations (see `examples` in the JSON)")));
        }
        return Ok(());
    }
    print!("{}", soak_text(&r));
    if r.collisions + r.no_fly_incursions + r.panics + r.nan + r.errors > 0 {
        return Err(Fail::Run(anyhow!("the soak found invariant violations (see the examples above)")));
    }
    Ok(())
}

/// The soak's counts as the text `sarbox soak` prints.
fn soak_text(r: &sarbox_sim::experiments::soak::SoakReport) -> String {
    use std::fmt::Write as _;
    let mut s = String::new();
    macro_rules! line { ($($t:tt)*) => { let _ = writeln!(s, $($t)*); } }
    line!("missions:          {}", r.missions);
    line!("collisions:        {}  (referee: rapier, swept steps; scene end-pose check: {})", r.collisions, r.scene_collisions);
    line!("no-fly incursions: {}  (scene end-pose check: {})", r.no_fly_incursions, r.scene_no_fly_incursions);
    let closest = r.closest_breach_m.map_or(String::new(), |m| format!("; closest gap {m:.3} m"));
    line!(
        "clearance breaches: {} stretch(es) in {} mission(s){closest}  (not violations)",
        r.clearance_breaches,
        r.missions_with_clearance_breaches
    );
    line!("disagreements:     {} step(s) in {} mission(s) between the two judges", r.disagreements, r.missions_with_disagreements);
    line!("panics:            {}", r.panics);
    line!("stuck:             {}  (boxed in by no-fly cells: {})", r.stuck, r.boxed_in);
    line!("non-finite values: {}", r.nan);
    line!("planner fallbacks: {}", r.planner_fallbacks);
    line!("errors:            {}", r.errors);
    line!("unexplained:       {}", r.unexplained);
    line!("simulated:         {:.0} s in {:.1} s wall, {} epochs", r.sim_seconds, r.wall_s, r.epochs);
    for e in &r.examples {
        line!("  example {:?}: mission #{} seed {} ({}, {:?}): {}", e.issue, e.index, e.seed, e.world, e.planner, e.detail);
    }
    s
}

pub(super) fn worlds(a: WorldsArgs) -> Res {
    if let Some(dir) = &a.export {
        let files = bundled::export(dir, a.force).with_context(|| format!("cannot export the bundled worlds to {}", dir.display()));
        let files = match files {
            Err(e) if e.root_cause().downcast_ref::<std::io::Error>().is_some_and(|io| io.kind() == std::io::ErrorKind::AlreadyExists) => {
                return Err(Fail::Input(e));
            }
            r => r.failed()?,
        };
        println!("wrote {} bundled worlds into {}", files.len(), dir.display());
        return Ok(());
    }
    let list = bundled::list();
    if a.json {
        for w in &list {
            println!("{}", serde_json::to_string(w).context("cannot encode a world summary").failed()?);
        }
    } else {
        let width = list.iter().map(|w| w.name.len()).max().unwrap_or(0);
        println!("bundled worlds (compiled in; `sarbox worlds --export DIR` writes the files):");
        for w in &list {
            println!("  {:width$}  {:<20} {}", w.name, w.file, w.description);
        }
    }
    if list.iter().any(|w| !w.ok) {
        return Err(Fail::Run(anyhow!("some bundled worlds do not load")));
    }
    Ok(())
}

// ------------------------------------------------------------------------------------------
// plot, export, view
// ------------------------------------------------------------------------------------------

pub(super) fn view(a: ViewArgs) -> Res {
    use sarbox::replay::ReplayError;
    let (path, note) = sarbox::replay::write_for_folder(&a.dir).map_err(|e| match e {
        ReplayError::Folder(f) => folder_fail(f),
        e @ (ReplayError::NotAFolder { .. } | ReplayError::NotARun { .. } | ReplayError::Mission(_)) => Fail::Input(e.into()),
        e => Fail::Run(e.into()),
    })?;
    if let Some(why) = note {
        eprintln!("note: belief from report.json's snapshots only: {why}");
    }
    println!("{}", path.display());
    Ok(())
}

/// Draws figures into a temporary folder inside `dir`, then renames each into `dir`.
fn redraw_into(dir: &Path, draw: impl FnOnce(&Path) -> Result<Vec<PathBuf>, sarbox::plot::PlotError>) -> Res<Vec<PathBuf>> {
    let tmp = dir.join(format!(".plot-tmp-{}", std::process::id()));
    std::fs::create_dir_all(&tmp).with_context(|| format!("cannot write into {}", dir.display())).failed()?;
    let res = draw(&tmp);
    let out = match res {
        Ok(files) => {
            let mut out = Vec::new();
            for f in files {
                let name = f.file_name().map(PathBuf::from).unwrap_or_default();
                let dst = dir.join(&name);
                if let Err(e) = std::fs::rename(&f, &dst) {
                    let _ = std::fs::remove_dir_all(&tmp);
                    return Err(Fail::Run(anyhow!("cannot move {} into place: {e}", dst.display())));
                }
                out.push(dst);
            }
            Ok(out)
        }
        Err(e) => Err(Fail::Run(e.into())),
    };
    let _ = std::fs::remove_dir_all(&tmp);
    out
}

pub(super) fn plot(a: PlotArgs) -> Res {
    if !a.dir.is_dir() {
        return Err(Fail::Input(anyhow!("{} is not a folder", a.dir.display())));
    }
    let files = if experiments::is_experiment_folder(&a.dir) || a.dir.join("experiment.ron").is_file() {
        let outcome = experiments::load_folder(&a.dir).input()?;
        redraw_into(&a.dir, |tmp| sarbox::plot::experiment_figures(tmp, &outcome))?
    } else if a.dir.join("records.json").is_file() && !a.dir.join("report.json").is_file() {
        // A team comparison (`compare --drones`): its K-scaling figure.
        let path = a.dir.join("records.json");
        let text = std::fs::read_to_string(&path).with_context(|| format!("cannot read {}", path.display())).input()?;
        let records: Vec<sarbox_sim::experiments::team::TeamRecord> = serde_json::from_str(&text)
            .map_err(|e| anyhow!("{}:{}:{}: not the records of a team comparison: {e}", path.display(), e.line(), e.column()))
            .input()?;
        redraw_into(&a.dir, |tmp| sarbox::plot::k_scaling_figure(&tmp.join("k_scaling"), &records))?
    } else {
        let run = SavedRun::load(&a.dir).map_err(folder_fail)?;
        redraw_into(&a.dir, |tmp| sarbox::plot::run_figures(tmp, &run.config.world, &run.report))?
    };
    for f in files {
        println!("{}", f.display());
    }
    Ok(())
}

pub(super) fn export(a: ExportArgs) -> Res {
    // A world file or a bundled world's name: the world itself; anything else is a run folder.
    if a.dir.is_file() || (!a.dir.exists() && bundled::bundled_text(&a.dir.to_string_lossy()).is_some()) {
        return export_world(a);
    }
    let run = SavedRun::load(&a.dir).map_err(folder_fail)?;
    let format = match a.format {
        FormatArg::Plan => Format::Plan,
        FormatArg::Geojson => Format::GeoJson,
    };
    let source = match a.source {
        SourceArg::Flown => PathSource::Flown,
        SourceArg::Planned => PathSource::Planned,
    };
    let end = match a.end {
        EndArg::Rtl => MissionEnd::ReturnToLaunch,
        EndArg::Land => MissionEnd::Land,
    };
    let mut world = run.config.world.clone();
    if let Some(c) = a.clearance {
        let max = sarbox_sim::world::limits::MAX_CLEARANCE_M;
        if !(c.is_finite() && (0.0..=max).contains(&c)) {
            return Err(Fail::Input(anyhow!("--clearance {c}: must be a length in [0, {max}] metres")));
        }
        world.mission.clearance_m = c;
    }
    let text = export::export_text(&world, &run.report, format, source, end).input()?;
    let out = a.output.unwrap_or_else(|| a.dir.join(format!("path.{}", format.extension())));
    emit(&out, &text)
}

/// Writes an export to `out` atomically and prints its path, or prints the text itself for `-`.
fn emit(out: &std::path::Path, text: &str) -> Res {
    if out.as_os_str() == "-" {
        print!("{text}");
        return Ok(());
    }
    sarbox::write_atomic(out, text.as_bytes()).with_context(|| format!("cannot write {}", out.display())).failed()?;
    println!("{}", out.display());
    Ok(())
}

/// `sarbox export WORLD --format geojson`: the world itself (a world file or a bundled name).
fn export_world(a: ExportArgs) -> Res {
    let arg = a.dir.to_string_lossy().to_string();
    let world = bundled::load_world(&arg).input()?;
    if a.format != FormatArg::Geojson {
        return Err(anyhow!("`{arg}` is a world, not a run folder: a world exports only as --format geojson (a .plan needs a flown run)"))
            .input();
    }
    let text = sarbox::world_geojson::world_geojson_text(&world).input()?;
    let out = a.output.unwrap_or_else(|| a.dir.with_extension("geojson"));
    emit(&out, &text)
}
