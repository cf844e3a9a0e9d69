//! The default mixture against the best single strategy (issue 26, defect 3), on the cells of
//! docs/accuracy.md's grid where the former default (`mis-albedo`) fell furthest behind:
//! `mis` must keep 0.8 × the efficiency of the better of `lobe` and `cosine`.

use lobe::brdf::Sampling;
use lobe::converge::{VarianceError, mixture_scene};
use lobe::render::{Options, render};
use lobe::sampler::SamplerKind;
use lobe::scene::{Overrides, Scene};
use std::path::Path;

/// 1 / (relMSE × rays) and relMSE's relative standard error.
fn efficiency(text: &str, sampling: Sampling) -> (f64, f64) {
    let overrides = Overrides {
        sampling: Some(sampling),
        sampler: Some(SamplerKind::Independent),
        seed: Some(11),
        ..Overrides::default()
    };
    let scene = Scene::parse(text, Path::new("mixture.toml"), &overrides).unwrap();
    let film = render(&scene, Options::default(), &|_| ()).unwrap().film;
    let e = VarianceError::of(&film);
    (1.0 / (e.rel_mse * film.rays as f64), e.standard_error / e.rel_mse)
}

#[test]
fn the_default_keeps_most_of_the_best_single_strategys_efficiency() {
    // (Rs, Rd, nu = nv, lit): a broad metal, a broad coated lobe, the furnace sphere,
    // and sharp weak lobes over a diffuse term under a light. The former default gave
    // 0.23, 0.25, 0.47–0.60 (measured by `lobe converge`), 0.33 and 0.57 of the best here.
    // Last, a sharp lobe over a diffuse term in the furnace, where the mixture is 30× ahead
    // of both and `lobe` 0.2× the best: the rule must not take the furnace for a lit scene
    // (with `Lights::sample_all_direct_light` always true, it does, and fails here).
    for (rs, rd, n, lit) in [
        (0.9, 0.0, 1.0, false),
        (0.3, 0.2, 1.0, false),
        (0.05, 0.7, 5.0, false),
        (0.05, 0.2, 1e4, true),
        (0.02, 0.2, 1e3, true),
        (0.05, 0.7, 1e3, false),
    ] {
        let text = mixture_scene(rs, rd, n, n, lit, 96, 64);
        let (mis, se_mis) = efficiency(&text, Sampling::Mis);
        let (lobe, se_lobe) = efficiency(&text, Sampling::Lobe);
        let (cosine, se_cosine) = efficiency(&text, Sampling::Cosine);
        let (best, se_best) = if lobe > cosine { (lobe, se_lobe) } else { (cosine, se_cosine) };
        // The ratio's relative standard error from the two relMSE estimates (pixels are
        // independent draws; rays are exact). The test asserts its own power too: with it
        // below 0.1, a rule at 0.6 of the best or less fails, as 0.6 (1 + 3 × 0.1) < 0.8.
        let se = (se_mis * se_mis + se_best * se_best).sqrt();
        let ratio = mis / best;
        eprintln!("Rs {rs} Rd {rd} n {n} lit {lit}: mis / best {ratio:.3} ± {se:.3}");
        assert!(se < 0.1, "Rs {rs} Rd {rd} n {n}: relative standard error {se:.3}, too noisy to tell");
        assert!(ratio + 3.0 * se * ratio >= 0.8, "Rs {rs} Rd {rd} n {n} lit {lit}: mis / best = {ratio:.3} ± {se:.3}");
    }
}
