//! The hot path allocates nothing: tracing camera paths (intersection, shading, light and
//! BRDF sampling, the samplers) on a mesh scene with a glossy anisotropic material and on
//! the default scene makes no heap allocation. Counted by a global allocator, per thread so
//! that the test harness's own allocations elsewhere do not count.

use glam::Vec2;
use lobe::accel::Halves;
use lobe::film::Tile;
use lobe::integrator::trace;
use lobe::sampler::{Sampler, SamplerKind};
use lobe::scene::{Overrides, Scene, parse_defines};
use lobe::wave::Wave;
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::path::Path;

struct Counting;

thread_local! {
    static ALLOCATIONS: Cell<u64> = const { Cell::new(0) };
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.with(|a| a.set(a.get() + 1));
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static COUNTING: Counting = Counting;

fn allocations_while_tracing(scene: &Scene, kind: SamplerKind) -> u64 {
    let s = scene.settings;
    let before = ALLOCATIONS.with(Cell::get);
    let mut rays = 0;
    for pixel in 0..4096u64 {
        let mut sampler = Sampler::new(kind, 1, pixel * 61 % (s.width * s.height) as u64, pixel % 8, 8);
        let film =
            Vec2::new((pixel * 61 % s.width as u64) as f32, (pixel * 61 / s.width as u64 % s.height as u64) as f32)
                + sampler.get2();
        rays += trace(
            scene,
            &scene.accel,
            scene.camera.position,
            scene.camera.direction(film, s.width, s.height),
            &mut sampler,
        )
        .rays;
    }
    assert!(rays > 4096, "the paths went somewhere ({rays} rays)");
    ALLOCATIONS.with(Cell::get) - before
}

#[test]
fn tracing_paths_allocates_nothing() {
    let glossy = Overrides::defines(parse_defines(lobe::bench::GLOSSY).unwrap());
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let bunny = Scene::load(&root.join("scenes/bench/bunny.toml"), &glossy).unwrap();
    let default = Scene::load(&root.join("scenes/default.toml"), &Overrides::default()).unwrap();
    for (name, scene) in [("bench bunny, glossy", &bunny), ("default", &default)] {
        for kind in [SamplerKind::Multijitter, SamplerKind::Sobol, SamplerKind::Independent] {
            assert_eq!(allocations_while_tracing(scene, kind), 0, "{name}, {kind:?}");
        }
    }
}

/// A wave (`lobe::wave`), once its buffers have grown to a tile's paths, renders further
/// tiles without allocating.
#[test]
fn a_grown_wave_allocates_nothing() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let scene = Scene::load(&root.join("scenes/default.toml"), &Overrides::default()).unwrap();
    let mut tile = Tile::new(96, 64, 16, 16, true);
    let mut wave = Wave::default();
    wave.render(&scene, &scene.accel, Halves, &mut tile, 0);
    let before = ALLOCATIONS.with(Cell::get);
    for k in 1..4 {
        wave.render(&scene, &scene.accel, Halves, &mut tile, k);
    }
    assert_eq!(ALLOCATIONS.with(Cell::get) - before, 0);
    assert!(tile.rays > 3 * 256, "the paths went somewhere ({} rays)", tile.rays);
}
