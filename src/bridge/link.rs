//! The lockstep link to one sim process: launch, handshake, one `step` per control tick, orderly close.
//!
//! Per tick the sim publishes a state and waits; we read it into [`SimState`], the caller fills
//! [`SimCommand`], and [`SimLink::step`] publishes it and waits for the next state. Every wait is sliced
//! (20 ms) so a dead sim, a hung sim (tick deadline) and Ctrl-C are all noticed promptly.

use std::os::unix::process::ExitStatusExt;
use std::time::{Duration, Instant};

use gaitgap_wire::signal::{self, WaitStrategy};
use gaitgap_wire::{command_flags, sim_status, Capacity, CommandHeader, StateHeader};

use super::divergence;
use super::error::BridgeError;
use super::interrupt;
use super::process::{describe_exit, SimProcess, SimProgram};
use super::segment::Segment;

/// How long one wait slice lasts before liveness, deadline and interrupt are checked.
const SLICE: Duration = Duration::from_millis(20);
/// How long a sim may take to exit after QUIT before it is killed. Python's teardown (MuJoCo, the GL context)
/// takes ~0.1 s on an idle machine but went past 2 s with both cores busy compiling, so the grace is generous:
/// it costs nothing when the sim exits promptly.
const EXIT_GRACE: Duration = Duration::from_secs(15);

/// Options of a link.
#[derive(Clone, Debug)]
pub struct LinkOptions {
    /// How to start the sim.
    pub program: SimProgram,
    /// How this side waits for states.
    pub wait: WaitStrategy,
    /// Segment capacities.
    pub capacity: Capacity,
    /// Longest time the sim may take to load a model and publish the first state (default 60 s).
    pub startup_timeout: Duration,
    /// Longest time one control tick may take in the sim (default 10 s).
    pub tick_timeout: Duration,
}

/// The latest state, copied out of shared memory. Arrays are sized for the loaded model.
#[derive(Clone, Debug, Default)]
pub struct SimState {
    /// Scalars (tick, time, sizes, counters).
    pub header: StateHeader,
    /// Generalised positions; the free joint is `[x, y, z, qw, qx, qy, qz]`.
    pub qpos: Vec<f64>,
    /// Generalised velocities; the free joint is `[vx, vy, vz]` (world) then `[wx, wy, wz]` (base frame).
    pub qvel: Vec<f64>,
    /// Bias forces (gravity, Coriolis, centrifugal) per DoF.
    pub qfrc_bias: Vec<f64>,
    /// Torque each actuator applied on the last physics step.
    pub actuator_force: Vec<f64>,
    /// All sensor outputs.
    pub sensordata: Vec<f64>,
    /// Body origins in the world, 3 per body.
    pub xpos: Vec<f64>,
    /// Body orientations in the world (w, x, y, z), 4 per body.
    pub xquat: Vec<f64>,
    /// Translational Jacobians of the requested bodies, 3 × nv each, row-major.
    pub body_jacobian: Vec<f64>,
}

/// The next command. Per-actuator arrays are indexed by actuator id (see `robot::JointMap`).
#[derive(Clone, Debug, Default)]
pub struct SimCommand {
    /// Scalars: decimation, flags, base pose, push, friction.
    pub header: CommandHeader,
    /// Target joint position [rad].
    pub q_target: Vec<f64>,
    /// Target joint velocity [rad/s].
    pub dq_target: Vec<f64>,
    /// Position gain [N·m/rad].
    pub kp: Vec<f64>,
    /// Velocity gain [N·m·s/rad].
    pub kd: Vec<f64>,
    /// Feed-forward torque [N·m].
    pub tau_ff: Vec<f64>,
}

/// One running sim, in lockstep with this process. Dropping it kills the sim and unlinks the segment.
#[derive(Debug)]
pub struct SimLink {
    // Field order matters: the process is killed before the segment is unlinked.
    process: SimProcess,
    segment: Segment,
    options: LinkOptions,
    handshake: String,
    state: SimState,
    command: SimCommand,
    state_seq: u32,
    command_seq: u32,
}

impl SimLink {
    /// Creates a segment, writes `launch` (JSON), starts the sim and waits for its first state.
    pub fn launch(launch: &str, options: LinkOptions) -> Result<SimLink, BridgeError> {
        let mut segment = Segment::create(options.capacity)?;
        segment.write_launch(launch)?;
        let process = SimProcess::spawn(&options.program, segment.name())?;
        let mut link = SimLink {
            process,
            segment,
            options,
            handshake: String::new(),
            state: SimState::default(),
            command: SimCommand::default(),
            state_seq: 0,
            command_seq: 0,
        };
        link.wait_first_state()?;
        Ok(link)
    }

    fn wait_first_state(&mut self) -> Result<(), BridgeError> {
        let start = Instant::now();
        loop {
            if let Some(seq) =
                signal::wait_change(&self.segment.control().state, 0, WaitStrategy::Futex, SLICE)
            {
                self.state_seq = seq;
                break;
            }
            if interrupt::requested() {
                return Err(BridgeError::Interrupted);
            }
            let status = self
                .segment
                .control()
                .lifecycle
                .sim_status
                .load(std::sync::atomic::Ordering::Acquire);
            let exited = self.process.poll_exit();
            if status == sim_status::FAILED || exited.is_some() {
                let exit = self.process.wait_exit(EXIT_GRACE);
                self.process.kill();
                return Err(BridgeError::StartupFailed {
                    status: exit.map_or_else(|| "still running".into(), describe_exit),
                    signal: exit.and_then(|status| status.signal()),
                    detail: self.failure_detail(),
                });
            }
            if start.elapsed() > self.options.startup_timeout {
                self.process.kill();
                return Err(BridgeError::Timeout {
                    what: "loading the model".into(),
                    waited_s: start.elapsed().as_secs_f64(),
                });
            }
        }
        self.handshake = self.segment.handshake_text();
        let header = self.segment.read_state_header();
        let s = &mut self.state;
        s.qpos.resize(header.nq as usize, 0.0);
        s.qvel.resize(header.nv as usize, 0.0);
        s.qfrc_bias.resize(header.nv as usize, 0.0);
        s.actuator_force.resize(header.nu as usize, 0.0);
        s.sensordata.resize(header.nsensordata as usize, 0.0);
        s.xpos.resize(3 * header.nbody as usize, 0.0);
        s.xquat.resize(4 * header.nbody as usize, 0.0);
        s.body_jacobian
            .resize(3 * (header.nv * header.njacobian) as usize, 0.0);
        let nu = header.nu as usize;
        let c = &mut self.command;
        for v in [
            &mut c.q_target,
            &mut c.dq_target,
            &mut c.kp,
            &mut c.kd,
            &mut c.tau_ff,
        ] {
            v.resize(nu, 0.0);
        }
        self.read_state()
    }

    /// The sim's error text, else its stderr tail, with a hint for the usual causes.
    fn failure_detail(&mut self) -> String {
        let error = self.segment.error_text();
        let text = if error.is_empty() {
            self.process.stderr_tail()
        } else {
            error
        };
        if text.is_empty() {
            return "the sim printed nothing".into();
        }
        let hint = if text.contains("No module named 'gaitgap_bridge'")
            || text.contains("No module named 'mujoco'")
        {
            "\nhint: the project environment is incomplete; run `./gaitgap setup`"
        } else {
            ""
        };
        format!("{text}{hint}")
    }

    fn read_state(&mut self) -> Result<(), BridgeError> {
        let l = self.segment.header().layout;
        let last_good_time = self.state.header.time;
        let s = &mut self.state;
        s.header = self.segment.read_state_header();
        self.segment.read_f64(l.qpos, &mut s.qpos)?;
        self.segment.read_f64(l.qvel, &mut s.qvel)?;
        self.segment.read_f64(l.qfrc_bias, &mut s.qfrc_bias)?;
        self.segment
            .read_f64(l.actuator_force, &mut s.actuator_force)?;
        self.segment.read_f64(l.sensordata, &mut s.sensordata)?;
        self.segment.read_f64(l.xpos, &mut s.xpos)?;
        self.segment.read_f64(l.xquat, &mut s.xquat)?;
        self.segment
            .read_f64(l.body_jacobian, &mut s.body_jacobian)?;
        // Every state, so that no caller can act on (or record as a result) a blown-up simulation.
        match divergence::first_bad_value(s) {
            None => Ok(()),
            Some(bad) => Err(BridgeError::Diverged {
                tick: s.header.tick,
                sim_time_s: last_good_time,
                field: bad.field,
                value: bad.value,
            }),
        }
    }

    /// The handshake text (JSON) the sim published.
    pub fn handshake(&self) -> &str {
        &self.handshake
    }

    /// The latest state.
    pub fn state(&self) -> &SimState {
        &self.state
    }

    /// The command to send with the next [`SimLink::step`]. Its values persist between ticks.
    pub fn command_mut(&mut self) -> &mut SimCommand {
        &mut self.command
    }

    /// Sim process id.
    pub fn sim_pid(&self) -> u32 {
        self.process.pid()
    }

    /// The segment (for inspection and tests).
    pub fn segment(&self) -> &Segment {
        &self.segment
    }

    /// Sends the command and waits for the state that follows it. One-shot flags (reset, base pose, push,
    /// friction, render) are cleared after sending.
    pub fn step(&mut self) -> Result<&SimState, BridgeError> {
        // Checked every tick, not only when a wait slice times out: a sim that always answers within a slice would
        // otherwise never see Ctrl-C (one relaxed atomic load).
        if interrupt::requested() {
            return Err(BridgeError::Interrupted);
        }
        self.command.header.tick = self.state.header.tick;
        self.send_command()?;
        self.command.header.flags &= !(command_flags::RESET_HOME
            | command_flags::RESET_EPISODE
            | command_flags::SET_BASE_POSE
            | command_flags::ADD_BASE_VELOCITY
            | command_flags::SET_FRICTION
            | command_flags::RENDER);
        let start = Instant::now();
        loop {
            if let Some(seq) = signal::wait_change(
                &self.segment.control().state,
                self.state_seq,
                self.options.wait,
                SLICE,
            ) {
                self.state_seq = seq;
                break;
            }
            self.check_alive(start)?;
        }
        self.read_state()?;
        Ok(&self.state)
    }

    fn send_command(&mut self) -> Result<(), BridgeError> {
        let l = self.segment.header().layout;
        let c = &self.command;
        self.segment.write_f64(l.q_target, &c.q_target)?;
        self.segment.write_f64(l.dq_target, &c.dq_target)?;
        self.segment.write_f64(l.kp, &c.kp)?;
        self.segment.write_f64(l.kd, &c.kd)?;
        self.segment.write_f64(l.tau_ff, &c.tau_ff)?;
        self.segment.write_command_header(&c.header);
        self.command_seq = self.command_seq.wrapping_add(1);
        signal::notify(&self.segment.control().command, self.command_seq);
        Ok(())
    }

    fn check_alive(&mut self, start: Instant) -> Result<(), BridgeError> {
        if interrupt::requested() {
            return Err(BridgeError::Interrupted);
        }
        if let Some(status) = self.process.poll_exit() {
            let detail = match self.failure_detail() {
                d if d == "the sim printed nothing" => String::new(),
                d => format!(": {d}"),
            };
            return Err(BridgeError::SimDied {
                tick: self.state.header.tick,
                sim_time_s: self.state.header.time,
                status: describe_exit(status),
                detail,
            });
        }
        if start.elapsed() > self.options.tick_timeout {
            self.process.kill();
            return Err(BridgeError::Timeout {
                what: format!("stepping control tick {}", self.state.header.tick + 1),
                waited_s: start.elapsed().as_secs_f64(),
            });
        }
        Ok(())
    }

    /// Asks the sim to exit and reaps it; kills it if it does not exit within [`EXIT_GRACE`].
    pub fn close(mut self) -> Result<(), BridgeError> {
        self.command.header.flags = command_flags::QUIT;
        self.send_command()?;
        match self.process.wait_exit(EXIT_GRACE) {
            Some(status) if status.success() => Ok(()),
            Some(status) => Err(BridgeError::SimDied {
                tick: self.state.header.tick,
                sim_time_s: self.state.header.time,
                status: describe_exit(status),
                detail: format!(": {}", self.failure_detail()),
            }),
            None => {
                self.process.kill();
                Err(BridgeError::Timeout {
                    what: "shutting down".into(),
                    waited_s: EXIT_GRACE.as_secs_f64(),
                })
            }
        }
    }
}
