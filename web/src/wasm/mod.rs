//! The browser shell (wasm32 only): entry points, the link to the bridge, the animation loop and
//! the GPU renderer. Which entry points a bundle has is chosen by its features.

// A bundle holds the stage or the operator, and each uses part of the page and link code.
#[cfg_attr(
    not(all(feature = "operator", feature = "camera")),
    allow(
        dead_code,
        reason = "commands and status are the operator's, pictures the camera's"
    )
)]
mod link;
#[cfg_attr(
    not(all(
        feature = "operator",
        any(feature = "stage-webgpu", feature = "stage-webgl")
    )),
    allow(dead_code, reason = "each bundle uses part of the page helpers")
)]
mod page;

#[cfg(any(feature = "stage-webgpu", feature = "stage-webgl"))]
mod gpu;
#[cfg(any(feature = "stage-webgpu", feature = "stage-webgl"))]
mod stage;
#[cfg(any(feature = "stage-webgpu", feature = "stage-webgl"))]
mod stage_files;

#[cfg(feature = "operator")]
mod operator_app;

mod words;

#[cfg(feature = "camera")]
mod camera_page;

#[cfg(any(feature = "stage-webgpu", feature = "stage-webgl"))]
pub use stage::start_stage;

#[cfg(feature = "operator")]
pub use operator_app::start_operator;

#[cfg(feature = "camera")]
pub use camera_page::{camera_pose, camera_status, start_camera};
