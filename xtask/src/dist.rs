//! `cargo xtask dist`: the show PC packages. A zip for Windows and a tarball for Linux, each one
//! folder `kehastus-<version>/` holding the bridge, the built pages (`www/`), a README for the
//! show PC and `PACKAGE` (what was built, from which commit, for which machine: the bridge reads
//! it, says it at start and opens the stage in the browser, as a double-click should).
//!
//! CI packages the binaries its tests built (no second build of the bridge) and the tests
//! unpack both archives with other programs' unpackers and serve the stage from each
//! (tests/integration/dist.rs).

use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::process::Command;

use anyhow::{Context as _, bail};

use crate::{cargo_command, run_command, system, toolchain, web, windows};

/// The README in each package (`{version}` is replaced).
const README: &str = include_str!("../dist/README.txt");

/// One package's machine.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Platform {
    /// 64-bit Windows 10 or 11 (the Kinect v2's).
    Windows,
    /// 64-bit Linux with glibc.
    Linux,
}

impl Platform {
    fn slug(self) -> &'static str {
        match self {
            Self::Windows => "windows-x86_64",
            Self::Linux => "linux-x86_64",
        }
    }

    fn target(self) -> &'static str {
        match self {
            Self::Windows => windows::WINDOWS_GNU,
            Self::Linux => "x86_64-unknown-linux-gnu",
        }
    }

    fn executable(self) -> &'static str {
        match self {
            Self::Windows => "kehastus.exe",
            Self::Linux => "kehastus",
        }
    }

    /// The archive's file name for this version.
    pub fn archive_name(self, version: &str) -> String {
        match self {
            Self::Windows => format!("kehastus-{version}-{}.zip", self.slug()),
            Self::Linux => format!("kehastus-{version}-{}.tar.gz", self.slug()),
        }
    }
}

/// `cargo xtask dist [--windows] [--linux]`: release builds of the pages and of the bridge for
/// each platform asked for (both by default), packaged into `target/dist`.
///
/// `--test-binaries` packages what the tests built instead, as CI does ([`test_packages`]).
pub fn run(root: &Path, args: &[String]) -> anyhow::Result<Vec<PathBuf>> {
    let mut platforms = Vec::new();
    for arg in args {
        match arg.as_str() {
            "--windows" => platforms.push(Platform::Windows),
            "--linux" => platforms.push(Platform::Linux),
            "--test-binaries" => {
                return test_packages(root, &root.join("target").join("windows-test"));
            }
            other => bail!("dist takes --windows, --linux and --test-binaries, not {other:?}"),
        }
    }
    if platforms.is_empty() {
        platforms = vec![Platform::Windows, Platform::Linux];
    }
    let wasm = toolchain::ensure_wasm(root)?;
    web::build_all(root, &wasm, web::Profile::Release)?;
    let mut binaries = Vec::new();
    for platform in platforms {
        let mut build = cargo_command();
        build.current_dir(root).args([
            "build",
            "--release",
            "--package",
            "bridge",
            "--bin",
            "kehastus",
        ]);
        if platform == Platform::Windows {
            system::apt_install(&["gcc-mingw-w64-x86-64"])?;
            toolchain::ensure_target(windows::WINDOWS_GNU)?;
            // Films stay out of the Windows bridge: see crate::windows.
            build.args([
                "--target",
                windows::WINDOWS_GNU,
                "--no-default-features",
                "--features",
                "nodes",
            ]);
        }
        run_command(&mut build)?;
        let built = match platform {
            Platform::Windows => root.join("target").join(windows::WINDOWS_GNU),
            Platform::Linux => root.join("target"),
        };
        binaries.push((platform, built.join("release").join(platform.executable())));
    }
    package(root, &binaries, &root.join("target").join("dist"))
}

/// The packages CI tests, in `target/dist-test`: the Linux bridge `cargo test` built
/// (`target/debug/kehastus`) and the Windows one the Wine tests run (in `windows_dir`). Neither
/// is optimised: a release build of each would add minutes and test nothing the packages' test
/// does not.
pub fn test_packages(root: &Path, windows_dir: &Path) -> anyhow::Result<Vec<PathBuf>> {
    let dir = root.join("target").join("dist-test");
    package(
        root,
        &[
            (
                Platform::Linux,
                root.join("target").join("debug").join("kehastus"),
            ),
            (Platform::Windows, windows_dir.join("kehastus.exe")),
        ],
        &dir,
    )
}

/// Packages each `(platform, executable)` with `www/` into `out_dir`, names the archives.
/// An archive is written beside its final name and renamed, so a failed run leaves none half
/// written.
pub fn package(
    root: &Path,
    binaries: &[(Platform, PathBuf)],
    out_dir: &Path,
) -> anyhow::Result<Vec<PathBuf>> {
    let version = env!("CARGO_PKG_VERSION");
    let www = root.join("www");
    if !www.join("pkg").join("stage.js").is_file() {
        bail!(
            "{} has no built pages: `cargo xtask web` first",
            www.display()
        );
    }
    let pages = www_files(&www)?;
    std::fs::create_dir_all(out_dir).with_context(|| format!("creating {}", out_dir.display()))?;
    let commit = commit(root);
    let mut written = Vec::new();
    for (platform, executable) in binaries {
        let folder = format!("kehastus-{version}");
        let mut entries = vec![Entry {
            name: format!("{folder}/{}", platform.executable()),
            contents: Contents::File(executable.clone()),
            executable: true,
        }];
        for (relative, path) in &pages {
            entries.push(Entry {
                name: format!("{folder}/www/{relative}"),
                contents: Contents::File(path.clone()),
                executable: false,
            });
        }
        let readme = README.replace("{version}", version);
        entries.push(Entry {
            name: format!("{folder}/README.txt"),
            contents: Contents::Text(match platform {
                // Notepad reads either, but older ones join LF-only lines into one.
                Platform::Windows => readme.replace('\n', "\r\n"),
                Platform::Linux => readme,
            }),
            executable: false,
        });
        entries.push(Entry {
            name: format!("{folder}/PACKAGE"),
            contents: Contents::Text(format!(
                "Kehastus {version} for {} ({}), from commit {commit}\n",
                platform.slug(),
                platform.target()
            )),
            executable: false,
        });
        let archive = out_dir.join(platform.archive_name(version));
        let partial = archive.with_extension("partial");
        match platform {
            Platform::Windows => write_zip(&partial, &entries),
            Platform::Linux => write_tar_gz(&partial, &entries),
        }
        .with_context(|| format!("writing {}", partial.display()))?;
        std::fs::rename(&partial, &archive)
            .with_context(|| format!("renaming {} to {}", partial.display(), archive.display()))?;
        let bytes = std::fs::metadata(&archive).map_or(0, |m| m.len());
        eprintln!(
            "xtask: {} ({:.1} MB, {} files)",
            archive.display(),
            bytes as f64 / 1e6,
            entries.len()
        );
        written.push(archive);
    }
    Ok(written)
}

/// One file of a package.
struct Entry {
    /// Its path in the archive, `/`-separated.
    name: String,
    contents: Contents,
    /// Marked executable in the tarball.
    executable: bool,
}

enum Contents {
    File(PathBuf),
    Text(String),
}

impl Contents {
    fn bytes(&self) -> anyhow::Result<Vec<u8>> {
        match self {
            Self::File(path) => {
                std::fs::read(path).with_context(|| format!("reading {}", path.display()))
            }
            Self::Text(text) => Ok(text.clone().into_bytes()),
        }
    }
}

/// The files the bridge serves from `www/`, relative and sorted: everything but npm's own
/// bookkeeping (the pages load BlazePose from `node_modules/`).
fn www_files(www: &Path) -> anyhow::Result<Vec<(String, PathBuf)>> {
    const NOT_SERVED: [&str; 3] = [
        "package.json",
        "package-lock.json",
        "node_modules/.package-lock.json",
    ];
    let mut files = Vec::new();
    let mut folders = vec![www.to_owned()];
    while let Some(folder) = folders.pop() {
        for entry in
            std::fs::read_dir(&folder).with_context(|| format!("reading {}", folder.display()))?
        {
            let path = entry?.path();
            if path.is_dir() {
                folders.push(path);
                continue;
            }
            let relative = path
                .strip_prefix(www)
                .context("a file outside www")?
                .components()
                .map(|c| c.as_os_str().to_string_lossy().into_owned())
                .collect::<Vec<_>>()
                .join("/");
            if !NOT_SERVED.contains(&relative.as_str()) {
                files.push((relative, path));
            }
        }
    }
    files.sort();
    Ok(files)
}

fn write_zip(path: &Path, entries: &[Entry]) -> anyhow::Result<()> {
    let file = std::fs::File::create(path)?;
    let mut zip = zip::ZipWriter::new(std::io::BufWriter::new(file));
    for entry in entries {
        let bytes = entry.contents.bytes()?;
        // Compressed pages are stored as they are: deflating them again saves nothing.
        let stored = [".br", ".gz", ".tflite", ".wasm", ".data"]
            .iter()
            .any(|end| entry.name.ends_with(end));
        let options = zip::write::SimpleFileOptions::default()
            .compression_method(if stored {
                zip::CompressionMethod::Stored
            } else {
                zip::CompressionMethod::Deflated
            })
            .large_file(bytes.len() > u32::MAX as usize)
            .unix_permissions(if entry.executable { 0o755 } else { 0o644 });
        zip.start_file(entry.name.as_str(), options)?;
        zip.write_all(&bytes)?;
    }
    zip.finish()?.flush()?;
    Ok(())
}

fn write_tar_gz(path: &Path, entries: &[Entry]) -> anyhow::Result<()> {
    let file = std::fs::File::create(path)?;
    let gz = flate2::write::GzEncoder::new(
        std::io::BufWriter::new(file),
        flate2::Compression::default(),
    );
    let mut tar = tar::Builder::new(gz);
    let mtime = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_secs());
    let mut folders: Vec<String> = Vec::new();
    for entry in entries {
        // Each folder once, before its first file, so the unpacked folders get normal modes.
        let mut parent = String::new();
        for part in entry.name.split('/').take(entry.name.matches('/').count()) {
            parent.push_str(part);
            parent.push('/');
            if !folders.contains(&parent) {
                let mut header = tar::Header::new_gnu();
                header.set_entry_type(tar::EntryType::Directory);
                header.set_mode(0o755);
                header.set_size(0);
                header.set_mtime(mtime);
                tar.append_data(&mut header, &parent, std::io::empty())?;
                folders.push(parent.clone());
            }
        }
        let bytes = entry.contents.bytes()?;
        let mut header = tar::Header::new_gnu();
        header.set_mode(if entry.executable { 0o755 } else { 0o644 });
        header.set_size(bytes.len() as u64);
        header.set_mtime(mtime);
        tar.append_data(&mut header, &entry.name, bytes.as_slice())?;
    }
    tar.into_inner()?.finish()?.flush()?;
    Ok(())
}

/// The commit the package is built from (`+` when the checkout has changes), or `unknown`.
fn commit(root: &Path) -> String {
    let git = |args: &[&str]| {
        Command::new("git")
            .current_dir(root)
            .args(args)
            .output()
            .ok()
            .filter(|out| out.status.success())
            .map(|out| String::from_utf8_lossy(&out.stdout).trim().to_owned())
    };
    let Some(hash) = git(&["rev-parse", "--short=12", "HEAD"]) else {
        return "unknown".to_owned();
    };
    let changed = git(&["status", "--porcelain", "--untracked-files=no"])
        .is_some_and(|status| !status.is_empty());
    if changed { format!("{hash}+") } else { hash }
}
