//! A picture of the lobe: f·cos θi along two slices through the mirror direction, one in
//! the plane of incidence and one across it, each drawn as a polar curve over the surface.

use crate::brdf::Material;
use crate::output::write_atomically;
use anyhow::{Context, Result, anyhow};
use glam::Vec3;
use plotters::prelude::*;
use std::path::Path;

const SIZE: (u32, u32) = (1100, 560);
const STEPS: usize = 2001;

/// What to draw: the material, the view direction, and a caption describing both.
pub struct LobePlot<'a> {
    pub material: &'a Material,
    pub wo: Vec3,
    pub caption: String,
}

/// A slice: for each angle s in [-90°, 90°], the direction cos s · a + sin s · b.
struct Slice {
    title: &'static str,
    /// What the vertical axis, `a`, is.
    a_name: &'static str,
    a: Vec3,
    b: Vec3,
}

fn slices(wo: Vec3) -> [Slice; 2] {
    // The in-plane tangent toward wo; at normal incidence, u.
    let t = Vec3::new(wo.x, wo.y, 0.0).try_normalize().unwrap_or(Vec3::X);
    let mirror = Vec3::new(-wo.x, -wo.y, wo.z);
    [
        Slice { title: "in the plane of incidence (blue: toward the viewer)", a_name: "normal", a: Vec3::Z, b: t },
        Slice {
            title: "across it, through the mirror direction",
            a_name: "mirror direction",
            a: mirror,
            b: Vec3::Z.cross(t),
        },
    ]
}

/// Luminance-like scalar of f·cos θi (the mean of RGB) for each slice angle.
fn slice_values(p: &LobePlot, slice: &Slice) -> Vec<(f32, f32)> {
    (0..STEPS)
        .map(|i| {
            let s = (i as f32 / (STEPS - 1) as f32 - 0.5) * std::f32::consts::PI;
            let wi = (s.cos() * slice.a + s.sin() * slice.b).normalize();
            (s, p.material.f(p.wo, wi).element_sum() / 3.0 * wi.z.max(0.0))
        })
        .collect()
}

/// Registers the embedded DejaVu Sans as plotters' "sans-serif" (no system fonts needed).
pub fn register_font() -> Result<()> {
    plotters::style::register_font("sans-serif", FontStyle::Normal, dejavu::sans::regular())
        .map_err(|_| anyhow!("the embedded DejaVu Sans font did not load"))
}

/// Draws the two slices side by side into a PNG at `path`, written atomically.
pub fn plot_lobe(p: &LobePlot, path: &Path) -> Result<()> {
    register_font()?;
    let mut pixels = vec![0u8; (SIZE.0 * SIZE.1 * 3) as usize];
    draw(p, &mut pixels).map_err(|e| anyhow!("drawing the lobe failed: {e}"))?;
    write_atomically(path, |tmp| {
        image::save_buffer_with_format(tmp, &pixels, SIZE.0, SIZE.1, image::ColorType::Rgb8, image::ImageFormat::Png)
            .with_context(|| format!("cannot write {}", path.display()))
    })
}

fn draw(p: &LobePlot, pixels: &mut [u8]) -> Result<(), Box<dyn std::error::Error>> {
    let root = BitMapBackend::with_buffer(pixels, SIZE).into_drawing_area();
    root.fill(&WHITE)?;
    let root = root.titled(&p.caption, ("sans-serif", 20))?;
    for (area, slice) in root.split_evenly((1, 2)).iter().zip(slices(p.wo)) {
        let values = slice_values(p, &slice);
        let peak = values.iter().map(|v| v.1).fold(0.0, f32::max);
        let scale = if peak > 0.0 && peak.is_finite() { 1.0 / peak } else { 0.0 };
        let mut chart = ChartBuilder::on(area)
            .caption(format!("{}; peak f·cos = {peak:.4}", slice.title), ("sans-serif", 15))
            .margin(12)
            .x_label_area_size(28)
            .y_label_area_size(36)
            .build_cartesian_2d(-1.05f32..1.05f32, 0f32..1.05f32)?;
        chart
            .configure_mesh()
            .light_line_style(WHITE)
            .x_desc("f·cos θi / peak, sideways")
            .y_desc(slice.a_name)
            .draw()?;
        let curve = values.iter().map(|&(s, v)| (v * scale * s.sin(), v * scale * s.cos()));
        chart.draw_series(LineSeries::new(curve, RED.stroke_width(2)))?;
        if slice.a == Vec3::Z {
            // The direction toward the viewer, in this slice's coordinates.
            let view = (p.wo.dot(slice.b), p.wo.z);
            chart.draw_series(LineSeries::new([(0.0, 0.0), view], BLUE.stroke_width(2)))?;
        }
    }
    root.present()?;
    Ok(())
}
