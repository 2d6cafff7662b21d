//! The cue list, where the show is run: GO (the next cue), back, every cue with its own GO and
//! its held Replace (the look on stage, keeping the cue's name and fade) and Delete, and storing
//! the look on stage as a new cue.

use egui::{Color32, RichText, TextEdit};
use shared::cue::{CueTarget, MAX_CUE_NAME_LEN, validate_cue_name};
use shared::show::{Command, ShowState};

use super::hold::hold_button;
use super::{Action, OperatorView, TRACKING_GREEN};
use crate::texts::{Texts, tr};

/// The fades a stored cue can have, seconds.
const FADES_S: [f32; 5] = [0.0, 1.0, 3.0, 5.0, 10.0];

/// What the panel remembers between refreshes: the name and fade for the next store.
#[derive(Clone, Debug, PartialEq)]
struct Draft {
    name: String,
    fade_s: f32,
}

impl Default for Draft {
    fn default() -> Self {
        Self {
            name: String::new(),
            fade_s: 3.0,
        }
    }
}

/// The cue list panel.
pub fn cues_ui(ui: &mut egui::Ui, view: &OperatorView, actions: &mut Vec<Action>) {
    let show = view.show.clone().unwrap_or_default();
    let id = ui.make_persistent_id("cue draft");
    let mut draft: Draft = ui.data_mut(|d| d.get_temp(id)).unwrap_or_default();
    let cues = &show.cues;
    let texts = &view.texts;
    ui.add_enabled_ui(view.can_control(), |ui| {
        go_ui(ui, texts, &show, actions);
        ui.separator();
        if cues.cues.is_empty() {
            ui.label(tr!(texts, "cues-none"));
        }
        for (index, cue) in cues.cues.iter().enumerate() {
            ui.horizontal_wrapped(|ui| {
                let running = cues.current == u16::try_from(index).ok();
                let fade_s = texts.decimal(f64::from(cue.fade_s), 0);
                let text = tr!(
                    texts,
                    "cue-row",
                    number = index + 1,
                    name = cue.name.as_str(),
                    fade_s = fade_s
                );
                let text = if running {
                    RichText::new(tr!(texts, "cue-row-on-stage", row = text))
                        .color(TRACKING_GREEN)
                        .strong()
                } else {
                    RichText::new(text)
                };
                ui.label(text);
                if ui
                    .button(tr!(texts, "cue-go", number = index + 1))
                    .clicked()
                {
                    actions.push(go(CueTarget::Number(cue_number(index))));
                }
                // Both lose a cue the show may need: held, never a tap; setup, so locked in
                // show mode.
                let number = cue_number(index);
                let can = view.can_set_up();
                if hold_button(
                    ui,
                    texts,
                    can,
                    &tr!(texts, "cue-hold-to-replace", number = number),
                ) {
                    actions.push(Action::Command(Command::StoreCue {
                        number,
                        cue: Box::new(show.cue_of_now(&cue.name, cue.fade_s)),
                    }));
                }
                if hold_button(
                    ui,
                    texts,
                    can,
                    &tr!(texts, "cue-hold-to-delete", number = number),
                ) {
                    actions.push(Action::Command(Command::DeleteCue { number }));
                }
            });
        }
        ui.separator();
        ui.add_enabled_ui(view.can_set_up(), |ui| {
            super::locked_note_ui(ui, view);
            store_ui(ui, texts, &show, &mut draft, actions);
        });
    });
    ui.data_mut(|d| d.insert_temp(id, draft));
}

/// The big GO and the back button.
fn go_ui(ui: &mut egui::Ui, texts: &Texts, show: &ShowState, actions: &mut Vec<Action>) {
    let cues = &show.cues;
    let now = cues
        .current
        .and_then(|i| cues.cues.get(usize::from(i)).map(|cue| (i, cue)))
        .map_or_else(
            || tr!(texts, "cues-nothing-run"),
            |(i, cue)| {
                tr!(
                    texts,
                    "cues-on-stage",
                    number = i + 1,
                    name = cue.name.as_str()
                )
            },
        );
    ui.label(RichText::new(now).size(20.0).strong());
    ui.horizontal_wrapped(|ui| {
        let next = cues.find(&CueTarget::Next).ok();
        let label = match next {
            Some(i) => tr!(
                texts,
                "cues-go-next",
                number = i + 1,
                name = cues.cues[i].name.as_str()
            ),
            None if cues.cues.is_empty() => tr!(texts, "cues-go"),
            None => tr!(texts, "cues-go-end"),
        };
        let go_button = egui::Button::new(RichText::new(label).size(26.0).strong())
            .fill(Color32::from_rgb(30, 110, 50))
            .min_size(egui::vec2(220.0, 64.0));
        if ui.add_enabled(next.is_some(), go_button).clicked() {
            actions.push(go(CueTarget::Next));
        }
        let back = cues.find(&CueTarget::Previous).is_ok();
        if ui
            .add_enabled(
                back,
                egui::Button::new(tr!(texts, "cues-back")).min_size(egui::vec2(100.0, 64.0)),
            )
            .clicked()
        {
            actions.push(go(CueTarget::Previous));
        }
    });
}

/// Name, fade, and store as new / replace / delete.
fn store_ui(
    ui: &mut egui::Ui,
    texts: &Texts,
    show: &ShowState,
    draft: &mut Draft,
    actions: &mut Vec<Action>,
) {
    let count = show.cues.cues.len();
    ui.label(
        RichText::new(tr!(texts, "cues-store-title"))
            .size(20.0)
            .strong(),
    );
    let default_name = tr!(texts, "cue-default-name", number = count + 1);
    ui.horizontal_wrapped(|ui| {
        ui.label(tr!(texts, "cues-name"));
        ui.add(
            TextEdit::singleline(&mut draft.name)
                .hint_text(&default_name)
                .char_limit(MAX_CUE_NAME_LEN)
                .min_size(egui::vec2(240.0, 44.0))
                .font(egui::TextStyle::Body),
        );
    });
    ui.horizontal_wrapped(|ui| {
        ui.label(tr!(texts, "cues-fade"));
        for fade_s in FADES_S {
            let label = tr!(
                texts,
                "seconds",
                value = texts.decimal(f64::from(fade_s), 0)
            );
            ui.selectable_value(&mut draft.fade_s, fade_s, label);
        }
    });
    let name = if draft.name.trim().is_empty() {
        default_name
    } else {
        draft.name.trim().to_owned()
    };
    let name_ok = validate_cue_name(&name);
    if name_ok.is_err() {
        let why = tr!(texts, "cues-name-invalid", max = MAX_CUE_NAME_LEN);
        ui.label(RichText::new(why).color(Color32::YELLOW));
    }
    ui.horizontal_wrapped(|ui| {
        let store = |number: usize| {
            Action::Command(Command::StoreCue {
                number: cue_number(number - 1),
                cue: Box::new(show.cue_of_now(&name, draft.fade_s)),
            })
        };
        if ui
            .add_enabled(
                name_ok.is_ok(),
                egui::Button::new(tr!(texts, "cues-store-as", number = count + 1)),
            )
            .clicked()
        {
            actions.push(store(count + 1));
            draft.name.clear();
        }
    });
}

fn go(target: CueTarget) -> Action {
    Action::Command(Command::Go(target))
}

/// The number of the cue at `index` (cues count from 1).
fn cue_number(index: usize) -> u16 {
    u16::try_from(index + 1).unwrap_or(u16::MAX)
}

#[cfg(test)]
mod tests {
    use egui_kittest::kittest::Queryable as _;

    use super::super::Panel;
    use super::super::test_support::{harness, hold, live_view};
    use super::*;

    fn view_with_cues(names: &[&str], current: Option<u16>) -> OperatorView {
        let mut view = live_view();
        if let Some(show) = view.show.as_mut() {
            for name in names {
                let cue = show.cue_of_now(name, 2.0);
                show.cues.cues.push(cue);
            }
            show.cues.current = current;
        }
        view
    }

    #[test]
    fn go_runs_the_next_cue_and_back_the_one_before() {
        let view = view_with_cues(&["Open", "Forest", "Storm"], Some(1));
        let mut h = harness(view, Panel::Cues, egui::vec2(1024.0, 768.0));
        assert!(h.query_by_label_contains("On stage: 2 Forest").is_some());
        h.get_by_label("GO: 3 Storm").click();
        h.run();
        h.get_by_label("Back").click();
        h.run();
        h.get_by_label("GO 1").click();
        h.run();
        assert_eq!(
            h.state().actions,
            [
                go(CueTarget::Next),
                go(CueTarget::Previous),
                go(CueTarget::Number(1))
            ]
        );
        // At the first cue there is no going back.
        let view = view_with_cues(&["Open", "Forest"], Some(0));
        let mut h = harness(view, Panel::Cues, egui::vec2(1024.0, 768.0));
        h.get_by_label("Back").click();
        h.run();
        assert!(h.state().actions.is_empty());
    }

    #[test]
    fn the_look_on_stage_is_stored_as_a_new_cue_or_over_one_keeping_its_name() {
        let view = view_with_cues(&["Open"], None);
        let show = view.show.clone().unwrap_or_default();
        let mut h = harness(view, Panel::Cues, egui::vec2(1024.0, 768.0));
        // Nothing has run: GO runs cue 1, and there is no going back.
        assert!(h.query_by_label_contains("GO: 1 Open").is_some());
        h.get_by_label("Store as cue 2").click();
        h.run();
        h.get_by_label("5 s").click();
        h.run();
        // A tap on either does nothing; held, each acts.
        h.get_by_label("Hold to replace cue 1").click();
        h.run();
        h.get_by_label("Hold to delete cue 1").click();
        h.run();
        assert_eq!(h.state().actions.len(), 1, "taps replaced or deleted a cue");
        for label in ["Hold to replace cue 1", "Hold to delete cue 1"] {
            hold(&mut h, label);
        }
        let actions = &h.state().actions;
        assert_eq!(actions.len(), 3, "{actions:?}");
        assert_eq!(
            actions[0],
            Action::Command(Command::StoreCue {
                number: 2,
                cue: Box::new(show.cue_of_now("Cue 2", 3.0)),
            })
        );
        // Replaced with the look on stage; its name and fade are its own.
        assert_eq!(
            actions[1],
            Action::Command(Command::StoreCue {
                number: 1,
                cue: Box::new(show.cue_of_now("Open", 2.0)),
            })
        );
        assert_eq!(
            actions[2],
            Action::Command(Command::DeleteCue { number: 1 })
        );
    }

    #[test]
    fn without_cues_go_does_nothing_and_says_how_to_start() {
        let mut h = harness(live_view(), Panel::Cues, egui::vec2(768.0, 1024.0));
        assert!(h.query_by_label_contains("No cues yet").is_some());
        h.get_by_label("GO").click();
        h.run();
        assert!(h.state().actions.is_empty());
    }
}
