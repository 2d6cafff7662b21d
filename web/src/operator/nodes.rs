//! The sensor nodes on the source panel: "Sensors (fused)" as a choice, every node the bridge
//! hears (present or lost, its rate, clock, place and how far it disagrees with the others),
//! the key to give a new node, and the walk calibration.

use egui::{Color32, RichText};
use shared::nodes::{NodePlaced, NodesStatus, WalkAsk, WalkStatus};
use shared::protocol::BridgeStatus;
use shared::show::{Command, ShowState};
use shared::source::SourceChoice;

use super::{NOT_TRACKING_RED, TRACKING_GREEN};

/// A warning's colour: something to look at, not yet a failure.
const WARNING_AMBER: Color32 = Color32::from_rgb(230, 160, 40);

/// The nodes' part of the source panel.
pub fn nodes_ui(
    ui: &mut egui::Ui,
    show: &ShowState,
    status: Option<&BridgeStatus>,
    command: &mut impl FnMut(Command),
) {
    let chosen = show.source == SourceChoice::Nodes;
    ui.horizontal_wrapped(|ui| {
        if ui
            .add_enabled(!chosen, egui::Button::new("Sensors (fused)"))
            .on_hover_text(
                "Every sensor PC running `kehastus node` for this show, placed by a walk and \
                 fused into one body per performer",
            )
            .clicked()
        {
            command(Command::SetSource(SourceChoice::Nodes));
        }
        if chosen {
            ui.label(RichText::new("in use").color(TRACKING_GREEN));
        }
    });
    if !chosen {
        return;
    }
    let Some(nodes) = status.and_then(|s| s.nodes.as_deref()) else {
        ui.label("Listening for the sensor nodes…");
        return;
    };
    node_list_ui(ui, show, nodes);
    walk_ui(ui, show, nodes, command);
    keep_streams_ui(ui, show, command);
}

/// Whether a take keeps what each node sent, to be fused again after a better walk.
fn keep_streams_ui(ui: &mut egui::Ui, show: &ShowState, command: &mut impl FnMut(Command)) {
    let keep = show.nodes.keep_streams;
    ui.horizontal_wrapped(|ui| {
        if ui
            .add(
                egui::Button::selectable(keep, "Keep each sensor's stream with a take")
                    .min_size(egui::vec2(0.0, 44.0)),
            )
            .on_hover_text(
                "A take recorded from Sensors (fused) also keeps what every node sent, so the \
                 rehearsal can be fused again after a better calibration walk",
            )
            .clicked()
        {
            command(Command::SetKeepNodeStreams(!keep));
        }
        ui.label(if keep {
            "on"
        } else {
            "off: a take keeps the fused performers only"
        });
    });
}

fn node_list_ui(ui: &mut egui::Ui, show: &ShowState, nodes: &NodesStatus) {
    if nodes.nodes.is_empty() {
        ui.label(
            "No sensor node heard yet. On each sensor PC run `kehastus node --name NAME --key \
             KEY` (docs/SHOW-PC.md).",
        );
    }
    for node in &nodes.nodes {
        // One wrapped row each: a phone's width holds it on two lines.
        ui.horizontal_wrapped(|ui| {
            ui.label(RichText::new(&node.name).strong());
            if node.present {
                ui.label(
                    RichText::new(format!("{:.0} frames/s", node.frames_per_s))
                        .color(TRACKING_GREEN),
                );
            } else {
                ui.label(
                    RichText::new(format!("lost {:.0} s ago", node.since_s))
                        .color(NOT_TRACKING_RED),
                );
            }
            if let Some(view) = node.view {
                ui.label(format!(
                    "{} {:.0}°, {:.1}–{:.1} m",
                    view.kind.label(),
                    view.fov_deg,
                    view.near_m,
                    view.far_m
                ));
            }
            ui.label(format!(
                "{} bodies · clock {:+.0} ms",
                node.bodies, node.clock_offset_ms
            ));
            let place = match node.placed {
                NodePlaced::Reference => RichText::new("the stage is measured from it"),
                NodePlaced::Placed { residual_mm } => {
                    RichText::new(format!("placed, ±{residual_mm:.0} mm")).color(TRACKING_GREEN)
                }
                NodePlaced::NotPlaced => {
                    RichText::new("not placed: walk to place it").color(WARNING_AMBER)
                }
            };
            ui.label(place);
            if let Some(mm) = node.disagreement_mm {
                ui.label(format!("agrees within {:.0} cm", mm / 10.0));
            }
        });
    }
    for warning in &nodes.warnings {
        ui.add(egui::Label::new(RichText::new(warning).color(WARNING_AMBER)).wrap());
    }
    if nodes.refused > 0 {
        ui.add(
            egui::Label::new(
                RichText::new(format!(
                    "{} messages refused (not this show's key, or broken){}",
                    nodes.refused,
                    nodes
                        .last_refusal
                        .as_ref()
                        .map_or(String::new(), |why| format!(": {why}"))
                ))
                .color(WARNING_AMBER),
            )
            .wrap(),
        );
    }
    if let Some(key) = &nodes.key {
        ui.label(RichText::new("Node key for a new sensor PC").strong());
        // In groups of eight, as `kehastus node --key` takes it too.
        let grouped: Vec<String> = key
            .as_bytes()
            .chunks(8)
            .map(|group| String::from_utf8_lossy(group).into_owned())
            .collect();
        ui.add(egui::Label::new(RichText::new(grouped.join(" ")).monospace()).wrap());
    }
    if let Some(reference) = &show.nodes.reference {
        ui.label(format!("Placed against node {reference:?}."));
    }
}

fn walk_ui(
    ui: &mut egui::Ui,
    show: &ShowState,
    nodes: &NodesStatus,
    command: &mut impl FnMut(Command),
) {
    let walking = matches!(show.node_walk, Some(WalkStatus::Walking { .. }));
    ui.label(
        RichText::new(
            "Calibrate: one performer walks for 20 s across where the sensors see, the others \
             off stage.",
        )
        .color(Color32::from_gray(170)),
    );
    let present = nodes.nodes.iter().filter(|n| n.present).count();
    if ui
        .add_enabled(
            !walking && present >= 2,
            egui::Button::new("Calibrate: walk 20 s"),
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
            ui.label(RichText::new("walking: one person only…").color(TRACKING_GREEN));
        }
        Some(WalkStatus::Done { reference, nodes }) => {
            ui.label(format!("Walk done, against {reference:?}:"));
            for outcome in nodes {
                match &outcome.result {
                    Ok(place) => ui.add(
                        egui::Label::new(
                            RichText::new(format!(
                                "{}: placed, ±{:.0} mm over {:.1} m",
                                outcome.node, place.residual_mm, place.extent_m
                            ))
                            .color(TRACKING_GREEN),
                        )
                        .wrap(),
                    ),
                    Err(why) => ui.add(
                        egui::Label::new(
                            RichText::new(format!("{}: not placed: {why}", outcome.node))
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
                    RichText::new(format!("not calibrated: {why}")).color(NOT_TRACKING_RED),
                )
                .wrap(),
            );
        }
    }
}
