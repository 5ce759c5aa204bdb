//! Arbitrary text into the ProMP model-file parser: Ok or a named-field error, never a panic.
//! An accepted model must also evaluate its mean and standard deviation.
#![no_main]

use std::path::Path;

use libfuzzer_sys::fuzz_target;
use teleassist::promp::io::parse_model;

fuzz_target!(|bytes: &[u8]| {
    let Ok(text) = std::str::from_utf8(bytes) else {
        return;
    };
    if let Ok(saved) = parse_model(text, Path::new("fuzz.json")) {
        let phases = [0.0, 0.5, 1.0];
        let _ = saved.model.mean_values(&phases);
        let _ = saved.model.std_learned(&phases);
    }
});
