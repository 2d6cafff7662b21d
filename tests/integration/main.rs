//! End-to-end tests: the real bridge on a loopback port, real WebSocket clients, and the pages in
//! headless Chromium.
#![allow(
    clippy::too_many_lines,
    reason = "an end-to-end test reads best as one scenario, step after step"
)]

mod browser;
mod browser_camera;
mod browser_cues;
mod browser_estonian_show;
mod browser_five_cues;
mod browser_projection;
mod browser_sets;
mod browser_show;
mod browser_source;
mod browser_tablet;
mod bvh;
mod compact_frames;
mod dashboard_page;
mod dist;
mod examples;
mod feet;
mod film;
mod font_subset;
mod glb_export;
mod handshake;
mod k4abt;
mod kinect2_wine;
mod library_files;
mod metrics;
mod open_stage;
mod osc_in;
mod osc_out;
mod outputs_stall;
mod render;
mod render_crossfade;
mod render_looks;
mod render_projection;
mod replay;
mod retarget;
mod served;
mod show;
mod show_mode;
mod stage_timing;
mod stream;
mod three_vrm;
mod undo;
mod vmc;
