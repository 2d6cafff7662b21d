//! The imperative shell of the fusion: the "Sensors (fused)" source, which opens the node link
//! when the show chooses it and, 30 times a second, fuses the nodes' newest frames
//! ([`super::live`]) with the places the show keeps; and the walk's recording for the
//! calibration ([`super::placing`]).

use std::collections::BTreeMap;
use std::sync::{Arc, Mutex};
use std::time::Duration;
#[cfg(feature = "nodes")]
use std::time::Instant;

use glam::Vec3;
use shared::nodes::NodeSetup;
use shared::show::ShowState;
use tokio::sync::watch;

#[cfg(feature = "nodes")]
use super::live::{Fuser, NodeView};
use super::pairs::WalkerSample;
use super::placing::{MAX_SAMPLES, walker_sample};
use super::walk::StageFromNode;
use crate::node::link::LinkOptions;
#[cfg(feature = "nodes")]
use crate::node::receive::{Listening, listen};
use crate::node::receive::{NodeState, Nodes};
use crate::node::wire::NodeKey;
#[cfg(feature = "nodes")]
use crate::source::{Backend, Poll, Source, SourceError};

/// Per node: how far its bodies lie from the others', metres (written by the source, read by
/// the dashboards' status).
pub type Disagreements = Arc<Mutex<BTreeMap<String, f32>>>;

/// What the fused source needs: the nodes heard, the link's settings and key, the show (for
/// the nodes' places), and where to say how far each node disagrees.
#[derive(Clone, Debug)]
pub struct NodeFeed {
    /// The nodes as heard.
    pub nodes: Nodes,
    /// The show's node key.
    pub key: NodeKey,
    /// Where the link listens and whom it calls.
    pub link: LinkOptions,
    /// The show, for the nodes' places.
    pub show: watch::Receiver<Arc<ShowState>>,
    /// Where each node's disagreement goes.
    pub disagreements: Disagreements,
    /// The bridge's runtime, for opening the link from the source's thread.
    pub runtime: tokio::runtime::Handle,
}

#[cfg(feature = "nodes")]
/// "Sensors (fused)".
pub struct FusedBackend {
    /// What it needs.
    pub feed: NodeFeed,
}

#[cfg(feature = "nodes")]
impl Backend for FusedBackend {
    fn name(&self) -> String {
        "sensors (fused)".to_owned()
    }

    fn open(&mut self) -> Result<Box<dyn Source>, SourceError> {
        let feed = self.feed.clone();
        let listening = self
            .feed
            .runtime
            .block_on(listen(&feed.link, feed.key.clone(), feed.nodes.clone()))
            .map_err(SourceError::Unavailable)?;
        tracing::info!(
            "listening for the show's sensor nodes ({})",
            crate::node::link::all_bodies(&feed.key)
        );
        Ok(Box::new(FusedSource {
            feed,
            listening: Some(listening),
            fuser: Fuser::new(),
            started: Instant::now(),
            ticks: 0,
            last_at: i64::MIN,
            setup: NodeSetup::default(),
        }))
    }
}

#[cfg(feature = "nodes")]
/// The fusion running.
struct FusedSource {
    feed: NodeFeed,
    listening: Option<Listening>,
    fuser: Fuser,
    started: Instant,
    ticks: u64,
    last_at: i64,
    /// The node setup last seen, to tell a node placed anew.
    setup: NodeSetup,
}

#[cfg(feature = "nodes")]
impl Drop for FusedSource {
    fn drop(&mut self) {
        if let Some(listening) = self.listening.take() {
            // Closed before the next source opens, so its endpoint is free again.
            listening.close_blocking();
        }
    }
}

#[cfg(feature = "nodes")]
/// A fused frame every this often.
const TICK: Duration = Duration::from_micros(33_333);

#[cfg(feature = "nodes")]
impl Source for FusedSource {
    fn next_frame(&mut self) -> Result<Poll, SourceError> {
        self.ticks += 1;
        crate::source::sleep_until(self.started, TICK * self.ticks as u32);
        let setup = self.feed.show.borrow().nodes.clone();
        if setup != self.setup {
            // A node placed anew: how far it disagreed before says nothing of it now.
            for placement in &setup.placements {
                if self.setup.placement(&placement.node) != Some(placement) {
                    self.fuser.forget(&placement.node);
                }
            }
            self.setup = setup.clone();
        }
        let nodes = self.feed.nodes.snapshot();
        let now = self.feed.nodes.now_micros();
        let places = places(&setup, &nodes);
        let views: Vec<NodeView<'_>> = nodes
            .iter()
            .filter_map(|(name, state)| {
                let stage_from_node = *places.get(name.as_str())?;
                let newest = state.newest.as_ref()?;
                Some(NodeView {
                    name,
                    stage_from_node,
                    newest: (&newest.message.frame, newest.captured_micros),
                    previous: state
                        .previous
                        .as_ref()
                        .map(|p| (&p.message.frame, p.captured_micros)),
                })
            })
            .filter(|view| now - view.newest.1 < super::live::STALE_MICROS)
            .collect();
        let Some(at) = views.iter().map(|v| v.newest.1).max() else {
            return Ok(Poll::Idle);
        };
        if at <= self.last_at {
            return Ok(Poll::Idle);
        }
        self.last_at = at;
        let fused = self.fuser.fuse(at, &views);
        *self
            .feed
            .disagreements
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner) =
            self.fuser.disagreement_m().clone();
        Ok(fused.map_or(Poll::Idle, Poll::Frame))
    }
}

/// The node the stage is measured from: the setup's, or before any walk the first by name.
pub fn reference<'a>(
    setup: &'a NodeSetup,
    nodes: &'a BTreeMap<String, NodeState>,
) -> Option<&'a str> {
    reference_for(setup, nodes.keys().next().map(String::as_str))
}

/// The node the stage is measured from: the setup's, or before any walk `first` (the first
/// node by name).
pub fn reference_for<'a>(setup: &'a NodeSetup, first: Option<&'a str>) -> Option<&'a str> {
    setup.reference.as_deref().or(first)
}

/// Each usable node's place: the reference (the setup's, or before any walk the first node by
/// name) where the stage is, every node a walk placed where it put it.
pub fn places<'a>(
    setup: &'a NodeSetup,
    nodes: &'a BTreeMap<String, NodeState>,
) -> BTreeMap<&'a str, StageFromNode> {
    places_for(setup, nodes.keys().next().map(String::as_str))
}

/// [`places`] with `first` the first node by name.
pub fn places_for<'a>(
    setup: &'a NodeSetup,
    first: Option<&'a str>,
) -> BTreeMap<&'a str, StageFromNode> {
    let reference = reference_for(setup, first);
    let mut places = BTreeMap::new();
    if let Some(reference) = reference {
        places.insert(
            reference,
            StageFromNode {
                yaw_rad: 0.0,
                translation_m: Vec3::ZERO,
            },
        );
    }
    for placement in &setup.placements {
        if Some(placement.node.as_str()) != reference {
            places.insert(
                placement.node.as_str(),
                StageFromNode {
                    yaw_rad: placement.yaw_deg.to_radians(),
                    translation_m: Vec3::from_array(placement.offset_m),
                },
            );
        }
    }
    places
}

/// The walker as every node saw them for `seconds`: each node's frames with one person in view,
/// on the bridge's clock, at most [`MAX_SAMPLES`] per node.
pub async fn record_walk(nodes: &Nodes, seconds: f32) -> BTreeMap<String, Vec<WalkerSample>> {
    let mut seen = BTreeMap::new();
    nodes.fresh(&mut seen); // What came before the walk is not the walk.
    let mut samples: BTreeMap<String, Vec<WalkerSample>> = BTreeMap::new();
    let deadline = tokio::time::Instant::now() + Duration::from_secs_f32(seconds);
    let mut poll = tokio::time::interval(Duration::from_millis(10));
    while tokio::time::Instant::now() < deadline {
        poll.tick().await;
        for (name, frame) in nodes.fresh(&mut seen) {
            let Some(sample) = walker_sample(&frame.message.frame, frame.captured_micros) else {
                continue;
            };
            let node = samples.entry(name).or_default();
            if node.len() < MAX_SAMPLES {
                node.push(sample);
            }
        }
    }
    samples
}
