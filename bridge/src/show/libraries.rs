//! The show's libraries as one list: each a folder of checked files (models, takes, sets),
//! listed in the show state, uploaded through `/api/FOLDER` and, when its files are for the
//! pages, served under `/FOLDER/`. The show service scans and uploads through a [`Shelf`],
//! whatever the library holds, so a new library is one line in [`Libraries::open`].

use std::path::Path;
use std::sync::Arc;

use futures_util::future::BoxFuture;
use shared::show::ShowState;

use super::DataDir;
use super::checks::{CheckFailure, Checks};
use super::library::{FileVersion, Library, LibraryKind, Models, Sets, Takes, UploadError};

/// A library's new listing, to be written into the show: `true` if that changed it.
pub struct Listing(Box<dyn FnOnce(&mut ShowState) -> bool + Send>);

impl Listing {
    /// Writes the listing into `show`; whether that changed it.
    pub fn apply(self, show: &mut ShowState) -> bool {
        (self.0)(show)
    }
}

impl std::fmt::Debug for Listing {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("Listing")
    }
}

/// An upload checked and kept.
#[derive(Debug)]
pub struct Stored {
    /// What the uploader is answered: the file's listing, as JSON.
    pub info: serde_json::Value,
    /// What the log says of it.
    pub log: String,
    /// The file added to (or replaced in) the show's listing.
    pub listing: Listing,
}

/// One library, whatever it holds.
pub trait Shelf: Send + Sync + 'static {
    /// Its folder's name (`models`), in the data folder and in addresses.
    fn folder(&self) -> &'static str;
    /// The folder.
    fn dir(&self) -> &Path;
    /// The largest file accepted, bytes.
    fn max_bytes(&self) -> usize;
    /// Whether the pages fetch its files (served under `/FOLDER/`).
    fn served(&self) -> bool;
    /// Lists the folder, checking (within `checks`) every file not checked before.
    fn scan<'a>(&'a self, checks: &'a Checks) -> BoxFuture<'a, Listing>;
    /// Checks an upload (within `checks`) and keeps it if it is usable.
    fn upload<'a>(
        &'a self,
        checks: &'a Checks,
        name: String,
        bytes: Vec<u8>,
    ) -> BoxFuture<'a, Result<Stored, UploadError>>;
}

impl<K: LibraryKind> Shelf for Library<K> {
    fn folder(&self) -> &'static str {
        K::FOLDER
    }

    fn dir(&self) -> &Path {
        Library::dir(self)
    }

    fn max_bytes(&self) -> usize {
        K::MAX_BYTES
    }

    fn served(&self) -> bool {
        K::SERVED
    }

    fn scan<'a>(&'a self, checks: &'a Checks) -> BoxFuture<'a, Listing> {
        Box::pin(async move {
            let infos = scan(self, checks).await;
            Listing(Box::new(move |show| {
                let listed = K::listing(show);
                let changed = *listed != infos;
                *listed = infos;
                changed
            }))
        })
    }

    fn upload<'a>(
        &'a self,
        checks: &'a Checks,
        name: String,
        bytes: Vec<u8>,
    ) -> BoxFuture<'a, Result<Stored, UploadError>> {
        Box::pin(async move {
            let info = store(self.clone(), checks, name, bytes).await?;
            let log = format!(
                "{} {} uploaded {}",
                K::NOUN,
                K::name_of(&info),
                K::describe(&info)
            );
            // Plain data without maps: it always turns into JSON.
            let json = serde_json::to_value(&info).unwrap_or_default();
            let listing = Listing(Box::new(move |show| {
                let listed = K::listing(show);
                listed.retain(|other| K::name_of(other) != K::name_of(&info));
                let at = listed.partition_point(|other| K::name_of(other) < K::name_of(&info));
                listed.insert(at, info);
                true
            }));
            Ok(Stored {
                info: json,
                log,
                listing,
            })
        })
    }
}

/// The libraries of a show. Cheap to clone.
#[derive(Clone)]
pub struct Libraries {
    shelves: Arc<[Arc<dyn Shelf>]>,
    models: Library<Models>,
    takes: Library<Takes>,
    sets: Library<Sets>,
}

impl std::fmt::Debug for Libraries {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let folders: Vec<&str> = self.shelves.iter().map(|s| s.folder()).collect();
        f.debug_struct("Libraries")
            .field("folders", &folders)
            .finish()
    }
}

impl Libraries {
    /// Every library of the show in `data`.
    pub fn open(data: &DataDir) -> Self {
        let models = library::<Models>(data);
        let sets = library::<Sets>(data);
        let takes = library::<Takes>(data);
        let shelves: Vec<Arc<dyn Shelf>> = vec![
            Arc::new(models.clone()),
            Arc::new(takes.clone()),
            Arc::new(sets.clone()),
        ];
        Self {
            shelves: shelves.into(),
            models,
            takes,
            sets,
        }
    }

    /// Every library.
    pub fn all(&self) -> &[Arc<dyn Shelf>] {
        &self.shelves
    }

    /// The library in `folder`, if there is one.
    pub fn get(&self, folder: &str) -> Option<&Arc<dyn Shelf>> {
        self.shelves.iter().find(|shelf| shelf.folder() == folder)
    }

    /// The largest file any library accepts, bytes.
    pub fn max_bytes(&self) -> usize {
        self.shelves
            .iter()
            .map(|s| s.max_bytes())
            .max()
            .unwrap_or(0)
    }

    /// The models, for the exports that pose them.
    pub fn models(&self) -> &Library<Models> {
        &self.models
    }

    /// The takes, for a take fused again.
    pub fn takes(&self) -> &Library<Takes> {
        &self.takes
    }

    /// The sets, seeded with the studio set.
    pub fn sets(&self) -> &Library<Sets> {
        &self.sets
    }
}

/// The library of kind `K` in `data`.
fn library<K: LibraryKind>(data: &DataDir) -> Library<K> {
    Library::new(data.0.join(K::FOLDER))
}

/// The library's files as the show lists them, each new version checked within `checks` (a
/// file whose check fails or runs out of time is listed with the reason, and not checked again
/// until it changes).
async fn scan<K: LibraryKind>(library: &Library<K>, checks: &Checks) -> Vec<K::Info> {
    let listed = {
        let library = library.clone();
        tokio::task::spawn_blocking(move || library.files())
            .await
            .unwrap_or_default()
    };
    // Every new version at once: `checks` lets two run at a time.
    let checked = listed.into_iter().map(|(file, known)| async move {
        let checked = match known {
            Some(checked) => checked,
            None => {
                let checked = {
                    let (library, file) = (library.clone(), file.clone());
                    checks
                        .run(move |stop| library.check_file(&file, stop))
                        .await
                        .unwrap_or_else(|failure| Err(failure.problem()))
                };
                library.remember(&file, checked.clone());
                checked
            }
        };
        let FileVersion {
            name, size_bytes, ..
        } = file;
        K::info(library.dir(), name, size_bytes, checked)
    });
    futures_util::future::join_all(checked).await
}

/// Checks an upload within `checks`, then keeps it. A check that runs out of time keeps
/// nothing.
async fn store<K: LibraryKind>(
    library: Library<K>,
    checks: &Checks,
    name: String,
    bytes: Vec<u8>,
) -> Result<K::Info, UploadError> {
    let failed = |name: &str, err: std::io::Error| UploadError::Io {
        name: name.to_owned(),
        source: err,
    };
    let bytes = Arc::new(bytes);
    let checked = {
        let (name, bytes) = (name.clone(), bytes.clone());
        checks
            .run(move |stop| Library::<K>::check_upload(&name, &bytes, stop))
            .await
    };
    let summary = match checked {
        Ok(checked) => checked?,
        Err(CheckFailure::TooSlow(limit)) => {
            return Err(UploadError::Refused {
                name,
                reason: format!(
                    "checking it took longer than {:.1} s, so it is not kept",
                    limit.as_secs_f64()
                ),
            });
        }
        Err(CheckFailure::NotRun(why)) => return Err(failed(&name, std::io::Error::other(why))),
    };
    let for_error = name.clone();
    tokio::task::spawn_blocking(move || library.keep(&name, &bytes, summary))
        .await
        .unwrap_or_else(|join| Err(failed(&for_error, std::io::Error::other(join))))
}

#[cfg(test)]
mod tests {
    use std::time::Duration;

    use super::*;
    use crate::show::library::Testing;

    fn temp_library(name: &str) -> Library<Testing> {
        let dir = std::env::temp_dir().join(format!("kehastus-{name}-{}", std::process::id()));
        std::fs::remove_dir_all(&dir).ok();
        Library::new(dir)
    }

    #[tokio::test]
    async fn an_upload_whose_check_runs_out_of_time_is_refused_and_never_kept() {
        let library = temp_library("slow-upload");
        let dir = library.dir().to_owned();
        let short = Checks::new(2, Duration::from_millis(100));
        let refused = store(library.clone(), &short, "a".into(), b"slow".to_vec())
            .await
            .err()
            .map(|e| e.to_string())
            .unwrap_or_default();
        assert!(refused.contains("longer than 0.1 s"), "{refused}");
        // The check finishes on its own thread afterwards: still nothing is kept.
        tokio::time::sleep(Duration::from_millis(900)).await;
        assert!(!dir.join("a").exists());
        // With time enough, the same upload is kept, and listed where its name sorts.
        let long = Checks::new(2, Duration::from_secs(5));
        let mut show = ShowState {
            models: vec![Models::info(Path::new(""), "b".into(), 1, Ok(()))],
            ..ShowState::default()
        };
        let stored = library.upload(&long, "a".into(), b"slow".to_vec()).await;
        let Ok(stored) = stored else {
            panic!("refused: {stored:?}");
        };
        assert!(stored.listing.apply(&mut show));
        let names: Vec<&str> = show.models.iter().map(|m| m.name.as_str()).collect();
        assert_eq!(names, ["a", "b"]);
        assert_eq!(stored.info["name"], "a");
        assert!(dir.join("a").exists());
        std::fs::remove_dir_all(&dir).ok();
    }

    #[tokio::test]
    async fn a_file_dropped_in_that_checks_too_long_is_listed_refused_once() {
        let library = temp_library("slow-scan");
        std::fs::create_dir_all(library.dir()).unwrap();
        std::fs::write(library.dir().join("dropped"), b"slow").unwrap();
        let checks = Checks::new(2, Duration::from_millis(100));
        let mut show = ShowState::default();
        assert!(Shelf::scan(&library, &checks).await.apply(&mut show));
        let problem = show.models[0].problem.clone().unwrap_or_default();
        assert!(problem.contains("longer than 0.1 s"), "{problem}");
        // The same version is not checked again: the next scan answers at once.
        let started = std::time::Instant::now();
        assert!(!Shelf::scan(&library, &checks).await.apply(&mut show));
        assert!(started.elapsed() < Duration::from_millis(50));
        std::fs::remove_dir_all(library.dir()).ok();
    }
}
