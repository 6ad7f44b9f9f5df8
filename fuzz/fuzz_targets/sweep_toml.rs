//! Sweep configurations: any text parses to a config or a typed error naming the file, and a parsed config
//! validates or names the key that is wrong.
#![no_main]

use std::path::Path;

use gaitgap::sweep::SweepConfig;
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let path = Path::new("fuzz-sweep.toml");
    match SweepConfig::from_toml(path, text) {
        Ok(config) => {
            if let Err(e) = config.validate() {
                assert!(!e.to_string().is_empty());
            }
        }
        Err(e) => assert!(e.to_string().contains("fuzz-sweep.toml"), "{e}"),
    }
});
