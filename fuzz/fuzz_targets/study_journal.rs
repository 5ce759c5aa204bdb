//! Arbitrary text into the journal reader a resumed study runs on its output directory's
//! `trials.partial.csv` (src/studies/feasibility/journal.rs), against the plan of the seeds (the
//! feasibility study, 4 operators a population): Ok or an error with the file and line, never a
//! panic. Read as the whole study and as a shard, so that rows of other shards are met.
#![no_main]

use libfuzzer_sys::fuzz_target;
use teleassist::sim::PlantBackend;
use teleassist::studies::feasibility::{Shard, StudyPlan, read_journal, trials_csv};

fuzz_target!(|bytes: &[u8]| {
    let Ok(text) = std::str::from_utf8(bytes) else {
        return;
    };
    let plan = StudyPlan {
        scenario: "scenarios/door-feasibility.toml".into(),
        profiles: vec![
            "operators/expert.toml".into(),
            "operators/novice.toml".into(),
        ],
        populations: vec!["expert".into(), "novice".into()],
        operators: 4,
        seed: 1,
        starts: vec!["left".into(), "centre".into(), "right".into()],
        time_limit_s: 120.0,
        plant: PlantBackend::Rapier,
    };
    for shard in [Shard::WHOLE, Shard { index: 2, count: 3 }] {
        if let Ok(mut records) = read_journal("fuzz.csv", text, &plan, shard) {
            // What a resumed run does with the rows: in plan order, they are a trials CSV.
            records.sort_by_key(|r| r.key);
            let _ = trials_csv(&plan, shard, &records);
        }
    }
});
