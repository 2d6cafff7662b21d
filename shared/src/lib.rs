//! The Kehastus data model and wire protocol, shared by the bridge (native) and the pages (wasm).
//!
//! - [`body`]: the Kinect v2 body model: 25 [`body::JointId`]s, their hierarchy, [`body::TrackingState`].
//! - [`camera`]: what a camera page finds in a picture: BlazePose's 33 landmarks, checked.
//! - [`frame`]: what the bridge broadcasts: a [`frame::StageFrame`] with one [`frame::SlotFrame`] per
//!   avatar slot, joints already in stage space (metres, +Y up, floor at y = 0, +Z toward the audience).
//! - [`avatar`]: any humanoid glTF / GLB / VRM model driven by the humanoid pose (used by the stage
//!   to draw and by the bridge to check uploads); the default mannequin.
//! - [`protocol`]: [`protocol::ServerMsg`] / [`protocol::ClientMsg`], encoded as postcard behind a
//!   magic and a protocol version, or as JSON for third-party clients.
//! - [`compact`]: the quantized binary form of a stage frame (1.4 kB for six performers).
//! - [`said`]: sentences for a person ([`said::Said`]), said in each page's language.
//! - [`names`]: the names of library files and stage outputs, checked the one way.
//! - [`nodes`]: sensor nodes: their places on the stage (the walk calibration) and reports.
//! - [`look`]: how the stage looks: each output's framing, background, light; each slot's look.
//! - [`cue`]: the cue list the operator runs the show with.
//! - [`show`]: the show state the bridge owns, the operator's commands and their validation.
//! - [`source`]: what feeds the stage (the operator's choice, the replay transport) and what the
//!   bridge reports about the running source and the sensors it found.
//!
//! Nothing here touches a platform: no tokio, wgpu, egui or axum (CI checks it).
#![warn(missing_docs)]

pub mod avatar;
pub mod body;
pub mod camera;
pub mod clock;
pub mod compact;
pub mod control;
pub mod cue;
pub mod filter;
pub mod frame;
pub mod history;
pub mod humanoid;
pub mod library_files;
pub mod look;
pub mod names;
pub mod nodes;
pub mod output;
pub mod projection;
pub mod protocol;
pub mod said;
pub mod show;
pub mod show_mode;
pub mod source;
pub mod track;

pub use body::{Hand, HandState, JointId, TrackingState};
pub use frame::{SLOT_COUNT, SlotFrame, SlotState, StageFrame, StageJoint};
pub use protocol::{ClientMsg, DecodeError, Role, ServerMsg};
