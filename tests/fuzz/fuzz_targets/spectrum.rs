//! Spectrum CSVs (`optics.spectrum_csv`): any text parses to a table or gives a one-line error.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    match eyeglare::spectral::spectrum::Table::parse(text, 1, "fuzz.csv") {
        Ok(table) => {
            let _ = table.at(0, 555.0);
        }
        Err(e) => assert!(!e.to_string().contains('\n'), "multi-line error: {e}"),
    }
});
