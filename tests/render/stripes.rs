//! A render whose every pixel has a known value, to catch a sampler whose film positions are
//! not uniform over the pixel: a pinhole camera faces a wall of thin emissive strips, one per
//! pixel row, each covering exactly the fraction [0.6, 0.8) of its row's height, so every pixel
//! is 0.2 × the strips' radiance. Each render's image mean is z-tested against 0.2 with the
//! pixels' spread as its error (pixels are independent: their numbers are hashed from the
//! pixel), Šidák-corrected over every (sampler, spp). Multijitter at the paper's 9 spp was
//! 1.5 % dark here before its permutations' rotation was made independent (z ≈ −8 at this
//! size).

use super::{render_film, z_threshold};
use lobe::sampler::SamplerKind;
use lobe::scene::{Overrides, Scene};
use std::path::Path;

const SIDE: u32 = 128;
const SPPS: [u32; 11] = [1, 2, 3, 4, 5, 8, 9, 16, 17, 32, 33];

/// The strips on the plane z = −1 before a 90° camera at the origin: film row f maps to
/// y = 1 − 2f / SIDE there, so row j's [j + 0.6, j + 0.8) is a strip of height 0.4 / SIDE.
fn stripe_wall() -> String {
    let mut text = format!(
        "[camera]\nposition = [0.0, 0.0, 0.0]\nlook_at = [0.0, 0.0, -1.0]\nfov_y = 90.0\n\
         [film]\nwidth = {SIDE}\nheight = {SIDE}\n[render]\nmax_bounces = 1\n"
    );
    let y = |f: f64| 1.0 - 2.0 * f / SIDE as f64;
    for j in 0..SIDE {
        let (top, bottom) = (y(j as f64 + 0.6), y(j as f64 + 0.8));
        text += &format!(
            "[[lights]]\ntype = \"quad\"\ncorner = [-2.0, {bottom:?}, -1.0]\nedge1 = [4.0, 0.0, 0.0]\n\
             edge2 = [0.0, {:?}, 0.0]\nradiance = 1.0\n",
            (top - bottom) as f32
        );
    }
    text
}

#[test]
fn every_sampler_sees_each_pixel_stripe_in_proportion_at_every_spp() {
    let text = stripe_wall();
    let threshold = z_threshold(SamplerKind::ALL.len() * SPPS.len());
    let mut failures = Vec::new();
    for (name, kind) in SamplerKind::ALL {
        for spp in SPPS {
            let overrides = Overrides { sampler: Some(kind), spp: Some(spp), ..Overrides::default() };
            let scene = Scene::parse(&text, Path::new("stripes.toml"), &overrides).unwrap();
            let pixels: Vec<f64> = render_film(&scene, 2).mean().iter().map(|p| p.x as f64).collect();
            let n = pixels.len() as f64;
            let mean = pixels.iter().sum::<f64>() / n;
            let var = pixels.iter().map(|p| (p - mean) * (p - mean)).sum::<f64>() / (n - 1.0);
            let z = (mean - 0.2) / (var / n).sqrt().max(1e-7);
            if z.is_nan() || z.abs() > threshold {
                failures.push(format!("{name} at {spp} spp: image mean {mean:.5}, z = {z:.1}"));
            }
        }
    }
    assert!(failures.is_empty(), "|z| > {threshold:.2}:\n{}", failures.join("\n"));
}
