//! Scene files: any bytes, parsed and loaded, must give a scene or an error, never a panic;
//! a scene that loads must render (a few pixels, one sample) without one.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else { return };
    let Ok(mut scene) =
        lobe::scene::Scene::parse(text, std::path::Path::new("fuzz.toml"), &lobe::scene::Overrides::default())
    else {
        return;
    };
    // Small enough to keep the fuzzer fast; the film's own checks ran at its real size.
    let s = &mut scene.settings;
    (s.width, s.height, s.spp, s.max_bounces) = (s.width.min(4), s.height.min(4), 1, s.max_bounces.min(4));
    let options = lobe::render::Options { threads: Some(1), ..Default::default() };
    let rendered = lobe::render::render(&scene, options, &|_| ()).expect("a loaded scene renders");
    assert!(rendered.film.mean().iter().all(|p| p.is_finite()), "a non-finite pixel");
});
