//! The web bundles: each a build of the `web` crate with one feature set, run through
//! wasm-bindgen into `www/pkg/`.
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
    /// Bytes of the `.wasm`.
    pub raw_bytes: u64,
    /// Bytes of the `.wasm` after gzip -9, what a server would send.
    pub gzip_bytes: u64,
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
        wasm_bindgen_cli_support::Bindgen::new()
            .input_path(&input)
            .web(true)?
            .typescript(false)
            // The library defaults to omitting it; the pages rely on it to find their .wasm.
            .omit_default_module_path(false)
            .out_name(name)
            .generate(&out_dir)
            .with_context(|| format!("wasm-bindgen on {name}"))?;
        let output = out_dir.join(format!("{name}_bg.wasm"));
        let bytes =
            std::fs::read(&output).with_context(|| format!("reading {}", output.display()))?;
        sizes.push(BundleSize {
            name,
            raw_bytes: bytes.len() as u64,
            gzip_bytes: gzip_len(&bytes)?,
        });
    }
    eprintln!("xtask: web bundles in {}:", out_dir.display());
    for size in &sizes {
        eprintln!(
            "  {:<14} {:>9} bytes raw, {:>9} bytes gzip",
            size.name, size.raw_bytes, size.gzip_bytes
        );
    }
    let json: Vec<String> = sizes
        .iter()
        .map(|s| {
            format!(
                "  {{\"bundle\": \"{}\", \"raw_bytes\": {}, \"gzip_bytes\": {}}}",
                s.name, s.raw_bytes, s.gzip_bytes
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

fn gzip_len(bytes: &[u8]) -> anyhow::Result<u64> {
    let mut encoder = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::best());
    encoder.write_all(bytes)?;
    Ok(encoder.finish()?.len() as u64)
}
