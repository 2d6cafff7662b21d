//! The Kehastus pages, built to wasm: the **stage** (wgpu, on the projector) and the **operator**
//! dashboard (egui, on a tablet).
//!
//! Everything but [`wasm`] is plain Rust that builds and is tested natively:
//! - [`camera`]: the stage camera, `clip_from_world`, projection of points to the screen;
//! - [`frame_times`]: the stage's frame times as percentiles, for the bench;
//! - [`scene`]: a [`shared::StageFrame`] turned into what the GPU draws (cubes, lines, labels);
//! - [`reconnect`]: when to try the bridge again after a lost connection;
//! - `render` (feature `render`, in the stage bundles): the wgpu drawing into any colour target;
//! - [`operator`]: the dashboard's panels as `_ui` functions on plain state;
//! - [`picture`]: the camera page's MediaPipe results as the bridge's `CameraPose`;
//! - [`stage_models`]: which model each stage slot draws, and why the default stands in;
//!   [`model_fade`]: a slot's crossfade from one model to the next;
//! - [`slot_pose`]: a slot's model posed for one picture (the stage's and the film's);
//! - [`texts`]: the pages' words in Estonian and English (Fluent bundles in `web/texts`);
//! - [`stage_figures`]: what a stage page reports of itself (`window.kehastusStage`);
//! - [`warp_mesh`], [`mask_raster`], [`test_pattern`]: an output's projection (pin and grid
//!   warp, masks) and test patterns as the stage's projection pass draws them;
//! - [`stage_look`]: an output's look at a moment (framing, background, light, slot looks),
//!   faded over a cue's time; [`draw_plan`]: what each slot draws this refresh.
//!
//! [`wasm`] (wasm32 only) holds the browser shell: entry points, the WebSocket client, the
//! animation loop and the wgpu renderer. Which parts are in a bundle is chosen by features:
//! `stage-webgpu`, `stage-webgl`, `operator`, `camera`.

pub mod camera;
pub mod draw_plan;
pub mod frame_times;
pub mod interpolate;
pub mod mask_raster;
pub mod model_fade;
pub mod operator;
pub mod picture;
pub mod reconnect;
#[cfg(feature = "render")]
pub mod render;
pub mod scene;
pub mod slot_pose;
pub mod stage_figures;
pub mod stage_look;
pub mod stage_models;
pub mod test_pattern;
pub mod texts;
pub mod warp_mesh;

#[cfg(target_arch = "wasm32")]
pub mod wasm;
