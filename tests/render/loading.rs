//! Determinism and the loader's errors.

use super::{render_film, scene, temp_dir};
use lobe::brdf::Sampling;
use lobe::scene::Scene;
use std::path::Path;

const SMALL: &str = r#"
[camera]
position = [0.0, 1.0, 5.0]
look_at = [0.0, 0.0, 0.0]
fov_y = 30.0
[film]
width = 40
height = 30
[render]
spp = 8
[environment]
radiance = 0.2
[materials.a]
type = "ashikhmin-shirley"
rs = 0.9
nu = 10.0
nv = 300.0
[materials.b]
type = "lambert"
rd = [0.6, 0.5, 0.4]
[[shapes]]
type = "cylinder"
base = [0.5, -1.0, 0.0]
axis = [0.0, 2.0, 0.0]
radius = 0.5
material = "a"
[[shapes]]
type = "quad"
corner = [-5.0, -1.0, -5.0]
edge1 = [10.0, 0.0, 0.0]
edge2 = [0.0, 0.0, 10.0]
material = "b"
[[lights]]
type = "quad"
corner = [-1.0, 3.0, -1.0]
edge1 = [0.0, 0.0, 2.0]
edge2 = [2.0, 0.0, 0.0]
radiance = 8.0
"#;

/// One thread and two give the same bits: randomness depends on (seed, pixel, sample) only.
#[test]
fn one_thread_and_two_give_identical_images() {
    let s = scene(SMALL);
    let (a, b) = (render_film(&s, 1), render_film(&s, 2));
    assert_eq!(a.mean(), b.mean());
    assert_eq!(a.variance(), b.variance());
    assert!(a.mean().iter().all(|p| p.is_finite()));
    assert!(a.mean().iter().any(|p| p.x > 0.01), "the scene is lit");
}

fn error_of(text: &str) -> String {
    match Scene::parse(text, Path::new("bad.toml"), &lobe::scene::Overrides::default()) {
        Ok(_) => panic!("accepted:\n{text}"),
        Err(e) => format!("{e:#}"),
    }
}

/// Bad input names the file, the key and what was expected.
#[test]
fn bad_scenes_are_refused_with_the_key_and_what_was_expected() {
    let cases: [(&str, &str, &str); 10] = [
        ("fov_y = 30.0", "fov_y = 30.0\nfov = 3", "unknown field `fov`"),
        ("rs = 0.9\nnu = 10.0", "rs = 0.9\nnu = -10.0", "materials.a: nu = -10: expected a finite exponent >= 0"),
        ("rd = [0.6, 0.5, 0.4]", "rd = [0.6, 0.5, 1.4]", "materials.b: rd = [0.6, 0.5, 1.4]"),
        ("material = \"a\"", "material = \"nope\"", "shapes[0].material = \"nope\": no such material (defined: a, b)"),
        ("radiance = 8.0", "radiance = -8.0", "lights[0].radiance = [-8, -8, -8]: expected finite radiance >= 0"),
        (
            "edge2 = [2.0, 0.0, 0.0]\nradiance",
            "edge2 = [0.0, 0.0, 4.0]\nradiance",
            "lights[0]: edge1 = [0, 0, 2] and edge2 = [0, 0, 4] span no area",
        ),
        ("fov_y = 30.0", "fov_y = 180.0", "camera.fov_y = 180: expected degrees in (0, 180)"),
        ("look_at = [0.0, 0.0, 0.0]", "look_at = [0.0, 1.0, 5.0]", "camera.look_at equals camera.position"),
        ("width = 40", "width = 0", "film is 0×30"),
        ("width = 40\nheight = 30", "width = 65536\nheight = 65536", "too large"),
    ];
    for (from, to, message) in cases {
        assert!(SMALL.contains(from), "{from}");
        let e = error_of(&SMALL.replacen(from, to, 1));
        assert!(e.contains("bad.toml") && e.contains(message), "expected `{message}` in: {e}");
    }
    let e = error_of("[camera\n");
    assert!(e.contains("bad.toml") && e.contains("line 1"), "{e}");
    let e = error_of(&SMALL.replacen("radius = 0.5", "radius = nan", 1));
    assert!(e.contains("shapes[0].radius = NaN: expected a finite number > 0"), "{e}");
    let e = error_of(&SMALL.replacen(
        "[materials.b]",
        "[[shapes]]\ntype = \"mesh\"\nfile = \"missing.obj\"\n[materials.b]",
        1,
    ));
    assert!(e.contains("missing.obj: no such mesh file"), "{e}");
}

#[test]
fn overrides_set_any_key() {
    let o = lobe::scene::parse_defines(["render.spp=3", "materials.a.nu=77"]).unwrap();
    let s = Scene::parse(SMALL, Path::new("x.toml"), &lobe::scene::Overrides::defines(o)).unwrap();
    assert_eq!(s.settings.spp, 3);
    let lobe::brdf::Material::AshikhminShirley(a) = s.materials[0] else { panic!() };
    assert_eq!(a.nu(), 77.0);
    let many = lobe::scene::Overrides::defines(lobe::scene::parse_defines(["render.spp=many"]).unwrap());
    let e = Scene::parse(SMALL, Path::new("x.toml"), &many).err().unwrap();
    assert!(format!("{e:#}").contains("spp"), "{e:#}");
}

/// MTL keys map onto the model: Kd → rd, Ks → rs, Ns → nu = nv, Nu/Nv override, Ke emits.
#[test]
fn mtl_materials_and_emitters_load() {
    let dir = temp_dir("mtl");
    std::fs::write(dir.join("m.mtl"), "newmtl shiny\nKd 0.5 0.4 0.3\nKs 0.05 0.05 0.05\nNs 100\nNu 20\nanisor 0.25\nnewmtl lamp\nKd 0 0 0\nKe 4 4 4\n").unwrap();
    std::fs::write(
        dir.join("m.obj"),
        "mtllib m.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nv 1 0 1\nv 0 1 1\nv 2 2 2\nusemtl shiny\nf 1 2 3\nf 1 2 7\nusemtl lamp\nf 4 5 6\nf 1 1 2\n",
    )
    .unwrap();
    let text = SMALL.replacen("[materials.b]", "[[shapes]]\ntype = \"mesh\"\nfile = \"m.obj\"\n[materials.b]", 1);
    let s = Scene::parse(&text, &dir.join("s.toml"), &lobe::scene::Overrides::default())
        .unwrap_or_else(|e| panic!("{e:#}"));
    let shiny = s.materials.iter().find_map(|m| match m {
        lobe::brdf::Material::AshikhminShirley(a) if a.nu() == 20.0 => Some(*a),
        _ => None,
    });
    let shiny = shiny.expect("the shiny MTL material");
    assert_eq!((shiny.nu(), shiny.nv()), (20.0, 100.0));
    assert_eq!(shiny.rd(), glam::Vec3::new(0.5, 0.4, 0.3));
    assert_eq!(s.lights.area.len(), 2, "the scene's quad light and the one emissive triangle");
    assert!(s.warnings.iter().any(|w| w.contains("skipped 1 degenerate")), "{:?}", s.warnings);
    assert_eq!(s.triangles, 3);
}

/// What an OBJ or MTL holds that lobe does not use is named once per file, with the line each
/// key first appears on: a Blender export's `s`, `Ka`, `Ni`, `d`, `illum`, a bump map.
#[test]
fn statements_lobe_ignores_are_listed_once_per_file() {
    let dir = temp_dir("ignored");
    std::fs::write(
        dir.join("m.mtl"),
        "# Blender MTL\nnewmtl a\nNs 250\nKa 1 1 1\nKd 0.8 0.8 0.8\nKs 0.5 0.5 0.5\nNi 1.45\nd 1\nillum 2\nnewmtl b\nKa 0 0 0\nmap_Bump n.png\nd 0.5\n",
    )
    .unwrap();
    std::fs::write(
        dir.join("m.obj"),
        "mtllib m.mtl\no quad\nv 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvn 0 0 1\ns 1\nusemtl a\nf 1/1/1 2/1/1 3/1/1\nl 1 2\ns off\n",
    )
    .unwrap();
    let text = SMALL.replacen("[materials.b]", "[[shapes]]\ntype = \"mesh\"\nfile = \"m.obj\"\n[materials.b]", 1);
    let s = Scene::parse(&text, &dir.join("s.toml"), &lobe::scene::Overrides::default())
        .unwrap_or_else(|e| panic!("{e:#}"));
    let of = |file: &str| -> Vec<&String> { s.warnings.iter().filter(|w| w.contains(file)).collect() };
    assert_eq!(of("m.obj").len(), 1, "{:?}", s.warnings);
    assert!(
        of("m.obj")[0].ends_with("m.obj: lobe ignores these statements: s (line 8), l (line 11)"),
        "{:?}",
        s.warnings
    );
    assert_eq!(of("m.mtl").len(), 1, "{:?}", s.warnings);
    assert!(
        of("m.mtl")[0].ends_with("m.mtl: lobe ignores these statements: Ka (line 4), Ni (line 7), d (line 8), illum (line 9), map_Bump (line 12)"),
        "{:?}",
        s.warnings
    );
}

/// A lat-long map of constant 0.5 scaled by 2 lights the scene as a constant environment of
/// 1 does: the two image means agree within 4 combined standard errors. The map takes light
/// samples and the constant does not, so this also holds the two estimators to one answer.
#[test]
fn an_environment_map_matches_the_constant_it_equals() {
    let dir = temp_dir("env");
    let (w, h) = (32usize, 16usize);
    exr::prelude::write_rgb_file(dir.join("half.exr"), w, h, |_, _| (0.5f32, 0.5f32, 0.5f32)).unwrap();
    let base = SMALL.replace("radiance = 0.2", "radiance = 1.0");
    let constant = Scene::parse(&base, &dir.join("a.toml"), &lobe::scene::Overrides::default()).unwrap();
    let mapped = Scene::parse(
        &base.replace("radiance = 1.0\n[materials.a]", "radiance = 2.0\nmap = \"half.exr\"\n[materials.a]"),
        &dir.join("b.toml"),
        &lobe::scene::Overrides::default(),
    )
    .unwrap_or_else(|e| panic!("{e:#}"));
    let mean = |s: &Scene| {
        let f = render_film(s, 2);
        let n = f.mean().len() as f64;
        let m = f.mean().iter().map(|p| p.x as f64).sum::<f64>() / n;
        let var = f.variance().iter().map(|v| v.x as f64 / f.spp as f64).sum::<f64>() / (n * n);
        (m, var)
    };
    let ((a, va), (b, vb)) = (mean(&constant), mean(&mapped));
    assert!((a - b).abs() < 4.0 * (va + vb).sqrt(), "{a} vs {b} (σ = {})", (va + vb).sqrt());
    assert!(a > 0.1);
}

/// A constant environment is left to BRDF sampling (no light-sample density toward it) under
/// every strategy, the lobe's included since its defensive cosine share; an environment map
/// always takes light samples.
#[test]
fn only_an_environment_map_takes_light_samples() {
    let dir = temp_dir("env-sampling");
    exr::prelude::write_rgb_file(dir.join("half.exr"), 8, 4, |_, _| (0.5f32, 0.5f32, 0.5f32)).unwrap();
    let mapped = SMALL.replace("radiance = 0.2\n[materials.a]", "radiance = 0.2\nmap = \"half.exr\"\n[materials.a]");
    for (text, sampling, light_sampled) in
        [(SMALL, "mis", false), (SMALL, "cosine", false), (SMALL, "lobe", false), (&mapped[..], "mis", true)]
    {
        let overrides =
            lobe::scene::Overrides { sampling: Sampling::from_name(sampling), ..lobe::scene::Overrides::default() };
        let s = Scene::parse(text, &dir.join("s.toml"), &overrides).unwrap_or_else(|e| panic!("{e:#}"));
        assert_eq!(
            s.lights.environment_seen(glam::Vec3::X).unwrap().pdf > 0.0,
            light_sampled,
            "{sampling}, map: {}",
            text.contains("map")
        );
    }
}

#[test]
fn an_unknown_sampling_strategy_lists_the_known_ones() {
    let e = error_of(&SMALL.replace("spp = 8", "spp = 8\nsampling = \"importance\""));
    assert!(
        e.contains(
            "render.sampling = \"importance\": expected one of mis, mis-half, mis-fresnel, mis-albedo, lobe, cosine"
        ),
        "{e}"
    );
}
