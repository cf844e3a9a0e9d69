//! The paper's qualitative claims as assertions: reciprocity, anisotropy, Fresnel rise,
//! diffuse fade at grazing.

use super::{ashikhmin_shirley, material_grid, rng, uniform_hemisphere, view};
use glam::{Quat, Vec3};
use lobe::albedo::{diffuse_albedo, specular_albedo};
use lobe::brdf::{AshikhminShirley, Material};

fn params(m: Material) -> AshikhminShirley {
    match m {
        Material::AshikhminShirley(m) => m,
        Material::Lambert(_) => unreachable!(),
    }
}

/// f(k1, k2) = f(k2, k1) on 10⁴ random pairs for each of the 588 materials of the grid.
/// Swapping the arguments changes only the rounding of k·h (the two are equal in exact
/// arithmetic), so 1e-5 relative is allowed.
#[test]
fn reciprocity() {
    let mut rng = rng(1);
    for m in material_grid() {
        for _ in 0..10_000 {
            let (k1, k2) = (uniform_hemisphere(&mut rng), uniform_hemisphere(&mut rng));
            let (a, b) = (m.f(k1, k2), m.f(k2, k1));
            assert!((a - b).abs().max_element() <= 1e-5 * a.max_element().max(b.max_element()), "{m:?}: {a} vs {b} at {k1}, {k2}");
        }
    }
}

/// Isotropic lobes (nu = nv) are unchanged by a rotation about n; anisotropic ones are not.
/// Both are a fraction of the same evaluations: the isotropic error is rounding (1e-4
/// relative, the rotation perturbs the half vector by ~1e-7 and E ≤ 1e3 amplifies it), the
/// anisotropic change is a factor > 2 at the highlight of a 10/1000 lobe.
#[test]
fn anisotropy() {
    let mut rng = rng(2);
    let iso = ashikhmin_shirley(0.5, 0.5, 1e3, 1e3);
    let aniso = ashikhmin_shirley(0.5, 0.5, 10.0, 1e3);
    for _ in 0..10_000 {
        let (wo, wi) = (uniform_hemisphere(&mut rng), uniform_hemisphere(&mut rng));
        let r = Quat::from_rotation_z(rand::Rng::random::<f32>(&mut rng) * 6.28);
        let (a, b) = (iso.f(wo, wi), iso.f(r * wo, r * wi));
        assert!((a - b).abs().max_element() <= 1e-4 * a.max_element(), "{a} vs {b}");
    }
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
    let a0 = specular_albedo(&params(aniso), view(80.0, 0.0)).value.x;
    let a90 = specular_albedo(&params(aniso), view(80.0, 90.0)).value.x;
    assert!((a0 - a90).abs() > 0.01, "{a0} vs {a90}");
}

/// Fresnel behaviour: the specular albedo of a dielectric coating (Rs = 0.05) rises toward
/// grazing, and the diffuse term fades: diffuse dominates head-on, specular at grazing
/// (the paper's figure 3), and rho_d tends to 0 as θo → 90°.
#[test]
fn fresnel_rise_and_diffuse_fade() {
    let m = params(ashikhmin_shirley(0.05, 0.8, 400.0, 400.0));
    let thetas = [0.0, 20.0, 40.0, 60.0, 70.0, 80.0];
    let specular: Vec<f64> = thetas.iter().map(|&t| specular_albedo(&m, view(t, 0.0)).value.x).collect();
    assert!(specular.windows(2).all(|w| w[1] > w[0]), "{specular:?}");
    let diffuse: Vec<f64> = thetas.iter().map(|&t| diffuse_albedo(&m, view(t, 0.0)).x).collect();
    assert!(diffuse.windows(2).all(|w| w[1] < w[0]), "{diffuse:?}");
    assert!(diffuse[0] > 5.0 * specular[0], "head-on: diffuse {} vs specular {}", diffuse[0], specular[0]);
    let (s85, d85) = (specular_albedo(&m, view(85.0, 0.0)).value.x, diffuse_albedo(&m, view(85.0, 0.0)).x);
    assert!(s85 > d85, "grazing: specular {s85} vs diffuse {d85}");
    let d_grazing = diffuse_albedo(&m, view(89.99, 0.0)).x;
    assert!(d_grazing < 1e-3 * diffuse[0], "{d_grazing}");
}
