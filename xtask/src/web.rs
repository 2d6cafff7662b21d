//! The web bundles: each a build of the `web` crate with one feature set, run through
//! wasm-bindgen into `www/pkg/` under a name made from its content (`operator-<hash>.js` and
//! `operator-<hash>_bg.wasm`), with a loader under the plain name (`operator.js`) for the pages.
//!
//! Release builds then go through Binaryen's `wasm-opt` (the npm package, pinned in
//! `xtask/tools`: Debian's Binaryen 108 mis-writes the table export of wasm-bindgen's output),
//! and the bundles for browsers that have wasm SIMD are built with it: egui's glyph rasterizer
//! (vello_cpu, on fearless_simd) emulates every vector lane by lane without it, a third of the
//! dashboard's code.

use std::io::Write as _;
use std::path::Path;
use std::process::Command;

use anyhow::Context as _;

use crate::toolchain::Toolchain;

/// Which cargo profile to build the bundles with.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Profile {
    /// Fast to build, large and slow.
    Dev,
    /// `web-release`, then wasm-opt: small and fast, what a show runs.
    Release,
    /// `web-release`, served before wasm-opt has run where it has not yet (the first show on a
    /// machine: `cargo xtask show` runs wasm-opt once the show serves, a build with
    /// [`Profile::Release`] that then has only wasm-opt left to do). A bundle whose optimized
    /// build is there already is that one.
    ReleaseOptimizedLater,
}

/// A bundle: its file name in `www/pkg`, the features it is built with, and what a release
/// build of it may weigh (over budget fails `cargo xtask web`, and so `cargo xtask test`).
#[derive(Clone, Copy, Debug)]
pub struct Bundle {
    /// Its name in `www/pkg` (`{name}.js`, the loader the pages import).
    pub name: &'static str,
    /// The `web` crate's features.
    pub features: &'static str,
    /// Built with wasm SIMD (`+simd128`, in every browser since 2023: Chrome 91, Firefox 89,
    /// Safari 16.4); each page loads a bundle without it where the browser lacks it.
    pub simd: bool,
    /// Run through wasm-opt in a release build (minutes for a large bundle without SIMD).
    pub optimize: bool,
    /// Most bytes of the `.wasm` after gzip -9.
    pub gzip_budget: u64,
    /// Most bytes of its `.br`, as served.
    pub brotli_budget: Option<u64>,
    /// Most bytes of the `.wasm` itself (what the browser compiles).
    pub raw_budget: Option<u64>,
    /// What a show needs it for, said while it is built (`cargo xtask show`).
    pub purpose: &'static str,
    /// Built by `cargo xtask show` before the show starts; the others by `cargo xtask web`,
    /// `test` and `dist`.
    pub for_the_show: bool,
}

/// Which bundles to build.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Set {
    /// Every bundle (`cargo xtask web`, `test`, `dist`).
    All,
    /// Those a show on this machine needs before it starts (`cargo xtask show`): not the
    /// builds for browsers without wasm SIMD, which `cargo xtask web` and the show PC package
    /// have.
    Show,
}

/// Every bundle the pages load, in the order they are built: those of the show first, then
/// the compatibility builds (which share their own dependencies' build, without SIMD).
pub const BUNDLES: [Bundle; 6] = [
    // Both backends in one bundle, the page choosing at run time (www/stage.js): one build of
    // wgpu and of everything under it for the first show, not two (a WebGPU-only and a WebGL2-only
    // bundle shared no build: different wgpu features, and the WebGL2 one without SIMD). A GPU
    // projector downloads the GL backend too (about 0.6 MB more with brotli, once: the bundle is
    // named after its content and kept for good). WebGPU alone was 400 kB until two languages:
    // Fluent costs every bundle about 130 kB raw, 57 kB gzip (session 22).
    Bundle {
        name: "stage",
        features: "stage-webgpu,stage-webgl",
        simd: true,
        optimize: true,
        gzip_budget: 1_300_000,
        brotli_budget: None,
        raw_budget: Some(3_200_000),
        purpose: "the stage (WebGPU, or WebGL2 where WebGPU is missing or only in software)",
        for_the_show: true,
    },
    // The dashboard, on a tablet over the theatre's Wi-Fi. 1.0 MB until the cue list and the
    // look panels (13 kB with brotli); egui's own text stack (skrifa, harfrust, vello_cpu) is
    // most of it and not ours to cut. 1.05 MB until two languages: Fluent and both languages'
    // words cost 49 kB brotli (1 034 856 → 1 083 919, session 22). Back under 1.0 MB with its
    // font cut to the scripts a cast's names are written in (web/fonts: 1 092 407 → 998 925,
    // session 25). The Projection tab took it to 1 029 997; opt-level "z" for egui's crates
    // and its text stack (Cargo.toml's web-release profile) brought it to 996 461 (session 28).
    // The next lever: "z" for the whole bundle (58 kB more on the code section, measured in
    // session 25).
    Bundle {
        name: "operator",
        features: "operator",
        simd: true,
        optimize: true,
        gzip_budget: 1_450_000,
        brotli_budget: Some(1_000_000),
        raw_budget: None,
        purpose: "the dashboard",
        for_the_show: true,
    },
    // The link and the checks only; BlazePose is @mediapipe/pose's (about 10 MB, cached).
    // 150 kB until two languages (Fluent: 90 993 → 150 999 gzip, session 22). With SIMD like
    // the stage and the dashboard, so that it shares their dependencies' build.
    Bundle {
        name: "camera",
        features: "camera",
        simd: true,
        optimize: true,
        gzip_budget: 175_000,
        brotli_budget: None,
        raw_budget: None,
        purpose: "the camera page (webcams as a source)",
        for_the_show: true,
    },
    // The stage for a browser without wasm SIMD: WebGL2 only, as old a browser as it allows.
    Bundle {
        name: "stage_compat",
        features: "stage-webgl",
        simd: false,
        optimize: true,
        gzip_budget: 1_300_000,
        brotli_budget: None,
        raw_budget: None,
        purpose: "the stage for a browser without wasm SIMD",
        for_the_show: false,
    },
    // The dashboard for a browser without wasm SIMD (an iPad that stopped at iOS 15): not
    // optimized, as wasm-opt takes five minutes on it for 8 % less with brotli.
    Bundle {
        name: "operator_compat",
        features: "operator",
        simd: false,
        optimize: false,
        gzip_budget: 2_000_000,
        brotli_budget: None,
        raw_budget: None,
        purpose: "the dashboard for a browser without wasm SIMD (an iPad left on iOS 15)",
        for_the_show: false,
    },
    // The camera page for a browser without wasm SIMD (BlazePose has a build without it too).
    Bundle {
        name: "camera_compat",
        features: "camera",
        simd: false,
        optimize: true,
        gzip_budget: 175_000,
        brotli_budget: None,
        raw_budget: None,
        purpose: "the camera page for a browser without wasm SIMD",
        for_the_show: false,
    },
];

/// Bundles no page loads any more, whose files a checkout built before may still hold in
/// `www/pkg`: removed by every build (the two stage bundles became one in session 27).
const RETIRED_BUNDLES: [&str; 2] = ["stage_webgpu", "stage_webgl"];

/// What wasm-opt is asked for: the smallest code, with the features rustc's wasm32 target
/// uses (named, so that it introduces no others: a bundle for older browsers stays runnable).
const WASM_OPT_ARGS: [&str; 7] = [
    "-Oz",
    "--enable-bulk-memory",
    "--enable-mutable-globals",
    "--enable-nontrapping-float-to-int",
    "--enable-sign-ext",
    "--enable-reference-types",
    "--enable-multivalue",
];

/// Builds `bundle` with cargo and, unless its optimized files are in `out_dir` already, runs
/// wasm-bindgen on it.
/// `(wasm_opt, later)`: wasm-opt, and whether a bundle not yet optimized goes out without it.
fn make<'a>(
    root: &Path,
    wasm: &Toolchain,
    bundle: &Bundle,
    (profile_name, profile_dir): (&str, &str),
    staging: &Path,
    out_dir: &Path,
    wasm_opt: (Option<&'a WasmOpt>, bool),
) -> anyhow::Result<Made<'a>> {
    let name = bundle.name;
    // Each feature set's build overwrites the one `web.wasm` (cargo names a cdylib without a
    // hash), so cargo builds `web` again at every switch: 7 s a bundle with nothing changed.
    // What went into the copy kept in the staging folder is stamped beside it instead, and a
    // bundle whose inputs are those of its copy is not built again.
    let input = staging.join(format!("{name}.wasm"));
    let stamp_file = staging.join(format!("{name}.inputs"));
    let stamp = format!("{:016x}\n", input_stamp(root, wasm, bundle, profile_name)?);
    let unchanged =
        input.is_file() && std::fs::read_to_string(&stamp_file).is_ok_and(|s| s == stamp);
    if unchanged {
        eprintln!("xtask: {name}: its sources, settings and toolchain are those of its last build");
    } else {
        // Gone first, so that a failed build leaves no stamp of what it did not make.
        match std::fs::remove_file(&stamp_file) {
            Err(err) if err.kind() != std::io::ErrorKind::NotFound => return Err(err.into()),
            _ => {}
        }
        build_with_cargo(root, wasm, bundle, profile_name, profile_dir, &input)?;
        std::fs::write(&stamp_file, &stamp)?;
    }
    name_and_bindgen(bundle, &input, out_dir, staging, wasm_opt)
}

/// Builds `bundle`'s wasm with cargo and copies it to `input`.
fn build_with_cargo(
    root: &Path,
    wasm: &Toolchain,
    bundle: &Bundle,
    profile_name: &str,
    profile_dir: &str,
    input: &Path,
) -> anyhow::Result<()> {
    let mut cargo = wasm.cargo("build");
    cargo.current_dir(root).args([
        "--package",
        "web",
        "--lib",
        "--features",
        bundle.features,
        "--profile",
        profile_name,
    ]);
    // Cargo keeps both builds of each dependency, so switching costs a link, not a
    // build.
    if bundle.simd {
        cargo.env(
            "CARGO_TARGET_WASM32_UNKNOWN_UNKNOWN_RUSTFLAGS",
            "-Ctarget-feature=+simd128",
        );
    }
    crate::run_command(&mut cargo)?;
    let built = root
        .join("target/wasm32-unknown-unknown")
        .join(profile_dir)
        .join("web.wasm");
    // Each feature set overwrites web.wasm: copy it out before the next build.
    std::fs::copy(&built, input)
        .with_context(|| format!("copying {} to {}", built.display(), input.display()))
        .map(|_| ())
}

/// A hash of everything a bundle's wasm is built from: the sources of `web` and `shared` (their
/// every file), the workspace's manifest, lock file and cargo settings, the bundle's features
/// and profile, the toolchain, and the environment cargo and rustc read (`CARGO_…`, `RUST…`).
fn input_stamp(
    root: &Path,
    wasm: &Toolchain,
    bundle: &Bundle,
    profile_name: &str,
) -> anyhow::Result<u64> {
    use std::hash::{Hash as _, Hasher as _};
    let mut hasher = std::hash::DefaultHasher::new();
    let mut files = Vec::new();
    for dir in ["web", "shared"] {
        collect_files(&root.join(dir), &mut files)?;
    }
    for file in ["Cargo.toml", "Cargo.lock", ".cargo/config.toml"] {
        files.push(root.join(file));
    }
    files.sort();
    for file in &files {
        file.strip_prefix(root).unwrap_or(file).hash(&mut hasher);
        std::fs::read(file).ok().hash(&mut hasher);
    }
    (bundle.features, bundle.simd, profile_name).hash(&mut hasher);
    format!("{wasm:?}").hash(&mut hasher);
    let rustc = Command::new("rustc").arg("-vV").output();
    rustc.map(|out| out.stdout).ok().hash(&mut hasher);
    let mut environment: Vec<(String, String)> = std::env::vars()
        .filter(|(key, _)| key.starts_with("CARGO_") || key.starts_with("RUST"))
        // What cargo logs and how it prints change nothing it builds.
        .filter(|(key, _)| !key.starts_with("CARGO_LOG") && !key.starts_with("CARGO_TERM_"))
        .collect();
    environment.sort();
    environment.hash(&mut hasher);
    Ok(hasher.finish())
}

/// Every file under `dir`, but for build output (`target`) and npm's (`node_modules`).
fn collect_files(dir: &Path, files: &mut Vec<std::path::PathBuf>) -> anyhow::Result<()> {
    for entry in std::fs::read_dir(dir).with_context(|| format!("reading {}", dir.display()))? {
        let entry = entry?;
        let path = entry.path();
        if entry.file_type()?.is_dir() {
            if !matches!(entry.file_name().to_str(), Some("target" | "node_modules")) {
                collect_files(&path, files)?;
            }
        } else {
            files.push(path);
        }
    }
    Ok(())
}

/// Continues [`make`] once the wasm is built: the bundle's name from its content and, unless its
/// files are in `out_dir` already, wasm-bindgen.
fn name_and_bindgen<'a>(
    bundle: &Bundle,
    input: &Path,
    out_dir: &Path,
    staging: &Path,
    (wasm_opt, later): (Option<&'a WasmOpt>, bool),
) -> anyhow::Result<Made<'a>> {
    let name = bundle.name;
    // The bundle goes out under a name made from its content and from how it was optimized, so
    // browsers may keep it for good (`bridge::files`); `{name}.js`, which the pages import, is a
    // two-line loader of it, revalidated on every load.
    let wasm = std::fs::read(input)?;
    let named = |recipe: &str| {
        format!(
            "{name}-{:016x}",
            content_hash(&[wasm.as_slice(), recipe.as_bytes()])
        )
    };
    let built = |hashed: &str| {
        out_dir.join(format!("{hashed}_bg.wasm")).is_file()
            && out_dir.join(format!("{hashed}.js")).is_file()
    };
    let mut wasm_opt = wasm_opt.filter(|_| bundle.optimize);
    let mut optimize_later = false;
    let mut hashed = named(&wasm_opt.map(|w| w.recipe(bundle)).unwrap_or_default());
    if later && wasm_opt.is_some() && !built(&hashed) {
        // Not optimized yet: out without wasm-opt now, optimized once the show serves.
        wasm_opt = None;
        optimize_later = true;
        hashed = named("");
    }
    // A build that changed nothing keeps its optimized bundle (wasm-opt takes
    // minutes). Both files are made in the staging folder and moved in when done,
    // the `.wasm` last, so an interrupted build is made again, never served half
    // optimized.
    let bindgen = if built(&hashed) {
        None
    } else {
        let made = staging.join("bindgen");
        std::fs::create_dir_all(&made)?;
        wasm_bindgen_cli_support::Bindgen::new()
            .input_path(input)
            .web(true)?
            .typescript(false)
            // The library defaults to omitting it; the pages rely on it to find
            // their .wasm.
            .omit_default_module_path(false)
            .out_name(&hashed)
            .generate(&made)
            .with_context(|| format!("wasm-bindgen on {name}"))?;
        Some(made)
    };
    Ok(Made {
        hashed,
        bindgen,
        wasm_opt,
        optimize_later,
    })
}

/// Optimizes what [`make`] made, moves it into `out_dir` with its loader, and measures it.
/// `(nth, count)`: its place in the build, for the progress line.
fn finish(
    made: Made<'_>,
    bundle: &Bundle,
    out_dir: &Path,
    (nth, count): (usize, usize),
    started: std::time::Instant,
) -> anyhow::Result<BundleSize> {
    let name = bundle.name;
    let Made {
        hashed,
        bindgen,
        wasm_opt,
        optimize_later,
    } = made;
    let output = out_dir.join(format!("{hashed}_bg.wasm"));
    if let Some(made) = bindgen {
        let made_wasm = made.join(format!("{hashed}_bg.wasm"));
        if let Some(wasm_opt) = wasm_opt {
            wasm_opt.optimize(bundle, &made_wasm)?;
        }
        std::fs::rename(
            made.join(format!("{hashed}.js")),
            out_dir.join(format!("{hashed}.js")),
        )?;
        std::fs::rename(&made_wasm, &output)?;
    }
    write_if_changed(
        &out_dir.join(format!("{name}.js")),
        &format!(
            "// Written by `cargo xtask web`: the {name} bundle under its content's name.\n\
             export * from './{hashed}.js';\n\
             export {{ default }} from './{hashed}.js';\n"
        ),
    )?;
    let bytes = std::fs::read(&output).with_context(|| format!("reading {}", output.display()))?;
    eprintln!(
        "xtask: [bundle {}/{count}] {name} ready in {:.1} s",
        nth,
        started.elapsed().as_secs_f64()
    );
    Ok(BundleSize {
        bundle: *bundle,
        wasm_file: format!("{hashed}_bg.wasm"),
        raw_bytes: bytes.len() as u64,
        gzip_bytes: gzip_len(&bytes)?,
        brotli_bytes: None,
        optimize_later,
    })
}

/// A bundle built by cargo and, unless its optimized files are already in `www/pkg`, by
/// wasm-bindgen: what is left to do to it.
struct Made<'a> {
    /// Its name in `www/pkg`, made from its content.
    hashed: String,
    /// The folder wasm-bindgen wrote its files to, when they are not in `www/pkg` yet.
    bindgen: Option<std::path::PathBuf>,
    /// wasm-opt, where the bundle is optimized.
    wasm_opt: Option<&'a WasmOpt>,
    /// Out without wasm-opt for now ([`Profile::ReleaseOptimizedLater`]).
    optimize_later: bool,
}

/// The size of one built bundle.
#[derive(Clone, Debug)]
pub struct BundleSize {
    /// The bundle.
    pub bundle: Bundle,
    /// Its `.wasm` in `www/pkg`, named after its content.
    pub wasm_file: String,
    /// Bytes of the `.wasm`.
    pub raw_bytes: u64,
    /// Bytes of the `.wasm` after gzip -9, what a server would send.
    pub gzip_bytes: u64,
    /// Bytes of its `.br` (release builds), what the bridge sends a browser that takes brotli.
    pub brotli_bytes: Option<u64>,
    /// Served without wasm-opt for now ([`Profile::ReleaseOptimizedLater`]).
    pub optimize_later: bool,
}

/// Builds every bundle into `www/pkg` and reports their sizes.
pub fn build_all(
    root: &Path,
    wasm: &Toolchain,
    profile: Profile,
) -> anyhow::Result<Vec<BundleSize>> {
    build(root, wasm, profile, Set::All)
}

/// Builds the bundles of `set` into `www/pkg` and reports their sizes, a line per bundle with
/// what it is for and how long it took.
pub fn build(
    root: &Path,
    wasm: &Toolchain,
    profile: Profile,
    set: Set,
) -> anyhow::Result<Vec<BundleSize>> {
    let (profile_name, profile_dir) = match profile {
        Profile::Dev => ("dev", "debug"),
        Profile::Release | Profile::ReleaseOptimizedLater => ("web-release", "web-release"),
    };
    // The camera page serves BlazePose from www/node_modules.
    crate::npm::ensure_packages(&root.join("www"))?;
    let wasm_opt = match profile {
        Profile::Release | Profile::ReleaseOptimizedLater => Some(WasmOpt::install(root)?),
        Profile::Dev => None,
    };
    let later = profile == Profile::ReleaseOptimizedLater;
    let out_dir = root.join("www").join("pkg");
    let staging = root.join("target").join("wasm-bundles");
    std::fs::create_dir_all(&out_dir)?;
    std::fs::create_dir_all(&staging)?;
    let bundles: Vec<&Bundle> = BUNDLES
        .iter()
        .filter(|b| set == Set::All || b.for_the_show)
        .collect();
    let count = bundles.len();
    // Each bundle's wasm-opt runs on a thread of its own while cargo builds the next bundle: a
    // build's last steps leave a core idle, and wasm-opt is single-threaded.
    let finished: Vec<anyhow::Result<BundleSize>> = std::thread::scope(|scope| {
        let mut finishing = Vec::new();
        for (done, bundle) in bundles.iter().enumerate() {
            let name = bundle.name;
            let started = std::time::Instant::now();
            eprintln!(
                "xtask: [bundle {}/{count}] {name}: {}",
                done + 1,
                bundle.purpose
            );
            let made = make(
                root,
                wasm,
                bundle,
                (profile_name, profile_dir),
                &staging,
                &out_dir,
                (wasm_opt.as_ref(), later),
            );
            let made = match made {
                Ok(made) => made,
                Err(err) => {
                    finishing.push(scope.spawn(move || Err(err)));
                    break;
                }
            };
            let out_dir = &out_dir;
            finishing.push(
                scope.spawn(move || finish(made, bundle, out_dir, (done + 1, count), started)),
            );
        }
        finishing
            .into_iter()
            .map(|f| {
                f.join()
                    .unwrap_or_else(|_| Err(anyhow::anyhow!("a bundle's thread panicked")))
            })
            .collect()
    });
    let mut sizes = Vec::new();
    for size in finished {
        sizes.push(size?);
    }
    // Served precompressed (`bridge::files`): a release build writes `.br` and `.gz` beside
    // every file of the folder; any other build removes them, so no stale variant is served.
    // Not compressed: bundles served before wasm-opt, and the old builds removed below.
    let mut uncompressed: Vec<String> = sizes
        .iter()
        .filter(|s| s.optimize_later)
        .flat_map(|s| {
            let stem = s.wasm_file.trim_end_matches("_bg.wasm");
            [s.wasm_file.clone(), format!("{stem}.js")]
        })
        .collect();
    let mut old = Vec::new();
    for size in &sizes {
        let keep = size.wasm_file.trim_end_matches("_bg.wasm");
        old.extend(old_builds(&out_dir, size.bundle.name, keep)?);
    }
    for name in RETIRED_BUNDLES {
        old.extend(old_builds(&out_dir, name, "")?);
        if out_dir.join(format!("{name}.js")).is_file() {
            old.push(format!("{name}.js"));
        }
    }
    uncompressed.extend(old.iter().cloned());
    let compressed = precompress(&out_dir, profile != Profile::Dev, &uncompressed)?;
    // Only now, with the new builds, their loaders and their compressed forms in place, are the
    // old builds removed: a page loading meanwhile finds the build its loader names.
    for file in &old {
        std::fs::remove_file(out_dir.join(file))?;
    }
    remove_orphaned_variants(&out_dir)?;
    for size in &mut sizes {
        size.brotli_bytes = compressed
            .iter()
            .find(|(file, _)| *file == size.wasm_file)
            .map(|(_, bytes)| *bytes);
    }
    eprintln!("xtask: web bundles in {}:", out_dir.display());
    for size in &sizes {
        eprintln!(
            "  {:<16} {:>9} bytes raw, {:>9} bytes gzip, {:>9} bytes brotli",
            size.bundle.name,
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
                s.bundle.name,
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
            size.check_budget()?;
        }
        eprintln!("xtask: every bundle is within its size budget");
    }
    Ok(sizes)
}

/// Whether any of `sizes` is a bundle served before wasm-opt that wasm-opt would make smaller
/// (see [`Profile::ReleaseOptimizedLater`]).
pub fn optimizing_left(sizes: &[BundleSize]) -> bool {
    sizes.iter().any(|s| s.optimize_later)
}

impl BundleSize {
    /// Fails when the bundle weighs more than its budget allows.
    fn check_budget(&self) -> anyhow::Result<()> {
        let Bundle { name, .. } = self.bundle;
        let over = |what: &str, bytes: Option<u64>, budget: Option<u64>| match (bytes, budget) {
            (Some(bytes), Some(budget)) if bytes > budget => Err(anyhow::anyhow!(
                "{name} is {bytes} bytes {what}, over its budget of {budget}"
            )),
            (None, Some(_)) => Err(anyhow::anyhow!("{name} has no {what} file to measure")),
            _ => Ok(()),
        };
        over(
            "gzipped",
            Some(self.gzip_bytes),
            Some(self.bundle.gzip_budget),
        )?;
        over("with brotli", self.brotli_bytes, self.bundle.brotli_budget)?;
        over("raw", Some(self.raw_bytes), self.bundle.raw_budget)
    }
}

/// Binaryen's wasm-opt from the npm package pinned in `xtask/tools` (a Node.js program).
struct WasmOpt {
    program: std::path::PathBuf,
    version: String,
}

impl WasmOpt {
    /// Installs the pinned package if needed and asks it its version.
    fn install(root: &Path) -> anyhow::Result<Self> {
        let tools = root.join("xtask").join("tools");
        crate::npm::ensure_packages(&tools)?;
        let program = tools.join("node_modules/binaryen/bin/wasm-opt");
        let output = Command::new("node")
            .arg(&program)
            .arg("--version")
            .output()
            .with_context(|| format!("running {}", program.display()))?;
        anyhow::ensure!(
            output.status.success(),
            "{} --version failed: {}",
            program.display(),
            String::from_utf8_lossy(&output.stderr)
        );
        let version = String::from_utf8_lossy(&output.stdout).trim().to_owned();
        Ok(Self { program, version })
    }

    /// Its arguments for `bundle`.
    fn args(bundle: &Bundle) -> Vec<&'static str> {
        let mut args = WASM_OPT_ARGS.to_vec();
        if bundle.simd {
            args.push("--enable-simd");
        }
        args
    }

    /// What it does to `bundle`, for the bundle's name.
    fn recipe(&self, bundle: &Bundle) -> String {
        format!("{} {}", self.version, Self::args(bundle).join(" "))
    }

    /// Optimizes `wasm`, a build of `bundle`, in place.
    fn optimize(&self, bundle: &Bundle, wasm: &Path) -> anyhow::Result<()> {
        let optimized = wasm.with_extension("opt.wasm");
        crate::run_command(
            Command::new("node")
                .arg(&self.program)
                .args(Self::args(bundle))
                .arg(wasm)
                .arg("-o")
                .arg(&optimized),
        )?;
        std::fs::rename(&optimized, wasm)
            .with_context(|| format!("replacing {} with its optimized build", wasm.display()))
    }
}

/// The file in `www/pkg` that says which bytes the `.br` and `.gz` beside each file were made
/// from (a hash per file), so a build that changed nothing compresses nothing (brotli's best
/// takes minutes on a bundle; the show starts with `cargo xtask web`).
const PRECOMPRESSED: &str = "precompressed.txt";

/// Writes (`write`) or removes the `.br` and `.gz` of every `.js` and `.wasm` in `dir`; the
/// brotli size of each. The files to compress are shared out over the machine's cores (brotli's
/// best is about a megabyte a second: the two stages, the dashboard and the camera page are most
/// of a minute on one core).
/// `uncompressed`: files left as they are (bundles served before wasm-opt, which replaces them in
/// minutes: brotli would spend half a minute on them first).
fn precompress(
    dir: &Path,
    write: bool,
    uncompressed: &[String],
) -> anyhow::Result<Vec<(String, u64)>> {
    use std::hash::{Hash as _, Hasher as _};
    let started = std::time::Instant::now();
    let record = dir.join(PRECOMPRESSED);
    let before = std::fs::read_to_string(&record).unwrap_or_default();
    let mut after = String::new();
    let mut files = Vec::new();
    let mut stale = Vec::new();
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
        if !write
            || !(name.ends_with(".js") || name.ends_with(".wasm"))
            || uncompressed.contains(&name)
        {
            continue;
        }
        let bytes = std::fs::read(&path)?;
        let mut hasher = std::hash::DefaultHasher::new();
        bytes.hash(&mut hasher);
        let line = format!("{name} {:016x}", hasher.finish());
        let current = before.lines().any(|l| l == line)
            && dir.join(format!("{name}.br")).is_file()
            && dir.join(format!("{name}.gz")).is_file();
        if !current {
            stale.push((name.clone(), bytes));
        }
        after.push_str(&line);
        after.push('\n');
        files.push(name);
    }
    // The largest first, so that no core is left with the dashboard at the end.
    stale.sort_by_key(|(_, bytes)| std::cmp::Reverse(bytes.len()));
    let bytes_in: usize = stale.iter().map(|(_, bytes)| bytes.len()).sum();
    let next = std::sync::atomic::AtomicUsize::new(0);
    let cores = std::thread::available_parallelism().map_or(1, std::num::NonZero::get);
    let results: Vec<anyhow::Result<()>> = std::thread::scope(|scope| {
        let workers: Vec<_> = (0..cores.min(stale.len()))
            .map(|_| {
                scope.spawn(|| -> anyhow::Result<()> {
                    loop {
                        let i = next.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                        let Some((name, bytes)) = stale.get(i) else {
                            return Ok(());
                        };
                        compress_file(dir, name, bytes)?;
                    }
                })
            })
            .collect();
        workers
            .into_iter()
            .map(|w| {
                w.join()
                    .unwrap_or_else(|_| Err(anyhow::anyhow!("a compressing thread panicked")))
            })
            .collect()
    });
    for result in results {
        result?;
    }
    if !stale.is_empty() {
        eprintln!(
            "xtask: compressed {} files ({:.1} MB) with brotli and gzip in {:.1} s on {cores} \
             cores",
            stale.len(),
            bytes_in as f64 / 1e6,
            started.elapsed().as_secs_f64()
        );
    }
    let mut sizes = Vec::new();
    for name in files {
        let br = dir.join(format!("{name}.br"));
        sizes.push((name, std::fs::metadata(&br)?.len()));
    }
    if write {
        std::fs::write(&record, after)?;
    } else if record.is_file() {
        std::fs::remove_file(&record)?;
    }
    Ok(sizes)
}

/// Writes `name.gz` (gzip -9) and `name.br` (brotli's best, a 16 MiB window) of `bytes` in `dir`.
fn compress_file(dir: &Path, name: &str, bytes: &[u8]) -> anyhow::Result<()> {
    let mut gzip = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::best());
    gzip.write_all(bytes)?;
    std::fs::write(dir.join(format!("{name}.gz")), gzip.finish()?)?;
    let mut brotli = Vec::new();
    let params = brotli::enc::BrotliEncoderParams {
        quality: 11,
        lgwin: 24,
        ..Default::default()
    };
    brotli::BrotliCompress(&mut &bytes[..], &mut brotli, &params)?;
    std::fs::write(dir.join(format!("{name}.br")), &brotli)?;
    Ok(())
}

/// A hash of `parts` for a file name: the same bytes, the same name (with this toolchain).
fn content_hash(parts: &[&[u8]]) -> u64 {
    use std::hash::{Hash as _, Hasher as _};
    let mut hasher = std::hash::DefaultHasher::new();
    parts.hash(&mut hasher);
    hasher.finish()
}

/// The files of `name`'s other builds in `dir` than `keep` (`{name}-{hash}.js` and
/// `_bg.wasm`), and the unhashed `{name}_bg.wasm` of old releases.
fn old_builds(dir: &Path, name: &str, keep: &str) -> anyhow::Result<Vec<String>> {
    let prefix = format!("{name}-");
    let mut old = Vec::new();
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
            old.push(file);
        }
    }
    Ok(old)
}

/// Removes the `.br` and `.gz` of files no longer in `dir`.
fn remove_orphaned_variants(dir: &Path) -> anyhow::Result<()> {
    for entry in std::fs::read_dir(dir)? {
        let path = entry?.path();
        let variant = path.extension().is_some_and(|e| e == "br" || e == "gz");
        if variant && !path.with_extension("").is_file() {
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
