//! Ctrl-C (SIGINT) during `run` leaves no hidden temporary folder, and an
//! interrupted `compare` resumes from its finished jobs: the same command run again finishes
//! with the records of an uninterrupted run.

use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

fn spawn(cwd: &Path, args: &[&str]) -> Child {
    Command::new(env!("CARGO_BIN_EXE_sarbox")).args(args).current_dir(cwd).stdout(Stdio::null()).stderr(Stdio::piped()).spawn().unwrap()
}

fn interrupt(child: &mut Child) {
    let ok = Command::new("kill").args(["-INT", &child.id().to_string()]).status().unwrap().success();
    assert!(ok, "kill -INT");
}

/// Waits (polling, bounded) until `cond` holds; false if it never does.
fn wait_until(mut cond: impl FnMut() -> bool) -> bool {
    let t0 = Instant::now();
    while t0.elapsed() < Duration::from_secs(120) {
        if cond() {
            return true;
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    false
}

fn hidden(dir: &Path) -> Vec<String> {
    std::fs::read_dir(dir).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).filter(|n| n.starts_with('.')).collect()
}

#[test]
fn an_interrupted_run_leaves_no_temporary_folder() {
    let tmp = tempfile::tempdir().unwrap();
    let mut child = spawn(tmp.path(), &["run", "large", "--out", "r"]);
    assert!(wait_until(|| hidden(tmp.path()).iter().any(|n| n.contains(".tmp-"))), "the run started writing");
    interrupt(&mut child);
    let out = child.wait_with_output().unwrap();
    if out.status.code() == Some(0) {
        return; // it finished before the signal arrived: nothing to check
    }
    assert_eq!(out.status.code(), Some(130), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(hidden(tmp.path()).is_empty(), "left behind: {:?}", hidden(tmp.path()));
    assert!(!tmp.path().join("r").exists());
}

#[test]
fn an_interrupted_compare_resumes_from_its_finished_jobs() {
    let tmp = tempfile::tempdir().unwrap();
    let args = |out: &'static str| -> Vec<&'static str> {
        vec![
            "compare",
            "--sim",
            "3d",
            "--worlds",
            "neighborhood,small",
            "--seeds",
            "4",
            "--planners",
            "shrinking,lawnmower",
            "--no-figures",
            "--jobs",
            "2",
            "--out",
            out,
        ]
    };
    let journal = tmp.path().join(".c.jobs.jsonl");
    let mut child = spawn(tmp.path(), &args("c"));
    let lines = |p: &Path| std::fs::read_to_string(p).map(|t| t.lines().count()).unwrap_or(0);
    assert!(wait_until(|| lines(&journal) >= 3), "jobs were journalled");
    interrupt(&mut child);
    let out = child.wait_with_output().unwrap();
    let again = Command::new(env!("CARGO_BIN_EXE_sarbox")).args(args("c")).current_dir(tmp.path()).output().unwrap();
    assert_eq!(again.status.code(), Some(0), "{}", String::from_utf8_lossy(&again.stderr));
    if out.status.code() == Some(130) {
        assert!(String::from_utf8_lossy(&again.stderr).contains("resuming:"), "{}", String::from_utf8_lossy(&again.stderr));
    }
    assert!(!journal.exists(), "the journal is removed once the folder is written");
    let fresh = Command::new(env!("CARGO_BIN_EXE_sarbox")).args(args("d")).current_dir(tmp.path()).output().unwrap();
    assert_eq!(fresh.status.code(), Some(0));
    let recs = |d: &str| -> Vec<(u64, u64, String)> {
        let mut v: Vec<(u64, u64, String)> = std::fs::read_to_string(tmp.path().join(d).join("records.jsonl"))
            .unwrap()
            .lines()
            .map(|l| {
                let r: serde_json::Value = serde_json::from_str(l).unwrap();
                (r["job"].as_u64().unwrap(), r["fingerprint"].as_u64().unwrap(), r["completeness"].to_string())
            })
            .collect();
        v.sort();
        v
    };
    assert_eq!(recs("c"), recs("d"), "resumed = uninterrupted");
}

/// `soak --out` keeps its finished missions beside the folder; killed (SIGKILL:
/// no cleanup at all) and run again it resumes, and its report equals an uninterrupted soak's.
#[test]
fn a_killed_soak_resumes_and_reports_what_an_uninterrupted_one_does() {
    let tmp = tempfile::tempdir().unwrap();
    let args = |out: &'static str| -> Vec<&'static str> { vec!["soak", "-n", "120", "--seed", "5", "--jobs", "1", "--out", out] };
    let journal = tmp.path().join(".s.jobs.jsonl");
    let mut child = spawn(tmp.path(), &args("s"));
    let lines = |p: &Path| std::fs::read_to_string(p).map(|t| t.lines().count()).unwrap_or(0);
    assert!(wait_until(|| lines(&journal) >= 3 || child.try_wait().unwrap().is_some()), "missions were journalled");
    // 120 missions take seconds; the kill lands after the third.
    assert!(child.try_wait().unwrap().is_none(), "the soak was still running when killed");
    child.kill().unwrap();
    let _ = child.wait();
    let again = Command::new(env!("CARGO_BIN_EXE_sarbox")).args(args("s")).current_dir(tmp.path()).output().unwrap();
    assert_eq!(again.status.code(), Some(0), "{}", String::from_utf8_lossy(&again.stderr));
    assert!(String::from_utf8_lossy(&again.stderr).contains("soak: resuming:"), "{}", String::from_utf8_lossy(&again.stderr));
    assert!(!journal.exists(), "the journal is removed once the folder is written");
    let fresh = Command::new(env!("CARGO_BIN_EXE_sarbox")).args(args("f")).current_dir(tmp.path()).output().unwrap();
    assert_eq!(fresh.status.code(), Some(0));
    let report = |d: &str| -> serde_json::Value {
        let mut v: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(tmp.path().join(d).join("soak.json")).unwrap()).unwrap();
        v["wall_s"] = serde_json::Value::Null; // the one measured field
        v
    };
    assert_eq!(report("s"), report("f"), "resumed = uninterrupted");
    assert_eq!(report("s")["missions"], 120);
    assert!(std::fs::read_to_string(tmp.path().join("s/summary.txt")).unwrap().starts_with("missions:          120"));
    // The folder is not replaced without --force.
    let out = Command::new(env!("CARGO_BIN_EXE_sarbox")).args(args("s")).current_dir(tmp.path()).output().unwrap();
    assert_eq!(out.status.code(), Some(2), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--force"));
}
