//! The bundled scenario folder `worlds/` and how world arguments are resolved against it.

use sarbox_sim::world::{World, WorldError};
use std::path::{Path, PathBuf};

/// The world flown when `sarbox run` is given none.
pub const DEFAULT_WORLD: &str = "neighborhood";

/// The bundled worlds folder: `./worlds` when it holds the bundled worlds, else the one of
/// the source tree sarbox was built from (`CARGO_MANIFEST_DIR/worlds`).
pub fn worlds_dir() -> Option<PathBuf> {
    let marker = format!("{DEFAULT_WORLD}.ron");
    let local = PathBuf::from("worlds");
    if local.join(&marker).is_file() {
        return Some(local);
    }
    let built = Path::new(env!("CARGO_MANIFEST_DIR")).join("worlds");
    built.join(&marker).is_file().then_some(built)
}

/// Resolves a world argument: an existing file as given, else a bundled world by name
/// (`small` or `small.ron`). Returns the argument unchanged when neither exists, so the
/// loader reports the missing file.
pub fn resolve_world(arg: &str) -> PathBuf {
    let p = PathBuf::from(arg);
    if p.exists() {
        return p;
    }
    if let Some(dir) = worlds_dir() {
        let file = if arg.ends_with(".ron") { arg.to_string() } else { format!("{arg}.ron") };
        let bare = Path::new(&file).file_name().map(PathBuf::from).unwrap_or_default();
        let cand = dir.join(bare);
        if cand.is_file() {
            return cand;
        }
    }
    p
}

/// One bundled world as `sarbox worlds` lists it.
#[derive(Debug)]
pub struct BundledWorld {
    /// File path.
    pub path: PathBuf,
    /// The world's name, or the file stem when it does not load.
    pub name: String,
    /// The one-line description, or the load error's first line.
    pub description: String,
    /// True when the world loads and validates.
    pub ok: bool,
}

/// Every `*.ron` file of the bundled folder, sorted by file name, each loaded and validated.
pub fn list() -> Result<Vec<BundledWorld>, WorldError> {
    let Some(dir) = worlds_dir() else {
        return Ok(Vec::new());
    };
    let rd = std::fs::read_dir(&dir).map_err(|e| WorldError::Io { path: dir.display().to_string(), source: e })?;
    let mut paths: Vec<PathBuf> =
        rd.filter_map(|e| e.ok().map(|e| e.path())).filter(|p| p.extension().is_some_and(|x| x == "ron")).collect();
    paths.sort();
    Ok(paths
        .into_iter()
        .map(|path| {
            let stem = path.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
            match World::load(&path) {
                Ok(w) => BundledWorld { path, name: w.name, description: w.description, ok: true },
                Err(e) => BundledWorld {
                    path,
                    name: stem,
                    description: format!("(does not load: {})", e.to_string().lines().next().unwrap_or("")),
                    ok: false,
                },
            }
        })
        .collect())
}

/// A one-line summary of a world, as `sarbox check` prints it.
pub fn summary(w: &World) -> String {
    let targets = w.targets().count();
    let plural = |n: usize, one: &str, many: &str| format!("{n} {}", if n == 1 { one } else { many });
    let belief = match &w.belief {
        sarbox_sim::world::BeliefSpec::Uniform => "uniform".to_string(),
        sarbox_sim::world::BeliefSpec::Peaks(p) => plural(p.len(), "peak", "peaks"),
        sarbox_sim::world::BeliefSpec::Polygons(r) => plural(r.len(), "region of interest", "regions of interest"),
        sarbox_sim::world::BeliefSpec::Raster(_) => "raster".to_string(),
    };
    format!(
        "{}: {:.0} m map, {n}x{n} grid, {}, {}, {}, {} ({} of interest), belief {}, planner {}, {:.0} s limit{}",
        w.name,
        w.map.size_m,
        plural(w.buildings.len(), "building", "buildings"),
        plural(w.trees.len(), "tree", "trees"),
        plural(w.no_fly.len(), "no-fly zone", "no-fly zones"),
        plural(w.vehicles.len(), "vehicle", "vehicles"),
        targets,
        belief,
        w.planner.kind.name(),
        w.mission.time_limit_s,
        if w.map.origin.is_some() { ", geo origin set" } else { "" },
        n = w.map.grid_n,
    )
}
