//! The Kehastus data model and wire protocol, shared by the bridge (native) and the pages (wasm).
//!
//! - [`body`]: the Kinect v2 body model: 25 [`body::JointId`]s, their hierarchy, [`body::TrackingState`].
//! - [`frame`]: what the bridge broadcasts: a [`frame::StageFrame`] with one [`frame::SlotFrame`] per
//!   avatar slot, joints already in stage space (metres, +Y up, floor at y = 0, +Z toward the audience).
//! - [`protocol`]: [`protocol::ServerMsg`] / [`protocol::ClientMsg`], encoded as postcard behind a
//!   magic and a protocol version, or as JSON for third-party clients.
//!
//! Nothing here touches a platform: no tokio, wgpu, egui or axum (CI checks it).
#![warn(missing_docs)]

pub mod body;
pub mod filter;
pub mod frame;
pub mod humanoid;
pub mod protocol;
pub mod track;

pub use body::{JointId, TrackingState};
pub use frame::{SLOT_COUNT, SlotFrame, SlotState, StageFrame, StageJoint};
pub use protocol::{ClientMsg, DecodeError, Role, ServerMsg};
