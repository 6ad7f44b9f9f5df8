//! Segments left in `/dev/shm` by runs that were killed (SIGKILL, OOM killer, a power-cut container): such a run
//! cannot unlink its own, so the next one does.
//!
//! A segment is stale when both hold: the process its name names (`gaitgap-<pid>-<hex>`) does not exist here, and
//! nobody holds the lock its creator takes on it for its whole life ([`Segment`](super::Segment) keeps it). The
//! lock is what makes this safe where `/dev/shm` is shared between PID namespaces (containers): there a live owner
//! may look dead by its pid, but its lock is still held. The pid test keeps segments of older builds (which take no
//! lock) while their owner runs.

use std::fs::{File, TryLockError};
use std::path::{Path, PathBuf};

/// Where POSIX shared-memory names appear on Linux.
pub const SHM_DIR: &str = "/dev/shm";

/// The pid in a segment name `gaitgap-<pid>-<hex>`, if the name is one of ours.
pub fn owner_pid(file_name: &str) -> Option<u32> {
    let rest = file_name.strip_prefix("gaitgap-")?;
    let (pid, suffix) = rest.split_once('-')?;
    let ours = !suffix.is_empty() && suffix.bytes().all(|b| b.is_ascii_hexdigit());
    ours.then(|| pid.parse().ok()).flatten()
}

fn process_exists(pid: u32) -> bool {
    Path::new("/proc").join(pid.to_string()).exists()
}

/// `path` opened and locked, when nobody holds its creator's lock (None also when it cannot be opened or tried).
fn unlocked(path: &Path) -> Option<File> {
    let file = File::open(path).ok()?;
    match file.try_lock() {
        Ok(()) => Some(file),
        Err(TryLockError::WouldBlock | TryLockError::Error(_)) => None,
    }
}

/// Removes the stale segments in `dir` and returns their paths. Best effort: a segment that cannot be inspected or
/// removed (another user's) is left alone.
pub fn remove_stale_segments_in(dir: &Path) -> Vec<PathBuf> {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return Vec::new();
    };
    let me = std::process::id();
    let mut removed = Vec::new();
    for entry in entries.filter_map(Result::ok) {
        let name = entry.file_name();
        let Some(pid) = owner_pid(&name.to_string_lossy()) else {
            continue;
        };
        if pid == me || process_exists(pid) {
            continue;
        }
        let path = entry.path();
        // Removed while the lock is held, so no other cleaner and no live owner can be in between.
        if let Some(_lock) = unlocked(&path) {
            if std::fs::remove_file(&path).is_ok() {
                removed.push(path);
            }
        }
    }
    removed
}

/// Removes the stale segments in `/dev/shm` (see the module documentation).
pub fn remove_stale_segments() -> Vec<PathBuf> {
    remove_stale_segments_in(Path::new(SHM_DIR))
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn only_our_names_are_parsed() {
        assert_eq!(owner_pid("gaitgap-1234-00ff"), Some(1234));
        assert_eq!(owner_pid("gaitgap-test-1234-00ff"), None);
        assert_eq!(owner_pid("gaitgap-1234-"), None);
        assert_eq!(owner_pid("gaitgap-1234-xyz"), None);
        assert_eq!(owner_pid("other-1234-00ff"), None);
    }

    /// A pid that no process has: above the kernel's maximum.
    fn dead_pid() -> u32 {
        let max: u32 = std::fs::read_to_string("/proc/sys/kernel/pid_max")
            .ok()
            .and_then(|t| t.trim().parse().ok())
            .unwrap_or(4_194_304);
        max + 1
    }

    #[test]
    fn a_dead_owners_unlocked_segment_goes_and_everything_else_stays() {
        let dir = std::env::temp_dir().join(format!("gaitgap-stale-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        let dead = dir.join(format!("gaitgap-{}-ab12", dead_pid()));
        let locked = dir.join(format!("gaitgap-{}-cd34", dead_pid()));
        let alive = dir.join(format!("gaitgap-{}-ef56", std::process::id()));
        let foreign = dir.join(format!("gaitgap-test-{}-0a", dead_pid()));
        for path in [&dead, &locked, &alive, &foreign] {
            std::fs::write(path, b"x").unwrap();
        }
        // A live owner in another PID namespace: its pid looks dead here, but it holds the lock.
        let holder = File::open(&locked).unwrap();
        holder.try_lock().unwrap();
        let removed = remove_stale_segments_in(&dir);
        assert_eq!(removed, vec![dead.clone()]);
        assert!(!dead.exists());
        assert!(locked.exists() && alive.exists() && foreign.exists());
        drop(holder);
        assert_eq!(remove_stale_segments_in(&dir), vec![locked]);
        let _ = std::fs::remove_dir_all(&dir);
    }
}
