//! The mixture rule measured over a grid of materials (issue 26): every strategy's efficiency
//! on a furnace sphere and on a sphere under a quad light, for Rs × Rd × exponents, isotropic
//! and anisotropic. Writes docs/accuracy/mixture.csv; `python3 docs/mixture.py` draws it.
//!
//!     cargo run --release --example mixture_grid             # ~1 minute on 2 cores
//!     cargo run --release --example mixture_grid -- held-out # a grid sharing no value with it
//!
//! The held-out grid (docs/accuracy/mixture-held-out.csv) checks the rule's constants, fitted
//! on the first, out of sample. Both runs also measure scenes/default.toml (indirect light in
//! a box) at 96×72, 64 spp, printed to stderr.
//!
//! Each render uses independent samples, so relMSE comes from the film's own variance
//! (`converge::VarianceError`), with no reference render. Cost is traced rays
//! (deterministic): efficiency = 1 / (relMSE × rays).

use lobe::brdf::Sampling;
use lobe::converge::{VarianceError, mixture_scene};
use lobe::render::{Options, render};
use lobe::sampler::SamplerKind;
use lobe::scene::{Overrides, Scene};
use std::fmt::Write as _;
use std::path::Path;

/// The values of one grid.
struct Grid {
    rs: &'static [f32],
    rd: &'static [f32],
    exponents: &'static [(f32, f32)],
    csv: &'static str,
}

/// (nu, nv): isotropic 1 to 1e4, then anisotropic with a tenfold ratio and one of 1e4.
const MAIN: Grid =
    Grid { rs: &[0.02, 0.05, 0.3, 0.9, 1.0], rd: &[0.0, 0.2, 0.7], exponents: &EXPONENTS, csv: "mixture.csv" };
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
/// Every value differs from MAIN's.
const HELD_OUT: Grid = Grid {
    rs: &[0.01, 0.1, 0.6],
    rd: &[0.05, 0.4, 1.0],
    exponents: &[
        (0.0, 0.0),
        (2.0, 2.0),
        (3.0, 3.0),
        (30.0, 30.0),
        (300.0, 300.0),
        (3000.0, 3000.0),
        (2.0, 50.0),
        (5.0, 500.0),
        (30.0, 3000.0),
        (1e5, 1e5),
    ],
    csv: "mixture-held-out.csv",
};
const SPP: u32 = 64;
const SIDE: u32 = 48;

/// 1 / (relMSE × rays) of one render, relMSE from the variance layer (see the module docs).
fn efficiency(text: &str, path: &Path, size: Option<(u32, u32)>, sampling: Sampling) -> f64 {
    let overrides = Overrides {
        width: size.map(|s| s.0),
        height: size.map(|s| s.1),
        spp: size.map(|_| SPP),
        sampling: Some(sampling),
        sampler: Some(SamplerKind::Independent),
        seed: Some(5),
        ..Overrides::default()
    };
    let scene = Scene::parse(text, path, &overrides).expect("the grid's scenes are valid");
    let film = render(&scene, Options::default(), &|_| ()).expect("renders").film;
    let rel_mse = VarianceError::of(&film).rel_mse;
    1.0 / (rel_mse * film.rays as f64)
}

fn main() {
    let grid = match std::env::args().nth(1).as_deref() {
        None => MAIN,
        Some("held-out") => HELD_OUT,
        Some(other) => panic!("unknown grid {other:?}: expected none or held-out"),
    };
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let out = root.join("docs/accuracy").join(grid.csv);
    let strategies: Vec<Sampling> = Sampling::ALL.iter().map(|&(_, s)| s).collect();
    let default_scene = root.join("scenes/default.toml");
    let text = std::fs::read_to_string(&default_scene).expect("scenes/default.toml is readable");
    let effs: Vec<f64> = strategies.iter().map(|&s| efficiency(&text, &default_scene, Some((96, 72)), s)).collect();
    let mis = effs[index(&strategies, Sampling::Mis)];
    for (s, e) in strategies.iter().zip(&effs) {
        eprintln!("scenes/default.toml: mis / {} {:.2}", s.name(), mis / e);
    }
    let mut csv = String::from("scene,rs,rd,nu,nv");
    for s in &strategies {
        write!(csv, ",{}", s.name()).unwrap();
    }
    csv.push('\n');
    for lit in [false, true] {
        for &rs in grid.rs {
            for &rd in grid.rd {
                for &(nu, nv) in grid.exponents {
                    let text = mixture_scene(rs, rd, nu, nv, lit, SIDE, SPP);
                    let effs: Vec<f64> =
                        strategies.iter().map(|&s| efficiency(&text, Path::new("mixture.toml"), None, s)).collect();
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
