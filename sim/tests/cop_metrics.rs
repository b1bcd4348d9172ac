//! COP bookkeeping and metrics on hand-made scenarios with known answers.

use sarbox_planner::Point2;
use sarbox_sim::metrics::cop::{Cop, CopConfig, CopError, Report, ReportId, Target, targets_of_interest};
use sarbox_sim::world::{Colour, EntityOfInterest, Vehicle, VehicleClass};

use Colour::*;
use VehicleClass::*;

fn v(x: f64, y: f64) -> Point2 {
    Point2::new(x, y)
}

fn rep(time_s: f64, class: VehicleClass, colour: Colour, position: Point2) -> Report {
    Report { time_s, class, colour, position }
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() < 1e-9
}

/// Three static targets, limit 100 s.
fn three() -> Cop {
    let targets =
        vec![Target::new(Sedan, Red, v(50.0, 50.0)), Target::new(Suv, Blue, v(150.0, 50.0)), Target::new(Truck, White, v(100.0, 200.0))];
    Cop::new(targets, CopConfig::new(100.0)).unwrap()
}

#[test]
fn all_targets_reported_correctly_at_known_times() {
    let mut cop = three();
    cop.report(rep(4.0, Sedan, Red, v(52.0, 49.0))).unwrap();
    cop.report(rep(10.5, Suv, Blue, v(147.0, 53.0))).unwrap();
    cop.report(rep(30.2, Truck, White, v(100.0, 209.0))).unwrap();
    let m = cop.metrics();
    assert_eq!(m.targets, 3);
    assert_eq!(m.elements, 9);
    assert_eq!(m.elements_correct, 9);
    assert_eq!(m.completeness, Some(1.0));
    assert_eq!(m.accuracy, Some(1.0));
    assert_eq!((m.reports, m.reports_correct, m.corrections), (3, 3, 0));
    let lat: Vec<f64> = m.per_target.iter().map(|o| o.latency_s).collect();
    assert_eq!(lat, vec![4.0, 11.0, 31.0]);
    assert_eq!(m.per_target[1].first_correct_s, Some(10.5));
    assert!(close(m.latency_mean_s.unwrap(), 46.0 / 3.0));
    assert_eq!(m.latency_mean_found_s, m.latency_mean_s);
    assert_eq!((m.never_reported, m.found), (0, 3));
    assert_eq!(m.found_share, Some(1.0));
    assert_eq!(m.time_to_find_all_s, Some(31.0));
    // Running status at 1 s: 0 until 4 s, 1/3 from 4 s, 2/3 from 11 s, 1 from 31 s.
    let s = &m.completeness_series;
    assert_eq!(s.len(), 101);
    assert_eq!(s[3], Some(0.0));
    assert!(close(s[4].unwrap(), 1.0 / 3.0) && close(s[10].unwrap(), 1.0 / 3.0));
    assert!(close(s[11].unwrap(), 2.0 / 3.0) && close(s[30].unwrap(), 2.0 / 3.0));
    assert_eq!(s[31], Some(1.0));
    assert_eq!(s[100], Some(1.0));
    let mean = (7.0 / 3.0 + 20.0 * 2.0 / 3.0 + 70.0) / 101.0;
    assert!(close(m.completeness_time_mean.unwrap(), mean));
}

#[test]
fn simulation_time_drift_stays_on_its_second() {
    let mut cop = Cop::new(vec![Target::new(Van, Black, v(0.0, 0.0))], CopConfig::new(60.0)).unwrap();
    let t = (0..280).map(|_| 0.05).sum::<f64>(); // 14.000000000000x
    assert!(t != 14.0);
    cop.report(rep(t, Van, Black, v(1.0, 1.0))).unwrap();
    let m = cop.metrics();
    assert_eq!(m.per_target[0].latency_s, 14.0);
    assert_eq!(m.completeness_series[14], Some(1.0));
    assert_eq!(m.completeness_series[13], Some(0.0));
}

#[test]
fn wrong_colour_counts_class_and_location_only() {
    let mut cop = Cop::new(vec![Target::new(Sedan, Red, v(10.0, 10.0))], CopConfig::new(50.0)).unwrap();
    cop.report(rep(5.0, Sedan, Blue, v(12.0, 10.0))).unwrap();
    let st = cop.state_at(10.0);
    let t = st.targets[0];
    assert!(t.class_ok && t.located && !t.colour_ok);
    assert_eq!(t.report, Some(ReportId(0)));
    assert_eq!(st.reports[0].target, Some(0));
    assert!(!st.reports[0].correct);
    let m = cop.metrics();
    assert!(close(m.completeness.unwrap(), 2.0 / 3.0));
    assert_eq!(m.elements_correct, 2);
    assert_eq!(m.accuracy, Some(0.0));
    // Never correctly reported: penalty = the whole window.
    assert_eq!(m.never_reported, 1);
    assert_eq!(m.per_target[0].latency_s, 50.0);
    assert!(m.per_target[0].penalised);
    assert_eq!(m.time_to_find_all_s, None);
}

#[test]
fn wrong_class_and_colour_still_gives_location() {
    let mut cop = Cop::new(vec![Target::new(Sedan, Red, v(10.0, 10.0))], CopConfig::new(50.0)).unwrap();
    cop.report(rep(5.0, Truck, Green, v(10.0, 10.0))).unwrap();
    assert!(close(cop.metrics().completeness.unwrap(), 1.0 / 3.0));
}

#[test]
fn false_positive_lowers_accuracy_not_completeness() {
    let mut cop = Cop::new(vec![Target::new(Pickup, Silver, v(10.0, 10.0))], CopConfig::new(50.0)).unwrap();
    cop.report(rep(3.0, Pickup, Silver, v(10.0, 11.0))).unwrap();
    cop.report(rep(8.0, Pickup, Silver, v(200.0, 200.0))).unwrap();
    let m = cop.metrics();
    assert_eq!(m.completeness, Some(1.0));
    assert_eq!(m.accuracy, Some(0.5));
    assert_eq!((m.reports, m.reports_correct), (2, 1));
    assert_eq!(m.per_target[0].latency_s, 3.0);
}

#[test]
fn duplicate_report_of_one_target_is_incorrect() {
    let mut cop = Cop::new(vec![Target::new(Pickup, Silver, v(10.0, 10.0))], CopConfig::new(50.0)).unwrap();
    cop.report(rep(3.0, Pickup, Silver, v(13.0, 10.0))).unwrap();
    cop.report(rep(4.0, Pickup, Silver, v(11.0, 10.0))).unwrap();
    let st = cop.state_at(50.0);
    // The nearer report takes the target; the other is left over.
    assert_eq!(st.targets[0].report, Some(ReportId(1)));
    assert_eq!(st.reports[0].target, None);
    let m = cop.metrics();
    assert_eq!(m.completeness, Some(1.0));
    assert_eq!(m.accuracy, Some(0.5));
}

#[test]
fn correction_raises_completeness_from_its_time_on() {
    let mut cop = Cop::new(vec![Target::new(Sedan, Red, v(10.0, 10.0))], CopConfig::new(60.0)).unwrap();
    let id = cop.report(rep(10.0, Sedan, Blue, v(12.0, 10.0))).unwrap();
    cop.update(id, rep(20.5, Sedan, Red, v(11.0, 10.0))).unwrap();
    assert_eq!(cop.history(id).unwrap().len(), 2);
    assert_eq!(cop.current(id, 15.0).unwrap().colour, Blue);
    assert_eq!(cop.current(id, 21.0).unwrap().colour, Red);
    assert_eq!(cop.current(id, 9.0), None);
    let m = cop.metrics();
    let s = &m.completeness_series;
    assert_eq!(s[9], Some(0.0));
    assert!(s[10..=20].iter().all(|x| close(x.unwrap(), 2.0 / 3.0)));
    assert!(s[21..=60].iter().all(|x| *x == Some(1.0)));
    assert_eq!(m.per_target[0].first_correct_s, Some(20.5));
    assert_eq!(m.per_target[0].latency_s, 21.0);
    assert_eq!((m.reports, m.corrections), (1, 1));
    assert_eq!(m.accuracy, Some(1.0));
}

#[test]
fn correction_can_make_a_report_wrong_but_the_first_correct_time_stays() {
    let mut cop = Cop::new(vec![Target::new(Sedan, Red, v(10.0, 10.0))], CopConfig::new(60.0)).unwrap();
    let id = cop.report(rep(5.0, Sedan, Red, v(10.0, 10.0))).unwrap();
    cop.update(id, rep(30.0, Sedan, Red, v(80.0, 80.0))).unwrap(); // moved away
    let m = cop.metrics();
    assert_eq!(m.per_target[0].latency_s, 5.0);
    assert_eq!(m.completeness, Some(0.0));
    assert_eq!(m.accuracy, Some(0.0));
    assert_eq!(m.completeness_series[29], Some(1.0));
    assert_eq!(m.completeness_series[30], Some(0.0));
}

#[test]
fn never_reported_target_gets_the_remaining_time_as_penalty() {
    let targets = vec![Target::new(Sedan, Red, v(10.0, 10.0)), Target::new(Van, Yellow, v(300.0, 300.0)).appearing_at(40.5)];
    let mut cop = Cop::new(targets, CopConfig::new(100.0)).unwrap();
    cop.report(rep(5.0, Sedan, Red, v(10.0, 10.0))).unwrap();
    let m = cop.metrics();
    assert_eq!(m.per_target[0].latency_s, 5.0);
    assert_eq!(m.per_target[1].latency_s, 60.0); // ceil(100 - 40.5)
    assert!(m.per_target[1].penalised && !m.per_target[0].penalised);
    assert_eq!(m.latency_mean_s, Some(32.5));
    assert_eq!(m.latency_mean_found_s, Some(5.0));
    assert_eq!((m.never_reported, m.found), (1, 1));
    assert_eq!(m.found_share, Some(0.5));
    assert_eq!(m.time_to_find_all_s, None);
    // Completeness: 1 before the second target appears, 1/2 after.
    assert_eq!(m.completeness_series[40], Some(1.0));
    assert_eq!(m.completeness_series[41], Some(0.5));
    assert_eq!(m.completeness, Some(0.5));
}

#[test]
fn later_target_measures_latency_from_its_appearance() {
    let mut cop = Cop::new(vec![Target::new(Suv, Green, v(50.0, 50.0)).appearing_at(50.0)], CopConfig::new(120.0)).unwrap();
    cop.report(rep(57.3, Suv, Green, v(51.0, 50.0))).unwrap();
    let m = cop.metrics();
    assert_eq!(m.per_target[0].scope_start_s, 50.0);
    assert_eq!(m.per_target[0].latency_s, 8.0);
    assert_eq!(m.time_to_find_all_s, Some(58.0));
    // No target in scope before 50 s: completeness undefined there, not 0 or 1.
    assert_eq!(m.completeness_series[49], None);
    assert_eq!(m.completeness_series[50], Some(0.0));
    assert_eq!(m.completeness_series[58], Some(1.0));
    let defined = 71.0;
    assert!(close(m.completeness_time_mean.unwrap(), 63.0 / defined));
}

#[test]
fn report_before_appearance_counts_from_the_appearance() {
    let mut cop = Cop::new(vec![Target::new(Suv, Green, v(50.0, 50.0)).appearing_at(50.0)], CopConfig::new(120.0)).unwrap();
    cop.report(rep(45.0, Suv, Green, v(50.0, 50.0))).unwrap();
    let st = cop.state_at(47.0);
    assert_eq!(st.reports[0].target, None);
    assert!(!st.targets[0].in_scope);
    let m = cop.metrics();
    assert_eq!(m.per_target[0].first_correct_s, Some(50.0));
    assert_eq!(m.per_target[0].latency_s, 0.0);
    assert_eq!(m.accuracy, Some(1.0));
}

#[test]
fn association_picks_the_nearest_within_tolerance() {
    let targets = vec![Target::new(Sedan, Red, v(100.0, 100.0)), Target::new(Sedan, Red, v(112.0, 100.0))];
    let mut cop = Cop::new(targets.clone(), CopConfig::new(100.0)).unwrap();
    cop.report(rep(1.0, Sedan, Red, v(109.0, 100.0))).unwrap(); // 9 m from T0, 3 m from T1
    let st = cop.state_at(1.0);
    assert_eq!(st.reports[0].target, Some(1));
    assert_eq!(st.targets[0].report, None);

    // Beyond the tolerance (11 m from T0, 16.3 m from T1): ignored.
    let mut far = Cop::new(targets.clone(), CopConfig::new(100.0)).unwrap();
    far.report(rep(1.0, Sedan, Red, v(100.0, 111.0))).unwrap();
    let m = far.metrics();
    assert_eq!(m.completeness, Some(0.0));
    assert_eq!(m.accuracy, Some(0.0));
    // ... unless the tolerance is widened.
    let cfg = CopConfig { location_tolerance_m: 12.0, ..CopConfig::new(100.0) };
    let mut wide = Cop::new(targets.clone(), cfg).unwrap();
    wide.report(rep(1.0, Sedan, Red, v(100.0, 111.0))).unwrap();
    assert_eq!(wide.metrics().completeness, Some(0.5));
    // Exactly at the tolerance counts.
    let mut edge = Cop::new(targets.clone(), CopConfig::new(100.0)).unwrap();
    edge.report(rep(1.0, Sedan, Red, v(100.0, 90.0))).unwrap();
    assert_eq!(edge.state_at(1.0).targets[0].report, Some(ReportId(0)));

    // Equidistant (6 m from both): the lower target index wins.
    let mut tie = Cop::new(targets.clone(), CopConfig::new(100.0)).unwrap();
    tie.report(rep(1.0, Sedan, Red, v(106.0, 100.0))).unwrap();
    assert_eq!(tie.state_at(1.0).reports[0].target, Some(0));

    // Greedy by distance: the closest pair is taken first, the other report gets the other target.
    let mut two = Cop::new(targets, CopConfig::new(100.0)).unwrap();
    two.report(rep(1.0, Sedan, Red, v(105.0, 100.0))).unwrap(); // 5 m T0, 7 m T1
    two.report(rep(2.0, Sedan, Red, v(111.0, 100.0))).unwrap(); // 11 m T0 (out), 1 m T1
    let st = two.state_at(2.0);
    assert_eq!(st.reports[0].target, Some(0));
    assert_eq!(st.reports[1].target, Some(1));
    assert_eq!(two.metrics().accuracy, Some(1.0));
}

#[test]
fn no_reports_and_no_targets_are_undefined_not_zero() {
    let cop = three();
    let m = cop.metrics();
    assert_eq!(m.accuracy, None);
    assert_eq!(m.reports, 0);
    assert_eq!(m.completeness, Some(0.0));
    assert_eq!(m.never_reported, 3);
    assert_eq!(m.latency_mean_s, Some(100.0));
    assert_eq!(m.latency_mean_found_s, None);

    let mut empty = Cop::new(vec![], CopConfig::new(30.0)).unwrap();
    empty.report(rep(1.0, Sedan, Red, v(1.0, 1.0))).unwrap();
    let m = empty.metrics();
    assert_eq!(m.targets, 0);
    assert_eq!(m.completeness, None);
    assert_eq!(m.completeness_time_mean, None);
    assert!(m.completeness_series.iter().all(Option::is_none));
    assert_eq!(m.accuracy, Some(0.0));
    assert_eq!((m.latency_mean_s, m.found_share, m.time_to_find_all_s), (None, None, None));
}

#[test]
fn targets_after_the_time_limit_do_not_count() {
    let targets = vec![Target::new(Sedan, Red, v(10.0, 10.0)), Target::new(Sedan, Red, v(90.0, 90.0)).appearing_at(200.0)];
    let mut cop = Cop::new(targets, CopConfig::new(100.0)).unwrap();
    cop.report(rep(2.0, Sedan, Red, v(10.0, 10.0))).unwrap();
    let m = cop.metrics();
    assert_eq!(m.targets, 1);
    assert_eq!(m.per_target.len(), 1);
    assert_eq!(m.completeness, Some(1.0));
    assert_eq!(m.time_to_find_all_s, Some(2.0));
}

#[test]
fn bad_inputs_are_errors_not_panics() {
    assert!(matches!(Cop::new(vec![], CopConfig::new(0.0)), Err(CopError::BadConfig(_))));
    assert!(matches!(Cop::new(vec![], CopConfig { location_tolerance_m: f64::NAN, time_limit_s: 10.0 }), Err(CopError::BadConfig(_))));
    assert_eq!(Cop::new(vec![Target::new(Sedan, Red, v(f64::NAN, 0.0))], CopConfig::new(10.0)), Err(CopError::BadTarget { index: 0 }));
    let mut cop = three();
    assert!(matches!(cop.report(rep(f64::NAN, Sedan, Red, v(0.0, 0.0))), Err(CopError::BadReport { .. })));
    assert!(matches!(cop.report(rep(-1.0, Sedan, Red, v(0.0, 0.0))), Err(CopError::BadReport { .. })));
    assert!(matches!(cop.report(rep(1.0, Sedan, Red, v(0.0, f64::INFINITY))), Err(CopError::BadReport { .. })));
    assert!(matches!(cop.report(rep(100.5, Sedan, Red, v(0.0, 0.0))), Err(CopError::AfterTimeLimit { .. })));
    assert_eq!(cop.update(ReportId(7), rep(1.0, Sedan, Red, v(0.0, 0.0))), Err(CopError::UnknownReport(7)));
    let id = cop.report(rep(20.0, Sedan, Red, v(0.0, 0.0))).unwrap();
    assert!(matches!(cop.update(id, rep(10.0, Sedan, Red, v(0.0, 0.0))), Err(CopError::OutOfOrder { .. })));
    // Failed calls change nothing.
    assert_eq!((cop.len(), cop.corrections()), (1, 0));
    assert!(cop.update(id, rep(100.0, Sedan, Blue, v(0.0, 0.0))).is_ok());
    assert_eq!(cop.latest(), vec![(id, rep(100.0, Sedan, Blue, v(0.0, 0.0)))]);
}

#[test]
fn targets_of_interest_filters_vehicles_in_order() {
    let veh = |class, colour, x: f64, t: f64| Vehicle { class, colour, position: v(x, 0.0), yaw_deg: 0.0, appears_at_s: t, route: None };
    let vehicles = vec![veh(Sedan, Red, 1.0, 0.0), veh(Sedan, Blue, 2.0, 0.0), veh(Van, White, 3.0, 30.0), veh(Sedan, Red, 4.0, 5.0)];
    let interest = vec![EntityOfInterest { class: Sedan, colour: Red }, EntityOfInterest { class: Van, colour: White }];
    let t = targets_of_interest(&vehicles, &interest);
    assert_eq!(t.iter().map(|t| t.vehicle).collect::<Vec<_>>(), vec![Some(0), Some(2), Some(3)]);
    assert_eq!(t[1].appears_at_s, 30.0);
    assert_eq!(t[1].class, Van);
}

#[test]
fn metrics_are_deterministic_and_serialise() {
    let mut cop = three();
    cop.report(rep(4.0, Sedan, Red, v(52.0, 49.0))).unwrap();
    let id = cop.report(rep(10.5, Suv, Black, v(147.0, 53.0))).unwrap();
    cop.update(id, rep(12.0, Suv, Blue, v(147.0, 53.0))).unwrap();
    cop.report(rep(40.0, Truck, White, v(300.0, 300.0))).unwrap();
    let a = cop.metrics();
    assert_eq!(a, cop.clone().metrics());
    let text = ron::to_string(&a).unwrap();
    let back: sarbox_sim::metrics::cop::CopMetrics = ron::from_str(&text).unwrap();
    assert_eq!(back, a);
}

#[test]
fn a_moving_target_is_scored_where_it_was_when_reported() {
    use sarbox_sim::world::{Route, RouteMode};
    // A red sedan driving east along y = 50 at 2 m/s from (10, 50), starting at once.
    let route = Route { waypoints: vec![v(90.0, 50.0)], speed_mps: 2.0, mode: RouteMode::Once, start_s: 0.0 };
    let target = Target { route: Some(route), ..Target::new(Sedan, Red, v(10.0, 50.0)) };
    assert_eq!(target.position_at(10.0), v(30.0, 50.0));
    // Reported at t = 10 s where it was then: correct, and still correct at the limit although
    // the car has driven on (a report is judged when it is made).
    let mut cop = Cop::new(vec![target.clone()], CopConfig::new(60.0)).unwrap();
    cop.report(rep(10.0, Sedan, Red, v(31.0, 50.0))).unwrap();
    let m = cop.metrics();
    assert_eq!((m.completeness, m.accuracy, m.found), (Some(1.0), Some(1.0), 1));
    assert_eq!(m.per_target[0].first_correct_s, Some(10.0));
    // The same place reported at t = 40 s is 50 m behind the car: wrong.
    let mut late = Cop::new(vec![target.clone()], CopConfig::new(60.0)).unwrap();
    late.report(rep(40.0, Sedan, Red, v(31.0, 50.0))).unwrap();
    let m = late.metrics();
    assert_eq!((m.completeness, m.accuracy, m.found), (Some(0.0), Some(0.0), 0));
    // A correction that follows the car stays correct; one that lags by more than the tolerance is not.
    let mut follow = Cop::new(vec![target], CopConfig::new(60.0)).unwrap();
    let id = follow.report(rep(10.0, Sedan, Red, v(30.0, 50.0))).unwrap();
    follow.update(id, rep(30.0, Sedan, Red, v(70.0, 51.0))).unwrap();
    assert_eq!(follow.metrics().completeness, Some(1.0));
    follow.update(id, rep(35.0, Sedan, Red, v(70.0, 51.0))).unwrap();
    assert_eq!(follow.metrics().completeness, Some(0.0), "at 35 s the car is at (80, 50), 10.05 m away");
}
