//! Shared helpers of the end-to-end tests. They use the real sim process: run them through `./gaitgap test`,
//! which builds the Python environment first.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use gaitgap::campaign::JobRecord;
use gaitgap::paths::ProjectPaths;
use gaitgap::session::{Session, SessionOptions};

/// The project's paths, with a clear failure if the environment is missing.
pub fn paths() -> ProjectPaths {
    let paths = ProjectPaths::discover();
    assert!(
        paths.python.exists(),
        "{} is missing: run the tests through `./gaitgap test` (it creates the environment)",
        paths.python.display()
    );
    paths
}

/// The built-in episode file (`scenes/episodes/demo.json.gz`).
pub fn demo_episodes() -> PathBuf {
    paths().scenes_dir().join("episodes").join("demo.json.gz")
}

/// The finished jobs of run directory `out` (its resume log, `episodes.jsonl`), in episode-file order.
pub fn job_records(out: &Path) -> Vec<JobRecord> {
    let text = std::fs::read_to_string(out.join("episodes.jsonl")).expect("episodes.jsonl");
    let mut records: Vec<JobRecord> = text
        .lines()
        .map(|line| serde_json::from_str(line).expect("a resume-log line"))
        .collect();
    records.sort_by_key(|r| r.episode_index);
    records
}

/// Starts a session with default options for `robot`.
pub fn session(robot: &str) -> Session {
    Session::start(&paths(), &SessionOptions::new(robot))
        .unwrap_or_else(|e| panic!("starting {robot}: {e}"))
}

/// The `gaitgap` binary built for these tests.
pub fn gaitgap_bin() -> PathBuf {
    PathBuf::from(env!("CARGO_BIN_EXE_gaitgap"))
}

/// Shared-memory segments created by process `pid`.
pub fn segments_of(pid: u32) -> Vec<PathBuf> {
    gaitgap::process_stats::segments_of(pid)
}

/// Children of process `pid` (from /proc).
pub fn children_of(pid: u32) -> Vec<u32> {
    gaitgap::process_stats::children_of(pid)
}

/// Polls `condition` every 10 ms until it holds or `timeout` passes.
pub fn wait_for(timeout: Duration, mut condition: impl FnMut() -> bool) -> bool {
    let deadline = Instant::now() + timeout;
    while Instant::now() < deadline {
        if condition() {
            return true;
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    condition()
}

/// Whether a process exists (zombies count as gone).
pub fn alive(pid: u32) -> bool {
    match std::fs::read_to_string(format!("/proc/{pid}/stat")) {
        Ok(stat) => !stat
            .rsplit_once(')')
            .map(|(_, r)| r.trim_start().starts_with('Z'))
            .unwrap_or(false),
        Err(_) => false,
    }
}

/// A policy server of the kit (`python -m gaitgap_policy.serve`) on a free loopback port, killed on drop.
pub struct KitServer {
    child: std::process::Child,
    /// `http://127.0.0.1:PORT` (no endpoint: the client adds the protocol's).
    pub url: String,
}

impl KitServer {
    /// Serves `policy` (`module:Class`) with `protocol`, writing every request to `dump` (when given), with `env`.
    pub fn start(
        policy: &str,
        protocol: &str,
        dump: Option<&std::path::Path>,
        env: &[(&str, &str)],
    ) -> KitServer {
        use std::io::BufRead as _;
        let paths = paths();
        let mut command = std::process::Command::new(&paths.python);
        command
            .args([
                "-m",
                "gaitgap_policy.serve",
                policy,
                "--protocol",
                protocol,
                "--port",
                "0",
            ])
            .env("PYTHONPATH", paths.sim_package_dir())
            .stdout(std::process::Stdio::piped())
            .stderr(std::process::Stdio::inherit());
        if let Some(dump) = dump {
            command.arg("--dump").arg(dump);
        }
        for (k, v) in env {
            command.env(k, v);
        }
        let mut child = command.spawn().expect("starting the policy kit");
        let stdout = child.stdout.take().expect("kit stdout");
        let mut line = String::new();
        std::io::BufReader::new(stdout)
            .read_line(&mut line)
            .expect("the kit's first line");
        // "gaitgap_policy: serving X (P) on http://127.0.0.1:PORT/endpoint"
        let url = line
            .split_whitespace()
            .find(|w| w.starts_with("http://"))
            .unwrap_or_else(|| panic!("the kit printed {line:?}"));
        let url = url[..url[7..].find('/').map_or(url.len(), |i| i + 7)].to_string();
        KitServer { child, url }
    }
}

impl Drop for KitServer {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}
