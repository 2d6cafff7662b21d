//! Time per frame of the whole pipeline (calibrate → track → filter → pose) with six bodies,
//! against a baseline measured in the same run: encoding that frame for the wire, which every
//! frame needs anyway. Ratios are what to compare between machines; microseconds only here.
//!
//! Run: `cargo bench -p bridge --bench pipeline`.

use std::hint::black_box;
use std::time::Instant;

use bridge::pipeline::Pipeline;
use bridge::source::demo::DemoScene;
use shared::ServerMsg;
use shared::protocol::Message as _;

fn main() {
    let frames = DemoScene::new(1).crowd_frames(900);
    let bodies: usize = frames.iter().map(|f| f.bodies.len()).sum();
    let mut pipeline = Pipeline::default();
    // Warm up: the tracker settles and the caches fill.
    for frame in frames.iter().take(100) {
        black_box(pipeline.process(frame, 0));
    }
    let rounds = 5;
    let mut stage_frames = Vec::with_capacity(frames.len());
    let start = Instant::now();
    for _ in 0..rounds {
        stage_frames.clear();
        for frame in &frames {
            stage_frames.push(black_box(pipeline.process(frame, 0)));
        }
    }
    let pipeline_us = start.elapsed().as_secs_f64() * 1e6 / (rounds * frames.len()) as f64;

    let messages: Vec<ServerMsg> = stage_frames.into_iter().map(ServerMsg::Frame).collect();
    let start = Instant::now();
    let mut bytes = 0usize;
    for _ in 0..rounds {
        for msg in &messages {
            bytes += black_box(msg.encode()).len();
        }
    }
    let encode_us = start.elapsed().as_secs_f64() * 1e6 / (rounds * messages.len()) as f64;

    println!(
        "bodies per frame: {:.2} (mean over {} frames)",
        bodies as f64 / frames.len() as f64,
        frames.len()
    );
    println!("pipeline per frame:        {pipeline_us:8.1} µs");
    println!(
        "baseline, encode per frame: {encode_us:7.1} µs ({} bytes a frame)",
        bytes / (rounds * messages.len())
    );
    println!(
        "pipeline / encode:         {:8.2}×",
        pipeline_us / encode_us
    );
    println!(
        "share of a 30 Hz frame:    {:8.2} %",
        pipeline_us / 33_333.0 * 100.0
    );
}
