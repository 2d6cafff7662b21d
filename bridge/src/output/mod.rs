//! The outputs: every frame the pipeline makes goes to each of them through the
//! [`crate::hub::Hub`]'s latest-value channel, so a slow output skips frames and never slows
//! the pipeline or the others. Each runs as its own task in the one loop of [`task::run`], with
//! its settings in the show state ([`shared::output::OutputSettings`]) and its health in the
//! bridge's status ([`shared::output::OutputHealth`]), listed by [`Outputs`]. The stage's
//! WebSocket stream reads the same hub ([`crate::fanout`]).
//!
//! To add an output: a file here with a type that implements [`Output`], and its line in
//! `crate::start_outputs`, where every output is started.

pub mod health;
pub mod osc;
mod osc_sender;
pub mod task;
mod udp;
pub mod vmc;
mod vmc_sender;

pub use self::health::OutputCounters;
pub use self::osc_sender::OscOut;
pub use self::task::{Links, Output, Outputs};
pub use self::vmc_sender::VmcOut;
