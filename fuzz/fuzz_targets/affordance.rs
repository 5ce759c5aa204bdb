//! Arbitrary text into the affordance-template parser: Ok or a list of named problems, never a
//! panic. An accepted template must also write out and parse back to the same waypoints.
#![no_main]

use std::path::Path;

use libfuzzer_sys::fuzz_target;
use teleassist::assist::parse_template;

fuzz_target!(|bytes: &[u8]| {
    let Ok(text) = std::str::from_utf8(bytes) else {
        return;
    };
    let path = Path::new("fuzz.toml");
    match parse_template(text, path) {
        Ok(template) => {
            let back = parse_template(&template.to_toml(), path)
                .expect("a written template parses back");
            assert_eq!(back.name, template.name);
            assert_eq!(back.waypoints.len(), template.waypoints.len());
            for (a, b) in back.waypoints.iter().zip(&template.waypoints) {
                assert_eq!(a.offset.translation, b.offset.translation);
                assert!(a.offset.rotation.angle_to(&b.offset.rotation) < 1e-12);
                assert_eq!(a.duration_s, b.duration_s);
            }
        }
        Err(e) => assert!(!e.problems().is_empty()),
    }
});
