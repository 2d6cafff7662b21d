//! "Fuse again": a take's kept node streams read back, fused with the nodes' places now
//! ([`crate::fusion::again`]) and kept as a new take beside it, checked as an upload is. The
//! old take and its streams are never touched.

use std::path::Path;

use shared::nodes::{FuseAgainStatus, NodeSetup};

use super::library::{TakeLibrary, node_streams, node_streams_dir};
use crate::take::MAX_TAKE_BYTES;

/// Fuses `take`'s node streams in `takes` again with `setup`'s places into a new take named
/// after it ("show fused again.take", then "… 2", …): what came of it. Blocking: run it off the
/// show's task.
pub fn fuse_take_again(takes: &TakeLibrary, take: &str, setup: &NodeSetup) -> FuseAgainStatus {
    match fuse(takes, take, setup) {
        Ok((new_take, frames)) => {
            tracing::info!("{take} fused again with the places now: {new_take}, {frames} frames");
            FuseAgainStatus::Done {
                take: take.to_owned(),
                new_take,
                frames,
            }
        }
        Err(why) => {
            tracing::warn!("{take} was not fused again: {why}");
            FuseAgainStatus::Failed {
                take: take.to_owned(),
                why,
            }
        }
    }
}

fn fuse(takes: &TakeLibrary, take: &str, setup: &NodeSetup) -> Result<(String, u32), String> {
    let dir = takes.dir().join(node_streams_dir(take));
    let nodes = node_streams(&dir);
    if nodes.is_empty() {
        return Err(format!("{} holds no node's stream", dir.display()));
    }
    // Bounded before anything is read: the streams together as one take may be.
    let mut total = 0u64;
    for node in &nodes {
        total += std::fs::metadata(dir.join(format!("{node}.take")))
            .map_err(|err| format!("node {node}'s stream: {err}"))?
            .len();
    }
    if total > MAX_TAKE_BYTES as u64 {
        return Err(format!(
            "its node streams are {total} bytes together, at most {MAX_TAKE_BYTES} are fused"
        ));
    }
    let mut streams = std::collections::BTreeMap::new();
    for node in nodes {
        let contents = crate::take::read(&dir.join(format!("{node}.take")))
            .map_err(|err| format!("node {node}'s stream: {err}"))?;
        streams.insert(node, contents.frames);
    }
    let fused = crate::fusion::again::fuse_streams(&streams, setup);
    if fused.is_empty() {
        return Err(
            "no frame came out: no node with a stream has a place (walk the calibration first)"
                .to_owned(),
        );
    }
    let mut bytes = crate::take::header();
    for frame in &fused {
        bytes.extend_from_slice(&crate::take::encode_record(frame));
    }
    let name = free_name(takes.dir(), take)?;
    let info = takes.store(&name, &bytes).map_err(|err| err.to_string())?;
    Ok((name, info.frames))
}

/// The first of "<stem> fused again.take", "<stem> fused again 2.take", … not in `dir`.
fn free_name(dir: &Path, take: &str) -> Result<String, String> {
    let stem = take.rsplit_once('.').map_or(take, |(stem, _)| stem);
    (1..100)
        .map(|n| {
            if n == 1 {
                format!("{stem} fused again.take")
            } else {
                format!("{stem} fused again {n}.take")
            }
        })
        .find(|name| shared::names::validate_take_name(name).is_ok() && !dir.join(name).exists())
        .ok_or_else(|| format!("no free name for {take} fused again (rename it shorter)"))
}
