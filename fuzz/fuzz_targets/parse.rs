//! Any bytes: reading a mechanism file of either form returns a value or a typed error, and a file
//! that reads writes back to JSON that reads again to the same file.
#![no_main]

use libfuzzer_sys::fuzz_target;
use nbar_solver::MechanismFile;

fuzz_target!(|data: &[u8]| {
    if let Ok(file) = MechanismFile::from_bytes(data) {
        let text = file.to_json();
        let again = MechanismFile::from_json(&text).expect("a written file reads back");
        assert_eq!(again.to_json(), text);
    }
});
