//! Input frames of `apply`: the first byte picks OpenEXR (odd) or the image crate's PNG/JPEG/HDR
//! detection (even); the rest is the file. Decoding either succeeds or gives a one-line error.
#![no_main]
use std::io::Cursor;
use std::path::Path;

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Some((first, file)) = data.split_first() else {
        return;
    };
    let is_exr = first & 1 == 1;
    let result = eyeglare::io::read::input_frame_from_source(
        &mut Cursor::new(file),
        is_exr,
        1000.0,
        Path::new("fuzz.img"),
    );
    match result {
        Ok(img) => assert_eq!(img.rgb.len(), img.width * img.height),
        Err(e) => assert!(!e.to_string().contains('\n'), "multi-line error: {e}"),
    }
});
