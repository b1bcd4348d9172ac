//! A* on the fine raster against an independent Dijkstra (the `pathfinding` crate).

use pathfinding::prelude::dijkstra;
use proptest::prelude::*;
use sarbox_planner::ObstacleRaster;
use sarbox_planner::astar::{DIAGONAL, RasterSearch, STRAIGHT, UNREACHED};

fn raster_from(w: usize, bits: &[bool]) -> ObstacleRaster {
    let mut r = ObstacleRaster::free(w as f64, 1.0);
    r.blocked.copy_from_slice(&bits[..w * w]);
    r
}

/// Reference successors: 8-connected, no corner cutting, same integer costs.
fn succ(r: &ObstacleRaster, (x, y): (usize, usize)) -> Vec<((usize, usize), u32)> {
    let w = r.w as i64;
    let mut out = vec![];
    for dx in -1i64..=1 {
        for dy in -1i64..=1 {
            if dx == 0 && dy == 0 {
                continue;
            }
            let (nx, ny) = (x as i64 + dx, y as i64 + dy);
            if nx < 0 || ny < 0 || nx >= w || ny >= w {
                continue;
            }
            let (nx, ny) = (nx as usize, ny as usize);
            if r.is_blocked(nx, ny) {
                continue;
            }
            if dx != 0 && dy != 0 && (r.is_blocked(nx, y) || r.is_blocked(x, ny)) {
                continue;
            }
            out.push(((nx, ny), if dx != 0 && dy != 0 { DIAGONAL } else { STRAIGHT }));
        }
    }
    out
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    #[test]
    fn astar_equals_dijkstra(w in 2usize..24, bits in proptest::collection::vec(proptest::bool::weighted(0.3), 24 * 24),
                             s in (0usize..24, 0usize..24), g in (0usize..24, 0usize..24)) {
        let r = raster_from(w, &bits);
        let (s, g) = ((s.0 % w, s.1 % w), (g.0 % w, g.1 % w));
        let mut search = RasterSearch::new();
        let ours = search.astar(&r, s, g);
        let reference = if r.is_blocked(s.0, s.1) || r.is_blocked(g.0, g.1) {
            None
        } else {
            dijkstra(&s, |p| succ(&r, *p), |p| *p == g).map(|(_, c)| c)
        };
        prop_assert_eq!(ours.as_ref().map(|o| o.0), reference);
        if let Some((cost, path)) = ours {
            // The path is a real path: starts and ends right, free pixels, its steps sum to the cost.
            prop_assert_eq!(path[0], s);
            prop_assert_eq!(*path.last().unwrap(), g);
            let mut total = 0;
            for win in path.windows(2) {
                let step = succ(&r, win[0]).into_iter().find(|(p, _)| *p == win[1]);
                prop_assert!(step.is_some(), "illegal step {:?} -> {:?}", win[0], win[1]);
                total += step.unwrap().1;
            }
            prop_assert_eq!(total, cost);
        }
        // The reverse Dijkstra field gives the same cost from the goal to every start.
        let field = search.distance_field(&r, &[g]);
        let f = field[s.1 * w + s.0];
        prop_assert_eq!(if f == UNREACHED { None } else { Some(f) }, reference);
    }
}
