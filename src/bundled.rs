//! The bundled worlds, compiled into the binary, and how world arguments are resolved.
//!
//! The files of `worlds/` are embedded with `include_str!`, so a copied or installed `sarbox`
//! runs the README's commands without the source tree; `sarbox worlds --export DIR` writes
//! them out for editing.

use sarbox_sim::world::{World, WorldError};
use std::path::{Path, PathBuf};

/// The world flown when `sarbox run` is given none.
pub const DEFAULT_WORLD: &str = "neighborhood";

/// Every bundled world as (file stem, RON text), sorted by name. A test checks that this list
/// and the `worlds/` folder hold the same files.
pub const BUNDLED: &[(&str, &str)] = &[
    ("courtyard", include_str!("../worlds/courtyard.ron")),
    ("dense", include_str!("../worlds/dense.ron")),
    ("helsinki", include_str!("../worlds/helsinki.ron")),
    ("large", include_str!("../worlds/large.ron")),
    ("moving", include_str!("../worlds/moving.ron")),
    ("neighborhood", include_str!("../worlds/neighborhood.ron")),
    ("nofly_window", include_str!("../worlds/nofly_window.ron")),
    ("one_peak", include_str!("../worlds/one_peak.ron")),
    ("small", include_str!("../worlds/small.ron")),
    ("streets", include_str!("../worlds/streets.ron")),
    ("three_peaks", include_str!("../worlds/three_peaks.ron")),
    ("two_peaks", include_str!("../worlds/two_peaks.ron")),
    ("uniform", include_str!("../worlds/uniform.ron")),
    ("windy", include_str!("../worlds/windy.ron")),
];

/// A world argument that is neither a file nor a bundled world, or a world that does not load.
#[derive(Debug, thiserror::Error)]
pub enum WorldArgError {
    /// Neither a file nor a bundled name.
    #[error("no world file or bundled world named `{name}` (bundled: {bundled}; `sarbox worlds` lists them)")]
    Unknown {
        /// The argument.
        name: String,
        /// The bundled world names, comma-separated.
        bundled: String,
    },
    /// The file or the bundled text does not load.
    #[error(transparent)]
    World(#[from] WorldError),
}

/// The embedded text of bundled world `name` (`small`, `small.ron` or `worlds/small.ron`).
pub fn bundled_text(name: &str) -> Option<(&'static str, &'static str)> {
    let file = Path::new(name).file_name()?.to_str()?;
    let stem = file.strip_suffix(".ron").unwrap_or(file);
    BUNDLED.iter().copied().find(|(n, _)| *n == stem)
}

/// The bundled names, comma-separated (for messages).
pub fn bundled_names() -> String {
    BUNDLED.iter().map(|(n, _)| *n).collect::<Vec<_>>().join(", ")
}

/// Loads a world argument: an existing file as given, else a bundled world by name (`small`,
/// `small.ron`, or a `worlds/small.ron` that does not exist here). Errors in a bundled world
/// name it as `worlds/NAME.ron (bundled)`.
pub fn load_world(arg: &str) -> Result<World, WorldArgError> {
    let p = PathBuf::from(arg);
    if p.exists() {
        return Ok(World::load(&p)?);
    }
    match bundled_text(arg) {
        Some((name, text)) => Ok(World::from_str(text, &format!("worlds/{name}.ron (bundled)"))?),
        None => Err(WorldArgError::Unknown { name: arg.to_string(), bundled: bundled_names() }),
    }
}

/// One bundled world as `sarbox worlds` lists it.
#[derive(Debug, serde::Serialize)]
pub struct BundledWorld {
    /// File name (`small.ron`).
    pub file: String,
    /// The world's name, or the file stem when it does not load.
    pub name: String,
    /// The one-line description, or the load error's first line.
    pub description: String,
    /// True when the world loads and validates.
    pub ok: bool,
}

/// Every bundled world, sorted by name, each loaded and validated.
pub fn list() -> Vec<BundledWorld> {
    BUNDLED
        .iter()
        .map(|(stem, text)| {
            let file = format!("{stem}.ron");
            match World::from_str(text, &format!("worlds/{file} (bundled)")) {
                Ok(w) => BundledWorld { file, name: w.name, description: w.description, ok: true },
                Err(e) => BundledWorld {
                    file,
                    name: stem.to_string(),
                    description: format!("(does not load: {})", e.to_string().lines().next().unwrap_or("")),
                    ok: false,
                },
            }
        })
        .collect()
}

/// Writes every bundled world file into `dir` (created if missing), refusing to overwrite a
/// file unless `force`. Returns the paths written.
pub fn export(dir: &Path, force: bool) -> std::io::Result<Vec<PathBuf>> {
    std::fs::create_dir_all(dir)?;
    let mut out = Vec::new();
    for (stem, _) in BUNDLED {
        let path = dir.join(format!("{stem}.ron"));
        if path.exists() && !force {
            return Err(std::io::Error::new(
                std::io::ErrorKind::AlreadyExists,
                format!("{} exists (use --force to overwrite)", path.display()),
            ));
        }
        out.push(path);
    }
    for ((_, text), path) in BUNDLED.iter().zip(&out) {
        crate::write_atomic(path, text.as_bytes())?;
    }
    Ok(out)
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
        sarbox_sim::world::BeliefSpec::Ring(r) => {
            format!("ring prior ({}, last known at {:.0}, {:.0})", r.category_name(), r.last_known.x, r.last_known.y)
        }
    };
    format!(
        "{}: {:.0} m map, {n}x{n} grid, {}, {}, {}, {} ({} of interest), belief {}, planner {}, {:.0} s limit{}",
        w.name,
        w.map.size_m,
        plural(w.buildings.len() + w.polygon_buildings.len(), "building", "buildings"),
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

#[cfg(test)]
mod tests {
    use super::*;

    /// `BUNDLED` lists exactly the files of `worlds/`, each with that file's text.
    #[test]
    fn bundled_list_matches_the_worlds_folder() {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("worlds");
        let mut stems: Vec<String> = std::fs::read_dir(&dir)
            .unwrap()
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| p.extension().is_some_and(|x| x == "ron"))
            .map(|p| p.file_stem().unwrap().to_string_lossy().into_owned())
            .collect();
        stems.sort();
        let listed: Vec<&str> = BUNDLED.iter().map(|(n, _)| *n).collect();
        assert_eq!(listed, stems, "add a new world file to BUNDLED (sorted)");
        for (n, t) in BUNDLED {
            assert_eq!(*t, std::fs::read_to_string(dir.join(format!("{n}.ron"))).unwrap());
        }
        assert!(bundled_text("worlds/small.ron").is_some() && bundled_text("small").is_some() && bundled_text("smal").is_none());
    }
}
