//! Any bytes as a scene file: `scene::parse` must return a scene or a typed error, never panic.
//! When the text is a valid scene, loading it again from its recorded table must succeed too
//! (what `quadnav compare DIR/S/scene.toml` relies on).
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    if let Ok(scene) = quadnav::scene::parse(text, "fuzz.toml", &[]) {
        let again = toml::to_string(&scene.table).expect("a loaded table serialises");
        quadnav::scene::parse(&again, "fuzz-again.toml", &[])
            .expect("a scene that loaded loads again from its recorded table");
    }
});
