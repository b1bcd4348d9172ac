//! The cluster recipes of `examples/cluster/` (docs/cluster.md), run on this machine the way a
//! scheduler runs them: every array task of `sarbox-array.sbatch` (Slurm) and every pod
//! command of `sarbox-shards.yaml` (a Kubernetes Indexed Job) as its own process, all at once,
//! then the merge step. The merged folder must equal the single-machine run of the same study
//! byte for byte, except the measured planner CPU times (see [`assert_same_study`]). A task
//! killed part-way and run again resumes from its journal, and the merge is still the same.

use sarbox::experiments::load_folder;
use sarbox_sim::experiments::grid2d::METRICS_2D;
use sarbox_sim::experiments::mission3d::METRICS_3D;
use std::fs::File;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::time::{Duration, Instant};

const SARBOX: &str = env!("CARGO_BIN_EXE_sarbox");

/// A small but real 3D study: 2 worlds x 3 planners x 3 seeds = 18 whole missions.
const STUDY_3D: [&str; 10] =
    ["compare", "--sim", "3d", "--worlds", "small,one_peak", "--planners", "shrinking,lawnmower,greedy", "--seeds", "3", "--no-figures"];
/// A small 2D comparison: 4 planners x 2 beliefs x 3 seeds = 24 runs.
const STUDY_2D: [&str; 8] = ["compare", "--beliefs", "one_peak,three_peaks", "--seeds", "3", "--iterations", "300", "--no-figures"];

fn cluster_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/cluster")
}

fn ok(what: &str, out: &Output) {
    assert_eq!(out.status.code(), Some(0), "{what}: stderr: {}", String::from_utf8_lossy(&out.stderr));
}

/// Waits for a task started by [`slurm_task`] or [`k8s_pod`]; its output went to `log`.
fn finish(what: &str, mut child: Child, log: &Path) -> String {
    let status = child.wait().expect("the task ran");
    let text = std::fs::read_to_string(log).unwrap_or_default();
    assert_eq!(status.code(), Some(0), "{what}: {text}");
    text
}

fn logged(cmd: &mut Command, log: &Path) -> Child {
    let f = File::create(log).unwrap();
    cmd.stdin(Stdio::null()).stdout(f.try_clone().unwrap()).stderr(f).spawn().expect("sh runs")
}

/// Array task `k` of an `n`-task array as Slurm starts it: the sbatch script run by a shell
/// with the array variables set, from the repository root as the submit folder.
fn slurm_task(k: usize, n: usize, shared: &Path, study: &[&str], log: &Path) -> Child {
    let mut cmd = Command::new("sh");
    cmd.arg(cluster_dir().join("sarbox-array.sbatch"))
        .args(study)
        .env("SLURM_ARRAY_TASK_ID", k.to_string())
        .env("SLURM_ARRAY_TASK_MIN", "0")
        .env("SLURM_ARRAY_TASK_MAX", (n - 1).to_string())
        .env("SLURM_ARRAY_TASK_COUNT", n.to_string())
        .env("SLURM_CPUS_PER_TASK", "1")
        .env("SLURM_SUBMIT_DIR", env!("CARGO_MANIFEST_DIR"))
        .env("SHARED", shared)
        .env("STUDY", "study")
        .env("SHARDS", n.to_string())
        .env("SARBOX", SARBOX);
    logged(&mut cmd, log)
}

fn slurm_merge(n: usize, shared: &Path) -> Output {
    Command::new("sh")
        .arg(cluster_dir().join("sarbox-merge.sbatch"))
        .env("SLURM_SUBMIT_DIR", env!("CARGO_MANIFEST_DIR"))
        .env("SHARED", shared)
        .env("STUDY", "study")
        .env("SHARDS", n.to_string())
        .env("SARBOX", SARBOX)
        .output()
        .unwrap()
}

/// The `sh -c` line of a manifest's container command, with the image's /opt/sarbox and the
/// volume's /shared pointed at this checkout and `shared`.
fn manifest_command(file: &str, shared: &Path) -> String {
    let text = std::fs::read_to_string(cluster_dir().join(file)).unwrap();
    let line =
        text.lines().find(|l| l.trim_start().starts_with("- exec sh /opt/sarbox/")).unwrap_or_else(|| panic!("{file}: no command line"));
    let cmd = line.trim_start().trim_start_matches("- ");
    cmd.replace("/opt/sarbox/", &format!("{}/", cluster_dir().display())).replace("/shared/", &format!("{}/", shared.display()))
}

/// Pod `k` of the Indexed Job: its container command, `JOB_COMPLETION_INDEX` set as the Job
/// controller sets it, the manifest's `SHARDS` replaced by `n` and its `args` by `study`.
fn k8s_pod(k: usize, n: usize, shared: &Path, study: &[&str], log: &Path) -> Child {
    let mut cmd = Command::new("sh");
    cmd.arg("-c")
        .arg(manifest_command("sarbox-shards.yaml", shared))
        .arg("shard-task")
        .args(study)
        .env("JOB_COMPLETION_INDEX", k.to_string())
        .env("SHARDS", n.to_string())
        .env("SARBOX_JOBS", "1")
        .env("SARBOX", SARBOX);
    logged(&mut cmd, log)
}

fn k8s_merge(n: usize, shared: &Path) -> Output {
    Command::new("sh")
        .arg("-c")
        .arg(manifest_command("sarbox-merge.yaml", shared))
        .env("SHARDS", n.to_string())
        .env("SARBOX", SARBOX)
        .output()
        .unwrap()
}

/// The same study on one machine (two threads, figures drawn).
fn single_run(study: &[&str], out: &Path) {
    let args: Vec<&str> = study.iter().copied().filter(|a| *a != "--no-figures").collect();
    let o = Command::new(SARBOX).args(&args).args(["--jobs", "2", "--out"]).arg(out).output().unwrap();
    ok("the single-machine run", &o);
}

/// CSV columns and Markdown columns of measured metrics (wall-clock CPU time of the planner),
/// by name: `planner_time_s` (3D) and `planning_time_s` (2D) and their labels.
fn measured_names() -> (Vec<&'static str>, Vec<String>) {
    let mut names = vec!["planner_time_s"];
    let mut labels = Vec::new();
    for (name, label) in METRICS_3D
        .iter()
        .filter(|m| m.measured)
        .map(|m| (m.name, m.label))
        .chain(METRICS_2D.iter().filter(|m| m.measured).map(|m| (m.name, m.label)))
    {
        names.push(name);
        labels.push(label.to_string());
        labels.push(format!("Δ {label}"));
    }
    (names, labels)
}

/// A CSV with every column whose header names a measured metric blanked out.
fn mask_csv(file: &str, text: &str) -> String {
    let (names, _) = measured_names();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap_or_default().split(',').collect();
    let drop: Vec<bool> = header.iter().map(|h| names.iter().any(|n| h.contains(n))).collect();
    let mut out = String::new();
    for line in text.lines() {
        let cells: Vec<&str> = line.split(',').collect();
        assert_eq!(cells.len(), header.len(), "{file}: a row with another number of fields (a quoted comma?): {line}");
        let kept: Vec<&str> = cells.iter().zip(&drop).map(|(c, d)| if *d { "~" } else { c }).collect();
        out.push_str(&kept.join(","));
        out.push('\n');
    }
    out
}

/// Markdown tables with the cells of measured-metric columns blanked out.
fn mask_markdown(text: &str) -> String {
    let (_, labels) = measured_names();
    let mut out = String::new();
    let mut drop: Vec<bool> = Vec::new();
    let mut in_table = false;
    for line in text.lines() {
        if line.starts_with('|') {
            let cells: Vec<&str> = line.split('|').collect();
            if !in_table {
                drop = cells.iter().map(|c| labels.iter().any(|l| c.trim() == l)).collect();
                in_table = true;
            }
            assert_eq!(cells.len(), drop.len(), "a Markdown row with another number of cells: {line}");
            let kept: Vec<&str> = cells.iter().zip(&drop).map(|(c, d)| if *d { "~" } else { c }).collect();
            out.push_str(&kept.join("|"));
        } else {
            in_table = false;
            out.push_str(line);
        }
        out.push('\n');
    }
    out
}

/// records.jsonl with the value of each record's `planner_time_s` (the field
/// `Record::without_timing` zeroes) blanked out; every other byte stays.
fn mask_jsonl(text: &str) -> String {
    const KEY: &str = "\"planner_time_s\":";
    let mut out = String::new();
    for line in text.lines() {
        assert_eq!(line.matches(KEY).count(), 1, "a record without exactly one {KEY}: {line}");
        let at = line.find(KEY).unwrap() + KEY.len();
        let end = at + line[at..].find([',', '}']).unwrap();
        out.push_str(&line[..at]);
        out.push('~');
        out.push_str(&line[end..]);
        out.push('\n');
    }
    out
}

/// The merged folder equals the single-machine folder: each of its files is in the single
/// run's folder and byte equal to it (experiment.ron, the figures, the 3D paired.csv), except the measured planner CPU time,
/// which is blanked before comparing in records.jsonl (`planner_time_s`), records.csv,
/// summary.csv and paired.csv (its columns) and summary.md (its table column). Returns the
/// number of records.
fn assert_same_study(single: &Path, merged: &Path) -> usize {
    let names = |d: &Path| {
        let mut v: Vec<String> = std::fs::read_dir(d).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
        v.sort();
        v
    };
    // Every file of the merged folder is compared. The single run may write more: pages that
    // need each mission's whole trajectory (replays), which the records do not keep.
    let (ours, theirs) = (names(merged), names(single));
    for f in ["experiment.ron", "records.jsonl", "records.csv", "summary.md", "summary.csv", "paired.csv"] {
        assert!(ours.iter().any(|o| o == f), "the merged folder has no {f}");
    }
    assert!(ours.iter().any(|o| o.ends_with(".svg")), "the merged folder has no figure: {ours:?}");
    let only: Vec<&String> = ours.iter().filter(|o| !theirs.contains(o)).collect();
    assert!(only.is_empty(), "files only the merged folder has: {only:?}");
    let (mut exact, mut masked) = (0, 0);
    for f in ours {
        let (a, b) = (std::fs::read(single.join(&f)).unwrap(), std::fs::read(merged.join(&f)).unwrap());
        let text = |v: &[u8]| String::from_utf8(v.to_vec()).unwrap();
        let mask: Option<fn(&str) -> String> = match f.as_str() {
            "records.jsonl" => Some(mask_jsonl),
            "summary.md" => Some(mask_markdown),
            "records.csv" => Some(|t| mask_csv("records.csv", t)),
            "summary.csv" => Some(|t| mask_csv("summary.csv", t)),
            "paired.csv" => Some(|t| mask_csv("paired.csv", t)),
            _ => None,
        };
        match mask {
            Some(m) => {
                assert_eq!(m(&text(&a)), m(&text(&b)), "{f}: the merged file differs from the single run's (measured CPU times aside)");
                masked += 1;
            }
            None => {
                assert!(a == b, "{f}: the merged file is not byte-equal to the single run's");
                exact += 1;
            }
        }
    }
    assert!(exact >= 1 && masked == 5, "{exact} files compared exactly, {masked} with the CPU times blanked");
    // The same through the library: the records minus their timing (Record::without_timing).
    let (a, b) = (load_folder(single).unwrap(), load_folder(merged).unwrap());
    assert_eq!(a.without_timing(), b.without_timing());
    assert_eq!(a.len(), a.spec().total_jobs(), "the single run has every job");
    a.len()
}

#[test]
fn parallel_cluster_tasks_merge_into_the_single_machine_run_bit_for_bit() {
    let tmp = tempfile::tempdir().unwrap();
    let t = tmp.path();
    // Slurm, 3D: 4 array tasks (18 jobs: shards of 5, 5, 4, 4). Kubernetes, 2D: 5 pods (24 jobs).
    let (n3, n2) = (4, 5);
    let (slurm, k8s) = (t.join("slurm"), t.join("k8s"));
    let mut tasks = Vec::new();
    for k in 0..n3 {
        let log = t.join(format!("slurm-{k}.log"));
        tasks.push((format!("slurm task {k}"), slurm_task(k, n3, &slurm, &STUDY_3D, &log), log));
    }
    for k in 0..n2 {
        let log = t.join(format!("k8s-{k}.log"));
        tasks.push((format!("k8s pod {k}"), k8s_pod(k, n2, &k8s, &STUDY_2D, &log), log));
    }
    // All nine processes run at once, as on a cluster; meanwhile the single-machine runs.
    single_run(&STUDY_3D, &t.join("single3d"));
    single_run(&STUDY_2D, &t.join("single2d"));
    for (what, child, log) in tasks {
        let text = finish(&what, child, &log);
        assert!(text.contains("on 1 thread(s) (shard"), "{what}: one thread per task: {text}");
    }
    for k in 0..n3 {
        assert!(slurm.join(format!("study/shard-{k}/records.jsonl")).is_file(), "slurm shard {k}");
    }
    assert_eq!(
        std::fs::read_to_string(slurm.join("study/shard-0/records.jsonl")).unwrap().lines().count(),
        5,
        "job k goes to shard k mod N"
    );
    assert_eq!(std::fs::read_to_string(k8s.join("study/shard-4/records.jsonl")).unwrap().lines().count(), 4);
    // No journal is left once a shard's folder is written.
    for d in [&slurm, &k8s] {
        let hidden: Vec<_> = std::fs::read_dir(d.join("study"))
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .filter(|n| n.to_string_lossy().starts_with('.'))
            .collect();
        assert!(hidden.is_empty(), "{hidden:?}");
    }

    let o = slurm_merge(n3, &slurm);
    ok("slurm merge", &o);
    assert!(String::from_utf8_lossy(&o.stdout).contains("### one_peak"));
    assert_eq!(assert_same_study(&t.join("single3d"), &slurm.join("study/merged")), 18);
    let o = k8s_merge(n2, &k8s);
    ok("k8s merge", &o);
    assert_eq!(assert_same_study(&t.join("single2d"), &k8s.join("study/merged")), 24);

    // A finished task run again (a requeue, a re-submitted array) does nothing.
    let before = std::fs::read(slurm.join("study/shard-2/records.jsonl")).unwrap();
    let log = t.join("again.log");
    let text = finish("slurm task 2 again", slurm_task(2, n3, &slurm, &STUDY_3D, &log), &log);
    assert!(text.contains("already finished"), "{text}");
    assert_eq!(std::fs::read(slurm.join("study/shard-2/records.jsonl")).unwrap(), before);

    // A missing shard: the merge step names it and refuses.
    std::fs::rename(k8s.join("study/shard-3"), t.join("shard-3-aside")).unwrap();
    let o = k8s_merge(n2, &k8s);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("shard(s) 3 of 0..4"), "{}", String::from_utf8_lossy(&o.stderr));
    // An array larger than SHARDS is refused before any work.
    let o = Command::new("sh")
        .arg(cluster_dir().join("sarbox-array.sbatch"))
        .args(STUDY_3D)
        .env("SLURM_ARRAY_TASK_ID", "0")
        .env("SLURM_ARRAY_TASK_MAX", "7")
        .env("SLURM_SUBMIT_DIR", env!("CARGO_MANIFEST_DIR"))
        .env("SHARED", t.join("other"))
        .env("SHARDS", "4")
        .env("SARBOX", SARBOX)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("set SHARDS to the array size"));
    assert!(!t.join("other").exists());
}

#[test]
fn a_killed_task_resumes_from_its_journal_and_the_merge_is_unchanged() {
    let tmp = tempfile::tempdir().unwrap();
    let t = tmp.path();
    // 2 worlds x 2 planners x 6 seeds = 24 jobs; shard 1 of 2 has 12 missions of about 0.1-0.5 s.
    const STUDY: [&str; 10] =
        ["compare", "--sim", "3d", "--worlds", "one_peak,small", "--planners", "shrinking,lawnmower", "--seeds", "6", "--no-figures"];
    let shared = t.join("shared");
    single_run(&STUDY, &t.join("single"));
    let log0 = t.join("task0.log");
    finish("task 0", slurm_task(0, 2, &shared, &STUDY, &log0), &log0);

    // Task 1 is killed (SIGKILL: no chance to clean up) once it has finished two jobs.
    let journal = shared.join("study/.shard-1.jobs.jsonl");
    let records = |p: &Path| std::fs::read_to_string(p).map(|s| s.lines().skip(1).filter(|l| l.ends_with('}')).count()).unwrap_or(0);
    let log1 = t.join("task1.log");
    let mut child = slurm_task(1, 2, &shared, &STUDY, &log1);
    let start = Instant::now();
    while records(&journal) < 2 {
        assert!(child.try_wait().unwrap().is_none(), "task 1 ended before it could be killed: {}", std::fs::read_to_string(&log1).unwrap());
        assert!(start.elapsed() < Duration::from_secs(60), "task 1 finished no job in 60 s");
        std::thread::sleep(Duration::from_millis(5));
    }
    child.kill().unwrap();
    child.wait().unwrap();
    assert!(!shared.join("study/shard-1").exists(), "a killed task leaves no shard folder");
    let text = std::fs::read_to_string(&journal).unwrap();
    let parses = |l: &&str| l.split_once('\t').is_some_and(|(_, j)| serde_json::from_str::<serde_json::Value>(j).is_ok());
    let kept: Vec<String> = text.lines().skip(1).filter(parses).map(str::to_string).collect();
    assert!(kept.len() >= 2 && kept.len() < 12, "{} of 12 jobs in the journal", kept.len());
    // As if the kill had come in the middle of writing a line: half a record, no newline.
    let last = kept.last().unwrap().clone();
    std::fs::write(&journal, format!("{text}{}", &last[..last.len() / 2])).unwrap();

    // Run again, as the scheduler's retry would: the journal's jobs are not flown again.
    let text = finish("task 1, second attempt", slurm_task(1, 2, &shared, &STUDY, &log1), &log1);
    assert!(text.contains(&format!("resuming: {} of 12 runs already finished", kept.len())), "{text}");
    assert!(!journal.exists(), "the journal is removed once the shard folder is written");
    let shard = std::fs::read_to_string(shared.join("study/shard-1/records.jsonl")).unwrap();
    assert_eq!(shard.lines().count(), 12);
    for k in &kept {
        // `index<TAB>record`: the kept record, its measured CPU time included, is the one written.
        let (_, json) = k.split_once('\t').unwrap();
        assert!(shard.lines().any(|l| l == json), "a kept job was run again: {json}");
    }

    let o = slurm_merge(2, &shared);
    ok("merge", &o);
    assert_eq!(assert_same_study(&t.join("single"), &shared.join("study/merged")), 24);
}
