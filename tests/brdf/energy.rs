//! Energy conservation: directional albedo <= 1 over the whole parameter grid.
//!
//! The albedo comes from `lobe::albedo`'s deterministic quadrature, which calls the BRDF's
//! own `rho_s` and `rho_d`, here to an error estimate of 1e-5 (the bound includes it, so a
//! tighter one would only cost time). The bound allowed is 1 + the quadrature's error estimate +
//! 1e-5, the last for f32 rounding in the integrand (relative error about 1e-6 at each node).
//! Rs enters linearly, so the three Rs < 1 of the grid ride in the three colour channels of
//! one material and Rs = 1 in a second: the quadrature then refines on the worst channel.

use super::{EXPONENTS, RD, RS, view};
use glam::Vec3;
use lobe::albedo::{diffuse_albedo, specular_albedo};
use lobe::brdf::AshikhminShirley;

const THETAS: [f64; 7] = [0.0, 30.0, 60.0, 80.0, 85.0, 89.0, 89.9];
const ROUNDING: f64 = 1e-5;

/// Checks every Rs, Rd and incidence for the exponent pair (nu, nv); returns the largest albedo.
fn check_exponents(nu: f32, nv: f32) -> f64 {
    let rs_sets = [Vec3::new(RS[0], RS[1], RS[2]), Vec3::splat(RS[3])];
    let azimuths: &[f64] = if nu == nv { &[0.0] } else { &[0.0, 45.0, 90.0] };
    let mut largest = 0.0f64;
    for theta in THETAS {
        for &phi in azimuths {
            let wo = view(theta, phi);
            for rs in rs_sets {
                let specular = specular_albedo(&AshikhminShirley::new(rs, Vec3::ZERO, nu, nv).unwrap(), wo, 1e-5);
                for rd in RD {
                    let m = AshikhminShirley::new(rs, Vec3::splat(rd), nu, nv).unwrap();
                    let albedo = specular.value + diffuse_albedo(&m, wo);
                    let bound = 1.0 + specular.error + ROUNDING;
                    assert!(
                        albedo.max_element() <= bound,
                        "albedo {albedo} > {bound} for rs={rs} rd={rd} nu={nu} nv={nv} θo={theta} φo={phi}"
                    );
                    assert!(
                        specular.error < 1e-3,
                        "quadrature did not converge: {specular:?} nu={nu} nv={nv} θo={theta}"
                    );
                    largest = largest.max(albedo.max_element());
                }
            }
        }
    }
    largest
}

fn check_rows(rows: &[f32]) {
    for &nu in rows {
        for nv in EXPONENTS {
            check_exponents(nu, nv);
        }
    }
}

// Split by nu so that the test harness runs the grid on both cores.
#[test]
fn albedo_at_most_one_for_low_nu() {
    check_rows(&EXPONENTS[..3]);
}

#[test]
fn albedo_at_most_one_for_high_nu() {
    check_rows(&EXPONENTS[3..]);
}

/// The bound is not vacuous: a white, nearly Lambertian coating comes close to it.
#[test]
fn the_bound_is_nearly_reached() {
    let largest = check_exponents(0.0, 0.0);
    assert!(largest > 0.95, "{largest}");
}
