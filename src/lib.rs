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
//! - [`experiments`]: experiment folders (2D sweep, 2D and 3D comparisons): write, read, merge shards.

#![warn(missing_docs)]

pub mod bundled;
pub mod experiments;
pub mod export;
pub mod plot;
pub mod runfolder;

pub use sarbox_sim::VERSION;

/// Writes `bytes` to `path` atomically: a temporary file in the same folder, then a rename.
pub fn write_atomic(path: &std::path::Path, bytes: &[u8]) -> std::io::Result<()> {
    use std::io::Write as _;
    let dir = path.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(std::path::Path::new("."));
    let name = path.file_name().and_then(|n| n.to_str()).unwrap_or("out");
    let tmp = dir.join(format!(".{name}.tmp-{}", std::process::id()));
    let res = (|| {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        std::fs::rename(&tmp, path)
    })();
    if res.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    res
}
