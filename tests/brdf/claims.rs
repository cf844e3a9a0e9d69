//! The paper's qualitative claims as assertions: reciprocity, anisotropy, Fresnel rise,
//! diffuse fade at grazing.

use super::{ashikhmin_shirley, material_grid, rng, uniform_hemisphere, view};
use glam::Vec3;
use lobe::albedo::{TOLERANCE, diffuse_albedo, specular_albedo};
use lobe::brdf::{AshikhminShirley, Material};

fn params(m: Material) -> AshikhminShirley {
    match m {
        Material::AshikhminShirley(m) => m,
        Material::Lambert(_) => unreachable!(),
    }
}

/// f(k1, k2) = f(k2, k1) on 10⁴ random pairs for each of the 588 materials of the grid.
/// The implementation is symmetric to the bit (h, k·h and 1 - k·h are computed from
/// k1 + k2 and k1 - k2), so the two must be equal exactly.
#[test]
fn reciprocity() {
    let mut rng = rng(1);
    for m in material_grid() {
        for _ in 0..10_000 {
            let (k1, k2) = (uniform_hemisphere(&mut rng), uniform_hemisphere(&mut rng));
            let (a, b) = (m.f(k1, k2), m.f(k2, k1));
            assert_eq!(a, b, "{m:?} at {k1}, {k2}");
        }
    }
}

/// Symmetries: every lobe is unchanged by mirroring u or v (exact in floating point, so up
/// to 1e-6 relative for the reordered sums); an isotropic lobe (nu = nv) also by a quarter
/// turn about n, and an anisotropic one is not — by more than 1 % on some of the pairs.
#[test]
fn anisotropy() {
    let mut rng = rng(2);
    let iso = ashikhmin_shirley(0.5, 0.5, 1e3, 1e3);
    let aniso = ashikhmin_shirley(0.5, 0.5, 10.0, 1e3);
    let mirror_u = |w: Vec3| Vec3::new(-w.x, w.y, w.z);
    let quarter_turn = |w: Vec3| Vec3::new(-w.y, w.x, w.z);
    let same = |a: Vec3, b: Vec3| (a - b).abs().max_element() <= 1e-6 * a.max_element();
    let mut changed = 0;
    for _ in 0..10_000 {
        let (wo, wi) = (uniform_hemisphere(&mut rng), uniform_hemisphere(&mut rng));
        for m in [iso, aniso] {
            assert!(same(m.f(wo, wi), m.f(mirror_u(wo), mirror_u(wi))), "{m:?} {wo} {wi}");
        }
        assert!(same(iso.f(wo, wi), iso.f(quarter_turn(wo), quarter_turn(wi))), "{wo} {wi}");
        let (a, b) = (aniso.f(wo, wi), aniso.f(quarter_turn(wo), quarter_turn(wi)));
        changed += ((a - b).abs().max_element() > 0.01 * a.max_element()) as usize;
    }
    assert!(changed > 1000, "{changed}");
    // Highlight at the mirror of wo, seen along u and along v: the wide axis (nu = 10)
    // spreads the lobe, the narrow axis (nv = 1e3) keeps it tall.
    let off = |axis: Vec3| {
        let wo = view(30.0, 0.0);
        let h = (Vec3::Z + 0.05 * axis).normalize();
        let wi = lobe::sampling::reflect(wo, h);
        aniso.f(wo, wi).x
    };
    assert!(off(Vec3::X) > 2.0 * off(Vec3::Y), "{} vs {}", off(Vec3::X), off(Vec3::Y));
    // The albedo depends on the azimuth of the view for an anisotropic lobe.
    let a0 = specular_albedo(&params(aniso), view(80.0, 0.0), TOLERANCE).value.x;
    let a90 = specular_albedo(&params(aniso), view(80.0, 90.0), TOLERANCE).value.x;
    assert!((a0 - a90).abs() > 0.01, "{a0} vs {a90}");
}

/// Fresnel behaviour: the specular albedo of a dielectric coating (Rs = 0.05) rises toward
/// grazing, and the diffuse term fades: diffuse dominates head-on, specular at grazing
/// (the paper's figure 3), and rho_d tends to 0 as θo → 90°.
#[test]
fn fresnel_rise_and_diffuse_fade() {
    let m = params(ashikhmin_shirley(0.05, 0.8, 400.0, 400.0));
    let thetas = [0.0, 20.0, 40.0, 60.0, 70.0, 80.0];
    // Up to ~40° the lobe's foreshortening (cos θi / max(cos θo, cos θi)) outweighs the
    // still-flat Fresnel term, so the rise is asserted from 40° on and overall.
    let specular: Vec<f64> = thetas.iter().map(|&t| specular_albedo(&m, view(t, 0.0), TOLERANCE).value.x).collect();
    assert!(specular[2..].windows(2).all(|w| w[1] > w[0]), "{specular:?}");
    assert!(specular[5] > 4.0 * specular[0], "{specular:?}");
    let diffuse: Vec<f64> = thetas.iter().map(|&t| diffuse_albedo(&m, view(t, 0.0)).x).collect();
    assert!(diffuse.windows(2).all(|w| w[1] < w[0]), "{diffuse:?}");
    assert!(diffuse[0] > 5.0 * specular[0], "head-on: diffuse {} vs specular {}", diffuse[0], specular[0]);
    let (s85, d85) = (specular_albedo(&m, view(85.0, 0.0), TOLERANCE).value.x, diffuse_albedo(&m, view(85.0, 0.0)).x);
    assert!(s85 > d85, "grazing: specular {s85} vs diffuse {d85}");
    let d_grazing = diffuse_albedo(&m, view(89.99, 0.0)).x;
    assert!(d_grazing < 1e-3 * diffuse[0], "{d_grazing}");
}
