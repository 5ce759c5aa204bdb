//! Arbitrary bytes into the MCAP reader for user files (`teleassist mcap-info`): Ok or an
//! error naming the file, never a panic; the record length limit (the input's size) keeps a
//! short input from allocating what its record lengths claim.
#![no_main]

use libfuzzer_sys::fuzz_target;
use teleassist::record::inspect_mcap;

fuzz_target!(|bytes: &[u8]| {
    match inspect_mcap(bytes, bytes.len() as u64, "fuzz.mcap") {
        Ok(info) => {
            let counted: u64 = info.channels.iter().map(|c| c.messages).sum();
            assert_eq!(counted, info.messages);
            let _ = info.render();
        }
        Err(e) => assert!(e.to_string().starts_with("fuzz.mcap: ")),
    }
});
