//! The Kinect for Windows v2 source (Windows only): the SDK 2.0's COM interfaces, declared here
//! in the SDK's vtable order (sensor brief §1.8, checked against `Kinect.h` and
//! `Kinect.Face.h`), with `Kinect20.dll` loaded at run time so the bridge starts on a PC without
//! the SDK and says what is missing. The face tracker (`Kinect20.Face.dll`) turns the head
//! where it is installed; without it the head follows the neck.
//!
//! The conversion of what the SDK gives is [`super::kinect2_convert`], pure and tested on every
//! platform; this file only calls the SDK.
#![expect(
    unsafe_code,
    reason = "COM calls into the Kinect for Windows SDK, loaded at run time; each call's contract is Kinect.h's"
)]
#![expect(
    non_snake_case,
    reason = "the COM methods keep the SDK's names, so they can be checked against Kinect.h"
)]

use std::ffi::c_void;
use std::path::PathBuf;
use std::time::{Duration, Instant};

use shared::JointId;
use shared::said;
use shared::source::SensorKind;
use windows_core::{HRESULT, IUnknown, IUnknown_Vtbl, interface};

use super::BackendProbe;
use super::kinect2_convert::{
    SdkBody, SdkJoint, SdkJointOrientation, Vector4, body_from_sdk, floor_from_sdk,
    micros_from_ticks,
};
use super::{Backend, Poll, RawFrame, Source, SourceError};

/// The SDK's body count.
const BODY_COUNT: usize = 6;
/// `E_PENDING`: no new frame yet.
const E_PENDING: HRESULT = HRESULT(0x8000_000A_u32 as i32);
/// `FaceFrameFeatures_RotationOrientation`.
const FACE_ROTATION: u32 = 0x10;
/// How long a sensor just opened may take to say it is there.
const AVAILABLE_WITHIN: Duration = Duration::from_secs(3);
/// How often a running sensor is asked whether it is still plugged in.
const AVAILABILITY_EVERY: Duration = Duration::from_millis(500);

type Out = *mut *mut c_void;

#[interface("3C6EBA94-0DE1-4360-B6D4-653A10794C8B")]
unsafe trait IKinectSensor: IUnknown {
    fn SubscribeIsAvailableChanged(&self, handle: *mut isize) -> HRESULT;
    fn UnsubscribeIsAvailableChanged(&self, handle: isize) -> HRESULT;
    fn GetIsAvailableChangedEventData(&self, handle: isize, args: Out) -> HRESULT;
    fn Open(&self) -> HRESULT;
    fn Close(&self) -> HRESULT;
    fn get_IsOpen(&self, open: *mut u8) -> HRESULT;
    fn get_IsAvailable(&self, available: *mut u8) -> HRESULT;
    fn get_ColorFrameSource(&self, source: Out) -> HRESULT;
    fn get_DepthFrameSource(&self, source: Out) -> HRESULT;
    fn get_BodyFrameSource(&self, source: *mut Option<IBodyFrameSource>) -> HRESULT;
}

#[interface("BB94A78A-458C-4608-AC69-34FEAD1E3BAE")]
unsafe trait IBodyFrameSource: IUnknown {
    fn SubscribeFrameCaptured(&self, handle: *mut isize) -> HRESULT;
    fn UnsubscribeFrameCaptured(&self, handle: isize) -> HRESULT;
    fn GetFrameCapturedEventData(&self, handle: isize, args: Out) -> HRESULT;
    fn get_IsActive(&self, active: *mut u8) -> HRESULT;
    fn get_BodyCount(&self, count: *mut i32) -> HRESULT;
    fn OpenReader(&self, reader: *mut Option<IBodyFrameReader>) -> HRESULT;
}

#[interface("45532DF5-A63C-418F-A39F-C567936BC051")]
unsafe trait IBodyFrameReader: IUnknown {
    fn SubscribeFrameArrived(&self, handle: *mut isize) -> HRESULT;
    fn UnsubscribeFrameArrived(&self, handle: isize) -> HRESULT;
    fn GetFrameArrivedEventData(&self, handle: isize, args: Out) -> HRESULT;
    fn AcquireLatestFrame(&self, frame: *mut Option<IBodyFrame>) -> HRESULT;
}

#[interface("52884F1F-94D7-4B57-BF87-9226950980D5")]
unsafe trait IBodyFrame: IUnknown {
    fn GetAndRefreshBodyData(&self, capacity: u32, bodies: *mut Option<IBody>) -> HRESULT;
    fn get_FloorClipPlane(&self, plane: *mut Vector4) -> HRESULT;
    fn get_RelativeTime(&self, time: *mut i64) -> HRESULT;
}

#[interface("46AEF731-98B0-4D18-827B-933758678F4A")]
unsafe trait IBody: IUnknown {
    fn GetJoints(&self, capacity: u32, joints: *mut SdkJoint) -> HRESULT;
    fn GetJointOrientations(
        &self,
        capacity: u32,
        orientations: *mut SdkJointOrientation,
    ) -> HRESULT;
    fn get_Engaged(&self, engaged: *mut i32) -> HRESULT;
    fn GetExpressionDetectionResults(&self, capacity: u32, results: *mut i32) -> HRESULT;
    fn GetActivityDetectionResults(&self, capacity: u32, results: *mut i32) -> HRESULT;
    fn GetAppearanceDetectionResults(&self, capacity: u32, results: *mut i32) -> HRESULT;
    fn get_HandLeftState(&self, state: *mut i32) -> HRESULT;
    fn get_HandLeftConfidence(&self, confidence: *mut i32) -> HRESULT;
    fn get_HandRightState(&self, state: *mut i32) -> HRESULT;
    fn get_HandRightConfidence(&self, confidence: *mut i32) -> HRESULT;
    fn get_ClippedEdges(&self, edges: *mut u32) -> HRESULT;
    fn get_TrackingId(&self, id: *mut u64) -> HRESULT;
    fn get_IsTracked(&self, tracked: *mut u8) -> HRESULT;
}

#[interface("3A348391-43AD-F7D8-437D-D790FA5833DE")]
unsafe trait IFaceFrameSource: IUnknown {
    fn get_IsActive(&self, active: *mut u8) -> HRESULT;
    fn OpenReader(&self, reader: *mut Option<IFaceFrameReader>) -> HRESULT;
    fn get_KinectSensor(&self, sensor: Out) -> HRESULT;
    fn SubscribeTrackingIdLost(&self, handle: *mut isize) -> HRESULT;
    fn UnsubscribeTrackingIdLost(&self, handle: isize) -> HRESULT;
    fn GetTrackingIdLostEventData(&self, handle: isize, args: Out) -> HRESULT;
    fn get_TrackingId(&self, id: *mut u64) -> HRESULT;
    fn put_TrackingId(&self, id: u64) -> HRESULT;
}

#[interface("AD0D735F-4E42-82BB-5C03-1BBE5E24CB19")]
unsafe trait IFaceFrameReader: IUnknown {
    fn SubscribeFrameArrived(&self, handle: *mut isize) -> HRESULT;
    fn UnsubscribeFrameArrived(&self, handle: isize) -> HRESULT;
    fn GetFrameArrivedEventData(&self, handle: isize, args: Out) -> HRESULT;
    fn AcquireLatestFrame(&self, frame: *mut Option<IFaceFrame>) -> HRESULT;
}

#[interface("5A59B4D1-489E-7211-9676-44AF6E22E247")]
unsafe trait IFaceFrame: IUnknown {
    fn get_FaceFrameResult(&self, result: *mut Option<IFaceFrameResult>) -> HRESULT;
    fn get_TrackingId(&self, id: *mut u64) -> HRESULT;
}

#[interface("8873C3F1-445F-BD37-404C-ED92C2906523")]
unsafe trait IFaceFrameResult: IUnknown {
    fn get_RelativeTime(&self, time: *mut i64) -> HRESULT;
    fn get_FaceFrameFeatures(&self, features: *mut u32) -> HRESULT;
    fn get_TrackingId(&self, id: *mut u64) -> HRESULT;
    fn get_FaceRotationQuaternion(&self, rotation: *mut Vector4) -> HRESULT;
}

type GetDefaultKinectSensor = unsafe extern "system" fn(*mut Option<IKinectSensor>) -> HRESULT;
type CreateFaceFrameSource =
    unsafe extern "system" fn(*mut c_void, u64, u32, *mut Option<IFaceFrameSource>) -> HRESULT;

/// A library from the first of `dirs` that has it, else from the system's search path.
fn load(name: &str, dirs: &[PathBuf]) -> Result<(PathBuf, libloading::Library), String> {
    let mut tried = Vec::new();
    for path in dirs
        .iter()
        .map(|d| d.join(name))
        .chain([PathBuf::from(name)])
    {
        // SAFETY: loading runs the SDK's initialisers; the folders are the operator's.
        match unsafe { libloading::Library::new(&path) } {
            Ok(library) => return Ok((path, library)),
            Err(err) => tried.push(format!("{}: {err}", path.display())),
        }
    }
    Err(format!(
        "{name} not found (looked in: {})",
        tried.join("; ")
    ))
}

/// The SDK's entry points, loaded.
struct Sdk {
    get_default_sensor: GetDefaultKinectSensor,
    create_face_source: Option<CreateFaceFrameSource>,
    _kinect: libloading::Library,
    _face: Option<libloading::Library>,
    path: PathBuf,
    face: Result<PathBuf, String>,
}

impl Sdk {
    fn load(dirs: &[PathBuf]) -> Result<Self, String> {
        let (path, kinect) = load("Kinect20.dll", dirs)?;
        // SAFETY: `HRESULT GetDefaultKinectSensor(IKinectSensor**)`, Kinect.h.
        let get_default_sensor: GetDefaultKinectSensor = unsafe {
            *kinect.get(b"GetDefaultKinectSensor\0").map_err(|err| {
                format!(
                    "{}: GetDefaultKinectSensor is missing: {err}",
                    path.display()
                )
            })?
        };
        let (face_library, create_face_source, face) = match load("Kinect20.Face.dll", dirs) {
            Ok((face_path, library)) => {
                // SAFETY: `HRESULT CreateFaceFrameSource(IKinectSensor*, UINT64, DWORD,
                // IFaceFrameSource**)`, Kinect.Face.h.
                let create =
                    unsafe { library.get::<CreateFaceFrameSource>(b"CreateFaceFrameSource\0") }
                        .map(|f| *f)
                        .ok();
                (Some(library), create, Ok(face_path))
            }
            Err(err) => (None, None, Err(err)),
        };
        Ok(Self {
            get_default_sensor,
            create_face_source,
            _kinect: kinect,
            _face: face_library,
            path,
            face,
        })
    }

    fn sensor(&self) -> Result<IKinectSensor, String> {
        let mut sensor = None;
        // SAFETY: a valid out pointer for an interface.
        unsafe { (self.get_default_sensor)(&raw mut sensor) }
            .ok()
            .map_err(|err| format!("GetDefaultKinectSensor failed: {err}"))?;
        sensor.ok_or_else(|| "GetDefaultKinectSensor gave no sensor".to_owned())
    }
}

fn is_available(sensor: &IKinectSensor) -> bool {
    let mut available = 0u8;
    // SAFETY: a live sensor and a valid out pointer.
    unsafe { sensor.get_IsAvailable(&raw mut available) }.is_ok() && available != 0
}

/// Waits up to `within` for an opened sensor to say a device is there.
fn wait_available(sensor: &IKinectSensor, within: Duration) -> bool {
    let until = Instant::now() + within;
    while Instant::now() < until {
        if is_available(sensor) {
            return true;
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    false
}

/// The Kinect v2 as a source.
pub struct Kinect2Backend {
    dirs: Vec<PathBuf>,
}

impl Kinect2Backend {
    /// Looks for the SDK in `dirs` first, then where the SDK installs it (the system path).
    pub fn new(dirs: Vec<PathBuf>) -> Self {
        Self { dirs }
    }
}

impl Backend for Kinect2Backend {
    fn name(&self) -> String {
        "Kinect v2".to_owned()
    }

    fn open(&mut self) -> Result<Box<dyn Source>, SourceError> {
        let sdk = Sdk::load(&self.dirs).map_err(|err| {
            SourceError::Unavailable(format!(
                "the Kinect for Windows SDK 2.0 is not installed: {err}"
            ))
        })?;
        let sensor = sdk.sensor().map_err(SourceError::Unavailable)?;
        // SAFETY: a live sensor.
        unsafe { sensor.Open() }
            .ok()
            .map_err(|err| SourceError::Unavailable(format!("the sensor would not open: {err}")))?;
        if !wait_available(&sensor, AVAILABLE_WITHIN) {
            // SAFETY: as above.
            unsafe { sensor.Close() }.ok().ok();
            return Err(SourceError::Unavailable(
                "the SDK is installed, but no Kinect v2 is plugged in (or its power is off)"
                    .to_owned(),
            ));
        }
        let mut source = None;
        // SAFETY: a live, open sensor and a valid out pointer.
        unsafe { sensor.get_BodyFrameSource(&raw mut source) }
            .ok()
            .map_err(|err| SourceError::Unavailable(format!("no body frames: {err}")))?;
        let source =
            source.ok_or_else(|| SourceError::Unavailable("no body frame source".to_owned()))?;
        let mut reader = None;
        // SAFETY: as above.
        unsafe { source.OpenReader(&raw mut reader) }
            .ok()
            .map_err(|err| SourceError::Unavailable(format!("no body frame reader: {err}")))?;
        let reader =
            reader.ok_or_else(|| SourceError::Unavailable("no body frame reader".to_owned()))?;
        let faces = face_readers(&sdk, &sensor);
        tracing::info!(
            "Kinect v2 open ({}); {}",
            sdk.path.display(),
            match &sdk.face {
                Ok(path) => format!("faces from {}", path.display()),
                Err(err) => format!("no face runtime ({err}): heads follow the neck"),
            }
        );
        Ok(Box::new(Kinect2Source {
            faces,
            reader,
            sensor,
            _sdk: sdk,
            last_check: Instant::now(),
        }))
    }
}

/// One face source and reader per body slot, when the face runtime is installed.
fn face_readers(sdk: &Sdk, sensor: &IKinectSensor) -> Vec<(IFaceFrameSource, IFaceFrameReader)> {
    let Some(create) = sdk.create_face_source else {
        return Vec::new();
    };
    (0..BODY_COUNT)
        .filter_map(|_| {
            let mut source = None;
            // SAFETY: a live sensor (borrowed, the SDK takes its own reference) and a valid
            // out pointer.
            unsafe {
                create(
                    windows_core::Interface::as_raw(sensor),
                    0,
                    FACE_ROTATION,
                    &raw mut source,
                )
            }
            .ok()
            .ok()?;
            let source = source?;
            let mut reader = None;
            // SAFETY: a live face source and a valid out pointer.
            unsafe { source.OpenReader(&raw mut reader) }.ok().ok()?;
            Some((source, reader?))
        })
        .collect()
}

/// An open sensor. Fields drop in order: readers before the sensor, the libraries last.
struct Kinect2Source {
    faces: Vec<(IFaceFrameSource, IFaceFrameReader)>,
    reader: IBodyFrameReader,
    sensor: IKinectSensor,
    _sdk: Sdk,
    last_check: Instant,
}

// SAFETY: the COM objects are made, used and released on the one thread that opened them (the
// source's thread: the supervisor never hands a source to another).
unsafe impl Send for Kinect2Source {}

impl Kinect2Source {
    fn faces_for(&self, bodies: &[SdkBody]) -> Vec<Option<Vector4>> {
        bodies
            .iter()
            .enumerate()
            .map(|(i, body)| {
                let (source, reader) = self.faces.get(i)?;
                let mut id = 0u64;
                // SAFETY: live face objects and valid out pointers.
                unsafe {
                    source.get_TrackingId(&raw mut id).ok().ok()?;
                    if id != body.tracking_id {
                        source.put_TrackingId(body.tracking_id).ok().ok()?;
                        return None; // Its first result comes with a later frame.
                    }
                    let mut frame = None;
                    reader.AcquireLatestFrame(&raw mut frame).ok().ok()?;
                    let mut result = None;
                    frame?.get_FaceFrameResult(&raw mut result).ok().ok()?;
                    let mut rotation = Vector4::default();
                    result?
                        .get_FaceRotationQuaternion(&raw mut rotation)
                        .ok()
                        .ok()?;
                    Some(rotation)
                }
            })
            .collect()
    }
}

impl Source for Kinect2Source {
    fn next_frame(&mut self) -> Result<Poll, SourceError> {
        if self.last_check.elapsed() >= AVAILABILITY_EVERY {
            self.last_check = Instant::now();
            if !is_available(&self.sensor) {
                return Err(SourceError::Failed(
                    "the Kinect was unplugged or lost power".to_owned(),
                ));
            }
        }
        let mut frame = None;
        // SAFETY: a live reader and a valid out pointer.
        let acquired = unsafe { self.reader.AcquireLatestFrame(&raw mut frame) };
        if acquired == E_PENDING {
            std::thread::sleep(Duration::from_millis(5));
            return Ok(Poll::Idle);
        }
        acquired
            .ok()
            .map_err(|err| SourceError::Failed(format!("no body frame: {err}")))?;
        let Some(frame) = frame else {
            return Ok(Poll::Idle);
        };
        let (mut ticks, mut plane) = (0i64, Vector4::default());
        let mut bodies: [Option<IBody>; BODY_COUNT] = Default::default();
        // SAFETY: a live frame; out pointers of the SDK's types; the body array has the
        // capacity passed.
        unsafe {
            frame.get_RelativeTime(&raw mut ticks).ok().ok();
            frame.get_FloorClipPlane(&raw mut plane).ok().ok();
            frame
                .GetAndRefreshBodyData(BODY_COUNT as u32, bodies.as_mut_ptr())
                .ok()
                .map_err(|err| SourceError::Failed(format!("no body data: {err}")))?;
        }
        let sdk_bodies: Vec<SdkBody> = bodies.iter().flatten().filter_map(read_body).collect();
        let faces = self.faces_for(&sdk_bodies);
        let bodies = sdk_bodies
            .into_iter()
            .zip(faces)
            .map(|(mut body, face)| {
                body.face = face;
                body_from_sdk(&body)
            })
            .collect();
        Ok(Poll::Frame(RawFrame {
            sensor_time_micros: micros_from_ticks(ticks),
            bodies,
            floor_plane: floor_from_sdk(plane),
        }))
    }
}

/// A tracked body's data; `None` for an empty slot.
fn read_body(body: &IBody) -> Option<SdkBody> {
    let mut tracked = 0u8;
    let mut sdk = SdkBody {
        tracking_id: 0,
        joints: [SdkJoint::default(); JointId::COUNT],
        orientations: [SdkJointOrientation::default(); JointId::COUNT],
        hand_left: (0, 0),
        hand_right: (0, 0),
        face: None,
    };
    // SAFETY: a live body; the arrays have the capacity passed (JointType_Count = 25).
    unsafe {
        body.get_IsTracked(&raw mut tracked).ok().ok()?;
        if tracked == 0 {
            return None;
        }
        body.get_TrackingId(&raw mut sdk.tracking_id).ok().ok()?;
        body.GetJoints(JointId::COUNT as u32, sdk.joints.as_mut_ptr())
            .ok()
            .ok()?;
        body.GetJointOrientations(JointId::COUNT as u32, sdk.orientations.as_mut_ptr())
            .ok()
            .ok()?;
        body.get_HandLeftState(&raw mut sdk.hand_left.0).ok().ok();
        body.get_HandLeftConfidence(&raw mut sdk.hand_left.1)
            .ok()
            .ok();
        body.get_HandRightState(&raw mut sdk.hand_right.0).ok().ok();
        body.get_HandRightConfidence(&raw mut sdk.hand_right.1)
            .ok()
            .ok();
    }
    Some(sdk)
}

/// What this PC has of the Kinect v2: the SDK and the face runtime, and (when `thorough` and the
/// show is not using it) whether a sensor is plugged in.
pub fn probe(dirs: &[PathBuf], in_use: bool, thorough: bool) -> BackendProbe {
    let mut probe = BackendProbe {
        kind: SensorKind::Kinect2,
        lines: vec![if dirs.is_empty() {
            "looked for Kinect20.dll and Kinect20.Face.dll on the system's search path".to_owned()
        } else {
            format!(
                "looked for Kinect20.dll and Kinect20.Face.dll in {} and the system's search path",
                dirs.iter()
                    .map(|d| d.display().to_string())
                    .collect::<Vec<_>>()
                    .join(", ")
            )
        }],
        devices: Vec::new(),
        runnable: false,
        available: false,
        summary: said!("bridge-sensor-not-looked-for"),
    };
    let sdk = match Sdk::load(dirs) {
        Ok(sdk) => sdk,
        Err(err) => {
            probe.lines.push(err);
            probe.summary = said!("bridge-kinect2-not-installed");
            return probe;
        }
    };
    probe.lines.push(format!("SDK: {}", sdk.path.display()));
    probe.runnable = true;
    probe.lines.push(match &sdk.face {
        Ok(path) => format!("face runtime: {}", path.display()),
        Err(err) => format!("face runtime: {err} (heads will follow the neck)"),
    });
    if in_use {
        probe
            .lines
            .push("the sensor is in use by the show".to_owned());
        probe.available = true;
        probe.summary = said!("bridge-sensor-in-use");
        return probe;
    }
    if !thorough {
        probe.available = true;
        probe.summary = said!("bridge-kinect2-installed");
        return probe;
    }
    let plugged = sdk.sensor().ok().is_some_and(|sensor| {
        // SAFETY: a live sensor, opened and closed here.
        let opened = unsafe { sensor.Open() }.is_ok();
        let there = opened && wait_available(&sensor, Duration::from_secs(2));
        if opened {
            // SAFETY: as above.
            unsafe { sensor.Close() }.ok().ok();
        }
        there
    });
    probe.available = plugged;
    if plugged {
        probe.devices.push("Kinect v2".to_owned());
    }
    probe.summary = if plugged {
        said!("bridge-kinect2-plugged-in")
    } else {
        said!("bridge-kinect2-not-answering")
    };
    probe.lines.push(probe.summary.to_string());
    probe
}
