//! Arbitrary text into the study's trials-CSV parser (what `teleassist merge` reads): it must
//! return Ok or an error with the file and line, never panic, and never allocate for trials
//! the file does not hold (a header may claim a million operators).
#![no_main]

use libfuzzer_sys::fuzz_target;
use teleassist::studies::feasibility::{StudyReport, parse_trials_csv};

fuzz_target!(|bytes: &[u8]| {
    let Ok(text) = std::str::from_utf8(bytes) else {
        return;
    };
    if let Ok((plan, shard, records)) = parse_trials_csv("fuzz.csv", text) {
        if shard.count == 1 {
            let _ = StudyReport::new(plan, records).markdown();
        }
    }
});
