//! The stage's look: each output's framing (presets, mirror), set, background, light, grid,
//! shadows and slots, adding and removing outputs; and each slot's scale, tint and label. Every change is
//! a command the bridge checks; a cue stores what this panel set up.

use egui::{Color32, RichText, TextEdit};
use shared::Role;
use shared::SLOT_COUNT;
use shared::look::{
    Background, FramingPreset, Light, Lights, MAIN_OUTPUT, SCALE_RANGE, SlotLook, Srgb, StageOutput,
};
use shared::names::validate_output_name;
use shared::show::{Command, ShowState};

use super::{Action, OperatorView};
use crate::texts::{Texts, tr};

/// Backgrounds a button each: (its name's key, top, bottom).
const BACKGROUNDS: [(&str, Srgb, Srgb); 5] = [
    ("background-black", [0, 0, 0], [0, 0, 0]),
    ("background-night", [13, 16, 29], [13, 16, 29]),
    ("background-dusk", [30, 40, 90], [200, 120, 80]),
    ("background-day", [120, 170, 230], [230, 228, 215]),
    ("background-white", [255, 255, 255], [255, 255, 255]),
];

/// Tints a button each (its name's key, the tint).
const TINTS: [(&str, Srgb); 6] = [
    ("tint-none", [255, 255, 255]),
    ("tint-warm", [255, 205, 150]),
    ("tint-cool", [160, 200, 255]),
    ("tint-red", [255, 90, 90]),
    ("tint-green", [110, 255, 130]),
    ("tint-shade", [90, 90, 110]),
];

/// Light setups a button each (its name's key, the lights).
fn light_presets() -> [(&'static str, Lights); 3] {
    let stage = Lights::default();
    [
        ("light-stage", stage),
        (
            "light-soft",
            Lights {
                key: Light {
                    intensity: 0.45,
                    ..stage.key
                },
                fill: Light {
                    intensity: 0.3,
                    ..stage.fill
                },
                ambient: 0.45,
            },
        ),
        (
            "light-dramatic",
            Lights {
                key: Light {
                    azimuth_deg: 80.0,
                    elevation_deg: 30.0,
                    intensity: 1.1,
                },
                fill: Light {
                    intensity: 0.0,
                    ..stage.fill
                },
                ambient: 0.08,
            },
        ),
    ]
}

/// What the panel remembers: the output being edited and a new output's name.
#[derive(Clone, Debug, Default, PartialEq)]
struct Editing {
    output: String,
    new_name: String,
}

/// The look panel.
pub fn looks_ui(ui: &mut egui::Ui, view: &OperatorView, actions: &mut Vec<Action>) {
    let show = view.show.clone().unwrap_or_default();
    let id = ui.make_persistent_id("look editing");
    let mut editing: Editing = ui.data_mut(|d| d.get_temp(id)).unwrap_or_default();
    if show.stage_outputs.get(&editing.output).is_none() {
        editing.output = MAIN_OUTPUT.to_owned();
    }
    let texts = &view.texts;
    ui.add_enabled_ui(view.can_set_up(), |ui| {
        super::section_ui(ui, tr!(texts, "outputs-title"), "look-outputs", |ui| {
            outputs_ui(ui, view, &show, &mut editing, actions);
        });
        ui.separator();
        super::section_ui(ui, tr!(texts, "look-each-slot"), "slot-looks", |ui| {
            slot_looks_ui(ui, texts, &show, actions);
        });
    });
    ui.data_mut(|d| d.insert_temp(id, editing));
}

fn outputs_ui(
    ui: &mut egui::Ui,
    view: &OperatorView,
    show: &ShowState,
    editing: &mut Editing,
    actions: &mut Vec<Action>,
) {
    let texts = &view.texts;
    ui.horizontal_wrapped(|ui| {
        for output in show.stage_outputs.all() {
            let text = format!("{} ({})", output.name, output_health(view, &output.name));
            if ui
                .selectable_label(editing.output == output.name, text)
                .clicked()
            {
                editing.output.clone_from(&output.name);
            }
        }
    });
    ui.horizontal_wrapped(|ui| {
        let label = ui.label(tr!(texts, "outputs-new"));
        ui.add(
            TextEdit::singleline(&mut editing.new_name)
                .hint_text(tr!(texts, "outputs-new-hint"))
                .min_size(egui::vec2(240.0, 44.0))
                .font(egui::TextStyle::Body),
        )
        .labelled_by(label.id);
        let name = editing.new_name.trim().to_owned();
        let valid = validate_output_name(&name);
        if ui
            .add_enabled(valid.is_ok(), egui::Button::new(tr!(texts, "outputs-add")))
            .clicked()
        {
            actions.push(set_output(StageOutput::named(&name)));
            editing.output = name.clone();
            editing.new_name.clear();
        }
        if !name.is_empty() && valid.is_err() {
            let why = tr!(
                texts,
                "outputs-name-invalid",
                max = shared::names::MAX_OUTPUT_NAME_LEN
            );
            ui.label(RichText::new(why).color(Color32::YELLOW));
        }
    });
    let Some(current) = show.stage_outputs.get(&editing.output) else {
        return;
    };
    ui.label(tr!(texts, "outputs-address", name = current.name.as_str()));
    let mut output = current.clone();
    ui.horizontal_wrapped(|ui| {
        ui.label(tr!(texts, "look-framing"));
        for preset in FramingPreset::ALL {
            let framing = preset.framing();
            let chosen = output.framing.eye_m == framing.eye_m
                && output.framing.target_m == framing.target_m
                && output.framing.projection == framing.projection;
            if ui
                .selectable_label(chosen, framing_label(texts, preset))
                .clicked()
            {
                output.framing = shared::look::Framing {
                    mirror: output.framing.mirror,
                    aspect: output.framing.aspect,
                    safe_area: output.framing.safe_area,
                    ..framing
                };
            }
        }
    });
    ui.horizontal_wrapped(|ui| {
        ui.toggle_value(&mut output.framing.mirror, tr!(texts, "look-mirror"));
        ui.toggle_value(&mut output.grid, tr!(texts, "look-grid"));
        ui.toggle_value(&mut output.shadows, tr!(texts, "look-shadows"));
    });
    ui.horizontal_wrapped(|ui| {
        ui.label(tr!(texts, "look-picture"));
        for (label, aspect) in [
            (tr!(texts, "look-fill"), None),
            ("16:9".to_owned(), Some(16.0 / 9.0)),
            ("4:3".to_owned(), Some(4.0 / 3.0)),
        ] {
            ui.selectable_value(&mut output.framing.aspect, aspect, label);
        }
        for (label, safe) in [
            (tr!(texts, "look-edge-to-edge"), 1.0),
            (tr!(texts, "look-safe-area", percent = 90), 0.9),
        ] {
            ui.selectable_value(&mut output.framing.safe_area, safe, label);
        }
    });
    set_ui(ui, texts, show, &mut output, actions);
    ui.horizontal_wrapped(|ui| {
        ui.label(tr!(texts, "look-background"));
        for (key, top, bottom) in BACKGROUNDS {
            let background = Background { top, bottom };
            ui.selectable_value(&mut output.background, background, texts.format(key, None));
        }
    });
    ui.horizontal_wrapped(|ui| {
        ui.label(tr!(texts, "look-light"));
        for (key, lights) in light_presets() {
            ui.selectable_value(&mut output.lights, lights, texts.format(key, None));
        }
    });
    ui.horizontal_wrapped(|ui| {
        ui.label(tr!(texts, "look-slots-shown"));
        for (slot, shown) in output.slots.iter_mut().enumerate() {
            ui.toggle_value(shown, format!("{}", slot + 1));
        }
    });
    if output != *current {
        actions.push(set_output(output));
    }
    if current.name != MAIN_OUTPUT
        && ui
            .button(tr!(texts, "outputs-remove", name = current.name.as_str()))
            .clicked()
    {
        actions.push(Action::Command(Command::RemoveStageOutput {
            name: current.name.clone(),
        }));
    }
}

/// The output's set: none or one of the sets library (a broken file cannot be chosen, and says
/// why), and an upload.
fn set_ui(
    ui: &mut egui::Ui,
    texts: &Texts,
    show: &ShowState,
    output: &mut StageOutput,
    actions: &mut Vec<Action>,
) {
    ui.horizontal_wrapped(|ui| {
        ui.label(tr!(texts, "look-set"));
        ui.selectable_value(&mut output.set, None, tr!(texts, "look-no-set"));
        for set in &show.sets {
            let chosen = output.set.as_deref() == Some(set.name.as_str());
            let button = egui::Button::selectable(chosen, set.name.as_str());
            let response = ui.add_enabled(set.problem.is_none() || chosen, button);
            let response = match &set.problem {
                Some(problem) => response.on_disabled_hover_text(problem.as_str()),
                None => response.on_hover_text(tr!(texts, "look-triangles", count = set.triangles)),
            };
            if response.clicked() {
                output.set = Some(set.name.clone());
            }
        }
        if ui.button(tr!(texts, "look-upload-set")).clicked() {
            actions.push(Action::UploadSet);
        }
    });
    // The chosen set is drawn by every page showing this output, unless it cannot be.
    let Some(name) = &output.set else {
        return;
    };
    let problem = match show.sets.iter().find(|s| &s.name == name) {
        None => Some(tr!(texts, "look-set-not-in-library")),
        Some(set) => set.problem.clone(),
    };
    if let Some(problem) = problem {
        ui.label(
            RichText::new(tr!(
                texts,
                "look-set-cannot-show",
                name = name.as_str(),
                problem = problem
            ))
            .color(Color32::YELLOW),
        );
    }
}

fn slot_looks_ui(ui: &mut egui::Ui, texts: &Texts, show: &ShowState, actions: &mut Vec<Action>) {
    for slot in 0..SLOT_COUNT {
        let current = show.slots[slot].look;
        let mut look = current;
        ui.horizontal_wrapped(|ui| {
            ui.label(RichText::new(tr!(texts, "slot-title", number = slot + 1)).strong());
            let scale = texts.decimal(f64::from(look.scale), 1);
            ui.label(tr!(texts, "look-size", scale = scale));
            let step = |scale: f32, by: f32| ((scale + by) * 10.0).round() / 10.0;
            if ui
                .button(tr!(texts, "look-smaller", number = slot + 1))
                .clicked()
            {
                look.scale = step(look.scale, -0.1).max(SCALE_RANGE.0);
            }
            if ui
                .button(tr!(texts, "look-larger", number = slot + 1))
                .clicked()
            {
                look.scale = step(look.scale, 0.1).min(SCALE_RANGE.1);
            }
            ui.selectable_value(&mut look.scale, 0.6, tr!(texts, "look-child"));
            ui.selectable_value(&mut look.scale, 1.0, tr!(texts, "look-adult"));
        });
        ui.horizontal_wrapped(|ui| {
            ui.label(tr!(texts, "look-tint"));
            for (key, tint) in TINTS {
                ui.selectable_value(&mut look.tint, tint, texts.format(key, None));
            }
            ui.toggle_value(&mut look.label, tr!(texts, "look-number-over-head"));
            if look != SlotLook::default() && ui.button(tr!(texts, "look-reset")).clicked() {
                look = SlotLook::default();
            }
        });
        if look != current {
            actions.push(Action::Command(Command::SetSlotLook {
                slot: u8::try_from(slot).unwrap_or(u8::MAX),
                look,
            }));
        }
    }
}

/// How an output is doing: how many stage pages show it and the slowest one's frames drawn a
/// second ("no stage", "2 stages, 58/s").
fn output_health(view: &OperatorView, name: &str) -> String {
    let rates: Vec<f32> = view
        .status
        .iter()
        .flat_map(|s| &s.clients)
        .filter(|c| c.role == Role::Stage)
        .filter_map(|c| c.stats.as_ref())
        .filter(|s| s.output.as_deref().unwrap_or(MAIN_OUTPUT) == name)
        .map(|s| s.frames_drawn_per_s)
        .collect();
    let texts = &view.texts;
    match rates.iter().copied().reduce(f32::min) {
        None => tr!(texts, "output-no-stage"),
        Some(slowest) => tr!(
            texts,
            "output-stages",
            count = rates.len(),
            slowest = format!("{slowest:.0}")
        ),
    }
}

/// A framing preset's name.
fn framing_label(texts: &Texts, preset: FramingPreset) -> String {
    match preset {
        FramingPreset::Front => tr!(texts, "framing-front"),
        FramingPreset::Wide => tr!(texts, "framing-wide"),
        FramingPreset::High => tr!(texts, "framing-high"),
        FramingPreset::Flat => tr!(texts, "framing-flat"),
    }
}

fn set_output(output: StageOutput) -> Action {
    Action::Command(Command::SetStageOutput(Box::new(output)))
}

#[cfg(test)]
mod tests {
    use egui_kittest::kittest::Queryable as _;

    use super::super::Panel;
    use super::super::test_support::{harness, live_view};
    use super::*;

    #[test]
    fn a_framing_preset_and_a_mirror_change_the_chosen_output() {
        let mut h = harness(live_view(), Panel::Looks, egui::vec2(1024.0, 768.0));
        h.get_by_label("Flat").click();
        h.run();
        let Some(Action::Command(Command::SetStageOutput(output))) =
            h.state().actions.first().cloned()
        else {
            panic!("no output set: {:?}", h.state().actions);
        };
        assert_eq!(output.name, MAIN_OUTPUT);
        assert_eq!(output.framing, FramingPreset::Flat.framing());
        assert_eq!(output.validate(), Ok(()));
    }

    #[test]
    fn an_output_is_added_by_name_and_a_bad_name_is_explained() {
        let mut h = harness(live_view(), Panel::Looks, egui::vec2(1024.0, 768.0));
        h.get_by_label("New output").focus();
        h.run();
        h.get_by_label("New output").type_text("Side Screen");
        h.run();
        assert!(h.query_by_label_contains("small letters").is_some());
        h.get_by_label("Add output").click();
        h.run();
        assert!(h.state().actions.is_empty(), "{:?}", h.state().actions);
    }

    #[test]
    fn each_output_says_how_many_stages_show_it() {
        use shared::protocol::{Access, ClientStats, ClientSummary};
        let stage = |id: u64, output: Option<&str>, rate: f32| ClientSummary {
            id,
            role: Role::Stage,
            name: format!("projector {id}"),
            access: Access::Watch,
            connected_s: 5.0,
            stats: Some(ClientStats {
                frames_drawn_per_s: rate,
                output: output.map(str::to_owned),
                ..ClientStats::default()
            }),
            frames_skipped: 0,
        };
        let mut view = live_view();
        if let Some(show) = view.show.as_mut() {
            assert_eq!(show.stage_outputs.set(StageOutput::named("side")), Ok(()));
            assert_eq!(show.stage_outputs.set(StageOutput::named("back")), Ok(()));
        }
        let mut status = super::super::test_support::quiet_status();
        status.clients = vec![
            stage(1, None, 60.0),
            stage(2, Some("side"), 58.0),
            stage(3, Some("side"), 31.0),
        ];
        view.status = Some(status);
        let h = harness(view, Panel::Looks, egui::vec2(1024.0, 768.0));
        assert!(h.query_by_label("main (1 stage, 60/s)").is_some());
        assert!(h.query_by_label("side (2 stages, slowest 31/s)").is_some());
        assert!(h.query_by_label("back (no stage)").is_some());
    }

    #[test]
    fn a_good_name_adds_an_output_which_is_then_edited() {
        let mut h = harness(live_view(), Panel::Looks, egui::vec2(1024.0, 768.0));
        h.get_by_label("New output").focus();
        h.run();
        h.get_by_label("New output").type_text("side");
        h.run();
        h.get_by_label("Add output").click();
        h.run();
        assert_eq!(h.state().actions, [set_output(StageOutput::named("side"))]);
    }

    #[test]
    fn a_slot_grows_shrinks_is_tinted_and_labelled() {
        // Tall enough for every slot's row (the page scrolls).
        let mut h = harness(live_view(), Panel::Looks, egui::vec2(1024.0, 2000.0));
        h.get_by_label("Larger 2").click();
        h.run();
        if let Some(toggle) = h.get_all_by_label("Number over head").next() {
            toggle.click();
        }
        h.run();
        let looks: Vec<(u8, SlotLook)> = h
            .state()
            .actions
            .iter()
            .filter_map(|a| match a {
                Action::Command(Command::SetSlotLook { slot, look }) => Some((*slot, *look)),
                _ => None,
            })
            .collect();
        assert_eq!(looks.len(), 2, "{looks:?}");
        assert_eq!(looks[0].0, 1);
        assert!((looks[0].1.scale - 1.1).abs() < 1e-6);
        assert_eq!(looks[1].0, 0);
        assert!(looks[1].1.label);
        assert!(looks.iter().all(|(_, look)| look.validate().is_ok()));
    }

    #[test]
    fn a_set_is_chosen_uploaded_and_a_broken_one_explained() {
        let mut view = live_view();
        if let Some(show) = view.show.as_mut() {
            show.sets = vec![
                shared::show::SetInfo {
                    name: "broken.glb".into(),
                    size_bytes: 10,
                    triangles: 0,
                    problem: Some("not a readable glTF/GLB/VRM file: EOF".into()),
                },
                shared::show::SetInfo {
                    name: "studio.glb".into(),
                    size_bytes: 3000,
                    triangles: 96,
                    problem: None,
                },
            ];
        }
        let mut h = harness(view.clone(), Panel::Looks, egui::vec2(1024.0, 1400.0));
        h.get_by_label("studio.glb").click();
        h.run();
        let Some(Action::Command(Command::SetStageOutput(output))) =
            h.state().actions.first().cloned()
        else {
            panic!("no output set: {:?}", h.state().actions);
        };
        assert_eq!(output.set.as_deref(), Some("studio.glb"));
        h.get_by_label("broken.glb").click();
        h.get_by_label("Upload a set…").click();
        h.run();
        assert_eq!(
            h.state().actions.get(1),
            Some(&Action::UploadSet),
            "a broken set was chosen: {:?}",
            h.state().actions
        );
        // The output shows a set that broke since: the dashboard says so.
        if let Some(show) = view.show.as_mut() {
            let mut main = StageOutput::named(MAIN_OUTPUT);
            main.set = Some("broken.glb".into());
            assert_eq!(show.stage_outputs.set(main), Ok(()));
        }
        let h = harness(view, Panel::Looks, egui::vec2(1024.0, 1400.0));
        h.get_by_label_contains("The set broken.glb cannot be shown (not a readable");
    }
}
