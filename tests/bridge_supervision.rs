//! Supervision of the sim process: crashes, Ctrl-C, bad set-ups and corrupted headers end in clear errors,
//! with no child process and no shared-memory segment left behind.

mod common;

use std::os::unix::fs::PermissionsExt;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use gaitgap::bridge::process::{SimProcess, SimProgram};
use gaitgap::bridge::wire::{Capacity, Header, MappedSegment, PROTOCOL_VERSION};
use gaitgap::bridge::Segment;

fn start_long_stand() -> std::process::Child {
    Command::new(common::gaitgap_bin())
        .args(["stand", "--robot", "h1", "--seconds", "600"])
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("spawn gaitgap")
}

/// Waits until the run has a sim child and a segment; returns the sim pid.
/// Waits until `gaitgap_pid`'s sim is stepping (its state tick has advanced past the load), and returns its pid.
/// Polls the segment rather than sleeping: on a busy machine the load alone can take seconds.
fn wait_running(gaitgap_pid: u32) -> u32 {
    let mut sim = None;
    let stepping = common::wait_for(Duration::from_secs(120), || {
        sim = common::children_of(gaitgap_pid).first().copied();
        let Some(segment) = common::segments_of(gaitgap_pid).into_iter().next() else {
            return false;
        };
        let name = format!(
            "/{}",
            segment.file_name().unwrap_or_default().to_string_lossy()
        );
        sim.is_some()
            && MappedSegment::attach(&name).is_ok_and(|mapped| mapped.read_state_header().tick > 1)
    });
    assert!(
        stepping,
        "gaitgap did not start a stepping sim with a segment"
    );
    sim.expect("sim pid")
}

fn stderr_of(child: std::process::Child) -> (std::process::ExitStatus, String) {
    let output = child.wait_with_output().expect("wait");
    (
        output.status,
        String::from_utf8_lossy(&output.stderr).into_owned(),
    )
}

#[test]
fn segment_has_mode_0600_while_it_exists() {
    let mut child = start_long_stand();
    let pid = child.id();
    wait_running(pid);
    let segments = common::segments_of(pid);
    assert_eq!(segments.len(), 1);
    let mode = std::fs::metadata(&segments[0])
        .expect("segment")
        .permissions()
        .mode();
    assert_eq!(mode & 0o777, 0o600, "{}", segments[0].display());
    // SIGTERM, not SIGKILL: a SIGKILLed run cannot unlink its segment, and a test must leave /dev/shm as it found it.
    // SAFETY (test): signalling a process we started.
    assert_eq!(unsafe { libc::kill(pid as i32, libc::SIGTERM) }, 0);
    let status = child.wait().expect("reap");
    assert_eq!(status.code(), Some(143), "a SIGTERMed run exits 143");
    assert!(!segments[0].exists(), "segment left behind");
}

/// A hang guard, not a speed bound: the run notices a dead sim within one 20 ms wait slice on an idle machine,
/// but a busy one may take longer, and that must not fail the test.
const HANG_GUARD: Duration = Duration::from_secs(60);

#[test]
fn killing_the_sim_ends_the_run_with_a_clear_message() {
    let child = start_long_stand();
    let pid = child.id();
    let sim = wait_running(pid);
    let killed_at = Instant::now();
    // SAFETY (test): signalling a process we started.
    assert_eq!(unsafe { libc::kill(sim as i32, libc::SIGKILL) }, 0);
    let mut child = child;
    let exited = common::wait_for(HANG_GUARD, || child.try_wait().ok().flatten().is_some());
    assert!(
        exited,
        "gaitgap did not exit within {:?} after its sim was killed",
        killed_at.elapsed()
    );
    let (status, stderr) = stderr_of(child);
    assert!(!status.success());
    assert!(
        stderr.contains("sim process died") && stderr.contains("SIGKILL"),
        "{stderr}"
    );
    assert!(!common::alive(sim), "sim still exists");
    assert!(common::segments_of(pid).is_empty(), "segment left behind");
}

/// A sim that stops answering (SIGSTOP: alive, holding its segment, never stepping) is noticed after the 10 s
/// answer timeout, killed, and named; nothing is left behind.
#[test]
fn a_hung_sim_is_stopped_and_the_run_ends_with_a_clear_message() {
    let child = start_long_stand();
    let pid = child.id();
    let sim = wait_running(pid);
    // SAFETY (test): signalling a process we started.
    assert_eq!(unsafe { libc::kill(sim as i32, libc::SIGSTOP) }, 0);
    let stopped_at = Instant::now();
    let mut child = child;
    let exited = common::wait_for(HANG_GUARD, || child.try_wait().ok().flatten().is_some());
    if !exited {
        // Leave nothing behind on failure either: a stopped sim would outlive the test.
        // SAFETY (test): signalling processes we started.
        unsafe {
            libc::kill(sim as i32, libc::SIGKILL);
            libc::kill(pid as i32, libc::SIGKILL);
        }
    }
    assert!(
        exited,
        "gaitgap did not exit within {:?} after its sim hung",
        stopped_at.elapsed()
    );
    assert!(
        stopped_at.elapsed() >= Duration::from_secs(9),
        "a sim that is merely slow must get its 10 s: gaitgap gave up after {:?}",
        stopped_at.elapsed()
    );
    let (status, stderr) = stderr_of(child);
    assert!(!status.success());
    assert!(
        stderr.contains("did not answer within 10.0 s") && stderr.contains("it was stopped"),
        "{stderr}"
    );
    assert!(
        common::wait_for(Duration::from_secs(10), || !common::alive(sim)),
        "the hung sim still exists"
    );
    assert!(common::segments_of(pid).is_empty(), "segment left behind");
}

#[test]
fn ctrl_c_stops_the_sim_and_removes_the_segment() {
    let child = start_long_stand();
    let pid = child.id();
    let sim = wait_running(pid);
    // SAFETY (test): signalling a process we started.
    assert_eq!(unsafe { libc::kill(pid as i32, libc::SIGINT) }, 0);
    let (status, stderr) = stderr_of(child);
    assert_eq!(status.code(), Some(130), "{stderr}");
    assert!(stderr.contains("interrupted"), "{stderr}");
    assert!(
        common::wait_for(HANG_GUARD, || !common::alive(sim)),
        "sim left running"
    );
    assert!(common::segments_of(pid).is_empty(), "segment left behind");
}

fn run_stand(extra_env: &[(&str, &str)], args: &[&str]) -> (bool, String) {
    let output = Command::new(common::gaitgap_bin())
        .args(["stand", "--seconds", "0.1"])
        .args(args)
        .envs(extra_env.iter().copied())
        .output()
        .expect("run gaitgap");
    (
        output.status.success(),
        String::from_utf8_lossy(&output.stderr).into_owned(),
    )
}

#[test]
fn missing_python_is_a_clear_error() {
    let (ok, stderr) = run_stand(
        &[("GAITGAP_PYTHON", "/nonexistent/python")],
        &["--robot", "h1"],
    );
    assert!(!ok);
    assert!(
        stderr.contains("Python interpreter not found at /nonexistent/python"),
        "{stderr}"
    );
    assert!(stderr.contains("./gaitgap setup"), "{stderr}");
}

#[test]
fn python_without_the_extension_is_a_clear_error() {
    // The system interpreter has neither mujoco nor gaitgap_bridge.
    let system_python = ["/usr/bin/python3", "/usr/local/bin/python3"]
        .into_iter()
        .find(|p| std::path::Path::new(p).exists())
        .expect("a system python3");
    let (ok, stderr) = run_stand(&[("GAITGAP_PYTHON", system_python)], &["--robot", "go2"]);
    assert!(!ok);
    assert!(
        stderr.contains("during start-up") && stderr.contains("No module named"),
        "{stderr}"
    );
    assert!(stderr.contains("./gaitgap setup"), "{stderr}");
}

#[test]
fn bad_scene_and_bad_robot_are_clear_errors() {
    let (ok, stderr) = run_stand(&[], &["--robot", "h1", "--scene", "nowhere"]);
    assert!(
        !ok && stderr.contains("scene not found") && stderr.contains("nowhere"),
        "{stderr}"
    );
    let (ok, stderr) = run_stand(&[], &["--robot", "spot"]);
    assert!(
        !ok && stderr.contains("unknown robot `spot`") && stderr.contains("(robots: go2, h1)"),
        "{stderr}"
    );
    let broken = std::env::temp_dir().join(format!("gaitgap-broken-{}.xml", std::process::id()));
    std::fs::write(&broken, "<mujoco><worldbody><geom type='plane' size='1 1'").expect("write");
    let (ok, stderr) = run_stand(
        &[],
        &["--robot", "h1", "--scene", broken.to_str().expect("utf8")],
    );
    let _ = std::fs::remove_file(&broken);
    assert!(
        !ok && stderr.contains("during start-up")
            && stderr.contains(broken.to_str().expect("utf8")),
        "{stderr}"
    );
}

/// Starts the sim on a segment whose header was corrupted at `offset` and returns its stderr.
fn sim_refusal(offset: usize, bytes: &[u8]) -> (Option<i32>, String) {
    let paths = common::paths();
    let mut segment = Segment::create(Capacity::default()).expect("segment");
    segment.overwrite_prefix_for_test(offset, bytes);
    let program = SimProgram {
        python: paths.python.clone(),
        package_dir: paths.sim_package_dir(),
        env: Vec::new(),
        echo_stderr: false,
    };
    let mut process = SimProcess::spawn(&program, segment.name()).expect("spawn");
    let status = process
        .wait_exit(Duration::from_secs(30))
        .expect("sim exits");
    (status.code(), process.stderr_tail())
}

#[test]
fn corrupted_headers_are_refused_with_a_clear_message() {
    let (code, stderr) = sim_refusal(0, b"BADMAGIC");
    assert_eq!(code, Some(3));
    assert!(stderr.contains("not a gaitgap segment"), "{stderr}");

    let (code, stderr) = sim_refusal(8, &(PROTOCOL_VERSION + 6).to_le_bytes());
    assert_eq!(code, Some(3));
    let both = format!("version {}", PROTOCOL_VERSION + 6);
    assert!(
        stderr.contains(&both) && stderr.contains(&format!("version {PROTOCOL_VERSION}")),
        "{stderr}"
    );

    // total_size field (offset 16) claims more than is mapped.
    let header = Header::new(Capacity::default());
    let (code, stderr) = sim_refusal(16, &(header.total_size * 2).to_le_bytes());
    assert_eq!(code, Some(3));
    assert!(stderr.contains("size mismatch"), "{stderr}");
}
