//! Speed against accuracy: a scene rendered with each strategy at each sample count, its
//! error against a reference, and a log–log chart of error against time.

use crate::brdf::Sampling;
use crate::image::{Image, rel_mse};
use crate::sampler::SamplerKind;
use crate::scene::{Define, Overrides, Scene};
use anyhow::{Context, Result, anyhow};
use plotters::prelude::*;
use std::path::Path;

/// One render's cost and error.
#[derive(Clone, Debug)]
pub struct Point {
    pub strategy: String,
    pub sampler: String,
    /// The chart's name for the curve: the strategy, and the sampler when several are compared.
    pub label: String,
    pub spp: u32,
    pub seconds: f64,
    pub rays: u64,
    pub rel_mse: f64,
    pub rmse: f64,
    /// The 99.9th percentile of the per-pixel absolute error (largest channel): fireflies.
    pub p999: f64,
}

impl Point {
    /// 1 / (relMSE × seconds): higher is better; constant along a converging curve.
    pub fn efficiency(&self) -> f64 {
        1.0 / (self.rel_mse * self.seconds)
    }
    /// The same with traced rays as the cost: deterministic, for tests.
    pub fn ray_efficiency(&self) -> f64 {
        1.0 / (self.rel_mse * self.rays as f64)
    }
}

/// A render's error against a reference, each figure averaged over the three channels.
#[derive(Clone, Copy, Debug)]
pub struct Errors {
    /// `image::rel_mse`.
    pub rel_mse: f64,
    pub rmse: f64,
    /// The 99.9th percentile of the per-pixel absolute error (largest channel): fireflies.
    pub p999: f64,
}

/// The errors of `a` against the reference `b`.
pub fn errors(a: &[glam::Vec3], b: &[glam::Vec3]) -> Errors {
    let mut se = 0.0;
    let mut per_pixel: Vec<f64> = Vec::with_capacity(a.len());
    for (pa, pb) in a.iter().zip(b) {
        let d = (*pa - *pb).as_dvec3();
        se += (d * d).element_sum() / 3.0;
        per_pixel.push(d.abs().max_element());
    }
    per_pixel.sort_by(f64::total_cmp);
    let n = a.len() as f64;
    let p999 = per_pixel[((0.999 * (n - 1.0)).round() as usize).min(per_pixel.len() - 1)];
    Errors { rel_mse: rel_mse(a, b).element_sum() / 3.0, rmse: (se / n).sqrt(), p999 }
}

/// A render's relMSE estimated from its own variance layer, with no reference: where every
/// pixel is a mean of independent draws (the independent sampler), its squared error is in
/// expectation its sample variance over spp. Per pixel, q = Σ_c var_c / (spp (m_c² + 0.01)) / 3
/// (`image::rel_mse`'s form); `rel_mse` is q's mean over pixels, `standard_error` that mean's.
#[derive(Clone, Copy, Debug)]
pub struct VarianceError {
    pub rel_mse: f64,
    pub standard_error: f64,
}

impl VarianceError {
    pub fn of(film: &crate::film::Film) -> Self {
        let spp = f64::from(film.spp);
        let q: Vec<f64> = film
            .mean()
            .iter()
            .zip(film.variance())
            .map(|(m, v)| {
                let (m, v) = (m.as_dvec3(), v.as_dvec3());
                (v / (spp * (m * m + 0.01))).element_sum() / 3.0
            })
            .collect();
        let n = q.len() as f64;
        let mean = q.iter().sum::<f64>() / n;
        let var = q.iter().map(|x| (x - mean) * (x - mean)).sum::<f64>() / (n - 1.0);
        Self { rel_mse: mean, standard_error: (var / n).sqrt() }
    }
}

/// The scenes of the mixture grid (docs/accuracy.md, `examples/mixture_grid.rs`,
/// `tests/render/mixture.rs`): a unit sphere of one Ashikhmin–Shirley material, seen whole,
/// in a white furnace or (`lit`) under a quad light over a black sky.
pub fn mixture_scene(rs: f32, rd: f32, nu: f32, nv: f32, lit: bool, side: u32, spp: u32) -> String {
    let lighting = if lit {
        "[[lights]]\ntype = \"quad\"\ncorner = [-1.0, 2.0, 2.0]\nedge1 = [2.0, 0.0, 0.0]\nedge2 = [0.0, -0.5, 1.0]\nradiance = 5.0\n"
    } else {
        "[environment]\nradiance = 1.0\n"
    };
    format!(
        "[camera]\nposition = [0.0, 0.0, 4.0]\nlook_at = [0.0, 0.0, 0.0]\nfov_y = 32.0\n\
         [film]\nwidth = {side}\nheight = {side}\n{lighting}\
         [materials.m]\ntype = \"ashikhmin-shirley\"\nrs = {rs}\nrd = {rd}\nnu = {nu}\nnv = {nv}\n\
         [[shapes]]\ntype = \"sphere\"\ncenter = [0.0, 0.0, 0.0]\nradius = 1.0\nmaterial = \"m\"\n\
         [render]\nspp = {spp}\nmax_bounces = 8\n"
    )
}

/// Renders the scene (at the reference's resolution, seed `seed`) for each strategy, sampler
/// (none named: the scene's own) and spp.
pub fn converge(
    scene_path: &Path,
    defines: &[Define],
    reference: &Image,
    strategies: &[Sampling],
    samplers: &[SamplerKind],
    spps: &[u32],
    seed: u64,
) -> Result<Vec<Point>> {
    let text = std::fs::read_to_string(scene_path).with_context(|| format!("cannot read {}", scene_path.display()))?;
    let mut points = Vec::new();
    // No samplers named: the scene's own.
    let choices: Vec<Option<SamplerKind>> =
        if samplers.is_empty() { vec![None] } else { samplers.iter().map(|&s| Some(s)).collect() };
    for &strategy in strategies {
        for &sampler in &choices {
            let label = match sampler {
                Some(s) if samplers.len() > 1 => format!("{} {}", strategy.name(), s.name()),
                _ => strategy.name().to_string(),
            };
            for &spp in spps {
                let overrides = Overrides {
                    defines: defines.to_vec(),
                    width: Some(reference.width as u32),
                    height: Some(reference.height as u32),
                    spp: Some(spp),
                    seed: Some(seed),
                    sampling: Some(strategy),
                    sampler,
                    ..Overrides::default()
                };
                let scene = Scene::parse(&text, scene_path, &overrides)?;
                let rendered = crate::render::render(&scene, crate::render::Options::default(), &|_| ())?;
                let Errors { rel_mse, rmse, p999 } = errors(&rendered.film.mean(), &reference.rgb);
                let (strategy, sampler, label) =
                    (strategy.name().to_string(), scene.settings.sampler.name().to_string(), label.clone());
                points.push(Point {
                    strategy,
                    sampler,
                    label,
                    spp,
                    seconds: rendered.seconds,
                    rays: rendered.film.rays,
                    rel_mse,
                    rmse,
                    p999,
                });
            }
        }
    }
    Ok(points)
}

pub fn write_csv(path: &Path, points: &[Point]) -> Result<()> {
    let mut csv = String::from("strategy,sampler,spp,seconds,rays,rel_mse,rmse,p999_error,efficiency\n");
    for p in points {
        csv += &format!(
            "{},{},{},{:.6},{},{:.6e},{:.6e},{:.6e},{:.6e}\n",
            p.strategy,
            p.sampler,
            p.spp,
            p.seconds,
            p.rays,
            p.rel_mse,
            p.rmse,
            p.p999,
            p.efficiency()
        );
    }
    crate::output::write_atomically(path, |tmp| {
        std::fs::write(tmp, csv).with_context(|| format!("cannot write {}", path.display()))
    })
}

/// The efficiency of each curve (strategy, or strategy and sampler) at its largest sample count.
pub fn final_efficiency(points: &[Point]) -> Vec<(&str, f64)> {
    let mut out: Vec<(&str, f64)> = Vec::new();
    for p in points {
        match out.iter_mut().find(|(s, _)| *s == p.label) {
            Some(e) => e.1 = p.efficiency(),
            None => out.push((&p.label, p.efficiency())),
        }
    }
    out
}

/// A log–log chart of relMSE against seconds, one curve per strategy (and sampler), to PNG and SVG.
pub fn write_chart(png: &Path, svg: &Path, title: &str, points: &[Point]) -> Result<()> {
    crate::plot::register_font()?;
    const SIZE: (u32, u32) = (900, 600);
    let mut pixels = vec![0u8; (SIZE.0 * SIZE.1 * 3) as usize];
    draw_chart(BitMapBackend::with_buffer(&mut pixels, SIZE).into_drawing_area(), title, points)
        .map_err(|e| anyhow!("drawing the chart failed: {e}"))?;
    crate::output::write_atomically(png, |tmp| {
        image::save_buffer_with_format(tmp, &pixels, SIZE.0, SIZE.1, image::ColorType::Rgb8, image::ImageFormat::Png)
            .with_context(|| format!("cannot write {}", png.display()))
    })?;
    let mut text = String::new();
    draw_chart(SVGBackend::with_string(&mut text, SIZE).into_drawing_area(), title, points)
        .map_err(|e| anyhow!("drawing the chart failed: {e}"))?;
    crate::output::write_atomically(svg, |tmp| {
        std::fs::write(tmp, &text).with_context(|| format!("cannot write {}", svg.display()))
    })
}

fn draw_chart<DB: DrawingBackend>(
    root: DrawingArea<DB, plotters::coord::Shift>,
    title: &str,
    points: &[Point],
) -> Result<(), Box<dyn std::error::Error>>
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE)?;
    let finite: Vec<&Point> = points.iter().filter(|p| p.rel_mse > 0.0 && p.seconds > 0.0).collect();
    let (x0, x1) = finite.iter().fold((f64::MAX, f64::MIN), |(a, b), p| (a.min(p.seconds), b.max(p.seconds)));
    let (y0, y1) = finite.iter().fold((f64::MAX, f64::MIN), |(a, b), p| (a.min(p.rel_mse), b.max(p.rel_mse)));
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 22))
        .margin(16)
        .x_label_area_size(40)
        .y_label_area_size(70)
        .build_cartesian_2d((x0 * 0.8..x1 * 1.25).log_scale(), (y0 * 0.8..y1 * 1.25).log_scale())?;
    chart
        .configure_mesh()
        .light_line_style(WHITE)
        .x_label_formatter(&|v| format!("{v:.3}"))
        .y_label_formatter(&|v| format!("{v:.0e}"))
        .x_desc("render time, seconds (log)")
        .y_desc("relative MSE (log)")
        .draw()?;
    let colours = [RED, BLUE, GREEN, MAGENTA, CYAN, BLACK];
    for (k, (name, eff)) in final_efficiency(points).into_iter().enumerate() {
        let colour = colours[k % colours.len()];
        let curve: Vec<(f64, f64)> =
            finite.iter().filter(|p| p.label == name).map(|p| (p.seconds, p.rel_mse)).collect();
        chart
            .draw_series(LineSeries::new(curve.clone(), colour.stroke_width(2)))?
            .label(format!("{name}: efficiency {eff:.3e}"))
            .legend(move |(x, y)| PathElement::new([(x, y), (x + 20, y)], colour.stroke_width(2)));
        chart.draw_series(curve.into_iter().map(|p| Circle::new(p, 3, colour.filled())))?;
    }
    chart.configure_series_labels().background_style(WHITE.mix(0.85)).border_style(BLACK).draw()?;
    root.present()?;
    Ok(())
}
