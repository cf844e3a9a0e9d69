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
    let variance = reference.variance.clone().expect("references carry their variance");
    let test = image_of(&scene, scale);
    let noise = Noise {
        reference_variance: &variance,
        reference_spp: reference.spp,
        test_variance: test.variance.as_deref(),
        test_spp: SPP,
    };
    compare(&test, &reference, Some(noise)).unwrap()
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
    c.nonfinite_a == 0
        && z.fraction_passed() >= lobe::compare::PIXEL_PASS_FRACTION
        && z.bias_z.abs().max_element() <= bias_threshold
}

#[test]
fn every_reference_is_matched() {
    for r in REFERENCES {
        let c = against(r.name, |_| (), 1.0);
        let z = c.z.as_ref().unwrap();
        assert!(passes(&c), "{}: {:.2} % of pixels passed, bias z {}", r.name, 100.0 * z.fraction_passed(), z.bias_z);
    }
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
