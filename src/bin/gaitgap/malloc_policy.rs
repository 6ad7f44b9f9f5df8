//! glibc malloc's parameters, set at start for the kind of work the command does.
//!
//! glibc serves a block above its mmap threshold (128 KiB at start) from a mapping of its own, returned to the OS
//! when it is freed; but each such free raises the threshold to the freed size (up to 32 MiB), so from then on
//! blocks of that size come from the arenas and stay resident after they are freed.
//!
//! - **Streams** (every command but `train`): every episode's MCAP writer allocates and frees zstd workspaces of
//!   about 0.8 MiB a chunk, on a thread of its own, so a long logged run's resident memory crept up with the
//!   episodes while its live heap stayed flat (README, "Long runs"). A pinned threshold keeps such blocks in their
//!   own mappings.
//! - **Tensors** (`train`): candle allocates every intermediate of a training step afresh (activations of 1–5 MB
//!   at the default batch) and frees it after the backward pass. Under the streams policy each of them was a fresh
//!   mapping whose pages the kernel faulted in and zeroed: 38 % of a training run's samples in a perf profile, and
//!   half its wall time. Training keeps its freed blocks in the arenas instead: the working set of one step is the
//!   same at every step, so the retained memory is bounded by it.
//!
//! `MALLOC_MMAP_THRESHOLD_`, `MALLOC_TRIM_THRESHOLD_` or `GLIBC_TUNABLES` in the environment leave glibc's own
//! choice alone.

/// How a command uses the heap.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MallocPolicy {
    /// Long runs with per-episode buffers of about 1 MiB: large blocks go back to the OS when freed.
    Streams,
    /// A fixed working set of large tensors, reallocated at every step: freed blocks stay in the arenas.
    Tensors,
}

/// The streams policy's mmap threshold [bytes]: above the 224×224 camera frames (150–200 kB, which stay in the
/// arenas), below the zstd workspace.
pub const STREAMS_MMAP_THRESHOLD_BYTES: i32 = 512 * 1024;

/// The tensors policy's mmap threshold [bytes]: glibc's largest on 64-bit, above every tensor of a training step.
pub const TENSORS_MMAP_THRESHOLD_BYTES: i32 = 32 * 1024 * 1024;

/// The tensors policy's trim threshold [bytes]: free memory at the top of a heap is kept up to this much, so a
/// step's tensors do not fault their pages in again at the next step.
pub const TENSORS_TRIM_THRESHOLD_BYTES: i32 = 512 * 1024 * 1024;

/// Sets malloc's parameters for `policy` unless the environment sets them itself; a no-op off glibc.
pub fn apply(policy: MallocPolicy) {
    if [
        "MALLOC_MMAP_THRESHOLD_",
        "MALLOC_TRIM_THRESHOLD_",
        "GLIBC_TUNABLES",
    ]
    .iter()
    .any(|name| std::env::var_os(name).is_some())
    {
        return;
    }
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    // SAFETY: mallopt(3) takes two integers; called in main after argument parsing, before any other thread
    // exists.
    unsafe {
        match policy {
            MallocPolicy::Streams => {
                libc::mallopt(libc::M_MMAP_THRESHOLD, STREAMS_MMAP_THRESHOLD_BYTES);
            }
            MallocPolicy::Tensors => {
                libc::mallopt(libc::M_MMAP_THRESHOLD, TENSORS_MMAP_THRESHOLD_BYTES);
                libc::mallopt(libc::M_TRIM_THRESHOLD, TENSORS_TRIM_THRESHOLD_BYTES);
            }
        }
    }
    #[cfg(not(all(target_os = "linux", target_env = "gnu")))]
    let _ = policy;
}
