//! Arbitrary bytes through the off reader (the file name's extension is `.off`, so every input
//! that does not identify itself as another format by content goes to the off reader), then
//! validation and, for small valid meshes, the `screen_mesh` stage.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    tsolid_fuzz::check(std::path::Path::new("fuzz.off"), data);
});
