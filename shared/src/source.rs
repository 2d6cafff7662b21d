//! What feeds the stage: the operator's choice of source (saved in the show), the replay
//! transport, and what the bridge reports about the running source and the sensors it found.

use serde::{Deserialize, Serialize};

use crate::said;
use crate::said::Said;

/// Replay speeds the operator may choose.
pub const REPLAY_SPEEDS: std::ops::RangeInclusive<f32> = 0.1..=10.0;

/// Replay speeds the command line may ask for a recording: up to a hundred times, for soak
/// tests and for skimming a long take.
pub const COMMAND_LINE_REPLAY_SPEEDS: std::ops::RangeInclusive<f32> = 0.1..=100.0;

/// How many depth sensors one bridge may be asked to open by index.
pub const MAX_DEVICE_INDEX: u32 = 7;

/// What the body-tracking source is.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum SourceChoice {
    /// The built-in demo performers.
    Demo {
        /// Seed of the demo's noise.
        seed: u64,
    },
    /// A recording in the show's takes folder.
    Take {
        /// Its file name there.
        file: String,
        /// Playback speed (1 = as recorded).
        speed: f32,
        /// Start over at the end.
        looped: bool,
    },
    /// A recording named on the bridge's command line, anywhere on disk. Only the command line
    /// chooses it: a dashboard picks from the takes folder.
    File {
        /// The file's path on the bridge's machine.
        path: String,
        /// Playback speed.
        speed: f32,
        /// Start over at the end.
        looped: bool,
    },
    /// A Kinect for Windows v2 through its SDK (Windows only).
    Kinect2,
    /// An Azure Kinect, or an Orbbec Femto through Orbbec's K4A wrapper, with Microsoft's body
    /// tracking SDK.
    AzureKinect {
        /// Where the body tracking runs.
        processing: ProcessingMode,
        /// Which device, from 0.
        device: u32,
    },
    /// Camera pages (`/camera`): one performer per camera, all mounted alike.
    Cameras {
        /// How the cameras are mounted.
        mount: crate::camera::CameraMount,
        /// The cameras the operator put on slots (shows saved before there was a choice have
        /// none).
        #[serde(default)]
        slots: crate::camera::CameraSlots,
    },
    /// The show's sensor nodes (`kehastus node` on the sensor PCs), placed by the walk
    /// calibration and fused into one body per performer.
    Nodes,
    /// The calm demo: six performers side by side who stay on their slots, sway and wave, for
    /// rehearsing the dashboard.
    CalmDemo,
}

impl Default for SourceChoice {
    fn default() -> Self {
        Self::Demo { seed: 1 }
    }
}

impl SourceChoice {
    /// A short name for logs: the English of [`Self::said`].
    pub fn label(&self) -> String {
        self.said().english()
    }

    /// Its short name, said in a page's language.
    pub fn said(&self) -> Said {
        match self {
            Self::Demo { .. } => said!("bridge-source-demo"),
            Self::Take { file, .. } => said!("bridge-source-take", file = file),
            Self::File { path, .. } => said!("bridge-source-file", path = path),
            Self::Kinect2 => said!("bridge-source-kinect2"),
            Self::AzureKinect { processing, device } => said!(
                "bridge-source-azure",
                device = *device,
                processing = processing.label()
            ),
            Self::Cameras { .. } => said!("bridge-source-cameras"),
            Self::Nodes => said!("bridge-source-nodes"),
            Self::CalmDemo => said!("bridge-source-calm-demo"),
        }
    }

    /// Whether `other` is the same source with other playback settings (speed, loop): those
    /// change a running replay, anything else starts the new source.
    pub fn same_source(&self, other: &Self) -> bool {
        match (self, other) {
            (Self::Take { file: a, .. }, Self::Take { file: b, .. }) => a == b,
            (Self::File { path: a, .. }, Self::File { path: b, .. }) => a == b,
            // A new mount changes where the cameras' bodies stand, not who they are.
            (Self::Cameras { .. }, Self::Cameras { .. }) => true,
            _ => self == other,
        }
    }

    /// The playback speed and loop of a replay.
    pub fn playback(&self) -> Option<(f32, bool)> {
        match self {
            Self::Take { speed, looped, .. } | Self::File { speed, looped, .. } => {
                Some((*speed, *looped))
            }
            _ => None,
        }
    }

    /// Checks the values a dashboard may send: a take's name, the speed, the device index. The
    /// take's presence in the library is checked by the show.
    pub fn validate(&self) -> Result<(), String> {
        let speeds = match self {
            Self::File { .. } => COMMAND_LINE_REPLAY_SPEEDS,
            _ => REPLAY_SPEEDS,
        };
        if let Some((speed, _)) = self.playback()
            && !(speed.is_finite() && speeds.contains(&speed))
        {
            return Err(format!(
                "replay speed must be between {} and {}, not {speed}",
                speeds.start(),
                speeds.end()
            ));
        }
        match self {
            Self::Take { file, .. } => crate::names::validate_take_name(file),
            Self::File { path, .. } if path.is_empty() || path.len() > 4096 => {
                Err("a recording's path must be 1 to 4096 bytes long".to_owned())
            }
            Self::AzureKinect { device, .. } if *device > MAX_DEVICE_INDEX => Err(format!(
                "there is no sensor #{device}: devices are numbered 0 to {MAX_DEVICE_INDEX}"
            )),
            Self::Cameras { mount, slots } => {
                mount.validate()?;
                crate::camera::validate_camera_slots(slots)
            }
            _ => Ok(()),
        }
    }
}

/// Where Microsoft's body tracking runs its network.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum ProcessingMode {
    /// The SDK's default GPU path (DirectML on Windows, CUDA on Linux).
    #[default]
    Gpu,
    /// The CPU: slow (a few frames per second) but needs no graphics card.
    Cpu,
    /// NVIDIA CUDA (SDK 1.1 and later).
    Cuda,
    /// DirectML, any DirectX 12 GPU on Windows (SDK 1.1 and later).
    DirectMl,
    /// NVIDIA TensorRT (SDK 1.1 and later).
    TensorRt,
}

impl ProcessingMode {
    /// Every mode, for the dashboard's picker.
    pub const ALL: [Self; 5] = [
        Self::Gpu,
        Self::Cpu,
        Self::Cuda,
        Self::DirectMl,
        Self::TensorRt,
    ];

    /// The mode's name for people.
    pub fn label(self) -> &'static str {
        match self {
            Self::Gpu => "GPU",
            Self::Cpu => "CPU",
            Self::Cuda => "CUDA",
            Self::DirectMl => "DirectML",
            Self::TensorRt => "TensorRT",
        }
    }

    /// The SDK's `k4abt_tracker_processing_mode_t` value.
    pub fn sdk_value(self) -> i32 {
        match self {
            Self::Gpu => 0,
            Self::Cpu => 1,
            Self::Cuda => 2,
            Self::TensorRt => 3,
            Self::DirectMl => 4,
        }
    }

    /// Whether body tracking SDK 1.0 knows this mode (it has only GPU and CPU).
    pub fn in_sdk_1_0(self) -> bool {
        matches!(self, Self::Gpu | Self::Cpu)
    }
}

/// What a replay should do now.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum Transport {
    /// Go on playing.
    Play,
    /// Hold the current frame.
    Pause,
    /// Jump to a time from the recording's start, seconds.
    Seek {
        /// Seconds from the start.
        at_s: f32,
    },
}

impl Transport {
    /// Checks a seek's time.
    pub fn validate(&self) -> Result<(), String> {
        match self {
            Self::Seek { at_s } if !(at_s.is_finite() && (0.0..=86_400.0).contains(at_s)) => Err(
                format!("a seek must go to 0 to 86400 s into the recording, not {at_s}"),
            ),
            _ => Ok(()),
        }
    }
}

/// A recording in the show's takes folder.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TakeInfo {
    /// The file name: its name in commands.
    pub name: String,
    /// Its size, bytes.
    pub size_bytes: u64,
    /// Frames in it (0 when it cannot be read).
    pub frames: u32,
    /// How long it plays at speed 1, seconds.
    pub duration_s: f32,
    /// Why it cannot be replayed, if the bridge found it broken.
    pub problem: Option<String>,
    /// The sensor nodes whose own streams it kept (`<take>.nodes/<node>.take`), by name: a take
    /// with some can be fused again.
    #[serde(default)]
    pub node_streams: Vec<String>,
}

/// Where the running source stands.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub enum SourceState {
    /// Opening the device or file.
    #[default]
    Starting,
    /// Delivering frames.
    Running,
    /// It failed or is missing; the bridge tries again by itself.
    Retrying {
        /// Why, in words for the operator.
        reason: String,
        /// Attempts since it last ran.
        attempt: u32,
    },
    /// A replay that played to its end (and does not loop).
    Ended,
}

/// Where a replay is.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct ReplayProgress {
    /// Seconds from the recording's start.
    pub position_s: f32,
    /// The recording's length, seconds.
    pub duration_s: f32,
    /// Held by the operator.
    pub paused: bool,
    /// Playback speed.
    pub speed: f32,
    /// Starts over at the end.
    pub looped: bool,
}

/// The running source, as the dashboard and `/healthz` see it.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct SourceHealth {
    /// What it is ("demo performers", "Azure Kinect / Femto #0 (GPU)").
    pub name: String,
    /// Where it stands.
    pub state: SourceState,
    /// Frames delivered since it was chosen.
    pub frames: u64,
    /// How often it failed and was opened again since it was chosen.
    pub restarts: u32,
    /// For replays, where they are.
    pub replay: Option<ReplayProgress>,
}

/// The kinds of depth sensor the bridge can read.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum SensorKind {
    /// Kinect for Windows v2.
    Kinect2,
    /// Azure Kinect or Orbbec Femto (K4A + body tracking).
    AzureKinect,
}

/// What the bridge found of one kind of sensor: whether it can be used, and why not.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SensorReport {
    /// The kind.
    pub kind: SensorKind,
    /// Whether the source can run on this machine at all (its SDK loads here); one that cannot
    /// is not offered. A runnable one may still wait for its device to be plugged in.
    pub runnable: bool,
    /// Whether the source can be chosen now (libraries found, a device plugged in).
    pub available: bool,
    /// The devices found (serial numbers or names).
    pub devices: Vec<String>,
    /// What was found or what is missing, in words for the operator (English).
    pub detail: String,
    /// The same as a sentence, to say in the page's language.
    #[serde(default)]
    pub said: Option<Said>,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn choices_are_checked() {
        let take = |file: &str, speed: f32| SourceChoice::Take {
            file: file.to_owned(),
            speed,
            looped: false,
        };
        assert!(take("rehearsal.take", 1.0).validate().is_ok());
        assert!(take("kinectron.json", 0.1).validate().is_ok());
        for bad in ["../show.json", "a/b.take", ".x.take", "x.exe", ""] {
            assert!(take(bad, 1.0).validate().is_err(), "{bad}");
        }
        for speed in [0.0, -1.0, f32::NAN, f32::INFINITY, 11.0] {
            assert!(take("a.take", speed).validate().is_err(), "{speed}");
        }
        // The command line may skim a recording faster than a dashboard may play a take.
        let file = |speed: f32| SourceChoice::File {
            path: "/shows/long.take".to_owned(),
            speed,
            looped: true,
        };
        assert!(file(100.0).validate().is_ok());
        assert!(file(101.0).validate().is_err());
        let device = |device| SourceChoice::AzureKinect {
            processing: ProcessingMode::Cpu,
            device,
        };
        assert!(device(0).validate().is_ok());
        assert!(device(8).validate().is_err());
        assert!(
            Transport::Seek { at_s: f32::NAN }.validate().is_err()
                && Transport::Seek { at_s: 3.0 }.validate().is_ok()
        );
    }

    #[test]
    fn speed_and_loop_do_not_make_another_source() {
        let a = SourceChoice::Take {
            file: "a.take".to_owned(),
            speed: 1.0,
            looped: false,
        };
        let faster = SourceChoice::Take {
            file: "a.take".to_owned(),
            speed: 2.0,
            looped: true,
        };
        assert!(a.same_source(&faster));
        assert!(!a.same_source(&SourceChoice::Demo { seed: 1 }));
        assert!(!SourceChoice::Demo { seed: 1 }.same_source(&SourceChoice::Demo { seed: 2 }));
    }
}
