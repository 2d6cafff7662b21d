//! Rehearsal and show modes: in show mode the setup (calibration, filters, tracking, the source,
//! outputs, looks, the cue list, the libraries) is locked, on the bridge as well as on every
//! dashboard, until one deliberate unlock. What runs a show stays: GO and Back, the blackout,
//! hide and show, a slot's model, pins and swaps, recording, the replay's transport, undo.

use serde::{Deserialize, Serialize};

use crate::show::Command;

/// Whether the setup may be changed.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum ShowMode {
    /// Everything may be changed.
    #[default]
    Rehearsal,
    /// The setup is locked; the show runs.
    Show,
}

impl ShowMode {
    /// The mode's name on the dashboard.
    pub fn label(self) -> &'static str {
        match self {
            Self::Rehearsal => "rehearsal",
            Self::Show => "show",
        }
    }
}

impl Command {
    /// Whether this command changes the setup, which show mode locks. What runs a show (and
    /// undo, which is checked against the lock by what it would change) is not.
    pub fn is_setup(&self) -> bool {
        match self {
            Self::SetFilter(_)
            | Self::SetTrack(_)
            | Self::SetCalibration(_)
            | Self::SetSource(_)
            | Self::MeasureCameras(_)
            | Self::CalibrateNodes(_)
            | Self::SetVmc(_)
            | Self::SetOscOut(_)
            | Self::SetOscIn(_)
            | Self::SetSlotLook { .. }
            | Self::SetStageOutput(_)
            | Self::RemoveStageOutput { .. }
            | Self::StoreCue { .. }
            | Self::DeleteCue { .. }
            | Self::SetKeepNodeStreams(_)
            | Self::FuseAgain { .. }
            | Self::DeleteFile { .. }
            | Self::RenameFile { .. } => true,
            Self::SetModel { .. }
            | Self::SetVisible { .. }
            | Self::SetSkeleton { .. }
            | Self::Pin { .. }
            | Self::Swap { .. }
            | Self::StartRecording
            | Self::StopRecording
            | Self::Transport(_)
            | Self::Go(_)
            | Self::SetBlackout(_)
            | Self::Undo
            | Self::Redo
            | Self::Restore { .. }
            | Self::SetMode(_) => false,
        }
    }
}
