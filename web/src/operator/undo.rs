//! Undo and Redo beside the blackout on every tab, saying what they take back, and the show's
//! history: every kept version with what changed and how long ago, any of them one tap away.

use egui::{Color32, RichText};
use shared::history::{Change, History, Version};
use shared::show::Command;
use shared::source::SourceChoice;

use super::{Action, NOT_TRACKING_RED, OperatorView};
use crate::texts::{Texts, tr};

/// The size of the top bar's Undo, Redo and History buttons (finger-sized).
const BUTTON: egui::Vec2 = egui::vec2(84.0, 44.0);

/// Undo, Redo and History, for the top bar.
pub fn undo_ui(ui: &mut egui::Ui, view: &OperatorView, actions: &mut Vec<Action>) {
    let Some(show) = &view.show else {
        return;
    };
    let can = view.can_control();
    let texts = &view.texts;
    let history = &show.history;
    // What Undo takes back is the change that made the version the show is at.
    let undoes = history
        .undo_target()
        .and(history.current())
        .map(|v| change_words(texts, v));
    let redoes = history.redo_target().map(|v| change_words(texts, v));
    let undo = ui.add_enabled(
        can && undoes.is_some(),
        egui::Button::new(RichText::new(tr!(texts, "undo")).strong()).min_size(BUTTON),
    );
    if undo.clicked() {
        actions.push(Action::Command(Command::Undo));
    }
    // On a tablet it says what it takes back (on a phone, the History does).
    if let Some(what) = undoes
        && ui.ctx().content_rect().width() >= 1000.0
    {
        let what = shortened(&what, 28);
        ui.label(RichText::new(tr!(texts, "undo-takes-back", what = what)).small());
    }
    let redo = ui.add_enabled(
        can && redoes.is_some(),
        egui::Button::new(tr!(texts, "redo")).min_size(BUTTON),
    );
    if redo.clicked() {
        actions.push(Action::Command(Command::Redo));
    }
    if !history.versions.is_empty() {
        let menu = egui::Button::new(tr!(texts, "history")).min_size(BUTTON);
        egui::containers::menu::MenuButton::from_button(menu).ui(ui, |ui| {
            history_list_ui(ui, texts, history, view.now_unix_micros, can, actions);
        });
    }
    if let Some(problem) = &history.problem {
        ui.label(RichText::new(problem).color(NOT_TRACKING_RED));
    }
}

/// The kept versions, newest first: when, what changed, and a button to go there.
fn history_list_ui(
    ui: &mut egui::Ui,
    texts: &Texts,
    history: &History,
    now_unix_micros: u64,
    can: bool,
    actions: &mut Vec<Action>,
) {
    ui.set_min_width(380.0);
    ui.label(RichText::new(tr!(texts, "history-title")).strong());
    egui::ScrollArea::vertical()
        .max_height(420.0)
        .show(ui, |ui| {
            for (index, version) in history.versions.iter().enumerate().rev() {
                ui.horizontal(|ui| {
                    ui.set_min_height(BUTTON.y);
                    let age = age_words(texts, now_unix_micros.saturating_sub(version.unix_micros));
                    let what = change_words(texts, version);
                    let what = what.as_str();
                    if index == history.position {
                        ui.label(
                            RichText::new(tr!(texts, "history-now", age = age, what = what))
                                .strong()
                                .color(Color32::WHITE),
                        );
                    } else {
                        let text = if index < history.position {
                            tr!(texts, "history-back-here")
                        } else {
                            tr!(texts, "history-forward-here")
                        };
                        let button = egui::Button::new(text).min_size(egui::vec2(150.0, 44.0));
                        if ui.add_enabled(can, button).clicked() {
                            actions.push(Action::Command(Command::Restore {
                                version: version.id,
                            }));
                            ui.close();
                        }
                        ui.label(format!("{age} · {what}"));
                    }
                });
            }
        });
}

/// What made `version`, in the dashboard's language (a version kept before the bridge said it
/// as a [`Change`] keeps its English words).
pub fn change_words(texts: &Texts, version: &Version) -> String {
    let Some(change) = &version.change else {
        return version.what.clone();
    };
    match change {
        Change::First => tr!(texts, "change-first"),
        Change::SlotModel { slot, model } => match model {
            Some(model) => tr!(
                texts,
                "change-slot-model",
                slot = *slot,
                model = model.as_str()
            ),
            None => tr!(texts, "change-slot-default-model", slot = *slot),
        },
        Change::SlotShown { slot, shown: true } => tr!(texts, "change-slot-shown", slot = *slot),
        Change::SlotShown { slot, shown: false } => {
            tr!(texts, "change-slot-hidden", slot = *slot)
        }
        Change::SlotSkeleton { slot, on: true } => {
            tr!(texts, "change-slot-skeleton-on", slot = *slot)
        }
        Change::SlotSkeleton { slot, on: false } => {
            tr!(texts, "change-slot-skeleton-off", slot = *slot)
        }
        Change::SlotLook(slot) => tr!(texts, "change-slot-look", slot = *slot),
        Change::Filter => tr!(texts, "change-filter"),
        Change::Track => tr!(texts, "change-track"),
        Change::Calibration => tr!(texts, "change-calibration"),
        Change::Source(choice) => tr!(texts, "change-source", source = source_words(texts, choice)),
        Change::Vmc => tr!(texts, "change-vmc"),
        Change::OscOut => tr!(texts, "change-osc-out"),
        Change::OscIn => tr!(texts, "change-osc-in"),
        Change::Output(name) => tr!(texts, "change-output", name = name.as_str()),
        Change::OutputRemoved(name) => tr!(texts, "change-output-removed", name = name.as_str()),
        Change::CueStored(number) => tr!(texts, "change-cue-stored", number = *number),
        Change::CueDeleted(number) => tr!(texts, "change-cue-deleted", number = *number),
        Change::KeepNodeStreams(true) => tr!(texts, "change-keep-streams-on"),
        Change::KeepNodeStreams(false) => tr!(texts, "change-keep-streams-off"),
        Change::CamerasMeasured => tr!(texts, "change-cameras-measured"),
        Change::NodesWalked => tr!(texts, "change-nodes-walked"),
        Change::OnStage(Some(number)) => tr!(texts, "change-on-stage", number = *number),
        Change::OnStage(None) => tr!(texts, "change-as-on-stage"),
    }
}

/// A source by the name its button has.
fn source_words(texts: &Texts, choice: &SourceChoice) -> String {
    match choice {
        SourceChoice::Demo { .. } => tr!(texts, "source-demo"),
        SourceChoice::CalmDemo => tr!(texts, "source-calm-demo"),
        SourceChoice::Take { file, .. } => file.clone(),
        SourceChoice::Cameras { .. } => tr!(texts, "cameras-source"),
        SourceChoice::Nodes => tr!(texts, "nodes-choice"),
        // Product names and paths, as the bridge says them.
        other => other.label(),
    }
}

/// `text`, cut to `chars` characters with an ellipsis.
pub fn shortened(text: &str, chars: usize) -> String {
    match text.char_indices().nth(chars) {
        Some((cut, _)) => format!("{}…", &text[..cut]),
        None => text.to_owned(),
    }
}

/// How long ago, in words: "just now", "40 s ago", "12 min ago", "3 h ago", "2 days ago".
pub fn age_words(texts: &Texts, micros: u64) -> String {
    let s = micros / 1_000_000;
    match s {
        0..10 => tr!(texts, "age-now"),
        10..60 => tr!(texts, "age-seconds", count = s),
        60..3_600 => tr!(texts, "age-minutes", count = s / 60),
        3_600..86_400 => tr!(texts, "age-hours", count = s / 3_600),
        _ => tr!(texts, "age-days", count = s / 86_400),
    }
}

#[cfg(test)]
mod tests {
    use egui_kittest::kittest::Queryable as _;
    use shared::history::Version;

    use super::super::Panel;
    use super::super::test_support::{harness, live_view};
    use super::*;

    fn with_history(position: usize) -> OperatorView {
        let mut view = live_view();
        view.now_unix_micros = 1_000_000_000;
        if let Some(show) = view.show.as_mut() {
            for (id, change) in [
                (1, Change::First),
                (
                    2,
                    Change::SlotModel {
                        slot: 3,
                        model: Some("robot.glb".to_owned()),
                    },
                ),
                (3, Change::CueDeleted(1)),
            ] {
                let at = 1_000_000_000 - (4 - id) * 60_000_000;
                show.history.record(Version::of(id, at, change));
            }
            show.history.position = position;
        }
        view
    }

    /// The history says each change in the dashboard's language; a version kept before the
    /// bridge said changes as such keeps its English words.
    #[test]
    fn changes_are_said_in_the_dashboards_language() {
        use crate::texts::{Language, Page};
        let estonian = Texts::new(Page::Dashboard, Language::Estonian);
        let deleted = Version::of(3, 0, Change::CueDeleted(1));
        assert_eq!(change_words(&estonian, &deleted), "märk 1 kustutatud");
        assert_eq!(change_words(&Texts::default(), &deleted), "cue 1 deleted");
        let source = Version::of(4, 0, Change::Source(SourceChoice::CalmDemo));
        assert_eq!(change_words(&estonian, &source), "allikas: Rahulik näidis");
        let old = Version {
            change: None,
            ..deleted
        };
        assert_eq!(change_words(&estonian, &old), "cue 1 deleted");
    }

    #[test]
    fn undo_says_what_it_takes_back_and_redo_follows_an_undo() {
        let mut h = harness(with_history(2), Panel::Cues, egui::vec2(1024.0, 768.0));
        assert!(h.query_by_label("takes back: cue 1 deleted").is_some());
        h.get_by_label("Undo").click();
        h.run();
        h.get_by_label("Redo").click(); // nothing to redo: disabled
        h.run();
        assert_eq!(h.state().actions, [Action::Command(Command::Undo)]);

        // On a phone the History says it: the top bar has no room.
        let mut h = harness(with_history(1), Panel::Slots, egui::vec2(390.0, 844.0));
        assert!(h.query_by_label_contains("takes back").is_none());
        h.get_by_label("Redo").click();
        h.run();
        assert_eq!(h.state().actions, [Action::Command(Command::Redo)]);

        // At the first version there is nothing to undo.
        let mut h = harness(with_history(0), Panel::Slots, egui::vec2(1024.0, 768.0));
        h.get_by_label("Undo").click();
        h.run();
        assert!(h.state().actions.is_empty());
        assert!(h.query_by_label_contains("takes back").is_none());
    }

    #[test]
    fn the_history_lists_every_version_and_goes_to_any() {
        let mut h = harness(with_history(2), Panel::Slots, egui::vec2(1024.0, 768.0));
        h.get_by_label("History").click();
        h.run();
        assert!(
            h.query_by_label("1 min ago · cue 1 deleted (now)")
                .is_some()
        );
        assert!(
            h.query_by_label("3 min ago · the show before the first change")
                .is_some()
        );
        assert_eq!(h.query_all_by_label("Go back here").count(), 2);
        h.get_all_by_label("Go back here").last().unwrap().click();
        h.run();
        assert_eq!(
            h.state().actions,
            [Action::Command(Command::Restore { version: 1 })]
        );
    }

    #[test]
    fn a_change_that_could_not_be_kept_is_said_and_a_viewer_cannot_undo() {
        let mut view = with_history(2);
        if let Some(show) = view.show.as_mut() {
            show.history.problem = Some("the last change cannot be undone: disk full".to_owned());
        }
        view.access = Some(shared::protocol::Access::Watch);
        let mut h = harness(view, Panel::Slots, egui::vec2(1024.0, 768.0));
        assert!(h.query_by_label_contains("disk full").is_some());
        h.get_by_label("Undo").click();
        h.run();
        assert!(h.state().actions.is_empty());
    }

    #[test]
    fn ages_are_in_words() {
        assert_eq!(age_words(&Texts::default(), 3_000_000), "just now");
        assert_eq!(age_words(&Texts::default(), 45_000_000), "45 s ago");
        assert_eq!(age_words(&Texts::default(), 12 * 60_000_000), "12 min ago");
        assert_eq!(age_words(&Texts::default(), 3 * 3_600_000_000), "3 h ago");
        assert_eq!(
            age_words(&Texts::default(), 2 * 86_400_000_000),
            "2 days ago"
        );
    }
}
