//! A mapped segment: the shared memory, the header both sides agreed on, and typed access to its regions.
//!
//! Regions are only copied in and out through raw pointers, never borrowed as Rust references, so nothing
//! here aliases memory the other process writes; the one exception is the [`Control`] block, which is made of
//! atomics. Who writes a region when is the lockstep protocol's business (see `docs/architecture.md`): the
//! copies here are plain, the ordering comes from the sequence counters in [`crate::signal`].

use core::mem::size_of;
use core::sync::atomic::{AtomicU32, Ordering};

use crate::control::{sim_status, Control};
use crate::error::WireError;
use crate::layout::{Capacity, Header, Layout, Region};
use crate::shm::SharedMemory;
use crate::tick::{CommandHeader, StateHeader};

/// The regions that hold text, each with its length word in the lifecycle block.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TextRegion {
    /// The launch request (JSON), written by the policy process before it spawns the sim.
    Launch,
    /// The handshake (JSON), written once by the sim; published with the first state.
    Handshake,
    /// The sim's fatal error text; write it with [`MappedSegment::write_error`].
    Error,
}

/// A segment mapped by this process: created (and unlinked on drop) by the policy process, or attached by the
/// sim after validating its header.
#[derive(Debug)]
pub struct MappedSegment {
    memory: SharedMemory,
    header: Header,
}

impl MappedSegment {
    /// Creates `name` exclusively (mode 0600, space reserved and zeroed), sized for `capacity`, and writes its
    /// header. The name is unlinked when the value is dropped.
    pub fn create(name: &str, capacity: Capacity) -> Result<MappedSegment, WireError> {
        let header = Header::new(capacity);
        let memory = SharedMemory::create(name, header.total_size as usize)?;
        // SAFETY: a fresh, page-aligned mapping of total_size ≥ size_of::<Header>() bytes that no other process
        // has attached yet.
        unsafe { memory.as_ptr().cast::<Header>().write(header) };
        Ok(MappedSegment { memory, header })
    }

    /// Opens and maps `name`, and validates its header against this build; a mismatch names both values.
    pub fn attach(name: &str) -> Result<MappedSegment, WireError> {
        let memory = SharedMemory::open(name, size_of::<Header>())?;
        // SAFETY: the mapping holds at least a Header (checked by `open`) and is page aligned; it is read by
        // value, and any bytes are a valid Header (integers and byte arrays only).
        let header = unsafe { memory.as_ptr().cast::<Header>().read() };
        header
            .validate(memory.len() as u64)
            .map_err(|problem| WireError::Refused {
                name: name.to_owned(),
                problem,
            })?;
        Ok(MappedSegment { memory, header })
    }

    /// The header (as written by this process, or as validated on attach).
    pub fn header(&self) -> &Header {
        &self.header
    }

    /// Every region's offset and size.
    pub fn layout(&self) -> &Layout {
        &self.header.layout
    }

    /// Bytes mapped.
    pub fn mapped_len(&self) -> usize {
        self.memory.len()
    }

    /// The shared control block.
    pub fn control(&self) -> &Control {
        // SAFETY: the control region lies inside the mapping (computed or validated layout), is 64-byte aligned
        // and holds only atomics, which both processes may use concurrently; the borrow keeps the mapping alive.
        unsafe { &*self.start_of(self.header.layout.control).cast::<Control>() }
    }

    fn start_of(&self, region: Region) -> *mut u8 {
        // Every region of a computed or validated layout lies inside the mapping; callers check lengths.
        self.memory.as_ptr().wrapping_add(region.offset as usize)
    }

    /// A pointer to `count` values of `T` at the start of `region`, if they fit. For zero-copy views.
    pub fn checked_ptr<T>(&self, region: Region, count: usize) -> Result<*mut T, WireError> {
        let bytes = (count as u64).saturating_mul(size_of::<T>() as u64);
        if bytes > region.size {
            return Err(WireError::RegionOverflow {
                region: self.header.layout.name_of(region),
                bytes,
                capacity: region.size,
            });
        }
        // Regions start on 64-byte boundaries, enough for any `T` that crosses the wire.
        Ok(self.start_of(region).cast())
    }

    /// Copies `out.len()` values from the start of `region`.
    pub fn read_f64(&self, region: Region, out: &mut [f64]) -> Result<(), WireError> {
        self.copy_out(region, out)
    }

    /// Copies `data` to the start of `region`.
    pub fn write_f64(&self, region: Region, data: &[f64]) -> Result<(), WireError> {
        self.copy_in(region, data)
    }

    /// Copies `out.len()` bytes from the start of `region`.
    pub fn read_bytes(&self, region: Region, out: &mut [u8]) -> Result<(), WireError> {
        self.copy_out(region, out)
    }

    /// Copies `data` to the start of `region`.
    pub fn write_bytes(&self, region: Region, data: &[u8]) -> Result<(), WireError> {
        self.copy_in(region, data)
    }

    fn copy_out<T: Copy>(&self, region: Region, out: &mut [T]) -> Result<(), WireError> {
        let source = self.checked_ptr::<T>(region, out.len())?;
        // SAFETY: in bounds and aligned (checked); the mapping never overlaps process-private memory.
        unsafe { core::ptr::copy_nonoverlapping(source, out.as_mut_ptr(), out.len()) };
        Ok(())
    }

    fn copy_in<T: Copy>(&self, region: Region, data: &[T]) -> Result<(), WireError> {
        let target = self.checked_ptr::<T>(region, data.len())?;
        // SAFETY: as in `copy_out`.
        unsafe { core::ptr::copy_nonoverlapping(data.as_ptr(), target, data.len()) };
        Ok(())
    }

    /// The state scalars. Read only after the state sequence number changed.
    pub fn read_state_header(&self) -> StateHeader {
        self.read_record(self.header.layout.state_header)
    }

    /// Writes the state scalars (the sim, before it publishes).
    pub fn write_state_header(&self, state: &StateHeader) {
        self.write_record(self.header.layout.state_header, state);
    }

    /// The command scalars. Read only after the command sequence number changed.
    pub fn read_command_header(&self) -> CommandHeader {
        self.read_record(self.header.layout.command_header)
    }

    /// Writes the command scalars (the policy process, before it publishes).
    pub fn write_command_header(&self, command: &CommandHeader) {
        self.write_record(self.header.layout.command_header, command);
    }

    fn read_record<T: Copy>(&self, region: Region) -> T {
        debug_assert!(size_of::<T>() as u64 <= region.size);
        // SAFETY: `region` is the one the layout sized for a `T`, inside the mapping and 64-byte aligned; the
        // records hold only numbers, so any bytes are a valid `T`. Volatile: the other process writes here.
        unsafe { core::ptr::read_volatile(self.start_of(region).cast::<T>()) }
    }

    fn write_record<T: Copy>(&self, region: Region, value: &T) {
        debug_assert!(size_of::<T>() as u64 <= region.size);
        // SAFETY: as in `read_record`.
        unsafe { core::ptr::write_volatile(self.start_of(region).cast::<T>(), *value) };
    }

    /// The region of `text` and its length word.
    fn text_parts(&self, text: TextRegion) -> (Region, &AtomicU32) {
        let (layout, lifecycle) = (&self.header.layout, &self.control().lifecycle);
        match text {
            TextRegion::Launch => (layout.launch, &lifecycle.launch_len),
            TextRegion::Handshake => (layout.handshake, &lifecycle.handshake_len),
            TextRegion::Error => (layout.error, &lifecycle.error_len),
        }
    }

    /// Writes `text` into its region and publishes its length (Release; readers load it with Acquire).
    pub fn write_text(&self, which: TextRegion, text: &str) -> Result<(), WireError> {
        let (region, length) = self.text_parts(which);
        self.write_bytes(region, text.as_bytes())?;
        // Fits: regions are sized from u32 capacities.
        length.store(text.len() as u32, Ordering::Release);
        Ok(())
    }

    /// The text last written into its region (empty before any).
    pub fn text(&self, which: TextRegion) -> String {
        let (region, length) = self.text_parts(which);
        let len = (length.load(Ordering::Acquire) as u64).min(region.size) as usize;
        let mut bytes = vec![0u8; len];
        match self.read_bytes(region, &mut bytes) {
            Ok(()) => String::from_utf8_lossy(&bytes).into_owned(),
            // Unreachable: the length is clamped to the region.
            Err(_) => String::new(),
        }
    }

    /// Writes a fatal error text, cut to the region at a character boundary, and marks the sim as failed.
    pub fn write_error(&self, text: &str) {
        let mut len = text.len().min(self.header.layout.error.size as usize);
        while !text.is_char_boundary(len) {
            len -= 1;
        }
        // Cannot overflow: cut to the region above.
        if self.write_text(TextRegion::Error, &text[..len]).is_ok() {
            self.control()
                .lifecycle
                .sim_status
                .store(sim_status::FAILED, Ordering::Release);
        }
    }

    /// Overwrites header bytes at `offset` (cut to the header). Only for tests that corrupt a header on purpose.
    #[doc(hidden)]
    pub fn overwrite_header_for_test(&self, offset: usize, bytes: &[u8]) {
        let end = (offset + bytes.len()).min(size_of::<Header>());
        let bytes = &bytes[..end.saturating_sub(offset)];
        // SAFETY: within the header, which lies inside the mapping.
        unsafe {
            core::ptr::copy_nonoverlapping(
                bytes.as_ptr(),
                self.memory.as_ptr().add(offset),
                bytes.len(),
            )
        };
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::error::HeaderProblem;
    use crate::layout::PROTOCOL_VERSION;
    use std::os::unix::fs::PermissionsExt;
    use std::path::PathBuf;
    use std::sync::atomic::AtomicUsize;

    fn unique_name() -> String {
        static NEXT: AtomicUsize = AtomicUsize::new(0);
        let n = NEXT.fetch_add(1, Ordering::Relaxed);
        format!("/gaitgap-wire-test-{}-{n}", std::process::id())
    }

    fn path_of(name: &str) -> PathBuf {
        PathBuf::from("/dev/shm").join(name.trim_start_matches('/'))
    }

    /// The size of the filesystem holding /dev/shm, in bytes (0 if unknown or unlimited).
    fn shm_filesystem_bytes() -> u64 {
        let path = std::ffi::CString::new("/dev/shm").expect("no NUL");
        // SAFETY: an all-zero statvfs is a valid value for statvfs to overwrite.
        let mut stats: libc::statvfs = unsafe { std::mem::zeroed() };
        // SAFETY: a NUL-terminated path and a pointer to a live local.
        if unsafe { libc::statvfs(path.as_ptr(), &mut stats) } != 0 {
            return 0;
        }
        stats.f_blocks as u64 * stats.f_frsize as u64
    }

    #[test]
    fn a_segment_larger_than_dev_shm_is_refused_naming_the_size_needed() {
        let shm_bytes = shm_filesystem_bytes();
        if shm_bytes == 0 {
            eprintln!("skipped: /dev/shm reports no size, so there is no limit to exceed");
            return;
        }
        // Camera regions (7 bytes a pixel) one and a half times the whole filesystem: tmpfs refuses such a
        // reservation at once, without touching memory.
        let width = 1u32 << 16;
        let height = u32::try_from(shm_bytes * 3 / 2 / 7 / u64::from(width) + 1).expect("fits");
        let capacity = Capacity {
            image_width: width,
            image_height: height,
            ..Capacity::default()
        };
        let name = unique_name();
        let error = MappedSegment::create(&name, capacity).unwrap_err();
        let needed = Header::new(capacity).total_size;
        assert!(
            matches!(error, WireError::NoSpace { needed_bytes, .. } if needed_bytes == needed),
            "{error:?}"
        );
        let message = error.to_string();
        assert!(
            message.contains(&needed.to_string()) && message.contains("--shm-size"),
            "{message}"
        );
        assert!(!path_of(&name).exists(), "a refused segment leaves no file");
    }

    #[test]
    fn created_with_mode_0600_unlinked_on_drop_and_never_twice() {
        let name = unique_name();
        let segment = MappedSegment::create(&name, Capacity::default()).expect("create");
        let mode = std::fs::metadata(path_of(&name))
            .expect("exists")
            .permissions()
            .mode();
        assert_eq!(mode & 0o777, 0o600);
        assert!(matches!(
            MappedSegment::create(&name, Capacity::default()),
            Err(WireError::Create { .. })
        ));
        assert!(
            path_of(&name).exists(),
            "a refused second create leaves the first alone"
        );
        drop(segment);
        assert!(!path_of(&name).exists());
    }

    #[test]
    fn attached_side_sees_what_the_creator_writes_and_back() {
        let name = unique_name();
        let creator = MappedSegment::create(&name, Capacity::default()).expect("create");
        creator
            .write_text(TextRegion::Launch, "{\"robot\": \"h1\"}")
            .expect("fits");
        let sim = MappedSegment::attach(&name).expect("attach");
        assert_eq!(sim.header(), creator.header());
        assert_eq!(sim.text(TextRegion::Launch), "{\"robot\": \"h1\"}");

        let state = StateHeader {
            tick: 3,
            time: 0.25,
            nq: 7,
            image_tick: u64::MAX,
            ..StateHeader::default()
        };
        sim.write_state_header(&state);
        sim.write_f64(sim.layout().qpos, &[1.0, 2.0]).expect("fits");
        assert_eq!(creator.read_state_header(), state);
        let mut qpos = [0.0; 2];
        creator
            .read_f64(creator.layout().qpos, &mut qpos)
            .expect("fits");
        assert_eq!(qpos, [1.0, 2.0]);

        let command = CommandHeader {
            decimation: 4,
            friction: 0.5,
            base_pose: [1.0, 2.0, 3.0, 1.0, 0.0, 0.0, 0.0],
            ..CommandHeader::default()
        };
        creator.write_command_header(&command);
        assert_eq!(sim.read_command_header(), command);

        // 3-byte units put the 65 536-byte cut inside an `ä`: the text ends one byte earlier, still UTF-8.
        sim.write_error(&"äa".repeat(30_000));
        let error = creator.text(TextRegion::Error);
        assert_eq!(error.len(), 65_535);
        assert!(error.ends_with('a'));
        assert_eq!(
            creator
                .control()
                .lifecycle
                .sim_status
                .load(Ordering::Acquire),
            sim_status::FAILED
        );
    }

    #[test]
    fn overflowing_a_region_is_an_error_naming_it() {
        let segment = MappedSegment::create(&unique_name(), Capacity::default()).expect("create");
        let too_many = vec![0.0; 10_000];
        let error = segment
            .write_f64(segment.layout().qpos, &too_many)
            .expect_err("qpos holds 128");
        assert!(matches!(
            error,
            WireError::RegionOverflow {
                region: "qpos",
                bytes: 80_000,
                capacity: 1024
            }
        ));
        assert!(matches!(
            segment.write_text(TextRegion::Launch, &"x".repeat(70_000)),
            Err(WireError::RegionOverflow {
                region: "launch",
                ..
            })
        ));
    }

    #[test]
    fn attach_refuses_another_version_naming_both_and_a_missing_name() {
        let name = unique_name();
        let creator = MappedSegment::create(&name, Capacity::default()).expect("create");
        creator.overwrite_header_for_test(8, &(PROTOCOL_VERSION + 5).to_le_bytes());
        let error = MappedSegment::attach(&name).expect_err("refused");
        assert!(matches!(
            error,
            WireError::Refused {
                problem: HeaderProblem::Version { found, expected },
                ..
            } if found == PROTOCOL_VERSION + 5 && expected == PROTOCOL_VERSION
        ));
        let message = error.to_string();
        assert!(
            message.contains(&name)
                && message.contains(&format!("version {}", PROTOCOL_VERSION + 5))
        );
        assert!(matches!(
            MappedSegment::attach("/gaitgap-wire-test-does-not-exist"),
            Err(WireError::Open { .. })
        ));
    }
}
