//! The shared-memory segment, created exclusively by the policy process.
//!
//! Created in `/dev/shm` with `O_CREAT | O_EXCL` and mode 0600 under an unguessable name
//! (`/gaitgap-<pid>-<128 random bits>`), space reserved with `posix_fallocate` so a full `/dev/shm` is an error
//! here rather than a `SIGBUS` later, and unlinked when the [`Segment`] is dropped (normal end, error, and —
//! through the interrupt flag every wait checks — Ctrl-C). Access to regions goes through copies so no Rust
//! reference ever aliases memory the other process writes.

use std::ffi::CString;
use std::sync::atomic::Ordering;

use super::error::BridgeError;
use super::layout::{Capacity, CommandHeader, Control, Header, Region, StateHeader};

/// A mapped segment. Unlinked and unmapped on drop.
#[derive(Debug)]
pub struct Segment {
    name: String,
    ptr: *mut u8,
    len: usize,
    header: Header,
}

// SAFETY: the mapping is owned by this value; it is only read or written through `&self`/`&mut self`
// methods that copy, so moving it to another thread is sound.
unsafe impl Send for Segment {}

fn random_suffix() -> Result<String, BridgeError> {
    let mut bytes = [0u8; 16];
    getrandom::fill(&mut bytes).map_err(|e| BridgeError::Random(e.to_string()))?;
    Ok(bytes.iter().map(|b| format!("{b:02x}")).collect())
}

impl Segment {
    /// Creates and maps a fresh segment for `capacity`, with its header and a zeroed body.
    pub fn create(capacity: Capacity) -> Result<Segment, BridgeError> {
        let header = Header::new(capacity);
        let name = format!("/gaitgap-{}-{}", std::process::id(), random_suffix()?);
        let c_name =
            CString::new(name.clone()).map_err(|_| BridgeError::Random("NUL in name".into()))?;
        let len = header.total_size as usize;
        // SAFETY: libc calls on a valid NUL-terminated name; each result is checked before use.
        let fd = unsafe {
            libc::shm_open(
                c_name.as_ptr(),
                libc::O_CREAT | libc::O_EXCL | libc::O_RDWR,
                0o600 as libc::mode_t,
            )
        };
        if fd < 0 {
            return Err(BridgeError::ShmCreate {
                name,
                source: std::io::Error::last_os_error(),
            });
        }
        let fail = |name: &str, fd: i32, err: BridgeError| {
            // SAFETY: fd is open and the name was created by us.
            unsafe {
                libc::close(fd);
                libc::shm_unlink(CString::new(name).unwrap_or_default().as_ptr());
            }
            err
        };
        // Explicit even though umask can only remove bits: the mode is part of the contract.
        // SAFETY: fd is open.
        if unsafe { libc::fchmod(fd, 0o600) } != 0 {
            let source = std::io::Error::last_os_error();
            return Err(fail(
                &name,
                fd,
                BridgeError::ShmCreate {
                    name: name.clone(),
                    source,
                },
            ));
        }
        // SAFETY: fd is open; len fits off_t.
        let rc = unsafe { libc::posix_fallocate(fd, 0, len as libc::off_t) };
        if rc != 0 {
            let err = BridgeError::ShmNoSpace {
                needed_bytes: len as u64,
                source: std::io::Error::from_raw_os_error(rc),
            };
            return Err(fail(&name, fd, err));
        }
        // SAFETY: mapping `len` bytes of an open fd we just sized.
        let ptr = unsafe {
            libc::mmap(
                std::ptr::null_mut(),
                len,
                libc::PROT_READ | libc::PROT_WRITE,
                libc::MAP_SHARED,
                fd,
                0,
            )
        };
        // SAFETY: the mapping (if any) keeps the object alive; the fd is no longer needed.
        unsafe { libc::close(fd) };
        if ptr == libc::MAP_FAILED {
            let source = std::io::Error::last_os_error();
            // SAFETY: unlinking the name we created.
            unsafe { libc::shm_unlink(c_name.as_ptr()) };
            return Err(BridgeError::ShmCreate { name, source });
        }
        let segment = Segment {
            name,
            ptr: ptr.cast(),
            len,
            header,
        };
        // SAFETY: fresh mapping of `len` ≥ size_of::<Header>() bytes, page aligned; fallocate zeroed the body.
        unsafe { std::ptr::write(segment.ptr as *mut Header, header) };
        Ok(segment)
    }

    /// The name to pass to the sim (starts with `/`).
    pub fn name(&self) -> &str {
        &self.name
    }

    /// Where the segment appears in the file system.
    pub fn path(&self) -> std::path::PathBuf {
        std::path::Path::new("/dev/shm").join(self.name.trim_start_matches('/'))
    }

    /// The header this segment was created with.
    pub fn header(&self) -> &Header {
        &self.header
    }

    /// The shared control block (atomics only).
    pub fn control(&self) -> &Control {
        // SAFETY: inside the mapping, 64-byte aligned, and made only of atomics, which both processes may
        // access concurrently.
        unsafe { &*(self.ptr.add(self.header.layout.control.offset as usize) as *const Control) }
    }

    fn region_ptr(&self, region: Region) -> *mut u8 {
        // SAFETY: layout regions lie inside the mapping by construction (`Layout::compute`).
        unsafe { self.ptr.add(region.offset as usize) }
    }

    /// Writes the launch request. Must happen before the sim is spawned.
    pub fn write_launch(&mut self, text: &str) -> Result<(), BridgeError> {
        let region = self.header.layout.launch;
        if text.len() > region.size as usize {
            return Err(BridgeError::LaunchTooLarge {
                bytes: text.len(),
                capacity: region.size as usize,
            });
        }
        // SAFETY: in bounds (checked); the sim does not exist yet.
        unsafe {
            std::ptr::copy_nonoverlapping(text.as_ptr(), self.region_ptr(region), text.len())
        };
        self.control()
            .lifecycle
            .launch_len
            .store(text.len() as u32, Ordering::Release);
        Ok(())
    }

    fn read_text(&self, region: Region, len: u32) -> String {
        let len = (len as usize).min(region.size as usize);
        let mut bytes = vec![0u8; len];
        // SAFETY: in bounds; the writer published `len` with Release before we loaded it with Acquire.
        unsafe { std::ptr::copy_nonoverlapping(self.region_ptr(region), bytes.as_mut_ptr(), len) };
        String::from_utf8_lossy(&bytes).into_owned()
    }

    /// The handshake text the sim wrote (empty before it did).
    pub fn handshake_text(&self) -> String {
        let len = self
            .control()
            .lifecycle
            .handshake_len
            .load(Ordering::Acquire);
        self.read_text(self.header.layout.handshake, len)
    }

    /// The sim's fatal error text (empty if none).
    pub fn error_text(&self) -> String {
        let len = self.control().lifecycle.error_len.load(Ordering::Acquire);
        self.read_text(self.header.layout.error, len)
    }

    /// Reads the state scalars. Call only after the state sequence number changed.
    pub fn read_state_header(&self) -> StateHeader {
        // SAFETY: in bounds and aligned; the sim finished writing before it published.
        unsafe {
            std::ptr::read_volatile(
                self.region_ptr(self.header.layout.state_header) as *const StateHeader
            )
        }
    }

    /// Copies `out.len()` f64 from the start of `region`.
    pub fn read_f64(&self, region: Region, out: &mut [f64]) -> Result<(), BridgeError> {
        let bytes = std::mem::size_of_val(out);
        if bytes as u64 > region.size {
            return Err(BridgeError::RegionOverflow {
                bytes,
                capacity: region.size as usize,
            });
        }
        // SAFETY: in bounds (checked), aligned, not aliased by a Rust reference.
        unsafe {
            std::ptr::copy_nonoverlapping(
                self.region_ptr(region) as *const f64,
                out.as_mut_ptr(),
                out.len(),
            )
        };
        Ok(())
    }

    /// Copies `data` to the start of `region`.
    pub fn write_f64(&mut self, region: Region, data: &[f64]) -> Result<(), BridgeError> {
        let bytes = std::mem::size_of_val(data);
        if bytes as u64 > region.size {
            return Err(BridgeError::RegionOverflow {
                bytes,
                capacity: region.size as usize,
            });
        }
        // SAFETY: in bounds (checked), aligned; the sim does not read command regions until we notify.
        unsafe {
            std::ptr::copy_nonoverlapping(
                data.as_ptr(),
                self.region_ptr(region) as *mut f64,
                data.len(),
            )
        };
        Ok(())
    }

    /// Copies `out.len()` bytes from the start of `region`.
    pub fn read_bytes(&self, region: Region, out: &mut [u8]) -> Result<(), BridgeError> {
        if out.len() as u64 > region.size {
            return Err(BridgeError::RegionOverflow {
                bytes: out.len(),
                capacity: region.size as usize,
            });
        }
        // SAFETY: in bounds (checked).
        unsafe {
            std::ptr::copy_nonoverlapping(self.region_ptr(region), out.as_mut_ptr(), out.len())
        };
        Ok(())
    }

    /// Writes the command scalars.
    pub fn write_command_header(&mut self, command: &CommandHeader) {
        // SAFETY: in bounds and aligned; the sim reads it only after we notify.
        unsafe {
            std::ptr::write_volatile(
                self.region_ptr(self.header.layout.command_header) as *mut CommandHeader,
                *command,
            )
        };
    }

    /// Overwrites the first `bytes.len()` bytes of the segment. Only for tests that corrupt a header on purpose.
    #[doc(hidden)]
    pub fn overwrite_prefix_for_test(&mut self, offset: usize, bytes: &[u8]) {
        let end = (offset + bytes.len()).min(std::mem::size_of::<Header>());
        let bytes = &bytes[..end.saturating_sub(offset)];
        // SAFETY: within the header, which lies inside the mapping.
        unsafe { std::ptr::copy_nonoverlapping(bytes.as_ptr(), self.ptr.add(offset), bytes.len()) };
    }
}

impl Drop for Segment {
    fn drop(&mut self) {
        // SAFETY: unmapping our own mapping once, and unlinking the name we created. Errors (already
        // unlinked) are irrelevant at this point.
        unsafe {
            libc::munmap(self.ptr.cast(), self.len);
            if let Ok(c_name) = CString::new(self.name.clone()) {
                libc::shm_unlink(c_name.as_ptr());
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::os::unix::fs::PermissionsExt;

    #[test]
    fn created_with_mode_0600_and_unlinked_on_drop() {
        let segment = Segment::create(Capacity::default()).expect("create");
        let path = segment.path();
        let mode = std::fs::metadata(&path)
            .expect("exists")
            .permissions()
            .mode();
        assert_eq!(mode & 0o777, 0o600);
        assert!(segment.name().len() > 40, "name carries 128 random bits");
        drop(segment);
        assert!(!path.exists());
    }

    #[test]
    fn header_round_trips_and_regions_are_checked() {
        let mut segment = Segment::create(Capacity::default()).expect("create");
        // SAFETY (test): reading the header we wrote.
        let header = unsafe { std::ptr::read(segment.ptr as *const Header) };
        assert_eq!(header.validate(segment.len as u64), Ok(()));
        let qpos = segment.header().layout.qpos;
        segment.write_f64(qpos, &[1.0, 2.0]).expect("fits");
        let mut out = [0.0; 2];
        segment.read_f64(qpos, &mut out).expect("fits");
        assert_eq!(out, [1.0, 2.0]);
        let too_many = vec![0.0; 10_000];
        assert!(matches!(
            segment.write_f64(qpos, &too_many),
            Err(BridgeError::RegionOverflow { .. })
        ));
    }
}
