//! Shared helpers of the end-to-end tests. They use the real sim process: run them through `./gaitgap test`,
//! which builds the Python environment first.
#![allow(dead_code)]

use std::path::PathBuf;
use std::time::{Duration, Instant};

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
    let prefix = format!("gaitgap-{pid}-");
    std::fs::read_dir("/dev/shm")
        .map(|dir| {
            dir.filter_map(Result::ok)
                .filter(|e| e.file_name().to_string_lossy().starts_with(&prefix))
                .map(|e| e.path())
                .collect()
        })
        .unwrap_or_default()
}

/// Children of process `pid` (from /proc).
pub fn children_of(pid: u32) -> Vec<u32> {
    let mut out = Vec::new();
    if let Ok(dir) = std::fs::read_dir("/proc") {
        for entry in dir.filter_map(Result::ok) {
            let Ok(child) = entry.file_name().to_string_lossy().parse::<u32>() else {
                continue;
            };
            let Ok(stat) = std::fs::read_to_string(format!("/proc/{child}/stat")) else {
                continue;
            };
            // Fields after the parenthesised command: state, ppid, …
            let Some(rest) = stat.rsplit_once(')').map(|(_, r)| r) else {
                continue;
            };
            let fields: Vec<&str> = rest.split_whitespace().collect();
            if fields.get(1).and_then(|p| p.parse::<u32>().ok()) == Some(pid) {
                out.push(child);
            }
        }
    }
    out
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
