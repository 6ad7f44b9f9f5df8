//! glibc malloc's mmap threshold, pinned at start.
//!
//! glibc serves a block above its mmap threshold (128 KiB at start) from a mapping of its own, returned to the OS
//! when it is freed; but each such free raises the threshold to the freed size (up to 32 MiB), so from then on
//! blocks of that size come from the arenas and stay resident after they are freed. Every episode's MCAP writer
//! allocates and frees zstd workspaces of about 0.8 MiB a chunk, on a thread of its own, so a long logged run's
//! resident memory crept up with the episodes while its live heap stayed flat (README, "Long runs"). A pinned
//! threshold keeps such blocks in their own mappings. `MALLOC_MMAP_THRESHOLD_` or `GLIBC_TUNABLES` in the
//! environment leave glibc's own choice alone.

/// The pinned threshold [bytes]: above the 224×224 camera frames (150–200 kB, which stay in the arenas), below the
/// zstd workspace.
pub const MMAP_THRESHOLD_BYTES: i32 = 512 * 1024;

/// Pins the mmap threshold unless the environment sets malloc's parameters itself; a no-op off glibc.
pub fn pin_mmap_threshold() {
    if std::env::var_os("MALLOC_MMAP_THRESHOLD_").is_some()
        || std::env::var_os("GLIBC_TUNABLES").is_some()
    {
        return;
    }
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    // SAFETY: mallopt(3) takes two integers; called first thing in main, before any other thread exists.
    unsafe {
        libc::mallopt(libc::M_MMAP_THRESHOLD, MMAP_THRESHOLD_BYTES);
    }
}
