//! A webcam as a source (issue 10): a `/camera` page runs BlazePose on the picture and sends
//! each body found as a [`shared::camera::CameraPose`]; these pure steps make it a
//! [`RawBody`](crate::source::RawBody) in Kinect v2 camera space, as a depth sensor's.
//!
//! - [`landmarks`]: BlazePose's 33 landmarks onto our 25 joints around the hips, tracking
//!   states from visibility, the face from the nose, eyes and ears.
//! - [`placement`]: where the body stands, from the picture position of its feet and the
//!   camera's height, tilt and field of view ([`placement::View`]); the floor plane the
//!   calibration uses.
//! - [`measure`]: the "stand still for 3 s" helper: tilt and field of view from a person of
//!   known height on a mark at a known distance.
//! - [`feed`]: the sessions of camera pages hand each camera's newest picture to the source.
//! - [`example`]: a person standing as BlazePose reports them, for tests and benchmarks.
//! - [`source`]: the [`Backend`](crate::source::Backend) that makes every connected camera's
//!   body one body of a frame.

pub mod example;
pub mod feed;
pub mod landmarks;
pub mod measure;
pub mod placement;
pub mod source;
