//! Signals from outside, mid-run: SIGTERM (a scheduler) and SIGINT (Ctrl-C) end `gaitgap eval` and `gaitgap sweep`
//! with the shell's codes 143 and 130, every finished job kept (a re-run resumes from them), every MCAP log valid or
//! recoverable, and no sim and no segment left. SIGKILL of the whole run leaves no sim alive (`PR_SET_PDEATHSIG`),
//! and the next run removes the segment the killed one could not.
//!
//! No timing is asserted: every wait is a generous hang guard polled until the condition holds.

mod common;

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::time::Duration;

/// How long a run may take to reach the point a test waits for, on a busy machine.
const HANG_GUARD: Duration = Duration::from_secs(300);

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("gaitgap-signals-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

/// Six built-in episodes in flash with MCAP logs, one at a time (so at most one log is in flight).
fn eval_command(out: &Path) -> Command {
    let mut command = Command::new(common::gaitgap_bin());
    command
        .args(["eval", "--robot", "h1", "--exec", "flash", "--episodes"])
        .arg(common::demo_episodes())
        .arg("--out")
        .arg(out)
        .args(["--limit", "6", "--workers", "1", "--log", "--json"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped());
    command
}

fn logged(out: &Path) -> usize {
    std::fs::read_to_string(out.join("episodes.jsonl"))
        .map(|t| t.lines().filter(|l| !l.trim().is_empty()).count())
        .unwrap_or(0)
}

/// Waits until `out` has a recorded job and `child` runs a sim; returns the sims it runs then.
fn wait_mid_run(child: &mut Child, out: &Path) -> Vec<u32> {
    let pid = child.id();
    let mut sims = Vec::new();
    let reached = common::wait_for(HANG_GUARD, || {
        if child.try_wait().ok().flatten().is_some() {
            return true;
        }
        sims = common::children_of(pid);
        logged(out) >= 1 && !sims.is_empty()
    });
    assert!(reached, "no job recorded in {}", out.display());
    assert!(
        child.try_wait().ok().flatten().is_none(),
        "the run ended before it could be signalled"
    );
    sims
}

fn signal(pid: u32, signal: i32) {
    // SAFETY (test): signalling a process this test started.
    assert_eq!(unsafe { libc::kill(pid as i32, signal) }, 0);
}

fn finish(child: Child) -> (Output, String) {
    let output = child.wait_with_output().expect("wait");
    let stderr = String::from_utf8_lossy(&output.stderr).into_owned();
    (output, stderr)
}

/// No sim of `sims` alive, no segment of `pid` left.
fn assert_nothing_left(pid: u32, sims: &[u32]) {
    for &sim in sims {
        assert!(
            common::wait_for(HANG_GUARD, || !common::alive(sim)),
            "sim {sim} left running"
        );
    }
    assert!(
        common::segments_of(pid).is_empty(),
        "segments left behind: {:?}",
        common::segments_of(pid)
    );
}

fn gaitgap(args: &[&str], file: &Path) -> Output {
    Command::new(common::gaitgap_bin())
        .args(args)
        .arg(file)
        .output()
        .expect("gaitgap runs")
}

/// Every log in `out/mcap` is valid, or (the one cut short, if any) recoverable into a valid file.
fn assert_logs_valid_or_recoverable(out: &Path) {
    let dir = out.join("mcap");
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .expect("mcap folder")
        .filter_map(Result::ok)
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|x| x == "mcap"))
        .collect();
    files.sort();
    assert!(!files.is_empty(), "no log in {}", dir.display());
    let mut recovered = 0;
    for file in &files {
        if gaitgap(&["log", "check"], file).status.success() {
            continue;
        }
        recovered += 1;
        let fixed = file.with_extension("recovered.mcap");
        let output = Command::new(common::gaitgap_bin())
            .args(["log", "recover"])
            .arg(file)
            .arg("-o")
            .arg(&fixed)
            .output()
            .expect("gaitgap log recover");
        assert!(
            output.status.success(),
            "{} is neither valid nor recoverable: {}",
            file.display(),
            String::from_utf8_lossy(&output.stderr)
        );
        let check = gaitgap(&["log", "check"], &fixed);
        assert!(check.status.success(), "{}", fixed.display());
    }
    assert!(recovered <= 1, "only the log in flight may be cut short");
}

#[test]
fn sigterm_mid_eval_exits_143_keeps_finished_episodes_and_a_rerun_resumes() {
    let out = scratch("eval-term");
    let mut child = eval_command(&out).spawn().expect("spawn gaitgap eval");
    let pid = child.id();
    let sims = wait_mid_run(&mut child, &out);
    signal(pid, libc::SIGTERM);
    let (output, stderr) = finish(child);
    assert_eq!(output.status.code(), Some(143), "{stderr}");
    assert!(
        stderr.contains("interrupted") && stderr.contains("re-run"),
        "{stderr}"
    );
    assert_nothing_left(pid, &sims);
    let kept = logged(&out);
    assert!((1..6).contains(&kept), "{kept} jobs recorded");
    assert_logs_valid_or_recoverable(&out);

    // The same command again runs only what is missing.
    let (output, stderr) = finish(eval_command(&out).spawn().expect("spawn"));
    assert!(output.status.success(), "{stderr}");
    let results: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(out.join("results.json")).expect("results.json"),
    )
    .expect("json");
    assert_eq!(results["this_run"]["jobs_kept"], kept);
    assert_eq!(results["this_run"]["jobs_run"], 6 - kept);
    assert_eq!(logged(&out), 6);
}

#[test]
fn sigint_mid_sweep_exits_130_and_keeps_finished_runs() {
    let out = scratch("sweep-int");
    let mut child = Command::new(common::gaitgap_bin())
        .args(["sweep", "--out"])
        .arg(&out)
        .args([
            "--robot",
            "h1",
            "--exec",
            "flash",
            "--param",
            "friction=1.0,0.5",
            "--limit",
            "4",
            "--workers",
            "1",
            "--json",
        ])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("spawn gaitgap sweep");
    let pid = child.id();
    let sims = wait_mid_run(&mut child, &out);
    let before = logged(&out);
    signal(pid, libc::SIGINT);
    let (output, stderr) = finish(child);
    assert_eq!(output.status.code(), Some(130), "{stderr}");
    assert!(stderr.contains("interrupted"), "{stderr}");
    assert_nothing_left(pid, &sims);
    let kept = logged(&out);
    assert!(kept >= before && kept < 8, "{kept} runs recorded");
    // Every kept line is a whole record.
    let text = std::fs::read_to_string(out.join("episodes.jsonl")).expect("resume log");
    for line in text.lines().filter(|l| !l.trim().is_empty()) {
        serde_json::from_str::<gaitgap::campaign::JobRecord>(line).expect("a whole record");
    }
}

#[test]
fn sigkill_of_a_run_leaves_no_sim_and_the_next_run_removes_its_segment() {
    let mut child = Command::new(common::gaitgap_bin())
        .args(["stand", "--robot", "h1", "--seconds", "600"])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .expect("spawn gaitgap stand");
    let pid = child.id();
    let mut sim = None;
    let mut segments = Vec::new();
    let running = common::wait_for(HANG_GUARD, || {
        sim = common::children_of(pid).first().copied();
        segments = common::segments_of(pid);
        sim.is_some() && !segments.is_empty()
    });
    assert!(running, "gaitgap stand started no sim with a segment");
    let sim = sim.expect("sim pid");
    signal(pid, libc::SIGKILL);
    child.wait().expect("reap");
    // PR_SET_PDEATHSIG: the sim dies with the thread that started it.
    assert!(
        common::wait_for(HANG_GUARD, || !common::alive(sim)),
        "sim {sim} outlived its SIGKILLed parent"
    );
    // A SIGKILLed process cannot unlink its segment; the next run's first segment removes it.
    let next = Command::new(common::gaitgap_bin())
        .args(["stand", "--robot", "h1", "--seconds", "0.05"])
        .output()
        .expect("the next run");
    assert!(
        next.status.success(),
        "{}",
        String::from_utf8_lossy(&next.stderr)
    );
    for segment in &segments {
        assert!(
            !segment.exists(),
            "{} outlived the next run",
            segment.display()
        );
    }
}

/// `gaitgap soak` watches an eval it started: a SIGTERM to the soak reaches the eval once (its own process group,
/// so a terminal's Ctrl-C does not reach it twice), which unwinds as a signalled eval does; the soak exits 143.
#[test]
fn sigterm_to_a_soak_stops_its_eval_keeping_what_finished() {
    let out = scratch("soak-term");
    let mut child = Command::new(common::gaitgap_bin())
        .args([
            "soak",
            "--robot",
            "h1",
            "--exec",
            "flash",
            "--episodes",
            "40",
        ])
        .args(["--every", "10", "--workers", "1", "--out"])
        .arg(&out)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("spawn gaitgap soak");
    let soak = child.id();
    let run = out.join("run");
    let (mut eval, mut sims) = (None, Vec::new());
    let reached = common::wait_for(HANG_GUARD, || {
        if child.try_wait().ok().flatten().is_some() {
            return true;
        }
        eval = common::children_of(soak).first().copied();
        sims = eval.map(common::children_of).unwrap_or_default();
        logged(&run) >= 1 && !sims.is_empty()
    });
    assert!(reached, "no job recorded in {}", run.display());
    assert!(
        child.try_wait().ok().flatten().is_none(),
        "the soak ended before it could be signalled"
    );
    let eval = eval.expect("the eval runs");
    signal(soak, libc::SIGTERM);
    let (output, stderr) = finish(child);
    assert_eq!(output.status.code(), Some(143), "{stderr}");
    assert!(stderr.contains("exit status: 143"), "{stderr}");
    // Reported as the stop it was, not as a failed eval.
    assert!(
        stderr.contains("the signal passed on to it") && !stderr.contains("eval failed"),
        "{stderr}"
    );
    let eval_log = std::fs::read_to_string(out.join("eval.log")).expect("eval.log");
    assert!(eval_log.contains("interrupted"), "{eval_log}");
    assert!(
        common::wait_for(HANG_GUARD, || !common::alive(eval)),
        "eval {eval} left running"
    );
    assert_nothing_left(eval, &sims);
    let kept = logged(&run);
    assert!((1..40).contains(&kept), "{kept} jobs recorded");
    assert_logs_valid_or_recoverable(&run);
}
