//! Syntax and semantic errors of world files: positions, carets and field paths.

mod common;
use common::*;
use sarbox_sim::world::{Conditions, PerceptionSpec, World, WorldError, limits};

const BASE: &str = r#"// test world
World(
    name: "t",
    description: "error tests",
    map: (size_m: 100, grid_n: 10),
    start: (position: (x: 5, y: 5)),
    buildings: [
        (center: (x: 30, y: 30), size: (x: 10, y: 10), height_m: 8),
        (center: (x: 70, y: 30), size: (x: 12, y: 12), height_m: 12, yaw_deg: 45),
        (center: (x: 30, y: 70), size: (x: 10, y: 10), height_m: 6),
    ],
    trees: [(position: (x: 50, y: 12))],
    no_fly: [
        (name: "a", shape: Box(center: (x: 50, y: 90), size: (x: 10, y: 4))),
        (name: "b", shape: Cylinder(center: (x: 90, y: 90), radius_m: 3), no_earlier_than_s: 10, no_later_than_s: 20),
        (name: "c", shape: Polygon(points: [(x: 80, y: 10), (x: 95, y: 10), (x: 95, y: 20)])),
    ],
    vehicles: [
        (class: Sedan, colour: Red, position: (x: 50, y: 50)),
        (class: Suv, colour: Red, position: (x: 55, y: 50)),
    ],
    interest: [(class: Sedan, colour: Red)],
    belief: Uniform,
)
"#;

/// `BASE` with one edit.
fn edit(from: &str, to: &str) -> String {
    edit_once(BASE, from, to)
}

#[test]
fn base_world_is_valid() {
    let w = World::from_str(BASE, "t.ron").unwrap();
    assert_eq!(w.targets().count(), 1);
    assert_eq!(w.distractors().count(), 1);
}

#[test]
fn syntax_error_has_line_column_and_caret() {
    let text = edit("height_m: 6),", "height_m: 6 oops),");
    let e = err(&text);
    let WorldError::Syntax { location, ref snippet, .. } = e else { panic!("{e}") };
    assert_eq!(location.line, 10);
    let line = text.lines().nth(9).unwrap();
    let col = line.find("oops").unwrap() + 1;
    assert_eq!(location.column, col, "{e}");
    let msg = e.to_string();
    assert!(msg.starts_with(&format!("t.ron:10:{col}: error:")), "{msg}");
    assert!(snippet.contains(line), "{snippet}");
    let caret_line = snippet.lines().last().unwrap();
    // The caret sits under the column: gutter "   | " is 5 chars wide for a 2-digit line.
    assert_eq!(caret_line.find('^').unwrap(), 5 + col - 1, "{snippet}");
}

#[test]
fn unknown_field_is_rejected_with_its_position() {
    let e = err(&edit("radius_m: 3)", "radius_m: 3, height: 4)"));
    let WorldError::Syntax { location, message, .. } = &e else { panic!("{e}") };
    assert!(message.contains("height"), "{message}");
    assert_eq!(location.line, 15);
    let e = err(&edit("name: \"t\",", "name: \"t\", colour: Red,"));
    assert!(matches!(e, WorldError::Syntax { .. }), "{e}");
    assert!(e.to_string().contains("colour"));
}

#[test]
fn wrong_type_and_missing_field_are_syntax_errors() {
    let e = err(&edit("height_m: 8)", "height_m: \"tall\")"));
    assert!(matches!(e, WorldError::Syntax { location, .. } if location.line == 8), "{e}");
    let e = err(&edit("start: (position: (x: 5, y: 5)),\n", ""));
    assert!(e.to_string().contains("start"), "{e}");
    let e = err(&edit("class: Suv", "class: Hovercraft"));
    assert!(matches!(e, WorldError::Syntax { .. }), "{e}");
}

#[test]
fn options_accept_plain_and_some_forms() {
    let w = World::from_str(&edit("no_later_than_s: 20", "no_later_than_s: Some(20)"), "t.ron").unwrap();
    assert_eq!(w.no_fly[1].no_later_than_s, Some(20.0));
    assert_eq!(w.no_fly[1].no_earlier_than_s, Some(10.0));
}

#[test]
fn semantic_errors_name_the_field_and_position() {
    let text = edit("size: (x: 12, y: 12)", "size: (x: -12, y: 12)");
    let e = err(&text);
    has_path(&e, "buildings[1].size.x");
    let i = &e.issues()[0];
    let loc = i.location.expect("located");
    assert_eq!(loc.line, 9);
    let line = text.lines().nth(8).unwrap();
    assert_eq!(loc.column, line.find("-12").unwrap() + 1);
    assert!(i.snippet.as_ref().unwrap().contains("^^^"), "{e}");
    assert!(e.to_string().contains("t.ron:9:"), "{e}");
}

#[test]
fn all_semantic_errors_are_reported() {
    let text = edit("height_m: 8)", "height_m: 0)")
        .replace("(x: 10, y: 4)", "(x: 10, y: -4)")
        .replace("radius_m: 3)", "radius_m: 0)")
        .replace("grid_n: 10", "grid_n: 0");
    let e = err(&text);
    for p in ["map.grid_n", "buildings[0].height_m", "no_fly[0].shape.size.y", "no_fly[1].shape.radius_m"] {
        has_path(&e, p);
    }
    assert!(e.issues().iter().all(|i| i.location.is_some()));
}

#[test]
fn target_or_start_inside_a_building() {
    // (70, 30) is the centre of the rotated building; (76.5, 30) lies inside its rotated
    // footprint but (76.5, 24) only inside the unrotated one.
    let e = err(&edit("position: (x: 50, y: 50)", "position: (x: 70, y: 36)"));
    has_path(&e, "vehicles[0].position");
    assert!(e.to_string().contains("buildings[1]"), "{e}");
    assert!(World::from_str(&edit("position: (x: 50, y: 50)", "position: (x: 76.5, y: 24)"), "t").is_ok());
    let e = err(&edit("position: (x: 50, y: 50)", "position: (x: 70, y: 38.4)"));
    has_path(&e, "vehicles[0].position");
    let e = err(&edit("start: (position: (x: 5, y: 5))", "start: (position: (x: 30, y: 34))"));
    has_path(&e, "start.position");
    let e = err(&edit("start: (position: (x: 5, y: 5))", "start: (position: (x: -1, y: 5))"));
    has_path(&e, "start.position");
    assert!(e.to_string().contains("outside the map"), "{e}");
    let e = err(&edit("position: (x: 55, y: 50)", "position: (x: 155, y: 50)"));
    has_path(&e, "vehicles[1].position");
}

#[test]
fn nofly_window_must_not_end_before_it_starts() {
    let e = err(&edit("no_earlier_than_s: 10, no_later_than_s: 20", "no_earlier_than_s: 30, no_later_than_s: 20"));
    has_path(&e, "no_fly[1].no_later_than_s");
    assert!(e.to_string().contains("before it starts"), "{e}");
    let e = err(&edit("(name: \"a\", shape", "(name: \"a\", z_min_m: 50, z_max_m: 20, shape"));
    has_path(&e, "no_fly[0].z_max_m");
}

#[test]
fn polygon_problems() {
    let few = edit("[(x: 80, y: 10), (x: 95, y: 10), (x: 95, y: 20)]", "[(x: 80, y: 10), (x: 95, y: 10)]");
    let e = err(&few);
    has_path(&e, "no_fly[2].shape.points");
    assert!(e.to_string().contains("at least 3"), "{e}");
    // A bow tie.
    let bow = edit("[(x: 80, y: 10), (x: 95, y: 10), (x: 95, y: 20)]", "[(x: 80, y: 10), (x: 95, y: 20), (x: 95, y: 10), (x: 80, y: 20)]");
    let e = err(&bow);
    has_path(&e, "no_fly[2].shape.points");
    assert!(e.to_string().contains("self-intersecting"), "{e}");
    // Belief polygons are checked the same way.
    let e = err(&edit(
        "belief: Uniform,",
        "belief: Polygons([(points: [(x: 10, y: 10), (x: 90, y: 10), (x: 90, y: 90)]), (points: [(x: 0, y: 0), (x: 50, y: 50), (x: 50, y: 0), (x: 0, y: 50)])]),",
    ));
    assert_eq!(e.paths(), ["belief.polygons[1].points"], "{e}");
    let loc = e.issues()[0].location.unwrap();
    assert_eq!(loc.line, 23);
    // A repeated closing point is explained.
    let e =
        err(&edit("[(x: 80, y: 10), (x: 95, y: 10), (x: 95, y: 20)]", "[(x: 80, y: 10), (x: 95, y: 10), (x: 95, y: 20), (x: 80, y: 10)]"));
    assert!(e.to_string().contains("close implicitly"), "{e}");
}

#[test]
fn belief_without_mass_inside_the_map() {
    let e = err(&edit("belief: Uniform,", "belief: Peaks([(center: (x: 50000, y: 50000), sigma_m: 5)]),"));
    has_path(&e, "belief");
    assert!(e.to_string().contains("no mass"), "{e}");
    let e = err(&edit("belief: Uniform,", "belief: Polygons([(points: [(x: 200, y: 200), (x: 300, y: 200), (x: 300, y: 300)])]),"));
    has_path(&e, "belief");
    let e = err(&edit("belief: Uniform,", "belief: Raster([0, 0, 0])"));
    has_path(&e, "belief.raster");
    let zeros = vec!["0"; 100].join(", ");
    let e = err(&edit("belief: Uniform,", &format!("belief: Raster([{zeros}]),")));
    has_path(&e, "belief");
    let e = err(&edit("belief: Uniform,", "belief: Peaks([(center: (x: 50, y: 50), sigma_m: -5)]),"));
    has_path(&e, "belief.peaks[0].sigma_m");
    assert_eq!(e.issues()[0].location.unwrap().line, 23);
}

#[test]
fn nan_and_infinity_are_refused_everywhere() {
    let e = err(&edit("center: (x: 30, y: 70)", "center: (x: NaN, y: 70)"));
    has_path(&e, "buildings[2].center.x");
    let e = err(&edit("position: (x: 50, y: 12)", "position: (x: 50, y: inf)"));
    has_path(&e, "trees[0].position.y");
    let e = err(&edit("interest:", "camera: (range_m: -inf),\n    perception: (p_detect_max: NaN),\n    interest:"));
    has_path(&e, "camera.range_m");
    has_path(&e, "perception.p_detect_max");
    let e = err(&edit("interest:", "mission: (time_limit_s: NaN, sim_dt_s: inf),\n    interest:"));
    has_path(&e, "mission.time_limit_s");
    has_path(&e, "mission.sim_dt_s");
}

#[test]
fn grid_and_lists_too_large_are_refused_before_allocation() {
    let e = err(&edit("grid_n: 10", "grid_n: 60000"));
    has_path(&e, "map.grid_n");
    assert!(e.to_string().contains(&limits::MAX_GRID_N.to_string()), "{e}");
    let e = err(&edit("size_m: 100", "size_m: 1e9"));
    has_path(&e, "map.size_m");
    assert!(e.to_string().contains("limit"), "{e}");
    // The helpers refuse too, without allocating N² cells.
    let mut w = World::from_str(BASE, "t").unwrap();
    w.map.grid_n = u16::MAX;
    assert!(w.belief_prior().is_err());
    // A map too large for the planner's fine raster names planner.raster_m.
    let e = err(&edit("size_m: 100", "size_m: 20000"));
    has_path(&e, "planner.raster_m");
    // Object counts.
    let mut w = World::from_str(BASE, "t").unwrap();
    let tree = w.trees[0].clone();
    w.trees = vec![tree; limits::MAX_OBJECTS + 1];
    let e = w.validate().unwrap_err();
    assert_eq!(e.paths(), ["trees"], "{e}");
}

#[test]
fn planner_errors_are_mapped_under_planner() {
    let e = err(&edit("belief: Uniform,", "belief: Uniform,\n    planner: (alpha: -1, p_eps: 2, pomcp: (discount: 0, max_depth: 0)),"));
    for p in ["planner.alpha", "planner.p_eps", "planner.pomcp.discount", "planner.pomcp.max_depth"] {
        has_path(&e, p);
    }
    let alpha = e.issues().iter().find(|i| i.path == "planner.alpha").unwrap();
    assert_eq!(alpha.location.unwrap().line, 24);
    let e = err(&edit("belief: Uniform,", "belief: Uniform,\n    planner: (height: (h_init_m: 20)),"));
    has_path(&e, "planner.height");
    let e = err(&edit("interest:", "mission: (h_init_m: 20, h_max_m: 10, tau: 30),\n    interest:"));
    has_path(&e, "mission.h_max_m");
    has_path(&e, "mission.tau");
}

#[test]
fn other_semantic_checks() {
    let e = err(&edit("interest: [(class: Sedan, colour: Red)],", "interest: [(class: Van, colour: Green)],"));
    has_path(&e, "interest");
    let e = err(&edit("(name: \"b\"", "(name: \"a\""));
    has_path(&e, "no_fly[1].name");
    let e = err(&edit("name: \"t\"", "name: \"\""));
    has_path(&e, "name");
    let e = err(&edit("interest:", "camera: (frame_rate_hz: 100),\n    interest:"));
    has_path(&e, "camera.frame_rate_hz");
    // Start inside an active no-fly zone.
    let e = err(&edit("start: (position: (x: 5, y: 5))", "start: (position: (x: 50, y: 90))"));
    has_path(&e, "start.position");
    // ...but not when the zone only opens later.
    assert!(World::from_str(&edit("start: (position: (x: 5, y: 5))", "start: (position: (x: 90, y: 90))"), "t").is_ok());
}

#[test]
fn io_errors_name_the_path() {
    let e = World::load("/nonexistent/world.ron").unwrap_err();
    assert!(matches!(e, WorldError::Io { .. }));
    assert!(e.to_string().contains("/nonexistent/world.ron"));
}

#[test]
fn conditions_shorten_range_and_raise_confusion() {
    let clear = PerceptionSpec::default().effective();
    assert_eq!(clear.range_half_m, 40.0);
    for c in [Conditions::Fog, Conditions::Night, Conditions::Rain] {
        let e = PerceptionSpec { conditions: c, ..PerceptionSpec::default() }.effective();
        assert!(e.range_half_m < clear.range_half_m, "{c:?}");
        assert!(e.class_confusion > clear.class_confusion && e.colour_confusion > clear.colour_confusion, "{c:?}");
        assert!(e.p_detect_max <= clear.p_detect_max);
    }
    let fog = PerceptionSpec { conditions: Conditions::Fog, ..PerceptionSpec::default() }.effective();
    assert_eq!(fog.range_half_m, 20.0);
    assert!((clear.p_detect_at(40.0) - 0.95 / 2.0).abs() < 1e-12);
    // Confusion is capped at 0.5.
    let p = PerceptionSpec { conditions: Conditions::Night, colour_confusion: 0.4, ..PerceptionSpec::default() }.effective();
    assert_eq!(p.colour_confusion, 0.5);
}

// Moving vehicles (`vehicles[k].route`) and `mission.target_speed_mps`.

/// BASE with vehicles[0] (the red sedan at (50, 50), line 19) driving `route`.
fn with_route(route: &str) -> String {
    edit("position: (x: 50, y: 50))", &format!("position: (x: 50, y: 50), route: {route})"))
}

/// Column (1-based) of the first `needle` on line `line` (1-based) of `text`.
fn column_of(text: &str, line: usize, needle: &str) -> usize {
    text.lines().nth(line - 1).unwrap().find(needle).unwrap_or_else(|| panic!("`{needle}` not on line {line}")) + 1
}

#[test]
fn a_valid_route_loads() {
    let w = World::from_str(&with_route("(waypoints: [(x: 50, y: 80), (x: 80, y: 80)], speed_mps: 3)"), "t.ron").unwrap();
    assert!(w.vehicles[0].is_moving());
    // The same with Some(...), every field written.
    let text = with_route("Some((waypoints: [(x: 50, y: 80), (x: 80, y: 80)], speed_mps: 3, mode: Once, start_s: 5))");
    assert!(World::from_str(&text, "t.ron").is_ok());
}

#[test]
fn route_unknown_field_and_mode_are_syntax_errors() {
    let e = err(&with_route("(waypoints: [(x: 50, y: 80)], speed: 3)"));
    let WorldError::Syntax { location, message, .. } = &e else { panic!("{e}") };
    assert_eq!(location.line, 19);
    assert!(message.contains("speed"), "{message}");
    let e = err(&with_route("(waypoints: [(x: 50, y: 80)], speed_mps: 3, mode: Twice)"));
    assert!(matches!(e, WorldError::Syntax { location, .. } if location.line == 19), "{e}");
    let e = err(&with_route("(speed_mps: 3)"));
    assert!(e.to_string().contains("waypoints"), "{e}");
}

#[test]
fn route_without_waypoints() {
    let text = with_route("(waypoints: [], speed_mps: 3)");
    let e = err(&text);
    let (line, col, msg) = located(&e, "vehicles[0].route.waypoints");
    assert_eq!((line, col), (19, column_of(&text, 19, "[]")), "{e}");
    assert!(msg.contains("at least one waypoint") && msg.contains("two points in all"), "{msg}");
    assert_eq!(e.issues().len(), 1, "{e}");
}

#[test]
fn route_with_too_many_waypoints_is_refused_before_checking_them() {
    // Every waypoint is also off the map: only the count is reported.
    let many = vec!["(x: 500, y: 80)"; limits::MAX_POLYGON_POINTS + 1].join(", ");
    let e = err(&with_route(&format!("(waypoints: [{many}], speed_mps: 3)")));
    let (line, _, msg) = located(&e, "vehicles[0].route.waypoints");
    assert_eq!(line, 19);
    assert!(msg.contains(&limits::MAX_POLYGON_POINTS.to_string()), "{msg}");
    assert_eq!(e.issues().len(), 1, "{e}");
}

#[test]
fn route_waypoint_not_finite_or_off_the_map() {
    let text = with_route("(waypoints: [(x: 50, y: 80), (x: NaN, y: 80)], speed_mps: 3)");
    let e = err(&text);
    let (line, col, _) = located(&e, "vehicles[0].route.waypoints[1].x");
    assert_eq!((line, col), (19, column_of(&text, 19, "NaN")));
    let e = err(&with_route("(waypoints: [(x: 50, y: 80), (x: 50, y: -inf)], speed_mps: 3)"));
    located(&e, "vehicles[0].route.waypoints[1].y");

    let text = with_route("(waypoints: [(x: 50, y: 80), (x: 150, y: 80)], speed_mps: 3)");
    let e = err(&text);
    let (line, col, msg) = located(&e, "vehicles[0].route.waypoints[1]");
    assert_eq!((line, col), (19, column_of(&text, 19, "(x: 150")));
    assert!(msg.contains("(150, 80) is outside the map [0, 100] x [0, 100]"), "{msg}");
    // Huge values are reported, never a panic.
    let e = err(&with_route("(waypoints: [(x: 1e308, y: -1e308)], speed_mps: 1e308, start_s: 1e308)"));
    located(&e, "vehicles[0].route.waypoints[0]");
}

#[test]
fn route_waypoint_inside_a_building() {
    let e = err(&with_route("(waypoints: [(x: 30, y: 31)], speed_mps: 3)"));
    let (line, _, msg) = located(&e, "vehicles[0].route.waypoints[0]");
    assert_eq!(line, 19);
    assert!(msg.contains("inside buildings[0]"), "{msg}");
    // The legs into it are not reported again.
    assert_eq!(e.issues().len(), 1, "{e}");
}

#[test]
fn route_speed_must_be_positive_and_finite() {
    for bad in ["0", "-2", "NaN", "inf"] {
        let text = with_route(&format!("(waypoints: [(x: 50, y: 80)], speed_mps: {bad})"));
        let e = err(&text);
        let (line, col, msg) = located(&e, "vehicles[0].route.speed_mps");
        assert_eq!((line, col), (19, column_of(&text, 19, &format!("speed_mps: {bad}")) + "speed_mps: ".len()), "{e}");
        assert!(msg.contains("positive finite"), "{msg}");
    }
}

#[test]
fn route_start_must_be_finite_and_not_negative() {
    for bad in ["-1", "NaN", "inf"] {
        let text = with_route(&format!("(waypoints: [(x: 50, y: 80)], speed_mps: 3, start_s: {bad})"));
        let e = err(&text);
        let (line, col, msg) = located(&e, "vehicles[0].route.start_s");
        assert_eq!((line, col), (19, column_of(&text, 19, &format!("start_s: {bad}")) + "start_s: ".len()), "{e}");
        assert!(msg.contains(">= 0"), "{msg}");
    }
}

#[test]
fn route_leg_through_a_building() {
    // (50, 20) -> (10, 30) passes through buildings[0] ([25, 35] x [25, 35]).
    let text = with_route("(waypoints: [(x: 50, y: 20), (x: 10, y: 30)], speed_mps: 3, mode: Once)");
    let e = err(&text);
    let (line, col, msg) = located(&e, "vehicles[0].route.waypoints[1]");
    assert_eq!((line, col), (19, column_of(&text, 19, "(x: 10, y: 30)")));
    assert_eq!(msg, "the leg from (50, 20) to (10, 30) crosses buildings[0]; route around it (add a waypoint)");
    assert_eq!(e.issues().len(), 1, "{e}");

    // The closing leg of a Loop, (10, 20) back to (50, 50), cuts the same building; Once does not drive it.
    let e = err(&with_route("(waypoints: [(x: 50, y: 20), (x: 10, y: 20)], speed_mps: 3)"));
    let (_, _, msg) = located(&e, "vehicles[0].route.waypoints[1]");
    assert!(msg.contains("closing leg from (10, 20) back to the vehicle's position (50, 50) crosses buildings[0]"), "{msg}");
    assert!(msg.contains("mode: Once"), "{msg}");
    assert!(World::from_str(&with_route("(waypoints: [(x: 50, y: 20), (x: 10, y: 20)], speed_mps: 3, mode: Once)"), "t").is_ok());
}

#[test]
fn route_leg_against_a_rotated_building() {
    // buildings[1] is 12 x 12 at (70, 30) turned 45°: a diamond reaching y = 38.49 at x = 70,
    // above the unrotated square's top (y = 36).
    let route = |wps: &str| {
        let from = "position: (x: 55, y: 50))";
        edit(from, &format!("position: (x: 55, y: 50), route: (waypoints: [{wps}], speed_mps: 3, mode: Once))"))
    };
    let e = err(&route("(x: 55, y: 37), (x: 85, y: 37)"));
    let (line, _, msg) = located(&e, "vehicles[1].route.waypoints[1]");
    assert_eq!(line, 20);
    assert!(msg.contains("crosses buildings[1]"), "{msg}");
    // Across the unrotated square's corner (x + y = 111), clear of the diamond (x + y <= 108.49).
    assert!(World::from_str(&route("(x: 71, y: 40), (x: 77, y: 34)"), "t").is_ok());
}

#[test]
fn target_speed_must_be_finite_and_not_negative() {
    for bad in ["-1", "NaN", "inf"] {
        let text = edit("interest:", &format!("mission: (target_speed_mps: {bad}),\n    interest:"));
        let e = err(&text);
        let (line, col, msg) = located(&e, "mission.target_speed_mps");
        assert_eq!((line, col), (22, column_of(&text, 22, bad)), "{e}");
        assert!(msg.contains("static targets"), "{msg}");
    }
    let w = World::from_str(&edit("interest:", "mission: (target_speed_mps: 2.5),\n    interest:"), "t").unwrap();
    assert_eq!(w.mission.target_speed_mps, 2.5);
}

/// A target under a canopy can never be found, a car inside a trunk cannot be;
/// both are refused with the field and a distance to move. A distractor under a canopy is fine.
#[test]
fn targets_under_canopies_and_cars_in_trunks_are_refused() {
    // The tree at (50, 12): trunk 0.3 m (default), canopy 3 m (default).
    let under =
        err(&edit("(class: Sedan, colour: Red, position: (x: 50, y: 50))", "(class: Sedan, colour: Red, position: (x: 51.5, y: 12))"));
    has_path(&under, "vehicles[0].position");
    let msg = under.to_string();
    assert!(msg.contains("under the canopy of trees[0]") && msg.contains("move it at least 1.5 m"), "{msg}");
    let trunk = err(&edit("(class: Suv, colour: Red, position: (x: 55, y: 50))", "(class: Suv, colour: Red, position: (x: 50.1, y: 12))"));
    has_path(&trunk, "vehicles[1].position");
    assert!(trunk.to_string().contains("distractor is inside the trunk of trees[0]"), "{trunk}");
    // A distractor in the shade is allowed.
    World::from_str(
        &edit("(class: Suv, colour: Red, position: (x: 55, y: 50))", "(class: Suv, colour: Red, position: (x: 51.5, y: 12))"),
        "t.ron",
    )
    .expect("a distractor under a canopy is a valid world");
}

#[test]
fn an_assumed_perception_is_checked_like_the_flown_one() {
    let text = BASE.replace(
        "    belief: Uniform,\n",
        "    belief: Uniform,\n    mission: (assumed_perception: Some((p_detect_max: 1.5, class_confusion: -0.1))),\n",
    );
    let e = err(&text);
    let (line, _, msg) = located(&e, "mission.assumed_perception.p_detect_max");
    assert_eq!(line, text.lines().position(|l| l.contains("assumed_perception")).unwrap() + 1);
    assert!(msg.contains("(0, 1]"), "{msg}");
    has_path(&e, "mission.assumed_perception.class_confusion");
    // The true detector's rates, written out, load.
    let ok =
        BASE.replace("    belief: Uniform,\n", "    belief: Uniform,\n    mission: (assumed_perception: Some((p_detect_max: 0.9))),\n");
    assert!(World::from_str(&ok, "t.ron").is_ok());
}

// Target motion models (`mission.target_motion`) and the street graph they move on.

/// BASE with a street along y = 50 (line 23) and `mission` (line 7) set to `mission`.
fn with_streets(streets: &str, mission: &str) -> String {
    let t = edit("    belief: Uniform,", &format!("    streets: {streets},\n    belief: Uniform,"));
    edit_once(&t, "    start: (position: (x: 5, y: 5)),", &format!("    start: (position: (x: 5, y: 5)),\n    mission: {mission},"))
}

const STREET: &str = r#"(nodes: [(x: 0, y: 50), (x: 100, y: 50)], edges: [(a: 0, b: 1, kind: "residential")])"#;
const STREETS_MODEL: &str = "(target_speed_mps: 2.5, target_motion: Streets)";

#[test]
fn a_route_on_the_street_graph_loads_under_a_street_model() {
    let text = with_streets(STREET, STREETS_MODEL);
    let text =
        edit_once(&text, "position: (x: 50, y: 50))", "position: (x: 50, y: 50), route: (waypoints: [(x: 90, y: 50)], speed_mps: 2.5))");
    World::from_str(&text, "t.ron").unwrap_or_else(|e| panic!("{e}"));
}

#[test]
fn a_route_off_the_street_graph_is_refused_under_a_street_model() {
    let text = with_streets(STREET, STREETS_MODEL);
    let text = edit_once(
        &text,
        "position: (x: 50, y: 50))",
        "position: (x: 50, y: 50), route: (waypoints: [(x: 90, y: 50), (x: 90, y: 80)], speed_mps: 2.5))",
    );
    let e = err(&text);
    let (line, col, msg) = located(&e, "vehicles[0].route.waypoints[1]");
    assert_eq!((line, col), (20, column_of(&text, 20, "(x: 90, y: 80)")), "{e}");
    assert!(msg.contains("from the nearest car street"), "{msg}");
    // The closing leg of a Loop route counts too: out along the street, back across the field.
    let text = with_streets(STREET, STREETS_MODEL);
    let text = edit_once(
        &text,
        "position: (x: 50, y: 50))",
        "position: (x: 50, y: 50), route: (waypoints: [(x: 90, y: 50), (x: 90, y: 50)], speed_mps: 2.5))",
    );
    assert!(World::from_str(&text, "t.ron").is_ok(), "a shuttle on the street is fine");
    // The same route is fine without a street model.
    let text = with_streets(STREET, "(target_speed_mps: 2.5)");
    let text =
        edit_once(&text, "position: (x: 50, y: 50))", "position: (x: 50, y: 50), route: (waypoints: [(x: 90, y: 80)], speed_mps: 2.5))");
    World::from_str(&text, "t.ron").unwrap_or_else(|e| panic!("{e}"));
}

#[test]
fn a_route_starting_off_the_streets_names_the_vehicle_position() {
    let text = with_streets(STREET, STREETS_MODEL);
    let text =
        edit_once(&text, "position: (x: 55, y: 50))", "position: (x: 55, y: 60), route: (waypoints: [(x: 55, y: 50)], speed_mps: 2.5))");
    let e = err(&text);
    let (line, col, _) = located(&e, "vehicles[1].position");
    assert_eq!((line, col), (21, column_of(&text, 21, "(x: 55, y: 60)")), "{e}");
}

#[test]
fn a_street_model_needs_car_streets() {
    let e = err(&with_streets(r#"(nodes: [(x: 0, y: 50), (x: 100, y: 50)], edges: [(a: 0, b: 1, kind: "footway")])"#, STREETS_MODEL));
    let (line, _, msg) = located(&e, "mission.target_motion");
    assert_eq!(line, 7, "{e}");
    assert!(msg.contains("no car street"), "{msg}");
}

#[test]
fn stay_put_outside_zero_one_is_refused() {
    for bad in ["1.5", "-0.1", "NaN"] {
        let text = with_streets(STREET, &format!("(target_speed_mps: 1.3, target_motion: OnFoot(stay_put: {bad}))"));
        let e = err(&text);
        let (line, col, msg) = located(&e, "mission.target_motion.stay_put");
        assert_eq!((line, col), (7, column_of(&text, 7, &format!("stay_put: {bad}")) + "stay_put: ".len()), "{e}");
        assert!(msg.contains("[0, 1]"), "{msg}");
    }
    let ok = with_streets(STREET, "(target_speed_mps: 1.3, target_motion: OnFoot(stay_put: 0.4))");
    World::from_str(&ok, "t.ron").unwrap_or_else(|e| panic!("{e}"));
}

#[test]
fn dangling_and_zero_length_street_edges_are_refused() {
    let graph = r#"(nodes: [(x: 0, y: 50), (x: 100, y: 50), (x: 100, y: 50)], edges: [(a: 0, b: 1, kind: "residential"), (a: 0, b: 7, kind: "residential"), (a: 1, b: 1, kind: "residential"), (a: 1, b: 2, kind: "residential")])"#;
    let text = with_streets(graph, STREETS_MODEL);
    let e = err(&text);
    let (line, col, msg) = located(&e, "streets.edges[1]");
    assert_eq!((line, col), (24, column_of(&text, 24, "(a: 0, b: 7")), "{e}");
    assert!(msg.contains("only 3 nodes"), "{msg}");
    let (line, col, msg) = located(&e, "streets.edges[2]");
    assert_eq!((line, col), (24, column_of(&text, 24, "(a: 1, b: 1")), "{e}");
    assert!(msg.contains("itself"), "{msg}");
    let (line, col, msg) = located(&e, "streets.edges[3]");
    assert_eq!((line, col), (24, column_of(&text, 24, "(a: 1, b: 2")), "{e}");
    assert!(msg.contains("zero-length"), "{msg}");
}
