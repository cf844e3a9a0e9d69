//! What lobe promises on bad input and interruption (README, "What lobe promises"): every
//! bad input is refused with exit code 1 (2 for a malformed command line), a message naming
//! the file, the key or line and what was expected, no panic, and no output file.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn lobe(dir: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_lobe")).current_dir(dir).args(args).output().expect("lobe runs")
}

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("lobe-reliability-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

const GOOD: &str = r#"
[camera]
position = [0.0, 0.0, 5.0]
look_at = [0.0, 0.0, 0.0]
up = [0.0, 1.0, 0.0]
fov_y = 30.0

[film]
width = 16
height = 12

[render]
spp = 2

[environment]
radiance = 0.5

[materials.m]
type = "ashikhmin-shirley"
rs = 0.5
rd = 0.2
nu = 10.0
nv = 100.0

[[shapes]]
type = "sphere"
center = [0.0, 0.0, 0.0]
radius = 1.0
material = "m"

[[shapes]]
type = "mesh"
file = "tri.obj"
material = "m"

[[lights]]
type = "quad"
corner = [-1.0, 3.0, -1.0]
edge1 = [0.0, 0.0, 2.0]
edge2 = [2.0, 0.0, 0.0]
radiance = 5.0
"#;

const TRI: &str = "v -1 -1 -2\nv 1 -1 -2\nv 0 1 -2\nf 1 2 3\n";

/// A case: how to change the good scene (or which files to write), extra arguments, and a
/// substring the message must contain.
struct Case {
    scene: String,
    files: Vec<(&'static str, Vec<u8>)>,
    args: Vec<String>,
    message: &'static str,
    code: i32,
}

fn edit(from: &str, to: &str, message: &'static str) -> Case {
    assert!(GOOD.contains(from), "{from}");
    Case { scene: GOOD.replacen(from, to, 1), files: vec![], args: vec![], message, code: 1 }
}

fn obj(content: &[u8], message: &'static str) -> Case {
    Case { scene: GOOD.into(), files: vec![("tri.obj", content.to_vec())], args: vec![], message, code: 1 }
}

fn args(extra: &[&str], message: &'static str, code: i32) -> Case {
    Case { scene: GOOD.into(), files: vec![], args: extra.iter().map(|s| s.to_string()).collect(), message, code }
}

fn cases() -> Vec<Case> {
    vec![
        // The scene file itself.
        edit("[camera]", "[camera", "line 2"),
        edit("[film]", "[foo]\nx = 1\n[film]", "unknown field `foo`"),
        edit("fov_y = 30.0", "fov_y = 30.0\nfov = 3", "unknown field `fov`"),
        edit("fov_y = 30.0", "fov_y = \"wide\"", "invalid type: string \"wide\", expected f32"),
        edit("fov_y = 30.0", "", "missing field `fov_y`"),
        edit("[film]\nwidth = 16\nheight = 12", "", "missing field `film`"),
        edit("radius = 1.0", "radius = 1.0\ncolour = 2", "unknown field `colour`"),
        edit("type = \"sphere\"", "type = \"torus\"", "unknown variant `torus`"),
        edit("type = \"ashikhmin-shirley\"", "type = \"glass\"", "unknown variant `glass`"),
        // Values.
        edit("nu = 10.0", "nu = nan", "materials.m: nu = NaN: expected a finite exponent >= 0"),
        edit("nu = 10.0", "nu = inf", "materials.m: nu = inf: expected a finite exponent >= 0"),
        edit("nv = 100.0", "nv = -100.0", "materials.m: nv = -100: expected a finite exponent >= 0"),
        edit("nv = 100.0", "nv = 1e31", "materials.m: nv = 1e31: expected an exponent <= 1e30"),
        edit("rs = 0.5", "rs = 1.5", "materials.m: rs = [1.5, 1.5, 1.5]: expected a finite reflectance in [0, 1]"),
        edit("rd = 0.2", "rd = [0.2, -0.1, 0.2]", "materials.m: rd = [0.2, -0.1, 0.2]"),
        edit("rd = 0.2", "rd = nan", "materials.m: rd = [NaN, NaN, NaN]"),
        edit(
            "material = \"m\"\n\n[[shapes]]",
            "material = \"q\"\n\n[[shapes]]",
            "shapes[0].material = \"q\": no such material (defined: m)",
        ),
        edit(
            "center = [0.0, 0.0, 0.0]",
            "center = [nan, 0.0, 0.0]",
            "shapes[0].center = [NaN, 0, 0]: expected finite numbers",
        ),
        edit(
            "center = [0.0, 0.0, 0.0]",
            "center = [1e300, 0.0, 0.0]",
            "shapes[0].center = [1e300, 0, 0]: expected finite numbers within 1e7 of camera.position",
        ),
        edit("radius = 1.0", "radius = 1e8", "shapes[0].radius = 1.000e8: expected at most 1e7"),
        edit(
            "file = \"tri.obj\"\nmaterial = \"m\"",
            "file = \"tri.obj\"\nmaterial = \"m\"\nscale = 1e8",
            "tri.obj: object `unnamed_object`: vertex 1 lies 2.000e8 from the camera, transformed: expected at most 1e7",
        ),
        edit("radius = 1.0", "radius = -1.0", "shapes[0].radius = -1: expected a finite number > 0"),
        edit(
            "type = \"sphere\"\ncenter = [0.0, 0.0, 0.0]\nradius = 1.0",
            "type = \"cylinder\"\nbase = [0.0, 0.0, 0.0]\naxis = [0.0, 0.0, 0.0]\nradius = 1.0",
            "shapes[0].axis is zero",
        ),
        edit(
            "radius = 1.0\nmaterial = \"m\"",
            "radius = 1.0\nmaterial = \"m\"\ntangent = { along = [0.0, 0.0, 0.0] }",
            "shapes[0].tangent.along is zero",
        ),
        edit(
            "file = \"tri.obj\"",
            "file = \"tri.obj\"\nscale = 0.0",
            "shapes[1].scale = 0: expected a finite number > 0",
        ),
        // Lights.
        edit(
            "edge2 = [2.0, 0.0, 0.0]\nradiance",
            "edge2 = [0.0, 0.0, 4.0]\nradiance",
            "lights[0]: edge1 = [0, 0, 2] and edge2 = [0, 0, 4] span no area",
        ),
        edit("radiance = 5.0", "radiance = -5.0", "lights[0].radiance = [-5, -5, -5]: expected finite radiance >= 0"),
        edit("radiance = 5.0", "radiance = 0.0", "lights[0].radiance is zero: expected a light that emits"),
        edit("radiance = 5.0", "radiance = nan", "lights[0].radiance = [NaN, NaN, NaN]"),
        edit("radiance = 0.5", "radiance = -0.5", "environment.radiance = [-0.5, -0.5, -0.5]"),
        // The film and render settings.
        edit("width = 16", "width = 0", "film is 0×12: expected a width and height of at least 1"),
        edit("width = 16\nheight = 12", "width = 100000\nheight = 100000", "too large"),
        edit("width = 16", "width = -16", "invalid value: integer `-16`, expected u32"),
        edit("spp = 2", "spp = 0", "render.spp = 0: expected at least 1 sample per pixel"),
        edit("spp = 2", "spp = 2\nmax_bounces = 0", "render.max_bounces = 0"),
        edit("spp = 2", "spp = 2\nsampling = \"fast\"", "render.sampling = \"fast\": expected one of mis"),
        edit("spp = 2", "spp = 2\nclamp = -1.0", "render.clamp = -1: expected a finite number > 0"),
        // The camera.
        edit("fov_y = 30.0", "fov_y = 0.0", "camera.fov_y = 0: expected degrees in (0, 180)"),
        edit("fov_y = 30.0", "fov_y = 180.0", "camera.fov_y = 180: expected degrees in (0, 180)"),
        edit("look_at = [0.0, 0.0, 0.0]", "look_at = [0.0, 0.0, 5.0]", "camera.look_at equals camera.position"),
        edit("up = [0.0, 1.0, 0.0]", "up = [0.0, 0.0, -2.0]", "is parallel to the view direction"),
        // Meshes.
        edit("file = \"tri.obj\"", "file = \"missing.obj\"", "missing.obj: no such mesh file"),
        obj(b"", "tri.obj: no faces: expected an OBJ with at least one triangle"),
        obj(&[0u8, 159, 146, 150, 255, 0, 1, 2, 3, 10, 200, 201], "tri.obj"),
        obj(b"v -1 -1 -2\nv 1 -1 -2\nv 0 1", "tri.obj:3: expected three numbers: `v x y z`"),
        obj(b"v -1 -1 -2\nv 1 -1 -2\nv 0 1 -2\nf 1 2 9\n", "tri.obj:4: `9` refers to vertex 9, but the file has 3"),
        obj(b"v nan -1 -2\nv 1 -1 -2\nv 0 1 -2\nf 1 2 3\n", "tri.obj: object `unnamed_object`: vertex 1 is not finite"),
        obj(
            b"v -1 -1 -2\nv 1 -1 -2\nv 0 1 -2\nvn 0 0 1\nvn nan 0 1\nvn 0 0 1\nf 1//1 2//2 3//3\n",
            "tri.obj: object `unnamed_object`: the normal of vertex 2 is not finite",
        ),
        obj(
            b"v -1 -1 -2\nv 1 -1 -2\nv 0 1 -2\nvt 0 0\nvt 1 0\nvt 0 inf\nf 1/1 2/2 3/3\n",
            "tri.obj: object `unnamed_object`: the texture coordinate of vertex 3 is not finite",
        ),
        Case {
            scene: GOOD.replacen("file = \"tri.obj\"\nmaterial = \"m\"", "file = \"tri.obj\"", 1),
            files: vec![
                ("tri.obj", b"mtllib tri.mtl\nv -1 -1 -2\nv 1 -1 -2\nv 0 1 -2\nusemtl x\nf 1 2 3\n".to_vec()),
                ("tri.mtl", b"newmtl x\nKd 0 1\n".to_vec()),
            ],
            args: vec![],
            message: "tri.mtl:2: Kd needs three numbers (r g b)",
            code: 1,
        },
        Case {
            scene: GOOD.replacen("file = \"tri.obj\"\nmaterial = \"m\"", "file = \"tri.obj\"", 1),
            files: vec![
                ("tri.obj", b"mtllib tri.mtl\nv -1 -1 -2\nv 1 -1 -2\nv 0 1 -2\nusemtl x\nf 1 2 3\n".to_vec()),
                ("tri.mtl", b"newmtl x\nKs 2 2 2\n".to_vec()),
            ],
            args: vec![],
            message: "tri.mtl: material `x`: rs = [2, 2, 2]",
            code: 1,
        },
        Case {
            scene: GOOD.replacen("file = \"tri.obj\"\nmaterial = \"m\"", "file = \"tri.obj\"", 1),
            files: vec![
                ("tri.obj", b"mtllib tri.mtl\nv -1 -1 -2\nv 1 -1 -2\nv 0 1 -2\nusemtl x\nf 1 2 3\n".to_vec()),
                ("tri.mtl", b"newmtl x\nKd 0.5 0.5 0.5\nNs shiny\n".to_vec()),
            ],
            args: vec![],
            message: "tri.mtl:3: Ns: expected a number",
            code: 1,
        },
        // Environment maps.
        edit("radiance = 0.5", "radiance = 0.5\nmap = \"sky.exr\"", "sky.exr: not a readable RGB EXR"),
        Case {
            scene: GOOD.replacen("radiance = 0.5", "radiance = 0.5\nmap = \"sky.exr\"", 1),
            files: vec![("sky.exr", b"this is not an EXR".to_vec())],
            args: vec![],
            message: "sky.exr: not a readable RGB EXR",
            code: 1,
        },
        // The command line and outputs.
        args(&["-o", "no/such/dir/out.exr"], "the directory no/such/dir does not exist", 1),
        args(&["-o", "/proc/out.exr"], "cannot write /proc/out.exr", 1),
        args(&["-o", "out.png"], "-o out.png: expected a file name ending in .exr", 1),
        args(&["--png", "out.exr"], "--png out.exr: expected a file name ending in .png", 1),
        args(&["-o", "."], "-o .: expected a file name ending in .exr", 1),
        args(&["--stats", "no/such/dir/s.json"], "does not exist", 1),
        args(&["-D", "render.spp"], "-D render.spp: expected key=value", 1),
        args(&["-D", "render.spp=many"], "spp", 1),
        args(&["--threads", "0"], "--threads 0: expected at least 1", 1),
        args(&["--time-limit", "-1"], "--time-limit -1: expected a positive number of seconds", 1),
        args(&["--exposure", "nan"], "--exposure NaN: expected a finite number of stops", 1),
        args(&["--seed", "18446744073709551615"], "18446744073709551615 is not in 0..=9223372036854775807", 2),
        args(&["--width", "65537"], "film is 65537×12: too large; expected at most 65536 pixels a side", 1),
        args(&["--spp", "lots"], "invalid value 'lots' for '--spp <SPP>'", 2),
        args(&["--sampling", "fast"], "invalid value 'fast' for '--sampling <SAMPLING>'", 2),
    ]
}

#[test]
fn every_bad_input_is_refused_clearly_and_leaves_nothing_behind() {
    let cases = cases();
    assert!(cases.len() >= 40, "{}", cases.len());
    for (i, case) in cases.into_iter().enumerate() {
        let dir = scratch(&format!("case{i}"));
        std::fs::write(dir.join("scene.toml"), &case.scene).unwrap();
        std::fs::write(dir.join("tri.obj"), TRI).unwrap();
        for (name, content) in &case.files {
            std::fs::write(dir.join(name), content).unwrap();
        }
        let before: Vec<_> = std::fs::read_dir(&dir).unwrap().map(|e| e.unwrap().file_name()).collect();
        let mut argv = vec!["render".to_string(), "scene.toml".into()];
        if !case.args.iter().any(|a| a == "-o") {
            argv.extend(["-o".to_string(), "out.exr".into()]);
        }
        argv.extend(case.args.iter().cloned());
        let o = lobe(&dir, &argv.iter().map(String::as_str).collect::<Vec<_>>());
        let stderr = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(case.code), "case {i} ({}): {stderr}", case.message);
        assert!(stderr.contains(case.message), "case {i}: expected `{}` in: {stderr}", case.message);
        assert!(!stderr.contains("panicked"), "case {i}: {stderr}");
        if case.code == 1 && !case.args.iter().any(|a| a.starts_with('-')) {
            assert!(
                stderr.contains("scene.toml") || stderr.contains("tri.") || stderr.contains("sky.exr"),
                "case {i} names no file: {stderr}"
            );
        }
        let after: Vec<_> = std::fs::read_dir(&dir).unwrap().map(|e| e.unwrap().file_name()).collect();
        assert_eq!(before.len(), after.len(), "case {i} left files behind: {after:?}");
    }
}

/// An OBJ rendered on its own is framed by a default camera and light; one too large for
/// that framing to stay within `MAX_EXTENT` (here 2e30 across, whose framing overflowed f32
/// and panicked on the NaN it wrote into the default scene) is refused by name, writing
/// nothing. One just inside renders.
#[test]
fn an_obj_too_large_to_frame_is_refused() {
    let dir = scratch("huge-obj");
    std::fs::write(dir.join("huge.obj"), "v 1e30 0 0\nv -1e30 0 0\nv 0 1e30 0\nf 1 2 3\n").unwrap();
    std::fs::write(dir.join("small.obj"), "v 1e5 0 0\nv -1e5 0 0\nv 0 1e5 0\nf 1 2 3\n").unwrap();
    let o = lobe(&dir, &["render", "huge.obj", "-o", "out.exr", "--spp", "1", "--width", "8", "--height", "8"]);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains("huge.obj: the mesh is 2.236e30 across")
            && stderr.contains("expected at most 1e7")
            && !stderr.contains("panicked"),
        "{stderr}"
    );
    assert!(!dir.join("out.exr").exists());
    let o = lobe(&dir, &["render", "small.obj", "-o", "out.exr", "--spp", "1", "--width", "8", "--height", "8"]);
    assert!(o.status.success() && dir.join("out.exr").exists(), "{}", String::from_utf8_lossy(&o.stderr));
}

/// Degenerate triangles and a missing MTL are warnings: counted, named, and the render goes on.
#[test]
fn degenerate_triangles_and_a_missing_mtl_are_warnings() {
    let dir = scratch("warnings");
    std::fs::write(
        dir.join("scene.toml"),
        GOOD.replacen("file = \"tri.obj\"\nmaterial = \"m\"", "file = \"tri.obj\"", 1),
    )
    .unwrap();
    std::fs::write(
        dir.join("tri.obj"),
        "mtllib gone.mtl\nv -1 -1 -2\nv 1 -1 -2\nv 0 1 -2\nusemtl x\nf 1 2 3\nf 1 1 2\nf 2 2 2\n",
    )
    .unwrap();
    let o = lobe(&dir, &["render", "scene.toml", "-o", "out.exr"]);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{stderr}");
    assert!(stderr.contains("tri.obj: skipped 2 degenerate (zero-area) triangles"), "{stderr}");
    assert!(stderr.contains("tri.obj: its MTL did not load"), "{stderr}");
    assert!(dir.join("out.exr").is_file());
}

/// A scene in which nothing emits renders, black, with a warning saying why.
#[test]
fn a_scene_without_light_is_a_warning() {
    let dir = scratch("dark");
    let (lights, environment) = (GOOD.find("[[lights]]").unwrap(), "[environment]\nradiance = 0.5\n");
    std::fs::write(dir.join("scene.toml"), GOOD[..lights].replacen(environment, "", 1)).unwrap();
    std::fs::write(dir.join("tri.obj"), TRI).unwrap();
    let o = lobe(&dir, &["render", "scene.toml", "-o", "out.exr"]);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{stderr}");
    assert!(stderr.contains("warning: nothing emits light"), "{stderr}");
    // The scene with its light gives no such warning.
    std::fs::write(dir.join("scene.toml"), GOOD).unwrap();
    let o = lobe(&dir, &["render", "scene.toml", "-o", "out.exr"]);
    assert!(!String::from_utf8_lossy(&o.stderr).contains("nothing emits"));
}

/// Ctrl-C stops at a sample boundary, writes the image so far with its sample count in the
/// EXR header and exits non-zero saying so.
#[test]
fn ctrl_c_writes_the_image_so_far() {
    let dir = scratch("interrupt");
    std::fs::write(
        dir.join("scene.toml"),
        GOOD.replace("width = 16\nheight = 12", "width = 160\nheight = 120").replace("spp = 2", "spp = 100000"),
    )
    .unwrap();
    std::fs::write(dir.join("tri.obj"), TRI).unwrap();
    let child = Command::new(env!("CARGO_BIN_EXE_lobe"))
        .current_dir(&dir)
        .args(["render", "scene.toml", "-o", "out.exr"])
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    std::thread::sleep(std::time::Duration::from_millis(1500));
    assert!(Command::new("kill").args(["-INT", &child.id().to_string()]).status().unwrap().success());
    let o = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains("interrupted at samples 0..") && stderr.contains("of 0..100000"), "{stderr}");
    let image = lobe::output::read_image(&dir.join("out.exr")).unwrap();
    let spp = image.spp.unwrap();
    // Passes are 1, 2, 4, 8, then 16 samples: the count is a pass boundary.
    assert!((15..100000).contains(&spp) && (spp - 15).is_multiple_of(16), "{spp}");
    assert!(stderr.contains(&format!("interrupted at samples 0..{spp} of")), "{stderr}");
}

/// A sample whose value is not finite never reaches the film: it is counted and reported.
/// Crafted input: an environment of 3.4e38 (just under f32::MAX, so the loader accepts it)
/// overflows once a light-sample weight multiplies it, so the scene renders under the lobe-only
/// strategy, the one with which a constant environment takes light samples.
#[test]
fn non_finite_samples_are_dropped_counted_and_reported() {
    let dir = scratch("nonfinite");
    std::fs::write(
        dir.join("scene.toml"),
        GOOD.replacen("radiance = 0.5", "radiance = 3.4e38", 1).replace("spp = 2", "spp = 16"),
    )
    .unwrap();
    std::fs::write(dir.join("tri.obj"), TRI).unwrap();
    let o = lobe(&dir, &["render", "scene.toml", "-o", "out.exr", "--stats", "stats.json", "--sampling", "lobe"]);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{stderr}");
    let stats: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("stats.json")).unwrap()).unwrap();
    let dropped = stats["nonfinite_samples"].as_u64().unwrap();
    assert!(dropped > 0, "{stats}");
    assert!(stderr.contains(&format!("{dropped} non-finite samples dropped")), "{stderr}");
    let image = lobe::output::read_image(&dir.join("out.exr")).unwrap();
    assert!(image.rgb.iter().all(|p| p.is_finite()));
}

/// Inputs the fuzzers found (tests/fuzz-regressions/), replayed exactly as the fuzz target
/// feeds them: the first half is an OBJ after `mtllib mesh.mtl`, the second its MTL.
#[test]
fn fuzz_findings_stay_fixed() {
    let found = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fuzz-regressions");
    let mut replayed = 0;
    for entry in std::fs::read_dir(&found).unwrap() {
        let path = entry.unwrap().path();
        let data = std::fs::read(&path).unwrap();
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        let dir = scratch(&name);
        let scene = if name.starts_with("obj-") {
            let (obj, mtl) = data.split_at(data.len() / 2);
            std::fs::write(dir.join("mesh.obj"), [b"mtllib mesh.mtl\n", obj].concat()).unwrap();
            std::fs::write(dir.join("mesh.mtl"), mtl).unwrap();
            "[camera]\nposition = [0.0, 0.0, 5.0]\nlook_at = [0.0, 0.0, 0.0]\nfov_y = 30.0\n[film]\nwidth = 4\nheight = 4\n[[shapes]]\ntype = \"mesh\"\nfile = \"mesh.obj\"\n".to_string()
        } else {
            String::from_utf8_lossy(&data).into_owned()
        };
        std::fs::write(dir.join("scene.toml"), scene).unwrap();
        let o = lobe(&dir, &["render", "scene.toml", "-o", "out.exr"]);
        let stderr = String::from_utf8_lossy(&o.stderr);
        assert!(!stderr.contains("panicked"), "{name}: {stderr}");
        assert!(matches!(o.status.code(), Some(0 | 1)), "{name}: {stderr}");
        replayed += 1;
    }
    assert!(replayed >= 1);
}
