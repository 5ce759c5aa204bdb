//! Arbitrary text into the operator-profile parser: Ok or a list of named problems, never a
//! panic. An accepted profile must draw operators whose every parameter lies in its domain.
#![no_main]

use std::path::Path;

use libfuzzer_sys::fuzz_target;
use teleassist::operator::parse_profile;

fuzz_target!(|bytes: &[u8]| {
    let Ok(text) = std::str::from_utf8(bytes) else {
        return;
    };
    match parse_profile(text, Path::new("fuzz.toml")) {
        Ok(profile) => {
            for seed in 0..4 {
                let operator = profile.sample(seed);
                assert!(operator.in_domain(), "{operator:?}");
                assert_eq!(operator, profile.sample(seed));
            }
        }
        Err(e) => assert!(!e.problems().is_empty()),
    }
});
