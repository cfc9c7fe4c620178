//! Any bytes as a scene file: `scene::parse` must return a scene or a typed error, never panic.
//! When the text is a valid scene, the `scene.toml` a run records for it (`Scene::to_toml`)
//! must load again (what `quadnav compare DIR/S/scene.toml` relies on).
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let none: [&str; 0] = [];
    if let Ok(scene) = quadnav::scene::parse(text, "fuzz.toml", none) {
        let again = scene.to_toml().expect("a loaded scene is written out");
        quadnav::scene::parse(&again, "fuzz-again.toml", none)
            .expect("a scene that loaded loads again from its recorded scene.toml");
    }
});
