//! Writing files so that a reader never sees half of one.

use crate::image::Image;
use anyhow::{Context, Result, bail};
use std::path::{Path, PathBuf};

/// The temporary file `write_atomically` is writing, if any, for `remove_partial`.
static IN_FLIGHT: std::sync::Mutex<Option<PathBuf>> = std::sync::Mutex::new(None);

/// Calls `write` with a temporary path beside `path`, then renames it into place. On any
/// error the temporary file is removed and `path` is left as it was.
pub fn write_atomically(path: &Path, write: impl FnOnce(&Path) -> Result<()>) -> Result<()> {
    let tmp = temporary_path(path);
    set_in_flight(Some(tmp.clone()));
    let result = write(&tmp).and_then(|()| {
        std::fs::rename(&tmp, path).with_context(|| format!("cannot move {} into place", path.display()))
    });
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    set_in_flight(None);
    result
}

fn set_in_flight(tmp: Option<PathBuf>) {
    if let Ok(mut in_flight) = IN_FLIGHT.lock() {
        *in_flight = tmp;
    }
}

/// Removes the temporary file being written, if any: for a process about to exit mid-write
/// (a second Ctrl-C), so that it leaves no half-written file behind.
pub fn remove_partial() {
    if let Ok(in_flight) = IN_FLIGHT.lock()
        && let Some(tmp) = in_flight.as_ref()
    {
        let _ = std::fs::remove_file(tmp);
    }
}

fn temporary_path(path: &Path) -> PathBuf {
    let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    path.with_file_name(format!(".{name}.{}.partial", std::process::id()))
}

/// Which extra layers an EXR carries beside the RGB image.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Layers {
    pub variance: bool,
    pub albedo: bool,
    pub normal: bool,
    pub depth: bool,
}

/// The header attribute of a part: `samples A..B fingerprint F`, the sample indices it holds
/// and the scene's fingerprint (`Scene::fingerprint`). One attribute, in the image's map where
/// `spp` is in the layer's: exr keeps each in a HashMap and writes it in its random order, so
/// with two in one map the same image made different files.
const PART: &str = "lobe.part";
/// The channels of the film's exact sums: one per sum (`lobe.sum.R`, `lobe.sum2.R` for radiance
/// and its square; `lobe.sum.albedo.R`, `lobe.sum.normal.X`, `lobe.sum.depth.Z` with AOVs:
/// `RADIANCE_SUMS`, `AOV_SUMS`), each an i128 in four UINT channels `.w0` (low) to `.w3`, as
/// EXR has no wider integer.
const SUM_PREFIX: &str = "lobe.sum";

/// What makes an EXR a part that `lobe merge` and `--resume` can take: the film's exact sums
/// and the fingerprint of the scene they are of.
pub struct Part {
    pub film: crate::film::Film,
    pub fingerprint: String,
    /// The optional layers the EXR has, for a merge to write the same.
    pub layers: Layers,
}

/// A sum's place in a pixel's record.
type Field<T> = fn(&mut T) -> &mut crate::film::ExactSum;

/// The radiance sums' channels (after `SUM_PREFIX`) and where each sum lives: the one list
/// the writer and `read_part` both go by.
const RADIANCE_SUMS: [(&str, Field<crate::film::PixelSums>); 6] = [
    (".R", |p| &mut p.radiance[0]),
    ("2.R", |p| &mut p.radiance2[0]),
    (".G", |p| &mut p.radiance[1]),
    ("2.G", |p| &mut p.radiance2[1]),
    (".B", |p| &mut p.radiance[2]),
    ("2.B", |p| &mut p.radiance2[2]),
];
/// The same for the AOVs' sums, written when the film has them.
const AOV_SUMS: [(&str, Field<crate::film::AovSums>); 7] = [
    (".albedo.R", |p| &mut p.albedo[0]),
    (".normal.X", |p| &mut p.normal[0]),
    (".albedo.G", |p| &mut p.albedo[1]),
    (".normal.Y", |p| &mut p.normal[1]),
    (".albedo.B", |p| &mut p.albedo[2]),
    (".normal.Z", |p| &mut p.normal[2]),
    (".depth.Z", |p| &mut p.depth),
];

/// The sums of `film` by channel name, in a fixed order.
fn sum_channels(film: &crate::film::Film) -> Vec<(String, Vec<crate::film::ExactSum>)> {
    fn of<T: Copy>(pixels: &[T], (name, field): &(&str, Field<T>)) -> (String, Vec<crate::film::ExactSum>) {
        (format!("{SUM_PREFIX}{name}"), pixels.iter().map(|p| *field(&mut { *p })).collect())
    }
    let mut out: Vec<_> = RADIANCE_SUMS.iter().map(|f| of(film.sums(), f)).collect();
    if film.has_aovs() {
        out.extend(AOV_SUMS.iter().map(|f| of(film.aov_sums(), f)));
    }
    out
}

/// Writes the film as a float32 linear-RGB EXR (channels R, G, B) with the chosen layers as
/// `variance.{R,G,B}`, `albedo.{R,G,B}`, `normal.{X,Y,Z}`, `depth.Z`, and the sample count in
/// the header attribute `spp`. With a `fingerprint`, it is also a part (`read_part`): the
/// film's exact sums, the sample range and the fingerprint. Written atomically.
pub fn write_exr(path: &Path, film: &crate::film::Film, layers: Layers, fingerprint: Option<&str>) -> Result<()> {
    use exr::prelude::*;
    let rgb = |name: [&str; 3], v: Vec<glam::Vec3>| -> [AnyChannel<FlatSamples>; 3] {
        [0, 1, 2].map(|c| AnyChannel::new(name[c], FlatSamples::F32(v.iter().map(|p| p[c]).collect())))
    };
    if (layers.albedo || layers.normal || layers.depth) && !film.has_aovs() {
        bail!("{}: AOV layers asked of a render that kept none (render::Options::aovs)", path.display());
    }
    let mut channels: Vec<AnyChannel<FlatSamples>> = rgb(["R", "G", "B"], film.mean()).into();
    if layers.variance {
        channels.extend(rgb(["variance.R", "variance.G", "variance.B"], film.variance()));
    }
    if layers.albedo {
        channels.extend(rgb(["albedo.R", "albedo.G", "albedo.B"], film.albedo()));
    }
    if layers.normal {
        channels.extend(rgb(["normal.X", "normal.Y", "normal.Z"], film.normal()));
    }
    if layers.depth {
        channels.push(AnyChannel::new("depth.Z", FlatSamples::F32(film.depth())));
    }
    let mut attributes = LayerAttributes::named("lobe");
    attributes.other.insert(Text::from("spp"), AttributeValue::I32(film.spp as i32));
    if fingerprint.is_some() {
        for (name, sums) in sum_channels(film) {
            for w in 0..4 {
                let words = sums.iter().map(|s| (s.0 as u128 >> (32 * w)) as u32).collect();
                channels.push(AnyChannel::new(format!("{name}.w{w}").as_str(), FlatSamples::U32(words)));
            }
        }
    }
    let size = (film.width as usize, film.height as usize);
    // Blocks in increasing order: with the writer's default (unspecified), they are stored in
    // the order its threads finish compressing them, and the same image made different files.
    let encoding = Encoding { line_order: LineOrder::Increasing, ..Encoding::FAST_LOSSLESS };
    let layer = Layer::new(size, attributes, encoding, AnyChannels::sort(SmallVec::from_vec(channels)));
    let mut image = Image::from_layer(layer);
    if let Some(fingerprint) = fingerprint {
        let range = film.samples();
        let part = format!("samples {}..{} fingerprint {fingerprint}", range.start, range.end);
        image.attributes.other.insert(Text::from(PART), AttributeValue::Text(Text::from(part.as_str())));
    }
    write_atomically(path, |tmp| image.write().to_file(tmp).with_context(|| format!("cannot write {}", path.display())))
}

/// An EXR's first layer, every channel and attribute, from its bytes: what `decode_image` and
/// `read_part` read.
fn read_exr(
    bytes: &[u8],
) -> std::result::Result<exr::image::Image<exr::image::Layer<exr::image::AnyChannels<exr::image::FlatSamples>>>, String>
{
    use exr::prelude::*;
    read()
        .no_deep_data()
        .largest_resolution_level()
        .all_channels()
        .first_valid_layer()
        .all_attributes()
        .from_buffered(std::io::Cursor::new(bytes))
        .map_err(|e| e.to_string())
}

/// Reads a part that `write_exr` wrote with a fingerprint: a clear error for any other EXR.
pub fn read_part(path: &Path) -> anyhow::Result<Part> {
    use crate::film::{AovSums, ExactSum, Film, PixelSums};
    use exr::prelude::*;
    let what = |e: String| anyhow::anyhow!("{}: {e}", path.display());
    let bytes = std::fs::read(path).map_err(|e| what(format!("not a readable EXR ({e})")))?;
    let image = read_exr(&bytes).map_err(|e| what(format!("not a readable EXR ({e})")))?;
    let layer = &image.layer_data;
    let not_a_part =
        "expected an EXR that `lobe render` or `lobe merge` wrote (with its exact sums and the lobe.part attribute)";
    let key = Text::from(PART);
    let part = match layer.attributes.other.get(&key).or_else(|| image.attributes.other.get(&key)) {
        Some(AttributeValue::Text(t)) => t.to_string(),
        _ => return Err(what(format!("no {PART} attribute: {not_a_part}"))),
    };
    let parsed = part.strip_prefix("samples ").and_then(|rest| {
        let (range, fingerprint) = rest.split_once(" fingerprint ")?;
        Some((crate::film::parse_samples(range).ok()?, fingerprint.to_string()))
    });
    let (range, fingerprint) =
        parsed.ok_or_else(|| what(format!("{PART} = {part:?}: expected \"samples A..B fingerprint F\" with A < B")))?;
    let (width, height) = (layer.size.width(), layer.size.height());
    let n = width * height;
    let find = |name: &str| -> anyhow::Result<Vec<ExactSum>> {
        let mut value = vec![0u128; n];
        for w in 0..4 {
            let channel = format!("{name}.w{w}");
            let c = layer
                .channel_data
                .list
                .iter()
                .find(|c| c.name.to_string() == channel)
                .ok_or_else(|| what(format!("no channel {channel}: {not_a_part}")))?;
            let FlatSamples::U32(words) = &c.sample_data else {
                return Err(what(format!("channel {channel} is not UINT: {not_a_part}")));
            };
            for (v, &word) in value.iter_mut().zip(words) {
                *v |= (word as u128) << (32 * w);
            }
        }
        Ok(value.into_iter().map(|v| ExactSum(v as i128)).collect())
    };
    // Each listed sum into its field of every pixel's record.
    fn fill<T>(
        pixels: &mut [T],
        list: &[(&str, Field<T>)],
        find: &dyn Fn(&str) -> anyhow::Result<Vec<ExactSum>>,
    ) -> anyhow::Result<()> {
        for (name, field) in list {
            for (p, v) in pixels.iter_mut().zip(find(&format!("{SUM_PREFIX}{name}"))?) {
                *field(p) = v;
            }
        }
        Ok(())
    }
    let has = |name: &str| layer.channel_data.list.iter().any(|c| c.name.to_string() == name);
    let mut sums = vec![PixelSums::default(); n];
    fill(&mut sums, &RADIANCE_SUMS, &find)?;
    let has_aovs = has(&format!("{SUM_PREFIX}{}.w0", AOV_SUMS[0].0));
    let mut aovs = vec![AovSums::default(); if has_aovs { n } else { 0 }];
    if has_aovs {
        fill(&mut aovs, &AOV_SUMS, &find)?;
    }
    let film = Film::from_sums(width as u32, height as u32, range, sums, aovs);
    let layers = self::Layers {
        variance: has("variance.R"),
        albedo: has("albedo.R"),
        normal: has("normal.X"),
        depth: has("depth.Z"),
    };
    Ok(Part { film, fingerprint, layers })
}

/// A lat-long environment map from the bytes of the EXR at `path`, scaled by `scale`.
pub fn read_environment(path: &Path, bytes: &[u8], scale: glam::Vec3) -> Result<crate::lights::Environment> {
    let crate::image::Image { width: w, height: h, rgb: texels, .. } = decode_image(path, bytes)?;
    if let Some(i) = texels.iter().position(|t| !t.is_finite() || t.min_element() < 0.0) {
        anyhow::bail!(
            "{}: texel ({}, {}) = {}: expected finite radiance >= 0",
            path.display(),
            i % w,
            i / w,
            texels[i]
        );
    }
    Ok(crate::lights::Environment::map(w, h, texels, scale))
}

/// An 8-bit sRGB preview: each value times 2^exposure, clamped, sRGB-encoded.
pub fn write_png(path: &Path, image: &Image, exposure: f32) -> Result<()> {
    let gain = exposure.exp2();
    let encode = |v: f32| {
        let v = (v * gain).clamp(0.0, 1.0);
        let s = if v <= 0.003_130_8 { 12.92 * v } else { 1.055 * v.powf(1.0 / 2.4) - 0.055 };
        (s * 255.0 + 0.5) as u8
    };
    let bytes: Vec<u8> = image.rgb.iter().flat_map(|p| [encode(p.x), encode(p.y), encode(p.z)]).collect();
    write_atomically(path, |tmp| {
        let (width, height) = (image.width as u32, image.height as u32);
        ::image::save_buffer_with_format(
            tmp,
            &bytes,
            width,
            height,
            ::image::ColorType::Rgb8,
            ::image::ImageFormat::Png,
        )
        .with_context(|| format!("cannot write {}", path.display()))
    })
}

/// Fails unless a file can be created at `path`: checked before a render starts, so that
/// hours of work are not lost to a typo.
pub fn check_writable(path: &Path) -> Result<()> {
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    if !dir.is_dir() {
        anyhow::bail!("cannot write {}: the directory {} does not exist", path.display(), dir.display());
    }
    if path.is_dir() {
        anyhow::bail!("cannot write {}: it is a directory; expected a file name", path.display());
    }
    let probe = temporary_path(path);
    std::fs::File::create(&probe)
        .with_context(|| format!("cannot write {}: {} is not writable", path.display(), dir.display()))?;
    let _ = std::fs::remove_file(&probe);
    Ok(())
}

/// Fails unless the name `path` gives after `flag` ends in `.{ext}` (any case): the format
/// written there, which an image viewer would otherwise misread.
pub fn check_extension(flag: &str, path: &Path, ext: &str) -> Result<()> {
    if path.extension().is_some_and(|e| e.eq_ignore_ascii_case(ext)) {
        return Ok(());
    }
    anyhow::bail!("{flag} {}: expected a file name ending in .{ext}, the format written there", path.display())
}

/// Reads an EXR's first layer: channels R, G, B (required), `variance.{R,G,B}` and the `spp`
/// attribute when present. The one EXR reader: images, references and environment maps.
pub fn read_image(path: &Path) -> Result<Image> {
    let bytes = std::fs::read(path).map_err(|e| anyhow::anyhow!("{}: not a readable RGB EXR ({e})", path.display()))?;
    decode_image(path, &bytes)
}

/// `read_image` of bytes already read from `path` (which names the errors).
pub fn decode_image(path: &Path, bytes: &[u8]) -> Result<Image> {
    use exr::prelude::*;
    let image = read_exr(bytes).map_err(|e| anyhow::anyhow!("{}: not a readable RGB EXR ({e})", path.display()))?;
    let layer = &image.layer_data;
    let (width, height) = (layer.size.width(), layer.size.height());
    let channel = |name: &str| -> Option<Vec<f32>> {
        layer
            .channel_data
            .list
            .iter()
            .find(|c| c.name.to_string() == name)
            .map(|c| c.sample_data.values_as_f32().collect())
    };
    let rgb_of = |prefix: &str| -> Option<Vec<glam::Vec3>> {
        let [r, g, b] = ["R", "G", "B"].map(|c| channel(&format!("{prefix}{c}")));
        let (r, g, b) = (r?, g?, b?);
        Some((0..r.len()).map(|i| glam::Vec3::new(r[i], g[i], b[i])).collect())
    };
    let rgb = rgb_of("")
        .ok_or_else(|| anyhow::anyhow!("{}: not a readable RGB EXR (no R, G, B channels)", path.display()))?;
    let spp = match layer.attributes.other.get(&Text::from("spp")) {
        Some(AttributeValue::I32(n)) if *n > 0 => Some(*n as u32),
        _ => None,
    };
    Ok(crate::image::Image { width, height, rgb, variance: rgb_of("variance."), spp })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A directory where a file is to go is refused before the render, not at its end.
    #[test]
    fn a_directory_is_not_a_writable_file() {
        let dir = std::env::temp_dir().join(format!("lobe-output-test-{}.exr", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let e = check_writable(&dir).unwrap_err().to_string();
        std::fs::remove_dir(&dir).unwrap();
        assert!(e.contains("it is a directory; expected a file name"), "{e}");
        assert!(check_writable(&dir).is_ok());
    }
}
