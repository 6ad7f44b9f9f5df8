//! What a long run holds, read from `/proc` and `/dev/shm`: resident memory of a process and of its children
//! (the sim processes), its open file descriptors, its children, and its shared-memory segments. `gaitgap soak`
//! samples these every few episodes; a resource that grows with the episode count is a leak.

use std::path::PathBuf;

use serde::Serialize;

use crate::bridge::stale::owner_pid;

/// One reading of process `pid` and its direct children.
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize)]
pub struct ProcessSample {
    /// Resident memory of the process (`VmRSS`) [bytes].
    pub rss_bytes: u64,
    /// Open file descriptors of the process.
    pub open_fds: usize,
    /// Direct children (sim processes), unreaped ones included: a child never reaped is a leak too.
    pub children: usize,
    /// Resident memory of those children together [bytes].
    pub children_rss_bytes: u64,
    /// Shared-memory segments the process created (`/dev/shm/gaitgap-<pid>-*`).
    pub shm_segments: usize,
}

impl ProcessSample {
    /// Reads `pid` now; `None` if it has exited.
    pub fn of(pid: u32) -> Option<ProcessSample> {
        let rss_bytes = status_kib(pid, "VmRSS:")? * 1024;
        let open_fds = std::fs::read_dir(format!("/proc/{pid}/fd")).ok()?.count();
        let children = children_of(pid);
        let children_rss_bytes = children
            .iter()
            .filter_map(|&child| status_kib(child, "VmRSS:"))
            .sum::<u64>()
            * 1024;
        Some(ProcessSample {
            rss_bytes,
            open_fds,
            children: children.len(),
            children_rss_bytes,
            shm_segments: segments_of(pid).len(),
        })
    }
}

/// A `kB` field of `/proc/<pid>/status`.
fn status_kib(pid: u32, field: &str) -> Option<u64> {
    let status = std::fs::read_to_string(format!("/proc/{pid}/status")).ok()?;
    kib_field(&status, field)
}

/// A `kB` field of the text of a `/proc/<pid>/status`.
fn kib_field(status: &str, field: &str) -> Option<u64> {
    let line = status.lines().find(|line| line.starts_with(field))?;
    line.split_whitespace().nth(1)?.parse().ok()
}

/// The peak resident memory of `pid` so far (`VmHWM`, its own: it starts afresh at exec) [bytes]; `None` once it
/// has exited.
pub fn peak_rss_bytes(pid: u32) -> Option<u64> {
    Some(status_kib(pid, "VmHWM:")? * 1024)
}

/// The children of `pid`, unreaped ones included.
pub fn children_of(pid: u32) -> Vec<u32> {
    let Ok(dir) = std::fs::read_dir("/proc") else {
        return Vec::new();
    };
    dir.filter_map(Result::ok)
        .filter_map(|entry| entry.file_name().to_str()?.parse::<u32>().ok())
        .filter(|&candidate| {
            let Ok(stat) = std::fs::read_to_string(format!("/proc/{candidate}/stat")) else {
                return false;
            };
            // After the parenthesised command name (which may hold spaces): state, ppid, …
            let Some((_, rest)) = stat.rsplit_once(')') else {
                return false;
            };
            rest.split_whitespace()
                .nth(1)
                .and_then(|p| p.parse::<u32>().ok())
                == Some(pid)
        })
        .collect()
}

/// The shared-memory segments `pid` created (named `gaitgap-<pid>-<hex>`, as [`owner_pid`] reads them).
pub fn segments_of(pid: u32) -> Vec<PathBuf> {
    std::fs::read_dir("/dev/shm")
        .map(|dir| {
            dir.filter_map(Result::ok)
                .filter(|entry| entry.file_name().to_str().and_then(owner_pid) == Some(pid))
                .map(|entry| entry.path())
                .collect()
        })
        .unwrap_or_default()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn this_process_is_read_and_a_child_counted() {
        let mut child = std::process::Command::new("sleep")
            .arg("5")
            .spawn()
            .expect("sleep runs");
        let sample = ProcessSample::of(std::process::id()).expect("this process exists");
        assert!(sample.rss_bytes > 1 << 20, "{sample:?}");
        assert!(sample.open_fds >= 3, "{sample:?}");
        assert!(
            sample.children >= 1 && sample.children_rss_bytes > 0,
            "{sample:?}"
        );
        child.kill().expect("kill");
        child.wait().expect("reaped");
        assert!(ProcessSample::of(u32::MAX).is_none());
        assert!(peak_rss_bytes(std::process::id()).is_some_and(|peak| peak > 1 << 20));
        assert!(peak_rss_bytes(u32::MAX).is_none());
        // The peak is at least the RSS of the same reading, not of an earlier one: the other tests of this binary
        // run on other threads, and the kernel neither refreshes its high-water mark on every change of the RSS
        // nor counts the RSS exactly (per-CPU counters), so memory released between two readings can leave the
        // earlier RSS above the later peak. The comparison with `sample` failed that way under a full suite.
        let status = std::fs::read_to_string("/proc/self/status").expect("own status");
        let (rss, peak) = (kib_field(&status, "VmRSS:"), kib_field(&status, "VmHWM:"));
        assert!(
            rss.zip(peak).is_some_and(|(rss, peak)| peak >= rss),
            "VmRSS {rss:?} kB, VmHWM {peak:?} kB"
        );
    }
}
