//! The `lobe` command line as a user meets it: output formats, errors, exit codes.

use std::path::PathBuf;
use std::process::{Command, Output};

fn lobe(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_lobe")).args(args).output().expect("lobe runs")
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("lobe-cli-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

#[test]
fn albedo_prints_the_documented_csv() {
    let o = lobe(&[
        "brdf",
        "albedo",
        "--rs",
        "0.05",
        "--rd",
        "0.8,0.1,0.1",
        "--nu",
        "400",
        "--nv",
        "400",
        "--theta",
        "0,60",
        "--phi",
        "0",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = String::from_utf8(o.stdout).unwrap();
    let lines: Vec<&str> = out.lines().collect();
    assert_eq!(lines[0], "theta_deg,phi_deg,r,g,b");
    assert_eq!(lines.len(), 3);
    let row: Vec<f64> = lines[1].split(',').map(|v| v.parse().unwrap()).collect();
    assert_eq!(&row[..2], &[0.0, 0.0]);
    // A red substrate: r well above g = b, all below 1.
    assert!(row[2] > row[3] + 0.3 && (row[3] - row[4]).abs() < 1e-9 && row[2] < 1.0, "{row:?}");
}

#[test]
fn bad_parameters_are_named_with_the_value_and_what_was_expected() {
    let cases: [(&[&str], &str); 5] = [
        (&["--rs", "0.5", "--nu", "-1", "--nv", "1"], "nu = -1: expected a finite exponent >= 0"),
        (&["--rs", "1.5", "--nu", "1", "--nv", "1"], "rs = [1.5, 1.5, 1.5]: expected a finite reflectance in [0, 1]"),
        (&["--rs", "0.5", "--rd", "NaN", "--nu", "1", "--nv", "1"], "rd = [NaN, NaN, NaN]"),
        (
            &["--rs", "0.5", "--nu", "1", "--nv", "1", "--theta", "90"],
            "--theta 90: expected an angle in [0, 90) degrees",
        ),
        (&["--rs", "0.5,0.5", "--nu", "1", "--nv", "1"], "expected one number or three separated by commas"),
    ];
    for (args, message) in cases {
        let o = lobe(&[&["brdf", "albedo"], args].concat());
        assert!(!o.status.success(), "{args:?} succeeded");
        assert!(stderr(&o).contains(message), "{args:?}: {}", stderr(&o));
        assert!(!stderr(&o).contains("panicked"), "{}", stderr(&o));
        assert!(o.stdout.is_empty(), "no half output for {args:?}");
    }
}

#[test]
fn plot_writes_a_png_and_nothing_else() {
    let dir = scratch("plot");
    let png = dir.join("lobe.png");
    let o = lobe(&[
        "brdf",
        "plot",
        "--rs",
        "0.9",
        "--nu",
        "10",
        "--nv",
        "100",
        "--theta",
        "60",
        "-o",
        png.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let image = image::open(&png).expect("a readable PNG").to_rgb8();
    assert_eq!(image.dimensions(), (1100, 560));
    // The lobe is drawn in red: some pixels are strongly red.
    assert!(image.pixels().filter(|p| p[0] > 200 && p[1] < 80 && p[2] < 80).count() > 500);
    let entries: Vec<_> = std::fs::read_dir(&dir).unwrap().map(|e| e.unwrap().file_name()).collect();
    assert_eq!(entries, [std::ffi::OsString::from("lobe.png")], "no temporary file is left behind");
}

#[test]
fn plot_into_a_missing_directory_fails_cleanly() {
    let dir = scratch("missing");
    let png = dir.join("no/such/dir/lobe.png");
    let o = lobe(&["brdf", "plot", "--rs", "0.9", "--nu", "10", "--nv", "100", "-o", png.to_str().unwrap()]);
    assert!(!o.status.success());
    assert!(stderr(&o).contains("cannot write") && stderr(&o).contains("lobe.png"), "{}", stderr(&o));
    assert!(std::fs::read_dir(&dir).unwrap().next().is_none(), "nothing written");
}

const SCENE: &str = r#"
[camera]
position = [0.0, 0.0, 4.0]
look_at = [0.0, 0.0, 0.0]
fov_y = 30.0
[film]
width = 24
height = 16
[render]
spp = 4
[environment]
radiance = 0.5
[materials.m]
type = "ashikhmin-shirley"
rs = 0.9
nu = 10.0
nv = 100.0
[[shapes]]
type = "sphere"
center = [0.0, 0.0, 0.0]
radius = 1.0
material = "m"
"#;

/// Without `-o` the image is the scene's name with .exr, in the current directory, whatever
/// dots the name holds.
#[test]
fn render_names_its_default_output_after_the_scene() {
    let dir = scratch("default-output");
    std::fs::write(dir.join("room.v2.toml"), SCENE).unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_lobe"))
        .current_dir(&dir)
        .args(["render", "room.v2.toml", "--spp", "1"])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(dir.join("room.v2.exr").is_file() && !dir.join("room.exr").exists());
}

#[test]
fn render_writes_the_exr_png_and_stats_it_was_asked_for() {
    let dir = scratch("render");
    std::fs::write(dir.join("s.toml"), SCENE).unwrap();
    let p = |n: &str| dir.join(n).to_str().unwrap().to_owned();
    let o = lobe(&[
        "render",
        &p("s.toml"),
        "-o",
        &p("out.exr"),
        "--png",
        &p("out.png"),
        "--stats",
        &p("stats.json"),
        "--layers",
        "variance,albedo,normal,depth",
        "--spp",
        "6",
        "--threads",
        "2",
        "-D",
        "film.width=20",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stderr(&o).contains("20×16 at 6 spp"), "{}", stderr(&o));
    let stats: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("stats.json")).unwrap()).unwrap();
    let mut keys: Vec<&str> = stats.as_object().unwrap().keys().map(String::as_str).collect();
    keys.sort();
    assert_eq!(
        keys,
        [
            "build_seconds",
            "busy",
            "height",
            "isa",
            "memory_bytes",
            "nonfinite_samples",
            "primitives",
            "rays",
            "rays_per_second",
            "render_seconds",
            "samples_per_second",
            "spp",
            "threads",
            "triangles",
            "width"
        ]
    );
    assert_eq!(
        (stats["width"].as_u64(), stats["spp"].as_u64(), stats["nonfinite_samples"].as_u64()),
        (Some(20), Some(6), Some(0))
    );
    assert_eq!(stats["isa"].as_str(), Some(lobe::isa::Isa::best().name()), "the widest path by default");
    // A share of the threads' time, which no clock's granularity may push past 1.
    assert_eq!(stats["threads"].as_u64(), Some(2));
    let busy = stats["busy"].as_f64().unwrap();
    assert!(busy > 0.0 && busy <= 1.0, "busy {busy}");
    let image = exr::prelude::read_all_flat_layers_from_file(dir.join("out.exr")).unwrap();
    let layer = &image.layer_data[0];
    let names: Vec<String> = layer.channel_data.list.iter().map(|c| c.name.to_string()).collect();
    for n in ["R", "G", "B", "variance.R", "albedo.G", "normal.Z", "depth.Z"] {
        assert!(names.iter().any(|c| c == n), "{n} missing from {names:?}");
    }
    assert_eq!(layer.size.width(), 20);
    assert_eq!(image::open(dir.join("out.png")).unwrap().width(), 20);
}

/// The same render makes the same file, byte for byte, whatever the thread count: the image
/// does not depend on which thread rendered a tile, nor the file on which thread compressed a
/// block (12 blocks of 64 × 64 here).
#[test]
fn a_render_is_the_same_file_for_any_thread_count() {
    let dir = scratch("threads");
    std::fs::write(dir.join("s.toml"), SCENE).unwrap();
    let p = |n: &str| dir.join(n).to_str().unwrap().to_owned();
    let files: Vec<Vec<u8>> = ["1", "2", "2"]
        .iter()
        .enumerate()
        .map(|(i, threads)| {
            let out = p(&format!("{i}.exr"));
            let o = lobe(&[
                "render",
                &p("s.toml"),
                "-o",
                &out,
                "--threads",
                threads,
                "-D",
                "film.width=256",
                "-D",
                "film.height=160",
            ]);
            assert!(o.status.success(), "{}", stderr(&o));
            std::fs::read(&out).unwrap()
        })
        .collect();
    assert!(files[0] == files[1] && files[1] == files[2], "the three renders' files differ");
}

#[test]
fn render_refuses_bad_input_before_writing_anything() {
    let dir = scratch("render-bad");
    std::fs::write(dir.join("s.toml"), SCENE.replace("nu = 10.0", "nu = -3.0")).unwrap();
    std::fs::write(dir.join("ok.toml"), SCENE).unwrap();
    let p = |n: &str| dir.join(n).to_str().unwrap().to_owned();
    let cases: [(Vec<String>, &str); 4] = [
        (vec![p("s.toml"), "-o".into(), p("a.exr")], "materials.m: nu = -3: expected a finite exponent >= 0"),
        (vec![p("ok.toml"), "-o".into(), p("no/such/dir/a.exr")], "does not exist"),
        (vec![p("missing.toml"), "-o".into(), p("a.exr")], "cannot read"),
        (vec![p("ok.toml"), "-o".into(), p("a.exr"), "-D".into(), "render.spp=0".into()], "render.spp = 0"),
    ];
    for (args, message) in cases {
        let o = lobe(&[&["render"], &args.iter().map(String::as_str).collect::<Vec<_>>()[..]].concat());
        assert_eq!(o.status.code(), Some(1), "{args:?}");
        assert!(stderr(&o).contains(message), "{args:?}: {}", stderr(&o));
        assert!(!stderr(&o).contains("panicked"));
    }
    let mut left: Vec<String> =
        std::fs::read_dir(&dir).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
    left.sort();
    assert_eq!(left, ["ok.toml", "s.toml"], "no output, no temporary file");
}

#[test]
fn compare_passes_an_image_against_itself_and_fails_a_different_one() {
    let reference = |n: &str| format!("{}/reference/{n}.exr", env!("CARGO_MANIFEST_DIR"));
    let dir = scratch("compare");
    let diff = dir.join("diff.png");
    let o = lobe(&["compare", &reference("furnace"), &reference("furnace"), "--diff", diff.to_str().unwrap()]);
    let out = String::from_utf8_lossy(&o.stdout).into_owned();
    assert_eq!(o.status.code(), Some(0), "{out}{}", stderr(&o));
    assert!(out.lines().last().unwrap().starts_with("PASS"), "{out}");
    assert!(out.contains("pixels      1024 of 1024 within"), "{out}");
    assert!(out.contains("blocks      largest |z| 0.00"), "{out}");
    assert!(image::open(&diff).is_ok());
    let o = lobe(&["compare", &reference("furnace"), &reference("direct")]);
    let out = String::from_utf8_lossy(&o.stdout).into_owned();
    assert_eq!(o.status.code(), Some(1), "{out}");
    assert!(out.lines().last().unwrap().starts_with("FAIL"), "{out}");
    let o = lobe(&["compare", &reference("furnace"), &reference("fig1")]);
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("differ in size"), "{}", stderr(&o));
}

/// `lobe bench` on the Cornell box (no generated mesh needed): the JSON has every measurement
/// the docs quote, each a real positive figure, and `--dump` writes the triangles (its 16
/// quads as 32) and one ray per incoherent ray measured.
#[test]
fn bench_reports_every_figure_and_dumps_rays() {
    let dir = scratch("bench");
    let scenes = concat!(env!("CARGO_MANIFEST_DIR"), "/scenes/bench");
    let dump = dir.join("dump");
    let o = lobe(&[
        "bench",
        "--only",
        "cornell",
        "--spp",
        "1",
        "--scaling-spp",
        "1",
        "--rays-spp",
        "1",
        "--json",
        "--dir",
        scenes,
        "--dump",
        dump.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let r = &v["scenes"][0];
    assert_eq!(r["scene"], "cornell");
    assert_eq!(
        (r["width"].as_u64(), r["height"].as_u64(), r["spp"].as_u64(), r["max_bounces"].as_u64()),
        (Some(512), Some(512), Some(1), Some(7))
    );
    for key in ["coherent", "incoherent", "incoherent_1_thread", "shadow"] {
        assert!(r[key]["mrays_per_second"].as_f64().unwrap() > 0.0, "{key}");
        assert!(r[key]["hits"].as_u64().unwrap() > 0, "{key}");
    }
    assert_eq!(r["coherent"]["rays"].as_u64(), Some(512 * 512));
    // The floor's rays start outside the scene and point away: as many, and none hits.
    assert_eq!(r["floor_1_thread"]["rays"], r["incoherent"]["rays"]);
    assert_eq!(r["floor_1_thread"]["hits"].as_u64(), Some(0));
    assert!(
        r["floor_1_thread"]["mrays_per_second"].as_f64().unwrap()
            > r["incoherent_1_thread"]["mrays_per_second"].as_f64().unwrap() / 100.0
    );
    // 16 quads whose boxes overlap: four packets of four in one leaf, no node above them
    // (the surface area heuristic's choice, `accel.rs`).
    assert_eq!((r["packets"].as_u64(), r["bvh_nodes"].as_u64()), (Some(4), Some(0)), "{r}");
    let names: Vec<&str> = r["variants"].as_array().unwrap().iter().map(|v| v["name"].as_str().unwrap()).collect();
    assert_eq!(names, ["lambert", "glossy"]);
    for variant in r["variants"].as_array().unwrap() {
        assert!(variant["path"]["samples_per_second"].as_f64().unwrap() > 0.0);
    }
    assert!(r["scaling_efficiency"].as_f64().unwrap() > 0.0);
    let busy = r["scaling_busy_all_threads"].as_f64().unwrap();
    assert!(busy > 0.0 && busy <= 1.0, "busy {busy}");
    let size = |f: &str| std::fs::metadata(dump.join(f)).unwrap().len();
    assert_eq!(size("cornell.triangles.f32"), 32 * 9 * 4);
    assert_eq!(size("cornell.rays.f32"), r["incoherent"]["rays"].as_u64().unwrap() * 7 * 4);
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Runs lobe with `args`, killing it if it is still running after `limit`: a render that does
/// not stop when it should fails its test instead of hanging the suite. `signals` are sent to
/// it, each after its delay from the start.
fn lobe_within(args: &[&str], limit: std::time::Duration, signals: &[(f64, &str)]) -> (Output, std::time::Duration) {
    use std::time::{Duration, Instant};
    let start = Instant::now();
    let mut child = Command::new(env!("CARGO_BIN_EXE_lobe"))
        .args(args)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("lobe runs");
    let mut pending = signals.to_vec();
    while child.try_wait().unwrap().is_none() {
        if start.elapsed() > limit {
            child.kill().unwrap();
            break;
        }
        if let Some(&(at, signal)) = pending.first()
            && start.elapsed() >= Duration::from_secs_f64(at)
        {
            Command::new("kill").args([signal, &child.id().to_string()]).status().unwrap();
            pending.remove(0);
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    let elapsed = start.elapsed();
    (child.wait_with_output().unwrap(), elapsed)
}

/// An output that cannot be written is refused before the render: with a hundred million
/// samples a pixel asked for, lobe still answers within a second (the check used to be able
/// to wait for the render; moved after it, this test runs into its time limit).
#[test]
fn a_bad_output_is_refused_before_a_long_render() {
    let dir = scratch("bad-output");
    std::fs::write(dir.join("s.toml"), SCENE).unwrap();
    let scene = dir.join("s.toml");
    let bad = dir.join("missing").join("out.exr");
    let args = ["render", scene.to_str().unwrap(), "-o", bad.to_str().unwrap(), "--spp", "100000000"];
    let (o, elapsed) = lobe_within(&args, std::time::Duration::from_secs(20), &[]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(stderr(&o).contains("does not exist"), "{}", stderr(&o));
    assert!(elapsed.as_secs_f64() < 1.0, "took {elapsed:?}");
}

/// `--time-limit` stops a render that would take hours at a sample boundary near the limit,
/// writes what it has (its `spp` attribute says how much) and exits 1 saying so.
#[test]
fn the_time_limit_stops_the_render_and_keeps_what_it_did() {
    let dir = scratch("time-limit");
    std::fs::write(dir.join("s.toml"), SCENE).unwrap();
    let (scene, out) = (dir.join("s.toml"), dir.join("out.exr"));
    let args =
        ["render", scene.to_str().unwrap(), "-o", out.to_str().unwrap(), "--spp", "100000000", "--time-limit", "1"];
    let (o, elapsed) = lobe_within(&args, std::time::Duration::from_secs(30), &[]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(stderr(&o).contains("the time limit stopped the render at"), "{}", stderr(&o));
    assert!(elapsed.as_secs_f64() < 10.0, "took {elapsed:?}");
    let image = lobe::output::read_image(&out).unwrap();
    assert!(image.spp.is_some_and(|n| n > 0 && n < 100_000_000), "{:?}", image.spp);
}

/// The first Ctrl-C finishes the samples under way and writes them; a second one exits at
/// once, with code 130 and no file (not even a temporary one).
#[test]
fn a_second_interrupt_exits_at_once_without_writing() {
    let dir = scratch("interrupt");
    std::fs::write(dir.join("s.toml"), SCENE).unwrap();
    let (scene, out) = (dir.join("s.toml"), dir.join("out.exr"));
    // Wide enough that a pass of samples takes longer than the signals' spacing.
    let args = [
        "render",
        scene.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
        "--spp",
        "100000000",
        "-D",
        "film.width=1024",
        "-D",
        "film.height=1024",
    ];
    // 0.3 s apart: within 50 ms a second signal is taken as the first one delivered twice.
    let (o, _) = lobe_within(&args, std::time::Duration::from_secs(30), &[(1.5, "-INT"), (1.8, "-INT")]);
    assert_eq!(o.status.code(), Some(130), "{}", stderr(&o));
    assert!(stderr(&o).contains("interrupted again"), "{}", stderr(&o));
    let left: Vec<_> = std::fs::read_dir(&dir).unwrap().map(|e| e.unwrap().file_name()).collect();
    assert_eq!(left, ["s.toml"], "no image, no temporary file");
}
