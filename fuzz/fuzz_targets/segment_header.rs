//! The shared-memory header the sim validates on attach. Inputs are either raw segment bytes, or a header that
//! this build writes for fuzzed capacities, then damaged in a few bytes and mapped at a fuzzed size; the second
//! form reaches the checks behind the magic and version. Property: attach refuses with a typed problem or
//! accepts, and an accepted header's regions all lie inside the mapping (so no later access leaves it).
#![no_main]

use std::sync::atomic::{AtomicU64, Ordering};

use gaitgap_wire::{Capacity, Header, MappedSegment, TextRegion};
use libfuzzer_sys::arbitrary::{self, Arbitrary};
use libfuzzer_sys::fuzz_target;

/// Segments are written to /dev/shm, so a mapping is capped here.
const MAX_SEGMENT_BYTES: u64 = 1 << 20;

#[derive(Arbitrary, Debug)]
enum Input {
    Raw(Vec<u8>),
    Damaged {
        capacity: [u32; 12],
        /// Narrow the capacities to sizes a real model has (most of the time), or keep them as drawn.
        small: bool,
        damage: Vec<(u16, u8)>,
        size_delta: i32,
    },
}

static COUNTER: AtomicU64 = AtomicU64::new(0);

fn segment_bytes(input: Input) -> Option<Vec<u8>> {
    match input {
        Input::Raw(bytes) => Some(bytes),
        Input::Damaged {
            capacity: c,
            small,
            damage,
            size_delta,
        } => {
            let narrow = |x: u32| if small { x % 4096 } else { x };
            let capacity = Capacity {
                max_nq: narrow(c[0]),
                max_nv: narrow(c[1]),
                max_nu: narrow(c[2]),
                max_nbody: narrow(c[3]),
                max_nsensordata: narrow(c[4]),
                max_jacobian_bodies: narrow(c[5]) % 16,
                launch_bytes: narrow(c[6]),
                handshake_bytes: narrow(c[7]),
                error_bytes: narrow(c[8]),
                image_width: narrow(c[9]) % 64,
                image_height: narrow(c[10]) % 64,
                reserved: c[11],
            };
            let header = Header::new(capacity);
            let size = (header.total_size as i64).saturating_add(i64::from(size_delta));
            let size = u64::try_from(size).ok()?.min(MAX_SEGMENT_BYTES);
            let header_len = size_of::<Header>();
            let mut bytes = vec![0u8; (size as usize).max(header_len)];
            // SAFETY: `bytes` holds at least a Header; the header is plain integers and byte arrays, and is
            // written unaligned into a byte buffer.
            unsafe { bytes.as_mut_ptr().cast::<Header>().write_unaligned(header) };
            for (at, byte) in damage {
                let at = usize::from(at) % header_len;
                bytes[at] = byte;
            }
            bytes.truncate(size as usize);
            Some(bytes)
        }
    }
}

fuzz_target!(|input: Input| {
    let Some(bytes) = segment_bytes(input) else {
        return;
    };
    let name = format!(
        "/gaitgap-fuzz-{}-{}",
        std::process::id(),
        COUNTER.fetch_add(1, Ordering::Relaxed)
    );
    let path = format!("/dev/shm{name}");
    if std::fs::write(&path, &bytes).is_err() {
        return;
    }
    let attached = MappedSegment::attach(&name);
    let _ = std::fs::remove_file(&path);
    match attached {
        Ok(segment) => {
            let mapped = segment.mapped_len() as u64;
            for (region_name, region) in segment.layout().fields() {
                assert!(
                    region.offset.saturating_add(region.size) <= mapped,
                    "{region_name} {region:?} beyond {mapped}"
                );
            }
            // The lengths are the other process's: reading text must stay inside its region.
            for which in [TextRegion::Launch, TextRegion::Handshake, TextRegion::Error] {
                let _ = segment.text(which);
            }
            let _ = segment.read_state_header();
            let _ = segment.read_command_header();
        }
        Err(e) => assert!(e.to_string().contains(&name), "{e}"),
    }
});
