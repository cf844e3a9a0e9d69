//! How a render's time splits into tracing and the rest: `cargo bench --bench split [SCENE...]`
//! (the bench scenes of scenes/bench/, all four by default; ~3 min).
//!
//! Each scene and variant (Lambert, glossy) is rendered on 1 thread at 512² and 4 spp, its
//! rays kept, and those rays traced again alone in the same order (`bench::tracing_split`);
//! the best of 5 runs each, the two alternating. Tracing alone is at most what it takes of the
//! render, so the rest (shading, light and BRDF samples, the sampler) is at least the
//! difference: what a renderer that shaded many paths at once in SIMD could save, and what it
//! could not.
//! docs/performance.md has the figures.

use lobe::bench::{GLOSSY, SCENES, generate_meshes, tracing_split};
use lobe::scene::{Overrides, Scene, parse_defines};
use std::path::Path;

const SPP: u32 = 4;
const REPEATS: u32 = 5;

fn main() -> anyhow::Result<()> {
    // `cargo bench` passes `--bench`; anything else names scenes.
    let only: Vec<String> = std::env::args().skip(1).filter(|a| !a.starts_with("--")).collect();
    let dir = Path::new("scenes/bench");
    generate_meshes(&dir.join("generated"), &only)?;
    println!(
        "{:<8} {:<8} {:>9} {:>7} {:>9} {:>9} {:>8} {:>12} {:>12}",
        "scene", "variant", "rays", "shadow", "render s", "tracing s", "tracing", "ns a ray", "rest ns/hit"
    );
    for (name, file) in SCENES.iter().filter(|(n, _)| only.is_empty() || only.iter().any(|o| o == n)) {
        for (variant, defs) in [("lambert", &[][..]), ("glossy", &GLOSSY[..])] {
            let overrides = Overrides { defines: parse_defines(defs.iter())?, spp: Some(SPP), ..Overrides::default() };
            let scene = Scene::load(&dir.join(file), &overrides)?;
            let t = tracing_split(&scene, REPEATS)?;
            let rest = t.render_seconds - t.tracing_seconds;
            println!(
                "{name:<8} {variant:<8} {:>9} {:>6.0}% {:>9.3} {:>9.3} {:>7.1}% {:>12.1} {:>12.1}",
                t.rays,
                100.0 * t.shadow_rays as f64 / t.rays as f64,
                t.render_seconds,
                t.tracing_seconds,
                100.0 * t.tracing_seconds / t.render_seconds,
                t.tracing_seconds / t.rays as f64 * 1e9,
                rest / (t.rays - t.shadow_rays) as f64 * 1e9,
            );
        }
    }
    Ok(())
}
