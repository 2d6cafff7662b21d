//! The outputs: every frame the pipeline makes goes to each of them through the
//! [`crate::hub::Hub`]'s latest-value channel, so a slow output skips frames and never slows
//! the pipeline or the others. Each runs as its own task in the one loop of [`task::run`], with
//! its settings in the show state ([`shared::output::OutputSettings`]) and its health in the
//! bridge's status ([`shared::output::OutputHealth`]), listed by [`Outputs`]. The stage's
//! WebSocket stream reads the same hub ([`crate::fanout`]).
//!
//! To add an output: a file with a type that implements [`Output`], and a line in
//! [`start_all`].

mod health;
pub mod osc;
mod osc_sender;
pub mod task;
mod udp;
pub mod vmc;
mod vmc_sender;

use std::net::IpAddr;

pub use self::health::OutputCounters;
pub use self::osc_sender::OscOut;
pub use self::task::{Links, Output, Outputs};
pub use self::vmc_sender::VmcOut;
use crate::show::ShowService;

/// Starts every output, in the order the status lists them: VMC, OSC, and the OSC cues that
/// come in on `listen_ip` (they are the show's only input beside the dashboards).
pub fn start_all(links: Links, listen_ip: IpAddr, show: &ShowService) -> Outputs {
    let mut outputs = task::Starter::new(links);
    outputs.start(VmcOut::default());
    outputs.start(OscOut::default());
    outputs.start(crate::osc_in::OscIn::new(listen_ip, show.clone()));
    outputs.finish()
}
