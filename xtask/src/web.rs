//! The web bundles: each a build of the `web` crate with one feature set, run through
//! wasm-bindgen into `www/pkg/` under a name made from its content (`operator-<hash>.js` and
//! `operator-<hash>_bg.wasm`), with a loader under the plain name (`operator.js`) for the pages.
//!
//! wasm-opt is not run: Debian's Binaryen 108 mis-writes the table export of wasm-bindgen's
//! output (browsers refuse the module), and wasm-bindgen cannot read Binaryen's output of rustc's.

use std::io::Write as _;
use std::path::Path;

use anyhow::Context as _;

use crate::toolchain::Toolchain;

/// Which cargo profile to build the bundles with.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Profile {
    /// Fast to build, large and slow.
    Dev,
    /// `web-release`: small and fast, what a show runs.
    Release,
}

/// A bundle: its file name in `www/pkg` and the features it is built with.
pub const BUNDLES: [(&str, &str); 4] = [
    ("stage_webgpu", "stage-webgpu"),
    ("stage_webgl", "stage-webgl"),
    ("operator", "operator"),
    ("camera", "camera"),
];

/// Gzipped size budgets of the release bundles, bytes: what a projector PC or a tablet loads
/// cold. A release build over budget fails (`cargo xtask web`, and so `cargo xtask test`).
pub const GZIP_BUDGETS: [(&str, u64); 4] = [
    ("stage_webgpu", 400_000),
    ("stage_webgl", 1_300_000),
    ("operator", 2_000_000),
    // The link and the checks only; BlazePose is @mediapipe/pose's (about 10 MB, cached).
    ("camera", 150_000),
];

/// The size of one built bundle.
#[derive(Clone, Debug)]
pub struct BundleSize {
    /// The bundle's name.
    pub name: &'static str,
    /// Its `.wasm` in `www/pkg`, named after its content.
    pub wasm_file: String,
    /// Bytes of the `.wasm`.
    pub raw_bytes: u64,
    /// Bytes of the `.wasm` after gzip -9, what a server would send.
    pub gzip_bytes: u64,
    /// Bytes of its `.br` (release builds), what the bridge sends a browser that takes brotli.
    pub brotli_bytes: Option<u64>,
}

/// Builds every bundle into `www/pkg` and reports their sizes.
pub fn build_all(
    root: &Path,
    wasm: &Toolchain,
    profile: Profile,
) -> anyhow::Result<Vec<BundleSize>> {
    let (profile_name, profile_dir) = match profile {
        Profile::Dev => ("dev", "debug"),
        Profile::Release => ("web-release", "web-release"),
    };
    // The camera page serves BlazePose from www/node_modules.
    crate::npm::ensure_packages(root)?;
    let out_dir = root.join("www").join("pkg");
    let staging = root.join("target").join("wasm-bundles");
    std::fs::create_dir_all(&out_dir)?;
    std::fs::create_dir_all(&staging)?;
    let mut sizes = Vec::new();
    for (name, features) in BUNDLES {
        let mut cargo = wasm.cargo("build");
        cargo.current_dir(root).args([
            "--package",
            "web",
            "--lib",
            "--features",
            features,
            "--profile",
            profile_name,
        ]);
        crate::run_command(&mut cargo)?;
        let built = root
            .join("target/wasm32-unknown-unknown")
            .join(profile_dir)
            .join("web.wasm");
        // Each feature set overwrites web.wasm: copy it out before the next build.
        let input = staging.join(format!("{name}.wasm"));
        std::fs::copy(&built, &input)
            .with_context(|| format!("copying {} to {}", built.display(), input.display()))?;
        // The bundle goes out under a name made from its content, so browsers may keep it for
        // good (`bridge::files`); `{name}.js`, which the pages import, is a two-line loader of
        // it, revalidated on every load.
        let hashed = format!("{name}-{:016x}", content_hash(&std::fs::read(&input)?));
        remove_old_builds(&out_dir, name, &hashed)?;
        wasm_bindgen_cli_support::Bindgen::new()
            .input_path(&input)
            .web(true)?
            .typescript(false)
            // The library defaults to omitting it; the pages rely on it to find their .wasm.
            .omit_default_module_path(false)
            .out_name(&hashed)
            .generate(&out_dir)
            .with_context(|| format!("wasm-bindgen on {name}"))?;
        write_if_changed(
            &out_dir.join(format!("{name}.js")),
            &format!(
                "// Written by `cargo xtask web`: the {name} bundle under its content's name.\n\
                 export * from './{hashed}.js';\n\
                 export {{ default }} from './{hashed}.js';\n"
            ),
        )?;
        let output = out_dir.join(format!("{hashed}_bg.wasm"));
        let bytes =
            std::fs::read(&output).with_context(|| format!("reading {}", output.display()))?;
        sizes.push(BundleSize {
            name,
            wasm_file: format!("{hashed}_bg.wasm"),
            raw_bytes: bytes.len() as u64,
            gzip_bytes: gzip_len(&bytes)?,
            brotli_bytes: None,
        });
    }
    // Served precompressed (`bridge::files`): a release build writes `.br` and `.gz` beside
    // every file of the folder; any other build removes them, so no stale variant is served.
    let compressed = precompress(&out_dir, profile == Profile::Release)?;
    for size in &mut sizes {
        size.brotli_bytes = compressed
            .iter()
            .find(|(file, _)| *file == size.wasm_file)
            .map(|(_, bytes)| *bytes);
    }
    eprintln!("xtask: web bundles in {}:", out_dir.display());
    for size in &sizes {
        eprintln!(
            "  {:<14} {:>9} bytes raw, {:>9} bytes gzip, {:>9} bytes brotli",
            size.name,
            size.raw_bytes,
            size.gzip_bytes,
            size.brotli_bytes.map_or("-".to_owned(), |b| b.to_string())
        );
    }
    let json: Vec<String> = sizes
        .iter()
        .map(|s| {
            format!(
                "  {{\"bundle\": \"{}\", \"raw_bytes\": {}, \"gzip_bytes\": {}, \"brotli_bytes\": {}}}",
                s.name,
                s.raw_bytes,
                s.gzip_bytes,
                s.brotli_bytes.map_or("null".to_owned(), |b| b.to_string())
            )
        })
        .collect();
    std::fs::write(
        out_dir.join("sizes.json"),
        format!("[\n{}\n]\n", json.join(",\n")),
    )?;
    if profile == Profile::Release {
        for size in &sizes {
            let Some((_, budget)) = GZIP_BUDGETS.iter().find(|(name, _)| *name == size.name) else {
                continue;
            };
            anyhow::ensure!(
                size.gzip_bytes <= *budget,
                "{} is {} bytes gzipped, over its budget of {budget}",
                size.name,
                size.gzip_bytes
            );
        }
        eprintln!("xtask: every bundle is within its size budget");
    }
    Ok(sizes)
}

/// The file in `www/pkg` that says which bytes the `.br` and `.gz` beside each file were made
/// from (a hash per file), so a build that changed nothing compresses nothing (brotli's best
/// takes minutes on a bundle; the show starts with `cargo xtask web`).
const PRECOMPRESSED: &str = "precompressed.txt";

/// Writes (`write`) or removes the `.br` and `.gz` of every `.js` and `.wasm` in `dir`; the
/// brotli size of each.
fn precompress(dir: &Path, write: bool) -> anyhow::Result<Vec<(String, u64)>> {
    use std::hash::{Hash as _, Hasher as _};
    let record = dir.join(PRECOMPRESSED);
    let before = std::fs::read_to_string(&record).unwrap_or_default();
    let mut after = String::new();
    let mut sizes = Vec::new();
    for entry in std::fs::read_dir(dir)? {
        let path = entry?.path();
        let name = path
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        if name.ends_with(".br") || name.ends_with(".gz") {
            if !write || !path.with_extension("").is_file() {
                std::fs::remove_file(&path)?;
            }
            continue;
        }
        if !write || !(name.ends_with(".js") || name.ends_with(".wasm")) {
            continue;
        }
        let bytes = std::fs::read(&path)?;
        let mut hasher = std::hash::DefaultHasher::new();
        bytes.hash(&mut hasher);
        let line = format!("{name} {:016x}", hasher.finish());
        let (br, gz) = (
            dir.join(format!("{name}.br")),
            dir.join(format!("{name}.gz")),
        );
        let current = before.lines().any(|l| l == line) && br.is_file() && gz.is_file();
        if !current {
            let mut gzip = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::best());
            gzip.write_all(&bytes)?;
            std::fs::write(&gz, gzip.finish()?)?;
            let mut brotli = Vec::new();
            let params = brotli::enc::BrotliEncoderParams {
                quality: 11,
                lgwin: 24,
                ..Default::default()
            };
            brotli::BrotliCompress(&mut bytes.as_slice(), &mut brotli, &params)?;
            std::fs::write(&br, &brotli)?;
        }
        sizes.push((name, std::fs::metadata(&br)?.len()));
        after.push_str(&line);
        after.push('\n');
    }
    if write {
        std::fs::write(&record, after)?;
    } else if record.is_file() {
        std::fs::remove_file(&record)?;
    }
    Ok(sizes)
}

/// A hash of `bytes` for a file name: the same bytes, the same name (with this toolchain).
fn content_hash(bytes: &[u8]) -> u64 {
    use std::hash::{Hash as _, Hasher as _};
    let mut hasher = std::hash::DefaultHasher::new();
    bytes.hash(&mut hasher);
    hasher.finish()
}

/// Removes `name`'s bundles of other builds from `dir` (their `.br` and `.gz` go with them in
/// [`precompress`]), and the unhashed files of the layout before hashed names.
fn remove_old_builds(dir: &Path, name: &str, keep: &str) -> anyhow::Result<()> {
    let prefix = format!("{name}-");
    for entry in std::fs::read_dir(dir)? {
        let path = entry?.path();
        let file = path
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        let Some(stem) = file
            .strip_suffix("_bg.wasm")
            .or_else(|| file.strip_suffix(".js"))
        else {
            continue;
        };
        let other_build = stem.strip_prefix(&prefix).is_some_and(|hash| {
            stem != keep && hash.len() == 16 && hash.bytes().all(|b| b.is_ascii_hexdigit())
        });
        if other_build || file == format!("{name}_bg.wasm") {
            std::fs::remove_file(&path)?;
        }
    }
    Ok(())
}

/// Writes `text` to `path` unless it already holds it (so its modification time, and with it
/// the file's `ETag`, changes only with its content).
fn write_if_changed(path: &Path, text: &str) -> anyhow::Result<()> {
    if std::fs::read_to_string(path).is_ok_and(|old| old == text) {
        return Ok(());
    }
    std::fs::write(path, text).with_context(|| format!("writing {}", path.display()))
}

fn gzip_len(bytes: &[u8]) -> anyhow::Result<u64> {
    let mut encoder = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::best());
    encoder.write_all(bytes)?;
    Ok(encoder.finish()?.len() as u64)
}
