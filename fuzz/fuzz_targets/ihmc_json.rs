//! Arbitrary text into the IHMC ProMP JSON parser (`fit-punch --reference`): Ok or a
//! named-field error, never a panic. An accepted model must also evaluate its mean, and, with
//! four dimensions, its angular spread.
#![no_main]

use std::path::Path;

use libfuzzer_sys::fuzz_target;
use teleassist::promp::ihmc::parse_ihmc_promp;
use teleassist::promp::spread::quaternion_spread;

fuzz_target!(|bytes: &[u8]| {
    let Ok(text) = std::str::from_utf8(bytes) else {
        return;
    };
    if let Ok(promp) = parse_ihmc_promp(text, Path::new("fuzz.json"), 0.1) {
        let phases = [0.0, 0.5, 1.0];
        let _ = promp.mean_trajectory(&phases);
        if promp.dims() == 4 && promp.basis().count() <= 64 {
            let _ = quaternion_spread(&promp, &phases);
        }
    }
});
