//! Environment maps that are not constant: the file's orientation as README documents it, and
//! the importance sampler against its own density.
//!
//! The map is 16 × 8 texels whose value is the octant of its texel's centre direction (1 to 8),
//! laid out here by README's convention, written independently of lobe's code: column x is the
//! azimuth φ = 2π(x + ½)/width about +y, from +x toward +z; row y the polar angle
//! θ = π(y + ½)/height from +y, row 0 straight up.

use super::temp_dir;
use glam::{Vec2, Vec3};
use lobe::lights::{Environment, EnvironmentMap, EnvironmentSample};
use lobe::scene::{Overrides, Scene};
use rand::Rng;
use rand::SeedableRng;
use statrs::distribution::{ChiSquared, ContinuousCDF};
use std::f32::consts::PI;

const W: usize = 16;
const H: usize = 8;

fn octant(d: Vec3) -> f32 {
    1.0 + (d.x > 0.0) as u8 as f32 + 2.0 * (d.y > 0.0) as u8 as f32 + 4.0 * (d.z > 0.0) as u8 as f32
}

/// The map's environment, loaded from an EXR through a scene file as a user's would be.
fn octant_environment() -> EnvironmentMap {
    let dir = temp_dir("env-octants");
    exr::prelude::write_rgb_file(dir.join("octants.exr"), W, H, |x, y| {
        let (phi, theta) = (2.0 * PI * (x as f32 + 0.5) / W as f32, PI * (y as f32 + 0.5) / H as f32);
        let v = octant(Vec3::new(theta.sin() * phi.cos(), theta.cos(), theta.sin() * phi.sin()));
        (v, v, v)
    })
    .unwrap();
    let text = "[camera]\nposition = [0.0, 0.0, 0.0]\nlook_at = [0.0, 0.0, -1.0]\nfov_y = 40.0\n\
                [film]\nwidth = 4\nheight = 4\n[environment]\nmap = \"octants.exr\"\n";
    let scene = Scene::parse(text, &dir.join("s.toml"), &Overrides::default()).unwrap_or_else(|e| panic!("{e:#}"));
    match scene.lights.environment.clone() {
        Some(Environment::Map(map)) => map,
        other => panic!("the scene has its map, not {other:?}"),
    }
}

/// Each octant's diagonal direction sees that octant's value: +y is up (row 0), the azimuth
/// runs from +x toward +z. Read upside down or mirrored, the map shows another octant's.
#[test]
fn an_environment_map_is_oriented_as_documented() {
    let env = octant_environment();
    for k in 0..8 {
        let d = Vec3::new(
            if k & 1 != 0 { 1.0 } else { -1.0 },
            if k & 2 != 0 { 1.0 } else { -1.0 },
            if k & 4 != 0 { 1.0 } else { -1.0 },
        )
        .normalize();
        assert_eq!(env.radiance(d).x, octant(d), "direction {d}");
    }
}

/// Directions drawn by `EnvironmentMap::sample` fall in 64 × 32 lat-long cells (each texel cut in
/// 4 × 4) as often as its `pdf` says: a χ² test at α = 0.01 over 2·10⁵ samples, the expected
/// share of a cell being the pdf integrated over it (8 × 8 points a cell, each weighted by its
/// solid angle). The returned pdf must also be `pdf` at the returned direction.
#[test]
fn environment_sampling_follows_its_own_density() {
    let env = octant_environment();
    let (cw, ch) = (4 * W, 4 * H);
    let mut observed = vec![0u64; cw * ch];
    let mut rng = rand_pcg::Pcg32::seed_from_u64(17);
    const N: u64 = 200_000;
    let mut disagree = Vec::new();
    for _ in 0..N {
        let EnvironmentSample { wi, pdf } = env.sample(Vec2::new(rng.random(), rng.random()));
        if (pdf - env.pdf(wi)).abs() > 1e-4 * pdf {
            disagree.push(format!("{wi}: {pdf} against {}", env.pdf(wi)));
        }
        let phi = wi.z.atan2(wi.x).rem_euclid(2.0 * PI);
        let theta = wi.y.clamp(-1.0, 1.0).acos();
        let (x, y) =
            (((phi / (2.0 * PI) * cw as f32) as usize).min(cw - 1), ((theta / PI * ch as f32) as usize).min(ch - 1));
        observed[y * cw + x] += 1;
    }
    // A direction drawn within f32's rounding of a texel's edge may be looked up in its
    // neighbour: allowed for one sample in 10⁴, nowhere near the poles' old 30 %.
    assert!(
        disagree.len() as u64 <= N / 10_000,
        "{} samples' pdf disagree with pdf(wi): {:?}",
        disagree.len(),
        &disagree[..disagree.len().min(5)]
    );
    const SUB: usize = 8;
    let expected: Vec<f64> = (0..cw * ch)
        .map(|cell| {
            let (x, y) = (cell % cw, cell / cw);
            let mut p = 0.0;
            for j in 0..SUB {
                for i in 0..SUB {
                    let phi = 2.0 * PI * (x as f32 + (i as f32 + 0.5) / SUB as f32) / cw as f32;
                    let theta = PI * (y as f32 + (j as f32 + 0.5) / SUB as f32) / ch as f32;
                    let d = Vec3::new(theta.sin() * phi.cos(), theta.cos(), theta.sin() * phi.sin());
                    let domega = (2.0 * PI / cw as f32) * (PI / ch as f32) * theta.sin() / (SUB * SUB) as f32;
                    p += (env.pdf(d) * domega) as f64;
                }
            }
            p
        })
        .collect();
    let total: f64 = expected.iter().sum();
    assert!((total - 1.0).abs() < 2e-3, "the density integrates to {total}");
    let chi2: f64 = observed
        .iter()
        .zip(&expected)
        .filter(|(_, e)| **e * N as f64 >= 5.0)
        .map(|(o, e)| {
            let e = e / total * N as f64;
            (*o as f64 - e).powi(2) / e
        })
        .sum();
    let cells = expected.iter().filter(|e| **e * N as f64 >= 5.0).count();
    let p = ChiSquared::new((cells - 1) as f64).unwrap().sf(chi2);
    assert!(p > 0.01, "χ² = {chi2:.1} over {cells} cells, p = {p:.2e}");
}
