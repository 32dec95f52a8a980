//! Arbitrary bytes into `gairl_trainer::fuzzing::npz`, which `tests/fuzz_corpus.rs` also
//! replays.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let _ = gairl_trainer::fuzzing::npz(data);
});
