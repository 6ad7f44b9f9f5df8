//! Remote policies end to end: the Python kit's servers of both protocols on loopback drive the H1 and the Go2
//! through the real sim. Checked from what each server received (its `--dump`) against what the episode logged:
//! one `reset: true` per episode, on its first request only; JPEGs of the configured size that decode to the
//! logged frame; depth PNGs that decode to the rendered metres within 1e-4 m; chunk and STOP semantics; T/Act in
//! results.json. And the oracle's flash plan replayed over HTTP succeeds exactly where the oracle does.

mod common;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use gaitgap::campaign::JobRecord;
use gaitgap::control::ExecutionMode;
use gaitgap::episode::TerminationReason;
use gaitgap::eval::{evaluate, EvalConfig};
use gaitgap::log::config::ImageEncoding;
use gaitgap::log::ros2::decode_image;
use gaitgap::math::wrap_angle;
use gaitgap::policy::remote::{RemoteConfig, RemoteProtocol, ServerPool};
use gaitgap::policy::PolicyKind;
use gaitgap::recorder::RecordConfig;
use gaitgap::robot::{CameraConfig, CameraPreset};
use mcap::read::{MessageStream, Options};
use prost::Message as _;

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("gaitgap-remote-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("scratch dir");
    dir
}

/// `limit` episodes of `robot` in `mode` into `out`, driven by the server at `url` speaking `protocol` and seeing
/// `camera`.
fn remote_eval(
    (robot, mode, out): (&str, ExecutionMode, &Path),
    (url, protocol, camera): (&str, RemoteProtocol, CameraConfig),
    limit: usize,
    record: Option<RecordConfig>,
) -> EvalConfig {
    let servers = ServerPool::new(RemoteConfig {
        camera,
        ..RemoteConfig::new(vec![url.to_string()], protocol)
    })
    .expect("server pool");
    EvalConfig {
        policy: PolicyKind::Remote,
        servers: Some(servers),
        limit: Some(limit),
        max_actions: 40,
        record,
        ..EvalConfig::new(robot, mode, common::demo_episodes(), out.to_path_buf())
    }
}

/// What a server received, in order: (request JSON, reply JSON, request stem).
fn dumped(dir: &Path) -> Vec<(serde_json::Value, serde_json::Value, PathBuf)> {
    let mut stems: Vec<PathBuf> = std::fs::read_dir(dir)
        .expect("dump dir")
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "json"))
        .collect();
    stems.sort();
    stems
        .into_iter()
        .map(|p| {
            let v: serde_json::Value =
                serde_json::from_str(&std::fs::read_to_string(&p).expect("dump")).expect("json");
            (
                v["request"].clone(),
                v["reply"].clone(),
                p.with_extension(""),
            )
        })
        .collect()
}

/// The camera frames of an episode log, in order: (RGB, depth [m]).
fn logged_frames(path: &Path) -> Vec<(Vec<u8>, Vec<f32>)> {
    let bytes = std::fs::read(path).expect("log");
    let mut rgb = Vec::new();
    let mut depth = Vec::new();
    for message in
        MessageStream::new_with_options(&bytes, Options::ValidateChunkCrcs.into()).expect("stream")
    {
        let message = message.expect("message");
        match message.channel.topic.as_str() {
            "/camera/rgb" => {
                let image =
                    foxglove::messages::RawImage::decode(&message.data[..]).expect("RawImage");
                rgb.push(image.data.to_vec());
            }
            "/camera/depth" => {
                let image = decode_image(&message.data).expect("depth image");
                depth.push(
                    image
                        .data
                        .chunks_exact(4)
                        .map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]]))
                        .collect(),
                );
            }
            _ => {}
        }
    }
    assert_eq!(rgb.len(), depth.len(), "{}", path.display());
    rgb.into_iter().zip(depth).collect()
}

fn decode_jpeg(path: &Path) -> (u16, u16, Vec<u8>) {
    let bytes = std::fs::read(path).expect("jpeg");
    let mut decoder = jpeg_decoder::Decoder::new(&bytes[..]);
    let pixels = decoder.decode().expect("a JPEG the decoder reads");
    let info = decoder.info().expect("jpeg info");
    (info.width, info.height, pixels)
}

fn decode_depth_png(path: &Path) -> (u32, u32, Vec<f32>) {
    let bytes = std::fs::read(path).expect("png");
    let mut reader = png::Decoder::new(&bytes[..])
        .read_info()
        .expect("png header");
    let mut buf = vec![0u8; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf).expect("png frame");
    assert_eq!(info.bit_depth, png::BitDepth::Sixteen);
    assert_eq!(info.color_type, png::ColorType::Grayscale);
    let metres = buf[..info.buffer_size()]
        .chunks_exact(2)
        .map(|b| f32::from(u16::from_be_bytes([b[0], b[1]])) / 10_000.0)
        .collect();
    (info.width, info.height, metres)
}

/// Plans per instruction: the first exercises a full chunk, a STOP inside a chunk (cut by the server) and the
/// `[0]` after it; the second a chunk that begins with STOP (`[]` on the wire).
fn write_plans(dir: &Path, instructions: &[String]) -> (PathBuf, Vec<Vec<u8>>) {
    let plans = [vec![1u8, 2, 3, 1, 1, 0, 2], vec![2u8, 1, 3, 1, 0, 1]];
    let map: BTreeMap<&str, &Vec<u8>> = instructions
        .iter()
        .map(String::as_str)
        .zip(plans.iter())
        .collect();
    let path = dir.join("plans.json");
    std::fs::write(&path, serde_json::to_string(&map).expect("plans")).expect("write plans");
    (path, plans.to_vec())
}

fn instructions(n: usize) -> Vec<String> {
    gaitgap::episodes::load(common::demo_episodes())
        .expect("episodes")
        .episodes
        .iter()
        .take(n)
        .map(|e| e.instruction_text().to_string())
        .collect()
}

fn check_protocol_on(robot: &str, protocol: RemoteProtocol, preset: CameraPreset) {
    let name = format!("{robot}-{}", protocol.as_str());
    let dir = scratch(&name);
    let dump = dir.join("dump");
    let (plan_file, _) = write_plans(&dir, &instructions(2));
    let plan_file = plan_file.to_string_lossy().into_owned();
    let server = common::KitServer::start(
        "gaitgap_policy.examples:Replay",
        protocol.as_str(),
        Some(&dump),
        &[
            ("GAITGAP_REPLAY_PLAN", &plan_file),
            ("GAITGAP_REPLAY_CHUNK", "4"),
        ],
    );
    let camera = CameraConfig::preset(preset);
    let out = dir.join("run");
    let record = RecordConfig {
        camera: None,
        depth_resolution_m: 0.0,
        log: gaitgap::log::LogConfig {
            image_encoding: ImageEncoding::Raw,
            ..Default::default()
        },
        ..RecordConfig::default()
    };
    let config = remote_eval(
        (robot, ExecutionMode::ClosedLoop, &out),
        (&server.url, protocol, camera.clone()),
        2,
        Some(record),
    );
    let summary =
        evaluate(&common::paths(), &config, &mut |_| {}).unwrap_or_else(|e| panic!("{name}: {e}"));
    assert_eq!(
        summary.errors.total,
        0,
        "{name}: {:?}",
        common::job_records(&out)
    );
    let records = common::job_records(&out);
    assert_eq!(records.len(), 2);
    // Episode 1: [1,2,3,1] | [1,0,2] → [1] (cut before 0) | [0] → STOP: 6 actions, 3 requests.
    // Episode 2: [2,1,3,1] | [0,1] → [] → STOP: 5 actions, 2 requests.
    let expected = [(6usize, 3usize), (5, 2)];
    let requests = dumped(&dump);
    assert_eq!(requests.len(), 5, "{name}: requests");
    let mut at = 0;
    for (record, (actions, n_requests)) in records.iter().zip(expected) {
        let episode = &record.episode;
        assert_eq!(
            episode.termination(),
            TerminationReason::Stop,
            "{name} {}",
            episode.episode_id
        );
        assert_eq!(episode.actions, actions, "{name} {}", episode.episode_id);
        assert_eq!(episode.policy_ms_per_action.len(), n_requests);
        let mine = &requests[at..at + n_requests];
        at += n_requests;
        for (i, (request, reply, stem)) in mine.iter().enumerate() {
            assert_eq!(
                request["reset"],
                serde_json::json!(i == 0),
                "{name}: reset of request {i}"
            );
            assert_eq!(request["idx"], serde_json::json!(i));
            assert_eq!(request["episode_id"], serde_json::json!(episode.episode_id));
            let (w, h, _) = decode_jpeg(&stem.with_extension("jpg"));
            assert_eq!((u32::from(w), u32::from(h)), (camera.width, camera.height));
            let depth_png = PathBuf::from(format!("{}_depth.png", stem.display()));
            assert_eq!(
                depth_png.exists(),
                protocol == RemoteProtocol::Internvla,
                "{name}"
            );
            let _ = reply;
        }
        // The frames the log holds are the frames the server saw, one per request.
        let log = gaitgap::campaign::episode::log_file_name(&out.join("mcap"), &episode.episode_id);
        let frames = logged_frames(&log);
        assert_eq!(
            frames.len(),
            n_requests,
            "{name}: one logged frame per decision"
        );
        for ((_, _, stem), (rgb, depth)) in mine.iter().zip(&frames) {
            let (_, _, decoded) = decode_jpeg(&stem.with_extension("jpg"));
            assert_eq!(decoded.len(), rgb.len());
            let mean_abs = decoded
                .iter()
                .zip(rgb)
                .map(|(a, b)| f64::from((i16::from(*a) - i16::from(*b)).unsigned_abs()))
                .sum::<f64>()
                / rgb.len() as f64;
            assert!(
                mean_abs < 3.0,
                "{name}: the JPEG differs from the logged frame by {mean_abs} on average"
            );
            if protocol == RemoteProtocol::Internvla {
                let (pw, ph, metres) =
                    decode_depth_png(&PathBuf::from(format!("{}_depth.png", stem.display())));
                assert_eq!((pw, ph), (camera.width, camera.height));
                let mut compared = 0;
                for (m, d) in metres.iter().zip(depth) {
                    if *d < 6.5 {
                        assert!(
                            (m - d).abs() <= 1e-4,
                            "{name}: depth {d} m came back as {m} m"
                        );
                        compared += 1;
                    }
                }
                assert!(
                    compared > depth.len() / 4,
                    "{name}: only {compared} depths under 6.5 m"
                );
            }
        }
    }
    // The first episode's third request came after the server's cut STOP: it answered [0].
    assert_eq!(
        requests[2].1,
        serde_json::json!({protocol_key(protocol): [0]})
    );
    assert_eq!(
        requests[1].1,
        serde_json::json!({protocol_key(protocol): [1]})
    );
    assert_eq!(
        requests[4].1,
        serde_json::json!({protocol_key(protocol): []})
    );
    let results: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(out.join("results.json")).expect("results.json"),
    )
    .expect("json");
    let t_act = &results["policy_time"];
    assert_eq!(t_act["decisions"], serde_json::json!(5), "{name}: {t_act}");
    assert!(t_act["median_ms_per_action"].as_f64().expect("median") > 0.0);
    assert!(
        t_act["p95_ms_per_action"].as_f64().expect("p95")
            >= t_act["median_ms_per_action"].as_f64().expect("median")
    );
}

fn protocol_key(protocol: RemoteProtocol) -> &'static str {
    match protocol {
        RemoteProtocol::Streamvln => "action",
        RemoteProtocol::Internvla => "discrete_action",
    }
}

#[test]
fn streamvln_kit_server_drives_the_h1_and_the_go2() {
    check_protocol_on("h1", RemoteProtocol::Streamvln, CameraPreset::StreamVln);
    check_protocol_on("go2", RemoteProtocol::Streamvln, CameraPreset::R2rCe);
}

#[test]
fn internvla_kit_server_drives_the_h1_and_the_go2_with_depth() {
    check_protocol_on("h1", RemoteProtocol::Internvla, CameraPreset::R2rCe);
    check_protocol_on("go2", RemoteProtocol::Internvla, CameraPreset::StreamVln);
}

/// The actions of a flash episode from its agent path: a turn changes the heading, a FORWARD does not (it may be
/// slid or stopped by a wall); the last is the STOP when the episode stopped.
fn flash_actions(record: &JobRecord) -> Vec<u8> {
    let path = &record.episode.agent_path;
    let mut actions: Vec<u8> = path
        .windows(2)
        .map(|w| {
            let turn = wrap_angle(w[1].yaw_rad - w[0].yaw_rad);
            if turn > 1e-6 {
                2
            } else if turn < -1e-6 {
                3
            } else {
                1
            }
        })
        .collect();
    if record.episode.termination() == TerminationReason::Stop {
        if let Some(last) = actions.last_mut() {
            *last = 0;
        }
    }
    actions
}

#[test]
fn the_oracles_flash_plan_replayed_over_http_succeeds_as_the_oracle() {
    let dir = scratch("replay");
    let limit = 3;
    let oracle_out = dir.join("oracle");
    let oracle = EvalConfig {
        limit: Some(limit),
        ..EvalConfig::new(
            "h1",
            ExecutionMode::Flash,
            common::demo_episodes(),
            oracle_out.clone(),
        )
    };
    evaluate(&common::paths(), &oracle, &mut |_| {}).expect("oracle");
    let oracle_records = common::job_records(&oracle_out);
    let texts = instructions(limit);
    let plans: BTreeMap<&str, Vec<u8>> = texts
        .iter()
        .map(String::as_str)
        .zip(oracle_records.iter().map(flash_actions))
        .collect();
    assert!(plans.values().all(|p| p.len() > 5), "{plans:?}");
    let plan_file = dir.join("plans.json");
    std::fs::write(&plan_file, serde_json::to_string(&plans).expect("json")).expect("write");
    let plan_file = plan_file.to_string_lossy().into_owned();
    let server = common::KitServer::start(
        "gaitgap_policy.examples:Replay",
        "streamvln",
        None,
        &[
            ("GAITGAP_REPLAY_PLAN", &plan_file),
            ("GAITGAP_REPLAY_CHUNK", "4"),
        ],
    );
    let replay_out = dir.join("replay");
    let mut replay = remote_eval(
        ("h1", ExecutionMode::Flash, &replay_out),
        (
            &server.url,
            RemoteProtocol::Streamvln,
            CameraConfig::preset(CameraPreset::R2rCe),
        ),
        limit,
        None,
    );
    replay.max_actions = oracle.max_actions;
    let summary = evaluate(&common::paths(), &replay, &mut |_| {}).expect("replay");
    assert_eq!(summary.errors.total, 0);
    let replay_records = common::job_records(&replay_out);
    for (o, r) in oracle_records.iter().zip(&replay_records) {
        let (om, rm) = (
            o.episode.metrics().expect("oracle ran"),
            r.episode.metrics().expect("replay ran"),
        );
        assert_eq!(
            om.vln_pe.success, rm.vln_pe.success,
            "{}",
            o.episode.episode_id
        );
        assert_eq!(
            om.vln_ce.success, rm.vln_ce.success,
            "{}",
            o.episode.episode_id
        );
        assert_eq!(
            o.episode.actions, r.episode.actions,
            "{}",
            o.episode.episode_id
        );
        assert_eq!(
            o.episode.agent_path, r.episode.agent_path,
            "{}",
            o.episode.episode_id
        );
    }
}
