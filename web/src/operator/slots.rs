//! The six slot cards: Tracking / Not Tracking as in the seed, the performer, the slot's state,
//! and the controls: model, hide/show, skeleton view, pin, swap.

use egui::{Color32, RichText};
use shared::show::{Command, SlotSettings};
use shared::{SLOT_COUNT, SlotFrame, SlotState};

use super::{Action, NOT_TRACKING_RED, OperatorView, TRACKING_GREEN};

/// The label of the built-in avatar in the model picker.
pub const DEFAULT_MODEL_LABEL: &str = "Default mannequin";

/// The narrowest a slot card gets, points: room for the picker, its label and two buttons.
const MIN_CARD_WIDTH: f32 = 290.0;

/// The six slot cards in as many columns as fit (three at most: two rows on a landscape tablet,
/// three rows in portrait, one column on a phone), never wider than the screen.
pub fn slots_ui(ui: &mut egui::Ui, view: &OperatorView, actions: &mut Vec<Action>) {
    let empty: Vec<SlotFrame> = (0..SLOT_COUNT as u8).map(SlotFrame::empty).collect();
    let slots = view.latest.as_ref().map_or(&empty, |frame| &frame.slots);
    let spacing = ui.spacing().item_spacing.x;
    let available = ui.available_width();
    let columns = card_columns(available, spacing);
    let card_width = ((available - spacing * (columns as f32 - 1.0)) / columns as f32).floor();
    for row in slots.chunks(columns) {
        // Top-aligned, so cards of a row line up even when one has more lines.
        ui.with_layout(egui::Layout::left_to_right(egui::Align::Min), |ui| {
            for slot in row {
                ui.allocate_ui(egui::vec2(card_width, 300.0), |ui| {
                    slot_card_ui(ui, view, slot, card_width, actions);
                });
            }
        });
    }
}

/// How many card columns fit `width` points: 1 to 3.
pub fn card_columns(width: f32, spacing: f32) -> usize {
    (((width + spacing) / (MIN_CARD_WIDTH + spacing)).floor() as usize).clamp(1, 3)
}

/// One slot: its number, Tracking / Not Tracking, the tracking id, the slot's state and its
/// controls.
pub fn slot_card_ui(
    ui: &mut egui::Ui,
    view: &OperatorView,
    slot: &SlotFrame,
    width: f32,
    actions: &mut Vec<Action>,
) {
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
        .inner_margin(12.0)
        .show(ui, |ui| {
            // Margins (2 × 12) and stroke (2 × 3) make up the rest of the card's width.
            ui.set_width(width - 30.0);
            ui.vertical(|ui| {
                ui.spacing_mut().item_spacing.y = 6.0;
                slot_status_ui(ui, slot, accent);
                let settings = view
                    .show
                    .as_ref()
                    .and_then(|show| show.slots.get(usize::from(slot.index)))
                    .cloned()
                    .unwrap_or_default();
                ui.add_enabled_ui(view.can_control(), |ui| {
                    slot_controls_ui(ui, view, slot, &settings, actions);
                });
            });
        });
}

fn slot_status_ui(ui: &mut egui::Ui, slot: &SlotFrame, accent: Color32) {
    ui.horizontal(|ui| {
        ui.label(
            RichText::new(format!("Slot {}", slot.index + 1))
                .size(22.0)
                .strong(),
        );
        let status = if slot.state.is_tracking() {
            "Tracking"
        } else {
            "Not Tracking"
        };
        ui.label(RichText::new(status).size(22.0).strong().color(accent));
    });
    let who = label_of(slot);
    let line = ui.label(
        RichText::new(format!("{who} · {}", state_name(slot.state)))
            .size(16.0)
            .color(Color32::from_gray(190)),
    );
    if let Some(id) = slot.tracking_id {
        line.on_hover_text(format!("the sensor's tracking id {id}"));
    }
}

/// Who is on the slot, in words an operator can read out: "performer 12", or the sensor's id
/// where the bridge gave no number, or "no performer".
pub fn label_of(slot: &SlotFrame) -> String {
    match (slot.performer, slot.tracking_id) {
        (Some(number), _) => format!("performer {number}"),
        (None, Some(id)) => format!("id {id}"),
        (None, None) => "no performer".to_owned(),
    }
}

fn slot_controls_ui(
    ui: &mut egui::Ui,
    view: &OperatorView,
    slot: &SlotFrame,
    settings: &SlotSettings,
    actions: &mut Vec<Action>,
) {
    let index = slot.index;
    let mut command = |c: Command| actions.push(Action::Command(c));
    let models = view
        .show
        .as_ref()
        .map(|s| s.models.as_slice())
        .unwrap_or(&[]);
    let missing = settings
        .model
        .as_ref()
        .is_some_and(|name| !models.iter().any(|m| &m.name == name));
    let selected = match &settings.model {
        None => DEFAULT_MODEL_LABEL.to_owned(),
        Some(name) if missing => format!("{name} (missing)"),
        Some(name) => name.clone(),
    };
    // The picker's own label names it for screen readers and tests; the picker takes the rest
    // of the row, measured, so the label never wraps.
    let label_width = ui
        .painter()
        .layout_no_wrap(
            "Model".to_owned(),
            egui::TextStyle::Body.resolve(ui.style()),
            Color32::WHITE,
        )
        .size()
        .x;
    let width = (ui.available_width() - label_width - 2.0 * ui.spacing().item_spacing.x).max(80.0);
    egui::ComboBox::new(("model", index), "Model")
        .selected_text(selected)
        .width(width)
        .show_ui(ui, |ui| {
            if ui
                .selectable_label(settings.model.is_none(), DEFAULT_MODEL_LABEL)
                .clicked()
                && settings.model.is_some()
            {
                command(Command::SetModel {
                    slot: index,
                    model: None,
                });
            }
            for model in models {
                let chosen = settings.model.as_ref() == Some(&model.name);
                if model.problem.is_some() {
                    // Listed, so the operator sees it is there, but not choosable.
                    ui.add_enabled(false, egui::Button::new(format!("{} (broken)", model.name)));
                    continue;
                }
                if ui.selectable_label(chosen, &model.name).clicked() && !chosen {
                    command(Command::SetModel {
                        slot: index,
                        model: Some(model.name.clone()),
                    });
                }
            }
        });
    ui.horizontal_wrapped(|ui| {
        let (label, visible) = if settings.visible {
            ("Hide avatar", false)
        } else {
            ("Show avatar", true)
        };
        if ui.button(label).clicked() {
            command(Command::SetVisible {
                slot: index,
                visible,
            });
        }
        let mut skeleton = settings.skeleton;
        if ui.toggle_value(&mut skeleton, "Skeleton").changed() {
            command(Command::SetSkeleton {
                slot: index,
                skeleton,
            });
        }
    });
    ui.horizontal_wrapped(|ui| {
        match settings.pinned_tracking_id {
            Some(id) => {
                // The pinned performer's number while they are on this slot.
                let label = match slot.performer.filter(|_| slot.tracking_id == Some(id)) {
                    Some(number) => format!("Unpin performer {number}"),
                    None => "Unpin".to_owned(),
                };
                let unpin = ui
                    .button(label)
                    .on_hover_text(format!("pinned: the sensor's tracking id {id}"));
                if unpin.clicked() {
                    command(Command::Pin {
                        slot: index,
                        tracking_id: None,
                    });
                }
            }
            None => {
                let pin = ui.add_enabled(slot.tracking_id.is_some(), egui::Button::new("Pin"));
                if pin.clicked() {
                    command(Command::Pin {
                        slot: index,
                        tracking_id: slot.tracking_id,
                    });
                }
            }
        }
        egui::ComboBox::new(("swap", index), "Swap")
            .selected_text("with…")
            .show_ui(ui, |ui| {
                for other in (0..SLOT_COUNT as u8).filter(|&o| o != index) {
                    if ui
                        .selectable_label(false, format!("Slot {}", other + 1))
                        .clicked()
                    {
                        command(Command::Swap { a: index, b: other });
                    }
                }
            });
    });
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
    use egui_kittest::kittest::Queryable as _;

    use super::super::Panel;
    use super::super::test_support::{harness, live_view};
    use super::*;

    #[test]
    fn six_cards_show_tracking_and_not_tracking() {
        for size in [egui::vec2(1024.0, 768.0), egui::vec2(768.0, 1024.0)] {
            let h = harness(live_view(), Panel::Slots, size);
            for n in 1..=6 {
                assert!(
                    h.query_by_label(&format!("Slot {n}")).is_some(),
                    "slot {n} at {size:?}"
                );
            }
            assert_eq!(h.query_all_by_label("Tracking").count(), 2);
            assert_eq!(h.query_all_by_label("Not Tracking").count(), 4);
            assert!(h.query_by_label("performer 3 · tracked").is_some());
        }
        assert_eq!(
            live_view().tracking(),
            [true, false, true, false, false, false]
        );
    }

    #[test]
    fn the_cards_controls_send_commands() {
        let mut h = harness(live_view(), Panel::Slots, egui::vec2(1024.0, 768.0));
        // Hide slot 2 (the second "Hide avatar" button).
        let hide: Vec<_> = h.get_all_by_label("Hide avatar").collect();
        assert_eq!(hide.len(), 6);
        hide[1].click();
        h.run();
        // Pick a model for slot 1 from its picker.
        if let Some(picker) = h.get_all_by_label("Model").next() {
            picker.click();
        }
        h.run();
        h.get_by_label("robot.glb").click();
        h.run();
        // Pin slot 3's performer; slot 2 has none, so its Pin is disabled.
        let pins: Vec<_> = h.get_all_by_label("Pin").collect();
        pins[1].click();
        pins[2].click();
        h.run();
        assert_eq!(
            h.state().actions,
            vec![
                Action::Command(Command::SetVisible {
                    slot: 1,
                    visible: false
                }),
                Action::Command(Command::SetModel {
                    slot: 0,
                    model: Some("robot.glb".to_owned())
                }),
                Action::Command(Command::Pin {
                    slot: 2,
                    tracking_id: Some(1002)
                }),
            ]
        );
    }

    /// Regression: cards showed the sensor's id, such as 72057594037927951, which nobody can
    /// read out; the bridge's short number stands there now, the id in the tooltip.
    #[test]
    fn a_card_names_its_performer_by_a_short_number() {
        let mut view = live_view();
        if let Some(frame) = view.latest.as_mut() {
            frame.slots[0].tracking_id = Some(72_057_594_037_927_951);
            frame.slots[0].performer = Some(12);
        }
        if let Some(show) = view.show.as_mut() {
            show.slots[0].pinned_tracking_id = Some(72_057_594_037_927_951);
        }
        let h = harness(view, Panel::Slots, egui::vec2(1024.0, 768.0));
        assert!(h.query_by_label("performer 12 · tracked").is_some());
        assert!(h.query_by_label("Unpin performer 12").is_some());
        assert!(
            h.query_by_label_contains("72057594037927951").is_none(),
            "the long id is shown on the card"
        );
        let mut empty = SlotFrame::empty(3);
        assert_eq!(label_of(&empty), "no performer");
        empty.tracking_id = Some(7);
        assert_eq!(label_of(&empty), "id 7");
    }

    #[test]
    fn a_model_missing_from_the_library_says_so() {
        let mut view = live_view();
        if let Some(show) = view.show.as_mut() {
            show.slots[4].model = Some("gone.glb".to_owned());
            show.slots[4].visible = false;
        }
        let h = harness(view, Panel::Slots, egui::vec2(1024.0, 768.0));
        assert!(h.query_by_value("gone.glb (missing)").is_some());
        assert_eq!(h.query_all_by_label("Show avatar").count(), 1);
    }
}
