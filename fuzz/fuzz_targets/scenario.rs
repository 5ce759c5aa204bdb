//! Arbitrary text into the scenario parser and validator: Ok or a list of named problems,
//! never a panic. An accepted scenario must also serialize and parse back to itself.
#![no_main]

use std::path::Path;

use libfuzzer_sys::fuzz_target;
use teleassist::scenario::parse_scenario;

fuzz_target!(|bytes: &[u8]| {
    let Ok(text) = std::str::from_utf8(bytes) else {
        return;
    };
    // Anchored in scenarios/ so that a seed's URDF path resolves and full validation runs.
    let path = Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../scenarios/fuzz.toml"));
    match parse_scenario(text, path) {
        Ok(scenario) => {
            let back = toml::to_string(&scenario).expect("an accepted scenario serializes");
            let again = parse_scenario(&back, path).expect("a serialized scenario parses back");
            assert_eq!(again, scenario);
        }
        Err(e) => assert!(!e.problems().is_empty()),
    }
});
