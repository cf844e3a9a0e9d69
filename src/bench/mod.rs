//! `lobe bench`: the benchmark scenes' generated meshes and the measurements taken on them —
//! BVH build time, closest-hit and shadow rays per second, path-tracing samples per second,
//! bytes per triangle and thread scaling.
//!
//! Ray batches are made once, before any clock starts, and traced in parallel chunks, so a
//! figure counts traversal and intersection only.

mod growth;
mod mesh;
mod rays;
mod split;

pub use growth::{GrowthPoint, growth};
pub use mesh::{GeneratedMesh, MESHES, generate_meshes};
pub use rays::{
    PathRate, RayRate, SecondaryRays, build_seconds, dump, floor_rays, path_trace, primary_rays, secondary_rays,
    trace_rays,
};
pub use split::{TracingSplit, tracing_split};

use crate::accel::Vertices;
use crate::geometry::Primitive;
use crate::scene::{Overrides, Scene, parse_defines};
use anyhow::{Context, Result};
use std::path::PathBuf;
use std::time::Instant;

/// The benchmark scenes, under `scenes/bench/`: name and file.
pub const SCENES: [(&str, &str); 6] = [
    ("cornell", "cornell.toml"),
    ("cornell-closed", "cornell-closed.toml"),
    ("spheres", "spheres.toml"),
    ("bunny", "bunny.toml"),
    ("bunny-ground", "bunny-ground.toml"),
    ("big", "big.toml"),
];

/// The glossy variant of every bench scene: its `object` material becomes an anisotropic
/// Ashikhmin–Shirley metal (Mitsuba llvm gets the same BRDF, bench/peers/ashikhmin_shirley.py;
/// Mitsuba scalar and Cycles an anisotropic Beckmann conductor of the same widths).
pub const GLOSSY: [&str; 5] = [
    "materials.object.type=\"ashikhmin-shirley\"",
    "materials.object.rs=0.8",
    "materials.object.rd=0.0",
    "materials.object.nu=100.0",
    "materials.object.nv=10.0",
];

/// Whether the scene `name` is among `only` (all are when it is empty).
fn selected(only: &[String], name: &str) -> bool {
    only.is_empty() || only.iter().any(|o| o == name)
}

/// What `lobe bench` measures, and on what.
#[derive(Clone, Debug)]
pub struct Plan {
    /// `scenes/bench/`.
    pub dir: PathBuf,
    /// Scene names to run; all when empty.
    pub only: Vec<String>,
    /// Samples per pixel for the path-tracing runs, instead of the scenes' own.
    pub spp: Option<u32>,
    /// Samples per pixel for the 1-thread against all-threads scaling runs.
    pub scaling_spp: u32,
    pub threads: usize,
    /// Camera rays per pixel in the ray batches.
    pub rays_spp: u32,
    /// Where to write each scene's triangles and incoherent rays (see `dump`).
    pub dump: Option<PathBuf>,
}

#[derive(Clone, Debug, serde::Serialize)]
pub struct Variant {
    pub name: &'static str,
    /// The `-D` overrides that make this variant from the scene file.
    pub overrides: Vec<String>,
    pub path: PathRate,
}

#[derive(Clone, Debug, serde::Serialize)]
pub struct Report {
    pub scene: String,
    pub file: PathBuf,
    pub width: u32,
    pub height: u32,
    pub spp: u32,
    pub max_bounces: u32,
    pub primitives: usize,
    pub triangles: usize,
    pub load_seconds: f64,
    pub build_seconds_1_thread: f64,
    pub build_seconds_all_threads: f64,
    pub memory_bytes: usize,
    /// 8-wide BVH nodes and primitive packets (four triangles or quads each), behind
    /// `memory_bytes`.
    pub bvh_nodes: usize,
    pub packets: usize,
    /// Memory over triangles, when the scene is mostly triangles.
    pub bytes_per_triangle: Option<f64>,
    pub coherent: RayRate,
    pub incoherent: RayRate,
    pub incoherent_1_thread: RayRate,
    /// `floor_rays` like the incoherent ones, on 1 thread: none hits.
    pub floor_1_thread: RayRate,
    pub shadow: RayRate,
    pub variants: Vec<Variant>,
    pub scaling_spp: u32,
    pub scaling_seconds_1_thread: f64,
    pub scaling_seconds_all_threads: f64,
    /// (time on 1 thread / time on all) / threads.
    pub scaling_efficiency: f64,
    /// The all-threads run's `PathRate::busy`: what scaling lost to threads waiting for work,
    /// where the rest of its loss is the host's.
    pub scaling_busy_all_threads: f64,
}

/// Runs the plan, one scene at a time; `progress` is told what is being measured.
pub fn run(plan: &Plan, progress: &dyn Fn(&str)) -> Result<Vec<Report>> {
    generate_meshes(&plan.dir.join("generated"), &plan.only)?;
    let mut reports = Vec::new();
    for (name, file) in SCENES {
        if !selected(&plan.only, name) {
            continue;
        }
        let path = plan.dir.join(file);
        let base = Overrides { spp: plan.spp, ..Overrides::default() };
        progress(&format!("{name}: loading"));
        let start = Instant::now();
        let scene = Scene::load(&path, &base)?;
        let load_seconds = start.elapsed().as_secs_f64();
        let s = scene.settings;
        progress(&format!("{name}: BVH builds"));
        let (primitives, vertices): (Vec<Primitive>, Vertices) =
            (scene.accel.primitives().collect(), scene.accel.vertices());
        let (build_1, build_all) =
            (build_seconds(&primitives, &vertices, 1, 3)?, build_seconds(&primitives, &vertices, plan.threads, 3)?);
        progress(&format!("{name}: ray batches"));
        let primary = primary_rays(&scene, plan.rays_spp);
        let SecondaryRays { bounce, shadow } = secondary_rays(&scene, &primary);
        if let Some(dir) = &plan.dump {
            std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
            dump(&scene, &bounce, &dir.join(format!("{name}.triangles.f32")), &dir.join(format!("{name}.rays.f32")))?;
        }
        let coherent = trace_rays(&scene.accel, &primary, false, plan.threads, 3)?;
        let incoherent = trace_rays(&scene.accel, &bounce, false, plan.threads, 3)?;
        let incoherent_1_thread = trace_rays(&scene.accel, &bounce, false, 1, 3)?;
        let floor_1_thread = trace_rays(&scene.accel, &floor_rays(&scene.accel, &bounce), false, 1, 3)?;
        let shadow = trace_rays(&scene.accel, &shadow, true, plan.threads, 3)?;
        let mut variants = Vec::new();
        for (variant, defs) in [("lambert", &[][..]), ("glossy", &GLOSSY[..])] {
            progress(&format!("{name}: path tracing, {variant}"));
            let overrides: Vec<String> = defs.iter().map(|d| d.to_string()).collect();
            let loaded;
            let target = if overrides.is_empty() {
                &scene
            } else {
                loaded = Scene::load(&path, &Overrides { defines: parse_defines(&overrides)?, ..base.clone() })?;
                &loaded
            };
            variants.push(Variant { name: variant, path: path_trace(target, plan.threads)?, overrides });
        }
        progress(&format!("{name}: thread scaling"));
        let small = Scene::load(&path, &Overrides { spp: Some(plan.scaling_spp), ..Overrides::default() })?;
        let (t1, tn) = scaling_runs(&small, plan.threads)?;
        let memory_bytes = scene.memory_bytes();
        let crate::accel::Layout { nodes: bvh_nodes, packets } = scene.accel.layout();
        reports.push(Report {
            scene: name.to_string(),
            file: path,
            width: s.width,
            height: s.height,
            spp: s.spp,
            max_bounces: s.max_bounces,
            primitives: scene.accel.primitive_count(),
            triangles: scene.triangles,
            load_seconds,
            build_seconds_1_thread: build_1,
            build_seconds_all_threads: build_all,
            memory_bytes,
            bvh_nodes,
            packets,
            bytes_per_triangle: (scene.triangles * 2 > scene.accel.primitive_count())
                .then(|| memory_bytes as f64 / scene.triangles as f64),
            coherent,
            incoherent,
            incoherent_1_thread,
            floor_1_thread,
            shadow,
            variants,
            scaling_spp: plan.scaling_spp,
            scaling_seconds_1_thread: t1,
            scaling_seconds_all_threads: tn.seconds,
            scaling_efficiency: t1 / tn.seconds / plan.threads as f64,
            scaling_busy_all_threads: tn.busy,
        });
    }
    Ok(reports)
}

/// Runs of each thread count in the scaling measurement.
const SCALING_REPEATS: u32 = 3;

/// The best render time of `scene` on 1 thread, and the fastest run on `threads`, the two
/// interleaved so that the machine's drift (up to 1.3× within minutes here) falls on both
/// alike: one run of each gave one build 86–103 % on the Cornell box and 86–98 % on the bunny.
fn scaling_runs(scene: &Scene, threads: usize) -> Result<(f64, PathRate)> {
    let mut t1 = f64::INFINITY;
    let mut tn: Option<PathRate> = None;
    for _ in 0..SCALING_REPEATS {
        t1 = t1.min(path_trace(scene, 1)?.seconds);
        let run = path_trace(scene, threads)?;
        if tn.is_none_or(|best| run.seconds < best.seconds) {
            tn = Some(run);
        }
    }
    Ok((t1, tn.expect("SCALING_REPEATS > 0")))
}
