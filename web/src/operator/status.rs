//! The status panels: connected clients with their frame rates and latency; the source and the
//! recording.

use egui::{Color32, RichText};
use shared::Role;
use shared::protocol::Access;
use shared::show::Command;

use super::source::duration;
use super::{Action, NOT_TRACKING_RED, OperatorView};
use crate::texts::{Texts, tr};

/// Everyone connected to the bridge: a table where it fits, a block per client on a phone.
pub fn clients_ui(ui: &mut egui::Ui, view: &OperatorView) {
    let texts = &view.texts;
    let Some(status) = &view.status else {
        ui.label(tr!(texts, "clients-none-yet"));
        return;
    };
    if view.access != Some(Access::Control) {
        ui.label(tr!(
            texts,
            "clients-count-only",
            count = status.clients_total
        ));
        door_ui(ui, texts, &status.door);
        return;
    }
    let rows: Vec<ClientRow> = status
        .clients
        .iter()
        .map(|c| ClientRow::new(texts, c))
        .collect();
    // The table needs 760 points with the plainest roles; a stage's output name widens its
    // role column by about 10 points a letter.
    let longest_role = rows
        .iter()
        .map(|r| r.role.chars().count())
        .max()
        .unwrap_or(0);
    let dashboard = tr!(texts, "role-dashboard").chars().count();
    let table_width = 760.0 + 10.0 * longest_role.saturating_sub(dashboard) as f32;
    if ui.available_width() >= table_width {
        clients_table_ui(ui, texts, &rows);
    } else {
        for row in &rows {
            ui.label(RichText::new(&row.name).strong());
            ui.label(format!("{} · {}", row.role, row.access));
            ui.label(tr!(
                texts,
                "client-figures",
                drawn = row.drawn.as_str(),
                received = row.received.as_str(),
                latency = row.latency.as_str(),
                skipped = row.skipped.as_str()
            ));
            ui.separator();
        }
    }
    let unlisted = (status.clients_total as usize).saturating_sub(status.clients.len());
    if unlisted > 0 {
        ui.label(tr!(texts, "clients-unlisted", count = unlisted));
    }
    door_ui(ui, texts, &status.door);
    // What a stage could not do as asked (a model it cannot draw), where the operator looks.
    for client in &status.clients {
        for problem in client.stats.iter().flat_map(|s| &s.problems) {
            let text = format!("{}: {problem}", client.name);
            ui.label(RichText::new(text).color(NOT_TRACKING_RED));
        }
    }
}

/// The bridge's door: connections open against its limit, and what it refused since it
/// started (a crowd, or an attack, shows here before anyone is locked out). Red once the
/// connections near the limit.
fn door_ui(ui: &mut egui::Ui, texts: &Texts, door: &shared::protocol::DoorStatus) {
    let line = tr!(
        texts,
        "door",
        open = door.open,
        limit = door.limit,
        refused = door.connections_refused,
        commands_refused = door.commands_refused
    );
    let crowded = door.limit > 0 && door.open * 5 >= door.limit * 4;
    if crowded {
        ui.label(RichText::new(line).color(NOT_TRACKING_RED));
    } else {
        ui.label(line);
    }
}

/// One client's figures as the panel prints them.
struct ClientRow {
    name: String,
    /// Its role, and the output a stage shows.
    role: String,
    access: String,
    drawn: String,
    received: String,
    latency: String,
    skipped: String,
}

impl ClientRow {
    fn new(texts: &Texts, client: &shared::protocol::ClientSummary) -> Self {
        let stats = client.stats.as_ref();
        let backend = stats.and_then(|s| s.backend.as_deref()).unwrap_or("");
        let figure = |f: &dyn Fn(&shared::protocol::ClientStats) -> String| {
            stats.map_or_else(|| "–".to_owned(), f)
        };
        Self {
            name: client.name.clone(),
            role: {
                let role = match client.role {
                    Role::Stage => tr!(texts, "role-stage"),
                    Role::Operator => tr!(texts, "role-dashboard"),
                    Role::Preview => tr!(texts, "role-preview"),
                    Role::Camera => tr!(texts, "role-camera"),
                    Role::Other => tr!(texts, "role-other"),
                };
                match stats.and_then(|s| s.output.as_deref()) {
                    Some(output) => format!("{role} {output}"),
                    None => role,
                }
            },
            access: match client.access {
                Access::Control => tr!(texts, "access-control"),
                Access::Watch => tr!(texts, "access-watch"),
            },
            drawn: figure(&|s| format!("{:.0} {backend}", s.frames_drawn_per_s)),
            received: figure(&|s| format!("{:.0}", s.frames_received_per_s)),
            // A stage's sensor-to-screen latency where it measured one (it needs the bridge's
            // clock), else how old the newest frame was when drawn.
            latency: figure(&|s| match (s.sensor_to_screen_ms, s.timing) {
                (Some(ms), Some(timing)) => format!("{ms:.0} ms {}", timing.name()),
                (Some(ms), None) => format!("{ms:.0} ms"),
                _ => format!("{:.0} ms", s.newest_frame_age_ms),
            }),
            skipped: client.frames_skipped.to_string(),
        }
    }
}

fn clients_table_ui(ui: &mut egui::Ui, texts: &Texts, rows: &[ClientRow]) {
    egui::Grid::new("clients")
        .striped(true)
        .spacing(egui::vec2(18.0, 10.0))
        .show(ui, |ui| {
            for (column, title) in [
                tr!(texts, "clients-client"),
                tr!(texts, "clients-role"),
                tr!(texts, "clients-access"),
                tr!(texts, "clients-drawn"),
                tr!(texts, "clients-received"),
                tr!(texts, "clients-latency"),
                tr!(texts, "clients-skipped"),
            ]
            .into_iter()
            .enumerate()
            {
                let header = ui.label(RichText::new(title).strong());
                if column == 5 {
                    header.on_hover_text(tr!(texts, "clients-latency-hint"));
                }
            }
            ui.end_row();
            for row in rows {
                for cell in [
                    row.name.as_str(),
                    row.role.as_str(),
                    row.access.as_str(),
                    &row.drawn,
                    &row.received,
                    &row.latency,
                    &row.skipped,
                ] {
                    ui.label(cell);
                }
                ui.end_row();
            }
        });
}

/// Record start/stop first (it must be at hand during a show), then what feeds the stage, then
/// the libraries' uploads.
pub fn source_ui(ui: &mut egui::Ui, view: &OperatorView, actions: &mut Vec<Action>) {
    let texts = &view.texts;
    let recording = view.show.as_ref().and_then(|s| s.recording.as_ref());
    ui.add_enabled_ui(view.can_control(), |ui| match recording {
        Some(take) => {
            let elapsed_s = view
                .now_unix_micros
                .saturating_sub(take.started_unix_micros)
                / 1_000_000;
            ui.label(
                RichText::new(tr!(
                    texts,
                    "rec-recording",
                    file = take.file.as_str(),
                    duration = duration(elapsed_s)
                ))
                .size(20.0)
                .color(Color32::from_rgb(230, 60, 60)),
            );
            if ui
                .button(RichText::new(tr!(texts, "rec-stop")).size(20.0))
                .clicked()
            {
                actions.push(Action::Command(Command::StopRecording));
            }
        }
        None => {
            ui.label(tr!(texts, "rec-not-recording"));
            if ui
                .button(RichText::new(tr!(texts, "rec-start")).size(20.0))
                .clicked()
            {
                actions.push(Action::Command(Command::StartRecording));
            }
        }
    });
    ui.separator();
    super::source::source_ui(ui, view, actions);
    ui.separator();
    super::section_ui(ui, tr!(texts, "libraries-title"), "libraries", |ui| {
        libraries_ui(ui, view, actions);
    });
    ui.separator();
    super::section_ui(ui, tr!(texts, "outputs-title"), "outputs", |ui| {
        super::outputs::outputs_ui(ui, view, actions);
    });
    ui.separator();
    super::section_ui(ui, tr!(texts, "osc-in-title"), "osc-in", |ui| {
        super::outputs::cues_ui(ui, view, actions);
    });
}

/// The uploads and the libraries' files.
fn libraries_ui(ui: &mut egui::Ui, view: &OperatorView, actions: &mut Vec<Action>) {
    let texts = &view.texts;
    ui.add_enabled_ui(view.can_set_up(), |ui| {
        let models = view.show.as_ref().map_or(0, |s| s.models.len());
        ui.label(tr!(texts, "upload-models", count = models));
        if ui
            .button(RichText::new(tr!(texts, "upload-model")).size(20.0))
            .clicked()
        {
            actions.push(Action::UploadModel);
        }
        ui.label(tr!(texts, "upload-recordings"));
        if ui
            .button(RichText::new(tr!(texts, "upload-recording")).size(20.0))
            .clicked()
        {
            actions.push(Action::UploadTake);
        }
        if let Some(show) = &view.show {
            super::library::library_ui(ui, &view.texts, show, actions);
        }
    });
}

#[cfg(test)]
mod tests {
    use egui_kittest::kittest::Queryable as _;
    use shared::protocol::{BridgeStatus, ClientStats, ClientSummary};
    use shared::show::RecordingStatus;
    use shared::source::SourceChoice;

    use super::super::Panel;
    use super::super::test_support::{harness, live_view, quiet_status};
    use super::*;

    /// A take of 30 s in the listing, with the nodes whose streams it kept.
    fn take_info(name: &str, node_streams: &[&str]) -> shared::source::TakeInfo {
        shared::source::TakeInfo {
            name: name.to_owned(),
            size_bytes: 1000,
            frames: 900,
            duration_s: 30.0,
            problem: None,
            node_streams: node_streams.iter().map(|n| (*n).to_owned()).collect(),
        }
    }

    #[test]
    fn clients_are_listed_with_their_rates() {
        let mut view = live_view();
        view.status = Some(BridgeStatus {
            uptime_s: 3725.0,
            clients: vec![ClientSummary {
                id: 1,
                role: Role::Stage,
                name: "Projector".to_owned(),
                access: Access::Watch,
                connected_s: 10.0,
                stats: Some(ClientStats {
                    frames_drawn_per_s: 59.6,
                    frames_received_per_s: 30.0,
                    newest_frame_age_ms: 41.0,
                    reconnects: 0,
                    backend: Some("WebGPU".to_owned()),
                    problems: vec!["Slot 2: bad.glb cannot be shown".to_owned()],
                    sensor_to_screen_ms: Some(52.0),
                    timing: Some(shared::protocol::StageTiming::Predict),
                    output: None,
                }),
                frames_skipped: 3,
            }],
            ..quiet_status()
        });
        let h = harness(view.clone(), Panel::Clients, egui::vec2(1024.0, 768.0));
        for text in [
            "Projector",
            "stage",
            "watches only",
            "60 WebGPU",
            "52 ms predict",
            "Projector: Slot 2: bad.glb cannot be shown",
            "Connections: 2 of 1024 open · 0 refused · 0 commands refused",
        ] {
            assert!(h.query_by_label(text).is_some(), "{text}");
        }
        let h = harness(view, Panel::Source, egui::vec2(1024.0, 768.0));
        assert!(h.query_by_label("Bridge up for 1:02:05").is_some());
    }

    #[test]
    fn recording_and_the_takes_are_in_reach_on_a_tablet_without_scrolling() {
        use shared::source::{SensorKind, SensorReport};
        let mut view = live_view();
        // What a Linux bridge without sensors reports: a line and a row of controls each.
        if let Some(status) = view.status.as_mut() {
            status.sensors = [
                (
                    SensorKind::Kinect2,
                    "the Kinect for Windows SDK 2.0 runs only on Windows",
                ),
                (
                    SensorKind::AzureKinect,
                    "the Azure Kinect Sensor SDK (or Orbbec's K4A wrapper) is not installed",
                ),
            ]
            .map(|(kind, detail)| SensorReport {
                kind,
                runnable: false,
                available: false,
                devices: Vec::new(),
                detail: detail.to_owned(),
                said: None,
            })
            .to_vec();
        }
        if let Some(show) = view.show.as_mut() {
            show.takes = vec![take_info("crowd.take", &[])];
        }
        let h = harness(view, Panel::Source, egui::vec2(1024.0, 768.0));
        // With a row to spare: the page's own layout adds a line or two to this one.
        for label in ["Start recording", "Replay crowd.take"] {
            let bottom = h.get_by_label(label).rect().max.y;
            assert!(bottom < 768.0 - 48.0, "{label} ends at {bottom} points");
        }
    }

    /// Regression (issue 29): the take being recorded was offered for replay.
    #[test]
    fn the_take_being_recorded_is_not_offered_for_replay() {
        let mut view = live_view();
        if let Some(show) = view.show.as_mut() {
            show.takes = vec![take_info("act 1.take", &[]), take_info("act 2.take", &[])];
            show.recording = Some(RecordingStatus {
                file: "act 2.take".to_owned(),
                started_unix_micros: 1,
            });
        }
        let mut h = harness(view, Panel::Source, egui::vec2(1024.0, 2400.0));
        h.run();
        assert!(
            h.query_by_label("recording now: replay it once it is stopped")
                .is_some()
        );
        h.get_by_label("Replay act 1.take").click();
        h.get_by_label("Replay act 2.take").click();
        h.run();
        let replays: Vec<&Action> = h
            .state()
            .actions
            .iter()
            .filter(|a| matches!(a, Action::Command(Command::SetSource(_))))
            .collect();
        assert_eq!(
            replays,
            [&Action::Command(Command::SetSource(SourceChoice::Take {
                file: "act 1.take".to_owned(),
                speed: 1.0,
                looped: true,
            }))]
        );
    }

    #[test]
    fn a_takes_performer_is_downloaded_as_bvh_or_glb() {
        let mut view = live_view();
        if let Some(show) = view.show.as_mut() {
            show.takes = vec![take_info("act 1.take", &[])];
        }
        let mut h = harness(view, Panel::Source, egui::vec2(1024.0, 2400.0));
        h.run();
        h.get_by_label("BVH 2").click();
        h.run();
        h.get_by_label("GLB 3").click();
        h.run();
        let downloads: Vec<&String> = h
            .state()
            .actions
            .iter()
            .filter_map(|a| match a {
                Action::Download(path) => Some(path),
                _ => None,
            })
            .collect();
        assert!(
            downloads.contains(&&"/api/takes/act%201.take/slot2.bvh".to_owned())
                && downloads.contains(&&"/api/takes/act%201.take/slot3.glb".to_owned())
                && downloads
                    .iter()
                    .all(|p| p.ends_with("slot2.bvh") || p.ends_with("slot3.glb")),
            "{downloads:?}"
        );
    }

    #[test]
    fn a_fused_rehearsal_is_fused_again_from_its_take_row() {
        let mut view = live_view();
        if let Some(show) = view.show.as_mut() {
            show.takes = vec![take_info("act 1.take", &["front", "left"])];
        }
        let mut h = harness(view, Panel::Source, egui::vec2(1024.0, 2400.0));
        h.run();
        assert!(h.get_by_label("Fuse again").rect().height() >= 44.0);
        h.get_by_label("Fuse again").click();
        h.run();
        assert_eq!(
            h.state().actions,
            vec![Action::Command(Command::FuseAgain {
                take: "act 1.take".to_owned()
            })]
        );
    }

    #[test]
    fn the_operator_puts_a_camera_on_a_slot() {
        use shared::camera::CameraMount;
        let mut view = live_view();
        if let Some(show) = view.show.as_mut() {
            show.source = SourceChoice::Cameras {
                mount: CameraMount::default(),
                slots: Default::default(),
            };
        }
        let mut status = quiet_status();
        {
            status.clients.push(ClientSummary {
                id: 9,
                role: Role::Camera,
                name: "squats".to_owned(),
                access: Access::Control,
                connected_s: 5.0,
                stats: Some(ClientStats {
                    frames_drawn_per_s: 14.2,
                    ..ClientStats::default()
                }),
                frames_skipped: 0,
            });
        }
        view.status = Some(status);
        let mut h = harness(view, Panel::Source, egui::vec2(1024.0, 1600.0));
        h.get_by_label("squats: 14.2 pictures/s").click();
        h.run();
        h.get_by_label("slot 3").click();
        h.run();
        let mut slots: shared::camera::CameraSlots = Default::default();
        slots[2] = Some("squats".to_owned());
        assert_eq!(
            h.state().actions,
            vec![Action::Command(Command::SetSource(SourceChoice::Cameras {
                mount: CameraMount::default(),
                slots,
            }))]
        );
    }

    #[test]
    fn the_cameras_are_measured_from_the_source_panel_and_it_says_how_it_went() {
        use shared::camera::{CameraMount, MeasureStatus, MountMeasure};
        let mut view = live_view();
        if let Some(show) = view.show.as_mut() {
            show.source = SourceChoice::Cameras {
                mount: CameraMount::default(),
                slots: Default::default(),
            };
        }
        let mut h = harness(view.clone(), Panel::Source, egui::vec2(1024.0, 1600.0));
        h.get_by_label("Measure: stand still 3 s").click();
        h.run();
        assert_eq!(
            h.state().actions,
            vec![Action::Command(Command::MeasureCameras(
                MountMeasure::default()
            ))]
        );
        for (status, says) in [
            (
                MeasureStatus::Measuring,
                "measuring: stand still…".to_owned(),
            ),
            (
                MeasureStatus::Measured(CameraMount {
                    height_m: 1.1,
                    tilt_down_deg: 12.34,
                    vertical_fov_deg: 48.6,
                }),
                "measured: tilt 12.3° down, field of view 49°".to_owned(),
            ),
            (
                MeasureStatus::Failed("the person moved".to_owned()),
                "not measured: the person moved".to_owned(),
            ),
        ] {
            if let Some(show) = view.show.as_mut() {
                show.camera_measure = Some(status);
            }
            let h = harness(view.clone(), Panel::Source, egui::vec2(1024.0, 1600.0));
            assert!(h.query_by_label(&says).is_some(), "{says}");
        }
    }

    #[test]
    fn recording_starts_and_stops() {
        // At the top of the panel: in reach on a tablet without scrolling.
        let mut h = harness(live_view(), Panel::Source, egui::vec2(1024.0, 768.0));
        h.get_by_label("Start recording").click();
        h.run();
        assert_eq!(
            h.state().actions,
            vec![Action::Command(Command::StartRecording)]
        );
        // The uploads come after the sources (the page scrolls to them).
        let mut h = harness(live_view(), Panel::Source, egui::vec2(1024.0, 1600.0));
        h.get_by_label("Upload a model…").click();
        h.run();
        assert_eq!(h.state().actions, vec![Action::UploadModel]);
        let mut view = live_view();
        if let Some(show) = view.show.as_mut() {
            show.recording = Some(RecordingStatus {
                file: "take-2026-12-12-103144.take".to_owned(),
                started_unix_micros: 1_000_000,
            });
        }
        view.now_unix_micros = 66_000_000;
        let mut h = harness(view, Panel::Source, egui::vec2(1024.0, 768.0));
        assert!(
            h.query_by_label("REC  Recording take-2026-12-12-103144.take (0:01:05)")
                .is_some()
        );
        h.get_by_label("Stop recording").click();
        h.run();
        assert_eq!(
            h.state().actions,
            vec![Action::Command(Command::StopRecording)]
        );
    }

    #[test]
    fn a_recording_the_disk_stopped_is_said_on_every_panel() {
        let reason = "recording to take-1.take stopped: No space left on device (os error 28); \
                      the take keeps 1234 frames (41.1 s)";
        let mut view = live_view();
        if let Some(show) = view.show.as_mut() {
            show.recording_failed = Some(reason.to_owned());
        }
        for panel in [Panel::Source, Panel::Slots, Panel::Clients] {
            let h = harness(view.clone(), panel, egui::vec2(1024.0, 768.0));
            assert!(
                h.query_by_label(&format!("RECORDING STOPPED: {reason}."))
                    .is_some(),
                "{panel:?}"
            );
        }
    }
}
