//! The libraries' files as the operator manages them: where each is used, and the checks of a
//! rename or a delete (refused with the reason while a slot, a cue, an output, the source or the
//! recording uses the file). The bridge moves the files; this decides.

use std::fmt;

use serde::{Deserialize, Serialize};

use crate::names::{validate_model_name, validate_set_name, validate_take_name};
use crate::said;
use crate::said::Said;
use crate::show::{CommandError, Effect, ShowState};

/// One of the show's libraries.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum LibraryName {
    /// Avatars: glTF, GLB, VRM.
    Models,
    /// Recordings to replay.
    Takes,
    /// Scenery.
    Sets,
}

impl LibraryName {
    /// Every library.
    pub const ALL: [Self; 3] = [Self::Models, Self::Takes, Self::Sets];

    /// Its folder in the data folder, as the bridge names it.
    pub fn folder(self) -> &'static str {
        match self {
            Self::Models => "models",
            Self::Takes => "takes",
            Self::Sets => "sets",
        }
    }

    /// Checks `name` as a file of this library.
    pub fn validate_name(self, name: &str) -> Result<(), String> {
        match self {
            Self::Models => validate_model_name(name),
            Self::Takes => validate_take_name(name),
            Self::Sets => validate_set_name(name),
        }
    }
}

/// A file's extension, lower case (what decides how it is read).
fn extension(name: &str) -> String {
    name.rsplit_once('.')
        .map(|(_, ext)| ext.to_ascii_lowercase())
        .unwrap_or_default()
}

/// Something in the show that uses a library file.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum FileUse {
    /// The model of slot N (from 1).
    Slot(usize),
    /// A stored cue, by number (from 1) and name.
    Cue {
        /// From 1.
        number: usize,
        /// The cue's name.
        name: String,
    },
    /// The set of this output.
    Output(String),
    /// The take being replayed.
    Source,
    /// The take being recorded.
    Recording,
    /// The take being fused again.
    FusingAgain,
}

impl fmt::Display for FileUse {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        self.said().fmt(f)
    }
}

impl FileUse {
    /// What it says to the operator: "slot 3", "cue 2 Forest".
    pub fn said(&self) -> Said {
        match self {
            Self::Slot(number) => said!("bridge-use-slot", number = *number),
            Self::Cue { number, name } => said!("bridge-use-cue", number = *number, name = name),
            Self::Output(name) => said!("bridge-use-output", name = name),
            Self::Source => said!("bridge-use-source"),
            Self::Recording => said!("bridge-use-recording"),
            Self::FusingAgain => said!("bridge-use-fusing"),
        }
    }

    /// The uses as one list to say: "slot 3, cue 2 Forest".
    pub fn said_list(uses: &[Self]) -> Vec<Said> {
        uses.iter().map(Self::said).collect()
    }

    /// The uses as one English phrase: "slot 3, cue 2 Forest".
    pub fn list(uses: &[Self]) -> String {
        uses.iter()
            .map(ToString::to_string)
            .collect::<Vec<_>>()
            .join(", ")
    }
}

impl ShowState {
    /// The files of `library` with their sizes, in the show's listing order.
    pub fn library_files(&self, library: LibraryName) -> Vec<(&str, u64)> {
        match library {
            LibraryName::Models => self
                .models
                .iter()
                .map(|m| (m.name.as_str(), m.size_bytes))
                .collect(),
            LibraryName::Takes => self
                .takes
                .iter()
                .map(|t| (t.name.as_str(), t.size_bytes))
                .collect(),
            LibraryName::Sets => self
                .sets
                .iter()
                .map(|s| (s.name.as_str(), s.size_bytes))
                .collect(),
        }
    }

    /// Where `name` of `library` is used (each says itself in the operator's words in English:
    /// "slot 3", "cue 2 Forest"; the dashboard says them in its language).
    pub fn uses_of(&self, library: LibraryName, name: &str) -> Vec<FileUse> {
        let mut uses = Vec::new();
        match library {
            LibraryName::Models => {
                for (i, slot) in self.slots.iter().enumerate() {
                    if slot.model.as_deref() == Some(name) {
                        uses.push(FileUse::Slot(i + 1));
                    }
                }
                for (i, cue) in self.cues.cues.iter().enumerate() {
                    if cue.slots.iter().any(|s| s.model.as_deref() == Some(name)) {
                        uses.push(FileUse::Cue {
                            number: i + 1,
                            name: cue.name.clone(),
                        });
                    }
                }
            }
            LibraryName::Sets => {
                for output in self.stage_outputs.all() {
                    if output.set.as_deref() == Some(name) {
                        uses.push(FileUse::Output(output.name.clone()));
                    }
                }
                for (i, cue) in self.cues.cues.iter().enumerate() {
                    if cue.outputs.iter().any(|o| o.set.as_deref() == Some(name)) {
                        uses.push(FileUse::Cue {
                            number: i + 1,
                            name: cue.name.clone(),
                        });
                    }
                }
            }
            LibraryName::Takes => {
                if let crate::source::SourceChoice::Take { file, .. } = &self.source
                    && file == name
                {
                    uses.push(FileUse::Source);
                }
                if self.recording.as_ref().is_some_and(|r| r.file == name) {
                    uses.push(FileUse::Recording);
                }
                if let Some(crate::nodes::FuseAgainStatus::Fusing { take }) = &self.fuse_again
                    && take == name
                {
                    uses.push(FileUse::FusingAgain);
                }
            }
        }
        uses
    }

    /// Checks that `name` is a file of `library` that nothing uses.
    fn unused_file(
        &self,
        library: LibraryName,
        name: &str,
        doing: &str,
    ) -> Result<(), CommandError> {
        library
            .validate_name(name)
            .map_err(CommandError::out_of_range)?;
        if !self.library_files(library).iter().any(|(n, _)| *n == name) {
            return Err(CommandError::NotNow(said!(
                "bridge-no-file",
                library = library.folder(),
                name = name
            )));
        }
        let uses = self.uses_of(library, name);
        if !uses.is_empty() {
            return Err(CommandError::NotNow(said!(
                "bridge-file-in-use",
                name = name,
                doing = doing,
                uses = FileUse::said_list(&uses)
            )));
        }
        Ok(())
    }

    /// Checks a delete; the listing loses the file (the bridge moves it aside).
    pub(crate) fn delete_file(
        &mut self,
        library: LibraryName,
        name: &str,
    ) -> Result<Effect, CommandError> {
        self.unused_file(library, name, "deleted")?;
        match library {
            LibraryName::Models => self.models.retain(|m| m.name != name),
            LibraryName::Takes => self.takes.retain(|t| t.name != name),
            LibraryName::Sets => self.sets.retain(|s| s.name != name),
        }
        Ok(Effect::DeleteFile {
            library,
            name: name.to_owned(),
        })
    }

    /// Checks a rename (the same kind of file, a name not taken); the listing has the new name.
    pub(crate) fn rename_file(
        &mut self,
        library: LibraryName,
        from: &str,
        to: &str,
    ) -> Result<Effect, CommandError> {
        self.unused_file(library, from, "renamed")?;
        library
            .validate_name(to)
            .map_err(CommandError::out_of_range)?;
        if extension(from) != extension(to) {
            return Err(CommandError::OutOfRange(said!(
                "bridge-rename-extension",
                from = from,
                to = to,
                extension = extension(from)
            )));
        }
        if self
            .library_files(library)
            .iter()
            .any(|(n, _)| n.eq_ignore_ascii_case(to))
        {
            return Err(CommandError::NotNow(said!(
                "bridge-name-taken",
                library = library.folder(),
                name = to
            )));
        }
        let rename = |name: &mut String| {
            if name == from {
                to.clone_into(name);
            }
        };
        match library {
            LibraryName::Models => {
                self.models.iter_mut().for_each(|m| rename(&mut m.name));
                self.models.sort_by(|a, b| a.name.cmp(&b.name));
            }
            LibraryName::Takes => {
                self.takes.iter_mut().for_each(|t| rename(&mut t.name));
                self.takes.sort_by(|a, b| a.name.cmp(&b.name));
            }
            LibraryName::Sets => {
                self.sets.iter_mut().for_each(|s| rename(&mut s.name));
                self.sets.sort_by(|a, b| a.name.cmp(&b.name));
            }
        }
        Ok(Effect::RenameFile {
            library,
            from: from.to_owned(),
            to: to.to_owned(),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::show::{Command, ModelInfo};

    fn show_with(models: &[&str]) -> ShowState {
        ShowState {
            models: models
                .iter()
                .map(|n| ModelInfo {
                    name: (*n).to_owned(),
                    size_bytes: 10,
                    problem: None,
                })
                .collect(),
            ..ShowState::default()
        }
    }

    fn refused(show: &mut ShowState, command: &Command) -> String {
        let before = show.clone();
        let err = show.apply(command).expect_err("refused").to_string();
        assert_eq!(*show, before, "{command:?} changed the show");
        err
    }

    #[test]
    fn a_file_in_use_is_neither_deleted_nor_renamed_and_says_where() {
        let mut show = show_with(&["robot.glb", "spare.vrm"]);
        show.apply(&Command::SetModel {
            slot: 2,
            model: Some("robot.glb".to_owned()),
        })
        .unwrap();
        let cue = show.cue_of_now("Forest", 1.0);
        show.cues.cues.push(cue);
        show.apply(&Command::SetModel {
            slot: 2,
            model: None,
        })
        .unwrap();
        assert_eq!(
            FileUse::list(&show.uses_of(LibraryName::Models, "robot.glb")),
            "cue 1 Forest"
        );
        show.apply(&Command::SetModel {
            slot: 0,
            model: Some("robot.glb".to_owned()),
        })
        .unwrap();
        let delete = Command::DeleteFile {
            library: LibraryName::Models,
            name: "robot.glb".to_owned(),
        };
        let err = refused(&mut show, &delete);
        assert!(err.contains("slot 1, cue 1 Forest uses it"), "{err}");
        let rename = Command::RenameFile {
            library: LibraryName::Models,
            from: "robot.glb".to_owned(),
            to: "android.glb".to_owned(),
        };
        assert!(refused(&mut show, &rename).contains("cannot be renamed"));
        // Gone from the listing once deleted; a file not there is said.
        let spare = Command::DeleteFile {
            library: LibraryName::Models,
            name: "spare.vrm".to_owned(),
        };
        assert_eq!(
            show.apply(&spare),
            Ok(Effect::DeleteFile {
                library: LibraryName::Models,
                name: "spare.vrm".to_owned()
            })
        );
        assert_eq!(show.library_files(LibraryName::Models), [("robot.glb", 10)]);
        assert!(refused(&mut show, &spare).contains("there is no model"));
    }

    #[test]
    fn a_rename_keeps_the_kind_of_file_and_takes_no_name_in_use() {
        let mut show = show_with(&["a.glb", "b.glb"]);
        let rename = |to: &str| Command::RenameFile {
            library: LibraryName::Models,
            from: "a.glb".to_owned(),
            to: to.to_owned(),
        };
        assert!(refused(&mut show, &rename("a.vrm")).contains("must end in .glb"));
        assert!(refused(&mut show, &rename("B.glb")).contains("already"));
        assert!(
            refused(&mut show, &rename("../x.glb")).contains(".."),
            "a path"
        );
        show.apply(&rename("zebra.glb")).unwrap();
        let names: Vec<&str> = show
            .library_files(LibraryName::Models)
            .iter()
            .map(|(n, _)| *n)
            .collect();
        assert_eq!(names, ["b.glb", "zebra.glb"]);
    }

    #[test]
    fn the_take_replayed_or_recorded_is_in_use() {
        let mut show = ShowState {
            takes: vec![crate::source::TakeInfo {
                name: "rehearsal.take".to_owned(),
                size_bytes: 1,
                frames: 1,
                duration_s: 1.0,
                problem: None,
                node_streams: Vec::new(),
            }],
            ..ShowState::default()
        };
        show.recording = Some(crate::show::RecordingStatus {
            file: "rehearsal.take".to_owned(),
            started_unix_micros: 0,
        });
        assert_eq!(
            show.uses_of(LibraryName::Takes, "rehearsal.take"),
            [FileUse::Recording]
        );
        let delete = Command::DeleteFile {
            library: LibraryName::Takes,
            name: "rehearsal.take".to_owned(),
        };
        refused(&mut show, &delete);
        // Show mode locks the libraries.
        show.recording = None;
        show.mode = crate::show_mode::ShowMode::Show;
        assert_eq!(
            show.apply(&delete),
            Err(CommandError::Locked),
            "deleted in show mode"
        );
    }
}
