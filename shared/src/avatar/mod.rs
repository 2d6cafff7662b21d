//! Avatars: any humanoid glTF / GLB / VRM rig driven by the normalized humanoid pose.
//!
//! - [`rig`]: the skeleton of a model file: nodes, parents, bind pose from the inverse bind
//!   matrices (never from node TRS), which node is which humanoid bone ([`humanoid_map`]);
//! - [`retarget`]: the pose onto the rig, as one rotation change per node; facing and scale
//!   detected, so the same pose looks the same on every model;
//! - [`scenery`]: a set, a scene that stands still, drawn with the same meshes.

pub mod feet;
pub mod fingers;
pub mod humanoid_map;
pub mod limits;
pub mod mannequin;
pub mod mesh;
pub mod model;
pub mod retarget;
pub mod rig;
pub mod rig_node;
pub mod scenery;
pub mod studio_set;
pub mod texture;

/// Whether a reader should stop now (its caller's time is up): asked between the costly steps,
/// before each image is decoded.
pub type Stop<'a> = &'a dyn Fn() -> bool;

/// A [`Stop`] that never stops.
pub const NEVER_STOP: Stop<'static> = &|| false;

/// Why a model cannot be used.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum AvatarError {
    /// Not glTF at all, or broken.
    #[error("not a readable glTF/GLB/VRM file: {0}")]
    Parse(String),
    /// A buffer the file needs is missing.
    #[error("the file's buffer {0} cannot be loaded")]
    MissingBuffer(String),
    /// The rig has no recognisable humanoid skeleton.
    #[error("no humanoid skeleton found: {0}")]
    NotHumanoid(String),
    /// The file asks for more than a stage draws (see [`limits`]).
    #[error("too large to use: {0}")]
    TooLarge(String),
    /// The reader was told to stop before it was done.
    #[error("reading it was stopped before it was done (its time was up)")]
    Stopped,
}
