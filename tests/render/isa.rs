//! Each instruction-set path of the render loop (`lobe::isa`) computes the same image, to the
//! bit, so every statistical test and reference comparison that passes on one holds on all.

use lobe::isa::Isa;
use lobe::render::{Options, render};
use lobe::scene::{Overrides, Scene};
use std::path::Path;

#[test]
fn every_instruction_set_renders_the_same_bits() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let paths: Vec<Isa> = Isa::ALL.iter().map(|&(_, i)| i).filter(|i| i.available()).collect();
    eprintln!("paths on this CPU: {:?}", paths);
    // Analytic shapes with glossy and brushed lobes, and a triangle room (Triangle4 packets).
    for (scene, spp) in [("scenes/default.toml", 8), ("scenes/bench/cornell-closed.toml", 4)] {
        let small = Overrides { width: Some(48), height: Some(36), spp: Some(spp), ..Overrides::default() };
        let scene = Scene::load(&root.join(scene), &small).unwrap();
        let film = |isa| {
            let rendered =
                render(&scene, Options { isa: Some(isa), aovs: true, ..Default::default() }, &|_| ()).unwrap();
            assert_eq!(rendered.isa, isa);
            rendered.film
        };
        let sse2 = film(Isa::Sse2);
        for &isa in &paths[1..] {
            let other = film(isa);
            assert!(other.sums() == sse2.sums() && other.aov_sums() == sse2.aov_sums(), "{isa:?} differs from SSE2");
        }
    }
}

#[test]
fn an_unknown_or_missing_instruction_set_is_refused() {
    let e = Isa::named("avx9", "--isa").unwrap_err().to_string();
    assert_eq!(e, "--isa = \"avx9\": expected one of sse2, avx2, avx512");
    assert!(Isa::named("sse2", "--isa").is_ok());
    assert!(Isa::best().available());
}
