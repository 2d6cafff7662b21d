//! A library's file deleted or renamed: the checks are the show's
//! ([`shared::library_files`]); this moves the files. A deleted file is never removed: it goes
//! to `DATA/deleted/<library>/`, so a wrong tap can be taken back by hand.

use std::fs;
use std::io;
use std::path::{Path, PathBuf};

use shared::library_files::LibraryName;

use super::library::node_streams_dir;
use super::store::sync_dir;

/// The files a library's `name` is made of: the file, and a take's nodes' streams beside it.
fn parts(library: LibraryName, name: &str) -> Vec<String> {
    let mut parts = vec![name.to_owned()];
    if library == LibraryName::Takes {
        parts.push(node_streams_dir(name));
    }
    parts
}

/// Moves `name` (and what belongs to it) from `dir` to `deleted/<library>/`, under a free
/// name there; returns where the file went.
pub fn delete(library: LibraryName, dir: &Path, deleted: &Path, name: &str) -> io::Result<PathBuf> {
    let aside_dir = deleted.join(library.folder());
    fs::create_dir_all(&aside_dir)?;
    let free = (0..1_000)
        .map(|n| {
            if n == 0 {
                String::new()
            } else {
                format!("-{n}")
            }
        })
        .find(|suffix| {
            parts(library, &with_suffix(name, suffix))
                .iter()
                .all(|part| !aside_dir.join(part).exists())
        })
        .ok_or_else(|| io::Error::other("a thousand files of that name were deleted already"))?;
    let target = with_suffix(name, &free);
    for (part, to) in parts(library, name).iter().zip(parts(library, &target)) {
        let from = dir.join(part);
        if part == name || from.exists() {
            fs::rename(&from, aside_dir.join(to))?;
        }
    }
    sync_dir(dir);
    sync_dir(&aside_dir);
    Ok(aside_dir.join(target))
}

/// Renames `from` (and what belongs to it) to `to` in `dir`; never over a file that is there.
pub fn rename(library: LibraryName, dir: &Path, from: &str, to: &str) -> io::Result<()> {
    for part in parts(library, to) {
        if dir.join(&part).exists() {
            return Err(io::Error::new(
                io::ErrorKind::AlreadyExists,
                format!("{part} is there already"),
            ));
        }
    }
    for (part, new) in parts(library, from).iter().zip(parts(library, to)) {
        let old = dir.join(part);
        if part == from || old.exists() {
            fs::rename(&old, dir.join(new))?;
        }
    }
    sync_dir(dir);
    Ok(())
}

/// `take.take` with `-2` → `take-2.take`.
fn with_suffix(name: &str, suffix: &str) -> String {
    match name.rsplit_once('.') {
        Some((stem, ext)) => format!("{stem}{suffix}.{ext}"),
        None => format!("{name}{suffix}"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_deleted_take_goes_aside_with_its_streams_and_twice_does_not_overwrite() {
        let root = std::env::temp_dir().join(format!("kehastus-libfiles-{}", std::process::id()));
        fs::remove_dir_all(&root).ok();
        let (dir, deleted) = (root.join("takes"), root.join("deleted"));
        fs::create_dir_all(dir.join("show.nodes")).unwrap();
        fs::write(dir.join("show.take"), "first").unwrap();
        fs::write(dir.join("show.nodes/front.take"), "front").unwrap();
        let went = delete(LibraryName::Takes, &dir, &deleted, "show.take").unwrap();
        assert_eq!(went, deleted.join("takes/show.take"));
        assert_eq!(fs::read_to_string(&went).unwrap(), "first");
        assert!(deleted.join("takes/show.nodes/front.take").exists());
        assert!(!dir.join("show.take").exists() && !dir.join("show.nodes").exists());

        fs::write(dir.join("show.take"), "second").unwrap();
        let went = delete(LibraryName::Takes, &dir, &deleted, "show.take").unwrap();
        assert_eq!(went, deleted.join("takes/show-1.take"));
        assert_eq!(
            fs::read_to_string(deleted.join("takes/show.take")).unwrap(),
            "first"
        );

        fs::write(dir.join("a.take"), "a").unwrap();
        fs::write(dir.join("b.take"), "b").unwrap();
        let err = rename(LibraryName::Takes, &dir, "a.take", "b.take").unwrap_err();
        assert_eq!(err.kind(), io::ErrorKind::AlreadyExists);
        assert_eq!(fs::read_to_string(dir.join("b.take")).unwrap(), "b");
        rename(LibraryName::Takes, &dir, "a.take", "c.take").unwrap();
        assert_eq!(fs::read_to_string(dir.join("c.take")).unwrap(), "a");
        fs::remove_dir_all(&root).ok();
    }
}

#[cfg(test)]
mod folder_tests {
    use shared::library_files::LibraryName;

    use super::super::library::{LibraryKind as _, Models, Sets, Takes};

    #[test]
    fn the_shows_library_names_are_the_bridges_folders() {
        assert_eq!(LibraryName::Models.folder(), Models::FOLDER);
        assert_eq!(LibraryName::Takes.folder(), Takes::FOLDER);
        assert_eq!(LibraryName::Sets.folder(), Sets::FOLDER);
    }
}
