//! The dashboard laid out on every device an operator uses (issue 17): iPad both ways, a large
//! tablet, an Android tablet and a phone for emergencies. On each, in every panel, with a busy
//! show: nothing reaches past the right edge (no horizontal scrolling, nothing cut off), every
//! control is at least 44 points high (a fingertip), no single word is broken across lines, and
//! the six slot cards are all there. In both languages: Estonian words are longer.
//!
//! The page lays out in CSS pixels whatever the device's pixel ratio (the browser test checks the
//! canvas), so these sizes in points are the devices' CSS sizes.

use egui::accesskit::Role;
use egui_kittest::Harness;
use egui_kittest::kittest::{NodeT as _, Queryable as _};
use shared::protocol::{Access, BridgeStatus, ClientStats, ClientSummary, FilterReadout};
use shared::show::{ModelInfo, ShowState};
use shared::source::{
    ReplayProgress, SensorKind, SensorReport, SourceChoice, SourceHealth, SourceState, TakeInfo,
};
use shared::{Role as ClientRole, SlotState, StageFrame};
use web::operator::{LinkStatus, OperatorView, Panel, dashboard_ui};
use web::texts::{FluentArgs, Language, Page, Texts};

/// The devices, CSS pixels.
const DEVICES: [(&str, f32, f32); 6] = [
    ("iPad landscape", 1024.0, 768.0),
    ("iPad portrait", 768.0, 1024.0),
    ("iPad Pro landscape", 1366.0, 1024.0),
    ("Android tablet", 800.0, 1280.0),
    ("phone", 390.0, 844.0),
    ("desktop", 1920.0, 1080.0),
];

/// Roles a finger presses.
const CONTROLS: [Role; 6] = [
    Role::Button,
    Role::ComboBox,
    Role::CheckBox,
    Role::Slider,
    Role::SpinButton,
    Role::Tab,
];

/// A show in full swing: six performers with the sensor's long ids, long model names, a filter
/// readout and a few clients.
/// Changes kept for undo, one with a long name, the show one undo back.
fn undo_history() -> shared::history::History {
    let mut history = shared::history::History::default();
    use shared::history::{Change, Version};
    for (id, change) in [
        (1, Change::First),
        (
            2,
            Change::SlotModel {
                slot: 2,
                model: Some("Alicia_solid_with_long_name.vrm".to_owned()),
            },
        ),
        (3, Change::CueStored(3)),
    ] {
        history.record(Version::of(id, id * 1_000_000, change));
    }
    history.position = 1;
    history
}

/// A Linux bridge's sensors: no Kinect v2 SDK, one Azure Kinect.
fn sensors() -> Vec<SensorReport> {
    vec![
        SensorReport {
            kind: SensorKind::Kinect2,
            runnable: false,
            available: false,
            devices: Vec::new(),
            detail: "the Kinect for Windows SDK 2.0 runs only on Windows".to_owned(),
            said: Some(shared::said!("bridge-kinect2-windows-only")),
        },
        SensorReport {
            kind: SensorKind::AzureKinect,
            runnable: true,
            available: true,
            devices: vec!["#0: 000123412312".to_owned()],
            detail: "1 sensor found".to_owned(),
            said: Some(shared::said!("bridge-sensors-found", count = 1_u32)),
        },
    ]
}

/// The busy show locked for the show.
fn locked_view() -> OperatorView {
    let mut view = busy_view();
    if let Some(show) = view.show.as_mut() {
        show.mode = shared::show_mode::ShowMode::Show;
    }
    view
}

fn busy_view() -> OperatorView {
    let mut frame = StageFrame::empty(1234);
    for (index, slot) in frame.slots.iter_mut().enumerate() {
        slot.state = if index == 4 {
            SlotState::Occluded
        } else {
            SlotState::Tracked
        };
        slot.visibility = 1.0;
        slot.tracking_id = Some(72_057_594_037_927_937 + index as u64);
    }
    let models = ["robot.glb", "Alicia_solid_with_long_name.vrm", "broken.glb"];
    let show = ShowState {
        source: SourceChoice::Take {
            file: "rehearsal.take".to_owned(),
            speed: 1.0,
            looped: true,
        },
        takes: [
            "rehearsal.take",
            "kinectron_recorded_skeleton.json",
            "broken.csv",
        ]
        .iter()
        .map(|name| TakeInfo {
            name: (*name).to_owned(),
            size_bytes: 10_000,
            frames: 300,
            duration_s: 10.0,
            problem: name
                .starts_with("broken")
                .then(|| "KinectReader CSV, line 1: 3 values, not 101".to_owned()),
            // A fused rehearsal that kept its nodes' streams: "Fuse again" is laid out too.
            node_streams: if *name == "rehearsal.take" {
                vec!["front".to_owned(), "left".to_owned()]
            } else {
                Vec::new()
            },
        })
        .collect(),
        models: models
            .iter()
            .map(|name| ModelInfo {
                name: (*name).to_owned(),
                size_bytes: 1_000_000,
                problem: name
                    .starts_with("broken")
                    .then(|| "not a readable glTF/GLB/VRM file".to_owned()),
            })
            .collect(),
        ..ShowState::default()
    };
    // A show under way: two outputs, three cues (one with a long name), the second on stage.
    let mut show = show;
    let side = shared::look::StageOutput::named("rear-projector-left");
    show.stage_outputs.set(side).ok();
    for name in ["Open", "Forest at night", "The storm comes in from the sea"] {
        let cue = show.cue_of_now(name, 3.0);
        show.cues.cues.push(cue);
    }
    show.cues.current = Some(1);
    show.history = undo_history();
    let client = |id: u64, role: ClientRole, name: &str| ClientSummary {
        id,
        role,
        name: name.to_owned(),
        access: Access::Watch,
        connected_s: 100.0,
        stats: Some(ClientStats {
            frames_drawn_per_s: 58.0,
            frames_received_per_s: 30.0,
            newest_frame_age_ms: 12.0,
            reconnects: 0,
            backend: Some("WebGPU".to_owned()),
            problems: vec!["Slot 3: broken.glb cannot be shown: not a glTF file".to_owned()],
            sensor_to_screen_ms: Some(48.0),
            timing: Some(shared::protocol::StageTiming::Predict),
            output: Some("rear-projector-left".to_owned()),
        }),
        frames_skipped: 3,
    };
    let status = BridgeStatus {
        source: SourceHealth {
            name: "replay rehearsal.take".to_owned(),
            state: SourceState::Retrying {
                reason: "the sensor stopped sending images (unplugged?)".to_owned(),
                attempt: 3,
            },
            frames: 1000,
            restarts: 2,
            replay: Some(ReplayProgress {
                position_s: 12.0,
                duration_s: 100.0,
                paused: false,
                speed: 1.0,
                looped: true,
            }),
        },
        sensors: sensors(),
        source_frames_per_s: 30.0,
        newest_frame_age_ms: 4.0,
        uptime_s: 1000.0,
        clients_total: 3,
        clients: vec![
            client(1, ClientRole::Stage, "Projector"),
            client(2, ClientRole::Operator, "operator"),
            client(3, ClientRole::Preview, "Director's laptop"),
        ],
        filter: Some(FilterReadout {
            raw_jitter_mm: 4.1,
            jitter_mm: 1.2,
            lag_ms: 16.0,
        }),
        sensor: None,
        outputs: vec![shared::output::OutputHealth {
            name: "VMC".to_owned(),
            enabled: true,
            packets_per_s: 60.0,
            errors: 2,
            last_error: Some("slot 2 to 192.168.1.20:39539: network unreachable".to_owned()),
        }],
        door: shared::protocol::DoorStatus {
            open: 12,
            limit: 1024,
            connections_refused: 4_180,
            commands_refused: 37,
        },
        nodes: None,
    };
    OperatorView {
        link: LinkStatus::Connected,
        latest: Some(frame),
        bridge_version: Some("0.1.0".to_owned()),
        frames_per_s: 30.0,
        access: Some(Access::Control),
        show: Some(show),
        status: Some(status),
        ..OperatorView::default()
    }
}

/// [`busy_view`] fed by the cameras, the "stand still" helper open with a long failure.
fn cameras_view() -> OperatorView {
    let mut view = busy_view();
    if let Some(show) = view.show.as_mut() {
        show.source = SourceChoice::Cameras {
            mount: shared::camera::CameraMount::default(),
            slots: std::array::from_fn(|i| (i == 1).then(|| "stage left, by the door".to_owned())),
        };
        show.camera_measure = Some(shared::camera::MeasureStatus::Failed(
            "no camera at 1.10 m sees a 1.70 m person 3.0 m away like this: check the \
             camera's height, the person's height and the mark's distance"
                .to_owned(),
        ));
    }
    view
}

/// [`busy_view`] fed by three sensor nodes: one lost, one not placed, a walk that placed one
/// and not another, the key shown.
fn nodes_view() -> OperatorView {
    use shared::nodes::{NodePlaced, NodePlacement, NodeReport, NodesStatus, WalkOutcome};
    let mut view = busy_view();
    if let Some(show) = view.show.as_mut() {
        show.source = SourceChoice::Nodes;
        show.node_walk = Some(shared::nodes::WalkStatus::Done {
            reference: "front-of-house".to_owned(),
            nodes: vec![
                WalkOutcome {
                    node: "stage-left-wing".to_owned(),
                    result: Ok(NodePlacement {
                        node: "stage-left-wing".to_owned(),
                        yaw_deg: -90.0,
                        offset_m: [-6.0, 0.0, -4.5],
                        residual_mm: 47.0,
                        extent_m: 2.6,
                    }),
                },
                WalkOutcome {
                    node: "stage-right-wing".to_owned(),
                    result: Err("the walk covered only 1.2 m: walk at least 2 m across the \
                                 area both sensors see"
                        .to_owned()),
                },
            ],
        });
    }
    let report = |name: &str, present: bool, placed| NodeReport {
        name: name.to_owned(),
        present,
        frames_per_s: 29.6,
        clock_offset_ms: -183.0,
        lost: 3,
        bodies: 4,
        since_s: 12.0,
        placed,
        disagreement_mm: Some(23.0),
        view: Some(shared::nodes::NodeSensor::KinectV2.typical_view()),
        on_stage: match placed {
            NodePlaced::Reference => Some(shared::nodes::NodeOnStage {
                position_m: [0.0, 0.0],
                facing: [0.0, -1.0],
            }),
            NodePlaced::Placed { .. } => Some(shared::nodes::NodeOnStage {
                position_m: [-6.0, -4.5],
                facing: [1.0, 0.0],
            }),
            NodePlaced::NotPlaced => None,
        },
    };
    if let Some(status) = view.status.as_mut() {
        status.nodes = Some(Box::new(NodesStatus {
            nodes: vec![
                report("front-of-house", true, NodePlaced::Reference),
                report(
                    "stage-left-wing",
                    true,
                    NodePlaced::Placed { residual_mm: 47.0 },
                ),
                report("stage-right-wing", false, NodePlaced::NotPlaced),
            ],
            refused: 12,
            last_refusal: Some("not signed with the show's node key".to_owned()),
            key: Some("0123456789abcdef".repeat(4)),
            warnings: vec![
                shared::said!(
                    "bridge-node-lost",
                    name = "stage-right-wing",
                    seconds = shared::said::decimal(12.0, 0)
                ),
                shared::said!(
                    "bridge-node-moved",
                    name = "stage-left-wing",
                    cm = shared::said::decimal(14.0, 0)
                ),
            ],
        }));
    }
    view
}

fn harness_of(
    view: OperatorView,
    size: egui::Vec2,
    panel: Panel,
) -> Harness<'static, (OperatorView, Panel)> {
    let mut harness = Harness::builder()
        .with_size(size)
        .with_context_setup(|ctx| ctx.set_fonts(web::operator::fonts::definitions()))
        .build_ui_state(
            |ui, (view, panel): &mut (OperatorView, Panel)| {
                dashboard_ui(ui, view, panel);
            },
            (view, panel),
        );
    harness.run();
    harness
}

/// The text of a node: a label's or button's name, else a text's value.
fn text_of(node: &egui_kittest::Node<'_>) -> String {
    let access = node.accesskit_node();
    access
        .label()
        .filter(|l| !l.is_empty())
        .or_else(|| access.value())
        .unwrap_or_default()
}

/// Whether the rows of a wrapped text break inside a word: a row that ends, and a next row
/// that starts, with no white space between them.
fn breaks_a_word(rows: &[String]) -> bool {
    rows.windows(2).any(|pair| {
        let ends_word = pair[0].ends_with(|c: char| !c.is_whitespace() && c != '-' && c != '/');
        let starts_word = pair[1].starts_with(|c: char| !c.is_whitespace());
        ends_word && starts_word
    })
}

#[test]
fn every_panel_fits_every_operator_device() {
    let mut problems = Vec::new();
    for language in Language::ALL {
        let texts = Texts::new(Page::Dashboard, language);
        for device in DEVICES {
            panels_fit(&texts, device, &mut problems);
        }
    }
    assert!(
        problems.is_empty(),
        "{} problems:\n{}",
        problems.len(),
        problems.join("\n")
    );
}

/// Every panel on one device in one language, its problems added to `problems`.
fn panels_fit(
    texts: &Texts,
    (device, width, height): (&str, f32, f32),
    problems: &mut Vec<String>,
) {
    let in_language = |view: OperatorView| OperatorView {
        texts: texts.clone(),
        ..view
    };
    let language = texts.language();
    {
        let views = Panel::ALL
            .map(|panel| (busy_view(), panel, false))
            .into_iter()
            .chain([
                (cameras_view(), Panel::Source, true),
                (nodes_view(), Panel::Source, false),
                (nodes_view(), Panel::StageMap, false),
                (locked_view(), Panel::Filters, false),
                (locked_view(), Panel::Cues, false),
            ]);
        for (view, panel, cameras) in views {
            let harness = harness_of(in_language(view), egui::vec2(width, height), panel);
            let nodes_choice = texts.format("nodes-choice", None);
            if panel == Panel::Source && harness.query_by_label(&nodes_choice).is_none() {
                problems.push(format!("{device}: no choice of the sensor nodes"));
            }
            let measure = texts.format("measure-start", None);
            if cameras && harness.query_by_label(&measure).is_none() {
                problems.push(format!(
                    "{device}: no \"stand still\" helper for the cameras"
                ));
            }
            for node in harness.query_all_by(|_| true) {
                let Some(rect) = node.accesskit_node().bounding_box() else {
                    continue;
                };
                let role = node.accesskit_node().role();
                if role == Role::TextRun {
                    continue; // Checked as the rows of their text.
                }
                let text = text_of(&node);
                let what = format!(
                    "{device} ({width}×{height}) in {language:?}, {}: {role:?} {text:?}",
                    panel.label(texts)
                );
                // A phone's tabs are one row that swipes sideways: past the edge by design.
                let swiped_tab = width < 600.0 && Panel::ALL.iter().any(|p| p.label(texts) == text);
                if !swiped_tab && (rect.x1 as f32 > width + 0.5 || (rect.x0 as f32) < -0.5) {
                    problems.push(format!(
                        "{what} reaches past the edge: x {:.0}..{:.0}",
                        rect.x0, rect.x1
                    ));
                }
                if CONTROLS.contains(&role) && rect.height() < 43.5 {
                    problems.push(format!(
                        "{what} is {:.0} points high, less than a fingertip (44)",
                        rect.height()
                    ));
                }
                let rows: Vec<String> = node
                    .children()
                    .filter(|child| child.accesskit_node().role() == Role::TextRun)
                    .map(|row| text_of(&row))
                    .collect();
                if breaks_a_word(&rows) {
                    problems.push(format!("{what} breaks a word across lines: {rows:?}"));
                }
            }
            if panel == Panel::Slots {
                for n in 1..=6 {
                    let mut args = FluentArgs::new();
                    args.set("number", n);
                    let title = texts.format("slot-title", Some(&args));
                    if harness.query_by_label(&title).is_none() {
                        problems.push(format!("{device} in {language:?}: no card for slot {n}"));
                    }
                }
            }
        }
    }
}

/// The word check can fail: "Model" squeezed into 30 points is caught, a sentence wrapped at
/// its spaces is not.
#[test]
fn a_word_broken_across_lines_is_caught() {
    let harness = Harness::builder()
        .with_context_setup(|ctx| ctx.set_fonts(web::operator::fonts::definitions()))
        .with_size(egui::vec2(400.0, 200.0))
        .build_ui(|ui| {
            ui.allocate_ui(egui::vec2(30.0, 100.0), |ui| ui.label("Model"));
            ui.allocate_ui(egui::vec2(120.0, 100.0), |ui| {
                ui.label("the sensor reports no floor")
            });
        });
    let rows_of = |text: &str| -> Vec<String> {
        harness
            .get_by_value(text)
            .children()
            .filter(|child| child.accesskit_node().role() == Role::TextRun)
            .map(|row| text_of(&row))
            .collect()
    };
    let squeezed = rows_of("Model");
    assert!(
        squeezed.len() > 1 && breaks_a_word(&squeezed),
        "{squeezed:?}"
    );
    let sentence = rows_of("the sensor reports no floor");
    assert!(
        sentence.len() > 1 && !breaks_a_word(&sentence),
        "{sentence:?}"
    );
}

/// The bars that stay in view (the top bar, the status bar, the tabs) leave the open panel most
/// of the screen: at most a quarter of a tablet's height, a third of a phone's.
#[test]
fn the_bars_that_stay_in_view_leave_the_panel_most_of_the_screen() {
    let mut problems = Vec::new();
    for (language, (device, width, height)) in Language::ALL
        .into_iter()
        .flat_map(|l| DEVICES.map(|d| (l, d)))
    {
        let texts = Texts::new(Page::Dashboard, language);
        let view = OperatorView {
            texts: texts.clone(),
            ..busy_view()
        };
        let h = harness_of(view, egui::vec2(width, height), Panel::Slots);
        let bottom_of = |label: &str| {
            h.get_by_label(label)
                .accesskit_node()
                .bounding_box()
                .map_or(0.0, |r| r.y1 as f32)
        };
        let top_of = |label: &str| {
            h.get_by_label(label)
                .accesskit_node()
                .bounding_box()
                .map_or(0.0, |r| r.y0 as f32)
        };
        // The status bar's last item, and the tabs (under it, or at the bottom on a phone).
        let status_bottom = bottom_of("rear-projector-left 58/s");
        let slots = Panel::Slots.label(&texts);
        let tabs = (top_of(&slots), bottom_of(&slots));
        let kept = if tabs.0 > height / 2.0 {
            status_bottom + (height - tabs.0)
        } else {
            tabs.1
        };
        let most = if width < 600.0 { 0.34 } else { 0.25 };
        println!("{device} in {language:?}: the bars take {kept:.0} of {height} points");
        if kept > height * most {
            problems.push(format!(
                "{device} in {language:?}: the bars take {kept:.0} of {height} points, more than \
                 {:.0} %",
                most * 100.0
            ));
        }
    }
    assert!(problems.is_empty(), "{problems:#?}");
}
