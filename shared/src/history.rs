//! The show's undo history: its recent confirmed versions, each with what changed and when.
//!
//! The versions' contents live on the bridge's disk, one file each; the show carries this list
//! (so it survives a restart with the show file, and every dashboard can offer Undo, Redo and
//! the restore of any version). The show is always at one version, [`History::position`]:
//! Undo goes to the one before it, Redo to the one after, and a new change after an undo drops
//! the versions that were undone, as every editor does.

use std::fmt;

use serde::{Deserialize, Serialize};

use crate::source::SourceChoice;

/// Versions kept; a change beyond it drops the oldest.
pub const MAX_VERSIONS: usize = 100;
/// A version's "what changed" is at most this many characters.
pub const MAX_WHAT_CHARS: usize = 200;

/// One confirmed version of the show.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Version {
    /// Its number, increasing through the show's life (its file's name on the bridge).
    pub id: u64,
    /// When it was confirmed, microseconds since the Unix epoch.
    pub unix_micros: u64,
    /// The change that made it, in the operator's words in English ("slot 3 hidden"): for
    /// logs, files and other programs.
    pub what: String,
    /// The change that made it, for a page to say in its own language (none in a version
    /// kept before there was this field).
    #[serde(default)]
    pub change: Option<Change>,
}

impl Version {
    /// A version made by `change` at `unix_micros`, listed as `id`.
    pub fn of(id: u64, unix_micros: u64, change: Change) -> Self {
        Self {
            id,
            unix_micros,
            what: change.to_string(),
            change: Some(change),
        }
    }
}

/// What changed the show into a version: what Undo takes back.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum Change {
    /// The show as it was before its first kept change.
    First,
    /// Slot N's model (from 1; none: the default avatar).
    SlotModel {
        /// From 1.
        slot: u16,
        /// The model's file, or none for the default avatar.
        model: Option<String>,
    },
    /// Slot N shown or hidden.
    SlotShown {
        /// From 1.
        slot: u16,
        /// Shown (true) or hidden.
        shown: bool,
    },
    /// Slot N's skeleton view on or off.
    SlotSkeleton {
        /// From 1.
        slot: u16,
        /// On or off.
        on: bool,
    },
    /// Slot N's size, place or colour.
    SlotLook(u16),
    /// The position filter.
    Filter,
    /// How performers are kept on slots.
    Track,
    /// The sensor's placement.
    Calibration,
    /// What feeds the stage.
    Source(SourceChoice),
    /// The VMC output's settings.
    Vmc,
    /// The OSC output's settings.
    OscOut,
    /// The OSC cues coming in.
    OscIn,
    /// An output's look, by name.
    Output(String),
    /// An output removed, by name.
    OutputRemoved(String),
    /// Cue N stored.
    CueStored(u16),
    /// Cue N deleted.
    CueDeleted(u16),
    /// Whether a take keeps each sensor node's stream.
    KeepNodeStreams(bool),
    /// The cameras' mount, measured.
    CamerasMeasured,
    /// The sensor nodes, placed by the walk.
    NodesWalked,
    /// The show as it stood before the next change, after GOs (or Back) had changed its look
    /// since the last kept version: what Undo of that change goes back to. The cue then on
    /// stage, from 1.
    OnStage(Option<u16>),
}

impl fmt::Display for Change {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let on_off = |on: &bool| if *on { "on" } else { "off" };
        match self {
            Self::First => f.write_str("the show before the first change"),
            Self::SlotModel { slot, model } => write!(
                f,
                "slot {slot}: {}",
                model.as_deref().unwrap_or("the default avatar")
            ),
            Self::SlotShown { slot, shown } => {
                write!(f, "slot {slot} {}", if *shown { "shown" } else { "hidden" })
            }
            Self::SlotSkeleton { slot, on } => write!(f, "slot {slot}: skeleton {}", on_off(on)),
            Self::SlotLook(slot) => write!(f, "slot {slot}: size, place or colour"),
            Self::Filter => f.write_str("smoothing"),
            Self::Track => f.write_str("slot assignment"),
            Self::Calibration => f.write_str("sensor placement"),
            Self::Source(choice) => write!(f, "source: {}", choice.label()),
            Self::Vmc => f.write_str("VMC output"),
            Self::OscOut => f.write_str("OSC output"),
            Self::OscIn => f.write_str("OSC cues in"),
            Self::Output(name) => write!(f, "output {name}"),
            Self::OutputRemoved(name) => write!(f, "output {name} removed"),
            Self::CueStored(number) => write!(f, "cue {number} stored"),
            Self::CueDeleted(number) => write!(f, "cue {number} deleted"),
            Self::KeepNodeStreams(on) => write!(f, "keep node streams {}", on_off(on)),
            Self::CamerasMeasured => f.write_str("cameras measured"),
            Self::NodesWalked => f.write_str("sensor nodes placed by the walk"),
            Self::OnStage(Some(number)) => write!(f, "cue {number} on stage"),
            Self::OnStage(None) => f.write_str("the show as it was on stage"),
        }
    }
}

/// The versions kept, oldest first, and which one the show is at.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct History {
    /// Oldest first, ids increasing.
    pub versions: Vec<Version>,
    /// The index of the version the show is at (0 while there are none).
    pub position: usize,
    /// Why the last change could not be kept for undo (a full disk), until one is kept again.
    pub problem: Option<String>,
}

impl History {
    /// Checks a history as a show file keeps it.
    pub fn validate(&self) -> Result<(), String> {
        if self.versions.len() > MAX_VERSIONS {
            return Err(format!(
                "{} versions is more than a history keeps ({MAX_VERSIONS})",
                self.versions.len()
            ));
        }
        if !self.versions.is_empty() && self.position >= self.versions.len() {
            return Err(format!(
                "the history is at version {} of {}",
                self.position + 1,
                self.versions.len()
            ));
        }
        if self.versions.windows(2).any(|pair| match pair {
            [a, b] => a.id >= b.id,
            _ => false,
        }) {
            return Err("the history's versions are out of order".to_owned());
        }
        if let Some(long) = self
            .versions
            .iter()
            .find(|v| v.what.chars().count() > MAX_WHAT_CHARS)
        {
            return Err(format!("version {} says too much", long.id));
        }
        Ok(())
    }

    /// The version the show is at.
    pub fn current(&self) -> Option<&Version> {
        self.versions.get(self.position)
    }

    /// The version Undo goes back to.
    pub fn undo_target(&self) -> Option<&Version> {
        self.position
            .checked_sub(1)
            .and_then(|before| self.versions.get(before))
    }

    /// The version Redo goes forward to.
    pub fn redo_target(&self) -> Option<&Version> {
        if self.versions.is_empty() {
            return None;
        }
        self.versions.get(self.position + 1)
    }

    /// Where the version `id` is in the list.
    pub fn index_of(&self, id: u64) -> Option<usize> {
        self.versions.iter().position(|v| v.id == id)
    }

    /// The id the next version gets.
    pub fn next_id(&self) -> u64 {
        self.versions.last().map_or(1, |v| v.id + 1)
    }

    /// Keeps `version` as the one after the current one, and the show at it: the versions
    /// after the current one (undone) are dropped, and the oldest beyond [`MAX_VERSIONS`].
    /// Returns the ids no longer kept, whose files can go.
    pub fn record(&mut self, mut version: Version) -> Vec<u64> {
        if let Some(cut) = version.what.char_indices().nth(MAX_WHAT_CHARS) {
            version.what.truncate(cut.0);
        }
        let keep = if self.versions.is_empty() {
            0
        } else {
            self.position + 1
        };
        let mut dropped: Vec<u64> = self.versions.drain(keep..).map(|v| v.id).collect();
        self.versions.push(version);
        let over = self.versions.len().saturating_sub(MAX_VERSIONS);
        dropped.extend(self.versions.drain(..over).map(|v| v.id));
        self.position = self.versions.len() - 1;
        self.problem = None;
        dropped
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A version keeps its English words beside the change, and a version of a show file from
    /// before there were changes (no `change`) still reads.
    #[test]
    fn a_version_says_its_change_in_english_and_an_old_one_still_reads() {
        let version = Version::of(
            7,
            1,
            Change::SlotShown {
                slot: 3,
                shown: false,
            },
        );
        assert_eq!(version.what, "slot 3 hidden");
        let old: Version =
            serde_json::from_str(r#"{"id":7,"unix_micros":1,"what":"slot 3 hidden"}"#)
                .expect("an old version");
        assert_eq!(old.change, None);
        assert_eq!(old.what, version.what);
    }

    fn version(id: u64, what: &str) -> Version {
        Version {
            id,
            unix_micros: id * 1_000_000,
            what: what.to_owned(),
            change: None,
        }
    }

    #[test]
    fn undo_and_redo_walk_the_versions_and_a_new_change_drops_the_undone_ones() {
        let mut history = History::default();
        assert_eq!(history.undo_target(), None);
        assert_eq!(history.redo_target(), None);
        assert!(history.record(version(1, "start")).is_empty());
        assert!(history.record(version(2, "slot 1 hidden")).is_empty());
        assert!(history.record(version(3, "cue 2 deleted")).is_empty());
        assert_eq!(history.current().map(|v| v.id), Some(3));
        assert_eq!(history.undo_target().map(|v| v.id), Some(2));
        assert_eq!(history.redo_target(), None);

        history.position = 1; // an undo
        assert_eq!(history.undo_target().map(|v| v.id), Some(1));
        assert_eq!(history.redo_target().map(|v| v.id), Some(3));
        history.validate().unwrap();

        // A new change after the undo: version 3 is gone, the new one follows 2.
        assert_eq!(history.record(version(4, "slot 2 model")), vec![3]);
        let ids: Vec<u64> = history.versions.iter().map(|v| v.id).collect();
        assert_eq!(ids, vec![1, 2, 4]);
        assert_eq!(history.position, 2);
        assert_eq!(history.next_id(), 5);
    }

    #[test]
    fn the_oldest_versions_go_beyond_the_bound_and_long_words_are_cut() {
        let mut history = History::default();
        let mut dropped = Vec::new();
        for id in 1..=(MAX_VERSIONS as u64 + 3) {
            dropped.extend(history.record(version(id, "change")));
        }
        assert_eq!(dropped, vec![1, 2, 3]);
        assert_eq!(history.versions.len(), MAX_VERSIONS);
        assert_eq!(history.position, MAX_VERSIONS - 1);
        history.validate().unwrap();

        history.record(version(1_000, &"ä".repeat(MAX_WHAT_CHARS + 50)));
        assert_eq!(
            history.current().map(|v| v.what.chars().count()),
            Some(MAX_WHAT_CHARS)
        );
    }

    #[test]
    fn a_damaged_history_is_refused() {
        let mut history = History::default();
        history.record(version(1, "a"));
        history.record(version(2, "b"));
        history.position = 2;
        assert!(history.validate().is_err());
        history.position = 1;
        history.versions.swap(0, 1);
        assert!(history.validate().is_err());
    }
}
