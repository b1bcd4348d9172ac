//! Properties of the COP metrics over random report streams.

use proptest::prelude::*;
use sarbox_planner::Point2;
use sarbox_sim::metrics::cop::{Cop, CopConfig, Report, ReportId, Target};
use sarbox_sim::world::{Colour, VehicleClass};

fn class(i: usize) -> VehicleClass {
    VehicleClass::ALL[i % VehicleClass::ALL.len()]
}
fn colour(i: usize) -> Colour {
    Colour::ALL[i % Colour::ALL.len()]
}

/// (class, colour, x, y, appears_at_s)
fn target() -> impl Strategy<Value = (usize, usize, f64, f64, f64)> {
    (0..2usize, 0..2usize, 0.0..100.0f64, 0.0..100.0f64, prop_oneof![Just(0.0), 0.0..80.0f64])
}

/// (time, class, colour, near target k (None = anywhere), dx, dy, correct report k instead of new)
fn event() -> impl Strategy<Value = (f64, usize, usize, Option<usize>, f64, f64, Option<usize>)> {
    (
        0.0..60.0f64,
        0..2usize,
        0..2usize,
        prop::option::of(0..6usize),
        -15.0..15.0f64,
        -15.0..15.0f64,
        prop::option::weighted(0.3, 0..8usize),
    )
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 128, ..ProptestConfig::default() })]

    #[test]
    fn completeness_and_accuracy_stay_in_unit_interval(
        ts in prop::collection::vec(target(), 0..6),
        evs in prop::collection::vec(event(), 0..30),
        tol in 1.0..20.0f64,
    ) {
        let targets: Vec<Target> = ts
            .iter()
            .map(|&(c, k, x, y, t)| Target::new(class(c), colour(k), Point2::new(x, y)).appearing_at(t))
            .collect();
        let mut cop = Cop::new(targets.clone(), CopConfig { location_tolerance_m: tol, time_limit_s: 60.0 }).unwrap();
        let mut evs = evs;
        evs.sort_by(|a, b| a.0.total_cmp(&b.0));
        for (time_s, c, k, near, dx, dy, fix) in evs {
            let position = match near.and_then(|i| targets.get(i)) {
                Some(t) => Point2::new(t.position.x + dx, t.position.y + dy),
                None => Point2::new(50.0 + 4.0 * dx, 50.0 + 4.0 * dy),
            };
            let r = Report { time_s, class: class(c), colour: colour(k), position };
            match fix.filter(|&i| i < cop.len()) {
                Some(i) => { let _ = cop.update(ReportId(i), r); }
                None => { cop.report(r).unwrap(); }
            }
        }
        let m = cop.metrics();
        let unit = |x: f64| (0.0..=1.0).contains(&x);
        prop_assert!(m.completeness.is_none_or(unit));
        prop_assert!(m.completeness_time_mean.is_none_or(unit));
        prop_assert!(m.completeness_series.iter().flatten().all(|&x| unit(x)));
        prop_assert!(m.accuracy.is_none_or(unit));
        prop_assert!(m.found_share.is_none_or(unit));
        prop_assert_eq!(m.accuracy.is_none(), m.reports == 0);
        prop_assert_eq!(m.completeness.is_none(), m.targets == 0);
        prop_assert!(m.reports_correct <= m.reports.min(m.targets));
        prop_assert!(m.elements_correct <= m.elements);
        prop_assert_eq!(m.found + m.never_reported, m.targets);
        for o in &m.per_target {
            prop_assert!(o.latency_s >= 0.0 && o.latency_s <= 60.0);
            prop_assert_eq!(o.latency_s.fract(), 0.0);
            prop_assert_eq!(o.penalised, o.first_correct_s.is_none());
        }
        prop_assert_eq!(m.time_to_find_all_s.is_some(), m.targets > 0 && m.never_reported == 0);
        prop_assert_eq!(&m, &cop.metrics());
    }
}
