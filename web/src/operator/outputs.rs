//! The outputs beside the stage (VMC to VSeeFace, Warudo, VNyan…, OSC joints to TouchDesigner,
//! Isadora, Vuo) and the OSC cues coming in:
//! how each is doing, and its settings. A receiver's address is typed; it is sent when it reads as one (Enter or leaving
//! the field), and the bridge checks it again.

use std::net::{IpAddr, SocketAddr};

use egui::{Color32, RichText, Slider, TextEdit};
use shared::SLOT_COUNT;
use shared::control::OSC_IN_DEFAULT_PORT;
use shared::output::{
    NI_MATE_DEFAULT_PORT, OscProfile, OutputHealth, VMC_DEFAULT_PORT, VmcSettings,
};
use shared::show::Command;

use super::settings::slider_row;
use super::{Action, OperatorView};
use crate::texts::{Texts, tr};

/// The outputs section (under its title): health lines, then the VMC and OSC settings.
pub fn outputs_ui(ui: &mut egui::Ui, view: &OperatorView, actions: &mut Vec<Action>) {
    let texts = &view.texts;
    for health in view.status.iter().flat_map(|s| &s.outputs) {
        let (text, colour) = health_line(texts, health);
        ui.label(RichText::new(text).color(colour));
    }
    let Some(show) = &view.show else {
        return;
    };
    let before = show.outputs.vmc.clone();
    let mut vmc = before.clone();
    ui.add_enabled_ui(view.can_set_up(), |ui| {
        ui.checkbox(&mut vmc.enabled, tr!(texts, "vmc-send"));
        for slot in 0..SLOT_COUNT {
            target_ui(ui, texts, slot, &mut vmc.targets[slot]);
        }
        slider_row(
            ui,
            tr!(texts, "vmc-rate"),
            Slider::new(&mut vmc.max_rate_hz, VmcSettings::RATES_HZ),
        );
    });
    if vmc != before {
        actions.push(Action::Command(Command::SetVmc(vmc)));
    }

    let before = show.outputs.osc.clone();
    let mut osc = before.clone();
    ui.add_enabled_ui(view.can_set_up(), |ui| {
        ui.checkbox(&mut osc.enabled, tr!(texts, "osc-send"));
        ui.horizontal_wrapped(|ui| {
            ui.label(tr!(texts, "osc-to"));
            if let Some(parsed) = typed_field(
                ui,
                ui.make_persistent_id("osc target"),
                osc.target.map(|t| t.to_string()).unwrap_or_default(),
                &tr!(texts, "address-hint", port = NI_MATE_DEFAULT_PORT),
                &tr!(texts, "address-wrong", example = "192.168.1.20:7000"),
                |text| parse_address(text, NI_MATE_DEFAULT_PORT),
            ) {
                osc.target = parsed;
            }
        });
        ui.horizontal_wrapped(|ui| {
            for profile in OscProfile::ALL {
                ui.radio_value(&mut osc.profile, profile, osc_profile(texts, profile));
            }
        });
        slider_row(
            ui,
            tr!(texts, "osc-rate"),
            Slider::new(&mut osc.max_rate_hz, VmcSettings::RATES_HZ),
        );
    });
    if osc != before {
        actions.push(Action::Command(Command::SetOscOut(osc)));
    }
}

/// "VMC: 60 packets/s · 2 errors (the last: …)", coloured by how it goes.
pub fn health_line(texts: &Texts, health: &OutputHealth) -> (String, Color32) {
    let name = health.name.as_str();
    if !health.enabled {
        return (tr!(texts, "output-off", name = name), Color32::GRAY);
    }
    let rate = format!("{:.0}", health.packets_per_s);
    let mut text = tr!(texts, "output-packets", name = name, rate = rate);
    if health.errors > 0 {
        text.push_str(&tr!(texts, "output-errors", count = health.errors));
    }
    if let Some(error) = &health.last_error {
        text.push_str(&tr!(texts, "output-last-error", error = error.as_str()));
    }
    let colour = if health.last_error.is_some() {
        Color32::YELLOW
    } else {
        Color32::from_rgb(46, 190, 80)
    };
    (text, colour)
}

/// A field that keeps what is typed until it is left (Enter, Tab, a tap elsewhere), then gives
/// what it reads as; while it does not read, `wrong` says what it should be. `current` is the
/// value in the show now (another dashboard may change it while nobody types here).
fn typed_field<T>(
    ui: &mut egui::Ui,
    id: egui::Id,
    current: String,
    hint: &str,
    wrong: &str,
    parse: impl Fn(&str) -> Result<T, ()>,
) -> Option<T> {
    // What is being typed, and the value it started from.
    let (mut origin, mut text) = ui
        .data_mut(|d| d.get_temp::<(String, String)>(id))
        .unwrap_or_else(|| (current.clone(), current.clone()));
    let editing = ui.memory(|m| m.has_focus(id.with("field")));
    if origin != current && !editing {
        (origin, text) = (current.clone(), current.clone());
    }
    let field = ui.add(
        TextEdit::singleline(&mut text)
            .id(id.with("field"))
            .hint_text(hint)
            .min_size(egui::vec2(240.0, 44.0))
            .font(egui::TextStyle::Body),
    );
    let done = field.lost_focus();
    let parsed = parse(&text);
    if parsed.is_err() {
        ui.label(RichText::new(wrong).color(Color32::YELLOW));
    }
    ui.data_mut(|d| d.insert_temp(id, (origin, text)));
    parsed.ok().filter(|_| done)
}

/// One slot's VMC receiver.
fn target_ui(ui: &mut egui::Ui, texts: &Texts, slot: usize, target: &mut Option<SocketAddr>) {
    let id = ui.make_persistent_id(("vmc target", slot));
    ui.horizontal_wrapped(|ui| {
        ui.label(tr!(texts, "vmc-slot-to", number = slot + 1));
        if let Some(parsed) = typed_field(
            ui,
            id,
            target.map(|t| t.to_string()).unwrap_or_default(),
            &tr!(texts, "address-hint", port = VMC_DEFAULT_PORT),
            &tr!(texts, "address-wrong", example = "192.168.1.20:39539"),
            |text| parse_address(text, VMC_DEFAULT_PORT),
        ) {
            *target = parsed;
        }
    });
}

/// The OSC cues section: its health is among the outputs'; here whether cues come in, on which
/// port and from whom.
pub fn cues_ui(ui: &mut egui::Ui, view: &OperatorView, actions: &mut Vec<Action>) {
    let texts = &view.texts;
    let Some(show) = &view.show else {
        return;
    };
    let before = show.osc_in.clone();
    let mut cues = before.clone();
    ui.add_enabled_ui(view.can_set_up(), |ui| {
        ui.checkbox(&mut cues.enabled, tr!(texts, "osc-in-take"));
        ui.horizontal_wrapped(|ui| {
            ui.label(tr!(texts, "osc-in-port"));
            if let Some(port) = typed_field(
                ui,
                ui.make_persistent_id("cue port"),
                cues.port.to_string(),
                &OSC_IN_DEFAULT_PORT.to_string(),
                &tr!(texts, "osc-in-port-wrong"),
                |text| text.trim().parse::<u16>().ok().filter(|p| *p > 0).ok_or(()),
            ) {
                cues.port = port;
            }
        });
        ui.horizontal_wrapped(|ui| {
            ui.label(tr!(texts, "osc-in-senders"));
            if let Some(senders) = typed_field(
                ui,
                ui.make_persistent_id("cue senders"),
                join_senders(&cues.allowed_senders),
                "192.168.1.30, 127.0.0.1",
                &tr!(texts, "osc-in-senders-wrong"),
                parse_senders,
            ) {
                cues.allowed_senders = senders;
            }
        });
    });
    if cues != before {
        actions.push(Action::Command(Command::SetOscIn(cues)));
    }
}

/// An OSC profile's name: what it is for.
fn osc_profile(texts: &Texts, profile: OscProfile) -> String {
    match profile {
        OscProfile::NiMate => tr!(texts, "osc-profile-ni-mate"),
        OscProfile::Flat => tr!(texts, "osc-profile-flat"),
    }
}

/// The allow-list as it is typed.
fn join_senders(senders: &[IpAddr]) -> String {
    senders
        .iter()
        .map(ToString::to_string)
        .collect::<Vec<_>>()
        .join(", ")
}

/// An allow-list from what was typed: IP addresses separated by commas or spaces.
fn parse_senders(text: &str) -> Result<Vec<IpAddr>, ()> {
    text.split([',', ' '])
        .filter(|part| !part.trim().is_empty())
        .map(|part| part.trim().parse::<IpAddr>().map_err(|_| ()))
        .collect()
}

/// A receiver's address from what was typed: empty is none; a bare IP gets `default_port`.
fn parse_address(text: &str, default_port: u16) -> Result<Option<SocketAddr>, ()> {
    let text = text.trim();
    if text.is_empty() {
        return Ok(None);
    }
    if let Ok(addr) = text.parse::<SocketAddr>() {
        return Ok(Some(addr));
    }
    text.parse::<IpAddr>()
        .map(|ip| Some(SocketAddr::new(ip, default_port)))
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
        assert_eq!(parse_address("", VMC_DEFAULT_PORT), Ok(None));
        assert_eq!(
            parse_address(" 192.168.1.20 ", VMC_DEFAULT_PORT),
            Ok("192.168.1.20:39539".parse().ok())
        );
        assert_eq!(
            parse_address("10.0.0.3", NI_MATE_DEFAULT_PORT),
            Ok("10.0.0.3:7000".parse().ok())
        );
        assert_eq!(
            parse_address("[::1]:40000", VMC_DEFAULT_PORT),
            Ok("[::1]:40000".parse().ok())
        );
        assert_eq!(parse_address("stage-pc:39539", VMC_DEFAULT_PORT), Err(()));
    }

    #[test]
    fn an_allow_list_is_read_from_addresses_and_commas() {
        assert_eq!(parse_senders(""), Ok(vec![]));
        assert_eq!(
            parse_senders("192.168.1.30,  127.0.0.1 ::1"),
            Ok(vec![
                "192.168.1.30".parse().unwrap(),
                "127.0.0.1".parse().unwrap(),
                "::1".parse().unwrap()
            ])
        );
        assert_eq!(parse_senders("qlab-mac"), Err(()));
        let list = parse_senders("10.0.0.2, 10.0.0.3").unwrap();
        assert_eq!(parse_senders(&join_senders(&list)), Ok(list));
    }

    #[test]
    fn the_panel_turns_cues_on_from_a_typed_sender() {
        let mut h = harness(live_view(), Panel::Source, egui::vec2(1024.0, 2200.0));
        h.run();
        let fields: Vec<_> = h
            .get_all_by_role(egui::accesskit::Role::TextInput)
            .collect();
        // Six VMC receivers, the OSC receiver, then the cues' port and senders.
        assert_eq!(fields.len(), SLOT_COUNT + 3);
        fields[SLOT_COUNT + 2].focus();
        fields[SLOT_COUNT + 2].type_text("127.0.0.1, 10.0.0.5");
        h.run();
        h.key_press(egui::Key::Tab);
        h.run();
        let sent: Vec<_> = h
            .state()
            .actions
            .iter()
            .filter_map(|a| match a {
                Action::Command(Command::SetOscIn(settings)) => Some(settings.clone()),
                _ => None,
            })
            .collect();
        assert!(!sent.is_empty(), "{:?}", h.state().actions);
        assert_eq!(
            sent[0].allowed_senders,
            vec![
                "127.0.0.1".parse::<IpAddr>().unwrap(),
                "10.0.0.5".parse().unwrap()
            ]
        );
        h.state_mut().actions.clear();
        h.get_by_label(
            "Take cues (/kehastus/slot/1/model, /kehastus/record/start…) from the machines below",
        )
        .click();
        h.run();
        assert!(h.state().actions.iter().any(|a| matches!(
            a,
            Action::Command(Command::SetOscIn(settings)) if settings.enabled
        )));
    }

    #[test]
    fn the_panel_sends_osc_joints_in_the_flat_profile() {
        let mut h = harness(live_view(), Panel::Source, egui::vec2(1024.0, 2200.0));
        h.run();
        h.get_by_label(OscProfile::Flat.label()).click();
        h.run();
        let sent: Vec<_> = h
            .state()
            .actions
            .iter()
            .filter_map(|a| match a {
                Action::Command(Command::SetOscOut(settings)) => Some(settings.clone()),
                _ => None,
            })
            .collect();
        assert!(
            !sent.is_empty() && sent.iter().all(|s| s.profile == OscProfile::Flat),
            "{sent:?}"
        );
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
        let mut h = harness(view, Panel::Source, egui::vec2(1024.0, 1800.0));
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
        assert_eq!(fields.len(), SLOT_COUNT + 3);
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
