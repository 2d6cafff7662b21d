//! Feedback where the finger is: the answer to the last action as a toast floating near the
//! last touch (never moving the layout), gone by itself after a few seconds, in plain words
//! with the bridge's own detail behind a "Details" tap.
//!
//! [`plain_words`] turns a refusal into words for the operator (pure, tested);
//! [`toast_ui`] draws.

use egui::{Color32, RichText};

use shared::said::Said;

use super::{NOT_TRACKING_RED, Notice, OperatorView, TRACKING_GREEN};
use crate::texts::{Texts, tr};

/// How long a confirmation stays, seconds.
pub const DONE_S: f64 = 4.0;
/// How long a refusal stays, seconds (long enough to read, and to tap "Details").
pub const ERROR_S: f64 = 10.0;

/// What a refusal says to the operator, and the detail behind it (the bridge's own words).
pub fn plain_words(texts: &Texts, raw: &str) -> (String, Option<String>) {
    // not words: the bridge's own sentences (English), recognised to be said plainly.
    if let Some((name, reason)) = raw.split_once(" was refused: ") {
        let ext = name.rsplit_once('.').map(|(_, e)| e.to_ascii_lowercase());
        let what = match ext.as_deref() {
            // not words: file extensions.
            Some("glb" | "gltf" | "vrm") => tr!(texts, "refused-not-a-model", name = name),
            // not words: file extensions.
            Some("take" | "json" | "csv" | "skeleton") => {
                tr!(texts, "refused-not-a-recording", name = name)
            }
            _ => tr!(texts, "refused-not-for-library", name = name),
        };
        return (what, Some(reason.to_owned()));
    }
    // not words: the bridge's own sentences (English), recognised to be said plainly.
    if raw.contains("larger than") || (raw.contains("at most") && raw.contains("bytes")) {
        return (tr!(texts, "refused-too-large"), Some(raw.to_owned()));
    }
    (raw.to_owned(), None)
}

/// The toast for `view.notice`, if it is still due, inside `within` (the panel between the bars
/// that stay in view: the top bar, the status bar, the tabs), so it never hides the status or
/// a tab. After a tap in those bars it stands at the panel's foot, clear of the panel's top
/// (where GO is).
pub fn toast_ui(ui: &egui::Ui, view: &OperatorView, within: egui::Rect) {
    let Some(notice) = &view.notice else {
        return;
    };
    let ctx = ui.ctx().clone();
    let id = egui::Id::unique("toast").with(notice.at_unix_micros);
    let age_s = view.now_unix_micros.saturating_sub(notice.at_unix_micros) as f64 / 1e6;
    let due_s = if notice.error { ERROR_S } else { DONE_S };
    let dismissed = ctx.data(|d| d.get_temp::<bool>(id.with("dismissed")).unwrap_or(false));
    if dismissed || age_s > due_s {
        return;
    }
    // Where the finger last was when this notice came, kept while it shows.
    let screen = ctx.content_rect();
    let finger = ctx
        .input(|i| i.pointer.latest_pos())
        .unwrap_or(egui::pos2(screen.center().x, screen.bottom() - 120.0));
    let anchor = ctx.data_mut(|d| *d.get_temp_mut_or_insert_with(id.with("at"), || finger));
    let width = (screen.width() - 32.0).min(460.0);
    let x = (anchor.x - width / 2.0).clamp(screen.left() + 16.0, screen.right() - 16.0 - width);
    // Above the finger, so the hand does not hide it; below it near the top.
    let (y, pivot) = if !within.y_range().contains(anchor.y) {
        (within.bottom() - 16.0, egui::Align2::LEFT_BOTTOM)
    } else if anchor.y > within.top() + 200.0 {
        (anchor.y - 150.0, egui::Align2::LEFT_TOP)
    } else {
        (anchor.y + 60.0, egui::Align2::LEFT_TOP)
    };
    let (text, detail) = notice_words(&view.texts, notice);
    let color = if notice.error {
        NOT_TRACKING_RED
    } else {
        TRACKING_GREEN
    };
    egui::Area::new(id)
        .order(egui::Order::Foreground)
        .pivot(pivot)
        .fixed_pos(egui::pos2(x, y.max(within.top() + 8.0)))
        .show(&ctx, |ui| {
            egui::Frame::popup(ui.style())
                .fill(Color32::from_gray(28))
                .stroke(egui::Stroke::new(2.0, color))
                .show(ui, |ui| {
                    ui.set_width(width - 16.0);
                    ui.label(RichText::new(text).size(18.0).color(Color32::WHITE));
                    ui.horizontal(|ui| {
                        if let Some(detail) = &detail {
                            let open_id = id.with("details");
                            let mut open = ui.data(|d| d.get_temp(open_id).unwrap_or(false));
                            if ui
                                .toggle_value(&mut open, tr!(view.texts, "details"))
                                .changed()
                            {
                                ui.data_mut(|d| d.insert_temp(open_id, open));
                            }
                            if open {
                                ui.label(RichText::new(detail).small());
                            }
                        }
                        if ui.button(tr!(view.texts, "ok")).clicked() {
                            ui.data_mut(|d| d.insert_temp(id.with("dismissed"), true));
                        }
                    });
                });
        });
    ui.ctx()
        .request_repaint_after(std::time::Duration::from_millis(500));
}

/// A notice that came now.
pub fn notice(text: String, error: bool, now_unix_micros: u64) -> Notice {
    Notice {
        text,
        said: None,
        error,
        at_unix_micros: now_unix_micros,
    }
}

/// A refusal of the bridge's that came now: its English and, from a bridge that says it, its
/// sentence.
pub fn refusal(text: String, said: Option<Said>, now_unix_micros: u64) -> Notice {
    Notice {
        text,
        said,
        error: true,
        at_unix_micros: now_unix_micros,
    }
}

/// What a notice says in the dashboard's language, and the detail behind "Details": the
/// bridge's sentence said in it (its English behind, where that reads otherwise), or a
/// refusal's plain words.
pub fn notice_words(texts: &Texts, notice: &Notice) -> (String, Option<String>) {
    if let Some(said) = &notice.said {
        let words = texts.said(said);
        let detail = (words != notice.text).then(|| notice.text.clone());
        return (words, detail);
    }
    if notice.error {
        plain_words(texts, &notice.text)
    } else {
        (notice.text.clone(), None)
    }
}

#[cfg(test)]
mod tests {
    use egui_kittest::kittest::Queryable as _;

    use super::super::Panel;
    use super::super::test_support::{harness, live_view};
    use super::*;

    #[test]
    fn refusals_are_in_plain_words_with_the_detail_behind() {
        let (text, detail) = plain_words(
            &Texts::default(),
            "4.glb was refused: invalid type: integer `4`, expected struct Root",
        );
        assert_eq!(
            text,
            "4.glb is not a 3D model or scene the bridge can use (glTF, GLB or VRM)."
        );
        assert_eq!(
            detail.as_deref(),
            Some("invalid type: integer `4`, expected struct Root")
        );
        let (text, _) = plain_words(
            &Texts::default(),
            "notes.csv was refused: line 1: 3 values, not 101",
        );
        assert!(text.starts_with("notes.csv is not a recording"), "{text}");
        let (text, detail) = plain_words(
            &Texts::default(),
            "upload refused: the file is larger than 67108864 bytes",
        );
        assert_eq!(text, "The file is too large for this library.");
        assert!(detail.is_some());
        // The bridge's sentences are plain already.
        let said = "there is no slot 9: slots are 1 to 6";
        assert_eq!(
            plain_words(&Texts::default(), said),
            (said.to_owned(), None)
        );
    }

    #[test]
    fn a_refusal_of_the_bridges_is_said_in_the_dashboards_language_with_its_english_behind() {
        let size = egui::vec2(1024.0, 768.0);
        let mut view = live_view();
        view.texts = Texts::new(
            crate::texts::Page::Dashboard,
            crate::texts::Language::Estonian,
        );
        view.now_unix_micros = 50_000_000;
        let said = shared::said!("bridge-nothing-to-undo");
        view.notice = Some(refusal(said.to_string(), Some(said), 49_000_000));
        let mut h = harness(view, Panel::Slots, size);
        assert!(h.query_by_label("pole midagi tagasi võtta").is_some());
        assert!(h.query_by_label("there is nothing to undo").is_none());
        h.get_by_label("Üksikasjad").click();
        h.run();
        assert!(h.query_by_label("there is nothing to undo").is_some());
        // In English the sentence is its English, with nothing behind it.
        let said = shared::said!("bridge-no-cue", number = 9_usize, count = 5_usize);
        let notice = refusal(said.to_string(), Some(said), 0);
        assert_eq!(
            notice_words(&Texts::default(), &notice),
            ("there is no cue 9: cues are 1 to 5".to_owned(), None)
        );
    }

    /// A refusal of a tap in the top bar floats below the bars that stay in view: the status
    /// and the tabs stay readable and tappable while it shows.
    #[test]
    fn a_toast_after_a_tap_up_top_keeps_the_status_and_the_tabs_clear() {
        let mut view = live_view();
        view.now_unix_micros = 50_000_000;
        let mut h = egui_kittest::Harness::builder()
            .with_size(egui::vec2(1024.0, 768.0))
            .with_context_setup(|ctx| ctx.set_fonts(super::super::fonts::definitions()))
            .build_ui_state(
                |ui, view: &mut OperatorView| {
                    let mut panel = Panel::Slots;
                    super::super::dashboard_ui(ui, view, &mut panel);
                },
                view,
            );
        h.run();
        let undo = h.get_by_label("Undo").rect().center();
        let tab = h.get_by_label("Cues").rect();
        h.input_mut().events.push(egui::Event::PointerMoved(undo));
        h.run();
        let said = shared::said!("bridge-nothing-to-undo");
        h.state_mut().notice = Some(refusal(said.to_string(), Some(said), 49_000_000));
        h.run();
        let toast = h.get_by_label("there is nothing to undo").rect();
        assert!(
            toast.top() > tab.bottom(),
            "the toast at {toast:?} covers the tabs at {tab:?}"
        );
        assert!(
            toast.top() > 600.0,
            "the toast at {toast:?} is not at the panel's foot"
        );
    }

    fn rects(
        h: &egui_kittest::Harness<'_, super::super::test_support::Dashboard>,
    ) -> Vec<egui::Rect> {
        ["Blackout", "Undo", "Slots", "Cues", "Hide avatar"]
            .iter()
            .filter_map(|l| h.get_all_by_label(l).next().map(|n| n.rect()))
            .collect()
    }

    #[test]
    fn a_toast_floats_moves_no_control_and_goes_by_itself() {
        let size = egui::vec2(1024.0, 768.0);
        let quiet = harness(live_view(), Panel::Slots, size);
        let mut view = live_view();
        view.now_unix_micros = 50_000_000;
        view.notice = Some(notice(
            "4.glb was refused: invalid type: integer `4`".to_owned(),
            true,
            49_000_000,
        ));
        let mut h = harness(view.clone(), Panel::Slots, size);
        assert!(h.query_by_label_contains("is not a 3D model").is_some());
        assert_eq!(rects(&h), rects(&quiet), "the toast moved a control");
        assert!(h.query_by_label("invalid type: integer `4`").is_none());
        h.get_by_label("Details").click();
        h.run();
        assert!(h.query_by_label("invalid type: integer `4`").is_some());
        h.get_by_label("OK").click();
        h.run();
        assert!(h.query_by_label_contains("is not a 3D model").is_none());

        // Gone by itself: a confirmation after 4 s, a refusal after 10 s.
        view.now_unix_micros = 49_000_000 + 11_000_000;
        let h = harness(view.clone(), Panel::Slots, size);
        assert!(h.query_by_label_contains("is not a 3D model").is_none());
        view.notice = Some(notice(
            "robot.glb is in the library".to_owned(),
            false,
            57_000_000,
        ));
        let h = harness(view, Panel::Slots, size);
        assert!(h.query_by_label("robot.glb is in the library").is_some());
    }
}
