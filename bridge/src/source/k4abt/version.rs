//! Which Body Tracking SDK is installed, so that `k4abt_tracker_create` gets the configuration
//! struct it was built for: 1.0.x takes 12 bytes (orientation, processing mode, GPU), 1.1.x 24
//! (the same and a model path). The struct is passed by value, so a wrong guess is not an error
//! the SDK can report: it is read as garbage (sensor brief §2.5). Pure: file names and bytes.

use std::path::Path;

/// The tracker configuration's layout.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TrackerLayout {
    /// Body Tracking SDK 1.0.x: `{sensor_orientation, processing_mode, gpu_device_id}`.
    V1_0,
    /// Body Tracking SDK 1.1.x: the same and `const char* model_path`.
    V1_1,
}

impl TrackerLayout {
    /// The SDK version for people.
    pub fn label(self) -> &'static str {
        match self {
            Self::V1_0 => "1.0",
            Self::V1_1 => "1.1",
        }
    }

    /// From `major.minor`.
    pub fn from_version(major: u32, minor: u32) -> Option<Self> {
        match (major, minor) {
            (1, 0) => Some(Self::V1_0),
            (1, 1) => Some(Self::V1_1),
            _ => None,
        }
    }
}

impl std::str::FromStr for TrackerLayout {
    type Err = String;

    fn from_str(text: &str) -> Result<Self, String> {
        match text {
            "1.0" => Ok(Self::V1_0),
            "1.1" => Ok(Self::V1_1),
            _ => Err(format!(
                "Body Tracking SDK version must be 1.0 or 1.1, not {text:?}"
            )),
        }
    }
}

/// `major.minor` from a versioned library file name: `libk4abt.so.1.1.2` → (1, 1).
pub fn version_from_file_name(name: &str) -> Option<(u32, u32)> {
    let (_, version) = name.split_once(".so.")?;
    let mut parts = version.split('.').map(str::parse::<u32>);
    let major = parts.next()?.ok()?;
    let minor = parts.next()?.ok()?;
    Some((major, minor))
}

/// `major.minor` of a Windows DLL's file version, from its `VS_FIXEDFILEINFO` (the resource every
/// Microsoft DLL carries): the signature `0xFEEF04BD`, then the struct version, then
/// `dwFileVersionMS` = major << 16 | minor.
pub fn version_from_pe(bytes: &[u8]) -> Option<(u32, u32)> {
    const SIGNATURE: [u8; 4] = 0xFEEF_04BDu32.to_le_bytes();
    let at = bytes.windows(4).position(|w| w == SIGNATURE)?;
    let word = |offset: usize| -> Option<u32> {
        let b = bytes.get(at + offset..at + offset + 4)?;
        Some(u32::from_le_bytes([b[0], b[1], b[2], b[3]]))
    };
    let version_ms = word(8)?;
    Some((version_ms >> 16, version_ms & 0xFFFF))
}

/// How the layout was decided, for `kehastus sensors` and the log.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Decided {
    /// The layout.
    pub layout: TrackerLayout,
    /// Why, in words.
    pub because: String,
}

/// Decides the layout for the library at `path`: the operator's choice if given, else the
/// version in the file's (resolved) name, else its Windows version resource, else the network
/// files installed beside it (1.1 ships `dnn_model_2_0_op11.onnx`, 1.0 `dnn_model_2_0.onnx`).
pub fn decide(path: &Path, chosen: Option<TrackerLayout>) -> Result<Decided, String> {
    if let Some(layout) = chosen {
        return Ok(Decided {
            layout,
            because: format!("version {} was chosen on the command line", layout.label()),
        });
    }
    let resolved = std::fs::canonicalize(path).unwrap_or_else(|_| path.to_owned());
    for candidate in [path, resolved.as_path()] {
        let name = candidate
            .file_name()
            .map(|n| n.to_string_lossy().into_owned());
        if let Some((major, minor)) = name.as_deref().and_then(version_from_file_name) {
            return TrackerLayout::from_version(major, minor)
                .map(|layout| Decided {
                    layout,
                    because: format!("the file is {}", name.unwrap_or_default()),
                })
                .ok_or_else(|| unsupported(major, minor));
        }
    }
    let is_dll = path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("dll"));
    if is_dll
        && let Some((major, minor)) = std::fs::read(path)
            .ok()
            .as_deref()
            .and_then(version_from_pe)
    {
        return TrackerLayout::from_version(major, minor)
            .map(|layout| Decided {
                layout,
                because: format!("the DLL's file version is {major}.{minor}"),
            })
            .ok_or_else(|| unsupported(major, minor));
    }
    if let Some(dir) = resolved.parent() {
        for (model, layout) in [
            ("dnn_model_2_0_op11.onnx", TrackerLayout::V1_1),
            ("dnn_model_2_0_lite_op11.onnx", TrackerLayout::V1_1),
            ("dnn_model_2_0.onnx", TrackerLayout::V1_0),
        ] {
            if dir.join(model).is_file() {
                return Ok(Decided {
                    layout,
                    because: format!("{model} is installed beside it"),
                });
            }
        }
    }
    Err(format!(
        "cannot tell which Body Tracking SDK {} is (no version in its name or file, no network \
         file beside it); give --k4abt-version 1.0 or 1.1",
        path.display()
    ))
}

fn unsupported(major: u32, minor: u32) -> String {
    format!("Body Tracking SDK {major}.{minor} is not supported (1.0 and 1.1 are)")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn versions_from_names_and_dlls() {
        assert_eq!(version_from_file_name("libk4abt.so.1.1.2"), Some((1, 1)));
        assert_eq!(version_from_file_name("libk4abt.so.1.0"), Some((1, 0)));
        assert_eq!(version_from_file_name("libk4abt.so"), None);
        assert_eq!(version_from_file_name("k4abt.dll"), None);
        // A VS_FIXEDFILEINFO for 1.1.2.0 somewhere in a file.
        let mut dll = vec![0u8; 300];
        dll.extend(0xFEEF_04BDu32.to_le_bytes());
        dll.extend(0x0001_0000u32.to_le_bytes()); // struct version
        dll.extend(((1u32 << 16) | 1).to_le_bytes()); // file version MS: 1.1
        dll.extend((2u32 << 16).to_le_bytes()); // file version LS: 2.0
        assert_eq!(version_from_pe(&dll), Some((1, 1)));
        assert_eq!(version_from_pe(&dll[..310]), None);
        assert_eq!("1.1".parse(), Ok(TrackerLayout::V1_1));
        assert!("2".parse::<TrackerLayout>().is_err());
    }

    #[test]
    fn decided_by_name_then_by_the_network_beside_it() {
        let dir =
            std::env::temp_dir().join(format!("kehastus-k4abt-version-{}", std::process::id()));
        std::fs::remove_dir_all(&dir).ok();
        std::fs::create_dir_all(&dir).unwrap();
        let plain = dir.join("libk4abt.so");
        std::fs::write(&plain, b"\x7fELF").unwrap();
        let err = decide(&plain, None).unwrap_err();
        assert!(err.contains("--k4abt-version"), "{err}");
        assert_eq!(
            decide(&plain, Some(TrackerLayout::V1_0)).unwrap().layout,
            TrackerLayout::V1_0
        );
        std::fs::write(dir.join("dnn_model_2_0_op11.onnx"), b"").unwrap();
        assert_eq!(decide(&plain, None).unwrap().layout, TrackerLayout::V1_1);
        let named = dir.join("libk4abt.so.1.0");
        std::fs::write(&named, b"\x7fELF").unwrap();
        let decided = decide(&named, None).unwrap();
        assert_eq!(decided.layout, TrackerLayout::V1_0, "{}", decided.because);
        let future = dir.join("libk4abt.so.2.0");
        std::fs::write(&future, b"").unwrap();
        assert!(
            decide(&future, None)
                .unwrap_err()
                .contains("2.0 is not supported")
        );
        std::fs::remove_dir_all(&dir).ok();
    }
}
