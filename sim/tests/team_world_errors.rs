//! A team's bad input in a world file: each error names its field with line:column.

mod common;
use common::*;

const BASE: &str = r#"// team test world
World(
    name: "t",
    map: (size_m: 100, grid_n: 10),
    start: (position: (x: 5, y: 5)),
    mission: (time_limit_s: 60, separation_m: 5, drones: [
        (position: (x: 5, y: 5)),
        (position: (x: 15, y: 5)),
        (position: (x: 25, y: 5)),
    ]),
    buildings: [(center: (x: 30, y: 30), size: (x: 10, y: 10), height_m: 8)],
    vehicles: [(class: Sedan, colour: Red, position: (x: 50, y: 50))],
    interest: [(class: Sedan, colour: Red)],
    belief: Uniform,
)
"#;

#[test]
fn the_base_team_world_is_valid() {
    let w = sarbox_sim::world::World::from_str(BASE, "t.ron").unwrap();
    assert_eq!(w.mission.drones.len(), 3);
    assert_eq!(w.mission.separation(), 5.0);
}

#[test]
fn two_starts_closer_than_the_separation_are_refused_at_the_later_one() {
    let e = err(&edit_once(BASE, "(position: (x: 15, y: 5))", "(position: (x: 8, y: 5))"));
    let (line, _, msg) = located(&e, "mission.drones[1].position");
    assert_eq!(line, 8, "{e}");
    assert!(msg.contains("closer than the separation 5 m") && msg.contains("mission.drones[0]"), "{msg}");
}

#[test]
fn a_start_inside_a_building_is_refused() {
    let e = err(&edit_once(BASE, "(position: (x: 25, y: 5))", "(position: (x: 31, y: 29))"));
    let (line, _, msg) = located(&e, "mission.drones[2].position");
    assert_eq!(line, 9, "{e}");
    assert!(msg.contains("inside buildings[0]"), "{msg}");
}

#[test]
fn a_separation_of_zero_or_less_is_refused() {
    for bad in ["0", "-2"] {
        let e = err(&edit_once(BASE, "separation_m: 5", &format!("separation_m: {bad}")));
        let (line, _, msg) = located(&e, "mission.separation_m");
        assert_eq!(line, 6, "{e}");
        assert!(msg.contains("must be finite and > 0"), "{msg}");
    }
}

#[test]
fn more_than_eight_drones_are_refused() {
    let nine: String = (0..9).map(|k| format!("(position: (x: {}, y: 95)), ", 5 + 10 * k)).collect();
    let e = err(&edit_once(BASE, "drones: [", &format!("drones: [{nine}")));
    let (line, _, msg) = located(&e, "mission.drones");
    assert_eq!(line, 6, "{e}");
    assert!(msg.contains("a team flies 1 to 8"), "{msg}");
}

#[test]
fn a_decentralised_link_with_a_bad_range_delay_or_drop_is_refused_at_its_field() {
    let link = |range: &str, delay: &str, drop: &str| {
        edit_once(
            BASE,
            "separation_m: 5,",
            &format!("separation_m: 5, team_belief: Decentralised(range_m: {range}, delay_s: {delay}, drop: {drop}),"),
        )
    };
    let ok = sarbox_sim::world::World::from_str(&link("50", "0.5", "0.1"), "t.ron").unwrap();
    assert!(ok.mission.team_belief.is_some());
    for (text, field, bad, why) in [
        (link("0", "0.5", "0.1"), "range_m", "0", "must be finite and > 0"),
        (link("-10", "0.5", "0.1"), "range_m", "-10", "must be finite and > 0"),
        (link("50", "-1", "0.1"), "delay_s", "-1", "must be finite and >= 0"),
        (link("50", "0.5", "1.5"), "drop", "1.5", "must be a probability in [0, 1]"),
        (link("50", "0.5", "-0.2"), "drop", "-0.2", "must be a probability in [0, 1]"),
    ] {
        let e = err(&text);
        let (line, col, msg) = located(&e, &format!("mission.team_belief.{field}"));
        assert_eq!(line, 6, "{e}");
        assert_eq!(col, column_of(&text, 6, &format!("{field}: {bad}")) + field.len() + 2, "{e}");
        assert!(msg.contains(why), "{msg}");
    }
}

/// 1-based column of `needle` on 1-based `line` of `text`.
fn column_of(text: &str, line: usize, needle: &str) -> usize {
    text.lines().nth(line - 1).unwrap().find(needle).unwrap_or_else(|| panic!("`{needle}` not on line {line}")) + 1
}
