//! Faults of a policy server are never a silent STOP: a refused connection refuses the run before it starts,
//! naming the URL; a timeout, an HTTP error, a body that is not JSON, a body past the size cap and an unknown action
//! code each end that episode as a `policy` error after the retries, with a message naming the URL and what came
//! back, and the other episodes finish. A fault that a retry clears costs nothing. The faulty server is a scripted
//! loopback HTTP server in this file (the client under test is the real one); the sim is real.

mod common;

use std::io::{BufRead, BufReader, Read, Write};
use std::net::{TcpListener, TcpStream};
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};
use std::time::Duration;

use gaitgap::campaign::CampaignError;
use gaitgap::control::ExecutionMode;
use gaitgap::episode::{FailureKind, TerminationReason};
use gaitgap::eval::{evaluate, EvalConfig};
use gaitgap::policy::remote::{RemoteConfig, RemoteProtocol, ServerPool};
use gaitgap::policy::PolicyKind;
use gaitgap::robot::{CameraConfig, CameraPreset};

/// One scripted answer.
#[derive(Clone, Debug)]
enum Answer {
    /// HTTP status and body.
    Reply(u16, &'static str),
    /// Read the request, then say nothing for this long.
    Hang(Duration),
}

/// A loopback server answering POSTs from a script (then `{"action": []}`, STOP, for ever); GETs (the client's
/// reachability check) get 405. Counts the POSTs.
struct ScriptedServer {
    url: String,
    posts: Arc<Mutex<Vec<String>>>,
}

fn read_request(stream: &mut TcpStream) -> Option<(String, Vec<u8>)> {
    let mut reader = BufReader::new(stream.try_clone().ok()?);
    let mut request_line = String::new();
    reader.read_line(&mut request_line).ok()?;
    let mut length = 0usize;
    loop {
        let mut line = String::new();
        reader.read_line(&mut line).ok()?;
        if line == "\r\n" || line.is_empty() {
            break;
        }
        if let Some((k, v)) = line.split_once(':') {
            if k.eq_ignore_ascii_case("content-length") {
                length = v.trim().parse().ok()?;
            }
        }
    }
    let mut body = vec![0u8; length];
    reader.read_exact(&mut body).ok()?;
    Some((request_line, body))
}

fn respond(stream: &mut TcpStream, status: u16, body: &str) {
    let text = format!(
        "HTTP/1.1 {status} X\r\nContent-Type: application/json\r\nContent-Length: {}\r\nConnection: close\r\n\r\n{body}",
        body.len()
    );
    let _ = stream.write_all(text.as_bytes());
}

impl ScriptedServer {
    fn start(script: Vec<Answer>) -> ScriptedServer {
        let listener = TcpListener::bind("127.0.0.1:0").expect("bind");
        let url = format!("http://{}", listener.local_addr().expect("addr"));
        let posts = Arc::new(Mutex::new(Vec::new()));
        let seen = Arc::clone(&posts);
        let script = Arc::new(Mutex::new(script.into_iter()));
        std::thread::spawn(move || {
            for stream in listener.incoming() {
                let Ok(mut stream) = stream else { break };
                let (seen, script) = (Arc::clone(&seen), Arc::clone(&script));
                // One thread per connection: a hanging answer must not hold up the next request.
                std::thread::spawn(move || {
                    let Some((line, body)) = read_request(&mut stream) else {
                        return;
                    };
                    if line.starts_with("GET") {
                        respond(&mut stream, 405, "use POST");
                        return;
                    }
                    // The script advances in arrival order, under the same lock as the count.
                    let answer = match seen.lock() {
                        Ok(mut posts) => {
                            posts.push(String::from_utf8_lossy(&body).into_owned());
                            script.lock().ok().and_then(|mut s| s.next())
                        }
                        Err(_) => None,
                    };
                    match answer {
                        Some(Answer::Reply(status, body)) => respond(&mut stream, status, body),
                        // Hold the connection open without answering, then drop it.
                        Some(Answer::Hang(time)) => std::thread::sleep(time),
                        None => respond(&mut stream, 200, r#"{"action": []}"#),
                    }
                });
            }
        });
        ScriptedServer { url, posts }
    }

    fn posts(&self) -> usize {
        self.posts.lock().map_or(0, |p| p.len())
    }
}

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("gaitgap-faults-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

fn config(url: &str, out: &Path, timeout_s: f64) -> EvalConfig {
    let servers = ServerPool::new(RemoteConfig {
        camera: CameraConfig::preset(CameraPreset::R2rCe),
        timeout_s,
        retries: 2,
        backoff_s: 0.05,
        ..RemoteConfig::new(vec![url.to_string()], RemoteProtocol::Streamvln)
    })
    .expect("pool");
    EvalConfig {
        policy: PolicyKind::Remote,
        servers: Some(servers),
        limit: Some(2),
        max_actions: 10,
        ..EvalConfig::new(
            "go2",
            ExecutionMode::Flash,
            common::demo_episodes(),
            out.to_path_buf(),
        )
    }
}

/// The first episode meets `fault` on all three attempts; the second is answered STOP.
fn first_episode_fails(name: &str, fault: Answer, timeout_s: f64, expect: &[&str]) {
    let server = ScriptedServer::start(vec![fault.clone(), fault.clone(), fault]);
    let out = scratch(name);
    let summary = evaluate(
        &common::paths(),
        &config(&server.url, &out, timeout_s),
        &mut |_| {},
    )
    .unwrap_or_else(|e| panic!("{name}: {e}"));
    assert_eq!(summary.errors.total, 1, "{name}");
    let records = common::job_records(&out);
    let failure = records[0]
        .episode
        .failure()
        .unwrap_or_else(|| panic!("{name}: episode 1 did not fail"));
    assert_eq!(failure.kind, FailureKind::Policy, "{name}: {failure:?}");
    let message = &failure.message;
    assert!(
        message.contains(&format!("{}/eval_vln", server.url)),
        "{name}: {message}"
    );
    assert!(message.contains("failed 3 time(s)"), "{name}: {message}");
    for needle in expect {
        assert!(
            message.contains(needle),
            "{name}: `{needle}` not in: {message}"
        );
    }
    // Not retried as a sim failure: the retries are the client's, against the server.
    assert_eq!(records[0].attempts, 1);
    assert_eq!(
        records[1].episode.termination(),
        TerminationReason::Stop,
        "{name}: the run goes on"
    );
    assert_eq!(records[1].episode.actions, 1);
    assert_eq!(
        server.posts(),
        4,
        "{name}: 3 attempts, then episode 2's one request"
    );
}

#[test]
fn an_http_error_ends_the_episode_as_a_policy_error_naming_url_and_body() {
    first_episode_fails(
        "http500",
        Answer::Reply(500, "boom: CUDA out of memory"),
        5.0,
        &["HTTP 500", "CUDA out of memory"],
    );
}

#[test]
fn a_body_that_is_not_json_is_shown_by_its_first_200_bytes() {
    let body: &'static str =
        Box::leak(format!("<html>{}</html>", "x".repeat(400)).into_boxed_str());
    first_episode_fails(
        "notjson",
        Answer::Reply(200, body),
        5.0,
        &["not JSON", "<html>xxx", "…"],
    );
}

#[test]
fn a_huge_reply_is_a_policy_error_naming_the_url_and_the_cap() {
    // 2 MiB of JSON-looking text: refused by its announced length, never read into memory.
    let body: &'static str = Box::leak(format!("[{}1]", "1,".repeat(1 << 20)).into_boxed_str());
    first_episode_fails(
        "huge",
        Answer::Reply(200, body),
        5.0,
        &["larger than the 1048576 bytes", "2097155 bytes announced"],
    );
}

#[test]
fn an_unknown_action_code_is_named() {
    first_episode_fails(
        "code",
        Answer::Reply(200, r#"{"action": [1, 9]}"#),
        5.0,
        &["action code 9", "[1, 9]"],
    );
}

#[test]
fn a_timeout_is_a_policy_error_after_the_retries() {
    first_episode_fails(
        "timeout",
        Answer::Hang(Duration::from_millis(1500)),
        0.4,
        &["did not answer within 0.4 s"],
    );
}

#[test]
fn a_fault_that_a_retry_clears_costs_nothing() {
    let server = ScriptedServer::start(vec![
        Answer::Reply(503, "busy"),
        Answer::Reply(200, r#"{"action": [2, 0]}"#),
    ]);
    let out = scratch("retry");
    let summary = evaluate(
        &common::paths(),
        &config(&server.url, &out, 5.0),
        &mut |_| {},
    )
    .expect("evaluate");
    assert_eq!(summary.errors.total, 0);
    let records = common::job_records(&out);
    assert_eq!(
        records[0].episode.actions, 2,
        "TURN_LEFT then the chunk's STOP"
    );
    assert_eq!(records[0].episode.termination(), TerminationReason::Stop);
    let posts = server.posts.lock().expect("posts").clone();
    assert_eq!(posts.len(), 3);
    // The retry resends the same request: reset true both times; episode 2 starts with its own reset.
    assert!(posts[0].contains(r#""reset":true"#) && posts[1].contains(r#""reset":true"#));
    assert!(posts[2].contains(r#""reset":true"#));
}

/// A loopback URL nothing listens on: a port the OS just handed out, released again.
fn unanswered_url() -> String {
    let port = TcpListener::bind("127.0.0.1:0")
        .expect("bind")
        .local_addr()
        .expect("addr")
        .port();
    format!("http://127.0.0.1:{port}")
}

#[test]
fn a_refused_connection_refuses_the_run_before_it_starts_naming_the_url() {
    let url = unanswered_url();
    let out = scratch("refused");
    let error = evaluate(&common::paths(), &config(&url, &out, 5.0), &mut |_| {})
        .expect_err("a run against no server must not start");
    assert!(matches!(error, CampaignError::PolicyServer(_)), "{error:?}");
    let message = error.to_string();
    assert!(
        message.contains(&format!("{url}/eval_vln")) && message.contains("not reachable"),
        "{message}"
    );
    assert!(!out.join("episodes.jsonl").exists(), "nothing ran");
}

#[test]
fn the_cli_refuses_a_missing_server_and_more_workers_than_servers() {
    let url = unanswered_url();
    let out = scratch("cli");
    let run = |extra: &[&str]| {
        let output = std::process::Command::new(common::gaitgap_bin())
            .args([
                "eval",
                "--robot",
                "go2",
                "--exec",
                "flash",
                "--limit",
                "1",
                "--episodes",
            ])
            .arg(common::demo_episodes())
            .arg("--out")
            .arg(&out)
            .args(extra)
            .output()
            .expect("gaitgap eval");
        assert!(!output.status.success());
        String::from_utf8_lossy(&output.stderr).into_owned()
    };
    let stderr = run(&["--policy", &url]);
    assert!(
        stderr.contains(&format!("{url}/eval_vln")) && stderr.contains("not reachable"),
        "{stderr}"
    );
    let stderr = run(&["--policy", &url, "--workers", "2"]);
    assert!(
        stderr.contains("2 workers need 2 policy servers"),
        "{stderr}"
    );
    let stderr = run(&["--policy", "oracle", "--policy", &url]);
    assert!(stderr.contains("mixes built-in names and URLs"), "{stderr}");
}
