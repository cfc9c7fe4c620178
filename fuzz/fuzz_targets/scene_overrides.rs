//! A built-in scene with arbitrary `--set KEY=VALUE` overrides (one per line of the input):
//! `scene::parse` must return a scene or a typed error, never panic.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let mut lines = text.lines();
    let which = lines.next().map_or(0, |l| l.len()) % quadnav::scene::BUILTIN.len();
    let (name, base) = quadnav::scene::BUILTIN[which];
    let sets: Vec<String> = lines.take(8).map(str::to_string).collect();
    let _ = quadnav::scene::parse(base, name, &sets);
});
