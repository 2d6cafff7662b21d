//! A test double of the Kinect for Windows SDK 2.0 runtime: `Kinect20.dll`'s
//! `GetDefaultKinectSensor` and `Kinect20.Face.dll`'s `CreateFaceFrameSource`, with the COM
//! interfaces the bridge's Kinect v2 source calls laid out slot for slot as the SDK's MIDL
//! headers (`Kinect.h`, `Kinect.Face.h`; docs/../shared/notes/sensor-brief.md §1.8) lay them out,
//! every slot present. Built for `x86_64-pc-windows-gnu` and loaded by the Windows bridge under
//! Wine through the same run-time loading as the real SDK.
//!
//! It plays a *script* at 30 frames a second from when the sensor is opened: each frame's
//! relative time, floor plane and bodies (tracking id, hand states, 25 joints with positions and
//! tracking states, 25 orientations), as the test writes them from a real recording
//! ([`script`]). `GetAndRefreshBodyData` always fills all six slots, the ones beyond the
//! frame's bodies untracked, as the SDK does. A face source gives every tracked body the
//! script's face rotation once told its tracking id.
//!
//! A control file (its path in `KINECT20_DOUBLE_CONTROL`, read on every call that asks for
//! data) holds one word: `unplugged` (the sensor says it is not available and gives no frames),
//! `pending` (no frame: `E_PENDING`), `fail` (`AcquireLatestFrame` fails), `nan` or `huge`
//! (the first body's joints are NaN, or 1e30 m away); anything else plays normally.
#![expect(
    unsafe_code,
    reason = "a COM server: raw vtables and pointers handed to the caller, each method's contract Kinect.h's"
)]

pub mod script;

use std::ffi::c_void;
use std::sync::OnceLock;
use std::sync::atomic::{AtomicBool, AtomicI64, AtomicU32, AtomicU64, Ordering};
use std::time::Instant;

use script::{Frame, Script};

type Hresult = i32;
const S_OK: Hresult = 0;
const E_PENDING: Hresult = 0x8000_000A_u32 as i32;
const E_FAIL: Hresult = 0x8000_4005_u32 as i32;
const E_NOTIMPL: Hresult = 0x8000_4001_u32 as i32;
const E_NOINTERFACE: Hresult = 0x8000_4002_u32 as i32;
const E_POINTER: Hresult = 0x8000_4003_u32 as i32;
const E_INVALIDARG: Hresult = 0x8007_0057_u32 as i32;
/// `JointType_Count`.
const JOINTS: u32 = 25;
/// `BODY_COUNT`.
const BODY_SLOTS: u32 = 6;
/// 100 ns ticks a frame at 30 Hz.
const FRAME_TICKS: i64 = 333_333;

/// A COM object: the vtable pointer first, as every interface pointer points at it.
#[repr(C)]
struct Object<T> {
    vtbl: &'static Vtbl,
    refs: AtomicU32,
    inner: T,
}

/// A vtable: the SDK's slots in order, each a function pointer.
#[repr(transparent)]
struct Vtbl([*const (); 21]);

// SAFETY: function pointers only, never written.
unsafe impl Sync for Vtbl {}

/// Hands out a new object with one reference.
fn new_object<T>(vtbl: &'static Vtbl, inner: T) -> *mut c_void {
    Box::into_raw(Box::new(Object {
        vtbl,
        refs: AtomicU32::new(1),
        inner,
    }))
    .cast()
}

/// The object behind an interface pointer.
///
/// # Safety
/// `this` came from [`new_object::<T>`] and has a reference left.
unsafe fn inner<'a, T>(this: *mut c_void) -> &'a T {
    // SAFETY: as the caller promises.
    unsafe { &(*this.cast::<Object<T>>()).inner }
}

unsafe extern "system" fn query_interface(
    _this: *mut c_void,
    _iid: *const c_void,
    out: *mut *mut c_void,
) -> Hresult {
    if !out.is_null() {
        // SAFETY: the caller's out pointer.
        unsafe { *out = std::ptr::null_mut() };
    }
    E_NOINTERFACE
}

unsafe extern "system" fn add_ref<T>(this: *mut c_void) -> u32 {
    // SAFETY: a live object of ours.
    unsafe {
        (*this.cast::<Object<T>>())
            .refs
            .fetch_add(1, Ordering::AcqRel)
            + 1
    }
}

unsafe extern "system" fn release<T>(this: *mut c_void) -> u32 {
    // SAFETY: a live object of ours; the last reference frees it.
    unsafe {
        let left = (*this.cast::<Object<T>>())
            .refs
            .fetch_sub(1, Ordering::AcqRel)
            - 1;
        if left == 0 {
            drop(Box::from_raw(this.cast::<Object<T>>()));
        }
        left
    }
}

/// Every slot the bridge never calls: it answers `E_NOTIMPL` (the caller cleans its own
/// arguments on x64, so one function serves every signature).
unsafe extern "system" fn not_implemented(_this: *mut c_void) -> Hresult {
    E_NOTIMPL
}

const NONE: *const () = not_implemented as *const ();

/// Writes `value` through an out pointer.
///
/// # Safety
/// `out` is null or valid for a `T`.
unsafe fn put<T>(out: *mut T, value: T) -> Hresult {
    if out.is_null() {
        return E_POINTER;
    }
    // SAFETY: as the caller promises.
    unsafe { out.write(value) };
    S_OK
}

// ---------------------------------------------------------------------------------------------
// What is played.

/// The script and the clock, shared by every object of this library.
struct Player {
    script: Script,
    /// When the sensor was opened (`None`: closed).
    opened: std::sync::Mutex<Option<Instant>>,
    /// The last frame number handed out, so a frame is given once.
    last_given: AtomicI64,
    control: Option<std::path::PathBuf>,
}

static PLAYER: OnceLock<Result<Player, String>> = OnceLock::new();

fn player() -> Result<&'static Player, Hresult> {
    PLAYER
        .get_or_init(|| {
            let path = std::env::var_os("KINECT20_DOUBLE_SCRIPT")
                .ok_or("KINECT20_DOUBLE_SCRIPT is not set")?;
            let bytes = std::fs::read(&path).map_err(|err| format!("{path:?}: {err}"))?;
            Ok(Player {
                script: Script::decode(&bytes)?,
                opened: std::sync::Mutex::new(None),
                last_given: AtomicI64::new(-1),
                control: std::env::var_os("KINECT20_DOUBLE_CONTROL").map(Into::into),
            })
        })
        .as_ref()
        .map_err(|why| {
            eprintln!("Kinect20 double: {why}");
            E_FAIL
        })
}

/// What the control file says now.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Mode {
    Normal,
    Unplugged,
    Pending,
    Fail,
    NotANumber,
    Huge,
}

impl Player {
    fn mode(&self) -> Mode {
        let Some(path) = &self.control else {
            return Mode::Normal;
        };
        match std::fs::read_to_string(path).unwrap_or_default().trim() {
            "unplugged" => Mode::Unplugged,
            "pending" => Mode::Pending,
            "fail" => Mode::Fail,
            "nan" => Mode::NotANumber,
            "huge" => Mode::Huge,
            _ => Mode::Normal,
        }
    }

    /// The frame due now, by number from the opening (the script loops), if opened.
    fn due(&self) -> Option<i64> {
        let opened = (*self
            .opened
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner))?;
        Some((opened.elapsed().as_micros() as i64) * 30 / 1_000_000)
    }

    fn frame(&self, number: i64) -> Option<(&Frame, i64)> {
        let count = self.script.frames.len() as i64;
        if count == 0 {
            return None;
        }
        let frame = &self.script.frames[number.rem_euclid(count) as usize];
        // Time goes on across loops, as a sensor's does.
        let lap = self.script.frames.last().map_or(0, |f| f.relative_ticks)
            - self.script.frames[0].relative_ticks
            + FRAME_TICKS;
        Some((frame, frame.relative_ticks + number.div_euclid(count) * lap))
    }
}

// ---------------------------------------------------------------------------------------------
// IKinectSensor

struct Sensor;

unsafe extern "system" fn sensor_open(_this: *mut c_void) -> Hresult {
    match player() {
        Ok(player) => {
            *player
                .opened
                .lock()
                .unwrap_or_else(std::sync::PoisonError::into_inner) = Some(Instant::now());
            player.last_given.store(-1, Ordering::Relaxed);
            S_OK
        }
        Err(hr) => hr,
    }
}

unsafe extern "system" fn sensor_close(_this: *mut c_void) -> Hresult {
    if let Ok(player) = player() {
        *player
            .opened
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner) = None;
    }
    S_OK
}

unsafe extern "system" fn sensor_is_open(_this: *mut c_void, open: *mut u8) -> Hresult {
    let is_open = player().is_ok_and(|p| p.due().is_some());
    // SAFETY: the caller's out pointer.
    unsafe { put(open, u8::from(is_open)) }
}

unsafe extern "system" fn sensor_is_available(_this: *mut c_void, available: *mut u8) -> Hresult {
    let there = player().is_ok_and(|p| p.mode() != Mode::Unplugged);
    // SAFETY: the caller's out pointer.
    unsafe { put(available, u8::from(there)) }
}

unsafe extern "system" fn sensor_body_frame_source(
    _this: *mut c_void,
    source: *mut *mut c_void,
) -> Hresult {
    // SAFETY: the caller's out pointer.
    unsafe { put(source, new_object(&BODY_FRAME_SOURCE_VTBL, BodyFrameSource)) }
}

/// Kinect.h's `IKinectSensorVtbl`: 21 slots.
static SENSOR_VTBL: Vtbl = Vtbl([
    query_interface as *const (),
    add_ref::<Sensor> as *const (),
    release::<Sensor> as *const (),
    NONE, // 3 SubscribeIsAvailableChanged
    NONE, // 4 UnsubscribeIsAvailableChanged
    NONE, // 5 GetIsAvailableChangedEventData
    sensor_open as *const (),
    sensor_close as *const (),
    sensor_is_open as *const (),
    sensor_is_available as *const (),
    NONE, // 10 get_ColorFrameSource
    NONE, // 11 get_DepthFrameSource
    sensor_body_frame_source as *const (),
    NONE, // 13 get_BodyIndexFrameSource
    NONE, // 14 get_InfraredFrameSource
    NONE, // 15 get_LongExposureInfraredFrameSource
    NONE, // 16 get_AudioSource
    NONE, // 17 OpenMultiSourceFrameReader
    NONE, // 18 get_CoordinateMapper
    NONE, // 19 get_UniqueKinectId
    NONE, // 20 get_KinectCapabilities
]);

/// `HRESULT GetDefaultKinectSensor(IKinectSensor**)`.
///
/// # Safety
/// `sensor` is null or valid for an interface pointer.
#[unsafe(no_mangle)]
pub unsafe extern "system" fn GetDefaultKinectSensor(sensor: *mut *mut c_void) -> Hresult {
    if let Err(hr) = player() {
        return hr;
    }
    // SAFETY: the caller's out pointer.
    unsafe { put(sensor, new_object(&SENSOR_VTBL, Sensor)) }
}

// ---------------------------------------------------------------------------------------------
// IBodyFrameSource, IBodyFrameReader

struct BodyFrameSource;

unsafe extern "system" fn source_is_active(_this: *mut c_void, active: *mut u8) -> Hresult {
    // SAFETY: the caller's out pointer.
    unsafe { put(active, 1) }
}

unsafe extern "system" fn source_body_count(_this: *mut c_void, count: *mut i32) -> Hresult {
    // SAFETY: the caller's out pointer.
    unsafe { put(count, BODY_SLOTS as i32) }
}

unsafe extern "system" fn source_open_reader(
    _this: *mut c_void,
    reader: *mut *mut c_void,
) -> Hresult {
    // SAFETY: the caller's out pointer.
    unsafe { put(reader, new_object(&BODY_FRAME_READER_VTBL, BodyFrameReader)) }
}

/// `IBodyFrameSourceVtbl`: 12 slots.
static BODY_FRAME_SOURCE_VTBL: Vtbl = pad([
    query_interface as *const (),
    add_ref::<BodyFrameSource> as *const (),
    release::<BodyFrameSource> as *const (),
    NONE, // 3 SubscribeFrameCaptured
    NONE, // 4 UnsubscribeFrameCaptured
    NONE, // 5 GetFrameCapturedEventData
    source_is_active as *const (),
    source_body_count as *const (),
    source_open_reader as *const (),
    NONE, // 9 get_KinectSensor
    NONE, // 10 OverrideHandTracking
    NONE, // 11 OverrideAndReplaceHandTracking
]);

struct BodyFrameReader;

unsafe extern "system" fn reader_acquire_latest(
    _this: *mut c_void,
    frame: *mut *mut c_void,
) -> Hresult {
    if frame.is_null() {
        return E_POINTER;
    }
    // SAFETY: the caller's out pointer; "maybenull": cleared first.
    unsafe { frame.write(std::ptr::null_mut()) };
    let Ok(player) = player() else {
        return E_FAIL;
    };
    let mode = player.mode();
    match mode {
        Mode::Unplugged | Mode::Pending => return E_PENDING,
        Mode::Fail => return E_FAIL,
        _ => {}
    }
    let Some(due) = player.due() else {
        return E_PENDING;
    };
    if player.last_given.swap(due, Ordering::AcqRel) == due {
        return E_PENDING;
    }
    let Some((script_frame, ticks)) = player.frame(due) else {
        return E_PENDING;
    };
    let mut frame_data = script_frame.clone();
    frame_data.relative_ticks = ticks;
    if let Some(first) = frame_data.bodies.first_mut() {
        match mode {
            Mode::NotANumber => first
                .joints
                .iter_mut()
                .for_each(|j| j.position = [f32::NAN; 3]),
            Mode::Huge => first.joints.iter_mut().for_each(|j| j.position = [1e30; 3]),
            _ => {}
        }
    }
    // SAFETY: as above.
    unsafe { frame.write(new_object(&BODY_FRAME_VTBL, frame_data)) };
    S_OK
}

unsafe extern "system" fn reader_is_paused(_this: *mut c_void, paused: *mut u8) -> Hresult {
    // SAFETY: the caller's out pointer.
    unsafe { put(paused, 0) }
}

/// `IBodyFrameReaderVtbl`: 10 slots.
static BODY_FRAME_READER_VTBL: Vtbl = pad([
    query_interface as *const (),
    add_ref::<BodyFrameReader> as *const (),
    release::<BodyFrameReader> as *const (),
    NONE, // 3 SubscribeFrameArrived
    NONE, // 4 UnsubscribeFrameArrived
    NONE, // 5 GetFrameArrivedEventData
    reader_acquire_latest as *const (),
    reader_is_paused as *const (),
    NONE, // 8 put_IsPaused
    NONE, // 9 get_BodyFrameSource
]);

// ---------------------------------------------------------------------------------------------
// IBodyFrame, IBody

unsafe extern "system" fn frame_refresh_bodies(
    this: *mut c_void,
    capacity: u32,
    bodies: *mut *mut c_void,
) -> Hresult {
    if bodies.is_null() {
        return E_POINTER;
    }
    if capacity != BODY_SLOTS {
        return E_INVALIDARG;
    }
    // SAFETY: one of our frames.
    let frame: &Frame = unsafe { inner(this) };
    for slot in 0..BODY_SLOTS as usize {
        let body = frame.bodies.get(slot).cloned();
        // SAFETY: the caller's array of `capacity` interface pointers. A slot that holds a body
        // of an earlier frame (one of ours) is refreshed in place, as the SDK does; an empty one
        // gets a new body with one reference, which the caller releases (the SDK samples do).
        unsafe {
            let old = bodies.add(slot).read();
            if old.is_null() {
                bodies
                    .add(slot)
                    .write(new_object(&BODY_VTBL, std::sync::Mutex::new(body)));
            } else {
                *inner::<BodySlot>(old)
                    .lock()
                    .unwrap_or_else(std::sync::PoisonError::into_inner) = body;
            }
        }
    }
    S_OK
}

unsafe extern "system" fn frame_floor(this: *mut c_void, plane: *mut [f32; 4]) -> Hresult {
    // SAFETY: one of our frames; the caller's out pointer.
    unsafe { put(plane, inner::<Frame>(this).floor_plane) }
}

unsafe extern "system" fn frame_relative_time(this: *mut c_void, time: *mut i64) -> Hresult {
    // SAFETY: one of our frames; the caller's out pointer.
    unsafe { put(time, inner::<Frame>(this).relative_ticks) }
}

/// `IBodyFrameVtbl`: 7 slots.
static BODY_FRAME_VTBL: Vtbl = pad([
    query_interface as *const (),
    add_ref::<Frame> as *const (),
    release::<Frame> as *const (),
    frame_refresh_bodies as *const (),
    frame_floor as *const (),
    frame_relative_time as *const (),
    NONE, // 6 get_BodyFrameSource
]);

/// A body slot: the script's body, or `None` for an untracked slot (refreshed in place when
/// handed back).
type BodySlot = std::sync::Mutex<Option<script::Body>>;

/// A body slot's body now.
///
/// # Safety
/// `this` is one of our bodies.
unsafe fn body_of(this: *mut c_void) -> Option<script::Body> {
    // SAFETY: as the caller promises.
    unsafe { inner::<BodySlot>(this) }
        .lock()
        .unwrap_or_else(std::sync::PoisonError::into_inner)
        .clone()
}

/// `Joint`: JointType, CameraSpacePoint, TrackingState.
#[repr(C)]
struct SdkJoint {
    joint_type: i32,
    position: [f32; 3],
    tracking_state: i32,
}

/// `JointOrientation`: JointType, Vector4.
#[repr(C)]
struct SdkJointOrientation {
    joint_type: i32,
    orientation: [f32; 4],
}

const _: () = assert!(size_of::<SdkJoint>() == 20 && size_of::<SdkJointOrientation>() == 20);

unsafe extern "system" fn body_joints(
    this: *mut c_void,
    capacity: u32,
    out: *mut SdkJoint,
) -> Hresult {
    if capacity != JOINTS || out.is_null() {
        return E_INVALIDARG;
    }
    // SAFETY: one of our bodies.
    let body = unsafe { body_of(this) };
    for i in 0..JOINTS as usize {
        let joint = body.as_ref().map(|b| &b.joints[i]);
        // SAFETY: the caller's array of `capacity` joints.
        unsafe {
            out.add(i).write(SdkJoint {
                joint_type: i as i32,
                position: joint.map_or([0.0; 3], |j| j.position),
                tracking_state: joint.map_or(0, |j| j.tracking_state),
            });
        }
    }
    S_OK
}

unsafe extern "system" fn body_orientations(
    this: *mut c_void,
    capacity: u32,
    out: *mut SdkJointOrientation,
) -> Hresult {
    if capacity != JOINTS || out.is_null() {
        return E_INVALIDARG;
    }
    // SAFETY: one of our bodies.
    let body = unsafe { body_of(this) };
    for i in 0..JOINTS as usize {
        // SAFETY: the caller's array of `capacity` orientations.
        unsafe {
            out.add(i).write(SdkJointOrientation {
                joint_type: i as i32,
                orientation: body.as_ref().map_or([0.0; 4], |b| b.orientations[i]),
            });
        }
    }
    S_OK
}

unsafe extern "system" fn body_hand_left(this: *mut c_void, state: *mut i32) -> Hresult {
    // SAFETY: one of our bodies; the caller's out pointer.
    unsafe { put(state, body_of(this).map_or(0, |b| b.hands[0])) }
}

unsafe extern "system" fn body_hand_left_confidence(this: *mut c_void, c: *mut i32) -> Hresult {
    // SAFETY: as above.
    unsafe { put(c, body_of(this).map_or(0, |b| b.hands[1])) }
}

unsafe extern "system" fn body_hand_right(this: *mut c_void, state: *mut i32) -> Hresult {
    // SAFETY: as above.
    unsafe { put(state, body_of(this).map_or(0, |b| b.hands[2])) }
}

unsafe extern "system" fn body_hand_right_confidence(this: *mut c_void, c: *mut i32) -> Hresult {
    // SAFETY: as above.
    unsafe { put(c, body_of(this).map_or(0, |b| b.hands[3])) }
}

unsafe extern "system" fn body_clipped_edges(_this: *mut c_void, edges: *mut u32) -> Hresult {
    // SAFETY: the caller's out pointer.
    unsafe { put(edges, 0) }
}

unsafe extern "system" fn body_tracking_id(this: *mut c_void, id: *mut u64) -> Hresult {
    // SAFETY: as above.
    unsafe { put(id, body_of(this).map_or(0, |b| b.tracking_id)) }
}

unsafe extern "system" fn body_is_tracked(this: *mut c_void, tracked: *mut u8) -> Hresult {
    // SAFETY: as above.
    unsafe { put(tracked, u8::from(body_of(this).is_some())) }
}

unsafe extern "system" fn body_is_restricted(_this: *mut c_void, restricted: *mut u8) -> Hresult {
    // SAFETY: the caller's out pointer.
    unsafe { put(restricted, 0) }
}

/// `IBodyVtbl`: 19 slots.
static BODY_VTBL: Vtbl = pad([
    query_interface as *const (),
    add_ref::<BodySlot> as *const (),
    release::<BodySlot> as *const (),
    body_joints as *const (),
    body_orientations as *const (),
    NONE, // 5 get_Engaged
    NONE, // 6 GetExpressionDetectionResults
    NONE, // 7 GetActivityDetectionResults
    NONE, // 8 GetAppearanceDetectionResults
    body_hand_left as *const (),
    body_hand_left_confidence as *const (),
    body_hand_right as *const (),
    body_hand_right_confidence as *const (),
    body_clipped_edges as *const (),
    body_tracking_id as *const (),
    body_is_tracked as *const (),
    body_is_restricted as *const (),
    NONE, // 17 get_Lean
    NONE, // 18 get_LeanTrackingState
]);

// ---------------------------------------------------------------------------------------------
// Kinect20.Face.dll: IFaceFrameSource, IFaceFrameReader, IFaceFrame, IFaceFrameResult

struct FaceSource {
    tracking_id: AtomicU64,
    features: u32,
    /// Told a new id since the last frame: the first result comes with the next.
    retargeted: AtomicBool,
}

/// `HRESULT CreateFaceFrameSource(IKinectSensor*, UINT64, DWORD, IFaceFrameSource**)`.
///
/// # Safety
/// `source` is null or valid for an interface pointer.
#[unsafe(no_mangle)]
pub unsafe extern "system" fn CreateFaceFrameSource(
    sensor: *mut c_void,
    tracking_id: u64,
    features: u32,
    source: *mut *mut c_void,
) -> Hresult {
    if sensor.is_null() {
        return E_INVALIDARG;
    }
    let face = FaceSource {
        tracking_id: AtomicU64::new(tracking_id),
        features,
        retargeted: AtomicBool::new(false),
    };
    // SAFETY: the caller's out pointer; the face source holds its own reference to it.
    unsafe {
        put(
            source,
            new_object(&FACE_SOURCE_VTBL, std::sync::Arc::new(face)),
        )
    }
}

type FaceSourceRef = std::sync::Arc<FaceSource>;

unsafe extern "system" fn face_source_is_active(this: *mut c_void, active: *mut u8) -> Hresult {
    // SAFETY: one of our face sources; the caller's out pointer.
    let id = unsafe { inner::<FaceSourceRef>(this) }
        .tracking_id
        .load(Ordering::Acquire);
    // SAFETY: as above.
    unsafe { put(active, u8::from(id != 0)) }
}

unsafe extern "system" fn face_source_open_reader(
    this: *mut c_void,
    reader: *mut *mut c_void,
) -> Hresult {
    // SAFETY: one of our face sources; the caller's out pointer.
    let source = unsafe { inner::<FaceSourceRef>(this) }.clone();
    // SAFETY: as above.
    unsafe { put(reader, new_object(&FACE_READER_VTBL, source)) }
}

unsafe extern "system" fn face_source_tracking_id(this: *mut c_void, id: *mut u64) -> Hresult {
    // SAFETY: as above.
    let source = unsafe { inner::<FaceSourceRef>(this) };
    // SAFETY: the caller's out pointer.
    unsafe { put(id, source.tracking_id.load(Ordering::Acquire)) }
}

unsafe extern "system" fn face_source_put_tracking_id(this: *mut c_void, id: u64) -> Hresult {
    // SAFETY: as above.
    let source = unsafe { inner::<FaceSourceRef>(this) };
    source.tracking_id.store(id, Ordering::Release);
    source.retargeted.store(true, Ordering::Release);
    S_OK
}

unsafe extern "system" fn face_source_id_valid(this: *mut c_void, valid: *mut u8) -> Hresult {
    // SAFETY: as above.
    let id = unsafe { inner::<FaceSourceRef>(this) }
        .tracking_id
        .load(Ordering::Acquire);
    // SAFETY: the caller's out pointer.
    unsafe { put(valid, u8::from(id != 0)) }
}

unsafe extern "system" fn face_source_features(this: *mut c_void, features: *mut u32) -> Hresult {
    // SAFETY: as above.
    let source = unsafe { inner::<FaceSourceRef>(this) };
    // SAFETY: the caller's out pointer.
    unsafe { put(features, source.features) }
}

/// `IFaceFrameSourceVtbl`: 14 slots.
static FACE_SOURCE_VTBL: Vtbl = pad([
    query_interface as *const (),
    add_ref::<FaceSourceRef> as *const (),
    release::<FaceSourceRef> as *const (),
    face_source_is_active as *const (),
    face_source_open_reader as *const (),
    NONE, // 5 get_KinectSensor
    NONE, // 6 SubscribeTrackingIdLost
    NONE, // 7 UnsubscribeTrackingIdLost
    NONE, // 8 GetTrackingIdLostEventData
    face_source_tracking_id as *const (),
    face_source_put_tracking_id as *const (),
    face_source_id_valid as *const (),
    face_source_features as *const (),
    NONE, // 13 put_FaceFrameFeatures
]);

unsafe extern "system" fn face_reader_acquire_latest(
    this: *mut c_void,
    frame: *mut *mut c_void,
) -> Hresult {
    if frame.is_null() {
        return E_POINTER;
    }
    // SAFETY: the caller's out pointer; "maybenull": cleared first.
    unsafe { frame.write(std::ptr::null_mut()) };
    // SAFETY: one of our face readers.
    let source = unsafe { inner::<FaceSourceRef>(this) };
    let id = source.tracking_id.load(Ordering::Acquire);
    if id == 0 || source.retargeted.swap(false, Ordering::AcqRel) {
        return E_PENDING;
    }
    let Ok(player) = player() else {
        return E_FAIL;
    };
    let result = FaceResult {
        tracking_id: id,
        features: source.features,
        rotation: player.script.face_rotation,
    };
    // SAFETY: as above.
    unsafe { frame.write(new_object(&FACE_FRAME_VTBL, result)) };
    S_OK
}

/// `IFaceFrameReaderVtbl`: 10 slots.
static FACE_READER_VTBL: Vtbl = pad([
    query_interface as *const (),
    add_ref::<FaceSourceRef> as *const (),
    release::<FaceSourceRef> as *const (),
    NONE, // 3 SubscribeFrameArrived
    NONE, // 4 UnsubscribeFrameArrived
    NONE, // 5 GetFrameArrivedEventData
    face_reader_acquire_latest as *const (),
    NONE, // 7 get_IsPaused
    NONE, // 8 put_IsPaused
    NONE, // 9 get_FaceFrameSource
]);

#[derive(Clone)]
struct FaceResult {
    tracking_id: u64,
    features: u32,
    rotation: [f32; 4],
}

unsafe extern "system" fn face_frame_result(
    this: *mut c_void,
    result: *mut *mut c_void,
) -> Hresult {
    // SAFETY: one of our face frames.
    let face = unsafe { inner::<FaceResult>(this) }.clone();
    // SAFETY: the caller's out pointer.
    unsafe { put(result, new_object(&FACE_RESULT_VTBL, face)) }
}

unsafe extern "system" fn face_tracking_id(this: *mut c_void, id: *mut u64) -> Hresult {
    // SAFETY: a face frame or result of ours (both hold a `FaceResult`); the out pointer.
    unsafe { put(id, inner::<FaceResult>(this).tracking_id) }
}

/// `IFaceFrameVtbl`: 12 slots.
static FACE_FRAME_VTBL: Vtbl = pad([
    query_interface as *const (),
    add_ref::<FaceResult> as *const (),
    release::<FaceResult> as *const (),
    face_frame_result as *const (),
    face_tracking_id as *const (),
    NONE, // 5 get_IsTrackingIdValid
    NONE, // 6 get_RelativeTime
    NONE, // 7 get_FaceFrameSource
    NONE, // 8 get_BodyFrameReference
    NONE, // 9 get_ColorFrameReference
    NONE, // 10 get_DepthFrameReference
    NONE, // 11 get_InfraredFrameReference
]);

unsafe extern "system" fn face_result_features(this: *mut c_void, features: *mut u32) -> Hresult {
    // SAFETY: one of our face results; the caller's out pointer.
    unsafe { put(features, inner::<FaceResult>(this).features) }
}

unsafe extern "system" fn face_result_rotation(
    this: *mut c_void,
    rotation: *mut [f32; 4],
) -> Hresult {
    // SAFETY: one of our face results; the caller's out pointer.
    unsafe { put(rotation, inner::<FaceResult>(this).rotation) }
}

/// `IFaceFrameResultVtbl`: 12 slots.
static FACE_RESULT_VTBL: Vtbl = pad([
    query_interface as *const (),
    add_ref::<FaceResult> as *const (),
    release::<FaceResult> as *const (),
    NONE, // 3 get_RelativeTime
    face_result_features as *const (),
    face_tracking_id as *const (),
    face_result_rotation as *const (),
    NONE, // 7 get_FaceBoundingBoxInColorSpace
    NONE, // 8 get_FaceBoundingBoxInInfraredSpace
    NONE, // 9 GetFacePointsInColorSpace
    NONE, // 10 GetFacePointsInInfraredSpace
    NONE, // 11 GetFaceProperties
]);

/// A shorter vtable in the 21-slot array; the slots past its end are never called (a caller
/// that did would be calling past the SDK's own vtable).
const fn pad<const N: usize>(slots: [*const (); N]) -> Vtbl {
    let mut all = [NONE; 21];
    let mut i = 0;
    while i < N {
        all[i] = slots[i];
        i += 1;
    }
    Vtbl(all)
}
