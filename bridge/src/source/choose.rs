//! The source the show asks for, as a backend the supervisor can open.

use std::path::{Path, PathBuf};

use shared::source::SourceChoice;

use super::camera::feed::{CameraFeeds, CameraSetup};
use super::camera::source::CameraBackend;
use super::demo::{DemoBackend, Scenario};
use super::k4abt::K4abtBackend;
use super::replay::ReplayBackend;
use super::{Backend, SensorOptions};

/// The backend for `choice`; takes are read from `takes_dir`, camera pages' pictures from
/// `cameras`.
pub fn backend_for(
    choice: &SourceChoice,
    takes_dir: &Path,
    sensors: &SensorOptions,
    cameras: &CameraFeeds,
) -> Box<dyn Backend> {
    match choice {
        SourceChoice::Demo { seed } => Box::new(DemoBackend {
            seed: *seed,
            scenario: Scenario::Show,
        }),
        SourceChoice::CalmDemo => Box::new(DemoBackend {
            seed: 1,
            scenario: Scenario::Calm,
        }),
        SourceChoice::Take {
            file,
            speed,
            looped,
        } => Box::new(ReplayBackend {
            path: takes_dir.join(file),
            speed: *speed,
            looped: *looped,
            start_s: 0.0,
            in_step: false,
        }),
        SourceChoice::File {
            path,
            speed,
            looped,
        } => Box::new(ReplayBackend {
            path: PathBuf::from(path),
            speed: *speed,
            looped: *looped,
            start_s: 0.0,
            in_step: false,
        }),
        SourceChoice::AzureKinect { processing, device } => {
            Box::new(K4abtBackend::new(sensors.k4a.clone(), *processing, *device))
        }
        SourceChoice::Kinect2 => kinect2(sensors),
        // The bridge's own: it opens the node link with what it holds (`pipeline_task`).
        SourceChoice::Nodes => Box::new(Unsupported {
            name: "sensors (fused)",
            why: "the fused sensors are the bridge's source, not a node's",
        }),
        SourceChoice::Cameras { mount, slots } => {
            cameras.set_setup(CameraSetup {
                mount: *mount,
                slots: slots.clone(),
            });
            Box::new(CameraBackend {
                feeds: cameras.clone(),
            })
        }
    }
}

#[cfg(windows)]
fn kinect2(sensors: &SensorOptions) -> Box<dyn Backend> {
    Box::new(super::kinect2::Kinect2Backend::new(
        sensors.kinect2_dirs.clone(),
    ))
}

#[cfg(not(windows))]
fn kinect2(_sensors: &SensorOptions) -> Box<dyn Backend> {
    Box::new(Unsupported {
        name: "Kinect v2",
        why: "the Kinect for Windows SDK 2.0 runs only on Windows: run the bridge on the Windows \
              PC the Kinect is plugged into",
    })
}

/// A source this build cannot open, and why: reported like any missing sensor.
pub struct Unsupported {
    /// The source's name.
    pub name: &'static str,
    /// Why it cannot be opened.
    pub why: &'static str,
}

impl Backend for Unsupported {
    fn name(&self) -> String {
        self.name.to_owned()
    }

    fn open(&mut self) -> Result<Box<dyn super::Source>, super::SourceError> {
        Err(super::SourceError::Unavailable(self.why.to_owned()))
    }
}
