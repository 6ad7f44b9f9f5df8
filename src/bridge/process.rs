//! Supervision of the sim process: spawn it with the segment name, keep the tail of its stderr for error
//! messages, notice when it dies, and never leave it behind.
//!
//! The child gets its own process group (so a terminal Ctrl-C reaches only us, and we stop it in order) and
//! `PR_SET_PDEATHSIG = SIGKILL` (so it dies with the thread that spawned it even if we are SIGKILLed).

use std::collections::VecDeque;
use std::io::Read;
use std::os::unix::process::{CommandExt, ExitStatusExt};
use std::path::PathBuf;
use std::process::{Child, ExitStatus, Stdio};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use super::error::BridgeError;

/// Bytes of the sim's stderr kept for error messages.
const STDERR_TAIL_BYTES: usize = 16 * 1024;

/// How to start the sim.
#[derive(Clone, Debug)]
pub struct SimProgram {
    /// Python interpreter of the project environment.
    pub python: PathBuf,
    /// Folder holding the `gaitgap_sim` package (prepended to `PYTHONPATH`).
    pub package_dir: PathBuf,
    /// Extra environment variables for the sim.
    pub env: Vec<(String, String)>,
    /// Forward the sim's stderr to ours as it arrives (for debugging) in addition to keeping its tail.
    pub echo_stderr: bool,
}

/// A running sim process.
#[derive(Debug)]
pub struct SimProcess {
    child: Child,
    stderr_tail: Arc<Mutex<VecDeque<u8>>>,
    stderr_reader: Option<JoinHandle<()>>,
    exit: Option<ExitStatus>,
}

/// Describes how a process ended, for messages.
pub fn describe_exit(status: ExitStatus) -> String {
    if let Some(code) = status.code() {
        return format!("exit code {code}");
    }
    match status.signal() {
        Some(signal) => {
            let name = match signal {
                libc::SIGKILL => " (SIGKILL)",
                libc::SIGSEGV => " (SIGSEGV, a crash in native code)",
                libc::SIGABRT => " (SIGABRT)",
                libc::SIGTERM => " (SIGTERM)",
                libc::SIGBUS => " (SIGBUS)",
                _ => "",
            };
            format!("killed by signal {signal}{name}")
        }
        None => "ended".to_string(),
    }
}

impl SimProcess {
    /// Starts `python -m gaitgap_sim <segment> <our pid>`.
    pub fn spawn(program: &SimProgram, segment_name: &str) -> Result<SimProcess, BridgeError> {
        if !program.python.exists() {
            return Err(BridgeError::PythonNotFound {
                path: program.python.clone(),
            });
        }
        let mut python_path = program.package_dir.as_os_str().to_owned();
        if let Some(existing) = std::env::var_os("PYTHONPATH") {
            python_path.push(":");
            python_path.push(existing);
        }
        let mut command = std::process::Command::new(&program.python);
        command
            .args([
                "-u",
                "-m",
                "gaitgap_sim",
                segment_name,
                &std::process::id().to_string(),
            ])
            .env("PYTHONPATH", python_path)
            .envs(program.env.iter().map(|(k, v)| (k.as_str(), v.as_str())))
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .stderr(Stdio::piped());
        // SAFETY: only async-signal-safe calls between fork and exec.
        unsafe {
            command.pre_exec(|| {
                libc::setpgid(0, 0);
                if libc::prctl(libc::PR_SET_PDEATHSIG, libc::SIGKILL) != 0 {
                    return Err(std::io::Error::last_os_error());
                }
                Ok(())
            });
        }
        let mut child = command.spawn().map_err(|source| match source.kind() {
            std::io::ErrorKind::NotFound => BridgeError::PythonNotFound {
                path: program.python.clone(),
            },
            _ => BridgeError::Spawn {
                program: program.python.clone(),
                source,
            },
        })?;
        let stderr_tail = Arc::new(Mutex::new(VecDeque::with_capacity(STDERR_TAIL_BYTES)));
        let stderr_reader = child.stderr.take().map(|mut stderr| {
            let tail = Arc::clone(&stderr_tail);
            let echo = program.echo_stderr;
            std::thread::spawn(move || {
                let mut buf = [0u8; 4096];
                while let Ok(n) = stderr.read(&mut buf) {
                    if n == 0 {
                        break;
                    }
                    if echo {
                        use std::io::Write;
                        let _ = std::io::stderr().write_all(&buf[..n]);
                    }
                    if let Ok(mut tail) = tail.lock() {
                        tail.extend(&buf[..n]);
                        let excess = tail.len().saturating_sub(STDERR_TAIL_BYTES);
                        tail.drain(..excess);
                    }
                }
            })
        });
        Ok(SimProcess {
            child,
            stderr_tail,
            stderr_reader,
            exit: None,
        })
    }

    /// Process id of the sim.
    pub fn pid(&self) -> u32 {
        self.child.id()
    }

    /// The exit status if the sim has ended (non-blocking).
    pub fn poll_exit(&mut self) -> Option<ExitStatus> {
        if self.exit.is_none() {
            self.exit = self.child.try_wait().ok().flatten();
        }
        self.exit
    }

    /// Waits up to `timeout` for the sim to end by itself.
    pub fn wait_exit(&mut self, timeout: Duration) -> Option<ExitStatus> {
        let deadline = Instant::now() + timeout;
        loop {
            if let Some(status) = self.poll_exit() {
                return Some(status);
            }
            if Instant::now() >= deadline {
                return None;
            }
            std::thread::sleep(Duration::from_millis(2));
        }
    }

    /// The last lines of the sim's stderr (waits briefly for the pipe to drain once the sim has ended).
    pub fn stderr_tail(&mut self) -> String {
        if self.exit.is_some() {
            if let Some(reader) = self.stderr_reader.take() {
                let _ = reader.join();
            }
        }
        let bytes: Vec<u8> = match self.stderr_tail.lock() {
            Ok(tail) => tail.iter().copied().collect(),
            Err(_) => Vec::new(),
        };
        String::from_utf8_lossy(&bytes).trim().to_string()
    }

    /// Kills and reaps the sim (idempotent).
    pub fn kill(&mut self) {
        if self.poll_exit().is_none() {
            let _ = self.child.kill();
            self.exit = self.child.wait().ok();
        }
    }
}

/// Sends `signal` to the process `pid` (a child this process started: a wrapper passing a SIGTERM on to the run it
/// watches, so the run unwinds as it would if the scheduler had signalled it directly).
pub fn send_signal(pid: u32, signal: i32) -> std::io::Result<()> {
    let pid =
        i32::try_from(pid).map_err(|_| std::io::Error::from(std::io::ErrorKind::InvalidInput))?;
    // SAFETY: kill(2) takes plain integers and touches no memory of this process.
    if unsafe { libc::kill(pid, signal) } == 0 {
        Ok(())
    } else {
        Err(std::io::Error::last_os_error())
    }
}

impl Drop for SimProcess {
    fn drop(&mut self) {
        self.kill();
        if let Some(reader) = self.stderr_reader.take() {
            let _ = reader.join();
        }
    }
}
