//! `gaitgap bench camera`: what a seeing policy's decision costs before the policy thinks — one zero-step render
//! (RGB + depth through the bridge), the JPEG, and the 16-bit depth PNG — per camera preset, on the H1 standing in
//! a scene. Each preset's sim (and its renderer, made once at launch) is started outside the timed part.
//!
//! Then the remote client's own cost per decision: the real [`RemotePolicy`] (encoding, multipart, HTTP on
//! loopback, reply parsing) against an in-process server that answers as soon as it has read the request, so the
//! server's think time is nil and what is timed is the client.

use std::sync::Arc;
use std::time::Instant;

use anyhow::Context;
use gaitgap::control::Pose2;
use gaitgap::paths::ProjectPaths;
use gaitgap::policy::remote::{encode, RemoteConfig, RemotePolicy, RemoteProtocol, ServerPool};
use gaitgap::policy::{EpisodeContext, Observation, Policy};
use gaitgap::robot::{CameraConfig, CameraPreset, JointCommand};
use gaitgap::session::{Session, SessionOptions};
use serde::Serialize;

/// Options of `gaitgap bench camera`.
#[derive(clap::Args)]
pub struct CameraBenchArgs {
    /// Robot.
    #[arg(long, default_value = "h1")]
    robot: String,
    /// Scene.
    #[arg(long, default_value = "house_0")]
    scene: String,
    /// Frames per preset.
    #[arg(long, default_value_t = 50)]
    frames: usize,
    /// Print one JSON object on stdout.
    #[arg(long)]
    json: bool,
}

#[derive(Serialize)]
struct CameraRow {
    preset: &'static str,
    width_px: u32,
    height_px: u32,
    frames: usize,
    render_ms_median: f64,
    jpeg_ms_median: f64,
    depth_png_ms_median: f64,
    /// Render + JPEG (streamvln) [ms].
    decision_streamvln_ms_median: f64,
    /// Render + JPEG + depth PNG (internvla) [ms].
    decision_internvla_ms_median: f64,
    jpeg_kb_median: f64,
    depth_png_kb_median: f64,
    /// The streamvln client's whole decision against a server that answers at once: JPEG, multipart POST on
    /// loopback, reply parsed [ms].
    client_streamvln_ms_median: f64,
    /// The same for internvla (JPEG and depth PNG) [ms].
    client_internvla_ms_median: f64,
}

/// A loopback server that reads each request to its end and answers one FORWARD at once, until dropped.
struct NullServer {
    server: Arc<tiny_http::Server>,
    thread: Option<std::thread::JoinHandle<()>>,
    url: String,
}

impl NullServer {
    fn start(protocol: RemoteProtocol) -> anyhow::Result<NullServer> {
        let server = tiny_http::Server::http("127.0.0.1:0")
            .map_err(|e| anyhow::anyhow!("cannot listen on loopback: {e}"))?;
        let port = server
            .server_addr()
            .to_ip()
            .context("the null server has no IP address")?
            .port();
        let server = Arc::new(server);
        let reply = format!(r#"{{"{}": [1]}}"#, protocol.action_key());
        let serving = Arc::clone(&server);
        let thread = std::thread::spawn(move || {
            for mut request in serving.incoming_requests() {
                let mut body = Vec::new();
                // A request that cannot be read still gets an answer; the client reports what it saw.
                let _ = std::io::Read::read_to_end(request.as_reader(), &mut body);
                let _ = request.respond(tiny_http::Response::from_string(reply.clone()));
            }
        });
        Ok(NullServer {
            server,
            thread: Some(thread),
            url: format!("http://127.0.0.1:{port}"),
        })
    }
}

impl Drop for NullServer {
    fn drop(&mut self) {
        self.server.unblock();
        if let Some(thread) = self.thread.take() {
            let _ = thread.join();
        }
    }
}

/// Median wall time of the real client's `act` per decision on fresh frames, against a server that answers at once.
fn client_ms(
    session: &mut Session,
    command: &JointCommand,
    camera: &CameraConfig,
    protocol: RemoteProtocol,
    frames: usize,
) -> anyhow::Result<f64> {
    let server = NullServer::start(protocol)?;
    let mut config = RemoteConfig::new(vec![server.url.clone()], protocol);
    config.camera = camera.clone();
    config.retries = 0;
    let pool = ServerPool::new(config)?;
    pool.probe_all()?;
    let mut policy = RemotePolicy::new(&pool);
    policy.reset(&EpisodeContext {
        episode_id: "bench".into(),
        instruction: "walk forward".into(),
        goal: nalgebra::Point3::origin(),
        index: 0,
    })?;
    let mut times = Vec::with_capacity(frames);
    for step in 0..frames {
        let frame = session.render_now(command)?;
        let observation = Observation {
            pose: Pose2::of_base(session.state()),
            step,
            time_s: 0.0,
            camera: Some(&frame),
        };
        let t = Instant::now();
        let chunk = policy.act(&observation)?;
        times.push(ms(t));
        anyhow::ensure!(
            !chunk.is_empty(),
            "the null server's reply parsed to no action"
        );
    }
    Ok(crate::bench::median(&times))
}

fn ms(start: Instant) -> f64 {
    1e3 * start.elapsed().as_secs_f64()
}

fn preset_row(
    paths: &ProjectPaths,
    args: &CameraBenchArgs,
    name: &'static str,
    preset: CameraPreset,
) -> anyhow::Result<CameraRow> {
    let camera = CameraConfig::preset(preset);
    let options = SessionOptions {
        scene: args.scene.clone(),
        camera: Some(camera.clone()),
        ..SessionOptions::new(&args.robot)
    };
    let mut session = Session::start(paths, &options)?;
    let command = JointCommand::zeros(session.robot.joints.joints().len());
    let (mut render, mut jpeg, mut png, mut jpeg_kb, mut png_kb) =
        (vec![], vec![], vec![], vec![], vec![]);
    // As the remote client does: one depth encoder for all frames.
    let mut depth_encoder = encode::DepthPngEncoder::default();
    for _ in 0..args.frames.max(1) {
        let t = Instant::now();
        let frame = session.render_now(&command)?;
        render.push(ms(t));
        let k = frame.intrinsics;
        let t = Instant::now();
        let j = encode::jpeg(&frame.rgb, k.width, k.height, 90).map_err(anyhow::Error::msg)?;
        jpeg.push(ms(t));
        let t = Instant::now();
        let p = depth_encoder
            .encode(&frame.depth_m, k.width, k.height)
            .map_err(anyhow::Error::msg)?;
        png.push(ms(t));
        jpeg_kb.push(j.len() as f64 / 1024.0);
        png_kb.push(p.len() as f64 / 1024.0);
    }
    let frames = args.frames.max(1);
    let client_streamvln = client_ms(
        &mut session,
        &command,
        &camera,
        RemoteProtocol::Streamvln,
        frames,
    )?;
    let client_internvla = client_ms(
        &mut session,
        &command,
        &camera,
        RemoteProtocol::Internvla,
        frames,
    )?;
    session.close()?;
    let m = crate::bench::median;
    let sum = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(x, y)| x + y).collect::<Vec<_>>();
    let streamvln = sum(&render, &jpeg);
    let internvla = sum(&streamvln, &png);
    Ok(CameraRow {
        preset: name,
        width_px: camera.width,
        height_px: camera.height,
        frames: render.len(),
        render_ms_median: m(&render),
        jpeg_ms_median: m(&jpeg),
        depth_png_ms_median: m(&png),
        decision_streamvln_ms_median: m(&streamvln),
        decision_internvla_ms_median: m(&internvla),
        jpeg_kb_median: m(&jpeg_kb),
        depth_png_kb_median: m(&png_kb),
        client_streamvln_ms_median: client_streamvln,
        client_internvla_ms_median: client_internvla,
    })
}

pub fn run(args: &CameraBenchArgs) -> anyhow::Result<()> {
    let paths = ProjectPaths::discover();
    let rows = [
        ("r2r-ce", CameraPreset::R2rCe),
        ("streamvln", CameraPreset::StreamVln),
    ]
    .into_iter()
    .map(|(name, preset)| preset_row(&paths, args, name, preset))
    .collect::<anyhow::Result<Vec<_>>>()?;
    if args.json {
        println!("{}", serde_json::to_string(&rows)?);
        return Ok(());
    }
    println!("{} in {}, {} frames per preset (medians; per decision = render + encoding, before the policy thinks; client = the remote client's whole request against a loopback server that answers at once)", args.robot, args.scene, args.frames);
    println!("| preset | size | render (ms) | JPEG (ms) | depth PNG (ms) | streamvln decision (ms) | internvla decision (ms) | client streamvln (ms) | client internvla (ms) | JPEG (KiB) | PNG (KiB) |");
    println!("|---|---|---|---|---|---|---|---|---|---|---|");
    for r in &rows {
        println!(
            "| {} | {}×{} | {:.2} | {:.2} | {:.2} | {:.2} | {:.2} | {:.2} | {:.2} | {:.0} | {:.0} |",
            r.preset,
            r.width_px,
            r.height_px,
            r.render_ms_median,
            r.jpeg_ms_median,
            r.depth_png_ms_median,
            r.decision_streamvln_ms_median,
            r.decision_internvla_ms_median,
            r.client_streamvln_ms_median,
            r.client_internvla_ms_median,
            r.jpeg_kb_median,
            r.depth_png_kb_median
        );
    }
    Ok(())
}
