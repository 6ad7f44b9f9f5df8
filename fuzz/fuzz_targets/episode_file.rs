//! Episode files and their ground truth (JSON, or gzip by the magic bytes): any bytes give episodes, rejected
//! episodes or a typed error, and every message names the file.
#![no_main]

use std::path::Path;

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    for name in ["fuzz-episodes.json", "fuzz-episodes.json.gz"] {
        let path = Path::new(name);
        match gaitgap::episodes::load_bytes(path, data.to_vec()) {
            Ok(loaded) => {
                for issue in &loaded.rejected {
                    assert!(issue.to_string().contains(name), "{issue}");
                }
            }
            Err(e) => assert!(e.to_string().contains(name), "{e}"),
        }
        if let Err(e) = gaitgap::episodes::load_ground_truth_bytes(path, data.to_vec()) {
            assert!(e.to_string().contains(name), "{e}");
        }
    }
});
