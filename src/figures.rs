//! The paper's figures as data: which scene, which renders (views), how they are laid
//! out; and the stored low-resolution references every figure and test scene is checked
//! against. Scene files are compiled in, so `lobe figures` runs from any directory.

use crate::image::Image;
use crate::sampler::SamplerKind;
use crate::scene::{Overrides, Scene, parse_defines};
use anyhow::{Context, Result};
use std::path::Path;

/// One render of a figure: a label, the scene-file keys it changes (`-D` key paths: another
/// camera) and its own sample count, if it has one.
pub struct View {
    pub label: &'static str,
    pub defines: &'static [&'static str],
    pub spp: Option<u32>,
}

pub struct Figure {
    pub name: &'static str,
    pub caption: &'static str,
    /// The scene file's path in the repository, and its text.
    pub path: &'static str,
    pub text: &'static str,
    pub views: &'static [View],
}

const ONE: &[View] = &[View { label: "", defines: &[], spp: None }];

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
            View { label: "near-normal", defines: &[], spp: None },
            View { label: "45°", defines: &["camera.position=[0.0, 5.0, 5.0]"], spp: None },
            View { label: "grazing", defines: &["camera.position=[0.0, 0.9, 9.0]"], spp: None },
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
            View { label: "9 spp", defines: &[], spp: Some(9) },
            View { label: "26 spp", defines: &[], spp: Some(26) },
            View { label: "100 spp", defines: &[], spp: Some(100) },
        ],
    },
];

/// A stored reference: a scene (one view of a figure, or a test scene) at low resolution.
pub struct Reference {
    pub name: &'static str,
    pub path: &'static str,
    pub text: &'static str,
    /// Scene-file keys the reference changes (`-D` key paths), recorded in references.toml.
    pub defines: &'static [&'static str],
    pub width: u32,
    pub height: u32,
}

pub const REFERENCES: &[Reference] = &[
    Reference { name: "fig1", path: FIGURES[0].path, text: FIGURES[0].text, defines: &[], width: 64, height: 64 },
    Reference { name: "fig2", path: FIGURES[1].path, text: FIGURES[1].text, defines: &[], width: 96, height: 72 },
    Reference {
        name: "fig3-near-normal",
        path: FIGURES[2].path,
        text: FIGURES[2].text,
        defines: &[],
        width: 48,
        height: 48,
    },
    Reference {
        name: "fig3-45",
        path: FIGURES[2].path,
        text: FIGURES[2].text,
        defines: FIGURES[2].views[1].defines,
        width: 48,
        height: 48,
    },
    Reference {
        name: "fig3-grazing",
        path: FIGURES[2].path,
        text: FIGURES[2].text,
        defines: FIGURES[2].views[2].defines,
        width: 48,
        height: 48,
    },
    Reference { name: "fig4", path: FIGURES[3].path, text: FIGURES[3].text, defines: &[], width: 96, height: 48 },
    Reference { name: "fig6", path: FIGURES[4].path, text: FIGURES[4].text, defines: &[], width: 64, height: 64 },
    Reference {
        name: "furnace",
        path: "scenes/test/furnace.toml",
        text: include_str!("../scenes/test/furnace.toml"),
        defines: &[],
        width: 32,
        height: 32,
    },
    Reference {
        name: "direct",
        path: "scenes/test/direct.toml",
        text: include_str!("../scenes/test/direct.toml"),
        defines: &[],
        width: 32,
        height: 32,
    },
];

/// Loads a figure or reference scene with its `defines` (before any `overrides` brings), then
/// `overrides`' settings.
pub fn load(path: &str, text: &str, defines: &[&str], mut overrides: Overrides) -> Result<Scene> {
    overrides.defines.splice(0..0, parse_defines(defines)?);
    Scene::parse(text, Path::new(path), &overrides).with_context(|| format!("loading {path}"))
}

impl Reference {
    /// The scene at the reference's resolution, with `spp` and `seed`.
    pub fn scene(&self, spp: u32, seed: u64) -> Result<Scene> {
        self.load(self.overrides(spp, seed))
    }

    /// The scene with `overrides`, which `overrides` starts.
    pub fn load(&self, overrides: Overrides) -> Result<Scene> {
        load(self.path, self.text, self.defines, overrides)
    }

    /// What makes the scene the reference's: its resolution, with `spp` and `seed`.
    pub fn overrides(&self, spp: u32, seed: u64) -> Overrides {
        Overrides {
            width: Some(self.width),
            height: Some(self.height),
            spp: Some(spp),
            seed: Some(seed),
            // Independent samples: the variance layer, and the z-tests against it, need each
            // pixel's sample variance to estimate its error, which stratified samples overstate.
            sampler: Some(SamplerKind::Independent),
            ..Overrides::default()
        }
    }
}

/// One view as `render_figures` rendered it.
pub struct MadeView {
    pub label: &'static str,
    /// The PNG's file name.
    pub png: String,
    pub width: u32,
    pub height: u32,
    pub spp: u32,
    pub seconds: f64,
}

/// What `render_figures` made of one figure.
pub struct Made {
    pub figure: &'static Figure,
    pub views: Vec<MadeView>,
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
            let at_view = Overrides { spp: view.spp, ..Overrides::default() };
            let mut scene = load(figure.path, figure.text, view.defines, at_view.clone())?;
            if quick {
                let full = scene.settings;
                let quick = Overrides {
                    width: Some((full.width / 4).max(1)),
                    height: Some((full.height / 4).max(1)),
                    spp: if figure.name == "fig6" { view.spp } else { Some(full.spp.min(16)) },
                    ..at_view
                };
                scene = load(figure.path, figure.text, view.defines, quick)?;
            }
            let rendered = crate::render::render(&scene, crate::render::Options::default(), &|_| ())?;
            let stem =
                if figure.views.len() == 1 { figure.name.to_string() } else { format!("{}-{}", figure.name, k + 1) };
            let film = &rendered.film;
            crate::output::write_exr(&out.join(format!("{stem}.exr")), film, crate::output::Layers::default(), None)?;
            let image = film.image();
            crate::output::write_png(&out.join(format!("{stem}.png")), &image, 0.0)?;
            let (width, height, spp, seconds) = (film.width, film.height, film.spp, rendered.seconds);
            views.push(MadeView { label: view.label, png: format!("{stem}.png"), width, height, spp, seconds });
            images.push(image);
        }
        // A single view is its own composition.
        let composed = if images.len() == 1 { views[0].png.clone() } else { format!("{}-composed.png", figure.name) };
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
        for MadeView { label, png, width: w, height: h, spp, seconds: s } in &m.views {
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
        crate::output::write_exr(&dir.join(format!("{}.exr", r.name)), &rendered.film, layers, None)?;
        let mut entry = toml::Table::new();
        entry.insert("scene".into(), r.path.into());
        entry.insert("overrides".into(), toml::Value::Array(r.defines.iter().map(|&o| o.into()).collect()));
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
