//! Large splits: an evaluation of the first episode of a 100,000-episode file (RxR-CE's training split has tens of
//! thousands) stays within 1 GiB of memory. The file is the built-in episodes repeated under new ids, with its
//! ground truth beside it. Wall time is printed, not asserted (speed is a benchmark's business).

mod common;

use std::process::{Command, Stdio};
use std::time::Instant;

use gaitgap::episodes;

const EPISODES: usize = 100_000;
const MEMORY_LIMIT_BYTES: u64 = 1 << 30;

/// Writes the large split into `dir`, returning its path.
fn write_large_split(dir: &std::path::Path) -> std::path::PathBuf {
    let file = dir.join("large.json.gz");
    episodes::save_repeated(&common::demo_episodes(), EPISODES, &file)
        .expect("writing the large split");
    assert!(
        dir.join("large_gt.json.gz").exists(),
        "its ground truth is beside it"
    );
    file
}

/// Runs `command` to the end and returns its exit status and peak resident memory in bytes (`VmHWM`). `wait4`'s
/// `ru_maxrss` cannot be used: at exec it keeps the high-water mark of the forking process, here this test,
/// which has just held the whole split in memory.
fn run_measured(command: &mut Command) -> (std::process::ExitStatus, u64) {
    let mut child = command.spawn().expect("gaitgap starts");
    let mut peak = 0;
    loop {
        if let Some(status) = child.try_wait().expect("waiting for gaitgap") {
            return (status, peak);
        }
        // Monotonic: the last reading before the exit holds the peak of the load, which comes first.
        if let Some(bytes) = gaitgap::process_stats::peak_rss_bytes(child.id()) {
            peak = peak.max(bytes);
        }
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
}

#[test]
fn the_first_episode_of_a_100k_split_runs_within_1_gib() {
    let paths = common::paths();
    let dir = std::env::temp_dir().join(format!("gaitgap-limits-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = write_large_split(&dir);
    let out = dir.join("run");
    let started = Instant::now();
    let (status, peak_bytes) = run_measured(
        Command::new(common::gaitgap_bin())
            .args([
                "eval",
                "--robot",
                "h1",
                "--exec",
                "flash",
                "--limit",
                "1",
                "--episodes",
            ])
            .arg(&file)
            .arg("--out")
            .arg(&out)
            .env("GAITGAP_HOME", &paths.root)
            .stdout(Stdio::null()),
    );
    let seconds = started.elapsed().as_secs_f64();
    println!(
        "{EPISODES} episodes ({} MB gzip): first episode in {seconds:.1} s, peak RSS {} MB",
        std::fs::metadata(&file).unwrap().len() >> 20,
        peak_bytes >> 20
    );
    assert!(status.success(), "gaitgap eval: {status}");
    let results: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("results.json")).unwrap()).unwrap();
    assert_eq!(results["episodes_evaluated"], 1, "{results}");
    assert_eq!(results["episodes_in_file"], EPISODES, "{results}");
    assert_eq!(
        results["ndtw_reference"], "ground_truth_locations",
        "{results}"
    );
    assert!(
        peak_bytes <= MEMORY_LIMIT_BYTES,
        "peak RSS {} MB, over the 1024 MB limit",
        peak_bytes >> 20
    );
    std::fs::remove_dir_all(&dir).unwrap();
}
