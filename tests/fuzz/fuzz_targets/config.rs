//! Config parsing and validation: any text either loads as a valid config or gives a one-line error;
//! a config that loads also gets a memory estimate without panicking.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    match eyeglare::config::Config::from_toml_str(text, "fuzz.toml") {
        Ok(config) => {
            let _ = eyeglare::export::memory::estimate_bytes(&config, None, 0);
        }
        Err(e) => assert!(!e.to_string().contains('\n'), "multi-line error: {e}"),
    }
});
