//! The policy process's segment: a [`MappedSegment`] under a fresh, unguessable name.
//!
//! The name is `/gaitgap-<pid>-<128 random bits>`; creation (exclusive, mode 0600, space reserved), copies and
//! unlinking on drop (normal end, error, and — through the interrupt flag every wait checks — Ctrl-C) are the
//! wire crate's. A segment also holds an advisory lock on its own file while it lives, and the first segment a
//! process creates removes those that killed runs left behind (see [`super::stale`]).

use gaitgap_wire::{
    Capacity, CommandHeader, Control, Header, MappedSegment, Region, StateHeader, TextRegion,
};

use super::error::BridgeError;

/// A mapped segment. Unlinked and unmapped on drop.
#[derive(Debug)]
pub struct Segment {
    name: String,
    mapped: MappedSegment,
    /// Held for the segment's life: tells [`super::stale`] that its owner is alive, whatever its pid looks like.
    _owner_lock: std::fs::File,
}

/// Once per process, before its first segment: the segments of runs that died without unlinking theirs go.
static STALE_SWEEP: std::sync::Once = std::sync::Once::new();

fn random_suffix() -> Result<String, BridgeError> {
    let mut bytes = [0u8; 16];
    getrandom::fill(&mut bytes).map_err(|e| BridgeError::Random(e.to_string()))?;
    Ok(bytes.iter().map(|b| format!("{b:02x}")).collect())
}

/// Where the shared-memory object `name` (starting with `/`) appears in the file system.
fn shm_path(name: &str) -> std::path::PathBuf {
    std::path::Path::new(super::stale::SHM_DIR).join(name.trim_start_matches('/'))
}

impl Segment {
    /// Creates and maps a fresh segment for `capacity`, with its header and a zeroed body.
    pub fn create(capacity: Capacity) -> Result<Segment, BridgeError> {
        STALE_SWEEP.call_once(|| {
            super::stale::remove_stale_segments();
        });
        let name = format!("/gaitgap-{}-{}", std::process::id(), random_suffix()?);
        let mapped = MappedSegment::create(&name, capacity)?;
        let path = shm_path(&name);
        let lock_error = |source| BridgeError::SegmentLock {
            path: path.clone(),
            source,
        };
        let owner_lock = std::fs::File::open(&path).map_err(lock_error)?;
        owner_lock.try_lock().map_err(|e| {
            lock_error(match e {
                std::fs::TryLockError::Error(source) => source,
                std::fs::TryLockError::WouldBlock => std::io::ErrorKind::WouldBlock.into(),
            })
        })?;
        Ok(Segment {
            name,
            mapped,
            _owner_lock: owner_lock,
        })
    }

    /// The name to pass to the sim (starts with `/`).
    pub fn name(&self) -> &str {
        &self.name
    }

    /// Where the segment appears in the file system.
    pub fn path(&self) -> std::path::PathBuf {
        shm_path(&self.name)
    }

    /// The header this segment was created with.
    pub fn header(&self) -> &Header {
        self.mapped.header()
    }

    /// The shared control block (atomics only).
    pub fn control(&self) -> &Control {
        self.mapped.control()
    }

    /// Writes the launch request. Must happen before the sim is spawned.
    pub fn write_launch(&mut self, text: &str) -> Result<(), BridgeError> {
        Ok(self.mapped.write_text(TextRegion::Launch, text)?)
    }

    /// The handshake text the sim wrote (empty before it did).
    pub fn handshake_text(&self) -> String {
        self.mapped.text(TextRegion::Handshake)
    }

    /// The sim's fatal error text (empty if none).
    pub fn error_text(&self) -> String {
        self.mapped.text(TextRegion::Error)
    }

    /// Reads the state scalars. Call only after the state sequence number changed.
    pub fn read_state_header(&self) -> StateHeader {
        self.mapped.read_state_header()
    }

    /// Copies `out.len()` f64 from the start of `region`.
    pub fn read_f64(&self, region: Region, out: &mut [f64]) -> Result<(), BridgeError> {
        Ok(self.mapped.read_f64(region, out)?)
    }

    /// Copies `data` to the start of `region`. The sim does not read command regions until we notify.
    pub fn write_f64(&mut self, region: Region, data: &[f64]) -> Result<(), BridgeError> {
        Ok(self.mapped.write_f64(region, data)?)
    }

    /// Copies `out.len()` bytes from the start of `region`.
    pub fn read_bytes(&self, region: Region, out: &mut [u8]) -> Result<(), BridgeError> {
        Ok(self.mapped.read_bytes(region, out)?)
    }

    /// Writes the command scalars.
    pub fn write_command_header(&mut self, command: &CommandHeader) {
        self.mapped.write_command_header(command);
    }

    /// Overwrites header bytes at `offset`. Only for tests that corrupt a header on purpose.
    #[doc(hidden)]
    pub fn overwrite_prefix_for_test(&mut self, offset: usize, bytes: &[u8]) {
        self.mapped.overwrite_header_for_test(offset, bytes);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::os::unix::fs::PermissionsExt;

    #[test]
    fn created_with_mode_0600_under_a_random_name_and_unlinked_on_drop() {
        let segment = Segment::create(Capacity::default()).expect("create");
        let other = Segment::create(Capacity::default()).expect("create");
        let path = segment.path();
        let mode = std::fs::metadata(&path)
            .expect("exists")
            .permissions()
            .mode();
        assert_eq!(mode & 0o777, 0o600);
        assert!(segment.name().len() > 40, "name carries 128 random bits");
        assert_ne!(segment.name(), other.name());
        drop(segment);
        assert!(!path.exists());
    }

    #[test]
    fn copies_are_checked_against_their_region() {
        let mut segment = Segment::create(Capacity::default()).expect("create");
        let qpos = segment.header().layout.qpos;
        segment.write_f64(qpos, &[1.0, 2.0]).expect("fits");
        let mut out = [0.0; 2];
        segment.read_f64(qpos, &mut out).expect("fits");
        assert_eq!(out, [1.0, 2.0]);
        let too_many = vec![0.0; 10_000];
        assert!(matches!(
            segment.write_f64(qpos, &too_many),
            Err(BridgeError::Wire(
                gaitgap_wire::WireError::RegionOverflow { .. }
            ))
        ));
    }
}
