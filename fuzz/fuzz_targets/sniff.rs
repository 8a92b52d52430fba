//! Arbitrary bytes through content sniffing with no usable extension (the path is `fuzz.bin`),
//! then whichever reader the content chose, validation and, for small valid meshes,
//! `screen_mesh`. The first byte picks the extension (none, `.obj`, `.off`, `.stl`, `.ply`,
//! `.OBJ`, `.txt`) so that the extension fallbacks are exercised too.
#![no_main]

use libfuzzer_sys::fuzz_target;

const NAMES: [&str; 7] = [
    "fuzz", "fuzz.obj", "fuzz.off", "fuzz.stl", "fuzz.ply", "FUZZ.OBJ", "fuzz.txt",
];

fuzz_target!(|data: &[u8]| {
    let Some((&first, rest)) = data.split_first() else {
        return;
    };
    let name = NAMES[usize::from(first) % NAMES.len()];
    tsolid_fuzz::check(std::path::Path::new(name), rest);
});
