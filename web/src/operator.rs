//! The operator dashboard's panels: plain `_ui` functions over [`OperatorView`], so they run
//! natively in tests and in the browser alike.

use egui::{Color32, RichText};
use shared::{SLOT_COUNT, SlotFrame, SlotState, StageFrame};

/// The seed's "Tracking" green.
pub const TRACKING_GREEN: Color32 = Color32::from_rgb(40, 190, 80);
/// The seed's "Not Tracking" red.
pub const NOT_TRACKING_RED: Color32 = Color32::from_rgb(215, 50, 50);

/// How the dashboard's link to the bridge stands.
#[derive(Clone, Debug, Default, PartialEq)]
pub enum LinkStatus {
    /// Trying to reach the bridge.
    #[default]
    Connecting,
    /// Receiving frames.
    Connected,
    /// The bridge cannot be reached; retrying.
    Lost {
        /// Why, as far as the browser says.
        reason: String,
    },
    /// The bridge refused this page (e.g. another protocol version).
    Refused {
        /// The bridge's reason.
        reason: String,
    },
}

/// Everything the dashboard shows.
#[derive(Clone, Debug, Default)]
pub struct OperatorView {
    /// The link to the bridge.
    pub link: LinkStatus,
    /// The newest frame.
    pub latest: Option<StageFrame>,
    /// The bridge's version, from its Hello.
    pub bridge_version: Option<String>,
    /// Frames received per second.
    pub frames_per_s: f32,
}

impl OperatorView {
    /// For each slot, whether it shows "Tracking".
    pub fn tracking(&self) -> [bool; SLOT_COUNT] {
        let mut out = [false; SLOT_COUNT];
        if let Some(frame) = &self.latest {
            for (flag, slot) in out.iter_mut().zip(&frame.slots) {
                *flag = slot.state.is_tracking();
            }
        }
        out
    }
}

/// The whole dashboard.
pub fn operator_ui(ui: &mut egui::Ui, view: &OperatorView) {
    ui.style_mut().spacing.item_spacing = egui::vec2(12.0, 12.0);
    link_ui(ui, view);
    ui.add_space(8.0);
    slots_ui(ui, view);
}

/// The top bar: title and the state of the link to the bridge.
pub fn link_ui(ui: &mut egui::Ui, view: &OperatorView) {
    ui.horizontal_wrapped(|ui| {
        ui.heading(RichText::new("Kehastus operator").size(26.0).strong());
        let (text, color) = match &view.link {
            LinkStatus::Connecting => ("Connecting to the bridge…".to_owned(), Color32::YELLOW),
            LinkStatus::Connected => (
                format!(
                    "Bridge {} · {:.0} frames/s",
                    view.bridge_version.as_deref().unwrap_or("?"),
                    view.frames_per_s
                ),
                TRACKING_GREEN,
            ),
            LinkStatus::Lost { reason } => (
                format!("Bridge unreachable ({reason}); retrying…"),
                NOT_TRACKING_RED,
            ),
            LinkStatus::Refused { reason } => {
                (format!("Refused by the bridge: {reason}"), NOT_TRACKING_RED)
            }
        };
        ui.label(RichText::new(text).size(18.0).color(color));
    });
}

/// The six slot cards, three per row in landscape and two in portrait.
pub fn slots_ui(ui: &mut egui::Ui, view: &OperatorView) {
    let columns = if ui.available_width() >= ui.available_height() {
        3
    } else {
        2
    };
    let empty: Vec<SlotFrame> = (0..SLOT_COUNT as u8).map(SlotFrame::empty).collect();
    let slots = view.latest.as_ref().map_or(&empty, |frame| &frame.slots);
    let spacing = ui.spacing().item_spacing.x;
    // Cards are never narrower than a finger-friendly 160 points.
    let card_width =
        ((ui.available_width() - spacing * (columns as f32 - 1.0)) / columns as f32).max(160.0);
    for row in slots.chunks(columns) {
        ui.horizontal(|ui| {
            for slot in row {
                ui.allocate_ui(egui::vec2(card_width, 150.0), |ui| {
                    slot_card_ui(ui, slot, card_width);
                });
            }
        });
    }
}

/// One slot: its number, Tracking / Not Tracking, the tracking id and the slot's state.
pub fn slot_card_ui(ui: &mut egui::Ui, slot: &SlotFrame, width: f32) {
    let tracking = slot.state.is_tracking();
    let accent = if tracking {
        TRACKING_GREEN
    } else {
        NOT_TRACKING_RED
    };
    egui::Frame::new()
        .fill(Color32::from_gray(32))
        .stroke(egui::Stroke::new(3.0, accent))
        .corner_radius(10.0)
        .inner_margin(14.0)
        .show(ui, |ui| {
            // Margins (2 × 14) and stroke (2 × 3) make up the rest of the card's width.
            ui.set_width(width - 34.0);
            ui.set_min_height(118.0);
            ui.vertical(|ui| slot_card_contents_ui(ui, slot, tracking, accent));
        });
}

fn slot_card_contents_ui(ui: &mut egui::Ui, slot: &SlotFrame, tracking: bool, accent: Color32) {
    ui.spacing_mut().item_spacing.y = 4.0;
    ui.label(
        RichText::new(format!("Slot {}", slot.index + 1))
            .size(22.0)
            .strong(),
    );
    let status = if tracking { "Tracking" } else { "Not Tracking" };
    ui.label(RichText::new(status).size(24.0).strong().color(accent));
    let id = slot
        .tracking_id
        .map_or_else(|| "no performer".to_owned(), |id| format!("id {id}"));
    ui.label(RichText::new(id).size(15.0).color(Color32::from_gray(190)));
    ui.label(
        RichText::new(state_name(slot.state))
            .size(15.0)
            .color(Color32::from_gray(160)),
    );
}

/// The slot state's name for people.
pub fn state_name(state: SlotState) -> &'static str {
    match state {
        SlotState::Empty => "empty",
        SlotState::Entering => "entering",
        SlotState::Tracked => "tracked",
        SlotState::Occluded => "occluded",
        SlotState::Leaving => "leaving",
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Runs the dashboard once on a 1024×768 screen and returns every text it drew.
    fn drawn_texts(view: &OperatorView, size: egui::Vec2) -> Vec<String> {
        let ctx = egui::Context::default();
        let input = egui::RawInput {
            screen_rect: Some(egui::Rect::from_min_size(egui::Pos2::ZERO, size)),
            ..Default::default()
        };
        let mut texts = Vec::new();
        // Two passes: egui lays out some containers on the first and draws on the second.
        for _ in 0..2 {
            let mut output = ctx.run_ui(input.clone(), |ui| operator_ui(ui, view));
            texts.clear();
            for clipped in std::mem::take(&mut output.shapes) {
                collect_texts(&clipped.shape, &mut texts);
            }
            output.drop_without_applying_deltas();
        }
        texts
    }

    fn collect_texts(shape: &egui::Shape, out: &mut Vec<String>) {
        match shape {
            egui::Shape::Text(text) => out.push(text.galley.text().to_owned()),
            egui::Shape::Vec(shapes) => shapes.iter().for_each(|s| collect_texts(s, out)),
            _ => {}
        }
    }

    fn view_with_two_tracked() -> OperatorView {
        let mut frame = StageFrame::empty(5);
        for index in [0usize, 2] {
            frame.slots[index].state = SlotState::Tracked;
            frame.slots[index].visibility = 1.0;
            frame.slots[index].tracking_id = Some(1000 + index as u64);
        }
        OperatorView {
            link: LinkStatus::Connected,
            latest: Some(frame),
            bridge_version: Some("0.1.0".to_owned()),
            frames_per_s: 30.0,
        }
    }

    #[test]
    fn six_cards_show_tracking_and_not_tracking() {
        for size in [egui::vec2(1024.0, 768.0), egui::vec2(768.0, 1024.0)] {
            let texts = drawn_texts(&view_with_two_tracked(), size);
            for n in 1..=6 {
                assert!(texts.contains(&format!("Slot {n}")), "{texts:?}");
            }
            let tracking = texts.iter().filter(|t| *t == "Tracking").count();
            let not_tracking = texts.iter().filter(|t| *t == "Not Tracking").count();
            assert_eq!((tracking, not_tracking), (2, 4), "{texts:?}");
            assert!(texts.contains(&"id 1002".to_owned()));
        }
        assert_eq!(
            view_with_two_tracked().tracking(),
            [true, false, true, false, false, false]
        );
    }

    #[test]
    fn a_lost_bridge_is_shown() {
        let view = OperatorView {
            link: LinkStatus::Lost {
                reason: "closed".to_owned(),
            },
            ..OperatorView::default()
        };
        let texts = drawn_texts(&view, egui::vec2(1024.0, 768.0));
        assert!(
            texts.iter().any(|t| t.contains("Bridge unreachable")),
            "{texts:?}"
        );
        assert_eq!(texts.iter().filter(|t| *t == "Not Tracking").count(), 6);
    }
}
