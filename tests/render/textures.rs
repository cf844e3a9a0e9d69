//! Textured OBJ meshes: `map_Kd` (and a scene file's `rd = { texture = … }`) shown the right
//! way up with the colours decoded, and the errors for a missing texture and a mesh without
//! texture coordinates.

use super::{render_film, temp_dir};
use lobe::scene::{Overrides, Scene};
use std::path::Path;

/// A camera with a 90° view at distance 1 from the quad [-1, 1]² (z = 0), which then fills
/// the 32 × 32 image exactly, in a white furnace; one interaction, so each sample of a Lambert
/// surface is exactly Rd (cosine sampling's weight, times the sky's 1).
const SCENE: &str = r#"
[camera]
position = [0.0, 0.0, 1.0]
look_at = [0.0, 0.0, 0.0]
fov_y = 90.0
[film]
width = 32
height = 32
[environment]
radiance = 1.0
[render]
spp = 4
max_bounces = 1
[[shapes]]
type = "mesh"
file = "quad.obj"
"#;
/// vt (0, 0) at the bottom-left corner (-1, -1), as OBJ has it.
const QUAD: &str = "mtllib quad.mtl\nv -1 -1 0\nv 1 -1 0\nv 1 1 0\nv -1 1 0\nvt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nusemtl t\nf 1/1 2/2 3/3\nf 1/1 3/3 4/4\n";

/// The four quadrants' colours as stored (top-left, top-right, bottom-left, bottom-right of the
/// image file), each 2 × 2 texels of a 4 × 4 texture: around a quadrant's centre the bilinear
/// filter then blends texels of one colour only.
const QUADRANTS: [[u8; 3]; 4] = [[200, 30, 30], [30, 200, 30], [30, 30, 200], [128, 128, 128]];

fn quadrant(x: u32, y: u32) -> usize {
    (y / 2 * 2 + x / 2) as usize
}

fn decode(c: u8) -> f32 {
    let c = c as f32 / 255.0;
    if c <= 0.04045 { c / 12.92 } else { ((c + 0.055) / 1.055).powf(2.4) }
}

fn load(dir: &Path, text: &str) -> anyhow::Result<Scene> {
    Scene::parse(text, &dir.join("s.toml"), &Overrides::default())
}

/// The rendered pixel at each quadrant's centre, (top-left, top-right, bottom-left, bottom-right).
fn centres(scene: &Scene) -> [glam::Vec3; 4] {
    let film = render_film(scene, 2);
    let pixels = film.mean();
    [(8, 8), (24, 8), (8, 24), (24, 24)].map(|(x, y)| pixels[y * 32 + x])
}

#[test]
fn a_textured_quad_shows_each_texel_the_right_way_up_and_decoded() {
    let dir = temp_dir("texture");
    let png = image::RgbImage::from_fn(4, 4, |x, y| image::Rgb(QUADRANTS[quadrant(x, y)]));
    png.save(dir.join("tex.png")).unwrap();
    std::fs::write(dir.join("quad.obj"), QUAD).unwrap();
    std::fs::write(dir.join("quad.mtl"), "newmtl t\nmap_Kd tex.png\n").unwrap();
    let scene = load(&dir, SCENE).unwrap_or_else(|e| panic!("{e:#}"));
    assert!(scene.warnings.is_empty(), "{:?}", scene.warnings);
    for (pixel, stored) in centres(&scene).iter().zip(QUADRANTS) {
        let expected = glam::Vec3::from_array(stored.map(decode));
        assert!((*pixel - expected).abs().max_element() < 1e-5, "{pixel} against the texel {stored:?} = {expected}");
    }
    // The same texture named in the scene file, on the same mesh; and as a linear EXR.
    let by_scene = SCENE.to_string()
        + "material = \"wood\"\n[materials.wood]\ntype = \"lambert\"\nrd = { texture = \"tex.png\" }\n";
    let from_scene = centres(&load(&dir, &by_scene).unwrap_or_else(|e| panic!("{e:#}")));
    assert_eq!(from_scene, centres(&scene));
    let linear = [[0.6f32, 0.1, 0.1], [0.1, 0.6, 0.1], [0.1, 0.1, 0.6], [0.3, 0.3, 0.3]];
    exr::prelude::write_rgb_file(dir.join("tex.exr"), 4, 4, |x, y| {
        let c = linear[quadrant(x as u32, y as u32)];
        (c[0], c[1], c[2])
    })
    .unwrap();
    // map_Ks gives Rs (and makes the material Ashikhmin–Shirley), map_Kd Rd.
    std::fs::write(dir.join("quad.mtl"), "newmtl t\nKd 0.2 0.2 0.2\nNs 10\nmap_Ks tex.png\n").unwrap();
    let specular = load(&dir, SCENE).unwrap_or_else(|e| panic!("{e:#}"));
    let shape = specular.shapes.iter().find(|s| s.mesh.is_some()).unwrap();
    assert_eq!((shape.maps.rs.is_some(), shape.maps.rd.is_some()), (true, false));
    assert!(matches!(specular.materials[shape.material as usize], lobe::brdf::Material::AshikhminShirley(_)));
    let exr = centres(&load(&dir, &by_scene.replace("tex.png", "tex.exr")).unwrap_or_else(|e| panic!("{e:#}")));
    for (pixel, expected) in exr.iter().zip(linear) {
        assert!((*pixel - glam::Vec3::from_array(expected)).abs().max_element() < 1e-5, "{pixel} against {expected:?}");
    }
}

#[test]
fn a_missing_texture_and_a_mesh_without_coordinates_are_errors() {
    let dir = temp_dir("texture-errors");
    std::fs::write(dir.join("quad.obj"), QUAD).unwrap();
    std::fs::write(dir.join("quad.mtl"), "# a lamp\nnewmtl t\nKd 0.5 0.5 0.5\nmap_Kd missing.png\n").unwrap();
    let e = format!("{:#}", load(&dir, SCENE).err().expect("a missing texture is refused"));
    assert!(e.contains("quad.mtl:4: map_Kd missing.png") && e.contains("missing.png: no such texture file"), "{e}");
    std::fs::write(dir.join("bad.png"), "not a png").unwrap();
    std::fs::write(dir.join("quad.mtl"), "newmtl t\nmap_Kd bad.png\n").unwrap();
    let e = format!("{:#}", load(&dir, SCENE).err().expect("an unreadable texture is refused"));
    assert!(e.contains("quad.mtl:2: map_Kd bad.png") && e.contains("not a readable PNG, JPEG or EXR texture"), "{e}");
    std::fs::write(dir.join("quad.mtl"), "newmtl t\nmap_Kd -s 2 2 1 tex.png\n").unwrap();
    let e = format!("{:#}", load(&dir, SCENE).err().expect("texture options are refused"));
    assert!(e.contains("quad.mtl:2") && e.contains("texture options"), "{e}");
    image::RgbImage::new(2, 2).save(dir.join("tex.png")).unwrap();
    std::fs::write(dir.join("quad.mtl"), "newmtl t\nmap_Kd tex.png\n").unwrap();
    std::fs::write(
        dir.join("quad.obj"),
        QUAD.replace("vt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\n", "")
            .replace("/1", "")
            .replace("/2", "")
            .replace("/3", "")
            .replace("/4", ""),
    )
    .unwrap();
    let e = format!("{:#}", load(&dir, SCENE).err().expect("a textured mesh without vt is refused"));
    assert!(e.contains("quad.obj") && e.contains("expected texture coordinates (vt)"), "{e}");
    let sphere = SCENE.replace(
        "type = \"mesh\"\nfile = \"quad.obj\"",
        "type = \"sphere\"\ncenter = [0.0, 0.0, -2.0]\nradius = 1.0\nmaterial = \"wood\"",
    ) + "[materials.wood]\ntype = \"lambert\"\nrd = { texture = \"tex.png\" }\n";
    let e = format!("{:#}", load(&dir, &sphere).err().expect("a textured sphere is refused"));
    assert!(e.contains("shapes[0]") && e.contains("expected a mesh with texture coordinates"), "{e}");
}
