//! The Azure Kinect Sensor SDK (`k4a`) and Body Tracking SDK (`k4abt`) C libraries, loaded at run
//! time so the bridge starts on a machine without them and says what is missing. Orbbec's K4A
//! wrapper for the Femto Bolt / Mega is a drop-in `k4a` and is found the same way.
//!
//! Types and numbers are from the public headers (k4a 1.4.1, k4abt 1.1.2; sensor brief §2.5),
//! with their sizes checked at compile time. Each handle type owns its SDK handle and releases
//! it when dropped.
#![expect(
    unsafe_code,
    reason = "calls into C libraries loaded at run time; each call's contract is the SDK header's"
)]

use std::ffi::{c_char, c_void};
use std::path::{Path, PathBuf};
use std::sync::Arc;

use glam::Vec3;

use super::convert::{K4ABT_JOINTS, K4abtJoint};
use super::version::TrackerLayout;

type Handle = *mut c_void;

const K4A_RESULT_SUCCEEDED: i32 = 0;
const K4A_WAIT_RESULT_SUCCEEDED: i32 = 0;
const K4A_WAIT_RESULT_TIMEOUT: i32 = 2;
const K4A_BUFFER_RESULT_SUCCEEDED: i32 = 0;
const K4A_DEPTH_MODE_NFOV_UNBINNED: i32 = 2;
const K4A_FRAMES_PER_SECOND_30: i32 = 2;
const K4A_COLOR_RESOLUTION_OFF: i32 = 0;
const K4A_IMAGE_FORMAT_COLOR_MJPG: i32 = 0;
const K4A_WIRED_SYNC_MODE_STANDALONE: i32 = 0;
const K4ABT_SENSOR_ORIENTATION_DEFAULT: i32 = 0;
const K4ABT_INVALID_BODY_ID: u32 = 0xFFFF_FFFF;

/// `k4a_device_configuration_t`.
#[repr(C)]
struct DeviceConfiguration {
    color_format: i32,
    color_resolution: i32,
    depth_mode: i32,
    camera_fps: i32,
    synchronized_images_only: bool,
    depth_delay_off_color_usec: i32,
    wired_sync_mode: i32,
    subordinate_delay_off_master_usec: u32,
    disable_streaming_indicator: bool,
}

/// `k4a_calibration_t`: opaque here, handed from k4a to k4abt.
#[repr(C, align(4))]
pub struct Calibration([u8; 1032]);

/// `k4abt_joint_t`: position (mm), orientation (w, x, y, z), confidence.
#[repr(C)]
#[derive(Clone, Copy)]
struct Joint {
    position: [f32; 3],
    orientation_wxyz: [f32; 4],
    confidence: i32,
}

/// `k4abt_skeleton_t`.
#[repr(C)]
struct Skeleton {
    joints: [Joint; K4ABT_JOINTS],
}

/// `k4abt_tracker_configuration_t` of Body Tracking SDK 1.0.
#[repr(C)]
#[derive(Clone, Copy)]
struct TrackerConfiguration10 {
    sensor_orientation: i32,
    processing_mode: i32,
    gpu_device_id: i32,
}

/// `k4abt_tracker_configuration_t` of Body Tracking SDK 1.1.
#[repr(C)]
#[derive(Clone, Copy)]
struct TrackerConfiguration11 {
    sensor_orientation: i32,
    processing_mode: i32,
    gpu_device_id: i32,
    model_path: *const c_char,
}

// The headers' sizes (x86-64, where the SDKs run).
const _: () = assert!(size_of::<DeviceConfiguration>() == 36);
const _: () = assert!(size_of::<Calibration>() == 1032);
const _: () = assert!(size_of::<Joint>() == 32);
const _: () = assert!(size_of::<Skeleton>() == 1024);
const _: () = assert!(size_of::<TrackerConfiguration10>() == 12);
#[cfg(target_pointer_width = "64")]
const _: () = assert!(size_of::<TrackerConfiguration11>() == 24);

/// Why a library could not be loaded: every place looked, and what each said.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct NotFound {
    /// The file names looked for.
    pub names: Vec<String>,
    /// Each place tried and why it failed.
    pub tried: Vec<String>,
}

impl std::fmt::Display for NotFound {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{} not found: {}",
            self.names.join(" or "),
            self.tried.join("; ")
        )
    }
}

/// Loads the first of `names` that opens, from each of `dirs` in order and then from the system's
/// own search path.
fn load_first(
    names: &[&str],
    dirs: &[PathBuf],
) -> Result<(PathBuf, libloading::Library), NotFound> {
    let mut tried = Vec::new();
    let mut empty_dirs = Vec::new();
    for dir in dirs {
        let present: Vec<PathBuf> = names
            .iter()
            .map(|n| dir.join(n))
            .filter(|p| p.exists())
            .collect();
        if present.is_empty() {
            empty_dirs.push(dir.display().to_string());
        }
        for path in present {
            match open_library(&path) {
                Ok(library) => return Ok((path, library)),
                Err(err) => tried.push(format!("{} would not load: {err}", path.display())),
            }
        }
    }
    if !empty_dirs.is_empty() {
        tried.insert(0, format!("not in {}", empty_dirs.join(", ")));
    }
    let mut system = Vec::new();
    for name in names {
        match open_library(Path::new(name)) {
            Ok(library) => return Ok((PathBuf::from(name), library)),
            Err(err) => system.push(err.to_string()),
        }
    }
    tried.push(format!(
        "not on the system's library path ({})",
        system.first().map_or("", String::as_str)
    ));
    Err(NotFound {
        names: names.iter().map(|n| (*n).to_owned()).collect(),
        tried,
    })
}

#[cfg(windows)]
fn open_library(path: &Path) -> Result<libloading::Library, libloading::Error> {
    // The SDK's own DLLs (onnxruntime, the depth engine) sit beside it: search its folder first.
    const LOAD_WITH_ALTERED_SEARCH_PATH: u32 = 0x0000_0008;
    // SAFETY: loading a library runs its initialisers; these are the sensor vendors' libraries,
    // chosen by the operator's search paths.
    unsafe {
        libloading::os::windows::Library::load_with_flags(path, LOAD_WITH_ALTERED_SEARCH_PATH)
    }
    .map(Into::into)
}

#[cfg(not(windows))]
fn open_library(path: &Path) -> Result<libloading::Library, libloading::Error> {
    // SAFETY: as above; the library's initialisers run.
    unsafe { libloading::Library::new(path) }
}

/// Looks up `name` in `library` as a function pointer of type `F`.
///
/// # Safety
/// `F` must be the C signature the header declares for `name`.
unsafe fn function<F: Copy>(library: &libloading::Library, name: &str) -> Result<F, String> {
    let symbol = format!("{name}\0");
    // SAFETY: the caller names the right signature; the pointer is copied out and used only
    // while `library` is alive (both live in the same struct).
    unsafe { library.get::<F>(symbol.as_bytes()) }
        .map(|f| *f)
        .map_err(|err| format!("{name} is missing: {err}"))
}

/// The k4a library.
pub struct K4a {
    /// Where it was loaded from.
    pub path: PathBuf,
    installed_count: unsafe extern "C" fn() -> u32,
    device_open: unsafe extern "C" fn(u32, *mut Handle) -> i32,
    device_close: unsafe extern "C" fn(Handle),
    start_cameras: unsafe extern "C" fn(Handle, *const DeviceConfiguration) -> i32,
    stop_cameras: unsafe extern "C" fn(Handle),
    get_calibration: unsafe extern "C" fn(Handle, i32, i32, *mut Calibration) -> i32,
    get_capture: unsafe extern "C" fn(Handle, *mut Handle, i32) -> i32,
    capture_release: unsafe extern "C" fn(Handle),
    get_serialnum: unsafe extern "C" fn(Handle, *mut c_char, *mut usize) -> i32,
    _library: libloading::Library,
}

/// Library file names of k4a, Microsoft's and Orbbec's wrapper alike.
pub fn k4a_names() -> &'static [&'static str] {
    if cfg!(windows) {
        &["k4a.dll"]
    } else {
        &["libk4a.so.1.4", "libk4a.so.1.4.1", "libk4a.so"]
    }
}

/// Library file names of k4abt.
pub fn k4abt_names() -> &'static [&'static str] {
    if cfg!(windows) {
        &["k4abt.dll"]
    } else {
        &["libk4abt.so.1.1", "libk4abt.so.1.0", "libk4abt.so"]
    }
}

impl K4a {
    /// Loads k4a from the first of `dirs` that has it, else from the system's search path.
    pub fn load(dirs: &[PathBuf]) -> Result<Arc<Self>, String> {
        let (path, library) = load_first(k4a_names(), dirs).map_err(|e| e.to_string())?;
        // SAFETY: the signatures are k4a.h 1.4.1's.
        let api = unsafe {
            Self {
                installed_count: function(&library, "k4a_device_get_installed_count")?,
                device_open: function(&library, "k4a_device_open")?,
                device_close: function(&library, "k4a_device_close")?,
                start_cameras: function(&library, "k4a_device_start_cameras")?,
                stop_cameras: function(&library, "k4a_device_stop_cameras")?,
                get_calibration: function(&library, "k4a_device_get_calibration")?,
                get_capture: function(&library, "k4a_device_get_capture")?,
                capture_release: function(&library, "k4a_capture_release")?,
                get_serialnum: function(&library, "k4a_device_get_serialnum")?,
                path,
                _library: library,
            }
        };
        Ok(Arc::new(api))
    }

    /// Devices plugged in.
    pub fn installed_count(&self) -> u32 {
        // SAFETY: takes nothing, returns a count.
        unsafe { (self.installed_count)() }
    }
}

/// An open device.
pub struct Device {
    api: Arc<K4a>,
    handle: Handle,
    started: bool,
}

// SAFETY: the SDK's device handle may be used from any thread; `Device` is not `Sync`, so it is
// used from one thread at a time (the source's).
unsafe impl Send for Device {}

/// What waiting for a capture gave.
pub enum Wait<T> {
    /// It came.
    Ready(T),
    /// Not within the time given.
    Timeout,
    /// The device failed (it was unplugged).
    Failed,
}

impl Device {
    /// Opens device `index`.
    pub fn open(api: &Arc<K4a>, index: u32) -> Result<Self, String> {
        let mut handle: Handle = std::ptr::null_mut();
        // SAFETY: `handle` is a valid out pointer.
        let result = unsafe { (api.device_open)(index, &raw mut handle) };
        if result != K4A_RESULT_SUCCEEDED || handle.is_null() {
            return Err(format!(
                "device #{index} could not be opened (is another program using it?)"
            ));
        }
        Ok(Self {
            api: api.clone(),
            handle,
            started: false,
        })
    }

    /// The device's serial number.
    pub fn serial(&self) -> Option<String> {
        let mut buffer = [0 as c_char; 64];
        let mut size = buffer.len();
        // SAFETY: the buffer and its size are valid; the SDK writes at most `size` bytes.
        let result =
            unsafe { (self.api.get_serialnum)(self.handle, buffer.as_mut_ptr(), &raw mut size) };
        if result != K4A_BUFFER_RESULT_SUCCEEDED {
            return None;
        }
        let bytes: Vec<u8> = buffer
            .iter()
            .take_while(|&&c| c != 0)
            .map(|&c| c as u8)
            .collect();
        String::from_utf8(bytes).ok()
    }

    /// Starts the depth camera as body tracking wants it: narrow field, unbinned, 30 frames/s,
    /// no colour.
    pub fn start_depth(&mut self) -> Result<(), String> {
        let config = DeviceConfiguration {
            color_format: K4A_IMAGE_FORMAT_COLOR_MJPG,
            color_resolution: K4A_COLOR_RESOLUTION_OFF,
            depth_mode: K4A_DEPTH_MODE_NFOV_UNBINNED,
            camera_fps: K4A_FRAMES_PER_SECOND_30,
            synchronized_images_only: false,
            depth_delay_off_color_usec: 0,
            wired_sync_mode: K4A_WIRED_SYNC_MODE_STANDALONE,
            subordinate_delay_off_master_usec: 0,
            disable_streaming_indicator: false,
        };
        // SAFETY: an open device and a valid configuration.
        let result = unsafe { (self.api.start_cameras)(self.handle, &raw const config) };
        if result != K4A_RESULT_SUCCEEDED {
            return Err("the depth camera would not start".to_owned());
        }
        self.started = true;
        Ok(())
    }

    /// The calibration of the depth mode started.
    pub fn calibration(&self) -> Result<Box<Calibration>, String> {
        let mut calibration = Box::new(Calibration([0; 1032]));
        // SAFETY: an open device; the out struct is as large as the header's.
        let result = unsafe {
            (self.api.get_calibration)(
                self.handle,
                K4A_DEPTH_MODE_NFOV_UNBINNED,
                K4A_COLOR_RESOLUTION_OFF,
                &raw mut *calibration,
            )
        };
        if result != K4A_RESULT_SUCCEEDED {
            return Err("the device's calibration could not be read".to_owned());
        }
        Ok(calibration)
    }

    /// Waits up to `timeout_ms` for the next capture.
    pub fn capture(&self, timeout_ms: i32) -> Wait<Capture> {
        let mut handle: Handle = std::ptr::null_mut();
        // SAFETY: an open, started device and a valid out pointer.
        let result = unsafe { (self.api.get_capture)(self.handle, &raw mut handle, timeout_ms) };
        match result {
            K4A_WAIT_RESULT_SUCCEEDED if !handle.is_null() => Wait::Ready(Capture {
                api: self.api.clone(),
                handle,
            }),
            K4A_WAIT_RESULT_TIMEOUT => Wait::Timeout,
            _ => Wait::Failed,
        }
    }
}

impl Drop for Device {
    fn drop(&mut self) {
        // SAFETY: the handle is open; it is stopped (if started) and closed once.
        unsafe {
            if self.started {
                (self.api.stop_cameras)(self.handle);
            }
            (self.api.device_close)(self.handle);
        }
    }
}

/// One capture, released when dropped.
pub struct Capture {
    api: Arc<K4a>,
    handle: Handle,
}

impl Drop for Capture {
    fn drop(&mut self) {
        // SAFETY: a capture the SDK handed out, released once.
        unsafe { (self.api.capture_release)(self.handle) }
    }
}

type TrackerCreate10 =
    unsafe extern "C" fn(*const Calibration, TrackerConfiguration10, *mut Handle) -> i32;
type TrackerCreate11 =
    unsafe extern "C" fn(*const Calibration, TrackerConfiguration11, *mut Handle) -> i32;

/// `k4abt_tracker_create` in the layout of the installed SDK.
#[derive(Clone, Copy)]
enum TrackerCreate {
    V1_0(TrackerCreate10),
    V1_1(TrackerCreate11),
}

/// The k4abt library.
pub struct K4abt {
    /// Where it was loaded from.
    pub path: PathBuf,
    /// Its configuration layout.
    pub layout: TrackerLayout,
    create: TrackerCreate,
    destroy: unsafe extern "C" fn(Handle),
    shutdown: unsafe extern "C" fn(Handle),
    set_temporal_smoothing: unsafe extern "C" fn(Handle, f32),
    enqueue_capture: unsafe extern "C" fn(Handle, Handle, i32) -> i32,
    pop_result: unsafe extern "C" fn(Handle, *mut Handle, i32) -> i32,
    frame_release: unsafe extern "C" fn(Handle),
    num_bodies: unsafe extern "C" fn(Handle) -> u32,
    body_skeleton: unsafe extern "C" fn(Handle, u32, *mut Skeleton) -> i32,
    body_id: unsafe extern "C" fn(Handle, u32) -> u32,
    device_timestamp_usec: unsafe extern "C" fn(Handle) -> u64,
    _library: libloading::Library,
}

impl K4abt {
    /// Loads k4abt from the first of `dirs` that has it, else from the system's search path,
    /// and decides its configuration layout (`chosen` overrides the probe).
    pub fn load(
        dirs: &[PathBuf],
        chosen: Option<TrackerLayout>,
    ) -> Result<(Arc<Self>, String), String> {
        let (path, library) = load_first(k4abt_names(), dirs).map_err(|e| e.to_string())?;
        let decided = super::version::decide(&path, chosen)?;
        // SAFETY: the signatures are k4abt.h's; `create` is taken in the layout just decided.
        let api = unsafe {
            let create = match decided.layout {
                TrackerLayout::V1_0 => {
                    TrackerCreate::V1_0(function(&library, "k4abt_tracker_create")?)
                }
                TrackerLayout::V1_1 => {
                    TrackerCreate::V1_1(function(&library, "k4abt_tracker_create")?)
                }
            };
            Self {
                layout: decided.layout,
                create,
                destroy: function(&library, "k4abt_tracker_destroy")?,
                shutdown: function(&library, "k4abt_tracker_shutdown")?,
                set_temporal_smoothing: function(&library, "k4abt_tracker_set_temporal_smoothing")?,
                enqueue_capture: function(&library, "k4abt_tracker_enqueue_capture")?,
                pop_result: function(&library, "k4abt_tracker_pop_result")?,
                frame_release: function(&library, "k4abt_frame_release")?,
                num_bodies: function(&library, "k4abt_frame_get_num_bodies")?,
                body_skeleton: function(&library, "k4abt_frame_get_body_skeleton")?,
                body_id: function(&library, "k4abt_frame_get_body_id")?,
                device_timestamp_usec: function(&library, "k4abt_frame_get_device_timestamp_usec")?,
                path,
                _library: library,
            }
        };
        Ok((Arc::new(api), decided.because))
    }
}

/// A body tracker on one device.
pub struct Tracker {
    api: Arc<K4abt>,
    handle: Handle,
}

// SAFETY: as for `Device`: used from one thread at a time.
unsafe impl Send for Tracker {}

impl Tracker {
    /// Creates a tracker for `calibration`, processing as `mode` (the SDK's number) asks.
    pub fn create(api: &Arc<K4abt>, calibration: &Calibration, mode: i32) -> Result<Self, String> {
        let mut handle: Handle = std::ptr::null_mut();
        // SAFETY: a calibration from the same k4a, a configuration in the installed layout (the
        // model path null: the SDK's default, beside the library), a valid out pointer.
        let result = unsafe {
            match api.create {
                TrackerCreate::V1_0(create) => create(
                    calibration,
                    TrackerConfiguration10 {
                        sensor_orientation: K4ABT_SENSOR_ORIENTATION_DEFAULT,
                        processing_mode: mode,
                        gpu_device_id: 0,
                    },
                    &raw mut handle,
                ),
                TrackerCreate::V1_1(create) => create(
                    calibration,
                    TrackerConfiguration11 {
                        sensor_orientation: K4ABT_SENSOR_ORIENTATION_DEFAULT,
                        processing_mode: mode,
                        gpu_device_id: 0,
                        model_path: std::ptr::null(),
                    },
                    &raw mut handle,
                ),
            }
        };
        if result != K4A_RESULT_SUCCEEDED || handle.is_null() {
            return Err(
                "the body tracker could not start (is the processing mode available: a GPU and \
                 its runtime, or the CPU?)"
                    .to_owned(),
            );
        }
        // Our own filters smooth; the SDK's would add lag before them.
        // SAFETY: a tracker just created.
        unsafe { (api.set_temporal_smoothing)(handle, 0.0) };
        Ok(Self {
            api: api.clone(),
            handle,
        })
    }

    /// Hands a capture to the tracker, waiting up to `timeout_ms` for room in its queue.
    pub fn enqueue(&self, capture: &Capture, timeout_ms: i32) -> Wait<()> {
        // SAFETY: a live tracker and capture; the tracker takes its own reference.
        match unsafe { (self.api.enqueue_capture)(self.handle, capture.handle, timeout_ms) } {
            K4A_WAIT_RESULT_SUCCEEDED => Wait::Ready(()),
            K4A_WAIT_RESULT_TIMEOUT => Wait::Timeout,
            _ => Wait::Failed,
        }
    }

    /// The next result, waiting up to `timeout_ms`.
    pub fn pop(&self, timeout_ms: i32) -> Wait<BodyFrame> {
        let mut handle: Handle = std::ptr::null_mut();
        // SAFETY: a live tracker and a valid out pointer.
        match unsafe { (self.api.pop_result)(self.handle, &raw mut handle, timeout_ms) } {
            K4A_WAIT_RESULT_SUCCEEDED if !handle.is_null() => Wait::Ready(BodyFrame {
                api: self.api.clone(),
                handle,
            }),
            K4A_WAIT_RESULT_TIMEOUT => Wait::Timeout,
            _ => Wait::Failed,
        }
    }
}

impl Drop for Tracker {
    fn drop(&mut self) {
        // SAFETY: a live tracker, shut down and destroyed once.
        unsafe {
            (self.api.shutdown)(self.handle);
            (self.api.destroy)(self.handle);
        }
    }
}

/// One body tracking result, released when dropped.
pub struct BodyFrame {
    api: Arc<K4abt>,
    handle: Handle,
}

impl BodyFrame {
    /// The device's time of the capture, microseconds.
    pub fn device_timestamp_usec(&self) -> u64 {
        // SAFETY: a live frame.
        unsafe { (self.api.device_timestamp_usec)(self.handle) }
    }

    /// Every body: its id and joints.
    pub fn bodies(&self) -> Vec<(u32, [K4abtJoint; K4ABT_JOINTS])> {
        // SAFETY: a live frame.
        let count = unsafe { (self.api.num_bodies)(self.handle) };
        // A frame holds at most a handful of people; never trust a count to size memory.
        (0..count.min(16))
            .filter_map(|index| {
                let mut skeleton = Skeleton {
                    joints: [Joint {
                        position: [0.0; 3],
                        orientation_wxyz: [1.0, 0.0, 0.0, 0.0],
                        confidence: 0,
                    }; K4ABT_JOINTS],
                };
                // SAFETY: a live frame, an index below its count, a skeleton of the header's size.
                let result =
                    unsafe { (self.api.body_skeleton)(self.handle, index, &raw mut skeleton) };
                // SAFETY: as above.
                let id = unsafe { (self.api.body_id)(self.handle, index) };
                if result != K4A_RESULT_SUCCEEDED || id == K4ABT_INVALID_BODY_ID {
                    return None;
                }
                let joints = skeleton.joints.map(|joint| K4abtJoint {
                    position_mm: Vec3::from_array(joint.position),
                    confidence: joint.confidence,
                });
                joints
                    .iter()
                    .all(|j| j.position_mm.is_finite())
                    .then_some((id, joints))
            })
            .collect()
    }
}

impl Drop for BodyFrame {
    fn drop(&mut self) {
        // SAFETY: a frame the tracker handed out, released once.
        unsafe { (self.api.frame_release)(self.handle) }
    }
}
