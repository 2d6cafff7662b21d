//! The libraries by name: each model, take and set with its size and where it is used, renamed
//! or deleted from here (a held delete; both refused while anything uses the file, which the
//! bridge checks too). A deleted file is kept in the bridge's `deleted/` folder.

use egui::RichText;
use shared::library_files::{FileUse, LibraryName};
use shared::show::{Command, ShowState};

use super::{Action, TRACKING_GREEN};
use crate::texts::{Texts, tr};

/// A rename being typed: which file, and the name so far.
#[derive(Clone, Debug, Default, PartialEq)]
struct Renaming {
    file: Option<(LibraryName, String)>,
    to: String,
}

/// The three libraries, each a section that opens.
pub fn library_ui(ui: &mut egui::Ui, texts: &Texts, show: &ShowState, actions: &mut Vec<Action>) {
    let id = ui.make_persistent_id("renaming");
    let mut renaming: Renaming = ui.data_mut(|d| d.get_temp(id)).unwrap_or_default();
    for library in LibraryName::ALL {
        let files = show.library_files(library);
        let (title, none) = match library {
            LibraryName::Models => (
                tr!(texts, "library-models"),
                tr!(texts, "library-no-models"),
            ),
            LibraryName::Takes => (tr!(texts, "library-takes"), tr!(texts, "library-no-takes")),
            LibraryName::Sets => (tr!(texts, "library-sets"), tr!(texts, "library-no-sets")),
        };
        egui::CollapsingHeader::new(
            RichText::new(tr!(
                texts,
                "library-title",
                title = title,
                count = files.len()
            ))
            .size(20.0)
            .strong(),
        )
        .id_salt(("library", library.folder()))
        .show(ui, |ui| {
            if files.is_empty() {
                ui.label(none);
            }
            for (name, size_bytes) in files {
                file_row_ui(
                    ui,
                    texts,
                    show,
                    library,
                    name,
                    size_bytes,
                    &mut renaming,
                    actions,
                );
            }
        });
    }
    ui.data_mut(|d| d.insert_temp(id, renaming));
}

/// One file: its name, size and uses; Rename, and a held Delete.
#[expect(
    clippy::too_many_arguments,
    reason = "one row's state, passed down as it is"
)]
fn file_row_ui(
    ui: &mut egui::Ui,
    texts: &Texts,
    show: &ShowState,
    library: LibraryName,
    name: &str,
    size_bytes: u64,
    renaming: &mut Renaming,
    actions: &mut Vec<Action>,
) {
    let uses = show.uses_of(library, name);
    ui.horizontal_wrapped(|ui| {
        ui.label(RichText::new(name).strong());
        ui.label(format!("{} MB", texts.decimal(size_bytes as f64 / 1e6, 1)));
        if uses.is_empty() {
            ui.label(tr!(texts, "library-not-used"));
        } else {
            let uses = uses_words(texts, &uses);
            ui.label(
                RichText::new(tr!(texts, "library-used-by", uses = uses)).color(TRACKING_GREEN),
            );
        }
    });
    let editing = renaming
        .file
        .as_ref()
        .is_some_and(|(l, n)| *l == library && n == name);
    ui.horizontal_wrapped(|ui| {
        let free = uses.is_empty();
        if editing {
            let label = ui.label(tr!(texts, "library-new-name"));
            ui.add(egui::TextEdit::singleline(&mut renaming.to).desired_width(240.0))
                .labelled_by(label.id);
            let changed = renaming.to.trim() != name && !renaming.to.trim().is_empty();
            if ui
                .add_enabled(changed, egui::Button::new(tr!(texts, "library-save-name")))
                .clicked()
            {
                actions.push(Action::Command(Command::RenameFile {
                    library,
                    from: name.to_owned(),
                    to: renaming.to.trim().to_owned(),
                }));
                *renaming = Renaming::default();
            }
            if ui.button(tr!(texts, "cancel")).clicked() {
                *renaming = Renaming::default();
            }
        } else if ui
            .add_enabled(
                free,
                egui::Button::new(tr!(texts, "library-rename", name = name)),
            )
            .clicked()
        {
            *renaming = Renaming {
                file: Some((library, name.to_owned())),
                to: name.to_owned(),
            };
        }
        if !editing
            && super::hold::hold_button(
                ui,
                texts,
                free,
                &tr!(texts, "library-hold-to-delete", name = name),
            )
        {
            actions.push(Action::Command(Command::DeleteFile {
                library,
                name: name.to_owned(),
            }));
        }
    });
}

/// Where a file is used, in the dashboard's language: "slot 3, cue 2 Forest" (the bridge's
/// own sentences for it, which its refusals say too).
pub fn uses_words(texts: &Texts, uses: &[FileUse]) -> String {
    let words: Vec<String> = uses.iter().map(|use_| texts.said(&use_.said())).collect();
    words.join(", ")
}

#[cfg(test)]
mod tests {
    use egui_kittest::kittest::Queryable as _;

    use super::super::Panel;
    use super::super::test_support::{harness, hold, live_view};
    use super::*;

    #[test]
    fn a_model_in_use_says_where_and_a_free_one_is_renamed_and_deleted_by_a_hold() {
        let mut view = live_view();
        if let Some(show) = view.show.as_mut() {
            show.slots[1].model = Some("robot.glb".to_owned());
        }
        let mut h = harness(view, Panel::Source, egui::vec2(1024.0, 1400.0));
        h.get_by_label("Models (3)").click();
        h.run();
        assert!(h.query_by_label("used by slot 2").is_some());
        // In use: neither renamed nor deleted.
        h.get_by_label("Rename robot.glb").click();
        h.run();
        hold(&mut h, "Hold to delete robot.glb");
        assert!(h.state().actions.is_empty(), "{:?}", h.state().actions);

        // A tap does not delete; a hold does.
        h.get_by_label("Hold to delete Alicia.vrm").click();
        h.run();
        assert!(h.state().actions.is_empty());
        hold(&mut h, "Hold to delete Alicia.vrm");
        assert_eq!(
            h.state().actions,
            [Action::Command(Command::DeleteFile {
                library: LibraryName::Models,
                name: "Alicia.vrm".to_owned()
            })]
        );
        h.state_mut().actions.clear();

        h.get_by_label("Rename Alicia.vrm").click();
        h.run();
        h.get_by_label("New name").focus();
        h.run();
        h.key_press(egui::Key::End);
        for _ in 0..4 {
            h.key_press(egui::Key::Backspace);
        }
        h.run();
        h.get_by_label("New name").type_text("-2.vrm");
        h.run();
        h.get_by_label("Save the name").click();
        h.run();
        assert_eq!(
            h.state().actions,
            [Action::Command(Command::RenameFile {
                library: LibraryName::Models,
                from: "Alicia.vrm".to_owned(),
                to: "Alicia-2.vrm".to_owned()
            })]
        );
    }
}
