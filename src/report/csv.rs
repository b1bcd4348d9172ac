//! The CSV files of an experiment folder, written by the `csv` crate from one flat serde row
//! per line: `records.csv` (one row per run), `summary.csv` (per group and arm), `paired.csv`
//! (per arm against the baseline) and `curves.csv` (3D runs' curves over time).
//!
//! A header is read from the field names of its row struct (for per-metric columns, the
//! metric's name, then the field name), so a column and its value cannot drift apart.
//! Numbers keep fixed decimals ([`Fixed`]); an undefined value is an empty field.

use ::csv::{ReaderBuilder, WriterBuilder};
use sarbox_sim::experiments::Outcome;
use sarbox_sim::experiments::frontier::FrontierRecord;
use sarbox_sim::experiments::grid2d::Run2dRecord;
use sarbox_sim::experiments::mission3d::Run3dRecord;
use sarbox_sim::experiments::table::Comparison;
use sarbox_sim::metrics::stats::{Paired, Summary};
use sarbox_sim::mission::EndReason;
use serde::{Serialize, Serializer};

/// A number written with `P` decimals (`{:.P}`); an empty field when undefined.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Fixed<const P: usize>(pub Option<f64>);

impl<const P: usize> Fixed<P> {
    /// A defined value.
    pub fn of(x: f64) -> Self {
        Self(Some(x))
    }
}

impl<const P: usize> Serialize for Fixed<P> {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        match self.0 {
            Some(v) => s.serialize_str(&format!("{v:.prec$}", prec = P)),
            None => s.serialize_none(),
        }
    }
}

/// A number as Rust prints it (`0.995`, `10`): hyperparameters, which are typed, not measured.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
struct Plain(f64);

impl Serialize for Plain {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(&self.0.to_string())
    }
}

/// A fingerprint as 16 hex digits.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
struct Hex(u64);

impl Serialize for Hex {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(&format!("{:016x}", self.0))
    }
}

/// The field names of a row struct (or tuple of structs): the header the csv crate writes for it.
fn field_names<T: Serialize + Default>() -> Vec<String> {
    let mut w = WriterBuilder::new().from_writer(Vec::new());
    w.serialize(T::default()).expect("a row of plain fields serialises");
    let bytes = w.into_inner().expect("writing to memory cannot fail");
    let mut r = ReaderBuilder::new().from_reader(bytes.as_slice());
    r.headers().expect("the header just written parses").iter().map(str::to_string).collect()
}

/// The columns of a per-metric block: `{prefix}{field}` for every field of `T`.
fn prefixed<T: Serialize + Default>(prefix: &str) -> impl Iterator<Item = String> {
    field_names::<T>().into_iter().map(move |f| format!("{prefix}{f}"))
}

/// The CSV text of `header` and `rows` (every row as long as the header, else a bug: the csv
/// crate refuses records of unequal length).
fn write<T: Serialize>(header: &[String], rows: impl IntoIterator<Item = T>) -> String {
    let mut w = WriterBuilder::new().has_headers(false).from_writer(Vec::new());
    w.write_record(header).expect("writing to memory cannot fail");
    for r in rows {
        w.serialize(r).expect("a row of plain fields as long as its header serialises");
    }
    String::from_utf8(w.into_inner().expect("writing to memory cannot fail")).expect("every field is UTF-8")
}

/// A CSV of one row struct per line, header from its fields (written even without rows).
fn write_rows<T: Serialize + Default>(rows: impl IntoIterator<Item = T>) -> String {
    write(&field_names::<T>(), rows)
}

/// Every record of an outcome as CSV (`records.csv`).
pub fn records_csv(outcome: &Outcome) -> String {
    match outcome {
        Outcome::Sweep(r) => records_2d_csv(&r.records),
        Outcome::Compare2d(r) => records_2d_csv(&r.records),
        Outcome::Compare3d(r) => records_3d_csv(&r.records),
        Outcome::Frontier(r) => frontier_records_csv(&r.records),
    }
}

/// One line of the 2D `records.csv`.
#[derive(Debug, Default, Serialize)]
struct Run2dRow<'a> {
    job: usize,
    planner: &'a str,
    belief: &'a str,
    discount: Plain,
    alpha: Plain,
    seed_index: u32,
    seed: u64,
    epochs_to_find_all: u32,
    epochs: u32,
    steps: u32,
    distance_m: Fixed<3>,
    planner_time_s: Fixed<6>,
    iterations: u64,
    targets_found: usize,
    found_all: bool,
    planner_stuck: bool,
    violations: usize,
    fingerprint: Hex,
}

impl<'a> From<&'a Run2dRecord> for Run2dRow<'a> {
    fn from(r: &'a Run2dRecord) -> Self {
        Self {
            job: r.job,
            planner: r.planner.name(),
            belief: r.belief.name(),
            discount: Plain(r.discount),
            alpha: Plain(r.alpha),
            seed_index: r.seed_index,
            seed: r.seed,
            epochs_to_find_all: r.epochs_to_find_all,
            epochs: r.epochs,
            steps: r.steps,
            distance_m: Fixed::of(r.distance_m),
            planner_time_s: Fixed::of(r.planner_time_s),
            iterations: r.iterations,
            targets_found: r.targets_found,
            found_all: r.found_all,
            planner_stuck: r.planner_stuck,
            violations: r.violations,
            fingerprint: Hex(r.fingerprint),
        }
    }
}

/// 2D runs (sweep, comparison) as CSV, one line per record.
pub fn records_2d_csv(records: &[Run2dRecord]) -> String {
    write_rows(records.iter().map(Run2dRow::from))
}

/// One line of the 3D `records.csv`.
#[derive(Debug, Default, Serialize)]
struct Run3dRow<'a> {
    job: usize,
    world: &'a str,
    planner: &'a str,
    seed_index: u32,
    seed: u64,
    targets: usize,
    completeness: Fixed<6>,
    completeness_time_mean: Fixed<6>,
    accuracy: Fixed<6>,
    reports: usize,
    latency_mean_s: Fixed<3>,
    never_reported: usize,
    found_share: Fixed<6>,
    time_to_find_all_s: Fixed<3>,
    /// Always set (an Option only so the row has a default to read the header from).
    end: Option<EndReason>,
    duration_s: Fixed<3>,
    distance_m: Fixed<3>,
    epochs: usize,
    fallback_epochs: usize,
    unreachable: usize,
    violations: usize,
    planner_time_s: Fixed<6>,
    planning_charged_s: Fixed<3>,
    planning_waited_s: Fixed<3>,
    fingerprint: Hex,
}

impl<'a> From<&'a Run3dRecord> for Run3dRow<'a> {
    fn from(r: &'a Run3dRecord) -> Self {
        Self {
            job: r.job,
            world: &r.world,
            planner: r.planner_name(),
            seed_index: r.seed_index,
            seed: r.seed,
            targets: r.targets,
            completeness: Fixed(r.completeness),
            completeness_time_mean: Fixed(r.completeness_time_mean),
            accuracy: Fixed(r.accuracy),
            reports: r.reports,
            latency_mean_s: Fixed(r.latency_mean_s),
            never_reported: r.never_reported,
            found_share: Fixed(r.found_share),
            time_to_find_all_s: Fixed(r.time_to_find_all_s),
            end: Some(r.end),
            duration_s: Fixed::of(r.duration_s),
            distance_m: Fixed::of(r.distance_m),
            epochs: r.epochs,
            fallback_epochs: r.fallback_epochs,
            unreachable: r.unreachable,
            violations: r.violations,
            planner_time_s: Fixed::of(r.planner_time_s),
            planning_charged_s: Fixed::of(r.planning_charged_s),
            planning_waited_s: Fixed::of(r.planning_waited_s),
            fingerprint: Hex(r.fingerprint),
        }
    }
}

/// 3D runs as CSV, one line per run (empty field = undefined).
pub fn records_3d_csv(records: &[Run3dRecord]) -> String {
    write_rows(records.iter().map(Run3dRow::from))
}

/// The columns a frontier run has before its 3D record's.
#[derive(Debug, Default, Serialize)]
struct FrontierPrefix<'a> {
    arm: &'a str,
    cost_s: Fixed<6>,
    platform: &'a str,
    budget_s: Fixed<6>,
    iterations_run: u64,
}

/// Frontier runs as CSV: the arm and cost point, then the 3D record's columns.
pub fn frontier_records_csv(records: &[FrontierRecord]) -> String {
    write_rows(records.iter().map(|r| {
        (
            FrontierPrefix {
                arm: &r.arm,
                cost_s: Fixed(r.cost_s),
                platform: r.platform.as_deref().unwrap_or(""),
                budget_s: Fixed(r.budget_s),
                iterations_run: r.iterations_run,
            },
            Run3dRow::from(&r.run),
        )
    }))
}

/// One line of `curves.csv`: a run's values at one whole second.
#[derive(Debug, Default, Serialize)]
struct CurveRow<'a> {
    world: &'a str,
    planner: &'a str,
    seed: u64,
    t_s: usize,
    p_success: Fixed<6>,
    completeness: Fixed<6>,
}

/// Long-format CSV of the kept curves: world, planner, seed, t_s, probability of success,
/// running completeness (empty when undefined or not sampled at that time). Header only without curves.
pub fn curves_csv(records: &[Run3dRecord]) -> String {
    write_rows(records.iter().filter_map(|r| r.curves.as_ref().map(|c| (r, c))).flat_map(|(r, c)| {
        (0..=c.last_second()).map(move |k| CurveRow {
            world: &r.world,
            planner: r.planner_name(),
            seed: r.seed,
            t_s: k,
            p_success: Fixed::of(c.success_at(k as f64)),
            completeness: Fixed(c.completeness_at(k)),
        })
    }))
}

/// The columns of `summary.csv` before the per-metric ones.
#[derive(Debug, Default, Serialize)]
struct SummaryRow<'a> {
    group: &'a str,
    arm: &'a str,
    runs: usize,
    success_k: usize,
    success_rate: Fixed<4>,
    success_ci_lo: Fixed<4>,
    success_ci_hi: Fixed<4>,
    violations: usize,
}

/// One metric's columns in `summary.csv` (`{metric}_{field}`); all empty but `n = 0` when no
/// run has a value.
#[derive(Debug, Default, Serialize)]
struct SummaryCells {
    n: usize,
    skipped: Option<usize>,
    mean: Fixed<6>,
    sd: Fixed<6>,
    ci_lo: Fixed<6>,
    ci_hi: Fixed<6>,
    min: Fixed<6>,
    q1: Fixed<6>,
    median: Fixed<6>,
    q3: Fixed<6>,
    max: Fixed<6>,
}

impl From<Option<&Summary>> for SummaryCells {
    fn from(x: Option<&Summary>) -> Self {
        let Some(x) = x else { return Self::default() };
        Self {
            n: x.n,
            skipped: Some(x.skipped),
            mean: Fixed::of(x.mean),
            sd: Fixed(x.sd),
            ci_lo: Fixed(x.ci95.map(|c| c.lo)),
            ci_hi: Fixed(x.ci95.map(|c| c.hi)),
            min: Fixed::of(x.min),
            q1: Fixed::of(x.q1),
            median: Fixed::of(x.median),
            q3: Fixed::of(x.q3),
            max: Fixed::of(x.max),
        }
    }
}

/// Per (group, arm): runs, success with its Wilson interval, violations, then n, skipped,
/// mean, sd, CI and quartiles of every metric (`summary.csv`; empty field = undefined).
pub fn summary_csv(t: &Comparison) -> String {
    let mut header = field_names::<SummaryRow>();
    for m in &t.metrics {
        header.extend(prefixed::<SummaryCells>(&format!("{}_", m.name)));
    }
    let rows = t.rows.iter().map(|r| {
        let ci = r.success.ci95;
        let head = SummaryRow {
            group: &r.group,
            arm: &r.arm,
            runs: r.runs,
            success_k: r.success.k,
            success_rate: Fixed(r.success.share),
            success_ci_lo: Fixed(ci.map(|c| c.lo)),
            success_ci_hi: Fixed(ci.map(|c| c.hi)),
            violations: r.violations,
        };
        (head, r.metrics.iter().map(|x| SummaryCells::from(x.as_ref())).collect::<Vec<_>>())
    });
    write(&header, rows)
}

/// The columns of `paired.csv` before the per-metric ones.
#[derive(Debug, Default, Serialize)]
struct PairedHead<'a> {
    group: &'a str,
    arm: &'a str,
    baseline: &'a str,
    pairs: usize,
}

/// One paired metric's columns in `paired.csv` (`d_{metric}_{field}`).
#[derive(Debug, Default, Serialize)]
struct PairedCells {
    n: usize,
    mean: Fixed<6>,
    ci_lo: Fixed<6>,
    ci_hi: Fixed<6>,
    wins: usize,
    losses: usize,
    ties: usize,
}

impl From<&Paired> for PairedCells {
    fn from(d: &Paired) -> Self {
        Self {
            n: d.n,
            mean: Fixed(d.mean_diff),
            ci_lo: Fixed(d.ci95.map(|c| c.lo)),
            ci_hi: Fixed(d.ci95.map(|c| c.hi)),
            wins: d.wins,
            losses: d.losses,
            ties: d.ties,
        }
    }
}

/// The paired rows: per metric n, mean difference, CI, wins, losses, ties (`paired.csv`).
pub fn paired_csv(t: &Comparison) -> String {
    let mut header = field_names::<PairedHead>();
    if let Some(p0) = t.paired.first() {
        for (m, _) in &p0.metrics {
            header.extend(prefixed::<PairedCells>(&format!("d_{m}_")));
        }
    }
    let rows = t.paired.iter().map(|p| {
        let head = PairedHead { group: &p.group, arm: &p.arm, baseline: &p.baseline, pairs: p.pairs };
        (head, p.metrics.iter().map(|(_, d)| PairedCells::from(d)).collect::<Vec<_>>())
    });
    write(&header, rows)
}

#[cfg(test)]
mod tests {
    use super::*;
    use sarbox_planner::PlannerKind;
    use sarbox_sim::experiments::mission3d::RunCurves;
    use sarbox_sim::grid2d::BeliefKind;

    fn run3d(world: &str, completeness: Option<f64>) -> Run3dRecord {
        Run3dRecord {
            job: 3,
            world: world.into(),
            planner: Some(PlannerKind::Shrinking),
            user_planner: None,
            arm: "shrinking".into(),
            perception: Default::default(),
            seed_index: 1,
            seed: 8,
            targets: 2,
            completeness,
            completeness_time_mean: completeness.map(|c| c / 3.0),
            accuracy: None,
            reports: 0,
            latency_mean_s: Some(110.0),
            never_reported: 2,
            found_share: Some(0.5),
            time_to_find_all_s: None,
            end: EndReason::TimeLimit,
            duration_s: 120.0,
            distance_m: 355.25,
            epochs: 39,
            fallback_epochs: 0,
            unreachable: 1,
            violations: 0,
            clearance_breaches: 0,
            cross_track_m: None,
            planner_time_s: 0.000_52,
            planning_charged_s: 0.0,
            planning_waited_s: 0.125,
            deterministic: true,
            searches: 0,
            reused_searches: 0,
            simulations_saved: 0,
            fingerprint: 0xab,
            curves: Some(RunCurves { success: vec![(0.0, 0.0), (1.0, 0.5)], completeness: vec![None, Some(0.25), Some(0.5)] }),
        }
    }

    /// The column names are what users, scripts and the Python tests read: fixed here.
    const HEADER_3D: &str = "job,world,planner,seed_index,seed,targets,completeness,completeness_time_mean,accuracy,reports,latency_mean_s,never_reported,found_share,time_to_find_all_s,end,duration_s,distance_m,epochs,fallback_epochs,unreachable,violations,planner_time_s,planning_charged_s,planning_waited_s,fingerprint";

    #[test]
    fn records_3d_keep_their_columns_decimals_and_empty_undefined_fields() {
        let csv = records_3d_csv(&[run3d("small", Some(0.5)), run3d("a, \"b\"", None)]);
        let lines: Vec<&str> = csv.lines().collect();
        assert_eq!(lines[0], HEADER_3D);
        assert_eq!(
            lines[1],
            "3,small,shrinking,1,8,2,0.500000,0.166667,,0,110.000,2,0.500000,,TimeLimit,120.000,355.250,39,0,1,0,0.000520,0.000,0.125,00000000000000ab"
        );
        // A label with a comma or quote is quoted, the quote doubled.
        assert!(lines[2].starts_with("3,\"a, \"\"b\"\"\",shrinking,1,8,2,,,,0,"), "{}", lines[2]);
        assert!(csv.ends_with('\n'));
        assert_eq!(records_3d_csv(&[]), format!("{HEADER_3D}\n"), "the header even without runs");
    }

    #[test]
    fn frontier_records_put_arm_and_cost_first() {
        let r = FrontierRecord {
            job: 3,
            cost: None,
            cost_s: None,
            arm: "lawnmower".into(),
            platform: None,
            budget_s: None,
            iterations_run: 0,
            run: run3d("small", Some(1.0)),
        };
        let csv = frontier_records_csv(&[r]);
        assert_eq!(csv.lines().next(), Some(format!("arm,cost_s,platform,budget_s,iterations_run,{HEADER_3D}").as_str()));
        assert!(csv.lines().nth(1).is_some_and(|l| l.starts_with("lawnmower,,,,0,3,small,")), "{csv}");
    }

    #[test]
    fn curves_cover_every_second_of_either_curve() {
        let csv = curves_csv(&[run3d("small", Some(1.0))]);
        assert_eq!(
            csv,
            "world,planner,seed,t_s,p_success,completeness\nsmall,shrinking,8,0,0.000000,\nsmall,shrinking,8,1,0.500000,0.250000\nsmall,shrinking,8,2,0.500000,0.500000\n"
        );
    }

    #[test]
    fn records_2d_print_hyperparameters_as_typed() {
        let r = Run2dRecord {
            job: 0,
            planner: PlannerKind::Mcts,
            belief: BeliefKind::OnePeak,
            discount: 0.995,
            alpha: 10.0,
            arm: "mcts".into(),
            seed_index: 0,
            seed: 40,
            epochs_to_find_all: 12,
            epochs: 12,
            steps: 12,
            max_steps: Some(100),
            distance_m: 240.0,
            planner_time_s: 0.25,
            iterations: 1800,
            targets_found: 1,
            found_all: true,
            planner_stuck: false,
            violations: 0,
            fingerprint: u64::MAX,
        };
        assert_eq!(
            records_2d_csv(&[r]),
            "job,planner,belief,discount,alpha,seed_index,seed,epochs_to_find_all,epochs,steps,distance_m,planner_time_s,iterations,targets_found,found_all,planner_stuck,violations,fingerprint\n\
             0,mcts,one_peak,0.995,10,0,40,12,12,12,240.000,0.250000,1800,1,true,false,0,ffffffffffffffff\n"
        );
    }

    #[test]
    fn summary_and_paired_columns_are_per_metric_blocks() {
        use sarbox_sim::experiments::mission3d::METRICS_3D;
        let mut a = run3d("small", Some(1.0));
        a.job = 0;
        a.seed = 0;
        let mut b = run3d("small", Some(0.5));
        b.job = 1;
        b.planner = Some(PlannerKind::Lawnmower);
        b.arm = "lawnmower".into();
        b.seed = 0;
        let t = Comparison::build(&[a, b], &["small".into()], &["shrinking".into(), "lawnmower".into()], Some("lawnmower"), &METRICS_3D);
        let s = summary_csv(&t);
        let header: Vec<&str> = s.lines().next().unwrap().split(',').collect();
        assert_eq!(header[..8], ["group", "arm", "runs", "success_k", "success_rate", "success_ci_lo", "success_ci_hi", "violations"]);
        assert_eq!(
            header[8..19],
            [
                "completeness_n",
                "completeness_skipped",
                "completeness_mean",
                "completeness_sd",
                "completeness_ci_lo",
                "completeness_ci_hi",
                "completeness_min",
                "completeness_q1",
                "completeness_median",
                "completeness_q3",
                "completeness_max"
            ]
        );
        assert_eq!(header.len(), 8 + 11 * METRICS_3D.len());
        // One run: no sd, no interval; accuracy undefined for every run: n = 0 and empty fields.
        let row = s.lines().nth(1).unwrap();
        assert!(row.starts_with("small,shrinking,1,0,0.0000,,,0,1,0,1.000000,,,,1.000000,1.000000,1.000000,1.000000,1.000000,"), "{row}");
        assert!(row.contains(",0,,,,,,,,,,"), "{row}");
        let p = paired_csv(&t);
        let ph = p.lines().next().unwrap();
        assert!(ph.starts_with("group,arm,baseline,pairs,d_completeness_n,d_completeness_mean,d_completeness_ci_lo,d_completeness_ci_hi,d_completeness_wins,d_completeness_losses,d_completeness_ties,d_accuracy_n,"), "{ph}");
        // Completeness 1 − 0.5; accuracy undefined on both sides (no pair); the rest tied.
        let tied = "1,0.000000,,,0,0,1";
        assert_eq!(
            p.lines().nth(1),
            Some(format!("small,shrinking,lawnmower,1,1,0.500000,,,1,0,0,0,,,,0,0,0,{tied},{tied},{tied},{tied}").as_str())
        );
        // Without paired rows the header has the fixed columns only.
        assert_eq!(paired_csv(&Comparison::build::<Run3dRecord>(&[], &[], &[], None, &METRICS_3D)), "group,arm,baseline,pairs\n");
    }
}
