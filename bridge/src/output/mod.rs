//! The outputs: every frame the pipeline makes goes to each of them through a latest-value
//! channel ([`FrameBus`]), so a slow output skips frames and never slows the pipeline or the
//! others. Each runs as its own task with its settings in the show state
//! ([`shared::output::OutputSettings`]) and its health in the bridge's status
//! ([`shared::output::OutputHealth`]). The stage's WebSocket stream is one of them
//! ([`websocket`]: it feeds the [`crate::hub::Hub`] the sessions and the fan-out read).

mod bus;
mod health;
pub mod osc;
mod osc_sender;
mod udp;
pub mod vmc;
mod vmc_sender;
pub mod websocket;

pub use self::bus::FrameBus;
pub use self::health::OutputCounters;
pub use self::osc_sender::spawn_osc;
pub use self::vmc_sender::spawn_vmc;
