//! A take's node streams fused again: what each node sent during a recording (kept beside the
//! take by [`crate::node::receive::Nodes::keep_streams`], every frame timed on the bridge's
//! clock) put through the same fusion as the live source, with the places the show has now, 30
//! times a second on the streams' clock. Pure: streams and places in, fused frames out.

use std::collections::BTreeMap;

use shared::nodes::NodeSetup;

use super::live::{Fuser, NodeView, STALE_MICROS};
use super::source::places_for;
use crate::source::RawFrame;

/// A fused frame every this often, as the live source fuses, microseconds.
const TICK_MICROS: i64 = 33_333;

/// The most fused frames one fusing makes: a four-hour rehearsal at 30 Hz.
pub const MAX_FUSED_FRAMES: usize = 4 * 3600 * 30;

/// Every node's stream (frames in time order, timed on one clock) fused with the places in
/// `setup`, as the live source would have fused them as they came. Nodes without a place are
/// left out, as live.
pub fn fuse_streams(streams: &BTreeMap<String, Vec<RawFrame>>, setup: &NodeSetup) -> Vec<RawFrame> {
    let places = places_for(setup, streams.keys().next().map(String::as_str));
    let names: Vec<&str> = streams.keys().map(String::as_str).collect();
    // Every frame of every node, in the order they were taken.
    let mut arrivals: Vec<(i64, usize, usize)> = streams
        .values()
        .enumerate()
        .flat_map(|(node, frames)| {
            frames
                .iter()
                .enumerate()
                .map(move |(i, frame)| (micros(frame), node, i))
        })
        .collect();
    arrivals.sort_unstable();
    let Some(&(first, _, _)) = arrivals.first() else {
        return Vec::new();
    };
    let frames: Vec<&Vec<RawFrame>> = streams.values().collect();
    let mut newest: Vec<Option<usize>> = vec![None; names.len()];
    let mut previous: Vec<Option<usize>> = vec![None; names.len()];
    let mut fuser = Fuser::new();
    let mut fused = Vec::new();
    let mut next = 0;
    let mut last_at = i64::MIN;
    let mut tick = first;
    while next < arrivals.len() && fused.len() < MAX_FUSED_FRAMES {
        while let Some(&(at, node, i)) = arrivals.get(next)
            && at <= tick
        {
            previous[node] = newest[node].replace(i);
            next += 1;
        }
        let views: Vec<NodeView<'_>> = names
            .iter()
            .enumerate()
            .filter_map(|(node, name)| {
                let stage_from_node = *places.get(name)?;
                let newest = &frames[node][newest[node]?];
                Some(NodeView {
                    name,
                    stage_from_node,
                    newest: (newest, micros(newest)),
                    previous: previous[node].map(|i| {
                        let frame = &frames[node][i];
                        (frame, micros(frame))
                    }),
                })
            })
            .filter(|view| tick - view.newest.1 < STALE_MICROS)
            .collect();
        if let Some(at) = views.iter().map(|v| v.newest.1).max()
            && at > last_at
        {
            last_at = at;
            if let Some(frame) = fuser.fuse(at, &views) {
                fused.push(frame);
            }
        }
        // Over a gap in every stream, on to the next frame.
        tick = (tick + TICK_MICROS).max(arrivals.get(next).map_or(tick, |a| a.0));
    }
    fused
}

fn micros(frame: &RawFrame) -> i64 {
    i64::try_from(frame.sensor_time_micros).unwrap_or(i64::MAX)
}
