//! Sensor nodes (issue 28): a source on a sensor PC sending its frames to the bridge over
//! Zenoh. [`wire`] is what one message holds and how it is signed; [`link`] the sessions'
//! configuration and keys; [`publish`] the node (`kehastus node`); [`receive`] the bridge's
//! side, every node's newest frame and presence; [`clock`] each node's sensor clock on the
//! bridge's; [`camera_page`] a webcam node's own `/camera` page on its loopback address.

#[cfg(feature = "nodes")]
pub mod camera_page;
pub mod clock;
pub mod link;
#[cfg(feature = "nodes")]
pub mod publish;
pub mod receive;
pub mod wire;

/// Where a webcam node serves its camera page by default (beside a bridge's 8420 on one PC).
pub const DEFAULT_CAMERA_PAGE_PORT: u16 = 8430;
