//! OBJ (and its MTL): any bytes as `mesh.obj` referenced from a scene, never a panic.
#![no_main]
use libfuzzer_sys::fuzz_target;

const SCENE: &str = "[camera]\nposition = [0.0, 0.0, 5.0]\nlook_at = [0.0, 0.0, 0.0]\nfov_y = 30.0\n[film]\nwidth = 4\nheight = 4\n[[shapes]]\ntype = \"mesh\"\nfile = \"mesh.obj\"\n";

fuzz_target!(|data: &[u8]| {
    let dir = std::env::temp_dir().join(format!("lobe-fuzz-obj-{}", std::process::id()));
    let _ = std::fs::create_dir_all(&dir);
    // The first half is the OBJ, the second its MTL.
    let (obj, mtl) = data.split_at(data.len() / 2);
    let _ = std::fs::write(dir.join("mesh.obj"), [b"mtllib mesh.mtl\n", obj].concat());
    let _ = std::fs::write(dir.join("mesh.mtl"), mtl);
    let _ = lobe::scene::Scene::parse(SCENE, &dir.join("scene.toml"), &lobe::scene::Overrides::default());
});
