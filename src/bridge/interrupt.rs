//! Ctrl-C and SIGTERM: a process-wide flag that every bridge wait checks, so an interrupted run unwinds
//! normally (sim stopped, segment unlinked, finished results kept) instead of dying mid-write.
//!
//! The signal is remembered too, so the process can end with the shell's code for it (130 for SIGINT, 143 for
//! SIGTERM): a scheduler that stopped a run must not record it as a success. A second signal while the first is
//! being handled ends the process at once with the same code (a user pressing Ctrl-C twice means it); the sims then
//! die with it (`PR_SET_PDEATHSIG`) and the segment left behind is removed by the next run.

use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::Arc;
use std::sync::OnceLock;

static FLAG: OnceLock<Arc<AtomicBool>> = OnceLock::new();
static SIGNAL: OnceLock<Arc<AtomicUsize>> = OnceLock::new();

fn flag() -> &'static Arc<AtomicBool> {
    FLAG.get_or_init(|| Arc::new(AtomicBool::new(false)))
}

fn signal_number() -> &'static Arc<AtomicUsize> {
    SIGNAL.get_or_init(|| Arc::new(AtomicUsize::new(0)))
}

/// Routes SIGINT and SIGTERM to the flag. Call once, early, from a binary.
pub fn install() -> std::io::Result<()> {
    for signal in [signal_hook::consts::SIGINT, signal_hook::consts::SIGTERM] {
        // Registered first, so it sees the flag as the previous signal left it: only a second signal exits here.
        signal_hook::flag::register_conditional_shutdown(signal, 128 + signal, Arc::clone(flag()))?;
        signal_hook::flag::register_usize(signal, Arc::clone(signal_number()), signal as usize)?;
        signal_hook::flag::register(signal, Arc::clone(flag()))?;
    }
    Ok(())
}

/// Whether an interrupt arrived.
pub fn requested() -> bool {
    flag().load(Ordering::Relaxed)
}

/// The signal that interrupted the process (SIGINT or SIGTERM), if one did.
pub fn signal() -> Option<i32> {
    match signal_number().load(Ordering::Relaxed) {
        0 => None,
        n => i32::try_from(n).ok(),
    }
}

/// The exit code a shell reports for a process ended by the interrupting signal (128 + its number), if one came.
pub fn exit_code() -> Option<i32> {
    signal().map(|signal| 128 + signal)
}

/// `SIGINT (Ctrl-C)` or `SIGTERM`, for messages.
pub fn describe(signal: i32) -> String {
    match signal {
        signal_hook::consts::SIGINT => "SIGINT (Ctrl-C)".to_string(),
        signal_hook::consts::SIGTERM => "SIGTERM".to_string(),
        other => format!("signal {other}"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exit_codes_are_the_shells() {
        assert_eq!(128 + signal_hook::consts::SIGINT, 130);
        assert_eq!(128 + signal_hook::consts::SIGTERM, 143);
        assert_eq!(describe(signal_hook::consts::SIGTERM), "SIGTERM");
    }
}
