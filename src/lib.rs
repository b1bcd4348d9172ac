//! sarbox: the command-line layer over `sarbox-planner` and `sarbox-sim`, as a library.
//!
//! Everything the `sarbox` binary does is a call into one of these modules, so a user can
//! do the same from Rust:
//! - [`bundled`]: find the bundled `worlds/` folder and list its worlds;
//! - [`runfolder`]: the resolved run config (`config.ron`), the results files, and writing a
//!   run folder atomically;
//! - [`plot`]: the figures (path plot, belief maps, probability of success, sweep heatmap,
//!   planner comparison), headless, with the font kept in `assets/fonts/`;
//! - [`export`]: the flown or planned path as a QGroundControl `.plan` mission and as GeoJSON;
//! - [`experiments`]: experiment folders (2D sweep, 2D and 3D comparisons): write, read, merge shards;
//! - [`report`]: the Markdown tables, CSV files and sentences of an experiment folder, from the
//!   numbers the sim crate computes;
//! - [`replay`]: the self-contained `replay.html` page of a run (and a 3D comparison's replays);
//! - [`request`]: the setup rules every front end shares (world labels, the planning-cost
//!   override, the start check) with typed errors.

#![warn(missing_docs)]

pub mod bundled;
pub mod experiments;
pub mod export;
pub mod plot;
pub mod replay;
pub mod report;
pub mod request;
pub mod runfolder;
pub mod team_export;
pub mod world_geojson;

pub use sarbox_sim::VERSION;

/// Temporary outputs being written (hidden folders and files), removed by [`remove_pending`]
/// when the process is interrupted (Ctrl-C, SIGTERM) so no half-written output is left behind.
static PENDING: std::sync::Mutex<Vec<std::path::PathBuf>> = std::sync::Mutex::new(Vec::new());

/// Registers a temporary output to remove if the process is interrupted.
pub fn register_pending(path: &std::path::Path) {
    if let Ok(mut p) = PENDING.lock() {
        p.push(path.to_path_buf());
    }
}

/// Forgets a temporary output (it was committed or removed).
pub fn unregister_pending(path: &std::path::Path) {
    if let Ok(mut p) = PENDING.lock() {
        p.retain(|q| q != path);
    }
}

/// Removes every registered temporary output (called by the interrupt handler).
pub fn remove_pending() -> usize {
    let Ok(mut p) = PENDING.lock() else { return 0 };
    let n = p.len();
    for path in p.drain(..) {
        if path.is_dir() {
            let _ = std::fs::remove_dir_all(&path);
        } else {
            let _ = std::fs::remove_file(&path);
        }
    }
    n
}

/// Writes `bytes` to `path` atomically: a temporary file in the same folder, then a rename.
pub fn write_atomic(path: &std::path::Path, bytes: &[u8]) -> std::io::Result<()> {
    use std::io::Write as _;
    let dir = path.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(std::path::Path::new("."));
    let name = path.file_name().and_then(|n| n.to_str()).unwrap_or("out");
    let tmp = dir.join(format!(".{name}.tmp-{}", std::process::id()));
    register_pending(&tmp);
    let res = (|| {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        std::fs::rename(&tmp, path)
    })();
    if res.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    unregister_pending(&tmp);
    res
}
