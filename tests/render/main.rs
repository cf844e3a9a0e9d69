//! The renderer against independent references: the furnace (albedo by quadrature), direct
//! lighting (a quadrature over the light), determinism, and the scene loader's errors.

mod direct;
mod emitters;
mod environment;
mod furnace;
mod isa;
mod loading;
mod mixture;
mod policy;
mod regression;
mod roulette;
mod stability;
mod stripes;
mod textures;
mod wave;

use lobe::film::Film;
use lobe::render::{Options, render};
use lobe::sampler::SamplerKind;
use lobe::scene::{Overrides, Scene};
use std::path::Path;

/// A test scene, with independent samples: the z-tests here estimate each pixel's error from
/// its sample variance, which stratified (Sobol) samples overstate.
pub fn scene(text: &str) -> Scene {
    let independent = Overrides { sampler: Some(SamplerKind::Independent), ..Overrides::default() };
    Scene::parse(text, Path::new("test.toml"), &independent).unwrap_or_else(|e| panic!("{e:#}"))
}

/// An empty scratch directory for the files of test `name`.
pub fn temp_dir(name: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("lobe-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

pub fn render_film(scene: &Scene, threads: usize) -> Film {
    render(scene, Options { threads: Some(threads), ..Default::default() }, &|_| ()).unwrap().film
}

/// The red channel's image mean.
pub fn red_mean(f: &Film) -> f64 {
    let pixels = f.mean();
    pixels.iter().map(|p| p.x as f64).sum::<f64>() / pixels.len() as f64
}

/// The standard error of `red_mean`, from the pixels' own variances (independent samples).
pub fn red_mean_se(f: &Film) -> f64 {
    let variance = f.variance();
    variance.iter().map(|v| v.x as f64 / f.spp as f64).sum::<f64>().sqrt() / variance.len() as f64
}

/// The two-sided normal quantile for a Šidák-corrected α = 0.01 over `tests` tests.
pub fn z_threshold(tests: usize) -> f64 {
    use statrs::distribution::{ContinuousCDF, Normal};
    let alpha = 1.0 - (1.0 - 0.01f64).powf(1.0 / tests as f64);
    Normal::standard().inverse_cdf(1.0 - alpha / 2.0)
}
