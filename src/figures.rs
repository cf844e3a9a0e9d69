//! The paper's figures as data: which scene, which renders (overrides), how they are laid
//! out; and the stored low-resolution references every figure and test scene is checked
//! against. Scene files are compiled in, so `lobe figures` runs from any directory.

use crate::image::Image;
use crate::scene::{Scene, parse_overrides};
use anyhow::{Context, Result};
use std::path::Path;

/// One render of a figure: a label and the `-D` overrides that make it.
pub struct View {
    pub label: &'static str,
    pub overrides: &'static [&'static str],
}

pub struct Figure {
    pub name: &'static str,
    pub caption: &'static str,
    /// The scene file's path in the repository, and its text.
    pub path: &'static str,
    pub text: &'static str,
    pub views: &'static [View],
}

const ONE: &[View] = &[View { label: "", overrides: &[] }];

pub const FIGURES: &[Figure] = &[
    Figure {
        name: "fig1",
        caption: "Metallic spheres (Rd = 0, Rs = 0.9): nu = 10, 100, 1000, 10000 across, nv the same down; the diagonal is Phong-like.",
        path: "scenes/fig1.toml",
        text: include_str!("../scenes/fig1.toml"),
        views: ONE,
    },
    Figure {
        name: "fig2",
        caption: "Brushed metal (Rd = 0, Rs = 0.9, nu = 10, nv = 100): left, u along the axis (a lathe-turned look); right, u around it.",
        path: "scenes/fig2.toml",
        text: include_str!("../scenes/fig2.toml"),
        views: ONE,
    },
    Figure {
        name: "fig3",
        caption: "A polished surface (Rs = 0.05, red substrate, nu = nv = 400) under a uniform sky, from near-normal to grazing.",
        path: "scenes/fig3.toml",
        text: include_str!("../scenes/fig3.toml"),
        views: &[
            View { label: "near-normal", overrides: &[] },
            View { label: "45°", overrides: &["camera.position=[0.0, 5.0, 5.0]"] },
            View { label: "grazing", overrides: &["camera.position=[0.0, 0.9, 9.0]"] },
        ],
    },
    Figure {
        name: "fig4",
        caption: "A Lambertian sphere (left) beside an Ashikhmin–Shirley sphere with nu = nv = 5 (right), lit from behind.",
        path: "scenes/fig4.toml",
        text: include_str!("../scenes/fig4.toml"),
        views: ONE,
    },
    Figure {
        name: "fig6",
        caption: "A close-up by path tracing at 9, 26 and 100 samples per pixel.",
        path: "scenes/fig6.toml",
        text: include_str!("../scenes/fig6.toml"),
        views: &[
            View { label: "9 spp", overrides: &["render.spp=9"] },
            View { label: "26 spp", overrides: &["render.spp=26"] },
            View { label: "100 spp", overrides: &["render.spp=100"] },
        ],
    },
];

/// A stored reference: a scene (one view of a figure, or a test scene) at low resolution.
pub struct Reference {
    pub name: &'static str,
    pub path: &'static str,
    pub text: &'static str,
    pub overrides: &'static [&'static str],
    pub width: u32,
    pub height: u32,
}

pub const REFERENCES: &[Reference] = &[
    Reference { name: "fig1", path: FIGURES[0].path, text: FIGURES[0].text, overrides: &[], width: 64, height: 64 },
    Reference { name: "fig2", path: FIGURES[1].path, text: FIGURES[1].text, overrides: &[], width: 96, height: 72 },
    Reference {
        name: "fig3-near-normal",
        path: FIGURES[2].path,
        text: FIGURES[2].text,
        overrides: &[],
        width: 48,
        height: 48,
    },
    Reference {
        name: "fig3-45",
        path: FIGURES[2].path,
        text: FIGURES[2].text,
        overrides: FIGURES[2].views[1].overrides,
        width: 48,
        height: 48,
    },
    Reference {
        name: "fig3-grazing",
        path: FIGURES[2].path,
        text: FIGURES[2].text,
        overrides: FIGURES[2].views[2].overrides,
        width: 48,
        height: 48,
    },
    Reference { name: "fig4", path: FIGURES[3].path, text: FIGURES[3].text, overrides: &[], width: 96, height: 48 },
    Reference { name: "fig6", path: FIGURES[4].path, text: FIGURES[4].text, overrides: &[], width: 64, height: 64 },
    Reference {
        name: "furnace",
        path: "scenes/test/furnace.toml",
        text: include_str!("../scenes/test/furnace.toml"),
        overrides: &[],
        width: 32,
        height: 32,
    },
    Reference {
        name: "direct",
        path: "scenes/test/direct.toml",
        text: include_str!("../scenes/test/direct.toml"),
        overrides: &[],
        width: 32,
        height: 32,
    },
];

/// Loads a figure or reference scene with its overrides, then `extra` (e.g. film size, spp).
pub fn load(path: &str, text: &str, overrides: &[&str], extra: &[String]) -> Result<Scene> {
    let all = parse_overrides(overrides.iter().copied().chain(extra.iter().map(String::as_str)))?;
    Scene::parse(text, Path::new(path), &all).with_context(|| format!("loading {path}"))
}

impl Reference {
    /// The scene at the reference's resolution, with `spp` and `seed`.
    pub fn scene(&self, spp: u32, seed: u64) -> Result<Scene> {
        let extra = [
            format!("film.width={}", self.width),
            format!("film.height={}", self.height),
            format!("render.spp={spp}"),
            format!("render.seed={seed}"),
            // Independent samples: the variance layer, and the z-tests against it, need each
            // pixel's sample variance to estimate its error, which stratified samples overstate.
            "render.sampler=\"independent\"".to_string(),
        ];
        load(self.path, self.text, self.overrides, &extra)
    }
}

/// What `render_figures` made of one figure.
pub struct Made {
    pub figure: &'static Figure,
    /// (view label, PNG file name, width, height, spp, seconds) per view.
    pub views: Vec<(&'static str, String, u32, u32, u32, f64)>,
    pub composed: String,
}

/// Renders the chosen figures into `out`: an EXR and PNG per view, one composed PNG per
/// figure of several views (side by side, 8 px apart) and `index.md` showing them all. `quick`
/// renders at a quarter of the resolution and at most 16 spp (figure 6 keeps its counts).
pub fn render_figures(out: &Path, quick: bool, only: &[String]) -> Result<Vec<Made>> {
    std::fs::create_dir_all(out).with_context(|| format!("cannot create {}", out.display()))?;
    crate::output::check_writable(&out.join("index.md"))?;
    let mut made = Vec::new();
    for figure in FIGURES.iter().filter(|f| only.is_empty() || only.iter().any(|o| o == f.name)) {
        let mut views = Vec::new();
        let mut images = Vec::new();
        for (k, view) in figure.views.iter().enumerate() {
            let full = load(figure.path, figure.text, view.overrides, &[])?;
            let mut extra = Vec::new();
            if quick {
                extra.push(format!("film.width={}", (full.settings.width / 4).max(1)));
                extra.push(format!("film.height={}", (full.settings.height / 4).max(1)));
                if figure.name != "fig6" {
                    extra.push(format!("render.spp={}", full.settings.spp.min(16)));
                }
            }
            let scene = load(figure.path, figure.text, view.overrides, &extra)?;
            let rendered = crate::render::render(&scene, crate::render::Options::default(), &|_| ())?;
            let stem =
                if figure.views.len() == 1 { figure.name.to_string() } else { format!("{}-{}", figure.name, k + 1) };
            let film = &rendered.film;
            crate::output::write_exr(&out.join(format!("{stem}.exr")), film, crate::output::Layers::default())?;
            let image = film.image();
            crate::output::write_png(&out.join(format!("{stem}.png")), &image, 0.0)?;
            views.push((view.label, format!("{stem}.png"), film.width, film.height, film.spp, rendered.seconds));
            images.push(image);
        }
        // A single view is its own composition.
        let composed = if images.len() == 1 { views[0].1.clone() } else { format!("{}-composed.png", figure.name) };
        if images.len() > 1 {
            write_strip(&out.join(&composed), &images)?;
        }
        made.push(Made { figure, views, composed });
    }
    write_index(&out.join("index.md"), &made, quick)?;
    Ok(made)
}

/// Lays images side by side, top-aligned, 8 px of black between them.
fn write_strip(path: &Path, images: &[Image]) -> Result<()> {
    const GAP: usize = 8;
    let width = images.iter().map(|i| i.width).sum::<usize>() + GAP * (images.len() - 1);
    let height = images.iter().map(|i| i.height).max().unwrap_or(1);
    let mut strip = Image::new(width, height, vec![glam::Vec3::ZERO; width * height]);
    let mut x0 = 0;
    for image in images {
        for y in 0..image.height {
            for x in 0..image.width {
                strip.rgb[y * width + x0 + x] = image.rgb[y * image.width + x];
            }
        }
        x0 += image.width + GAP;
    }
    crate::output::write_png(path, &strip, 0.0)
}

fn write_index(path: &Path, made: &[Made], quick: bool) -> Result<()> {
    let mut md = String::from("# The paper's figures, rendered by lobe\n\n");
    md += &format!("Made by `lobe figures{}`.\n\n", if quick { " --quick" } else { "" });
    for m in made {
        md += &format!(
            "## {}\n\n{}\n\nScene: `{}`.\n\n![{}]({})\n\n",
            m.figure.name, m.figure.caption, m.figure.path, m.figure.name, m.composed
        );
        md += "| view | image | resolution | spp | seconds |\n|---|---|---|---|---|\n";
        for (label, png, w, h, spp, s) in &m.views {
            md += &format!(
                "| {} | [{png}]({png}) | {w}×{h} | {spp} | {s:.1} |\n",
                if label.is_empty() { "—" } else { label }
            );
        }
        md += "\n";
    }
    crate::output::write_atomically(path, |tmp| {
        std::fs::write(tmp, md).with_context(|| format!("cannot write {}", path.display()))
    })
}

/// The seed of every stored reference; regression tests use other seeds.
pub const REFERENCE_SEED: u64 = 20_001;

/// Renders the chosen references at `spp` into `dir` (`NAME.exr`, with its variance layer
/// and `spp` attribute) and records spp, seed and time in `dir/references.toml`.
pub fn update_references(dir: &Path, spp: u32, only: &[String]) -> Result<()> {
    std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    let record = dir.join("references.toml");
    let mut table: toml::Table = match std::fs::read_to_string(&record) {
        Ok(t) => toml::from_str(&t).with_context(|| format!("{}", record.display()))?,
        Err(_) => toml::Table::new(),
    };
    for r in REFERENCES.iter().filter(|r| only.is_empty() || only.iter().any(|o| o == r.name)) {
        let scene = r.scene(spp, REFERENCE_SEED)?;
        let rendered = crate::render::render(&scene, crate::render::Options::default(), &|_| ())?;
        let layers = crate::output::Layers { variance: true, ..Default::default() };
        crate::output::write_exr(&dir.join(format!("{}.exr", r.name)), &rendered.film, layers)?;
        let mut entry = toml::Table::new();
        entry.insert("scene".into(), r.path.into());
        entry.insert("overrides".into(), toml::Value::Array(r.overrides.iter().map(|&o| o.into()).collect()));
        entry.insert("width".into(), (r.width as i64).into());
        entry.insert("height".into(), (r.height as i64).into());
        entry.insert("spp".into(), (spp as i64).into());
        entry.insert("seed".into(), (REFERENCE_SEED as i64).into());
        entry.insert("seconds".into(), ((rendered.seconds * 10.0).round() / 10.0).into());
        table.insert(r.name.into(), toml::Value::Table(entry));
        eprintln!("{}: {}×{} at {spp} spp in {:.1} s", r.name, r.width, r.height, rendered.seconds);
    }
    let text = format!(
        "# Written by `lobe reference --update`; the references change only through that command.\n{}",
        toml::to_string(&table)?
    );
    crate::output::write_atomically(&record, |tmp| {
        std::fs::write(tmp, text).with_context(|| format!("cannot write {}", record.display()))
    })
}
