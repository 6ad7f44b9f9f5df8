//! Robot configurations: any text as the H1's `robot.toml` gives a profile or a typed error naming the file (the
//! gait and actions files are the shipped ones beside it).
#![no_main]

use std::path::PathBuf;

use gaitgap::profile::RobotProfile;
use gaitgap::robot::RobotConfig;
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let path: PathBuf = [
        env!("CARGO_MANIFEST_DIR"),
        "..",
        "robots",
        "h1",
        "robot.toml",
    ]
    .iter()
    .collect();
    match RobotConfig::from_toml(&path, text) {
        Ok(config) => {
            if let Err(e) = RobotProfile::from_config(config) {
                assert!(!e.to_string().is_empty());
            }
        }
        Err(e) => assert!(e.to_string().contains("robot.toml"), "{e}"),
    }
});
