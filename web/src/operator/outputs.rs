//! The outputs beside the stage (VMC to VSeeFace, Warudo, VNyan…): how each is doing, and its
//! settings. A receiver's address is typed; it is sent when it reads as one (Enter or leaving
//! the field), and the bridge checks it again.

use std::net::SocketAddr;

use egui::{Color32, RichText, Slider, TextEdit};
use shared::SLOT_COUNT;
use shared::output::{OutputHealth, VMC_DEFAULT_PORT, VmcSettings};
use shared::show::Command;

use super::settings::slider_row;
use super::{Action, OperatorView};

/// The outputs section: health lines, then the VMC settings.
pub fn outputs_ui(ui: &mut egui::Ui, view: &OperatorView, actions: &mut Vec<Action>) {
    ui.label(RichText::new("Outputs").size(20.0).strong());
    for health in view.status.iter().flat_map(|s| &s.outputs) {
        let (text, colour) = health_line(health);
        ui.label(RichText::new(text).color(colour));
    }
    let Some(show) = &view.show else {
        return;
    };
    let before = show.outputs.vmc.clone();
    let mut vmc = before.clone();
    ui.add_enabled_ui(view.can_control(), |ui| {
        ui.checkbox(
            &mut vmc.enabled,
            "Send VMC: each slot's performer to one receiver (VSeeFace, Warudo, VNyan)",
        );
        for slot in 0..SLOT_COUNT {
            target_ui(ui, slot, &mut vmc.targets[slot]);
        }
        slider_row(
            ui,
            "VMC bundles a second, at most",
            Slider::new(&mut vmc.max_rate_hz, VmcSettings::RATES_HZ),
        );
    });
    if vmc != before {
        actions.push(Action::Command(Command::SetVmc(vmc)));
    }
}

/// "VMC: 60 packets/s · 2 errors (the last: …)", coloured by how it goes.
pub fn health_line(health: &OutputHealth) -> (String, Color32) {
    if !health.enabled {
        return (format!("{}: off", health.name), Color32::GRAY);
    }
    let mut text = format!("{}: {:.0} packets/s", health.name, health.packets_per_s);
    if health.errors > 0 {
        text.push_str(&format!(" · {} errors", health.errors));
    }
    if let Some(error) = &health.last_error {
        text.push_str(&format!(" (the last: {error})"));
    }
    let colour = if health.last_error.is_some() {
        Color32::YELLOW
    } else {
        Color32::from_rgb(46, 190, 80)
    };
    (text, colour)
}

/// One slot's receiver: a field that keeps what is typed until it reads as an address (or is
/// emptied), then changes `target`.
fn target_ui(ui: &mut egui::Ui, slot: usize, target: &mut Option<SocketAddr>) {
    let id = ui.make_persistent_id(("vmc target", slot));
    let current = target.map(|t| t.to_string()).unwrap_or_default();
    // What is being typed, and the value it started from (another dashboard may change it).
    let (mut origin, mut text) = ui
        .data_mut(|d| d.get_temp::<(String, String)>(id))
        .unwrap_or_else(|| (current.clone(), current.clone()));
    let editing = ui.memory(|m| m.has_focus(id.with("field")));
    if origin != current && !editing {
        (origin, text) = (current.clone(), current.clone());
    }
    let mut wrong = false;
    ui.horizontal_wrapped(|ui| {
        ui.label(format!("Slot {} to", slot + 1));
        let field = ui.add(
            TextEdit::singleline(&mut text)
                .id(id.with("field"))
                .hint_text(format!("address:{VMC_DEFAULT_PORT}"))
                .min_size(egui::vec2(240.0, 44.0))
                .font(egui::TextStyle::Body),
        );
        let done = field.lost_focus();
        let parsed = parse_target(&text);
        match parsed {
            Ok(parsed) if done => *target = parsed,
            Ok(_) => {}
            Err(()) => wrong = true,
        }
        if wrong {
            ui.label(
                RichText::new("an IP address and port, e.g. 192.168.1.20:39539")
                    .color(Color32::YELLOW),
            );
        }
    });
    ui.data_mut(|d| d.insert_temp(id, (origin, text)));
}

/// A receiver's address from what was typed: empty is none; a bare IP gets the VMC port.
fn parse_target(text: &str) -> Result<Option<SocketAddr>, ()> {
    let text = text.trim();
    if text.is_empty() {
        return Ok(None);
    }
    if let Ok(addr) = text.parse::<SocketAddr>() {
        return Ok(Some(addr));
    }
    text.parse::<std::net::IpAddr>()
        .map(|ip| Some(SocketAddr::new(ip, VMC_DEFAULT_PORT)))
        .map_err(|_| ())
}

#[cfg(test)]
mod tests {
    use egui_kittest::kittest::Queryable as _;

    use super::super::Panel;
    use super::super::test_support::{harness, live_view, quiet_status};
    use super::*;

    #[test]
    fn an_address_is_read_with_or_without_its_port() {
        assert_eq!(parse_target(""), Ok(None));
        assert_eq!(
            parse_target(" 192.168.1.20 "),
            Ok("192.168.1.20:39539".parse().ok())
        );
        assert_eq!(parse_target("[::1]:40000"), Ok("[::1]:40000".parse().ok()));
        assert_eq!(parse_target("stage-pc:39539"), Err(()));
    }

    #[test]
    fn the_panel_shows_the_outputs_health_and_turns_vmc_on() {
        let mut view = live_view();
        view.status = Some(shared::protocol::BridgeStatus {
            outputs: vec![OutputHealth {
                name: "VMC".to_owned(),
                enabled: true,
                packets_per_s: 60.0,
                errors: 2,
                last_error: Some("slot 2 to 10.0.0.9:39539: network unreachable".to_owned()),
            }],
            ..quiet_status()
        });
        let mut h = harness(view, Panel::Source, egui::vec2(1024.0, 1400.0));
        h.run();
        assert!(
            h.query_by_label(
                "VMC: 60 packets/s · 2 errors (the last: slot 2 to 10.0.0.9:39539: network unreachable)"
            )
            .is_some()
        );
        h.get_by_label("Send VMC: each slot's performer to one receiver (VSeeFace, Warudo, VNyan)")
            .click();
        h.run();
        let sent: Vec<_> = h
            .state()
            .actions
            .iter()
            .filter_map(|a| match a {
                Action::Command(Command::SetVmc(settings)) => Some(settings.clone()),
                _ => None,
            })
            .collect();
        assert_eq!(sent.len(), 1, "{sent:?}");
        assert!(sent[0].enabled);

        // A receiver typed for slot 1: nothing is sent while it is being typed, nor for what
        // does not read as an address; the address goes out when the field is left.
        h.state_mut().actions.clear();
        let fields: Vec<_> = h
            .get_all_by_role(egui::accesskit::Role::TextInput)
            .collect();
        assert_eq!(fields.len(), SLOT_COUNT);
        fields[0].focus();
        fields[0].type_text("10.0.0.7");
        h.run();
        assert!(h.state().actions.is_empty(), "{:?}", h.state().actions);
        h.key_press(egui::Key::Tab);
        h.run();
        let targets: Vec<_> = h
            .state()
            .actions
            .iter()
            .filter_map(|a| match a {
                Action::Command(Command::SetVmc(settings)) => Some(settings.targets[0]),
                _ => None,
            })
            .collect();
        // (egui may lay a frame out twice: the same command twice changes nothing.)
        let wanted: Option<SocketAddr> = "10.0.0.7:39539".parse().ok();
        assert!(
            !targets.is_empty() && targets.iter().all(|t| *t == wanted),
            "{targets:?}"
        );
    }
}
