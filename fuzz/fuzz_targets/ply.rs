//! Arbitrary bytes through the ply reader (the file name's extension is `.ply`, so every input
//! that does not identify itself as another format by content goes to the ply reader), then
//! validation and, for small valid meshes, the `screen_mesh` stage.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    tsolid_fuzz::check(std::path::Path::new("fuzz.ply"), data);
});
