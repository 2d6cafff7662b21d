//! The Azure Kinect / Orbbec Femto source: the depth camera through `k4a`, bodies through
//! Microsoft's Body Tracking SDK, both loaded at run time from configurable folders.
//!
//! - [`ffi`]: loading the libraries and their handles;
//! - [`version`]: which tracker configuration layout the installed SDK takes;
//! - [`convert`]: the SDK's skeleton onto ours (pure).

pub mod convert;
pub mod ffi;
pub mod version;

use std::path::PathBuf;
use std::sync::Arc;
use std::time::{Duration, Instant};

use shared::source::ProcessingMode;

use self::ffi::{Device, K4a, K4abt, Tracker, Wait};
use self::version::TrackerLayout;
use super::{Backend, Poll, RawFrame, Source, SourceError};

/// How long one call waits for a capture, ms.
const CAPTURE_WAIT_MS: i32 = 40;
/// A tracker that gives no result for this long while captures come has stopped.
const TRACKER_SILENT: Duration = Duration::from_secs(10);

/// Where to look for the SDKs, and what the operator said about them.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct K4aOptions {
    /// Folders searched first, in order (the Orbbec wrapper's, the SDKs' install folders); the
    /// system's search path comes after them.
    pub dirs: Vec<PathBuf>,
    /// The Body Tracking SDK's version, when the probe cannot tell.
    pub layout: Option<TrackerLayout>,
}

impl K4aOptions {
    /// The folders to search: the operator's, then the SDKs' usual install folders.
    pub fn search_dirs(&self) -> Vec<PathBuf> {
        let mut dirs = self.dirs.clone();
        let usual: &[&str] = if cfg!(windows) {
            &[
                r"C:\Program Files\Azure Kinect Body Tracking SDK\sdk\windows-desktop\amd64\release\bin",
                r"C:\Program Files\Azure Kinect SDK v1.4.1\sdk\windows-desktop\amd64\release\bin",
                r"C:\Program Files\OrbbecSDK K4A Wrapper\bin",
            ]
        } else {
            &[
                "/usr/lib/x86_64-linux-gnu",
                "/opt/OrbbecSDK_K4A_Wrapper/lib",
            ]
        };
        dirs.extend(usual.iter().map(PathBuf::from));
        dirs
    }

    /// Loads both libraries (k4a first: k4abt needs it), saying where and which version.
    pub fn load(&self) -> Result<Loaded, String> {
        let dirs = self.search_dirs();
        let k4a = K4a::load(&dirs)?;
        let (k4abt, because) = K4abt::load(&dirs, self.layout)?;
        Ok(Loaded {
            k4a,
            k4abt,
            because,
        })
    }
}

/// Both SDKs, loaded.
pub struct Loaded {
    /// The sensor SDK (Microsoft's or Orbbec's).
    pub k4a: Arc<K4a>,
    /// The body tracking SDK.
    pub k4abt: Arc<K4abt>,
    /// How its version was decided.
    pub because: String,
}

/// An Azure Kinect or Femto as a source. The libraries are loaded on the first open and kept;
/// a failed load is tried again at every open (the operator may install the SDK meanwhile).
pub struct K4abtBackend {
    options: K4aOptions,
    processing: ProcessingMode,
    device: u32,
    loaded: Option<Loaded>,
    /// Opens so far: k4abt numbers bodies from 1 in every session, so ids carry the session.
    sessions: u32,
}

impl K4abtBackend {
    /// Device `device`, tracked as `processing` says, with the SDKs found through `options`.
    pub fn new(options: K4aOptions, processing: ProcessingMode, device: u32) -> Self {
        Self {
            options,
            processing,
            device,
            loaded: None,
            sessions: 0,
        }
    }
}

impl Backend for K4abtBackend {
    fn name(&self) -> String {
        format!(
            "Azure Kinect #{} ({})",
            self.device,
            self.processing.label()
        )
    }

    fn open(&mut self) -> Result<Box<dyn Source>, SourceError> {
        if self.loaded.is_none() {
            let loaded = self.options.load().map_err(SourceError::Unavailable)?;
            tracing::info!(
                "k4a from {}, Body Tracking SDK {} from {} ({})",
                loaded.k4a.path.display(),
                loaded.k4abt.layout.label(),
                loaded.k4abt.path.display(),
                loaded.because
            );
            self.loaded = Some(loaded);
        }
        let Some(loaded) = &self.loaded else {
            return Err(SourceError::Unavailable(
                "the SDKs are not loaded".to_owned(),
            ));
        };
        if loaded.k4abt.layout == TrackerLayout::V1_0 && !self.processing.in_sdk_1_0() {
            return Err(SourceError::Unavailable(format!(
                "{} processing needs Body Tracking SDK 1.1; 1.0 is installed (choose GPU or CPU)",
                self.processing.label()
            )));
        }
        let count = loaded.k4a.installed_count();
        if self.device >= count {
            return Err(SourceError::Unavailable(match count {
                0 => "no Azure Kinect or Femto is plugged in".to_owned(),
                n => format!("sensor #{} was chosen but {n} is plugged in", self.device),
            }));
        }
        let mut device =
            Device::open(&loaded.k4a, self.device).map_err(SourceError::Unavailable)?;
        device.start_depth().map_err(SourceError::Unavailable)?;
        let calibration = device.calibration().map_err(SourceError::Unavailable)?;
        let tracker = Tracker::create(&loaded.k4abt, &calibration, self.processing.sdk_value())
            .map_err(SourceError::Unavailable)?;
        self.sessions += 1;
        tracing::info!(
            "sensor #{} ({}) open, tracking bodies on the {}",
            self.device,
            device
                .serial()
                .unwrap_or_else(|| "no serial number".to_owned()),
            self.processing.label()
        );
        Ok(Box::new(K4abtSource {
            tracker,
            device,
            session: u64::from(self.sessions),
            last_result: Instant::now(),
        }))
    }
}

/// An open device and its tracker. The tracker is dropped first (field order).
struct K4abtSource {
    tracker: Tracker,
    device: Device,
    session: u64,
    last_result: Instant,
}

impl Source for K4abtSource {
    fn next_frame(&mut self) -> Result<Poll, SourceError> {
        match self.device.capture(CAPTURE_WAIT_MS) {
            // A full tracker queue: drop this capture, the next is newer (real time, not every
            // frame).
            Wait::Ready(capture) => match self.tracker.enqueue(&capture, 0) {
                Wait::Ready(()) | Wait::Timeout => {}
                Wait::Failed => {
                    return Err(SourceError::Failed(
                        "the body tracker refused a capture".to_owned(),
                    ));
                }
            },
            Wait::Timeout => {}
            Wait::Failed => {
                return Err(SourceError::Failed(
                    "the sensor stopped sending images (unplugged?)".to_owned(),
                ));
            }
        }
        match self.tracker.pop(0) {
            Wait::Ready(frame) => {
                self.last_result = Instant::now();
                let bodies = frame
                    .bodies()
                    .into_iter()
                    .map(|(id, joints)| {
                        convert::body_from_k4abt((self.session << 32) | u64::from(id), &joints)
                    })
                    .collect();
                Ok(Poll::Frame(RawFrame {
                    sensor_time_micros: frame.device_timestamp_usec(),
                    bodies,
                    // k4abt finds no floor: calibration uses the sensor's height.
                    floor_plane: None,
                }))
            }
            Wait::Timeout if self.last_result.elapsed() > TRACKER_SILENT => {
                Err(SourceError::Failed(format!(
                    "the body tracker gave no result for {} s",
                    TRACKER_SILENT.as_secs()
                )))
            }
            Wait::Timeout => Ok(Poll::Idle),
            Wait::Failed => Err(SourceError::Failed("the body tracker failed".to_owned())),
        }
    }
}
