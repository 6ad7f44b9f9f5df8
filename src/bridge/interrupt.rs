//! Ctrl-C and SIGTERM: a process-wide flag that every bridge wait checks, so an interrupted run unwinds
//! normally (sim stopped, segment unlinked, finished results kept) instead of dying mid-write.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::sync::OnceLock;

static FLAG: OnceLock<Arc<AtomicBool>> = OnceLock::new();

fn flag() -> &'static Arc<AtomicBool> {
    FLAG.get_or_init(|| Arc::new(AtomicBool::new(false)))
}

/// Routes SIGINT and SIGTERM to the flag. Call once, early, from a binary.
pub fn install() -> std::io::Result<()> {
    for signal in [signal_hook::consts::SIGINT, signal_hook::consts::SIGTERM] {
        signal_hook::flag::register(signal, Arc::clone(flag()))?;
    }
    Ok(())
}

/// Whether an interrupt arrived.
pub fn requested() -> bool {
    flag().load(Ordering::Relaxed)
}
