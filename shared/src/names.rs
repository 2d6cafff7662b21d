//! The names a show is made of, checked the one way: the files of its libraries (models, sets,
//! takes) and its stage outputs. A name that passes is a plain file name (never a path) or a
//! word that can stand in a page's address; a name that fails gets a sentence saying why.

/// The longest model file name accepted, bytes.
pub const MAX_MODEL_NAME_LEN: usize = 64;

/// The extensions a model file may have.
pub const MODEL_EXTENSIONS: [&str; 3] = ["glb", "gltf", "vrm"];

/// The extensions a set (scenery) file may have.
pub const SET_EXTENSIONS: [&str; 2] = ["glb", "gltf"];

/// The extensions a recording in the takes folder may have (a take, or a format the bridge
/// imports: Kinectron / Azure Kinect JSON, KinectReader CSV, NTU RGB+D `.skeleton`).
pub const TAKE_EXTENSIONS: [&str; 4] = ["take", "json", "csv", "skeleton"];

/// The longest take file name accepted, bytes.
pub const MAX_TAKE_NAME_LEN: usize = 96;

/// The longest output name, bytes.
pub const MAX_OUTPUT_NAME_LEN: usize = 24;

/// Checks that a model name is a plain file name the library could hold: 1 to 64 bytes of
/// letters, digits, `-`, `_`, `.` and spaces, not starting with a dot, ending in `.glb`, `.gltf`
/// or `.vrm`. Anything path-like (`../x.glb`, `a/b.glb`) fails.
pub fn validate_model_name(name: &str) -> Result<(), String> {
    validate_file_name("model", name, MAX_MODEL_NAME_LEN, &MODEL_EXTENSIONS)
}

/// Checks that `name` could be a file of the sets library (as for models, `.glb` or `.gltf`).
pub fn validate_set_name(name: &str) -> Result<(), String> {
    validate_file_name("set", name, MAX_MODEL_NAME_LEN, &SET_EXTENSIONS)
}

/// Checks that a take name is a plain file name the takes folder could hold: 1 to 96 bytes of
/// letters, digits, `-`, `_`, `.` and spaces, not starting with a dot or a space, ending in one of
/// [`TAKE_EXTENSIONS`]. Anything path-like fails.
pub fn validate_take_name(name: &str) -> Result<(), String> {
    validate_file_name("take", name, MAX_TAKE_NAME_LEN, &TAKE_EXTENSIONS)
}

/// Checks that `name` is a plain file name a library folder could hold: 1 to `max_len` bytes of
/// letters, digits, `-`, `_`, `.` and spaces, not starting with a dot or a space, ending in one
/// of `extensions`. Anything path-like fails. `kind` names it in the sentence.
pub fn validate_file_name(
    kind: &str,
    name: &str,
    max_len: usize,
    extensions: &[&str],
) -> Result<(), String> {
    let bad = |why: &str| Err(format!("{kind} name {name:?} {why}"));
    if name.is_empty() || name.len() > max_len {
        return bad(&format!("must be 1 to {max_len} bytes long"));
    }
    if name.starts_with('.') || name.starts_with(' ') || name.ends_with(' ') {
        return bad("must not start with a dot or a space");
    }
    let allowed = |c: char| c.is_ascii_alphanumeric() || matches!(c, '-' | '_' | '.' | ' ');
    if !name.chars().all(allowed) {
        return bad("may hold only letters, digits, '-', '_', '.' and spaces");
    }
    let extension = name
        .rsplit_once('.')
        .map(|(_, ext)| ext.to_ascii_lowercase());
    if !extension.is_some_and(|ext| extensions.contains(&ext.as_str())) {
        let listed: Vec<String> = extensions.iter().map(|e| format!(".{e}")).collect();
        return bad(&format!("must end in {}", listed.join(", ")));
    }
    Ok(())
}

/// Checks an output name: 1 to 24 bytes of lower-case letters, digits, `-` and `_` (it goes in
/// a page's address, `/?output=side`).
pub fn validate_output_name(name: &str) -> Result<(), String> {
    let allowed = |c: char| c.is_ascii_lowercase() || c.is_ascii_digit() || c == '-' || c == '_';
    if name.is_empty() || name.len() > MAX_OUTPUT_NAME_LEN || !name.chars().all(allowed) {
        return Err(format!(
            "output name {name:?} must be 1 to {MAX_OUTPUT_NAME_LEN} lower-case letters, digits, \
             '-' or '_'"
        ));
    }
    Ok(())
}

/// Checks a sensor node's name: as an output's (1 to 24 bytes of lower-case letters, digits,
/// `-` and `_`), since it goes in a Zenoh key (`kehastus/SHOW/sensor/NAME/bodies`), where
/// `/`, `*`, `$`, `?` and `#` would mean something else.
pub fn validate_node_name(name: &str) -> Result<(), String> {
    validate_output_name(name).map_err(|_| {
        format!(
            "sensor node name {name:?} must be 1 to {MAX_OUTPUT_NAME_LEN} lower-case letters, \
             digits, '-' or '_'"
        )
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn model_names_that_are_paths_or_odd_are_refused() {
        for name in [
            "../../etc/passwd",
            "../x.glb",
            "a/b.glb",
            "a\\b.glb",
            "/etc/x.glb",
            ".hidden.glb",
            "",
            "x.exe",
            "x.glb\0",
            "noext",
            "ümlaut.glb",
            &"a".repeat(200),
            "C:x.glb",
        ] {
            assert!(validate_model_name(name).is_err(), "{name:?} accepted");
        }
        for name in ["robot.glb", "Alicia Solid.vrm", "a-b_c.1.GLTF"] {
            assert_eq!(validate_model_name(name), Ok(()), "{name:?}");
        }
    }

    #[test]
    fn output_names_go_in_an_address() {
        for bad in ["", "Side", "a b", "../x", "x".repeat(25).as_str()] {
            assert!(validate_output_name(bad).is_err(), "{bad:?}");
        }
        for good in ["main", "side-2", "back_wall"] {
            assert_eq!(validate_output_name(good), Ok(()), "{good:?}");
        }
    }
}
