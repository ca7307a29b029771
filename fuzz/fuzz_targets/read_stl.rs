//! The stl reader on arbitrary bytes: an error or a model, never a panic, a hang or a huge
//! allocation.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    curvlod_fuzz::read_and_check("fuzz.stl", data);
});
