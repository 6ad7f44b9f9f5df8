//! Errors of the bridge: every way the segment or the sim process can fail, with what a user can do about it.

use std::path::PathBuf;

/// A bridge failure.
#[derive(Debug, thiserror::Error)]
pub enum BridgeError {
    /// The OS random source failed (needed for an unguessable segment name).
    #[error("cannot draw a random segment name: {0}")]
    Random(String),
    /// Creating, mapping or copying into the segment failed (see the wire crate's messages).
    #[error(transparent)]
    Wire(#[from] gaitgap_wire::WireError),
    /// The segment's owner lock could not be taken (it tells later runs that this one is alive).
    #[error("cannot lock the shared-memory segment {path}: {source}")]
    SegmentLock {
        /// The segment's file.
        path: PathBuf,
        /// OS error.
        source: std::io::Error,
    },
    /// The Python interpreter of the project environment is missing.
    #[error(
        "Python interpreter not found at {path}; run `./gaitgap setup` to create the project environment, or set \
         GAITGAP_PYTHON to a Python that has the gaitgap_bridge extension and mujoco installed"
    )]
    PythonNotFound {
        /// Where it was looked for.
        path: PathBuf,
    },
    /// Spawning the sim failed for another reason.
    #[error("cannot start the sim process `{program}`: {source}")]
    Spawn {
        /// Program path.
        program: PathBuf,
        /// OS error.
        source: std::io::Error,
    },
    /// The sim ended or reported an error before it was ready.
    #[error("the sim process failed during start-up ({status}): {detail}")]
    StartupFailed {
        /// Exit status, or "still running".
        status: String,
        /// The signal that ended it, if a signal did (killed from outside, or a crash): a fresh start may succeed,
        /// unlike an error the sim reported itself.
        signal: Option<i32>,
        /// The sim's own error text, or its stderr tail, with a hint.
        detail: String,
    },
    /// The sim process ended in the middle of a run.
    #[error(
        "the sim process died at control tick {tick} (sim time {sim_time_s:.3} s): {status}{detail}; results \
         finished before this point are kept"
    )]
    SimDied {
        /// Last tick that completed.
        tick: u64,
        /// Sim time of the last state [s].
        sim_time_s: f64,
        /// How it ended ("killed by signal 9 (SIGKILL)", "exit code 1", …).
        status: String,
        /// Error text or stderr tail, prefixed with ": " when present.
        detail: String,
    },
    /// The simulation produced a NaN, infinite or huge state (MuJoCo's "simulation is unstable").
    #[error(
        "the simulation diverged at control tick {tick} (sim time {sim_time_s:.3} s): {field} = {value:e} (NaN, \
         infinite or beyond ±1e10, what MuJoCo calls unstable); the model, its physical noise or the commands sent \
         are unstable at this time step"
    )]
    Diverged {
        /// Tick of the diverged state.
        tick: u64,
        /// Sim time of the last good state [s].
        sim_time_s: f64,
        /// The first bad value: `qpos[i]`, `qvel[i]` or `time`.
        field: String,
        /// Its value.
        value: f64,
    },
    /// The sim stopped answering.
    #[error("the sim process did not answer within {waited_s:.1} s while {what}; it was stopped")]
    Timeout {
        /// What was awaited.
        what: String,
        /// How long we waited [s].
        waited_s: f64,
    },
    /// The handshake was unreadable or inconsistent.
    #[error("invalid handshake from the sim: {0}")]
    Handshake(String),
    /// The user pressed Ctrl-C (or sent SIGTERM).
    #[error("interrupted")]
    Interrupted,
}
