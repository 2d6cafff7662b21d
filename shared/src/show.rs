//! The show state the bridge owns and the commands that change it.
//!
//! [`ShowState::apply`] is the one place a command is checked and applied: a command that fails
//! validation returns a [`CommandError`] (a sentence for the operator) and leaves the state as it
//! was. Side effects outside the state (swapping performers, starting a recording) come back as
//! an [`Effect`] for the bridge to carry out.

use std::fmt;

use serde::{Deserialize, Serialize};

use crate::cue::{Cue, CueError, CueList, CueSlot, CueTarget};
use crate::filter::FilterSettings;
use crate::frame::SLOT_COUNT;
use crate::library_files::LibraryName;
use crate::look::{SlotLook, StageOutput, StageOutputs};
use crate::names::{validate_model_name, validate_set_name};
use crate::said;
use crate::said::Said;
use crate::show_mode::ShowMode;
use crate::source::{SourceChoice, TakeInfo, Transport};
use crate::track::TrackSettings;

/// What the operator chose for one avatar slot.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SlotSettings {
    /// A file of the model library, or `None` for the default mannequin in the slot's colour.
    pub model: Option<String>,
    /// Whether the avatar is drawn at all (the operator's hide/show).
    pub visible: bool,
    /// Whether the skeleton view is drawn for this slot.
    pub skeleton: bool,
    /// A tracking id kept on this slot whatever the tracker would do.
    pub pinned_tracking_id: Option<u64>,
    /// Scale, offset, tint, label (shows saved before there were looks: as they were drawn,
    /// but without the label).
    #[serde(default)]
    pub look: SlotLook,
}

impl Default for SlotSettings {
    fn default() -> Self {
        Self {
            model: None,
            visible: true,
            skeleton: false,
            pinned_tracking_id: None,
            look: SlotLook::default(),
        }
    }
}

/// Where the sensor is, as the operator set it.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct CalibrationSettings {
    /// Level the scene with the floor plane the sensor reports (height and tilt from it).
    pub use_floor_plane: bool,
    /// Sensor height above the floor when no floor plane is used, metres (0..=5).
    pub sensor_height_m: f32,
    /// Turn of the scene about the vertical, degrees (−180..=180).
    pub yaw_deg: f32,
    /// Shift of the scene, metres in stage space (each within ±20).
    pub offset_m: [f32; 3],
    /// Show the performers as in a mirror.
    pub mirror: bool,
}

impl Default for CalibrationSettings {
    fn default() -> Self {
        Self {
            use_floor_plane: true,
            sensor_height_m: 1.0,
            yaw_deg: 0.0,
            offset_m: [0.0; 3],
            mirror: false,
        }
    }
}

impl CalibrationSettings {
    /// Checks every value against its range.
    pub fn validate(&self) -> Result<(), String> {
        let checks = [
            ("sensor height", self.sensor_height_m, 0.0, 5.0),
            ("yaw", self.yaw_deg, -180.0, 180.0),
            ("offset x", self.offset_m[0], -20.0, 20.0),
            ("offset y", self.offset_m[1], -20.0, 20.0),
            ("offset z", self.offset_m[2], -20.0, 20.0),
        ];
        for (name, value, min, max) in checks {
            if !(value.is_finite() && (min..=max).contains(&value)) {
                return Err(format!(
                    "{name} must be between {min} and {max}, not {value}"
                ));
            }
        }
        Ok(())
    }
}

/// A file in the model library.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct ModelInfo {
    /// The file name, which is also its name in commands and its URL under `/models/`.
    pub name: String,
    /// Its size, bytes.
    pub size_bytes: u64,
    /// Why it cannot be used, if the bridge found it broken (a file copied into the folder by
    /// hand; uploads are checked before they are accepted).
    pub problem: Option<String>,
}

/// A file in the sets (scenery) library.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct SetInfo {
    /// The file name, which is also its name in commands and its URL under `/sets/`.
    pub name: String,
    /// Its size, bytes.
    pub size_bytes: u64,
    /// Its triangles (0 when it cannot be used).
    pub triangles: u32,
    /// Why it cannot be used, if the bridge found it broken.
    pub problem: Option<String>,
}

/// A recording in progress.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct RecordingStatus {
    /// The take's file name in the bridge's takes folder.
    pub file: String,
    /// When it started, microseconds since the Unix epoch.
    pub started_unix_micros: u64,
}

/// Everything about the show that the operator decides, owned by the bridge.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct ShowState {
    /// Bumped by every change, so clients can tell states apart.
    pub revision: u64,
    /// Per avatar slot.
    pub slots: [SlotSettings; SLOT_COUNT],
    /// Smoothing.
    pub filter: FilterSettings,
    /// Slot assignment.
    pub track: TrackSettings,
    /// Sensor placement.
    pub calibration: CalibrationSettings,
    /// The recording in progress, if any.
    pub recording: Option<RecordingStatus>,
    /// The model library, sorted by name (the bridge fills this from its folder).
    pub models: Vec<ModelInfo>,
    /// What feeds the stage (shows saved before there was a choice play the demo).
    #[serde(default)]
    pub source: SourceChoice,
    /// The recordings in the takes folder, sorted by name (the bridge fills this).
    #[serde(default)]
    pub takes: Vec<TakeInfo>,
    /// Set while the last change could not be saved (a full disk): why. The change is on stage
    /// but would be lost in a restart; the bridge keeps trying to save it.
    #[serde(default)]
    pub unsaved: Option<String>,
    /// Why the last recording stopped by itself (the disk filled), and what its take keeps; or
    /// why a node's stream is not being kept beside the recording under way. Cleared when the
    /// next one starts. Not kept in the show file.
    #[serde(default)]
    pub recording_failed: Option<String>,
    /// The cameras' "stand still" helper: under way, or its last result. Not kept in the show
    /// file.
    #[serde(default)]
    pub camera_measure: Option<crate::camera::MeasureStatus>,
    /// The outputs beside the stage's stream (VMC…); shows saved before there were any send
    /// nothing.
    #[serde(default)]
    pub outputs: crate::output::OutputSettings,
    /// OSC cues from other tools (QLab…); shows saved before there were any take none.
    #[serde(default)]
    pub osc_in: crate::control::OscInSettings,
    /// The stage outputs (projectors…), `main` first; shows saved before there were any have
    /// `main` alone.
    #[serde(default)]
    pub stage_outputs: StageOutputs,
    /// The cue list; shows saved before there were cues have none.
    #[serde(default)]
    pub cues: CueList,
    /// The sets library, sorted by name (the bridge fills this from its folder).
    #[serde(default)]
    pub sets: Vec<SetInfo>,
    /// Where the sensor nodes stand (the walk calibration); shows saved before there were
    /// nodes have none placed.
    #[serde(default)]
    pub nodes: crate::nodes::NodeSetup,
    /// The nodes' walk calibration: under way, or its last result. Not kept in the show file.
    #[serde(default)]
    pub node_walk: Option<crate::nodes::WalkStatus>,
    /// Blackout: every avatar faded out on every output, whatever the slots and cues say, until
    /// the operator brings them back. Kept in the show file, so a restart stays dark.
    #[serde(default)]
    pub blackout: bool,
    /// A take's node streams fused again: under way, or the last result. Not kept in the show
    /// file.
    #[serde(default)]
    pub fuse_again: Option<crate::nodes::FuseAgainStatus>,
    /// The recent confirmed versions, for Undo, Redo and restore (kept in the show file; the
    /// versions' contents are the bridge's files). Shows saved before there was undo have none.
    #[serde(default)]
    pub history: crate::history::History,
    /// Rehearsal, or show with the setup locked (kept in the show file, so a restart in the
    /// middle of a show stays locked). Shows saved before there were modes rehearse.
    #[serde(default)]
    pub mode: ShowMode,
}

/// How long a blackout takes to fade every avatar out, and back in, seconds (whatever the cues'
/// fade: a blackout is quick).
pub const BLACKOUT_FADE_S: f32 = 1.0;

/// What an operator asks the bridge to do.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum Command {
    /// Use a library model (or the default mannequin, `None`) for a slot.
    SetModel {
        /// Slot 0..6.
        slot: u8,
        /// A name from the model library.
        model: Option<String>,
    },
    /// Hide or show a slot's avatar.
    SetVisible {
        /// Slot 0..6.
        slot: u8,
        /// Drawn or not.
        visible: bool,
    },
    /// Show or hide a slot's skeleton view.
    SetSkeleton {
        /// Slot 0..6.
        slot: u8,
        /// Drawn or not.
        skeleton: bool,
    },
    /// Keep a tracking id on a slot (`None` unpins).
    Pin {
        /// Slot 0..6.
        slot: u8,
        /// The performer's tracking id, as the frames report it.
        tracking_id: Option<u64>,
    },
    /// Exchange the performers of two slots.
    Swap {
        /// One slot.
        a: u8,
        /// The other.
        b: u8,
    },
    /// New smoothing settings.
    SetFilter(FilterSettings),
    /// New tracking settings.
    SetTrack(TrackSettings),
    /// New calibration.
    SetCalibration(CalibrationSettings),
    /// Start recording a take.
    StartRecording,
    /// Stop the recording.
    StopRecording,
    /// Feed the stage from another source (or change a replay's speed and loop).
    SetSource(SourceChoice),
    /// Play, pause or seek the replay that feeds the stage.
    Transport(Transport),
    /// Measure the cameras' tilt and field of view from a person standing still on a mark
    /// (the "stand still for 3 s" helper); the result becomes the cameras' mount.
    MeasureCameras(crate::camera::MountMeasure),
    /// Place the sensor nodes from one performer walking where they see (the walk
    /// calibration); the places found are kept in the show.
    CalibrateNodes(crate::nodes::WalkAsk),
    /// Where and how fast the VMC output sends each slot's performer.
    SetVmc(crate::output::VmcSettings),
    /// Where and how the OSC output sends every performer's joints.
    SetOscOut(crate::output::OscOutSettings),
    /// Whether OSC cues come in, on which port, and from which machines.
    SetOscIn(crate::control::OscInSettings),
    /// A slot's scale, offset, tint and label.
    SetSlotLook {
        /// Slot 0..6.
        slot: u8,
        /// The new look.
        look: SlotLook,
    },
    /// Adds a stage output, or replaces the one of its name (boxed: a command is otherwise
    /// the size of its largest kind).
    SetStageOutput(Box<StageOutput>),
    /// Removes a stage output (never `main`).
    RemoveStageOutput {
        /// Its name.
        name: String,
    },
    /// Stores a cue as number `number` (from 1): replacing that cue, or after the last one.
    StoreCue {
        /// 1 to the cue count + 1.
        number: u16,
        /// What it sets (the dashboard stores the look on stage: [`ShowState::cue_of_now`]).
        cue: Box<Cue>,
    },
    /// Removes a cue from the list.
    DeleteCue {
        /// From 1.
        number: u16,
    },
    /// GO: runs a cue, which the stage fades to over the cue's time.
    Go(CueTarget),
    /// Blackout on (every avatar out, with a short fade) or off (back as they were).
    SetBlackout(bool),
    /// Whether takes keep each sensor node's own stream beside the fused one.
    SetKeepNodeStreams(bool),
    /// Fuses a take's node streams again with the nodes' places now, into a new take beside it.
    FuseAgain {
        /// The take's name in the takes folder.
        take: String,
    },
    /// Back to the version before the one the show is at.
    Undo,
    /// Forward to the version after it (after an undo).
    Redo,
    /// To any kept version.
    Restore {
        /// Its id in [`ShowState::history`].
        version: u64,
    },
    /// Rehearsal (the setup may change) or show (it is locked).
    SetMode(ShowMode),
    /// Takes a file out of a library (the bridge keeps it in `DATA/deleted/`); refused while
    /// anything uses it.
    DeleteFile {
        /// Which library.
        library: LibraryName,
        /// The file's name.
        name: String,
    },
    /// Renames a library's file (the same kind of file); refused while anything uses it.
    RenameFile {
        /// Which library.
        library: LibraryName,
        /// Its name now.
        from: String,
        /// Its new name.
        to: String,
    },
}

impl Command {
    /// What this command changes, in the operator's words, when it is a change Undo takes
    /// back: the settings of the show. Actions (GO, a blackout, a recording, a swap) and the
    /// history's own moves are not: they have their own way back.
    pub fn undo_label(&self) -> Option<String> {
        self.undo_change().map(|change| change.to_string())
    }

    /// The change it makes, for Undo: `None` for an action with its own way back (GO, a pin,
    /// a recording) and for going through the history itself.
    pub fn undo_change(&self) -> Option<crate::history::Change> {
        use crate::history::Change;
        let slot = |n: &u8| u16::from(*n) + 1;
        Some(match self {
            Self::SetModel { slot: n, model } => Change::SlotModel {
                slot: slot(n),
                model: model.clone(),
            },
            Self::SetVisible { slot: n, visible } => Change::SlotShown {
                slot: slot(n),
                shown: *visible,
            },
            Self::SetSkeleton { slot: n, skeleton } => Change::SlotSkeleton {
                slot: slot(n),
                on: *skeleton,
            },
            Self::SetSlotLook { slot: n, .. } => Change::SlotLook(slot(n)),
            Self::SetFilter(_) => Change::Filter,
            Self::SetTrack(_) => Change::Track,
            Self::SetCalibration(_) => Change::Calibration,
            Self::SetSource(choice) => Change::Source(choice.clone()),
            Self::SetVmc(_) => Change::Vmc,
            Self::SetOscOut(_) => Change::OscOut,
            Self::SetOscIn(_) => Change::OscIn,
            Self::SetStageOutput(output) => Change::Output(output.name.clone()),
            Self::RemoveStageOutput { name } => Change::OutputRemoved(name.clone()),
            Self::StoreCue { number, .. } => Change::CueStored(*number),
            Self::DeleteCue { number } => Change::CueDeleted(*number),
            Self::SetKeepNodeStreams(on) => Change::KeepNodeStreams(*on),
            Self::Pin { .. }
            | Self::Swap { .. }
            | Self::StartRecording
            | Self::StopRecording
            | Self::Transport(_)
            | Self::MeasureCameras(_)
            | Self::CalibrateNodes(_)
            | Self::Go(_)
            | Self::SetBlackout(_)
            | Self::FuseAgain { .. }
            | Self::Undo
            | Self::Redo
            | Self::Restore { .. }
            | Self::SetMode(_)
            | Self::DeleteFile { .. }
            | Self::RenameFile { .. } => return None,
        })
    }

    /// Whether it changes what the stage shows (the look a cue would store).
    pub fn changes_look(&self) -> bool {
        matches!(
            self,
            Self::SetModel { .. }
                | Self::SetVisible { .. }
                | Self::SetSkeleton { .. }
                | Self::SetSlotLook { .. }
                | Self::SetStageOutput(_)
                | Self::RemoveStageOutput { .. }
        )
    }
}

/// What the bridge must do beyond changing the state.
#[derive(Clone, Debug, PartialEq)]
pub enum Effect {
    /// Nothing: the new state says it all.
    None,
    /// Exchange the performers of two slots in the tracker.
    Swap(usize, usize),
    /// Open a take and start recording (the bridge fills in [`ShowState::recording`]).
    StartRecording,
    /// Close the take.
    StopRecording,
    /// Fuse this take's node streams again (the bridge names the new take and fills in
    /// [`ShowState::fuse_again`]).
    FuseAgain(String),
    /// Play, pause or seek the running replay.
    Transport(Transport),
    /// Watch the cameras for the helper's seconds, then measure; `mount` is the one in use
    /// (its height is the operator's).
    MeasureCameras {
        /// The person and the mark.
        ask: crate::camera::MountMeasure,
        /// The mount now.
        mount: crate::camera::CameraMount,
    },
    /// Record the nodes' views of the walker for the walk's seconds, then place them.
    CalibrateNodes(crate::nodes::WalkAsk),
    /// Read the kept version of this id and go to it ([`ShowState::restore`]).
    Restore(u64),
    /// Move the file out of its library's folder (the listing no longer has it).
    DeleteFile {
        /// Which library.
        library: LibraryName,
        /// The file.
        name: String,
    },
    /// Rename the file in its library's folder (the listing has the new name).
    RenameFile {
        /// Which library.
        library: LibraryName,
        /// Its name now.
        from: String,
        /// Its new name.
        to: String,
    },
}

/// Why a command was refused. Every variant says a sentence for the operator ([`Self::said`]),
/// in the dashboard's language; its [`Display`](fmt::Display) is the English.
#[derive(Clone, Debug, PartialEq)]
pub enum CommandError {
    /// Slot out of range.
    UnknownSlot {
        /// The slot as the operator counts them (from 1).
        number: u16,
    },
    /// A model name that is not in the library.
    UnknownModel(String),
    /// A model name that could never be a library file (the check's English).
    BadModelName(String),
    /// A value out of its range.
    OutOfRange(Said),
    /// A command that makes no sense in the current state.
    NotNow(Said),
    /// The client may watch but not change anything, for this reason.
    NotAllowed(Said),
    /// Show mode: the setup is locked.
    Locked,
    /// Applied, but the show file could not be written (the file system's English).
    NotSaved(String),
}

impl CommandError {
    /// A value a check refused, in the check's own (English) words.
    pub fn out_of_range(why: impl Into<String>) -> Self {
        Self::OutOfRange(said!("bridge-invalid", why = why.into()))
    }

    /// What it says to the operator.
    pub fn said(&self) -> Said {
        match self {
            Self::UnknownSlot { number } => {
                said!("bridge-no-slot", number = *number, count = SLOT_COUNT)
            }
            Self::UnknownModel(name) => said!("bridge-no-model", name = name),
            Self::BadModelName(why) => said!("bridge-bad-model-name", why = why),
            Self::OutOfRange(said) | Self::NotNow(said) => said.clone(),
            Self::NotAllowed(why) => said!("bridge-not-allowed", why = why.clone()),
            Self::Locked => said!("bridge-locked"),
            Self::NotSaved(why) => said!("bridge-not-saved", why = why),
        }
    }
}

impl fmt::Display for CommandError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        self.said().fmt(f)
    }
}

impl std::error::Error for CommandError {}

/// A restore refused because of what the version names.
fn cannot_go_back(id: u64, err: &CommandError) -> CommandError {
    CommandError::NotNow(said!("bridge-cannot-go-back", id = id, why = err.said()))
}

impl From<CueError> for CommandError {
    fn from(err: CueError) -> Self {
        match err {
            CueError::NotNow(why) => Self::NotNow(why),
            CueError::OutOfRange(why) => Self::OutOfRange(why),
        }
    }
}

impl ShowState {
    /// Checks `command` against this state and applies it; on an error nothing has changed.
    /// The revision is bumped on success.
    pub fn apply(&mut self, command: &Command) -> Result<Effect, CommandError> {
        if self.mode == ShowMode::Show && command.is_setup() {
            return Err(CommandError::Locked);
        }
        let effect = match command {
            Command::SetMode(mode) => {
                self.mode = *mode;
                Effect::None
            }
            Command::DeleteFile { library, name } => self.delete_file(*library, name)?,
            Command::RenameFile { library, from, to } => self.rename_file(*library, from, to)?,
            Command::SetModel { slot, model } => {
                let slot = self.slot_index(*slot)?;
                if let Some(name) = model {
                    self.usable_model(name)?;
                }
                self.slots[slot].model = model.clone();
                Effect::None
            }
            Command::SetVisible { slot, visible } => {
                let slot = self.slot_index(*slot)?;
                self.slots[slot].visible = *visible;
                Effect::None
            }
            Command::SetSkeleton { slot, skeleton } => {
                let slot = self.slot_index(*slot)?;
                self.slots[slot].skeleton = *skeleton;
                Effect::None
            }
            Command::SetBlackout(on) => {
                self.blackout = *on;
                Effect::None
            }
            Command::SetKeepNodeStreams(on) => {
                self.nodes.keep_streams = *on;
                Effect::None
            }
            Command::FuseAgain { take } => self.fuse_again(take)?,
            Command::Pin { slot, tracking_id } => self.pin(*slot, *tracking_id)?,
            Command::Swap { a, b } => self.swap(*a, *b)?,
            Command::SetFilter(filter) => {
                filter.validate().map_err(CommandError::out_of_range)?;
                self.filter = *filter;
                Effect::None
            }
            Command::SetTrack(track) => {
                track.validate().map_err(CommandError::out_of_range)?;
                self.track = *track;
                Effect::None
            }
            Command::SetCalibration(calibration) => {
                calibration.validate().map_err(CommandError::out_of_range)?;
                self.calibration = *calibration;
                Effect::None
            }
            Command::StartRecording | Command::StopRecording => self.record(command)?,
            Command::SetSource(choice) => self.set_source(choice)?,
            Command::Transport(transport) => {
                transport.validate().map_err(CommandError::out_of_range)?;
                if self.source.playback().is_none() {
                    return Err(CommandError::NotNow(said!(
                        "bridge-live-source",
                        source = self.source.said()
                    )));
                }
                Effect::Transport(*transport)
            }
            Command::MeasureCameras(ask) => self.measure_cameras(ask)?,
            Command::CalibrateNodes(ask) => self.calibrate_nodes(ask)?,
            Command::SetVmc(settings) => {
                settings.validate().map_err(CommandError::out_of_range)?;
                self.outputs.vmc = settings.clone();
                Effect::None
            }
            Command::SetOscOut(settings) => {
                settings.validate().map_err(CommandError::out_of_range)?;
                self.outputs.osc = settings.clone();
                Effect::None
            }
            Command::SetOscIn(settings) => {
                settings.validate().map_err(CommandError::out_of_range)?;
                self.osc_in = settings.clone();
                Effect::None
            }
            Command::SetSlotLook { slot, look } => {
                let slot = self.slot_index(*slot)?;
                look.validate().map_err(|e| {
                    CommandError::OutOfRange(said!(
                        "bridge-slot-invalid",
                        number = slot + 1,
                        why = e
                    ))
                })?;
                self.slots[slot].look = *look;
                Effect::None
            }
            Command::SetStageOutput(output) => {
                self.usable_sets(std::slice::from_ref(output))?;
                // A locked projection moves only once unlocked: the unlock is a change of its
                // own, and nothing else changes with it.
                if let Some(current) = self.stage_outputs.get(&output.name)
                    && current.projection.locked
                    && output.projection.with_lock_of(&current.projection) != current.projection
                {
                    return Err(CommandError::NotNow(said!(
                        "bridge-projection-locked",
                        name = output.name.as_str()
                    )));
                }
                self.stage_outputs
                    .set(StageOutput::clone(output))
                    .map_err(CommandError::out_of_range)?;
                Effect::None
            }
            Command::RemoveStageOutput { name } => {
                self.stage_outputs.remove(name).map_err(|why| {
                    CommandError::NotNow(said!("bridge-cannot-remove-output", why = why))
                })?;
                Effect::None
            }
            Command::StoreCue { number, cue } => return self.store_cue(*number, cue),
            Command::DeleteCue { number } => {
                self.cues.delete(*number)?;
                self.revision = self.revision.wrapping_add(1);
                return Ok(Effect::None);
            }
            Command::Go(target) => return self.go(target),
            Command::Undo => match self.history.undo_target() {
                Some(version) => return Ok(Effect::Restore(version.id)),
                None => return Err(CommandError::NotNow(said!("bridge-nothing-to-undo"))),
            },
            Command::Redo => match self.history.redo_target() {
                Some(version) => return Ok(Effect::Restore(version.id)),
                None => return Err(CommandError::NotNow(said!("bridge-nothing-to-redo"))),
            },
            Command::Restore { version } => {
                if self.history.index_of(*version).is_none() {
                    return Err(CommandError::NotNow(said!(
                        "bridge-version-gone",
                        id = *version
                    )));
                }
                return Ok(Effect::Restore(*version));
            }
        };
        // Any other change of the look is seen at once; only a GO fades.
        if command.changes_look() {
            self.cues.fade_s = 0.0;
        }
        self.revision = self.revision.wrapping_add(1);
        Ok(effect)
    }

    /// Starts or stops the recording.
    fn record(&mut self, command: &Command) -> Result<Effect, CommandError> {
        if matches!(command, Command::StartRecording) {
            if let Some(recording) = &self.recording {
                return Err(CommandError::NotNow(said!(
                    "bridge-already-recording",
                    file = &recording.file
                )));
            }
            self.recording_failed = None;
            Ok(Effect::StartRecording)
        } else {
            if self.recording.is_none() {
                return Err(CommandError::NotNow(said!("bridge-not-recording")));
            }
            self.recording = None;
            Ok(Effect::StopRecording)
        }
    }

    /// Pins `tracking_id` to `slot` (an id lives on one slot at most), or unpins the slot.
    fn pin(&mut self, slot: u8, tracking_id: Option<u64>) -> Result<Effect, CommandError> {
        let slot = self.slot_index(slot)?;
        // An id lives on one slot at most: pinning it here unpins it elsewhere.
        if tracking_id.is_some() {
            for other in &mut self.slots {
                if other.pinned_tracking_id == tracking_id {
                    other.pinned_tracking_id = None;
                }
            }
        }
        self.slots[slot].pinned_tracking_id = tracking_id;
        Ok(Effect::None)
    }

    /// Swaps two slots' performers; their pins follow them.
    fn swap(&mut self, a: u8, b: u8) -> Result<Effect, CommandError> {
        let (a, b) = (self.slot_index(a)?, self.slot_index(b)?);
        if a == b {
            return Err(CommandError::NotNow(said!(
                "bridge-swap-itself",
                number = a + 1
            )));
        }
        // Pins follow the performers.
        let (pin_a, pin_b) = (
            self.slots[a].pinned_tracking_id,
            self.slots[b].pinned_tracking_id,
        );
        self.slots[a].pinned_tracking_id = pin_b;
        self.slots[b].pinned_tracking_id = pin_a;
        Ok(Effect::Swap(a, b))
    }

    /// Feeds the stage from `choice`: a take must be a usable file of the takes folder, a file
    /// outside it only the command line's own.
    fn set_source(&mut self, choice: &SourceChoice) -> Result<Effect, CommandError> {
        choice.validate().map_err(CommandError::out_of_range)?;
        match choice {
            SourceChoice::File { .. } if !choice.same_source(&self.source) => {
                return Err(CommandError::NotAllowed(said!("bridge-file-outside-takes")));
            }
            SourceChoice::Take { file, .. }
                if self.recording.as_ref().is_some_and(|r| &r.file == file) =>
            {
                return Err(CommandError::NotNow(said!(
                    "bridge-take-being-recorded",
                    file = file
                )));
            }
            SourceChoice::Take { file, .. } => match self.takes.iter().find(|t| &t.name == file) {
                None => {
                    return Err(CommandError::NotNow(said!("bridge-no-take", file = file)));
                }
                Some(TakeInfo {
                    problem: Some(problem),
                    ..
                }) => {
                    return Err(CommandError::NotNow(said!(
                        "bridge-take-unusable",
                        file = file,
                        why = problem
                    )));
                }
                Some(_) => {}
            },
            _ => {}
        }
        self.source = choice.clone();
        Ok(Effect::None)
    }

    /// Starts the cameras' "stand still" measurement, while they feed the stage, once at a time.
    fn measure_cameras(
        &mut self,
        ask: &crate::camera::MountMeasure,
    ) -> Result<Effect, CommandError> {
        ask.validate().map_err(CommandError::out_of_range)?;
        let SourceChoice::Cameras { mount, .. } = self.source else {
            return Err(CommandError::NotNow(said!("bridge-cameras-not-source")));
        };
        if self.camera_measure == Some(crate::camera::MeasureStatus::Measuring) {
            return Err(CommandError::NotNow(said!("bridge-cameras-measuring")));
        }
        self.camera_measure = Some(crate::camera::MeasureStatus::Measuring);
        Ok(Effect::MeasureCameras { ask: *ask, mount })
    }

    /// Starts the nodes' walk calibration, while they feed the stage, once at a time.
    fn calibrate_nodes(&mut self, ask: &crate::nodes::WalkAsk) -> Result<Effect, CommandError> {
        ask.validate().map_err(CommandError::out_of_range)?;
        if self.source != SourceChoice::Nodes {
            return Err(CommandError::NotNow(said!("bridge-nodes-not-source")));
        }
        if matches!(
            self.node_walk,
            Some(crate::nodes::WalkStatus::Walking { .. })
        ) {
            return Err(CommandError::NotNow(said!("bridge-walk-under-way")));
        }
        // The bridge fills in when it ends.
        self.node_walk = Some(crate::nodes::WalkStatus::Walking {
            until_unix_micros: 0,
        });
        Ok(Effect::CalibrateNodes(ask.clone()))
    }

    /// Fuses `take`'s node streams again: a take of the folder that has some, one at a time.
    fn fuse_again(&mut self, take: &str) -> Result<Effect, CommandError> {
        crate::names::validate_take_name(take).map_err(CommandError::out_of_range)?;
        let Some(info) = self.takes.iter().find(|t| t.name == take) else {
            return Err(CommandError::NotNow(said!("bridge-no-take", file = take)));
        };
        if info.node_streams.is_empty() {
            return Err(CommandError::NotNow(said!(
                "bridge-take-without-nodes",
                file = take
            )));
        }
        if matches!(
            self.fuse_again,
            Some(crate::nodes::FuseAgainStatus::Fusing { .. })
        ) {
            return Err(CommandError::NotNow(said!("bridge-fusing-under-way")));
        }
        self.fuse_again = Some(crate::nodes::FuseAgainStatus::Fusing {
            take: take.to_owned(),
        });
        Ok(Effect::FuseAgain(take.to_owned()))
    }

    /// Stores `cue` as number `number`: its look checked, its models and sets usable.
    fn store_cue(&mut self, number: u16, cue: &Cue) -> Result<Effect, CommandError> {
        cue.validate().map_err(CommandError::out_of_range)?;
        self.usable_sets(&cue.outputs)?;
        for (i, slot) in cue.slots.iter().enumerate() {
            if let Some(name) = &slot.model {
                self.usable_model(name).map_err(|e| {
                    CommandError::NotNow(said!("bridge-cue-slot", number = i + 1, why = e.said()))
                })?;
            }
        }
        self.cues.store(number, cue)?;
        // Storing changes no look on stage: the fade of the last GO still holds.
        self.revision = self.revision.wrapping_add(1);
        Ok(Effect::None)
    }

    /// GO: the cue's outputs and slots, all or nothing, faded over its time.
    fn go(&mut self, target: &CueTarget) -> Result<Effect, CommandError> {
        let (cue, outputs) = self.cues.go(target, &self.stage_outputs)?;
        self.stage_outputs = outputs;
        // A model or set since gone from the library is still set: the stage shows the
        // default avatar in its place (or no set) and says why, and the show goes on.
        for (slot, cued) in self.slots.iter_mut().zip(&cue.slots) {
            slot.model = cued.model.clone();
            slot.visible = cued.visible;
            slot.skeleton = cued.skeleton;
            slot.look = cued.look;
        }
        self.revision = self.revision.wrapping_add(1);
        Ok(Effect::None)
    }

    /// Checks a state read from disk or the wire: every value in range, every slot's model a
    /// valid name. Models missing from the library are allowed (a file may be gone; the slot
    /// then shows the default avatar and the dashboard says why).
    pub fn validate(&self) -> Result<(), String> {
        self.filter.validate()?;
        self.track.validate()?;
        self.calibration.validate()?;
        for (i, slot) in self.slots.iter().enumerate() {
            if let Some(name) = &slot.model {
                validate_model_name(name).map_err(|e| format!("slot {}: {e}", i + 1))?;
            }
        }
        if self.models.len() > 10_000 {
            return Err(format!("{} models is too many", self.models.len()));
        }
        for model in &self.models {
            validate_model_name(&model.name)?;
        }
        self.source.validate()?;
        if self.takes.len() > 10_000 {
            return Err(format!("{} takes is too many", self.takes.len()));
        }
        for take in &self.takes {
            crate::names::validate_take_name(&take.name)?;
            // JSON has no infinity: a number that cannot be written must not be read.
            if !(take.duration_s.is_finite() && take.duration_s >= 0.0) {
                return Err(format!(
                    "take {} lasts {} s, not a duration",
                    take.name, take.duration_s
                ));
            }
        }
        if let Some(crate::camera::MeasureStatus::Measured(mount)) = &self.camera_measure {
            mount.validate()?;
        }
        self.outputs.validate()?;
        self.osc_in.validate()?;
        for (i, slot) in self.slots.iter().enumerate() {
            slot.look
                .validate()
                .map_err(|e| format!("slot {}: {e}", i + 1))?;
        }
        self.stage_outputs.validate()?;
        self.nodes.validate()?;
        self.history.validate()?;
        self.cues.validate()
    }

    /// Whether `other` has the same setup as this show (what show mode locks).
    fn same_setup(&self, other: &ShowState) -> bool {
        let looks = |s: &ShowState| s.slots.iter().map(|slot| slot.look).collect::<Vec<_>>();
        self.filter == other.filter
            && self.track == other.track
            && self.calibration == other.calibration
            && self.source == other.source
            && self.outputs == other.outputs
            && self.osc_in == other.osc_in
            && self.stage_outputs == other.stage_outputs
            && self.cues.cues == other.cues.cues
            && self.nodes == other.nodes
            && looks(self) == looks(other)
    }

    /// Whether going to version `kept` would leave this show as it is: what [`Self::restore`]
    /// takes from a version is the same here (what the moment decides is not compared).
    pub fn is_at_version(&self, kept: &ShowState) -> bool {
        let mut kept = kept.version();
        kept.blackout = self.blackout;
        kept.mode = self.mode;
        kept.cues.current = self.cues.current;
        kept.cues.fade_s = self.cues.fade_s;
        for (slot, now) in kept.slots.iter_mut().zip(&self.slots) {
            slot.pinned_tracking_id = now.pinned_tracking_id;
        }
        kept == self.version()
    }

    /// What a kept version of the show holds: the operator's settings, without what the bridge
    /// fills in (libraries), what the moment decides (a recording, helpers under way) or the
    /// history itself.
    pub fn version(&self) -> ShowState {
        ShowState {
            revision: 0,
            recording: None,
            models: Vec::new(),
            takes: Vec::new(),
            sets: Vec::new(),
            unsaved: None,
            recording_failed: None,
            camera_measure: None,
            node_walk: None,
            fuse_again: None,
            history: crate::history::History::default(),
            ..self.clone()
        }
    }

    /// Goes to `version`'s settings (its id `id`, which the history then points at). What
    /// the moment decides stays as it is: the libraries, a recording, the blackout, the pins of
    /// tracked performers, which cue is on stage. Refused, changing nothing, when the version
    /// names a model, a set or a take the libraries no longer have, or is not a valid show.
    pub fn restore(&mut self, version: &ShowState, id: u64) -> Result<(), CommandError> {
        let index = self
            .history
            .index_of(id)
            .ok_or_else(|| CommandError::NotNow(said!("bridge-version-gone", id = id)))?;
        let mut next = version.version();
        for (slot, now) in next.slots.iter_mut().zip(&self.slots) {
            slot.pinned_tracking_id = now.pinned_tracking_id;
            if slot.model != now.model
                && let Some(name) = &slot.model
            {
                self.usable_model(name)
                    .map_err(|err| cannot_go_back(id, &err))?;
            }
        }
        self.usable_sets(next.stage_outputs.all())
            .map_err(|err| cannot_go_back(id, &err))?;
        if !next.source.same_source(&self.source) {
            ShowState {
                takes: self.takes.clone(),
                recording: self.recording.clone(),
                ..ShowState::default()
            }
            .set_source(&next.source)
            .map_err(|err| cannot_go_back(id, &err))?;
        }
        // The cue on stage stays on stage: found by what it is (a delete moved the numbers),
        // else by its number.
        let on_stage = self
            .cues
            .current
            .and_then(|i| self.cues.cues.get(usize::from(i)));
        next.cues.current = on_stage
            .and_then(|cue| next.cues.cues.iter().position(|c| c == cue))
            .and_then(|i| u16::try_from(i).ok())
            .or(self.cues.current)
            .filter(|current| usize::from(*current) < next.cues.cues.len());
        next.cues.fade_s = 0.0;
        next.validate().map_err(|why| {
            CommandError::NotNow(said!("bridge-version-damaged", id = id, why = why))
        })?;
        if self.mode == ShowMode::Show && !next.same_setup(self) {
            return Err(CommandError::NotNow(said!(
                "bridge-version-changes-setup",
                id = id
            )));
        }
        let history = std::mem::take(&mut self.history);
        *self = ShowState {
            revision: self.revision.wrapping_add(1),
            recording: self.recording.take(),
            models: std::mem::take(&mut self.models),
            takes: std::mem::take(&mut self.takes),
            sets: std::mem::take(&mut self.sets),
            unsaved: self.unsaved.take(),
            recording_failed: self.recording_failed.take(),
            camera_measure: self.camera_measure.take(),
            node_walk: self.node_walk.take(),
            fuse_again: self.fuse_again.take(),
            blackout: self.blackout,
            mode: self.mode,
            history: crate::history::History {
                position: index,
                ..history
            },
            ..next
        };
        Ok(())
    }

    /// Checks that `name` is a model of the library that can be drawn.
    fn usable_model(&self, name: &str) -> Result<(), CommandError> {
        validate_model_name(name).map_err(CommandError::BadModelName)?;
        match self.models.iter().find(|m| m.name == name) {
            None => Err(CommandError::UnknownModel(name.to_owned())),
            Some(ModelInfo {
                problem: Some(problem),
                ..
            }) => Err(CommandError::NotNow(said!(
                "bridge-model-unusable",
                name = name,
                why = problem
            ))),
            Some(_) => Ok(()),
        }
    }

    /// Whether the sets each output of `outputs` names are in the library and usable. A set an
    /// output already shows passes (gone or broken, the stage says so and draws none), so the
    /// rest of that output can still be changed mid-show.
    fn usable_sets(&self, outputs: &[StageOutput]) -> Result<(), CommandError> {
        for output in outputs {
            let Some(name) = &output.set else {
                continue;
            };
            let shown = self
                .stage_outputs
                .get(&output.name)
                .and_then(|o| o.set.as_ref());
            if shown == Some(name) {
                continue;
            }
            validate_set_name(name).map_err(|e| {
                CommandError::OutOfRange(said!(
                    "bridge-output-invalid",
                    output = &output.name,
                    why = e
                ))
            })?;
            let problem = match self.sets.iter().find(|s| &s.name == name) {
                None => said!("bridge-no-set", name = name),
                Some(SetInfo {
                    problem: Some(problem),
                    ..
                }) => said!("bridge-set-unusable", name = name, why = problem),
                Some(_) => continue,
            };
            return Err(CommandError::NotNow(said!(
                "bridge-output-refused",
                output = &output.name,
                why = problem
            )));
        }
        Ok(())
    }

    /// The look on stage now as a cue: every slot's model, visibility, skeleton view and look,
    /// and every output.
    pub fn cue_of_now(&self, name: &str, fade_s: f32) -> Cue {
        Cue {
            name: name.to_owned(),
            fade_s,
            slots: std::array::from_fn(|i| {
                let slot = &self.slots[i];
                CueSlot {
                    model: slot.model.clone(),
                    visible: slot.visible,
                    skeleton: slot.skeleton,
                    look: slot.look,
                }
            }),
            outputs: self
                .stage_outputs
                .all()
                .iter()
                .map(|output| StageOutput {
                    test_pattern: None,
                    ..output.clone()
                })
                .collect(),
            moves_projection: false,
        }
    }

    fn slot_index(&self, slot: u8) -> Result<usize, CommandError> {
        let index = usize::from(slot);
        if index < self.slots.len() {
            Ok(index)
        } else {
            Err(CommandError::UnknownSlot {
                number: u16::from(slot) + 1,
            })
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::filter::PositionFilterKind;

    fn with_models(names: &[&str]) -> ShowState {
        ShowState {
            models: names
                .iter()
                .map(|n| ModelInfo {
                    name: (*n).to_owned(),
                    size_bytes: 1000,
                    problem: n.starts_with("broken").then(|| "not a glTF".to_owned()),
                })
                .collect(),
            ..ShowState::default()
        }
    }

    /// Applies a command that must fail and checks that nothing changed.
    fn refused(state: &mut ShowState, command: Command) -> CommandError {
        let before = state.clone();
        let err = state.apply(&command).expect_err("should be refused");
        assert_eq!(*state, before, "{command:?} changed the state");
        err
    }

    #[test]
    fn set_model_needs_a_library_model_and_a_real_slot() {
        let mut state = with_models(&["robot.glb", "broken.glb"]);
        assert_eq!(
            state.apply(&Command::SetModel {
                slot: 0,
                model: Some("robot.glb".to_owned())
            }),
            Ok(Effect::None)
        );
        assert_eq!(state.slots[0].model.as_deref(), Some("robot.glb"));
        assert_eq!(state.revision, 1);
        let err = refused(
            &mut state,
            Command::SetModel {
                slot: 1,
                model: Some("missing.glb".to_owned()),
            },
        );
        assert!(
            err.to_string().contains("no model \"missing.glb\""),
            "{err}"
        );
        let err = refused(
            &mut state,
            Command::SetModel {
                slot: 1,
                model: Some("../../etc/passwd".to_owned()),
            },
        );
        assert!(matches!(err, CommandError::BadModelName(_)), "{err}");
        let err = refused(
            &mut state,
            Command::SetModel {
                slot: 1,
                model: Some("broken.glb".to_owned()),
            },
        );
        assert_eq!(err.to_string(), "broken.glb cannot be used: not a glTF");
        let err = refused(
            &mut state,
            Command::SetModel {
                slot: 6,
                model: None,
            },
        );
        assert_eq!(err.to_string(), "there is no slot 7: slots are 1 to 6");
        let err = refused(
            &mut state,
            Command::SetVisible {
                slot: 255,
                visible: false,
            },
        );
        assert_eq!(err.to_string(), "there is no slot 256: slots are 1 to 6");
        state
            .apply(&Command::SetModel {
                slot: 0,
                model: None,
            })
            .expect("back to the default");
        assert_eq!(state.slots[0].model, None);
    }

    #[test]
    fn a_blackout_is_kept_in_the_show_file_and_an_older_file_is_not_dark() {
        let mut state = ShowState::default();
        assert_eq!(state.apply(&Command::SetBlackout(true)), Ok(Effect::None));
        assert!(state.blackout);
        let saved = serde_json::to_string(&state).expect("serialises");
        let loaded: ShowState = serde_json::from_str(&saved).expect("reads back");
        assert!(loaded.blackout, "a restart stays dark");
        let mut older: serde_json::Value = serde_json::from_str(&saved).expect("json");
        older.as_object_mut().expect("an object").remove("blackout");
        let older: ShowState = serde_json::from_value(older).expect("reads an older file");
        assert!(!older.blackout);
        assert!(
            !Command::SetBlackout(true).changes_look(),
            "no cue stores a blackout"
        );
    }

    #[test]
    fn hostile_numbers_are_refused() {
        let mut state = ShowState::default();
        for value in [f32::NAN, f32::INFINITY, -1.0, 1e30] {
            let mut filter = FilterSettings::default();
            filter.one_euro.min_cutoff_hz = value;
            refused(&mut state, Command::SetFilter(filter));
            let track = TrackSettings {
                grace_s: value,
                ..TrackSettings::default()
            };
            refused(&mut state, Command::SetTrack(track));
            let calibration = CalibrationSettings {
                sensor_height_m: value,
                ..CalibrationSettings::default()
            };
            refused(&mut state, Command::SetCalibration(calibration));
            let calibration = CalibrationSettings {
                offset_m: [0.0, 0.0, value * 100.0],
                ..CalibrationSettings::default()
            };
            refused(&mut state, Command::SetCalibration(calibration));
        }
        let filter = FilterSettings {
            kind: PositionFilterKind::MovingAverage,
            moving_average_frames: 255,
            ..FilterSettings::default()
        };
        refused(&mut state, Command::SetFilter(filter));
        let good = FilterSettings {
            kind: PositionFilterKind::MovingAverage,
            ..FilterSettings::default()
        };
        state.apply(&Command::SetFilter(good)).expect("valid");
        assert_eq!(state.filter.kind, PositionFilterKind::MovingAverage);
    }

    #[test]
    fn pins_live_on_one_slot_and_follow_swaps() {
        let mut state = ShowState::default();
        let pin = |slot, id| Command::Pin {
            slot,
            tracking_id: Some(id),
        };
        state.apply(&pin(0, 7)).expect("pin");
        state.apply(&pin(3, 7)).expect("pin moves");
        assert_eq!(state.slots[0].pinned_tracking_id, None);
        assert_eq!(state.slots[3].pinned_tracking_id, Some(7));
        assert_eq!(
            state.apply(&Command::Swap { a: 3, b: 5 }),
            Ok(Effect::Swap(3, 5))
        );
        assert_eq!(state.slots[5].pinned_tracking_id, Some(7));
        refused(&mut state, Command::Swap { a: 2, b: 2 });
        refused(&mut state, Command::Swap { a: 2, b: 9 });
    }

    #[test]
    fn only_a_take_that_kept_node_streams_is_fused_again_and_one_at_a_time() {
        let take = |name: &str, node_streams: &[&str]| TakeInfo {
            name: name.to_owned(),
            size_bytes: 100,
            frames: 30,
            duration_s: 1.0,
            problem: None,
            node_streams: node_streams.iter().map(|n| (*n).to_owned()).collect(),
        };
        let mut state = ShowState {
            takes: vec![
                take("fused.take", &["front", "left"]),
                take("demo.take", &[]),
            ],
            ..ShowState::default()
        };
        let again = |take: &str| Command::FuseAgain {
            take: take.to_owned(),
        };
        assert!(
            refused(&mut state, again("demo.take"))
                .to_string()
                .contains("kept no")
        );
        assert!(
            refused(&mut state, again("gone.take"))
                .to_string()
                .contains("no take")
        );
        refused(&mut state, again("../show.json"));
        assert_eq!(
            state.apply(&again("fused.take")),
            Ok(Effect::FuseAgain("fused.take".to_owned()))
        );
        assert!(
            refused(&mut state, again("fused.take"))
                .to_string()
                .contains("already")
        );
        // Shows saved before there was a choice keep the nodes' streams.
        let mut older = serde_json::to_value(ShowState::default()).expect("json");
        older["nodes"]
            .as_object_mut()
            .expect("an object")
            .remove("keep_streams");
        let older: ShowState = serde_json::from_value(older).expect("reads an older file");
        assert!(older.nodes.keep_streams);
        assert_eq!(
            state.apply(&Command::SetKeepNodeStreams(false)),
            Ok(Effect::None)
        );
        assert!(!state.nodes.keep_streams);
    }

    #[test]
    fn recording_starts_once_and_stops_once() {
        let mut state = ShowState::default();
        refused(&mut state, Command::StopRecording);
        assert_eq!(
            state.apply(&Command::StartRecording),
            Ok(Effect::StartRecording)
        );
        state.recording = Some(RecordingStatus {
            file: "take.khtake".to_owned(),
            started_unix_micros: 1,
        });
        let err = refused(&mut state, Command::StartRecording);
        assert!(err.to_string().contains("already recording"));
        assert_eq!(
            state.apply(&Command::StopRecording),
            Ok(Effect::StopRecording)
        );
        assert_eq!(state.recording, None);
    }

    #[test]
    fn a_loaded_state_is_checked() {
        let mut state = ShowState::default();
        assert_eq!(state.validate(), Ok(()));
        state.slots[2].model = Some("../secret.glb".to_owned());
        assert!(state.validate().unwrap_err().contains("slot 3"));
        let mut state = ShowState::default();
        state.calibration.yaw_deg = f32::NAN;
        assert!(state.validate().is_err());
    }

    #[test]
    fn the_cameras_are_measured_only_while_they_feed_the_stage_and_once_at_a_time() {
        use crate::camera::{CameraMount, MeasureStatus, MountMeasure};
        use crate::source::SourceChoice;
        let ask = MountMeasure::default();
        let mut state = ShowState::default();
        let err = refused(&mut state, Command::MeasureCameras(ask));
        assert!(err.to_string().contains("use the cameras first"), "{err}");
        let mount = CameraMount::default();
        state
            .apply(&Command::SetSource(SourceChoice::Cameras {
                mount,
                slots: Default::default(),
            }))
            .unwrap();
        for bad in [
            MountMeasure {
                person_height_m: 0.3,
                ..ask
            },
            MountMeasure {
                distance_m: f32::NAN,
                ..ask
            },
            MountMeasure {
                distance_m: 40.0,
                ..ask
            },
        ] {
            let err = refused(&mut state, Command::MeasureCameras(bad));
            assert!(matches!(err, CommandError::OutOfRange(_)), "{err}");
        }
        assert_eq!(
            state.apply(&Command::MeasureCameras(ask)),
            Ok(Effect::MeasureCameras { ask, mount })
        );
        assert_eq!(state.camera_measure, Some(MeasureStatus::Measuring));
        let err = refused(&mut state, Command::MeasureCameras(ask));
        assert!(err.to_string().contains("already"), "{err}");
    }

    #[test]
    fn the_source_is_chosen_from_what_the_bridge_has() {
        use crate::source::{ProcessingMode, SourceChoice, TakeInfo, Transport};
        let take = |name: &str, problem: Option<&str>| TakeInfo {
            name: name.to_owned(),
            size_bytes: 100,
            frames: 30,
            duration_s: 1.0,
            problem: problem.map(str::to_owned),
            node_streams: Vec::new(),
        };
        let mut state = ShowState {
            takes: vec![
                take("rehearsal.take", None),
                take("broken.take", Some("damaged")),
            ],
            ..ShowState::default()
        };
        let replay = |file: &str, speed: f32| {
            Command::SetSource(SourceChoice::Take {
                file: file.to_owned(),
                speed,
                looped: true,
            })
        };
        // Transport is for replays only.
        let err = refused(&mut state, Command::Transport(Transport::Pause));
        assert!(err.to_string().contains("only a replay"), "{err}");
        assert!(
            refused(&mut state, replay("missing.take", 1.0))
                .to_string()
                .contains("no take")
        );
        assert!(
            refused(&mut state, replay("broken.take", 1.0))
                .to_string()
                .contains("damaged")
        );
        assert!(
            refused(&mut state, replay("../show.json", 1.0))
                .to_string()
                .contains("take name")
        );
        assert!(
            refused(&mut state, replay("rehearsal.take", 0.0))
                .to_string()
                .contains("speed")
        );
        // The take being recorded is not replayed until it is closed (issue 29).
        state.recording = Some(RecordingStatus {
            file: "rehearsal.take".to_owned(),
            started_unix_micros: 1,
        });
        assert!(
            refused(&mut state, replay("rehearsal.take", 1.0))
                .to_string()
                .contains("being recorded")
        );
        state.recording = None;
        let outside = Command::SetSource(SourceChoice::File {
            path: "/etc/passwd".to_owned(),
            speed: 1.0,
            looped: false,
        });
        assert!(
            refused(&mut state, outside)
                .to_string()
                .contains("command line")
        );
        let device = Command::SetSource(SourceChoice::AzureKinect {
            processing: ProcessingMode::Cpu,
            device: 99,
        });
        refused(&mut state, device);

        assert_eq!(
            state.apply(&replay("rehearsal.take", 2.0)),
            Ok(Effect::None)
        );
        assert_eq!(state.source.playback(), Some((2.0, true)));
        assert_eq!(
            state.apply(&Command::Transport(Transport::Seek { at_s: 0.5 })),
            Ok(Effect::Transport(Transport::Seek { at_s: 0.5 }))
        );
        refused(
            &mut state,
            Command::Transport(Transport::Seek { at_s: f32::NAN }),
        );
        assert_eq!(
            state.apply(&Command::SetSource(SourceChoice::Kinect2)),
            Ok(Effect::None)
        );
        assert_eq!(state.validate(), Ok(()));
    }

    /// A projection pinned for `main`: its top-left corner moved in.
    fn pinned(locked: bool) -> StageOutput {
        let mut output = StageOutput::named(crate::look::MAIN_OUTPUT);
        output.projection.pin.corners[0] = [0.1, 0.05];
        output.projection.locked = locked;
        output
    }

    #[test]
    fn a_cue_leaves_the_projection_unless_asked_and_never_moves_a_locked_one() {
        let mut state = ShowState::default();
        // A cue stored before the projector was set up: its main output at rest.
        let mut cue = state.cue_of_now("Open", 0.0);
        cue.outputs[0].background.top = [10, 20, 30];
        state
            .apply(&Command::StoreCue {
                number: 1,
                cue: Box::new(cue.clone()),
            })
            .expect("stored");
        let mut set_up = pinned(false);
        set_up.test_pattern = Some(crate::projection::TestPattern::Grid);
        state
            .apply(&Command::SetStageOutput(Box::new(set_up.clone())))
            .expect("pinned");
        state.apply(&Command::Go(CueTarget::Number(1))).expect("go");
        let main = &state.stage_outputs.all()[0];
        assert_eq!(main.background.top, [10, 20, 30], "the cue's look");
        assert_eq!(main.projection, set_up.projection, "the warp stays");
        assert_eq!(main.test_pattern, set_up.test_pattern, "the pattern stays");

        // A cue that asks moves it, unless it is locked.
        cue.moves_projection = true;
        state
            .apply(&Command::StoreCue {
                number: 1,
                cue: Box::new(cue),
            })
            .expect("stored again");
        state.apply(&Command::Go(CueTarget::Number(1))).expect("go");
        assert!(state.stage_outputs.all()[0].projection.is_identity());
        state
            .apply(&Command::SetStageOutput(Box::new(pinned(true))))
            .expect("pinned and locked");
        state.apply(&Command::Go(CueTarget::Number(1))).expect("go");
        assert_eq!(
            state.stage_outputs.all()[0].projection,
            pinned(true).projection
        );
        // A stored cue holds no test pattern.
        assert_eq!(state.cue_of_now("Now", 0.0).outputs[0].test_pattern, None);
    }

    #[test]
    fn a_locked_projection_moves_only_after_its_own_unlock() {
        let mut state = ShowState::default();
        state
            .apply(&Command::SetStageOutput(Box::new(pinned(true))))
            .expect("locked");
        let mut moved = pinned(true);
        moved.projection.pin.corners[1] = [0.9, 0.0];
        let error = refused(&mut state, Command::SetStageOutput(Box::new(moved.clone())));
        assert!(error.to_string().contains("locked"), "{error}");
        let mut moved_and_unlocked = moved.clone();
        moved_and_unlocked.projection.locked = false;
        refused(
            &mut state,
            Command::SetStageOutput(Box::new(moved_and_unlocked.clone())),
        );
        // The rest of a locked output's look still changes.
        let mut darker = pinned(true);
        darker.background.top = [1, 2, 3];
        state
            .apply(&Command::SetStageOutput(Box::new(darker)))
            .expect("the look is not locked");
        state
            .apply(&Command::SetStageOutput(Box::new(pinned(false))))
            .expect("the unlock alone");
        state
            .apply(&Command::SetStageOutput(Box::new(moved_and_unlocked)))
            .expect("moved once unlocked");
    }

    #[test]
    fn hostile_projections_are_refused_with_a_sentence() {
        use crate::projection::{GridWarp, Mask};
        let mut state = ShowState::default();
        let with = |change: &dyn Fn(&mut crate::projection::Projection)| {
            let mut output = StageOutput::named("side");
            change(&mut output.projection);
            Command::SetStageOutput(Box::new(output))
        };
        let cases: [(Command, &str); 5] = [
            (
                with(&|p| p.pin.corners[2] = [f32::NAN, 1.0]),
                "not a number",
            ),
            (with(&|p| p.pin.corners.swap(0, 1)), "fold or cross"),
            (
                with(&|p| {
                    p.grid = Some(GridWarp {
                        columns: 1000,
                        rows: 1000,
                        points: Vec::new(),
                    });
                }),
                "2 to 16 points",
            ),
            (
                with(&|p| {
                    p.masks = vec![Mask {
                        points: vec![[0.5, 0.5]; 100_000],
                        feather: 0.0,
                    }];
                }),
                "3 to 256 points",
            ),
            (with(&|p| p.trim.black_lift = 0.5), "black level"),
        ];
        for (command, words) in cases {
            let error = refused(&mut state, command).to_string();
            assert!(error.contains(words), "{error} should say {words:?}");
            assert!(error.contains("output side"), "{error} names the output");
        }
    }

    #[test]
    fn hostile_looks_outputs_and_cues_are_refused_and_change_nothing() {
        use crate::look::{Framing, Projection};
        let mut state = with_models(&["robot.glb"]);
        let nan_camera = StageOutput {
            framing: Framing {
                eye_m: [f32::NAN, 1.0, 2.0],
                ..Framing::default()
            },
            ..StageOutput::named("side")
        };
        let flat_zero = StageOutput {
            framing: Framing {
                projection: Projection::Perspective { fov_y_deg: 0.0 },
                ..Framing::default()
            },
            ..StageOutput::named(crate::look::MAIN_OUTPUT)
        };
        for (command, words) in [
            (Command::SetStageOutput(Box::new(nan_camera)), "camera's x"),
            (
                Command::SetStageOutput(Box::new(flat_zero)),
                "field of view",
            ),
            (
                Command::SetStageOutput(Box::new(StageOutput::named("Side Screen"))),
                "output name",
            ),
            (
                Command::RemoveStageOutput {
                    name: "main".into(),
                },
                "cannot be removed",
            ),
            (
                Command::SetSlotLook {
                    slot: 0,
                    look: SlotLook {
                        scale: 0.0,
                        ..SlotLook::default()
                    },
                },
                "scale",
            ),
            (
                Command::SetSlotLook {
                    slot: 1,
                    look: SlotLook {
                        scale: 1000.0,
                        ..SlotLook::default()
                    },
                },
                "slot 2",
            ),
            (
                Command::SetSlotLook {
                    slot: 6,
                    look: SlotLook::default(),
                },
                "no slot 7",
            ),
            (Command::Go(CueTarget::Next), "no cues"),
            (Command::DeleteCue { number: 1 }, "no cues"),
        ] {
            let error = refused(&mut state, command.clone()).to_string();
            assert!(error.contains(words), "{command:?}: {error}");
        }
        let mut missing = state.cue_of_now("Forest", 2.0);
        missing.slots[3].model = Some("tree.glb".into());
        let error = refused(
            &mut state,
            Command::StoreCue {
                number: 1,
                cue: Box::new(missing),
            },
        )
        .to_string();
        assert!(
            error.contains("slot 4") && error.contains("tree.glb"),
            "{error}"
        );
        let far = Command::StoreCue {
            number: 3,
            cue: Box::new(state.cue_of_now("Later", 0.0)),
        };
        assert!(refused(&mut state, far).to_string().contains("1 to 1"));
        let mut slow = state.cue_of_now("Slow", 0.0);
        slow.fade_s = 600.0;
        refused(
            &mut state,
            Command::StoreCue {
                number: 1,
                cue: Box::new(slow),
            },
        );
    }

    #[test]
    fn a_set_must_be_a_usable_library_file_unless_the_output_already_shows_it() {
        let mut state = ShowState {
            sets: ["studio.glb", "broken.glb"]
                .iter()
                .map(|n| SetInfo {
                    name: (*n).to_owned(),
                    size_bytes: 1000,
                    triangles: if n.starts_with("broken") { 0 } else { 96 },
                    problem: n.starts_with("broken").then(|| "not a glTF".to_owned()),
                })
                .collect(),
            ..ShowState::default()
        };
        let with_set = |set: &str| {
            Box::new(StageOutput {
                set: Some(set.to_owned()),
                ..StageOutput::named(crate::look::MAIN_OUTPUT)
            })
        };
        for (set, words) in [
            ("../show.json", "set name"),
            ("forest.glb", "no set \"forest.glb\""),
            ("broken.glb", "cannot be used: not a glTF"),
            ("x.vrm", "must end in .glb, .gltf"),
        ] {
            let error = refused(&mut state, Command::SetStageOutput(with_set(set))).to_string();
            assert!(error.contains(words), "{set}: {error}");
        }
        let mut cue = state.cue_of_now("Forest", 1.0);
        cue.outputs[0].set = Some("forest.glb".into());
        let error = refused(
            &mut state,
            Command::StoreCue {
                number: 1,
                cue: Box::new(cue),
            },
        );
        assert!(error.to_string().contains("output main"), "{error}");
        assert_eq!(
            state.apply(&Command::SetStageOutput(with_set("studio.glb"))),
            Ok(Effect::None)
        );
        // The set breaks while it is shown: the output's camera can still be changed.
        state.sets[1].problem = Some("cut short".into());
        state.sets[1].name = "studio.glb".into();
        state.sets.truncate(2);
        state.sets.remove(0);
        let mut moved = with_set("studio.glb");
        moved.framing = crate::look::FramingPreset::Wide.framing();
        assert_eq!(
            state.apply(&Command::SetStageOutput(moved)),
            Ok(Effect::None)
        );
        let stored = state.cue_of_now("Still", 0.0);
        assert_eq!(
            state.apply(&Command::StoreCue {
                number: 1,
                cue: Box::new(stored)
            }),
            Ok(Effect::None)
        );
    }

    #[test]
    fn go_runs_a_stored_look_and_only_a_go_fades() {
        let mut state = with_models(&["robot.glb", "child.vrm"]);
        // Cue 1: the empty stage as it is.
        let open = state.cue_of_now("Open", 0.0);
        assert_eq!(
            state.apply(&Command::StoreCue {
                number: 1,
                cue: Box::new(open)
            }),
            Ok(Effect::None)
        );
        // Cue 2: a robot and a child, a second framing, set up by hand and stored.
        let setup = [
            Command::SetModel {
                slot: 0,
                model: Some("robot.glb".into()),
            },
            Command::SetModel {
                slot: 1,
                model: Some("child.vrm".into()),
            },
            Command::SetSlotLook {
                slot: 1,
                look: SlotLook {
                    scale: 0.6,
                    tint: [255, 200, 200],
                    ..SlotLook::default()
                },
            },
            Command::SetVisible {
                slot: 5,
                visible: false,
            },
            Command::SetStageOutput(Box::new(StageOutput {
                framing: crate::look::FramingPreset::Flat.framing(),
                ..StageOutput::named("side")
            })),
        ];
        for command in &setup {
            assert_eq!(state.apply(command), Ok(Effect::None), "{command:?}");
            assert_eq!(state.cues.fade_s, 0.0);
        }
        let forest = state.cue_of_now("Forest", 3.0);
        assert_eq!(
            state.apply(&Command::StoreCue {
                number: 2,
                cue: Box::new(forest.clone())
            }),
            Ok(Effect::None)
        );
        assert_eq!(state.cues.cues.len(), 2);

        assert_eq!(
            state.apply(&Command::Go(CueTarget::Number(1))),
            Ok(Effect::None)
        );
        assert_eq!(state.slots[0].model, None);
        assert_eq!(state.slots[1].look, SlotLook::default());
        assert!(state.slots[5].visible);
        // An output the cue does not name stays as it is.
        assert_eq!(state.stage_outputs.all().len(), 2);
        assert_eq!(state.cues.current, Some(0));
        assert_eq!(state.cues.fade_s, 0.0);

        assert_eq!(state.apply(&Command::Go(CueTarget::Next)), Ok(Effect::None));
        assert_eq!(state.slots[0].model.as_deref(), Some("robot.glb"));
        assert_eq!(state.slots[1].look.scale, 0.6);
        assert!(!state.slots[5].visible);
        assert_eq!(state.cues.current, Some(1));
        assert_eq!(state.cues.fade_s, 3.0);
        // A setting that is not the look keeps the fade; an edit of the look ends it.
        let filter = Command::SetFilter(state.filter);
        assert_eq!(state.apply(&filter), Ok(Effect::None));
        assert_eq!(state.cues.fade_s, 3.0);
        let hide = Command::SetVisible {
            slot: 0,
            visible: false,
        };
        assert_eq!(state.apply(&hide), Ok(Effect::None));
        assert_eq!(state.cues.fade_s, 0.0);
        assert!(
            refused(&mut state, Command::Go(CueTarget::Next))
                .to_string()
                .contains("last")
        );

        // A model gone from the library since: the cue still runs (the stage shows why).
        state.models.retain(|m| m.name != "child.vrm");
        assert_eq!(
            state.apply(&Command::Go(CueTarget::Name("Forest".into()))),
            Ok(Effect::None)
        );
        assert_eq!(state.slots[1].model.as_deref(), Some("child.vrm"));
        assert_eq!(state.validate(), Ok(()));

        // Deleting the running cue forgets where the show was; an earlier one moves it.
        assert_eq!(
            state.apply(&Command::DeleteCue { number: 1 }),
            Ok(Effect::None)
        );
        assert_eq!(state.cues.current, Some(0));
        assert_eq!(
            state.apply(&Command::DeleteCue { number: 1 }),
            Ok(Effect::None)
        );
        assert_eq!(state.cues.current, None);
    }

    #[test]
    fn a_show_saved_before_looks_and_cues_reads_with_their_defaults() {
        let mut state = ShowState::default();
        state.cues.cues.push(state.cue_of_now("Open", 1.0));
        let mut json: serde_json::Value = serde_json::to_value(&state).unwrap_or_default();
        let object = json.as_object_mut().map(|o| {
            o.remove("stage_outputs");
            o.remove("cues");
        });
        assert!(object.is_some());
        for slot in json["slots"].as_array_mut().into_iter().flatten() {
            slot.as_object_mut().map(|s| s.remove("look"));
        }
        let old: ShowState = serde_json::from_value(json).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(old.stage_outputs, StageOutputs::default());
        assert_eq!(old.cues, CueList::default());
        assert_eq!(old.slots[0].look, SlotLook::default());
        assert_eq!(old.validate(), Ok(()));
    }

    /// Applies `command` as the bridge does and keeps the version it makes, as the bridge's
    /// files would; returns the kept versions by id.
    fn apply_and_keep(
        state: &mut ShowState,
        kept: &mut std::collections::BTreeMap<u64, ShowState>,
        command: &Command,
    ) {
        if state.history.versions.is_empty() {
            let id = state.history.next_id();
            kept.insert(id, state.version());
            state.history.record(crate::history::Version::of(
                id,
                0,
                crate::history::Change::First,
            ));
        }
        state.apply(command).expect("applied");
        let id = state.history.next_id();
        kept.insert(id, state.version());
        state.history.record(crate::history::Version::of(
            id,
            0,
            command.undo_change().expect("undoable"),
        ));
    }

    #[test]
    fn undo_goes_back_to_the_version_before_and_keeps_what_the_moment_decides() {
        let mut state = with_models(&["robot.glb"]);
        let mut kept = std::collections::BTreeMap::new();
        let model = Command::SetModel {
            slot: 2,
            model: Some("robot.glb".to_owned()),
        };
        apply_and_keep(&mut state, &mut kept, &model);
        let store = Command::StoreCue {
            number: 1,
            cue: Box::new(state.cue_of_now("robot", 0.0)),
        };
        apply_and_keep(&mut state, &mut kept, &store);
        assert_eq!(
            state.history.current().map(|v| v.what.as_str()),
            Some("cue 1 stored")
        );
        // What the moment decides: a pin, a recording, a blackout.
        state.slots[0].pinned_tracking_id = Some(7);
        state.blackout = true;
        state.recording = Some(RecordingStatus {
            file: "take.take".to_owned(),
            started_unix_micros: 1,
        });

        let Ok(Effect::Restore(id)) = state.apply(&Command::Undo) else {
            panic!("no undo");
        };
        let revision = state.revision;
        state.restore(&kept[&id], id).expect("restored");
        assert!(state.cues.cues.is_empty(), "the stored cue is undone");
        assert_eq!(state.slots[2].model.as_deref(), Some("robot.glb"));
        assert_eq!(state.slots[0].pinned_tracking_id, Some(7));
        assert!(state.blackout && state.recording.is_some());
        assert_eq!(state.models.len(), 1, "the library stays");
        assert!(state.revision > revision);
        assert_eq!(state.history.position, 1);

        // Once more back to the start, then forward again.
        let Ok(Effect::Restore(id)) = state.apply(&Command::Undo) else {
            panic!("no undo");
        };
        state.restore(&kept[&id], id).expect("restored");
        assert_eq!(state.slots[2].model, None);
        assert_eq!(
            state.apply(&Command::Undo),
            Err(CommandError::NotNow(said!("bridge-nothing-to-undo")))
        );
        let Ok(Effect::Restore(id)) = state.apply(&Command::Redo) else {
            panic!("no redo");
        };
        state.restore(&kept[&id], id).expect("restored");
        assert_eq!(state.slots[2].model.as_deref(), Some("robot.glb"));
        assert_eq!(state.validate(), Ok(()));
    }

    #[test]
    fn a_version_naming_a_model_that_is_gone_is_refused_and_changes_nothing() {
        let mut state = with_models(&["robot.glb", "dancer.vrm"]);
        let mut kept = std::collections::BTreeMap::new();
        for model in ["robot.glb", "dancer.vrm"] {
            let command = Command::SetModel {
                slot: 0,
                model: Some(model.to_owned()),
            };
            apply_and_keep(&mut state, &mut kept, &command);
        }
        state.models.retain(|m| m.name != "robot.glb");
        let before = state.clone();
        let Ok(Effect::Restore(id)) = state.apply(&Command::Undo) else {
            panic!("no undo");
        };
        let err = state.restore(&kept[&id], id).expect_err("refused");
        assert!(err.to_string().contains("robot.glb"), "{err}");
        assert_eq!(state, before);
        assert!(matches!(
            state.apply(&Command::Restore { version: 99 }),
            Err(CommandError::NotNow(_))
        ));
        // Actions are not undone: they have their own way back.
        assert_eq!(Command::Go(CueTarget::Next).undo_label(), None);
        assert_eq!(Command::SetBlackout(true).undo_label(), None);
        assert_eq!(
            Command::SetVisible {
                slot: 2,
                visible: false
            }
            .undo_label()
            .as_deref(),
            Some("slot 3 hidden")
        );
    }

    #[test]
    fn show_mode_locks_the_setup_and_leaves_what_runs_a_show() {
        let mut state = with_models(&["robot.glb"]);
        let mut kept = std::collections::BTreeMap::new();
        let smoothing = Command::SetFilter(FilterSettings {
            moving_average_frames: 4,
            ..FilterSettings::default()
        });
        apply_and_keep(&mut state, &mut kept, &smoothing);
        state
            .apply(&Command::SetMode(ShowMode::Show))
            .expect("locked");
        let locked = [
            smoothing.clone(),
            Command::SetCalibration(CalibrationSettings::default()),
            Command::SetSource(SourceChoice::default()),
            Command::DeleteCue { number: 1 },
            Command::RemoveStageOutput {
                name: "side".to_owned(),
            },
            Command::SetKeepNodeStreams(false),
        ];
        for command in locked {
            assert!(command.is_setup(), "{command:?}");
            assert_eq!(refused(&mut state, command), CommandError::Locked);
        }
        // Undo would change the smoothing: refused, nothing changed.
        let before = state.clone();
        let Ok(Effect::Restore(id)) = state.apply(&Command::Undo) else {
            panic!("no undo");
        };
        let err = state.restore(&kept[&id], id).expect_err("locked");
        assert!(err.to_string().contains("locked for the show"), "{err}");
        assert_eq!(state, before);
        // What runs a show goes on, and undo of it too.
        let hide = Command::SetVisible {
            slot: 0,
            visible: false,
        };
        apply_and_keep(&mut state, &mut kept, &hide);
        let Ok(Effect::Restore(id)) = state.apply(&Command::Undo) else {
            panic!("no undo");
        };
        state
            .restore(&kept[&id], id)
            .expect("a hide undone in show mode");
        assert!(state.slots[0].visible);
        assert_eq!(state.mode, ShowMode::Show, "a version never unlocks");
        for command in [
            Command::SetModel {
                slot: 1,
                model: Some("robot.glb".to_owned()),
            },
            Command::SetBlackout(true),
            Command::StartRecording,
            Command::SetMode(ShowMode::Rehearsal),
        ] {
            assert!(!command.is_setup());
            state.apply(&command).expect("runs the show");
        }
        state.apply(&smoothing).expect("unlocked");
    }
}
