//! The world model's bookkeeping once a target is reported: the found target's own detections
//! are explained (they raise no cell) and a second track on it is not a second target.

use sarbox_planner::{Belief, Cell, Grid, Point2};
use sarbox_sim::sensing::perception::Detection;
use sarbox_sim::world::{Colour, EntityOfInterest, VehicleClass};
use sarbox_sim::worldmodel::{FrameNoise, ModelReport, WorldModel, WorldModelConfig};

const NOISE: FrameNoise = FrameNoise { false_positives_per_frame: 0.05, class_confusion: 0.05, colour_confusion: 0.05 };

/// A 100 m map of 10 m cells, 0.1 in every cell, looking for red sedans.
fn model() -> WorldModel {
    let grid = Grid::new(10, 100.0);
    let prior = Belief::from_probabilities(&grid, vec![0.1; 100]).unwrap();
    WorldModel::new(prior, vec![EntityOfInterest { class: VehicleClass::Sedan, colour: Colour::Red }], WorldModelConfig::default())
}

fn red_sedan(at: Point2, t: f64) -> Detection {
    Detection { class: VehicleClass::Sedan, colour: Colour::Red, position_estimate: at, true_vehicle: Some(0), range_m: 20.0, time_s: t }
}

/// Every cell of the 3 x 3 block around (4..=6, 4..=6) seen with detection probability 0.9.
fn seen() -> Vec<(Cell, f64)> {
    (4..=6).flat_map(|i| (4..=6).map(move |j| (Cell::new(i, j), 0.9))).collect()
}

/// Frames at 5 Hz from `t0` with one detection each at `at`; returns the reports.
fn frames(wm: &mut WorldModel, t0: f64, n: usize, at: Point2) -> Vec<ModelReport> {
    (0..n).flat_map(|k| wm.update(t0 + 0.2 * k as f64, &seen(), &[red_sedan(at, t0)], NOISE)).collect()
}

#[test]
fn detections_of_a_reported_target_do_not_raise_the_cell_they_fall_in() {
    let mut wm = model();
    // A car 0.5 m west of the x = 50 m cell edge: detected in cell (4, 5) until reported.
    let reports = frames(&mut wm, 0.0, 4, Point2::new(49.5, 55.0));
    assert_eq!(reports.len(), 1, "one report");
    assert_eq!(wm.belief.get(Cell::new(4, 5)), 0.0, "the reported track's cell is cleared");
    // Later looks at the same car land just across the edge, in cell (5, 5) (position noise).
    frames(&mut wm, 1.0, 10, Point2::new(50.5, 55.0));
    assert_eq!(wm.reported_count(), 1, "still one target");
    let east = wm.belief.get(Cell::new(5, 5));
    assert!(east < 0.01, "the found car's detections must not make (5, 5) look occupied: {east}");
    // An unexplained detection (a second car, 30 m from any track) still raises its cell.
    let c = Cell::new(7, 7);
    let before = wm.belief.get(c);
    wm.update(3.0, &seen(), &[red_sedan(Point2::new(75.0, 75.0), 3.0)], NOISE);
    assert!(wm.belief.get(c) > 0.5 && before < 0.2, "{before} -> {}", wm.belief.get(c));
}

#[test]
fn a_second_track_on_a_reported_target_is_not_a_second_report() {
    let mut wm = model();
    assert_eq!(frames(&mut wm, 0.0, 4, Point2::new(50.0, 55.0)).len(), 1);
    // A detection 7 m off (beyond the 6 m association radius) starts a second track ...
    frames(&mut wm, 1.0, 1, Point2::new(57.0, 55.0));
    assert_eq!(wm.tracks.len(), 2);
    // ... and later looks closer to it than to the first draw it within 6 m of the first track.
    let again = frames(&mut wm, 1.2, 10, Point2::new(54.5, 55.0));
    assert!(again.is_empty(), "reported twice: {again:?}");
    assert_eq!(wm.reported_count(), 1);
    assert_eq!(wm.tracks[1].duplicate_of, Some(0));
    assert!(wm.tracks[1].reported.is_none() && wm.tracks[1].is_found());
    // A track far from every reported one is reported as usual.
    assert_eq!(frames(&mut wm, 5.0, 4, Point2::new(45.0, 45.0)).len(), 1);
    assert_eq!(wm.reported_count(), 2);
}
