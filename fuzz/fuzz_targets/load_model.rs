//! Any byte string as a model file: generation returns a module or a one-line located error.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else { return };
    if let Err(e) = nmm_codegen::generate("models/fuzz.json", text) {
        assert!(!e.to_string().contains('\n'));
    }
});
