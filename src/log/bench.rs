//! Measuring what logging costs the control loop: the caller's side of each call, with the writer thread
//! running as it would beside a real loop.

use std::collections::BTreeMap;
use std::path::Path;
use std::time::Instant;

use nalgebra::Isometry3;

use super::{CameraFrame, EpisodeLog, EpisodeLogMeta, LogConfig, LogError};

/// Caller-side cost of logging, measured by [`measure_caller_cost`] [µs per call].
#[derive(Clone, Debug, PartialEq)]
pub struct CallerCost {
    /// `transforms` + `joint_states` (12 joints) per tick, mean.
    pub tick_mean_us: f64,
    /// The same, slowest tick (a blocked send shows here).
    pub tick_max_us: f64,
    /// `camera` with one prepared frame (a move into the queue), mean.
    pub camera_mean_us: f64,
    /// The same, slowest call.
    pub camera_max_us: f64,
    /// `finish` (drains the queue, writes the summary, syncs the file).
    pub finish_us: f64,
}

/// Measures the control loop's side of logging: `ticks` ticks, one every `tick_period` (busy-waited, to
/// stand in for the sim step), each with transforms + joint states of 12 joints, and a `width`×`height`
/// camera frame every `camera_every` ticks (0: none), into a log at `path`. Frames are built outside the
/// timed region. Meant for a bench or an ignored test; the numbers depend on the machine.
pub fn measure_caller_cost(
    path: &Path,
    ticks: u64,
    tick_period: std::time::Duration,
    camera_every: u64,
    width: u32,
    height: u32,
) -> Result<CallerCost, LogError> {
    let log = EpisodeLog::create(path, &EpisodeLogMeta::default(), &LogConfig::default())?;
    let names: Vec<String> = (0..12).map(|i| format!("joint_{i}")).collect();
    let q = vec![0.1; 12];
    let pixels = width as usize * height as usize;
    let (mut tick, mut camera) = ((0.0f64, 0.0f64, 0u64), (0.0f64, 0.0f64, 0u64));
    let add = |acc: &mut (f64, f64, u64), us: f64| {
        acc.0 += us;
        acc.1 = acc.1.max(us);
        acc.2 += 1;
    };
    let start = Instant::now();
    for i in 0..ticks {
        let deadline = start + tick_period.mul_f64(i as f64);
        while Instant::now() < deadline {
            std::hint::spin_loop();
        }
        let t_ns = i * 20_000_000;
        let frame = (camera_every > 0 && i % camera_every == 0).then(|| CameraFrame {
            width,
            height,
            rgb: vec![(i % 251) as u8; pixels * 3],
            depth_m: vec![1.5; pixels],
            fx: 300.0,
            fy: 300.0,
            cx: f64::from(width) / 2.0,
            cy: f64::from(height) / 2.0,
        });
        let pose = Isometry3::translation(i as f64 * 0.01, 0.0, 0.3);
        let t0 = Instant::now();
        log.transforms(t_ns, pose, Isometry3::identity())?;
        log.joint_states(t_ns, &names, &q, &q, &q)?;
        add(&mut tick, t0.elapsed().as_secs_f64() * 1e6);
        if let Some(frame) = frame {
            let t1 = Instant::now();
            log.camera(t_ns, frame)?;
            add(&mut camera, t1.elapsed().as_secs_f64() * 1e6);
        }
    }
    let t2 = Instant::now();
    log.finish(&BTreeMap::new())?;
    let mean = |acc: (f64, f64, u64)| {
        if acc.2 == 0 {
            0.0
        } else {
            acc.0 / acc.2 as f64
        }
    };
    Ok(CallerCost {
        tick_mean_us: mean(tick),
        tick_max_us: tick.1,
        camera_mean_us: mean(camera),
        camera_max_us: camera.1,
        finish_us: t2.elapsed().as_secs_f64() * 1e6,
    })
}
