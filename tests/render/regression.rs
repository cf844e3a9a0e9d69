//! Image regression: every stored reference (reference/*.exr, made by `lobe reference
//! --update` at 4096 spp) against a fresh render at 64 spp with another seed, by the
//! statistic of `lobe compare` (per-pixel z-test with the reference's variance, Šidák-
//! corrected, ≥ 99.75 % of pixels, and the mean-bias z-score). Then proof that it can fail:
//! a 2 % bias, the diffuse term dropped, nu and nv swapped, and the Fresnel term removed
//! are each rejected.
//!
//! The suite holds many images, so the bias test is Šidák-corrected over all their
//! channels (a wrong failure of the whole suite then has probability 0.01), and the same
//! threshold decides the mutation tests.

use super::render_film;
use glam::Vec3;
use lobe::brdf::{AshikhminShirley, Material};
use lobe::compare::{Comparison, Noise, compare};
use lobe::figures::{REFERENCES, Reference};
use lobe::image::Image;
use lobe::scene::Scene;
use std::path::Path;

const SPP: u32 = 64;
const SEED: u64 = 5;

fn reference(name: &str) -> (&'static Reference, Image) {
    let r = REFERENCES.iter().find(|r| r.name == name).unwrap();
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("reference").join(format!("{name}.exr"));
    (r, lobe::output::read_image(&path).unwrap_or_else(|e| panic!("{e:#}: run `lobe reference --update`")))
}

fn image_of(scene: &Scene, scale: f32) -> Image {
    let mut image = render_film(scene, 2).image();
    image.rgb.iter_mut().for_each(|p| *p *= scale);
    image.variance.iter_mut().flatten().for_each(|v| *v *= scale * scale);
    image
}

fn against(name: &str, mutate: impl Fn(&mut Scene), scale: f32) -> Comparison {
    let (r, reference) = reference(name);
    let mut scene = r.scene(SPP, SEED).unwrap();
    mutate(&mut scene);
    judge(&image_of(&scene, scale), &reference)
}

/// A 64-spp test image against a reference, by the reference's variance and its own.
fn judge(test: &Image, reference: &Image) -> Comparison {
    let variance = reference.variance.as_deref().expect("references carry their variance");
    let noise = Noise {
        reference_variance: variance,
        reference_spp: reference.spp,
        test_variance: test.variance.as_deref(),
        test_spp: SPP,
    };
    compare(test, reference, Some(noise)).unwrap()
}

fn map_materials(scene: &mut Scene, f: impl Fn(AshikhminShirley) -> AshikhminShirley) {
    for m in &mut scene.materials {
        if let Material::AshikhminShirley(a) = m {
            *m = Material::AshikhminShirley(f(*a));
        }
    }
}

fn passes(c: &Comparison) -> bool {
    let z = c.z.as_ref().unwrap();
    let bias_threshold = lobe::compare::sidak_z(0.01, 3 * REFERENCES.len());
    c.nonfinite_a == 0 && z.count_passed() && z.blocks_passed() && z.bias_z.abs().max_element() <= bias_threshold
}

#[test]
fn every_reference_is_matched() {
    for r in REFERENCES {
        let c = against(r.name, |_| (), 1.0);
        let z = c.z.as_ref().unwrap();
        assert!(passes(&c), "{}: {z:?}", r.name);
    }
}

/// The same at 20 seeds: 180 comparisons of correct renders, each a false alarm with
/// probability at most ~0.03 by the three rules' levels; none fails (the floors make the rules
/// conservative), so a change that makes one fail is news.
#[test]
fn every_reference_is_matched_at_twenty_seeds() {
    let mut failed = Vec::new();
    for r in REFERENCES {
        let (_, reference) = reference(r.name);
        for seed in 1..=20 {
            let c = judge(&image_of(&r.scene(SPP, seed).unwrap(), 1.0), &reference);
            if !passes(&c) {
                failed.push(format!("seed {seed}, {}: {:?}", r.name, c.z));
            }
        }
    }
    assert!(failed.is_empty(), "{}", failed.join("\n"));
}

#[test]
fn a_two_percent_bias_is_rejected() {
    for name in ["furnace", "fig3-near-normal", "fig3-grazing", "fig6"] {
        let c = against(name, |_| (), 1.02);
        assert!(!passes(&c), "{name}: bias z {}", c.z.as_ref().unwrap().bias_z);
    }
}

#[test]
fn dropping_the_diffuse_term_is_rejected() {
    let drop = |a: AshikhminShirley| AshikhminShirley::new(a.rs(), Vec3::ZERO, a.nu(), a.nv()).unwrap();
    for name in ["furnace", "fig3-near-normal", "fig4"] {
        assert!(!passes(&against(name, |s| map_materials(s, drop), 1.0)), "{name}");
    }
}

#[test]
fn swapping_nu_and_nv_is_rejected() {
    let swap = |a: AshikhminShirley| AshikhminShirley::new(a.rs(), a.rd(), a.nv(), a.nu()).unwrap();
    for name in ["fig1", "fig2", "direct"] {
        assert!(!passes(&against(name, |s| map_materials(s, swap), 1.0)), "{name}");
    }
}

#[test]
fn removing_the_fresnel_term_is_rejected() {
    for name in ["fig3-grazing", "fig4", "furnace"] {
        assert!(!passes(&against(name, |s| map_materials(s, AshikhminShirley::mutant_without_fresnel), 1.0)), "{name}");
    }
}

/// A bias confined to part of the image is rejected, whatever its size: a correct 64-spp render
/// of figure 2 with a square patch of 3², 5², 9², 13² (169, the case that passed the old rule)
/// or 20² pixels shifted by +4.5σ, σ from the reference's own variance at 64 spp, and with 160
/// scattered pixels shifted so (2.3 % of the image: the rule of ≥ 99.75 % passing pixels let
/// these through). The unshifted render passes (`every_reference_is_matched`).
#[test]
fn local_biases_of_every_size_are_rejected() {
    let (_, reference) = reference("fig2");
    let variance = reference.variance.clone().unwrap();
    let (w, h) = (reference.width, reference.height);
    let render = image_of(&REFERENCES.iter().find(|r| r.name == "fig2").unwrap().scene(SPP, SEED).unwrap(), 1.0);
    let shifted = |pixels: &[usize]| {
        let mut test = render.clone();
        for &i in pixels {
            test.rgb[i] += 4.5 * (variance[i] / SPP as f32).map(f32::sqrt);
        }
        judge(&test, &reference)
    };
    for side in [3, 5, 9, 13, 20] {
        let (x0, y0) = (w / 3, h / 2 - side / 2);
        let patch: Vec<usize> = (y0..y0 + side).flat_map(|y| (x0..x0 + side).map(move |x| y * w + x)).collect();
        let c = shifted(&patch);
        assert!(!passes(&c), "a {side}×{side} patch at +4.5σ passed: {:?}", c.z);
    }
    // 160 pixels spread over the image by a fixed stride coprime to its width.
    let scattered: Vec<usize> = (0..160).map(|k| (k * 43 + 7) % (w * h)).collect();
    let c = shifted(&scattered);
    assert!(!passes(&c), "160 scattered pixels at +4.5σ passed: {:?}", c.z);
}
