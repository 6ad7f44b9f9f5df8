//! Recovering a killed run's MCAP log: any bytes give a recovered file or a typed error, and a recovered file
//! validates.
#![no_main]

use std::path::PathBuf;

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let target = PathBuf::from(format!(
        "/tmp/gaitgap-fuzz-recovered-{}.mcap",
        std::process::id()
    ));
    let source = PathBuf::from("fuzz-run.mcap");
    if let Ok(recovered) = gaitgap::log::recover::recover_bytes(&source, data, &target) {
        let report = gaitgap::log::validate_file(&target).expect("a recovered file validates");
        assert_eq!(report.messages, recovered.messages);
    }
    let _ = std::fs::remove_file(&target);
});
