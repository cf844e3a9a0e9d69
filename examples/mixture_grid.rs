//! The mixture rule measured over a grid of materials (issue 26): every strategy's efficiency
//! on a furnace sphere and on a sphere under a quad light, for Rs × Rd × exponents, isotropic
//! and anisotropic. Writes docs/accuracy/mixture.csv; `python3 docs/mixture.py` draws it.
//!
//!     cargo run --release --example mixture_grid      # ~5 minutes on 2 cores
//!
//! Each render uses independent samples, so every pixel's estimate is a mean of independent
//! draws and its squared error is, in expectation, its sample variance over spp: relMSE is
//! taken from the film's variance, mean over pixels of var / (spp (m² + 0.01)), with no
//! reference render. Cost is traced rays (deterministic): efficiency = 1 / (relMSE × rays).

use lobe::brdf::Sampling;
use lobe::render::{Options, render};
use lobe::sampler::SamplerKind;
use lobe::scene::{Overrides, Scene};
use std::fmt::Write as _;
use std::path::Path;

const RS: [f32; 5] = [0.02, 0.05, 0.3, 0.9, 1.0];
const RD: [f32; 3] = [0.0, 0.2, 0.7];
/// (nu, nv): isotropic 1 to 1e4, then anisotropic with a tenfold ratio and one of 1e4.
const EXPONENTS: [(f32, f32); 10] = [
    (1.0, 1.0),
    (10.0, 10.0),
    (100.0, 100.0),
    (1e3, 1e3),
    (1e4, 1e4),
    (1.0, 10.0),
    (10.0, 100.0),
    (100.0, 1e3),
    (1e3, 1e4),
    (1.0, 1e4),
];
const SPP: u32 = 64;
const SIDE: u32 = 48;

/// The scene's text for one material; `lit` is the quad-light scene, else the furnace.
fn scene_text(rs: f32, rd: f32, nu: f32, nv: f32, lit: bool) -> String {
    let lighting = if lit {
        "[[lights]]\ntype = \"quad\"\ncorner = [-1.0, 2.0, 2.0]\nedge1 = [2.0, 0.0, 0.0]\nedge2 = [0.0, -0.5, 1.0]\nradiance = 5.0\n"
    } else {
        "[environment]\nradiance = 1.0\n"
    };
    format!(
        "[camera]\nposition = [0.0, 0.0, 4.0]\nlook_at = [0.0, 0.0, 0.0]\nfov_y = 32.0\n\
         [film]\nwidth = {SIDE}\nheight = {SIDE}\n{lighting}\
         [materials.m]\ntype = \"ashikhmin-shirley\"\nrs = {rs}\nrd = {rd}\nnu = {nu}\nnv = {nv}\n\
         [[shapes]]\ntype = \"sphere\"\ncenter = [0.0, 0.0, 0.0]\nradius = 1.0\nmaterial = \"m\"\n\
         [render]\nspp = {SPP}\nmax_bounces = 8\n"
    )
}

/// 1 / (relMSE × rays) of one render, relMSE from the variance layer (see the module docs).
fn efficiency(text: &str, sampling: Sampling) -> f64 {
    let overrides = Overrides {
        sampling: Some(sampling),
        sampler: Some(SamplerKind::Independent),
        seed: Some(5),
        ..Overrides::default()
    };
    let scene = Scene::parse(text, Path::new("mixture.toml"), &overrides).expect("the grid's scenes are valid");
    let film = render(&scene, Options::default(), &|_| ()).expect("renders").film;
    let spp = f64::from(film.spp);
    let rel_mse = film
        .mean()
        .iter()
        .zip(film.variance())
        .map(|(m, v)| {
            let (m, v) = (m.as_dvec3(), v.as_dvec3());
            (v / (spp * (m * m + 0.01))).element_sum() / 3.0
        })
        .sum::<f64>()
        / film.mean().len() as f64;
    1.0 / (rel_mse * film.rays as f64)
}

fn main() {
    let out = Path::new(env!("CARGO_MANIFEST_DIR")).join("docs/accuracy/mixture.csv");
    let strategies: Vec<Sampling> = Sampling::ALL.iter().map(|&(_, s)| s).collect();
    let mut csv = String::from("scene,rs,rd,nu,nv");
    for s in &strategies {
        write!(csv, ",{}", s.name()).unwrap();
    }
    csv.push('\n');
    for lit in [false, true] {
        for rs in RS {
            for rd in RD {
                for (nu, nv) in EXPONENTS {
                    let text = scene_text(rs, rd, nu, nv, lit);
                    let effs: Vec<f64> = strategies.iter().map(|&s| efficiency(&text, s)).collect();
                    let scene = if lit { "direct" } else { "furnace" };
                    write!(csv, "{scene},{rs},{rd},{nu},{nv}").unwrap();
                    for e in &effs {
                        write!(csv, ",{e:.4e}").unwrap();
                    }
                    csv.push('\n');
                    let best_single =
                        effs[index(&strategies, Sampling::Lobe)].max(effs[index(&strategies, Sampling::Cosine)]);
                    eprintln!(
                        "{scene} Rs {rs} Rd {rd} nu {nu} nv {nv}: mis / best single {:.2}",
                        effs[index(&strategies, Sampling::Mis)] / best_single
                    );
                }
            }
        }
    }
    std::fs::write(&out, csv).expect("docs/accuracy/ is writable");
    eprintln!("wrote {}", out.display());
}

fn index(strategies: &[Sampling], s: Sampling) -> usize {
    strategies.iter().position(|&x| x == s).expect("every strategy is measured")
}
