//! Reflectance textures (`map_Kd` → Rd, `map_Ks` → Rs, or a scene file's `rd = { texture = … }`):
//! PNG, JPEG or EXR, looked up by a mesh's texture coordinates with bilinear filtering and
//! repeat wrapping.

use anyhow::{Context, Result, bail};
use glam::{Vec2, Vec3};
use std::path::Path;

/// An image of reflectances in [0, 1], linear RGB, row-major from the top-left.
#[derive(Clone, Debug)]
pub struct Texture {
    width: usize,
    height: usize,
    texels: Vec<Vec3>,
}

/// The sRGB transfer function's inverse (IEC 61966-2-1): an encoded value in [0, 1] to linear.
fn srgb_to_linear(c: f32) -> f32 {
    if c <= 0.04045 { c / 12.92 } else { ((c + 0.055) / 1.055).powf(2.4) }
}

impl Texture {
    /// Decodes `bytes`, read from `path`: an EXR is taken as linear, a PNG or JPEG (8 or 16 bits a channel) as
    /// sRGB-encoded, as colour maps are; grey images give grey, alpha is not read. A texel
    /// outside [0, 1] (an EXR's) is refused: these are reflectances.
    pub fn load(path: &Path, bytes: &[u8]) -> Result<Texture> {
        let is_exr = path.extension().is_some_and(|e| e.eq_ignore_ascii_case("exr"));
        let (width, height, texels) = if is_exr {
            let image = crate::output::decode_image(path, bytes)?;
            (image.width, image.height, image.rgb)
        } else {
            let image = ::image::ImageReader::new(std::io::Cursor::new(bytes))
                .with_guessed_format()
                .map_err(anyhow::Error::from)
                .and_then(|r| r.decode().map_err(anyhow::Error::from))
                .with_context(|| format!("{}: not a readable PNG, JPEG or EXR texture", path.display()))?;
            let (width, height) = (image.width() as usize, image.height() as usize);
            let rgb = image.to_rgb32f();
            let texels = rgb.pixels().map(|p| Vec3::from_array(p.0.map(srgb_to_linear))).collect();
            (width, height, texels)
        };
        if width == 0 || height == 0 {
            bail!("{}: an empty image: expected a texture of at least one texel", path.display());
        }
        if let Some(i) =
            texels.iter().position(|t| !(t.is_finite() && t.min_element() >= 0.0 && t.max_element() <= 1.0))
        {
            bail!(
                "{}: texel ({}, {}) = {}: expected a reflectance in [0, 1] per channel",
                path.display(),
                i % width,
                i / width,
                texels[i]
            );
        }
        Ok(Texture { width, height, texels })
    }

    /// The texture at texture coordinates `uv`, OBJ's convention (vt (0, 0) is the image's
    /// bottom-left corner, (1, 1) its top-right), bilinear between texel centres, repeating
    /// past [0, 1).
    pub fn eval(&self, uv: Vec2) -> Vec3 {
        let (w, h) = (self.width as f32, self.height as f32);
        let x = uv.x * w - 0.5;
        let y = (1.0 - uv.y) * h - 0.5;
        let (x0, y0) = (x.floor(), y.floor());
        let (fx, fy) = (x - x0, y - y0);
        let wrap = |i: f32, n: usize| (i as i64).rem_euclid(n as i64) as usize;
        let (xa, xb) = (wrap(x0, self.width), wrap(x0 + 1.0, self.width));
        let (ya, yb) = (wrap(y0, self.height), wrap(y0 + 1.0, self.height));
        let t = |x: usize, y: usize| self.texels[y * self.width + x];
        let top = t(xa, ya).lerp(t(xb, ya), fx);
        let bottom = t(xa, yb).lerp(t(xb, yb), fx);
        top.lerp(bottom, fy)
    }

    /// Bytes held.
    pub fn memory_bytes(&self) -> usize {
        self.texels.len() * std::mem::size_of::<Vec3>()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn checker() -> Texture {
        // Row-major from the top: top-left red, top-right green, bottom-left blue, bottom-right white.
        Texture { width: 2, height: 2, texels: vec![Vec3::X, Vec3::Y, Vec3::Z, Vec3::ONE] }
    }

    #[test]
    fn texel_centres_give_their_texel_the_obj_way_up() {
        let t = checker();
        assert_eq!(t.eval(Vec2::new(0.25, 0.25)), Vec3::Z, "vt (0, 0) is the bottom-left");
        assert_eq!(t.eval(Vec2::new(0.75, 0.25)), Vec3::ONE);
        assert_eq!(t.eval(Vec2::new(0.25, 0.75)), Vec3::X);
        assert_eq!(t.eval(Vec2::new(0.75, 0.75)), Vec3::Y);
        // Halfway between two centres, the mean; past 1, the texture repeats.
        assert_eq!(t.eval(Vec2::new(0.5, 0.75)), Vec3::new(0.5, 0.5, 0.0));
        assert_eq!(t.eval(Vec2::new(1.25, -0.75)), Vec3::Z);
        assert_eq!(t.eval(Vec2::new(0.0, 0.75)), Vec3::new(0.5, 0.5, 0.0), "wraps across the edge");
    }

    #[test]
    fn srgb_decoding_matches_the_standard() {
        assert_eq!(srgb_to_linear(0.0), 0.0);
        assert!((srgb_to_linear(1.0) - 1.0).abs() < 1e-6);
        assert!((srgb_to_linear(128.0 / 255.0) - 0.215_860_5).abs() < 1e-6);
        assert!((srgb_to_linear(10.0 / 255.0) - 10.0 / 255.0 / 12.92).abs() < 1e-9);
    }
}
