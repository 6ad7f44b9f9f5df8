//! A full disk under a run's output: the run stops at the first write that fails with ENOSPC, with a message naming
//! the file, the jobs recorded before it intact, and the same command, once there is space, resuming from them. The
//! full disk is `/dev/full` (every write fails with ENOSPC) behind the second episode's MCAP log file name.
//! (An injected EROFS and ENOSPC at the log writer, and ENOSPC on the resume log, are unit tests of `log` and
//! `campaign::run_dir`.)

mod common;

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("gaitgap-storage-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

fn eval(out: &Path) -> Output {
    Command::new(common::gaitgap_bin())
        .args(["eval", "--robot", "h1", "--exec", "flash", "--episodes"])
        .arg(common::demo_episodes())
        .arg("--out")
        .arg(out)
        .args(["--limit", "3", "--workers", "1", "--log", "--json"])
        .output()
        .expect("gaitgap runs")
}

fn logged(out: &Path) -> Vec<String> {
    std::fs::read_to_string(out.join("episodes.jsonl"))
        .unwrap_or_default()
        .lines()
        .filter(|l| !l.trim().is_empty())
        .map(|l| {
            let record: gaitgap::campaign::JobRecord =
                serde_json::from_str(l).expect("a whole record");
            record.episode.episode_id
        })
        .collect()
}

#[test]
fn a_full_disk_under_a_log_stops_the_run_naming_the_file_and_a_rerun_resumes() {
    if !Path::new("/dev/full").exists() {
        eprintln!("skipped: this system has no /dev/full");
        return;
    }
    let out = scratch("devfull");
    let mcap = out.join("mcap");
    std::fs::create_dir_all(&mcap).expect("mcap folder");
    // Episodes run in file order on one worker: 1, 2, 3. Episode 2's log is the full disk.
    let full = mcap.join("episode_2.mcap");
    std::os::unix::fs::symlink("/dev/full", &full).expect("symlink");

    let output = eval(&out);
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert_eq!(output.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains(&full.display().to_string())
            && stderr.contains("No space left on device")
            && stderr.contains("re-run the same command to resume"),
        "{stderr}"
    );
    // Episode 1 is kept; episode 2 is not recorded as an error (it would be skipped on resume), nor is anything after.
    assert_eq!(logged(&out), ["1"]);

    std::fs::remove_file(&full).expect("free the disk");
    let output = eval(&out);
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    let results: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(out.join("results.json")).expect("results.json"),
    )
    .expect("json");
    assert_eq!(results["this_run"]["jobs_kept"], 1);
    assert_eq!(results["this_run"]["jobs_run"], 2);
    assert_eq!(results["errors"]["total"], 0);
    assert_eq!(logged(&out), ["1", "2", "3"]);
}
