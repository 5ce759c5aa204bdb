//! Arbitrary text into the demonstration CSV parser, in every layout: it must return Ok or a
//! located error, never panic. Accepted pose demonstrations also go through the log map.
#![no_main]

use std::path::Path;

use libfuzzer_sys::fuzz_target;
use teleassist::promp::io::{DemoLayout, parse_samples_csv};

const LAYOUTS: [DemoLayout; 4] = [
    DemoLayout::Plain,
    DemoLayout::Pose,
    DemoLayout::IhmcLeft,
    DemoLayout::IhmcRight,
];

fuzz_target!(|bytes: &[u8]| {
    let Some((&selector, rest)) = bytes.split_first() else {
        return;
    };
    let Ok(text) = std::str::from_utf8(rest) else {
        return;
    };
    let layout = LAYOUTS[usize::from(selector) % LAYOUTS.len()];
    let _ = parse_samples_csv(text, Path::new("fuzz.csv"), layout, 1);
});
