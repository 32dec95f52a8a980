//! Arbitrary bytes into `load`, and a few evaluation steps if it loads. The body is
//! `gairl_runtime::fuzzing::load_and_eval`, which `tests/fuzz_corpus.rs` also replays.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    gairl_runtime::fuzzing::load_and_eval(data);
});
