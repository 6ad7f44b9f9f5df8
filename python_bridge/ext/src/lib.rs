//! `gaitgap_bridge`: the sim process's view of the shared-memory segment.
//!
//! Thin on purpose. It compiles the protocol files of the Rust crate (`src/bridge/layout.rs`,
//! `src/bridge/signal.rs`), so the layout exists once. Python gets zero-copy numpy views of every region,
//! plus one hot-path call, [`Segment::exchange`], that copies the bound MuJoCo arrays into the state regions,
//! publishes, waits for the command (with the GIL released) and writes the LowCmd law into the bound
//! `ctrl`/`actuator_biasprm` arrays. All physics decisions stay in Python; all control stays in Rust.
#![allow(unsafe_code)]

#[path = "../../../src/bridge/layout.rs"]
#[allow(dead_code)]
mod layout;
#[path = "../../../src/bridge/signal.rs"]
#[allow(dead_code)]
mod signal;

use std::ffi::CString;
use std::sync::atomic::Ordering;
use std::time::Duration;

use numpy::ndarray::{ArrayViewMut1, ArrayViewMut2, ArrayViewMut3};
use numpy::{PyArray1, PyArray2, PyArray3, PyArrayDyn, PyArrayMethods, PyUntypedArrayMethods};
use pyo3::exceptions::{PyConnectionError, PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use layout::{CommandHeader, Control, Header, Region, StateHeader};
use signal::WaitStrategy;

/// How long one futex/spin slice lasts before the sim checks that its parent is still alive.
const LIVENESS_SLICE: Duration = Duration::from_millis(50);

/// A mapping of the segment, owned by the Python object.
struct Mapping {
    ptr: *mut u8,
    len: usize,
}

impl Drop for Mapping {
    fn drop(&mut self) {
        // SAFETY: `ptr`/`len` come from a successful mmap and are unmapped exactly once.
        unsafe {
            libc::munmap(self.ptr.cast(), self.len);
        }
    }
}

/// MuJoCo arrays the hot path reads from and writes into. Raw pointers stay valid because the Python array
/// objects (which keep MjData/MjModel alive) are held in `_owners`.
struct BoundArrays {
    qpos: (*const f64, usize),
    qvel: (*const f64, usize),
    qfrc_bias: (*const f64, usize),
    actuator_force: (*const f64, usize),
    sensordata: (*const f64, usize),
    xpos: (*const f64, usize),
    xquat: (*const f64, usize),
    ctrl: (*mut f64, usize),
    biasprm: (*mut f64, usize),
    biasprm_stride: usize,
    _owners: Vec<Py<PyAny>>,
}

/// The segment, attached by the sim process.
#[pyclass(unsendable)]
struct Segment {
    mapping: Mapping,
    header: Header,
    bound: Option<BoundArrays>,
    strategy: WaitStrategy,
    parent_pid: i32,
    last_command_seq: u32,
    state_seq: u32,
}

fn region_error(name: &str, need: usize, have: u64) -> PyErr {
    PyValueError::new_err(format!(
        "region `{name}` holds {have} bytes but {need} are needed; the segment's capacity is too small for this model"
    ))
}

impl Segment {
    fn base(&self) -> *mut u8 {
        self.mapping.ptr
    }

    fn control(&self) -> &Control {
        // SAFETY: the header was validated, so `control` lies inside the mapping, is 64-byte aligned and
        // holds only atomics, which may be shared across processes.
        unsafe { &*(self.base().add(self.header.layout.control.offset as usize) as *const Control) }
    }

    fn region_ptr(&self, region: Region) -> *mut u8 {
        // SAFETY: validated regions lie inside the mapping.
        unsafe { self.base().add(region.offset as usize) }
    }

    fn bytes_mut(&self, region: Region) -> &mut [u8] {
        // SAFETY: the region lies inside the mapping; the lockstep protocol gives this process exclusive
        // access to the regions it writes while it writes them.
        unsafe { std::slice::from_raw_parts_mut(self.region_ptr(region), region.size as usize) }
    }

    /// A writable numpy view of `len` f64 starting at `region`, kept alive by `owner`.
    fn f64_view<'py>(
        &self,
        slf: &Bound<'py, Self>,
        name: &str,
        region: Region,
        len: usize,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        if len * 8 > region.size as usize {
            return Err(region_error(name, len * 8, region.size));
        }
        // SAFETY: in bounds (checked above), aligned (regions are 64-byte aligned), and the mapping outlives
        // the array because the array's base object is the Segment itself.
        let view =
            unsafe { ArrayViewMut1::from_shape_ptr(len, self.region_ptr(region) as *mut f64) };
        Ok(unsafe { PyArray1::borrow_from_array(&view, slf.clone().into_any()) })
    }

    fn write_state_header(&self, state: StateHeader) {
        // SAFETY: region checked by header validation; the sim owns the state regions until it notifies.
        unsafe {
            std::ptr::write_volatile(
                self.region_ptr(self.header.layout.state_header) as *mut StateHeader,
                state,
            );
        }
    }

    fn read_command_header(&self) -> CommandHeader {
        // SAFETY: as above; Rust owns the command regions until it notifies, and it has.
        unsafe {
            std::ptr::read_volatile(
                self.region_ptr(self.header.layout.command_header) as *const CommandHeader
            )
        }
    }

    fn wait_command(&mut self, py: Python<'_>) -> PyResult<()> {
        let strategy = self.strategy;
        let parent_pid = self.parent_pid;
        let last = self.last_command_seq;
        let control_addr = self.control() as *const Control as usize;
        let outcome = py.detach(move || {
            // SAFETY: same pointer as `self.control()`; the mapping lives while `self` is borrowed.
            let control = unsafe { &*(control_addr as *const Control) };
            loop {
                if let Some(seq) =
                    signal::wait_change(&control.command, last, strategy, LIVENESS_SLICE)
                {
                    return Ok(seq);
                }
                // SAFETY: getppid has no preconditions.
                if unsafe { libc::getppid() } != parent_pid {
                    return Err(());
                }
            }
        });
        match outcome {
            Ok(seq) => {
                self.last_command_seq = seq;
                Ok(())
            }
            Err(()) => Err(PyConnectionError::new_err(format!(
                "the gaitgap policy process (pid {parent_pid}) is gone; the sim stops"
            ))),
        }
    }
}

fn array_ptr<'py>(
    name: &str,
    array: &Bound<'py, PyAny>,
    writable: bool,
) -> PyResult<(*mut f64, usize)> {
    let array = array
        .cast::<PyArrayDyn<f64>>()
        .map_err(|_| PyValueError::new_err(format!("`{name}` must be a float64 numpy array")))?;
    if !array.is_c_contiguous() {
        return Err(PyValueError::new_err(format!(
            "`{name}` must be C-contiguous"
        )));
    }
    if writable
        && !array
            .getattr("flags")?
            .getattr("writeable")?
            .extract::<bool>()?
    {
        return Err(PyValueError::new_err(format!("`{name}` must be writable")));
    }
    Ok((array.data(), array.len()))
}

fn copy_into(dst: *mut u8, region: Region, src: (*const f64, usize)) {
    let bytes = src.1 * 8;
    debug_assert!(bytes as u64 <= region.size);
    // SAFETY: `bind` checked that every bound source fits its region; source and destination never overlap
    // (MuJoCo's heap vs the shared mapping).
    unsafe { std::ptr::copy_nonoverlapping(src.0 as *const u8, dst, bytes) };
}

#[pymethods]
impl Segment {
    /// Maps the segment `name` (as given by the policy process) and validates its header.
    #[staticmethod]
    #[pyo3(signature = (name, parent_pid))]
    fn attach(name: &str, parent_pid: i32) -> PyResult<Self> {
        let c_name =
            CString::new(name).map_err(|_| PyValueError::new_err("segment name contains NUL"))?;
        // SAFETY: plain libc calls on a NUL-terminated name; every result is checked.
        let fd = unsafe { libc::shm_open(c_name.as_ptr(), libc::O_RDWR, 0) };
        if fd < 0 {
            return Err(PyValueError::new_err(format!(
                "cannot open shared-memory segment {name}: {}",
                std::io::Error::last_os_error()
            )));
        }
        let mut stat: libc::stat = unsafe { std::mem::zeroed() };
        // SAFETY: fd is open; stat is a valid out pointer.
        let size = if unsafe { libc::fstat(fd, &mut stat) } == 0 {
            stat.st_size as usize
        } else {
            0
        };
        if size < std::mem::size_of::<Header>() {
            unsafe { libc::close(fd) };
            return Err(PyValueError::new_err(format!(
                "segment {name} is {size} bytes, smaller than a gaitgap header ({} bytes)",
                std::mem::size_of::<Header>()
            )));
        }
        // SAFETY: mapping `size` bytes of an open shm fd, shared and read-write.
        let ptr = unsafe {
            libc::mmap(
                std::ptr::null_mut(),
                size,
                libc::PROT_READ | libc::PROT_WRITE,
                libc::MAP_SHARED,
                fd,
                0,
            )
        };
        unsafe { libc::close(fd) };
        if ptr == libc::MAP_FAILED {
            return Err(PyValueError::new_err(format!(
                "cannot map segment {name}: {}",
                std::io::Error::last_os_error()
            )));
        }
        let mapping = Mapping {
            ptr: ptr.cast(),
            len: size,
        };
        // SAFETY: the mapping holds at least a Header; read it by value (unaligned read is not needed as mmap is
        // page aligned).
        let header = unsafe { std::ptr::read(mapping.ptr as *const Header) };
        header.validate(size as u64).map_err(|problem| {
            PyValueError::new_err(format!("segment {name} refused: {problem}"))
        })?;
        Ok(Segment {
            mapping,
            header,
            bound: None,
            strategy: WaitStrategy::Futex,
            parent_pid,
            last_command_seq: 0,
            state_seq: 0,
        })
    }

    /// Sets how `exchange` waits: "spin", "futex" or "hybrid" with a spin budget in microseconds.
    #[pyo3(signature = (strategy, spin_budget_us=50.0))]
    fn set_wait(&mut self, strategy: &str, spin_budget_us: f64) -> PyResult<()> {
        self.strategy = match strategy {
            "spin" => WaitStrategy::Spin,
            "futex" => WaitStrategy::Futex,
            "hybrid" => WaitStrategy::Hybrid {
                spin_budget: Duration::from_secs_f64(spin_budget_us.max(0.0) * 1e-6),
            },
            other => {
                return Err(PyValueError::new_err(format!(
                    "unknown wait strategy `{other}`; use spin, futex or hybrid"
                )))
            }
        };
        Ok(())
    }

    /// The launch request (JSON text) written by the policy process.
    fn launch_request(&self) -> PyResult<String> {
        let len = self.control().lifecycle.launch_len.load(Ordering::Acquire) as usize;
        let region = self.header.layout.launch;
        if len > region.size as usize {
            return Err(PyValueError::new_err("launch length exceeds its region"));
        }
        let bytes = &self.bytes_mut(region)[..len];
        String::from_utf8(bytes.to_vec())
            .map_err(|_| PyValueError::new_err("launch request is not UTF-8"))
    }

    /// Capacities as a dict (max_nq, max_nv, …).
    fn capacity<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        capacity_dict(py, &self.header.capacity)
    }

    /// Records the sim's pid and lifecycle status (see `STATUS_*`).
    fn set_status(&self, status: u32) {
        let lifecycle = &self.control().lifecycle;
        lifecycle
            .sim_pid
            .store(std::process::id(), Ordering::Release);
        lifecycle.sim_status.store(status, Ordering::Release);
    }

    /// Writes the handshake (JSON text). Published with the first state.
    fn write_handshake(&self, text: &str) -> PyResult<()> {
        let region = self.header.layout.handshake;
        if text.len() > region.size as usize {
            return Err(region_error("handshake", text.len(), region.size));
        }
        self.bytes_mut(region)[..text.len()].copy_from_slice(text.as_bytes());
        self.control()
            .lifecycle
            .handshake_len
            .store(text.len() as u32, Ordering::Release);
        Ok(())
    }

    /// Writes a fatal error text (truncated to the region) and marks the sim as failed.
    fn write_error(&self, text: &str) {
        let region = self.header.layout.error;
        let bytes = text.as_bytes();
        let mut len = bytes.len().min(region.size as usize);
        while !text.is_char_boundary(len) {
            len -= 1;
        }
        self.bytes_mut(region)[..len].copy_from_slice(&bytes[..len]);
        let lifecycle = &self.control().lifecycle;
        lifecycle.error_len.store(len as u32, Ordering::Release);
        lifecycle
            .sim_status
            .store(layout::sim_status::FAILED, Ordering::Release);
    }

    /// Zero-copy views of the state regions sized for the loaded model.
    fn state_views<'py>(
        slf: &Bound<'py, Self>,
        nq: usize,
        nv: usize,
        nu: usize,
        nbody: usize,
        nsensordata: usize,
        njacobian: usize,
    ) -> PyResult<Bound<'py, PyDict>> {
        let py = slf.py();
        let this = slf.borrow();
        let l = this.header.layout;
        let dict = PyDict::new(py);
        dict.set_item("qpos", this.f64_view(slf, "qpos", l.qpos, nq)?)?;
        dict.set_item("qvel", this.f64_view(slf, "qvel", l.qvel, nv)?)?;
        dict.set_item(
            "qfrc_bias",
            this.f64_view(slf, "qfrc_bias", l.qfrc_bias, nv)?,
        )?;
        dict.set_item(
            "actuator_force",
            this.f64_view(slf, "actuator_force", l.actuator_force, nu)?,
        )?;
        dict.set_item(
            "sensordata",
            this.f64_view(slf, "sensordata", l.sensordata, nsensordata)?,
        )?;
        let xpos = this.f64_view(slf, "xpos", l.xpos, nbody * 3)?;
        dict.set_item("xpos", xpos.reshape([nbody, 3])?)?;
        let xquat = this.f64_view(slf, "xquat", l.xquat, nbody * 4)?;
        dict.set_item("xquat", xquat.reshape([nbody, 4])?)?;
        if njacobian * 3 * nv * 8 > l.body_jacobian.size as usize {
            return Err(region_error(
                "body_jacobian",
                njacobian * 3 * nv * 8,
                l.body_jacobian.size,
            ));
        }
        // SAFETY: in bounds (checked above); packed (njacobian, 3, nv), C-contiguous.
        let jac = unsafe {
            ArrayViewMut3::from_shape_ptr(
                (njacobian, 3, nv),
                this.region_ptr(l.body_jacobian) as *mut f64,
            )
        };
        dict.set_item("body_jacobian", unsafe {
            PyArray3::borrow_from_array(&jac, slf.clone().into_any())
        })?;
        Ok(dict)
    }

    /// Zero-copy views of the per-actuator command regions.
    fn command_views<'py>(slf: &Bound<'py, Self>, nu: usize) -> PyResult<Bound<'py, PyDict>> {
        let py = slf.py();
        let this = slf.borrow();
        let l = this.header.layout;
        let dict = PyDict::new(py);
        dict.set_item("q_target", this.f64_view(slf, "q_target", l.q_target, nu)?)?;
        dict.set_item(
            "dq_target",
            this.f64_view(slf, "dq_target", l.dq_target, nu)?,
        )?;
        dict.set_item("kp", this.f64_view(slf, "kp", l.kp, nu)?)?;
        dict.set_item("kd", this.f64_view(slf, "kd", l.kd, nu)?)?;
        dict.set_item("tau_ff", this.f64_view(slf, "tau_ff", l.tau_ff, nu)?)?;
        Ok(dict)
    }

    /// Zero-copy views of the image regions: rgb (h, w, 3) uint8 and depth (h, w) float32.
    fn image_views<'py>(
        slf: &Bound<'py, Self>,
    ) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyAny>)> {
        let this = slf.borrow();
        let (w, h) = (
            this.header.capacity.image_width as usize,
            this.header.capacity.image_height as usize,
        );
        if w == 0 || h == 0 {
            return Err(PyValueError::new_err(
                "this segment has no image regions (the launch asked for no camera)",
            ));
        }
        let l = this.header.layout;
        // SAFETY: regions were sized for exactly w·h pixels by the layout.
        let rgb = unsafe { ArrayViewMut3::from_shape_ptr((h, w, 3), this.region_ptr(l.rgb)) };
        let depth =
            unsafe { ArrayViewMut2::from_shape_ptr((h, w), this.region_ptr(l.depth) as *mut f32) };
        let rgb = unsafe { PyArray3::borrow_from_array(&rgb, slf.clone().into_any()) };
        let depth = unsafe { PyArray2::borrow_from_array(&depth, slf.clone().into_any()) };
        Ok((rgb.into_any(), depth.into_any()))
    }

    /// Binds the MuJoCo arrays used by `exchange`: data.qpos, qvel, qfrc_bias, actuator_force, sensordata,
    /// xpos, xquat (sources) and data.ctrl, model.actuator_biasprm (destinations).
    #[allow(clippy::too_many_arguments)]
    fn bind(
        &mut self,
        qpos: Bound<'_, PyAny>,
        qvel: Bound<'_, PyAny>,
        qfrc_bias: Bound<'_, PyAny>,
        actuator_force: Bound<'_, PyAny>,
        sensordata: Bound<'_, PyAny>,
        xpos: Bound<'_, PyAny>,
        xquat: Bound<'_, PyAny>,
        ctrl: Bound<'_, PyAny>,
        biasprm: Bound<'_, PyAny>,
    ) -> PyResult<()> {
        let l = self.header.layout;
        let src =
            |name: &str, a: &Bound<'_, PyAny>, region: Region| -> PyResult<(*const f64, usize)> {
                let (ptr, len) = array_ptr(name, a, false)?;
                if (len * 8) as u64 > region.size {
                    return Err(region_error(name, len * 8, region.size));
                }
                Ok((ptr as *const f64, len))
            };
        let nu = array_ptr("ctrl", &ctrl, true)?;
        if (nu.1 * 8) as u64 > l.q_target.size {
            return Err(region_error("ctrl", nu.1 * 8, l.q_target.size));
        }
        let bias = array_ptr("actuator_biasprm", &biasprm, true)?;
        let stride = if nu.1 == 0 { 0 } else { bias.1 / nu.1 };
        if nu.1 > 0 && (stride < 3 || stride * nu.1 != bias.1) {
            return Err(PyValueError::new_err(
                "actuator_biasprm must have shape (nu, k) with k >= 3",
            ));
        }
        self.bound = Some(BoundArrays {
            qpos: src("qpos", &qpos, l.qpos)?,
            qvel: src("qvel", &qvel, l.qvel)?,
            qfrc_bias: src("qfrc_bias", &qfrc_bias, l.qfrc_bias)?,
            actuator_force: src("actuator_force", &actuator_force, l.actuator_force)?,
            sensordata: src("sensordata", &sensordata, l.sensordata)?,
            xpos: src("xpos", &xpos, l.xpos)?,
            xquat: src("xquat", &xquat, l.xquat)?,
            ctrl: nu,
            biasprm: bias,
            biasprm_stride: stride,
            _owners: vec![
                qpos.unbind(),
                qvel.unbind(),
                qfrc_bias.unbind(),
                actuator_force.unbind(),
                sensordata.unbind(),
                xpos.unbind(),
                xquat.unbind(),
                ctrl.unbind(),
                biasprm.unbind(),
            ],
        });
        Ok(())
    }

    /// Hot path, once per control tick: copy the bound state into shared memory, publish it, wait for the
    /// command, and apply the LowCmd law to the bound arrays:
    /// `ctrl = τ_ff + kp·q* + kd·dq*`, `biasprm[:, 1] = −kp`, `biasprm[:, 2] = −kd`, so that MuJoCo's affine
    /// actuator computes `τ_ff + kp(q* − q) + kd(dq* − dq)` on every physics step, clipped to `forcerange`.
    ///
    /// Returns `(tick, decimation, flags, base_pose, base_velocity_delta, friction)` of the command.
    #[allow(clippy::too_many_arguments)]
    #[pyo3(signature = (state, copy_state=true))]
    fn exchange(
        &mut self,
        py: Python<'_>,
        state: (u64, f64, f64, u32, u32, u32, u32, u32, u32, u32, u32, u64),
        copy_state: bool,
    ) -> PyResult<(u64, u32, u32, [f64; 7], [f64; 6], f64)> {
        let bound = self
            .bound
            .as_ref()
            .ok_or_else(|| PyRuntimeError::new_err("call bind() before exchange()"))?;
        let l = self.header.layout;
        if copy_state {
            let base = self.base();
            let at = |r: Region| unsafe { base.add(r.offset as usize) };
            copy_into(at(l.qpos), l.qpos, bound.qpos);
            copy_into(at(l.qvel), l.qvel, bound.qvel);
            copy_into(at(l.qfrc_bias), l.qfrc_bias, bound.qfrc_bias);
            copy_into(at(l.actuator_force), l.actuator_force, bound.actuator_force);
            copy_into(at(l.sensordata), l.sensordata, bound.sensordata);
            copy_into(at(l.xpos), l.xpos, bound.xpos);
            copy_into(at(l.xquat), l.xquat, bound.xquat);
        }
        let (
            tick,
            time,
            sim_busy_s,
            nq,
            nv,
            nu,
            nbody,
            nsensordata,
            njacobian,
            ncon,
            warnings,
            image_tick,
        ) = state;
        self.write_state_header(StateHeader {
            tick,
            time,
            sim_busy_s,
            nq,
            nv,
            nu,
            nbody,
            nsensordata,
            njacobian,
            ncon,
            warnings,
            image_tick,
        });
        self.state_seq = self.state_seq.wrapping_add(1);
        signal::notify(&self.control().state, self.state_seq);
        self.wait_command(py)?;
        let command = self.read_command_header();
        let bound = self
            .bound
            .as_ref()
            .ok_or_else(|| PyRuntimeError::new_err("call bind() before exchange()"))?;
        let n = bound.ctrl.1;
        let base = self.base();
        // SAFETY: command regions hold max_nu ≥ n f64 (checked in bind); the policy process finished writing
        // them before it notified; ctrl/biasprm are live, writable MuJoCo arrays of the bound sizes.
        unsafe {
            let read = |r: Region| {
                std::slice::from_raw_parts(base.add(r.offset as usize) as *const f64, n)
            };
            let (q, dq, kp, kd, ff) = (
                read(l.q_target),
                read(l.dq_target),
                read(l.kp),
                read(l.kd),
                read(l.tau_ff),
            );
            let ctrl = std::slice::from_raw_parts_mut(bound.ctrl.0, n);
            let bias = std::slice::from_raw_parts_mut(bound.biasprm.0, bound.biasprm.1);
            for i in 0..n {
                ctrl[i] = ff[i] + kp[i] * q[i] + kd[i] * dq[i];
                bias[i * bound.biasprm_stride + 1] = -kp[i];
                bias[i * bound.biasprm_stride + 2] = -kd[i];
            }
        }
        Ok((
            command.tick,
            command.decimation,
            command.flags,
            command.base_pose,
            command.base_velocity_delta,
            command.friction,
        ))
    }
}

fn capacity_dict<'py>(py: Python<'py>, c: &layout::Capacity) -> PyResult<Bound<'py, PyDict>> {
    let dict = PyDict::new(py);
    dict.set_item("max_nq", c.max_nq)?;
    dict.set_item("max_nv", c.max_nv)?;
    dict.set_item("max_nu", c.max_nu)?;
    dict.set_item("max_nbody", c.max_nbody)?;
    dict.set_item("max_nsensordata", c.max_nsensordata)?;
    dict.set_item("max_jacobian_bodies", c.max_jacobian_bodies)?;
    dict.set_item("launch_bytes", c.launch_bytes)?;
    dict.set_item("handshake_bytes", c.handshake_bytes)?;
    dict.set_item("error_bytes", c.error_bytes)?;
    dict.set_item("image_width", c.image_width)?;
    dict.set_item("image_height", c.image_height)?;
    Ok(dict)
}

/// The layout this build computes for the default capacity (or the given image size), as
/// `{"protocol_version", "header_size", "total_size", "regions": {name: (offset, size)}}` — compared against
/// the Rust binary's `gaitgap layout --json` by the tests.
#[pyfunction]
#[pyo3(signature = (image_width=0, image_height=0))]
fn layout_report(
    py: Python<'_>,
    image_width: u32,
    image_height: u32,
) -> PyResult<Bound<'_, PyDict>> {
    let capacity = layout::Capacity {
        image_width,
        image_height,
        ..layout::Capacity::default()
    };
    let header = Header::new(capacity);
    let dict = PyDict::new(py);
    dict.set_item("protocol_version", layout::PROTOCOL_VERSION)?;
    dict.set_item("header_size", header.header_size)?;
    dict.set_item("total_size", header.total_size)?;
    dict.set_item("state_header_size", std::mem::size_of::<StateHeader>())?;
    dict.set_item("command_header_size", std::mem::size_of::<CommandHeader>())?;
    dict.set_item("control_size", std::mem::size_of::<Control>())?;
    let regions = PyDict::new(py);
    for (name, region) in header.layout.fields() {
        regions.set_item(name, (region.offset, region.size))?;
    }
    dict.set_item("regions", regions)?;
    dict.set_item("capacity", capacity_dict(py, &capacity)?)?;
    Ok(dict)
}

#[pymodule]
fn gaitgap_bridge(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<Segment>()?;
    m.add_function(wrap_pyfunction!(layout_report, m)?)?;
    m.add("PROTOCOL_VERSION", layout::PROTOCOL_VERSION)?;
    m.add("MAGIC", layout::MAGIC.to_vec())?;
    m.add("STATUS_ATTACHED", layout::sim_status::ATTACHED)?;
    m.add("STATUS_READY", layout::sim_status::READY)?;
    m.add("STATUS_EXITED", layout::sim_status::EXITED)?;
    m.add("STATUS_FAILED", layout::sim_status::FAILED)?;
    m.add("QUIT", layout::command_flags::QUIT)?;
    m.add("RESET_HOME", layout::command_flags::RESET_HOME)?;
    m.add("SET_BASE_POSE", layout::command_flags::SET_BASE_POSE)?;
    m.add(
        "ADD_BASE_VELOCITY",
        layout::command_flags::ADD_BASE_VELOCITY,
    )?;
    m.add("RENDER", layout::command_flags::RENDER)?;
    m.add("SET_FRICTION", layout::command_flags::SET_FRICTION)?;
    Ok(())
}
