//! What a stage page tells the world about itself, four times a second, as
//! `window.kehastusStage` (the browser tests and the benches read it): a plain struct here, so
//! every figure's name and form is in one place and tested natively; `web::wasm::stage` fills
//! it and hands it to the page.

use shared::StageFrame;

use crate::camera::CameraProjection;
use crate::frame_times::FrameTimeSummary;
use crate::operator::LinkStatus;

/// One figure's value as the page shows it.
#[derive(Clone, Debug, PartialEq)]
pub enum Figure {
    /// A number.
    Number(f64),
    /// Words (lists are joined with commas, problems with line feeds).
    Text(String),
    /// Yes or no.
    Flag(bool),
    /// Not known (JavaScript's `null`).
    Unknown,
}

/// Every figure of a stage page.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct StageFigures {
    /// `WebGPU` or `WebGL2`.
    pub backend: &'static str,
    /// The link: `connecting`, `connected`, `lost: …`, `refused: …`.
    pub status: String,
    /// Frames drawn since the page started.
    pub frames_drawn: u64,
    /// Frames received since the page started.
    pub frames_received: u64,
    /// Frames received since the last (re)connect.
    pub frames_since_connect: u64,
    /// Over the last second.
    pub drawn_per_s: f32,
    /// Over the last second.
    pub received_per_s: f32,
    /// The newest frame's sequence number.
    pub last_seq: Option<u64>,
    /// Each slot's tracking id, `-` for none.
    pub slot_ids: Vec<Option<u64>>,
    /// Each slot's visibility in the newest frame.
    pub slot_visibility: Vec<f32>,
    /// Slots with joints in the newest frame.
    pub occupied_slots: usize,
    /// Skeleton cubes drawn.
    pub cubes: usize,
    /// Avatars drawn in the last frame.
    pub avatars: usize,
    /// Which slots' avatars.
    pub drawn_slots: Vec<usize>,
    /// Avatar meshes drawn.
    pub avatar_meshes: usize,
    /// Reconnects since the page started.
    pub reconnects: u32,
    /// What each slot draws: `default`, `fallback`, `hidden` or a model's name.
    pub slot_models: Vec<String>,
    /// The output this page shows.
    pub output: String,
    /// Its projection now.
    pub orthographic: bool,
    /// Slots crossfading from one model to another.
    pub crossfades: usize,
    /// The set drawn.
    pub set: Option<String>,
    /// Whether the last frame went through the output's projection (pin, warp, edges, masks,
    /// trim, or a test pattern).
    pub mapped: bool,
    /// The test pattern shown instead of the stage (`grid`, `circles`, `ramps`, `blend`).
    pub test_pattern: Option<&'static str>,
    /// Whether the look is fading (a GO under way).
    pub fading: bool,
    /// The background drawn, linear RGB top and bottom.
    pub background: [[f32; 3]; 2],
    /// Labels shown over heads.
    pub labels_shown: usize,
    /// `predict` or `delay`.
    pub timing: &'static str,
    /// The sensor-to-screen latency of the last report's refreshes.
    pub sensor_to_screen_ms: Option<f32>,
    /// Why the page cannot show everything the show asks for.
    pub problems: Vec<String>,
    /// Textures the browser decoded.
    pub textures_decoded: u32,
    /// The page's own work per frame.
    pub frame_times: FrameTimeSummary,
    /// The revision of the show it draws.
    pub show_revision: Option<u64>,
}

impl StageFigures {
    /// The link's state in words.
    pub fn status_of(link: &LinkStatus) -> String {
        match link {
            LinkStatus::Connecting => "connecting".to_owned(),
            LinkStatus::Connected => "connected".to_owned(),
            LinkStatus::Lost { reason } => format!("lost: {reason}"),
            LinkStatus::Refused { reason } => format!("refused: {reason}"),
        }
    }

    /// The figures of the newest frame: its number, who is on each slot, how visible each is,
    /// how many slots have joints.
    pub fn set_frame(&mut self, latest: Option<&StageFrame>) {
        self.last_seq = latest.map(|f| f.seq);
        let slots = latest.map_or(&[][..], |f| f.slots.as_slice());
        self.slot_ids = slots.iter().map(|s| s.tracking_id).collect();
        self.slot_visibility = slots.iter().map(|s| s.visibility).collect();
        self.occupied_slots = slots.iter().filter(|s| s.joints.is_some()).count();
    }

    /// The projection's name, as the page shows it.
    pub fn set_projection(&mut self, projection: Option<CameraProjection>) {
        self.orthographic = matches!(projection, Some(CameraProjection::Orthographic { .. }));
    }

    /// Every figure, under the name the page shows it by.
    pub fn entries(&self) -> Vec<(&'static str, Figure)> {
        use Figure::{Flag, Number, Text, Unknown};
        let count = |n: usize| Number(n as f64);
        let joined = |items: Vec<String>| Text(items.join(","));
        vec![
            ("backend", Text(self.backend.to_owned())),
            ("status", Text(self.status.clone())),
            ("framesDrawn", Number(self.frames_drawn as f64)),
            ("framesReceived", Number(self.frames_received as f64)),
            (
                "framesSinceConnect",
                Number(self.frames_since_connect as f64),
            ),
            ("drawnPerS", Number(f64::from(self.drawn_per_s))),
            ("receivedPerS", Number(f64::from(self.received_per_s))),
            ("lastSeq", Number(self.last_seq.map_or(-1.0, |s| s as f64))),
            (
                "slotIds",
                joined(
                    self.slot_ids
                        .iter()
                        .map(|id| id.map_or_else(|| "-".to_owned(), |id| id.to_string()))
                        .collect(),
                ),
            ),
            (
                "slotVisibility",
                joined(
                    self.slot_visibility
                        .iter()
                        .map(|v| format!("{v:.2}"))
                        .collect(),
                ),
            ),
            ("occupiedSlots", count(self.occupied_slots)),
            ("cubes", count(self.cubes)),
            ("avatars", count(self.avatars)),
            (
                "drawnSlots",
                joined(self.drawn_slots.iter().map(ToString::to_string).collect()),
            ),
            ("avatarMeshes", count(self.avatar_meshes)),
            ("reconnects", Number(f64::from(self.reconnects))),
            ("slotModels", Text(self.slot_models.join(","))),
            ("output", Text(self.output.clone())),
            (
                "projection",
                Text(
                    if self.orthographic {
                        "orthographic"
                    } else {
                        "perspective"
                    }
                    .to_owned(),
                ),
            ),
            ("crossfades", count(self.crossfades)),
            ("set", Text(self.set.clone().unwrap_or_default())),
            ("mapped", Flag(self.mapped)),
            (
                "testPattern",
                self.test_pattern.map_or(Unknown, |p| Text(p.to_owned())),
            ),
            ("fading", Flag(self.fading)),
            (
                "background",
                joined(
                    self.background
                        .iter()
                        .flatten()
                        .map(|v| format!("{v:.4}"))
                        .collect(),
                ),
            ),
            ("labelsShown", count(self.labels_shown)),
            ("timing", Text(self.timing.to_owned())),
            (
                "sensorToScreenMs",
                self.sensor_to_screen_ms
                    .map_or(Unknown, |ms| Number(f64::from(ms))),
            ),
            ("problems", Text(self.problems.join("\n"))),
            ("texturesDecoded", Number(f64::from(self.textures_decoded))),
            ("frameMsP50", Number(f64::from(self.frame_times.p50_ms))),
            ("frameMsP95", Number(f64::from(self.frame_times.p95_ms))),
            ("frameMsMax", Number(f64::from(self.frame_times.max_ms))),
            (
                "showRevision",
                Number(self.show_revision.map_or(-1.0, |r| r as f64)),
            ),
        ]
    }
}

#[cfg(test)]
mod tests {
    use shared::SlotState;

    use super::*;

    #[test]
    fn every_figure_has_its_own_name_and_the_frame_its_figures() {
        let mut figures = StageFigures::default();
        let entries = figures.entries();
        let mut names: Vec<&str> = entries.iter().map(|(n, _)| *n).collect();
        names.sort_unstable();
        names.dedup();
        assert_eq!(names.len(), entries.len(), "a figure named twice");

        let mut frame = StageFrame::empty(41);
        frame.slots[1].state = SlotState::Tracked;
        frame.slots[1].tracking_id = Some(72_057_594_037_927_951);
        frame.slots[1].visibility = 0.5;
        figures.set_frame(Some(&frame));
        figures.status = StageFigures::status_of(&LinkStatus::Lost {
            reason: "closed".into(),
        });
        let get = |figures: &StageFigures, name: &str| {
            figures
                .entries()
                .into_iter()
                .find(|(n, _)| *n == name)
                .map(|(_, v)| v)
        };
        assert_eq!(get(&figures, "lastSeq"), Some(Figure::Number(41.0)));
        assert_eq!(
            get(&figures, "slotIds"),
            Some(Figure::Text("-,72057594037927951,-,-,-,-".into()))
        );
        assert_eq!(
            get(&figures, "slotVisibility"),
            Some(Figure::Text("0.00,0.50,0.00,0.00,0.00,0.00".into()))
        );
        assert_eq!(
            get(&figures, "status"),
            Some(Figure::Text("lost: closed".into()))
        );
        assert_eq!(get(&figures, "sensorToScreenMs"), Some(Figure::Unknown));
        figures.set_frame(None);
        assert_eq!(get(&figures, "lastSeq"), Some(Figure::Number(-1.0)));
    }
}
