//! The browser shell (wasm32 only): entry points, the link to the bridge, the animation loop and
//! the GPU renderer. Which entry points a bundle has is chosen by its features.

mod link;
mod page;

#[cfg(any(feature = "stage-webgpu", feature = "stage-webgl"))]
mod gpu;
#[cfg(any(feature = "stage-webgpu", feature = "stage-webgl"))]
mod stage;

#[cfg(feature = "operator")]
mod operator_app;

#[cfg(any(feature = "stage-webgpu", feature = "stage-webgl"))]
pub use stage::start_stage;

#[cfg(feature = "operator")]
pub use operator_app::start_operator;
