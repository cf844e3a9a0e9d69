//! Renders split by sample range and put back together (`lobe render --samples`, `lobe
//! merge`, `lobe render --resume`): bit for bit the single render, and refused when the parts
//! do not belong together, leaving no file.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn lobe(dir: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_lobe")).current_dir(dir).args(args).output().expect("lobe runs")
}

fn ok(dir: &Path, args: &[&str]) {
    let o = lobe(dir, args);
    assert!(o.status.success(), "lobe {args:?}: {}", String::from_utf8_lossy(&o.stderr));
}

fn refused(dir: &Path, args: &[&str], message: &str) {
    let o = lobe(dir, args);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "lobe {args:?}: {stderr}");
    assert!(stderr.contains(message), "lobe {args:?}: expected {message:?} in {stderr}");
}

fn bytes(path: PathBuf) -> Vec<u8> {
    std::fs::read(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// A glossy sphere and an OBJ triangle with its MTL under a quad light: a mesh and an MTL
/// among the fingerprinted files.
const SCENE: &str = r#"
[camera]
position = [0.0, 0.0, 4.0]
look_at = [0.0, 0.0, 0.0]
fov_y = 40.0
[film]
width = 24
height = 16
[render]
spp = 8
[materials.m]
type = "ashikhmin-shirley"
rs = 0.3
rd = 0.5
nu = 50.0
nv = 500.0
[[shapes]]
type = "sphere"
center = [0.0, 0.0, 0.0]
radius = 1.0
material = "m"
[[shapes]]
type = "mesh"
file = "tri.obj"
[[lights]]
type = "quad"
corner = [-1.0, 2.0, 2.0]
edge1 = [2.0, 0.0, 0.0]
edge2 = [0.0, -0.5, 1.0]
radiance = 5.0
"#;
const OBJ: &str = "mtllib tri.mtl\nv -2 -1 -1\nv 2 -1 -1\nv 0 -1 -3\nusemtl floor\nf 1 2 3\n";
const MTL: &str = "newmtl floor\nKd 0.6 0.5 0.4\n";

fn scene_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("lobe-parts-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("s.toml"), SCENE).unwrap();
    std::fs::write(dir.join("tri.obj"), OBJ).unwrap();
    std::fs::write(dir.join("tri.mtl"), MTL).unwrap();
    dir
}

const LAYERS: &str = "variance,albedo,normal,depth";

#[test]
fn every_split_merges_into_the_single_render_bit_for_bit() {
    let dir = scene_dir("splits");
    for sampler in ["multijitter", "sobol", "independent"] {
        let sampler_key = format!("render.sampler=\"{sampler}\"");
        let render = |extra: &[&str]| {
            let mut args = vec!["render", "s.toml", "--layers", LAYERS, "-D", &sampler_key];
            args.extend_from_slice(extra);
            ok(&dir, &args);
        };
        render(&["-o", "full.exr"]);
        // With its exact sums too: f64 sums of these few f32 samples happen to be exact for
        // the image's layers, but not for the sums of squares, which this compares.
        render(&["--sums", "-o", "full-sums.exr"]);
        let splits: [&[&str]; 4] = [
            &["0..8"],
            &["0..3", "3..8"],
            &["0..1", "1..2", "2..3", "3..4", "4..5", "5..6", "6..7", "7..8"],
            // Given out of order.
            &["5..8", "0..2", "2..5"],
        ];
        for split in splits {
            let mut merge = vec!["merge".to_string(), "-o".into(), "merged.exr".into()];
            for range in split {
                let part = format!("part-{range}.exr");
                render(&["--samples", range, "-o", &part]);
                merge.push(part);
            }
            ok(&dir, &merge.iter().map(String::as_str).collect::<Vec<_>>());
            assert!(bytes(dir.join("merged.exr")) == bytes(dir.join("full.exr")), "{sampler}: {split:?}");
            merge.push("--sums".into());
            ok(&dir, &merge.iter().map(String::as_str).collect::<Vec<_>>());
            assert!(bytes(dir.join("merged.exr")) == bytes(dir.join("full-sums.exr")), "{sampler}: {split:?}, sums");
        }
        // A merge kept as a part (--sums) merges again.
        ok(&dir, &["merge", "part-0..2.exr", "part-2..5.exr", "--sums", "-o", "first.exr"]);
        ok(&dir, &["merge", "first.exr", "part-5..8.exr", "-o", "merged.exr"]);
        assert!(bytes(dir.join("merged.exr")) == bytes(dir.join("full.exr")), "{sampler}: a merge of a merge");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn parts_that_do_not_belong_together_are_refused_and_nothing_is_written() {
    let dir = scene_dir("refused");
    for (range, name) in [("0..3", "a.exr"), ("3..8", "b.exr"), ("4..8", "c.exr"), ("2..8", "d.exr")] {
        ok(&dir, &["render", "s.toml", "--samples", range, "-o", name]);
    }
    ok(&dir, &["render", "s.toml", "--samples", "3..8", "--seed", "9", "-o", "other-seed.exr"]);
    ok(&dir, &["render", "s.toml", "--samples", "3..8", "--layers", "variance", "-o", "other-layers.exr"]);
    ok(&dir, &["render", "s.toml", "-o", "not-a-part.exr"]);
    std::fs::write(dir.join("tri.obj"), OBJ.replace("v 0 -1 -3", "v 0 -1 -3.5")).unwrap();
    ok(&dir, &["render", "s.toml", "--samples", "3..8", "-o", "other-mesh.exr"]);
    let cases: [(&[&str], &str); 6] = [
        (&["a.exr", "c.exr"], "samples 3..4 are in no part (a gap between a.exr and c.exr)"),
        (&["a.exr", "d.exr"], "a.exr (samples 0..3) and d.exr (samples 2..8) overlap"),
        (&["a.exr", "other-seed.exr"], "other-seed.exr is of another scene or settings than a.exr"),
        (&["a.exr", "other-mesh.exr"], "other-mesh.exr is of another scene or settings than a.exr"),
        (&["a.exr", "other-layers.exr"], "other-layers.exr has other dimensions or layers than a.exr"),
        (&["a.exr", "not-a-part.exr"], "not-a-part.exr: no lobe.part attribute"),
    ];
    for (parts, message) in cases {
        let mut args = vec!["merge", "-o", "out.exr"];
        args.extend_from_slice(parts);
        refused(&dir, &args, message);
        assert!(!dir.join("out.exr").exists(), "{parts:?} left a file");
    }
    let left: Vec<String> =
        std::fs::read_dir(&dir).unwrap().map(|e| e.unwrap().file_name().into_string().unwrap()).collect();
    assert!(left.iter().all(|f| !f.starts_with('.')), "no temporary file: {left:?}");
    ok(&dir, &["merge", "b.exr", "a.exr", "-o", "out.exr"]);
    std::fs::remove_dir_all(&dir).unwrap();
}

/// The fingerprint is of what decides the numbers: the same scene elsewhere, its files renamed
/// and its text laid out anew, merges with it; a mesh with one vertex moved does not
/// (`parts_that_do_not_belong_together...`).
#[test]
fn the_same_scene_elsewhere_under_other_names_merges() {
    let (here, there) = (scene_dir("here"), scene_dir("there"));
    std::fs::rename(there.join("tri.obj"), there.join("renamed.obj")).unwrap();
    let moved =
        format!("# the same scene, laid out anew\n{}", SCENE.replace("tri.obj", "renamed.obj").replace(" = ", "="));
    std::fs::write(there.join("s.toml"), moved).unwrap();
    ok(&here, &["render", "s.toml", "-o", "full.exr"]);
    ok(&here, &["render", "s.toml", "--samples", "0..5", "-o", "a.exr"]);
    ok(&there, &["render", "s.toml", "--samples", "5..8", "-o", "b.exr"]);
    let b = there.join("b.exr");
    ok(&here, &["merge", "a.exr", b.to_str().unwrap(), "-o", "merged.exr"]);
    assert!(bytes(here.join("merged.exr")) == bytes(here.join("full.exr")));
    std::fs::remove_dir_all(&here).unwrap();
    std::fs::remove_dir_all(&there).unwrap();
}

/// Runs a long render, sends it SIGTERM (as Slurm does at a job's time limit) and resumes the
/// partial it wrote: the result is the uninterrupted render's file.
#[test]
fn a_render_ended_by_sigterm_resumes_into_the_uninterrupted_render() {
    let dir = scene_dir("sigterm");
    // ~10⁷ samples: a few seconds, so that the signal arrives mid-render.
    let args = ["render", "s.toml", "--spp", "4096", "-D", "film.width=64", "-D", "film.height=48", "--layers", LAYERS];
    let child = Command::new(env!("CARGO_BIN_EXE_lobe"))
        .current_dir(&dir)
        .args(args)
        .args(["-o", "partial.exr"])
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    std::thread::sleep(std::time::Duration::from_millis(700));
    assert!(Command::new("kill").args(["-TERM", &child.id().to_string()]).status().unwrap().success());
    let o = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains("interrupted at samples 0..") && stderr.contains("--resume partial.exr"), "{stderr}");
    let mut resume = args.to_vec();
    resume.extend(["--resume", "partial.exr", "-o", "resumed.exr"]);
    ok(&dir, &resume);
    let mut whole = args.to_vec();
    whole.extend(["-o", "whole.exr"]);
    ok(&dir, &whole);
    assert!(bytes(dir.join("resumed.exr")) == bytes(dir.join("whole.exr")));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn resume_continues_what_it_may_and_refuses_the_rest() {
    let dir = scene_dir("resume");
    // Sobol's and PCG's numbers for sample k do not depend on the count: a render extends.
    for sampler in ["sobol", "independent"] {
        let key = format!("render.sampler=\"{sampler}\"");
        ok(&dir, &["render", "s.toml", "-D", &key, "--spp", "4", "--sums", "-o", "four.exr"]);
        ok(&dir, &["render", "s.toml", "-D", &key, "--spp", "8", "--resume", "four.exr", "-o", "eight.exr"]);
        ok(&dir, &["render", "s.toml", "-D", &key, "--spp", "8", "-o", "whole.exr"]);
        assert!(bytes(dir.join("eight.exr")) == bytes(dir.join("whole.exr")), "{sampler}");
    }
    // Multijitter lays its strata over the count.
    ok(&dir, &["render", "s.toml", "--spp", "4", "--sums", "-o", "four.exr"]);
    refused(
        &dir,
        &["render", "s.toml", "--spp", "8", "--resume", "four.exr", "-o", "x.exr"],
        "a partial of another scene or settings",
    );
    refused(
        &dir,
        &["render", "s.toml", "--spp", "4", "--seed", "3", "--resume", "four.exr", "-o", "x.exr"],
        "fingerprint",
    );
    ok(&dir, &["render", "s.toml", "--samples", "2..6", "-o", "middle.exr"]);
    refused(
        &dir,
        &["render", "s.toml", "--resume", "middle.exr", "-o", "x.exr"],
        "it holds samples 2..6, this render takes 0..8",
    );
    refused(
        &dir,
        &["render", "s.toml", "--resume", "four.exr", "--layers", "albedo", "--spp", "4", "-o", "x.exr"],
        "AOV layers",
    );
    assert!(!dir.join("x.exr").exists());
    // A partial that already holds everything is written out as it is.
    let o = lobe(&dir, &["render", "s.toml", "--spp", "4", "--resume", "four.exr", "-o", "same.exr"]);
    assert!(String::from_utf8_lossy(&o.stderr).contains("nothing to render"), "{}", String::from_utf8_lossy(&o.stderr));
    std::fs::remove_dir_all(&dir).unwrap();
}
