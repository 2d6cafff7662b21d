//! Finding a browser that has a kiosk mode: Chromium, Chrome or Edge (Firefox's kiosk cannot be
//! placed on a display from its command line).

use std::path::{Path, PathBuf};

/// Program names looked for on the `PATH` (Linux and macOS installs put launchers there).
const ON_PATH: [&str; 6] = [
    "chromium",
    "chromium-browser",
    "google-chrome-stable",
    "google-chrome",
    "microsoft-edge-stable",
    "microsoft-edge",
];

/// Where Windows installers put them, under `%ProgramFiles%`, `%ProgramFiles(x86)%` and
/// `%LOCALAPPDATA%` (Edge comes with Windows 10 and 11).
const WINDOWS_INSTALLS: [&str; 3] = [
    r"Microsoft\Edge\Application\msedge.exe",
    r"Google\Chrome\Application\chrome.exe",
    r"Chromium\Application\chrome.exe",
];

/// Why no browser was found: every place looked in.
#[derive(Debug, thiserror::Error)]
#[error(
    "no Chromium, Chrome or Edge found (looked for {}); install one, or name it with --browser",
    looked.join(", ")
)]
pub struct NoBrowser {
    /// Each program name or file looked for.
    pub looked: Vec<String>,
}

/// The first kiosk-capable browser installed here.
///
/// # Errors
/// [`NoBrowser`], naming where it looked.
pub fn find_browser() -> Result<PathBuf, NoBrowser> {
    let candidates = candidates(
        std::env::var_os("PATH").as_deref(),
        &windows_roots(),
        cfg!(windows),
    );
    candidates
        .iter()
        .find(|path| path.is_file())
        .cloned()
        .ok_or_else(|| NoBrowser {
            looked: candidates.iter().map(|p| p.display().to_string()).collect(),
        })
}

/// Every file that would be a browser, in the order of preference.
fn candidates(
    path: Option<&std::ffi::OsStr>,
    windows_roots: &[PathBuf],
    windows: bool,
) -> Vec<PathBuf> {
    let mut found = Vec::new();
    for root in windows_roots {
        for install in WINDOWS_INSTALLS {
            found.push(root.join(install));
        }
    }
    let dirs: Vec<PathBuf> = path
        .map(|p| std::env::split_paths(p).collect())
        .unwrap_or_default();
    for name in ON_PATH {
        for dir in &dirs {
            found.push(program_in(dir, name, windows));
        }
    }
    found
}

fn program_in(dir: &Path, name: &str, windows: bool) -> PathBuf {
    if windows {
        dir.join(format!("{name}.exe"))
    } else {
        dir.join(name)
    }
}

fn windows_roots() -> Vec<PathBuf> {
    if !cfg!(windows) {
        return Vec::new();
    }
    ["ProgramFiles", "ProgramFiles(x86)", "LOCALAPPDATA"]
        .iter()
        .filter_map(std::env::var_os)
        .map(PathBuf::from)
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn windows_installs_come_before_the_path_and_edge_first() {
        let roots = [PathBuf::from(r"C:\Program Files")];
        let found = candidates(Some(std::ffi::OsStr::new("/usr/bin")), &roots, false);
        assert_eq!(
            found[0],
            PathBuf::from(r"C:\Program Files").join(r"Microsoft\Edge\Application\msedge.exe")
        );
        assert!(found.contains(&PathBuf::from("/usr/bin/chromium")));
        assert_eq!(found.len(), 3 + ON_PATH.len());
    }

    #[test]
    fn nothing_found_names_what_was_looked_for() {
        let error = NoBrowser {
            looked: vec!["/usr/bin/chromium".to_owned()],
        };
        let text = error.to_string();
        assert!(
            text.contains("/usr/bin/chromium") && text.contains("--browser"),
            "{text}"
        );
    }
}
