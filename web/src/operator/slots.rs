//! The six slot cards: each in its slot's colour (the avatar's on stage and the map's), its
//! state in the operator's words (Tracking and Not Tracking as in the seed; Held, Fading out and
//! Hidden for what the stage shows in between), the performer as "P3", and the controls: model,
//! hide/show, skeleton view, pin, swap.

use egui::{Color32, RichText};
use shared::show::{Command, SlotSettings};
use shared::{SLOT_COUNT, SlotFrame, SlotState};

use super::{Action, NOT_TRACKING_RED, OperatorView, TRACKING_GREEN, slot_color};
use crate::texts::{Texts, tr};

/// The slot's avatar is on stage without its performer: held, or fading out.
const HELD_AMBER: Color32 = Color32::from_rgb(230, 160, 40);
const FADING_ORANGE: Color32 = Color32::from_rgb(235, 115, 45);
const HIDDEN_GREY: Color32 = Color32::from_gray(150);

/// What a card says about its slot, in the operator's words.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CardState {
    /// The performer is seen and drawn (fading in, too).
    Tracking,
    /// The performer is hidden from the sensor; the avatar holds its pose on stage.
    Held,
    /// The performer is gone; the avatar is fading out.
    FadingOut,
    /// Nobody on the slot (the seed's red).
    NotTracking,
    /// The operator hid the avatar.
    Hidden,
}

impl CardState {
    /// The card's state for a slot in `state` whose avatar is `visible` (the show's setting).
    pub fn of(state: SlotState, visible: bool) -> Self {
        match state {
            _ if !visible => Self::Hidden,
            SlotState::Entering | SlotState::Tracked => Self::Tracking,
            SlotState::Occluded => Self::Held,
            SlotState::Leaving => Self::FadingOut,
            SlotState::Empty => Self::NotTracking,
        }
    }

    /// The card's big word.
    pub fn label(self, texts: &Texts) -> String {
        match self {
            Self::Tracking => tr!(texts, "card-tracking"),
            Self::Held => tr!(texts, "card-held"),
            Self::FadingOut => tr!(texts, "card-fading-out"),
            Self::NotTracking => tr!(texts, "card-not-tracking"),
            Self::Hidden => tr!(texts, "card-hidden"),
        }
    }

    /// Its colour, also the card's border.
    pub fn color(self) -> Color32 {
        match self {
            Self::Tracking => TRACKING_GREEN,
            Self::Held => HELD_AMBER,
            Self::FadingOut => FADING_ORANGE,
            Self::NotTracking => NOT_TRACKING_RED,
            Self::Hidden => HIDDEN_GREY,
        }
    }

    /// What it means on stage, for the hover text.
    fn meaning(self, texts: &Texts) -> String {
        match self {
            Self::Tracking => tr!(texts, "card-tracking-hint"),
            Self::Held => tr!(texts, "card-held-hint"),
            Self::FadingOut => tr!(texts, "card-fading-out-hint"),
            Self::NotTracking => tr!(texts, "card-not-tracking-hint"),
            Self::Hidden => tr!(texts, "card-hidden-hint"),
        }
    }
}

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

/// One slot: its colour and number, its state, the performer, and its controls.
pub fn slot_card_ui(
    ui: &mut egui::Ui,
    view: &OperatorView,
    slot: &SlotFrame,
    width: f32,
    actions: &mut Vec<Action>,
) {
    let settings = view
        .show
        .as_ref()
        .and_then(|show| show.slots.get(usize::from(slot.index)))
        .cloned()
        .unwrap_or_default();
    let state = CardState::of(slot.state, settings.visible);
    egui::Frame::new()
        // A hidden slot's card is dimmed; its controls stay as they are (Show avatar is one).
        .fill(if state == CardState::Hidden {
            Color32::from_gray(20)
        } else {
            Color32::from_gray(32)
        })
        .stroke(egui::Stroke::new(3.0, state.color()))
        .corner_radius(10.0)
        .inner_margin(12.0)
        .show(ui, |ui| {
            // Margins (2 × 12) and stroke (2 × 3) make up the rest of the card's width.
            ui.set_width(width - 30.0);
            ui.vertical(|ui| {
                ui.spacing_mut().item_spacing.y = 6.0;
                slot_status_ui(ui, &view.texts, slot, state);
                ui.add_enabled_ui(view.can_control(), |ui| {
                    slot_controls_ui(ui, view, slot, &settings, actions);
                });
            });
        });
}

fn slot_status_ui(ui: &mut egui::Ui, texts: &Texts, slot: &SlotFrame, state: CardState) {
    // The slot's colour as a band across the card: what the avatar wears on stage.
    let (band, _) =
        ui.allocate_exact_size(egui::vec2(ui.available_width(), 8.0), egui::Sense::hover());
    ui.painter().rect_filled(band, 4.0, slot_color(slot.index));
    ui.horizontal(|ui| {
        let (swatch, _) = ui.allocate_exact_size(egui::vec2(22.0, 22.0), egui::Sense::hover());
        ui.painter()
            .circle_filled(swatch.center(), 11.0, slot_color(slot.index));
        ui.label(
            RichText::new(tr!(texts, "slot-title", number = slot.index + 1))
                .size(22.0)
                .strong(),
        );
        let word = RichText::new(state.label(texts)).size(22.0).strong();
        let said = if state == CardState::Hidden {
            // A badge, not a word among others: the one state the operator made.
            ui.add(egui::Label::new(
                word.color(Color32::BLACK).background_color(state.color()),
            ))
        } else {
            ui.label(word.color(state.color()))
        };
        said.on_hover_text(state.meaning(texts));
    });
    let who = label_of(texts, slot);
    let line = ui.label(
        RichText::new(format!("{who} · {}", state_name(texts, slot.state)))
            .size(16.0)
            .color(Color32::from_gray(190)),
    );
    if let Some(id) = slot.tracking_id {
        line.on_hover_text(tr!(texts, "slot-tracking-id", id = id.to_string()));
    }
}

/// Who is on the slot, short enough to read out: "P12", or "a new performer" where the bridge
/// gave no number yet, or "no performer". (The sensor's id is in the card's tooltip.)
pub fn label_of(texts: &Texts, slot: &SlotFrame) -> String {
    match (slot.performer, slot.tracking_id) {
        (Some(number), _) => tr!(texts, "performer-short", number = number),
        (None, Some(_)) => tr!(texts, "performer-new"),
        (None, None) => tr!(texts, "performer-none"),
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
    let texts = &view.texts;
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
    let default_model = tr!(texts, "model-default");
    let selected = match &settings.model {
        None => default_model.clone(),
        Some(name) if missing => tr!(texts, "model-missing", name = name.as_str()),
        Some(name) => name.clone(),
    };
    let model_label = tr!(texts, "slot-model");
    // The picker's own label names it for screen readers and tests; the picker takes the rest
    // of the row, measured, so the label never wraps.
    let label_width = ui
        .painter()
        .layout_no_wrap(
            model_label.clone(),
            egui::TextStyle::Body.resolve(ui.style()),
            Color32::WHITE,
        )
        .size()
        .x;
    let width = (ui.available_width() - label_width - 2.0 * ui.spacing().item_spacing.x).max(80.0);
    egui::ComboBox::new(("model", index), model_label)
        .selected_text(selected)
        .width(width)
        .show_ui(ui, |ui| {
            if ui
                .selectable_label(settings.model.is_none(), &default_model)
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
                    ui.add_enabled(
                        false,
                        egui::Button::new(tr!(texts, "model-broken", name = model.name.as_str())),
                    );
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
            (tr!(texts, "slot-hide"), false)
        } else {
            (tr!(texts, "slot-show"), true)
        };
        if ui.button(label).clicked() {
            command(Command::SetVisible {
                slot: index,
                visible,
            });
        }
        let mut skeleton = settings.skeleton;
        if ui
            .toggle_value(&mut skeleton, tr!(texts, "slot-skeleton"))
            .changed()
        {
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
                    Some(number) => tr!(texts, "slot-unpin-performer", number = number),
                    None => tr!(texts, "slot-unpin"),
                };
                let unpin = ui.button(label).on_hover_text(tr!(
                    texts,
                    "slot-pinned-hint",
                    id = id.to_string()
                ));
                if unpin.clicked() {
                    command(Command::Pin {
                        slot: index,
                        tracking_id: None,
                    });
                }
            }
            None => {
                let pin = ui
                    .add_enabled(
                        slot.tracking_id.is_some(),
                        egui::Button::new(tr!(texts, "slot-pin")),
                    )
                    .on_hover_text(tr!(texts, "slot-pin-hint"));
                if pin.clicked() {
                    command(Command::Pin {
                        slot: index,
                        tracking_id: slot.tracking_id,
                    });
                }
            }
        }
        egui::ComboBox::new(("swap", index), tr!(texts, "slot-swap"))
            .selected_text(tr!(texts, "slot-swap-with"))
            .show_ui(ui, |ui| {
                for other in (0..SLOT_COUNT as u8).filter(|&o| o != index) {
                    if ui
                        .selectable_label(false, tr!(texts, "slot-title", number = other + 1))
                        .clicked()
                    {
                        command(Command::Swap { a: index, b: other });
                    }
                }
            });
    });
}

/// The slot state's name for people.
pub fn state_name(texts: &Texts, state: SlotState) -> String {
    match state {
        SlotState::Empty => tr!(texts, "state-empty"),
        SlotState::Entering => tr!(texts, "state-entering"),
        SlotState::Tracked => tr!(texts, "state-tracked"),
        SlotState::Occluded => tr!(texts, "state-occluded"),
        SlotState::Leaving => tr!(texts, "state-leaving"),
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
            assert!(h.query_by_label("P3 · tracked").is_some());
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
        let pins: Vec<_> = h.get_all_by_label("Keep this performer").collect();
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
        assert!(h.query_by_label("P12 · tracked").is_some());
        assert!(h.query_by_label("Let go of P12").is_some());
        assert!(
            h.query_by_label_contains("72057594037927951").is_none(),
            "the long id is shown on the card"
        );
        let mut empty = SlotFrame::empty(3);
        use crate::texts::{Language, Page};
        let texts = Texts::default();
        assert_eq!(label_of(&texts, &empty), "no performer");
        empty.tracking_id = Some(7);
        assert_eq!(label_of(&texts, &empty), "a new performer");
        let estonian = Texts::new(Page::Dashboard, Language::Estonian);
        assert_eq!(label_of(&estonian, &empty), "uus esineja");
    }

    /// Regression (issue 29): a hidden avatar's card stayed green "Tracking", and an occluded
    /// performer whose avatar was still held on stage showed red "Not Tracking".
    #[test]
    fn each_card_says_what_its_slot_shows_on_stage() {
        let mut view = live_view();
        if let Some(frame) = view.latest.as_mut() {
            frame.slots[1].state = SlotState::Occluded;
            frame.slots[1].performer = Some(2);
            frame.slots[3].state = SlotState::Leaving;
            frame.slots[4].state = SlotState::Entering;
        }
        if let Some(show) = view.show.as_mut() {
            // Slot 3's performer is tracked, but the operator hid the avatar.
            show.slots[2].visible = false;
        }
        let h = harness(view, Panel::Slots, egui::vec2(1024.0, 768.0));
        let words: Vec<String> = (0..SLOT_COUNT)
            .map(|index| {
                let title = format!("Slot {}", index + 1);
                let card = h.get_by_label(&title).rect();
                ["Tracking", "Held", "Fading out", "Not Tracking", "Hidden"]
                    .into_iter()
                    .find(|word| {
                        h.query_all_by_label(word).any(|node| {
                            // The word on the same row as the slot's title.
                            (node.rect().center().y - card.center().y).abs() < 6.0
                                && (node.rect().left() - card.left()).abs() < 260.0
                        })
                    })
                    .unwrap_or("?")
                    .to_owned()
            })
            .collect();
        assert_eq!(
            words,
            [
                "Tracking",
                "Held",
                "Hidden",
                "Fading out",
                "Tracking",
                "Not Tracking"
            ]
        );
        assert!(h.query_by_label("P2 · hidden from the sensor").is_some());
        assert!(
            h.query_by_label("P3 · tracked").is_some(),
            "a hidden slot still says who is on it"
        );
    }

    #[test]
    fn the_slot_colour_is_the_stage_avatars_encoded_for_the_screen() {
        // The mannequin's linear colours through the sRGB curve, computed here, not by egui.
        let encode = |linear: f32| {
            let srgb = if linear <= 0.003_130_8 {
                12.92 * linear
            } else {
                1.055 * linear.powf(1.0 / 2.4) - 0.055
            };
            (srgb * 255.0).round() as i32
        };
        for index in 0..SLOT_COUNT as u8 {
            let [r, g, b] = shared::avatar::mannequin::SLOT_COLORS[usize::from(index)];
            let shown = slot_color(index);
            for (want, got) in [
                (encode(r), shown.r()),
                (encode(g), shown.g()),
                (encode(b), shown.b()),
            ] {
                assert!(
                    (want - i32::from(got)).abs() <= 1,
                    "slot {index}: {want} against {got}"
                );
            }
        }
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
