//! Write failures that no retry and no other episode can get past: a full file system (ENOSPC), an exceeded quota
//! (EDQUOT) or a read-only one (EROFS). A run that meets one stops, keeps what it recorded before, and says which
//! path failed; recording the episode as an error instead would make a resumed run skip it.

use std::io::ErrorKind;

/// Whether `kind` is a full, over-quota or read-only file system.
pub fn is_storage_fault(kind: ErrorKind) -> bool {
    matches!(
        kind,
        ErrorKind::StorageFull | ErrorKind::QuotaExceeded | ErrorKind::ReadOnlyFilesystem
    )
}

/// The storage fault among `error` and its causes (found by type: each `std::io::Error` in the chain), if any.
pub fn storage_fault_in(error: &(dyn std::error::Error + 'static)) -> Option<ErrorKind> {
    let mut next = Some(error);
    while let Some(e) = next {
        if let Some(io) = e.downcast_ref::<std::io::Error>() {
            if is_storage_fault(io.kind()) {
                return Some(io.kind());
            }
        }
        next = e.source();
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Debug, thiserror::Error)]
    #[error("writing the log")]
    struct Wrapper(#[source] std::io::Error);

    #[test]
    fn faults_are_found_through_the_chain_by_kind() {
        let full = Wrapper(std::io::Error::from_raw_os_error(libc::ENOSPC));
        assert_eq!(storage_fault_in(&full), Some(ErrorKind::StorageFull));
        let read_only = std::io::Error::from_raw_os_error(libc::EROFS);
        assert_eq!(
            storage_fault_in(&read_only),
            Some(ErrorKind::ReadOnlyFilesystem)
        );
        let other = Wrapper(std::io::Error::from(ErrorKind::PermissionDenied));
        assert_eq!(storage_fault_in(&other), None);
    }
}
