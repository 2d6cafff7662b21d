//! The sensor nodes on the source panel: "Sensors (fused)" as a choice, every node the bridge
//! hears (present or lost, its rate, clock, place and how far it disagrees with the others),
//! the key to give a new node, and the walk calibration.

use egui::{Color32, RichText};
use shared::nodes::{NodePlaced, NodesStatus, WalkAsk, WalkStatus};
use shared::protocol::BridgeStatus;
use shared::show::{Command, ShowState};
use shared::source::SourceChoice;

use super::{NOT_TRACKING_RED, TRACKING_GREEN};
use crate::texts::{Texts, tr};

/// A warning's colour: something to look at, not yet a failure.
const WARNING_AMBER: Color32 = Color32::from_rgb(230, 160, 40);

/// The nodes' part of the source panel.
pub fn nodes_ui(
    ui: &mut egui::Ui,
    texts: &Texts,
    show: &ShowState,
    status: Option<&BridgeStatus>,
    command: &mut impl FnMut(Command),
) {
    let chosen = show.source == SourceChoice::Nodes;
    ui.horizontal_wrapped(|ui| {
        if ui
            .add_enabled(!chosen, egui::Button::new(tr!(texts, "nodes-choice")))
            .on_hover_text(tr!(texts, "nodes-choice-hint"))
            .clicked()
        {
            command(Command::SetSource(SourceChoice::Nodes));
        }
        if chosen {
            ui.label(RichText::new(tr!(texts, "in-use")).color(TRACKING_GREEN));
        }
    });
    if !chosen {
        return;
    }
    let Some(nodes) = status.and_then(|s| s.nodes.as_deref()) else {
        ui.label(tr!(texts, "nodes-listening"));
        return;
    };
    node_list_ui(ui, texts, show, nodes);
    walk_ui(ui, texts, show, nodes, command);
    keep_streams_ui(ui, texts, show, command);
}

/// Whether a take keeps what each node sent, to be fused again after a better walk.
fn keep_streams_ui(
    ui: &mut egui::Ui,
    texts: &Texts,
    show: &ShowState,
    command: &mut impl FnMut(Command),
) {
    let keep = show.nodes.keep_streams;
    ui.horizontal_wrapped(|ui| {
        if ui
            .add(
                egui::Button::selectable(keep, tr!(texts, "nodes-keep-streams"))
                    .min_size(egui::vec2(0.0, 44.0)),
            )
            .on_hover_text(tr!(texts, "nodes-keep-streams-hint"))
            .clicked()
        {
            command(Command::SetKeepNodeStreams(!keep));
        }
        ui.label(if keep {
            tr!(texts, "on")
        } else {
            tr!(texts, "nodes-keep-streams-off")
        });
    });
}

fn node_list_ui(ui: &mut egui::Ui, texts: &Texts, show: &ShowState, nodes: &NodesStatus) {
    if nodes.nodes.is_empty() {
        ui.label(tr!(texts, "nodes-none"));
    }
    for node in &nodes.nodes {
        // One wrapped row each: a phone's width holds it on two lines.
        ui.horizontal_wrapped(|ui| {
            ui.label(RichText::new(&node.name).strong());
            if node.present {
                ui.label(
                    RichText::new(tr!(
                        texts,
                        "frames-per-s",
                        rate = format!("{:.0}", node.frames_per_s)
                    ))
                    .color(TRACKING_GREEN),
                );
            } else {
                ui.label(
                    RichText::new(tr!(
                        texts,
                        "nodes-lost-ago",
                        seconds = format!("{:.0}", node.since_s)
                    ))
                    .color(NOT_TRACKING_RED),
                );
            }
            if let Some(view) = node.view {
                ui.label(format!(
                    "{} {:.0}°, {}–{} m",
                    sensor_kind(texts, view.kind),
                    view.fov_deg,
                    texts.decimal(f64::from(view.near_m), 1),
                    texts.decimal(f64::from(view.far_m), 1)
                ));
            }
            ui.label(tr!(
                texts,
                "nodes-bodies-clock",
                bodies = node.bodies,
                offset_ms = format!("{:+.0}", node.clock_offset_ms)
            ));
            let place = match node.placed {
                NodePlaced::Reference => RichText::new(tr!(texts, "nodes-reference")),
                NodePlaced::Placed { residual_mm } => RichText::new(tr!(
                    texts,
                    "nodes-placed",
                    residual_mm = format!("{residual_mm:.0}")
                ))
                .color(TRACKING_GREEN),
                NodePlaced::NotPlaced => {
                    RichText::new(tr!(texts, "nodes-not-placed")).color(WARNING_AMBER)
                }
            };
            ui.label(place);
            if let Some(mm) = node.disagreement_mm {
                ui.label(tr!(texts, "nodes-agrees", cm = format!("{:.0}", mm / 10.0)));
            }
        });
    }
    for warning in &nodes.warnings {
        ui.add(egui::Label::new(RichText::new(texts.said(warning)).color(WARNING_AMBER)).wrap());
    }
    if nodes.refused > 0 {
        ui.add(
            egui::Label::new(
                RichText::new(match &nodes.last_refusal {
                    None => tr!(texts, "nodes-refused", count = nodes.refused),
                    Some(why) => tr!(
                        texts,
                        "nodes-refused-why",
                        count = nodes.refused,
                        why = why.as_str()
                    ),
                })
                .color(WARNING_AMBER),
            )
            .wrap(),
        );
    }
    if let Some(key) = &nodes.key {
        ui.label(RichText::new(tr!(texts, "nodes-key")).strong());
        // In groups of eight, as `kehastus node --key` takes it too.
        let grouped: Vec<String> = key
            .as_bytes()
            .chunks(8)
            .map(|group| String::from_utf8_lossy(group).into_owned())
            .collect();
        ui.add(egui::Label::new(RichText::new(grouped.join(" ")).monospace()).wrap());
    }
    if let Some(reference) = &show.nodes.reference {
        ui.label(tr!(
            texts,
            "nodes-placed-against",
            name = reference.as_str()
        ));
    }
}

fn walk_ui(
    ui: &mut egui::Ui,
    texts: &Texts,
    show: &ShowState,
    nodes: &NodesStatus,
    command: &mut impl FnMut(Command),
) {
    let walking = matches!(show.node_walk, Some(WalkStatus::Walking { .. }));
    ui.label(RichText::new(tr!(texts, "walk-how")).color(Color32::from_gray(170)));
    let present = nodes.nodes.iter().filter(|n| n.present).count();
    if ui
        .add_enabled(
            !walking && present >= 2,
            egui::Button::new(tr!(texts, "walk-start")),
        )
        .clicked()
    {
        command(Command::CalibrateNodes(WalkAsk {
            seconds: 20.0,
            reference: show.nodes.reference.clone(),
        }));
    }
    match &show.node_walk {
        None => {}
        Some(WalkStatus::Walking { .. }) => {
            ui.label(RichText::new(tr!(texts, "walk-walking")).color(TRACKING_GREEN));
        }
        Some(WalkStatus::Done { reference, nodes }) => {
            ui.label(tr!(texts, "walk-done", name = reference.as_str()));
            for outcome in nodes {
                match &outcome.result {
                    Ok(place) => ui.add(
                        egui::Label::new(
                            RichText::new(tr!(
                                texts,
                                "walk-placed",
                                name = outcome.node.as_str(),
                                residual_mm = format!("{:.0}", place.residual_mm),
                                extent_m = texts.decimal(f64::from(place.extent_m), 1)
                            ))
                            .color(TRACKING_GREEN),
                        )
                        .wrap(),
                    ),
                    Err(why) => ui.add(
                        egui::Label::new(
                            RichText::new(tr!(
                                texts,
                                "walk-not-placed",
                                name = outcome.node.as_str(),
                                why = why.as_str()
                            ))
                            .color(NOT_TRACKING_RED),
                        )
                        .wrap(),
                    ),
                };
            }
        }
        Some(WalkStatus::Failed(why)) => {
            ui.add(
                egui::Label::new(
                    RichText::new(tr!(texts, "walk-failed", why = why.as_str()))
                        .color(NOT_TRACKING_RED),
                )
                .wrap(),
            );
        }
    }
}

/// A sensor's kind: its product name, or what it is.
fn sensor_kind(texts: &Texts, kind: shared::nodes::NodeSensor) -> String {
    use shared::nodes::NodeSensor;
    match kind {
        NodeSensor::KinectV2 | NodeSensor::AzureKinect => kind.label().to_owned(),
        NodeSensor::Camera => tr!(texts, "kind-webcam"),
        NodeSensor::Replay => tr!(texts, "kind-replay"),
    }
}
