//! `lobe bench --growth`: how the work grows with triangles and with pixels.

use super::Plan;
use super::mesh::{BIG_BUMP, MESHES, write_missing_sphere};
use super::rays::{PathRate, RayRate, path_trace, primary_rays, secondary_rays, trace_rays};
use crate::scene::{Overrides, Scene};
use anyhow::{Context, Result};

/// Segment counts of the bumpy spheres of the growth sweep: ~1k, 10k, 100k, 1M and 2M
/// triangles (the last is the `big` scene's own mesh, which is reused).
const GROWTH_SEGMENTS: [u32; 5] = [32, 100, 316, 1000, 1416];
/// Film sides of the pixel sweep.
const GROWTH_SIDES: [u32; 4] = [128, 256, 512, 1024];
/// Samples per pixel of the sweeps' path-tracing runs, unless the plan says otherwise.
const GROWTH_SPP: u32 = 16;

/// One point of `lobe bench --growth`.
#[derive(Clone, Debug, serde::Serialize)]
pub struct GrowthPoint {
    pub scene: String,
    pub triangles: usize,
    pub width: u32,
    pub height: u32,
    pub spp: u32,
    pub build_seconds: f64,
    pub memory_bytes: usize,
    pub incoherent: RayRate,
    pub path: PathRate,
}

/// How the work grows: the `big` scene with its mesh at 1k to 2M triangles, and the `bunny`
/// scene at 128² to 1024² pixels.
pub fn growth(plan: &Plan, progress: &dyn Fn(&str)) -> Result<Vec<GrowthPoint>> {
    let generated = plan.dir.join("generated");
    let spp = plan.spp.unwrap_or(GROWTH_SPP);
    let spp_override = Overrides { spp: Some(spp), ..Overrides::default() };
    let mut points = Vec::new();
    let measure = |name: String, scene: &Scene| -> Result<GrowthPoint> {
        let primary = primary_rays(scene, plan.rays_spp);
        let bounce = secondary_rays(scene, &primary).bounce;
        let s = scene.settings;
        Ok(GrowthPoint {
            scene: name,
            triangles: scene.triangles,
            width: s.width,
            height: s.height,
            spp: s.spp,
            build_seconds: scene.accel.build_seconds,
            memory_bytes: scene.memory_bytes(),
            incoherent: trace_rays(&scene.accel, &bounce, false, plan.threads, 3)?,
            path: path_trace(scene, plan.threads)?,
        })
    };
    let big = plan.dir.join("big.toml");
    let text = std::fs::read_to_string(&big).with_context(|| format!("cannot read {}", big.display()))?;
    for segments in GROWTH_SEGMENTS {
        let file = MESHES
            .iter()
            .find(|m| m.scene == "big" && m.segments == segments)
            .map_or(format!("bumpy-{segments}.obj"), |m| m.file.to_string());
        write_missing_sphere(&generated.join(&file), segments, BIG_BUMP)?;
        progress(&format!("growth: {file}"));
        let scene =
            Scene::parse(&text.replace("generated/bumpy-2m.obj", &format!("generated/{file}")), &big, &spp_override)?;
        points.push(measure(format!("big/{file}"), &scene)?);
    }
    let bunny = plan.dir.join("bunny.toml");
    for side in GROWTH_SIDES {
        progress(&format!("growth: bunny at {side}²"));
        let size = Overrides { width: Some(side), height: Some(side), spp: Some(spp), ..Overrides::default() };
        let scene = Scene::load(&bunny, &size)?;
        points.push(measure("bunny".into(), &scene)?);
    }
    Ok(points)
}
