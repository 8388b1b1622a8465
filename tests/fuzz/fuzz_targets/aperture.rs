//! User aperture images: the first byte picks OpenEXR (odd) or PNG/JPEG (even); the rest is the file.
//! Loading either gives a 64 × 64 transmission grid in 0..=1 or a one-line error.
#![no_main]
use std::io::Cursor;
use std::path::Path;

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Some((first, file)) = data.split_first() else {
        return;
    };
    let is_exr = first & 1 == 1;
    let result = eyeglare::io::read::aperture_from_source(
        &mut Cursor::new(file),
        is_exr,
        64,
        Path::new("fuzz.png"),
    );
    match result {
        Ok(grid) => {
            assert_eq!(grid.len(), 64 * 64);
            assert!(grid.iter().all(|v| (0.0..=1.0).contains(v)));
        }
        Err(e) => assert!(!e.to_string().contains('\n'), "multi-line error: {e}"),
    }
});
