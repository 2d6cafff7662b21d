//! Sensor nodes (issue 28): a source on a sensor PC sending its frames to the bridge. [`wire`]
//! is what one message holds and how it is signed; the Zenoh link comes next.

pub mod wire;
