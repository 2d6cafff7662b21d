//! The show's kept versions on disk: `DATA/history/<id>.json`, one per confirmed change, each
//! written atomically as the show file is. The list of them (what changed, when, which one the
//! show is at) is in the show itself ([`shared::history::History`]); this is their content.

use std::fs::{self, File};
use std::io::Read as _;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};

use serde::{Deserialize, Serialize};
use shared::history::{Change, History, Version};
use shared::show::ShowState;

use super::store::{StoreError, write_atomically};

/// The first field of every version file.
const FORMAT: &str = "kehastus-show-version";
const FORMAT_VERSION: u32 = 1;
/// A version holds settings only (no libraries): far below this.
const MAX_VERSION_FILE_BYTES: u64 = 16 * 1024 * 1024;
/// A change of the same thing within this long of the last one (a slider dragged, a name
/// typed) goes into the last version instead of a new one, so one gesture is one undo and
/// does not push the history's older versions out.
const SAME_GESTURE_MICROS: u64 = 2_000_000;
/// At most this many files of the folder are looked at when pruning orphans.
const MAX_FILES_LOOKED_AT: usize = 10_000;

/// What a version file holds.
#[derive(Debug, Serialize, Deserialize)]
struct VersionFile {
    format: String,
    format_version: u32,
    id: u64,
    show: ShowState,
}

/// The folder of kept versions.
#[derive(Clone, Debug)]
pub struct VersionStore {
    dir: PathBuf,
    /// The version last written, by id: what the show's current version holds, without
    /// reading its file back at every change.
    last_written: Arc<Mutex<Option<(u64, ShowState)>>>,
}

impl VersionStore {
    /// The versions in `dir`.
    pub fn new(dir: PathBuf) -> Self {
        Self {
            dir,
            last_written: Arc::default(),
        }
    }

    /// Whether `show` is still as its version `id` holds it (false when a GO changed its look
    /// since); true when that version cannot be read (then nothing more is kept for it).
    fn still_at(&self, id: u64, show: &ShowState) -> bool {
        let cached = self.last_written.lock().ok().and_then(|last| {
            last.as_ref()
                .filter(|(at, _)| *at == id)
                .map(|(_, s)| s.clone())
        });
        match cached.map_or_else(|| self.read(id), Ok) {
            Ok(kept) => show.is_at_version(&kept),
            Err(err) => {
                tracing::warn!("version {id} cannot be compared with the show: {err}");
                true
            }
        }
    }

    fn path(&self, id: u64) -> PathBuf {
        self.dir.join(format!("{id:08}.json"))
    }

    /// Keeps `show`'s settings as version `id`.
    pub fn write(&self, id: u64, show: &ShowState) -> Result<(), StoreError> {
        let file = VersionFile {
            format: FORMAT.to_owned(),
            format_version: FORMAT_VERSION,
            id,
            show: show.version(),
        };
        let path = self.path(id);
        let text = serde_json::to_vec_pretty(&file).map_err(|e| StoreError::Io {
            path: path.clone(),
            source: std::io::Error::other(e),
        })?;
        write_atomically(&path, &text)?;
        if let Ok(mut last) = self.last_written.lock() {
            *last = Some((id, file.show));
        }
        Ok(())
    }

    /// Reads version `id` back, checked as a show file is.
    pub fn read(&self, id: u64) -> Result<ShowState, StoreError> {
        let path = self.path(id);
        let unreadable = |reason: String| StoreError::Unreadable {
            path: path.clone(),
            reason,
        };
        let mut bytes = Vec::new();
        File::open(&path)
            .and_then(|file| {
                file.take(MAX_VERSION_FILE_BYTES + 1)
                    .read_to_end(&mut bytes)
            })
            .map_err(|source| StoreError::Io {
                path: path.clone(),
                source,
            })?;
        if bytes.len() as u64 > MAX_VERSION_FILE_BYTES {
            return Err(unreadable(format!(
                "it is more than a version can be ({MAX_VERSION_FILE_BYTES} bytes)"
            )));
        }
        let file: VersionFile =
            serde_json::from_slice(&bytes).map_err(|e| unreadable(e.to_string()))?;
        if file.format != FORMAT || file.format_version != FORMAT_VERSION || file.id != id {
            return Err(unreadable(format!(
                "format {:?} version {} id {}, expected {FORMAT:?} version {FORMAT_VERSION} id {id}",
                file.format, file.format_version, file.id
            )));
        }
        file.show.validate().map_err(unreadable)?;
        Ok(file.show)
    }

    /// Keeps the change from `before` to `next` (made by `change`) as a new version, the
    /// show then at it; the first change keeps the show before it too, so it can be undone.
    /// Nothing is kept when the settings did not change. A version that cannot be written (a
    /// full disk) is not listed, and the history says so until one is kept again.
    pub fn keep(&self, before: &ShowState, next: &mut ShowState, change: Change, unix_micros: u64) {
        if next.version() == before.version() {
            return;
        }
        if next.history.versions.is_empty() {
            let id = next.history.next_id();
            if let Err(err) = self.write(id, before) {
                self.cannot_keep(&mut next.history, &err);
                return;
            }
            next.history
                .record(Version::of(id, unix_micros, Change::First));
        } else if let Some(current) = next.history.current()
            && !self.still_at(current.id, before)
        {
            // GOs changed the look since the show's version was kept: keep the show as it
            // stands, so that Undo of this change goes back to it and not to before the GOs.
            let id = next.history.next_id();
            let on_stage = before.cues.current.map(|i| i.saturating_add(1));
            if let Err(err) = self.write(id, before) {
                self.cannot_keep(&mut next.history, &err);
                return;
            }
            let dropped =
                next.history
                    .record(Version::of(id, unix_micros, Change::OnStage(on_stage)));
            for id in dropped {
                fs::remove_file(self.path(id)).ok();
            }
        }
        // The same gesture as the last version, nothing undone since: that version becomes
        // this one (its file rewritten), keeping the one before it as Undo's target.
        let position = next.history.position;
        let last = next.history.versions.len().saturating_sub(1);
        if position == last
            && position > 0
            && let Some(current) = next.history.versions.get(position)
            && current.change.as_ref() == Some(&change)
            && unix_micros.saturating_sub(current.unix_micros) < SAME_GESTURE_MICROS
        {
            let id = current.id;
            match self.write(id, next) {
                Ok(()) => {
                    if let Some(current) = next.history.versions.get_mut(position) {
                        current.unix_micros = unix_micros;
                    }
                }
                Err(err) => self.cannot_keep(&mut next.history, &err),
            }
            return;
        }
        let id = next.history.next_id();
        if let Err(err) = self.write(id, next) {
            self.cannot_keep(&mut next.history, &err);
            return;
        }
        let dropped = next.history.record(Version::of(id, unix_micros, change));
        for id in dropped {
            fs::remove_file(self.path(id)).ok();
        }
    }

    fn cannot_keep(&self, history: &mut History, err: &StoreError) {
        tracing::error!("a change could not be kept for undo: {err}");
        history.problem = Some(format!("the last change cannot be undone: {err}"));
    }

    /// Removes the version files `history` does not list (left by a crash between a version's
    /// file and the show file that lists it, or by a show file set aside).
    pub fn prune(&self, history: &History) {
        let Ok(entries) = fs::read_dir(&self.dir) else {
            return;
        };
        for entry in entries.flatten().take(MAX_FILES_LOOKED_AT) {
            let path = entry.path();
            if let Some(id) = version_id(&path)
                && history.index_of(id).is_none()
            {
                fs::remove_file(&path).ok();
            }
        }
    }
}

/// The id of a version file's name (`00000042.json`), `None` for any other file.
fn version_id(path: &Path) -> Option<u64> {
    let name = path.file_name()?.to_str()?;
    let digits = name.strip_suffix(".json")?;
    if digits.len() != 8 || !digits.chars().all(|c| c.is_ascii_digit()) {
        return None;
    }
    digits.parse().ok()
}

#[cfg(test)]
mod tests {
    use super::*;
    use shared::show::Command;

    fn temp_dir(name: &str) -> PathBuf {
        let dir =
            std::env::temp_dir().join(format!("kehastus-history-{name}-{}", std::process::id()));
        fs::remove_dir_all(&dir).ok();
        dir
    }

    #[test]
    fn a_change_is_kept_with_the_show_before_it_and_read_back() {
        let dir = temp_dir("keep");
        let store = VersionStore::new(dir.clone());
        let before = ShowState::default();
        let mut next = before.clone();
        let hide = Command::SetVisible {
            slot: 1,
            visible: false,
        };
        next.apply(&hide).unwrap();
        store.keep(&before, &mut next, hide.undo_change().unwrap(), 5);
        let ids: Vec<u64> = next.history.versions.iter().map(|v| v.id).collect();
        assert_eq!(ids, vec![1, 2]);
        assert_eq!(next.history.position, 1);
        assert_eq!(store.read(1).unwrap(), before.version());
        assert!(!store.read(2).unwrap().slots[1].visible);

        // No change, no version.
        let same = next.clone();
        store.keep(&same, &mut next, Change::Filter, 6);
        assert_eq!(next.history.versions.len(), 2);

        // A file that is not a version, or another version's, is refused.
        fs::write(dir.join("00000002.json"), "{}").unwrap();
        assert!(matches!(store.read(2), Err(StoreError::Unreadable { .. })));
        fs::copy(dir.join("00000001.json"), dir.join("00000002.json")).unwrap();
        assert!(store.read(2).unwrap_err().to_string().contains("id 1"));
        assert!(matches!(store.read(9), Err(StoreError::Io { .. })));

        // Orphans go, listed versions and other files stay.
        fs::write(dir.join("00000077.json"), "{}").unwrap();
        fs::write(dir.join("notes.txt"), "mine").unwrap();
        store.prune(&next.history);
        assert!(!dir.join("00000077.json").exists());
        assert!(dir.join("00000001.json").exists() && dir.join("notes.txt").exists());
        fs::remove_dir_all(&dir).ok();
    }

    /// The operator's wrong tap in a show run by cues: Undo goes back to the cue's look, not to
    /// the show before the GOs; what the moment decides (a blackout) keeps nothing more.
    #[test]
    fn a_change_after_a_go_keeps_the_look_the_go_made_for_its_undo() {
        let dir = temp_dir("on-stage");
        let store = VersionStore::new(dir.clone());
        let mut show = ShowState::default();
        for name in ["Open", "Forest", "Storm"] {
            let cue = show.cue_of_now(name, 1.0);
            show.cues.cues.push(cue);
        }
        let change = |show: &mut ShowState, command: Command, at: u64| {
            let before = show.clone();
            show.apply(&command).unwrap();
            store.keep(&before, show, command.undo_change().unwrap(), at);
        };
        change(
            &mut show,
            Command::SetSkeleton {
                slot: 2,
                skeleton: true,
            },
            1_000_000,
        );
        assert_eq!(show.history.versions.len(), 2);
        // A GO (not a change Undo takes back) gives slot 1 a model and runs cue 3.
        show.slots[0].model = Some("pink.glb".to_owned());
        show.cues.current = Some(2);
        show.blackout = true;
        let after_go = show.version();
        let hide = Command::SetVisible {
            slot: 0,
            visible: false,
        };
        change(&mut show, hide, 9_000_000);
        let changes: Vec<_> = show
            .history
            .versions
            .iter()
            .map(|v| v.what.clone())
            .collect();
        assert_eq!(
            changes,
            [
                "the show before the first change",
                "slot 3: skeleton on",
                "cue 3 on stage",
                "slot 1 hidden"
            ]
        );
        let undo = show.history.undo_target().unwrap();
        assert_eq!(store.read(undo.id).unwrap(), after_go);
        // Only the moment changed (the blackout off, another cue on stage): no more versions.
        show.blackout = false;
        show.cues.current = Some(1);
        show.cues.fade_s = 1.0;
        let shown = Command::SetVisible {
            slot: 0,
            visible: true,
        };
        change(&mut show, shown, 20_000_000);
        assert_eq!(show.history.versions.len(), 5, "{:?}", show.history);
        // A store started again (a restart) compares with the file: the show as its version
        // holds it keeps one version more, a show a GO moved since keeps two.
        let skeleton_off = |show: &ShowState| {
            let mut next = show.clone();
            next.slots[2].skeleton = false;
            next
        };
        let mut next = skeleton_off(&show);
        VersionStore::new(dir.clone()).keep(&show, &mut next, Change::Filter, 30_000_000);
        assert_eq!(next.history.versions.len(), 6);
        let mut moved = show.clone();
        moved.slots[0].model = None;
        let mut next = skeleton_off(&moved);
        VersionStore::new(dir.clone()).keep(&moved, &mut next, Change::Filter, 40_000_000);
        assert_eq!(next.history.versions.len(), 7, "{:?}", next.history);
        fs::remove_dir_all(&dir).ok();
    }

    #[test]
    fn a_dragged_slider_is_one_version_and_a_pause_makes_another() {
        let dir = temp_dir("gesture");
        let store = VersionStore::new(dir.clone());
        let mut show = ShowState::default();
        let set = |frames: u8, at_micros: u64, show: &mut ShowState| {
            let before = show.clone();
            show.filter.moving_average_frames = frames;
            store.keep(&before, show, Change::Filter, at_micros);
        };
        // One drag: twenty changes, 50 ms apart.
        for (i, frames) in (2..22).enumerate() {
            set(frames, 1_000_000 + i as u64 * 50_000, &mut show);
        }
        assert_eq!(show.history.versions.len(), 2, "{:?}", show.history);
        assert_eq!(store.read(2).unwrap().filter.moving_average_frames, 21);
        assert_eq!(
            store.read(1).unwrap().filter,
            shared::filter::FilterSettings::default()
        );
        // After a pause, the next drag is a version of its own.
        set(5, 10_000_000, &mut show);
        assert_eq!(show.history.versions.len(), 3);
        // Another kind of change is always a version of its own.
        let before = show.clone();
        show.slots[0].visible = false;
        store.keep(
            &before,
            &mut show,
            Change::SlotShown {
                slot: 1,
                shown: false,
            },
            10_100_000,
        );
        assert_eq!(show.history.versions.len(), 4);
        fs::remove_dir_all(&dir).ok();
    }

    #[test]
    fn a_version_that_cannot_be_written_is_not_listed_and_is_said() {
        let dir = temp_dir("full");
        // A file where the folder should be: nothing can be written under it.
        fs::create_dir_all(dir.parent().unwrap()).unwrap();
        fs::write(&dir, "in the way").unwrap();
        let store = VersionStore::new(dir.clone());
        let before = ShowState::default();
        let mut next = before.clone();
        next.blackout = true;
        next.filter.moving_average_frames = 3;
        store.keep(&before, &mut next, Change::Filter, 1);
        assert!(next.history.versions.is_empty());
        assert!(
            next.history
                .problem
                .as_deref()
                .is_some_and(|p| p.contains("cannot be undone")),
            "{:?}",
            next.history.problem
        );
        fs::remove_file(&dir).ok();
    }
}
