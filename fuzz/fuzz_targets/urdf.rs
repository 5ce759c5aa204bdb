//! Arbitrary bytes (as UTF-8 text) into the URDF loader: it must return Ok or Err, never
//! panic, overflow the stack or hang. Accepted models also run one dynamics pass, so a URDF
//! the loader lets through cannot crash the algorithms either.
#![no_main]

use libfuzzer_sys::fuzz_target;
use teleassist::robot::{Data, Model, crba, rnea};

fuzz_target!(|bytes: &[u8]| {
    let Ok(text) = std::str::from_utf8(bytes) else {
        return;
    };
    if let Ok(model) = Model::from_urdf_str(text) {
        let mut data = Data::new(&model);
        let q = model.neutral_configuration();
        let v = nalgebra::DVector::zeros(model.nv());
        crba(&model, &mut data, &q);
        rnea(&model, &mut data, &q, &v, &v);
    }
});
