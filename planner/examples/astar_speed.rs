//! Times raster A* and Dijkstra fields on the paper map: `cargo run --release -p sarbox-planner --example astar_speed`
use sarbox_planner::astar::RasterSearch;
use sarbox_planner::*;
use std::time::Instant;
fn main() {
    let mut raster = ObstacleRaster::free(400.0, 1.0);
    for (x0, y0, x1, y1) in [(60.0, 60.0, 100.0, 140.0), (180.0, 200.0, 260.0, 230.0), (300.0, 40.0, 330.0, 120.0), (120.0, 300.0, 170.0, 350.0)] {
        raster.block_rect(x0, y0, x1, y1);
    }
    let mut s = RasterSearch::new();
    let free = ObstacleRaster::free(400.0, 1.0);
    let t = Instant::now();
    for _ in 0..100 { s.astar_cost(&free, (10, 10), (390, 300)); }
    println!("open astar: {:.1} us/call, {} expansions/call", t.elapsed().as_secs_f64() / 100.0 * 1e6, s.expanded() / 100);
    let t = Instant::now();
    let mut tot = 0u64;
    for k in 0..200 {
        let g = ((k * 37) % 400, (k * 91) % 400);
        let g = (g.0.min(399), g.1.min(399));
        if let Some(c) = s.astar_cost(&raster, (10, 10), g) { tot += c as u64; }
    }
    println!("astar: {:.1} us/call ({tot})", t.elapsed().as_secs_f64() / 200.0 * 1e6);
    let t = Instant::now();
    for _ in 0..10 { let f = s.distance_field(&raster, &[(150, 150)]); tot += f[5] as u64; }
    println!("field: {:.2} ms/field", t.elapsed().as_secs_f64() / 10.0 * 1e3);
    let f = s.distance_field(&raster, &[(150, 150)]);
    println!("reached {} of {}; f(10,10)={} astar={:?}", f.iter().filter(|d| **d != u32::MAX).count(), f.len(), f[10 * 400 + 10], s.astar_cost(&raster, (10, 10), (150, 150)));
}
#[allow(dead_code)]
fn check() {}
#[allow(dead_code)]
fn open_field() {}
