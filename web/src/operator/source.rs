//! The source panel: what feeds the stage and how it stands, the replay's transport, and the
//! choice of source: the demo, the sensors the bridge found (with why the others cannot be
//! used), and the recordings in the takes folder (with an upload).

use egui::{Color32, RichText};
use shared::protocol::BridgeStatus;
use shared::show::{Command, ShowState};
use shared::source::{
    ProcessingMode, ReplayProgress, SensorKind, SensorReport, SourceChoice, SourceHealth,
    SourceState, Transport,
};

use super::settings::slider_row;
use super::{Action, NOT_TRACKING_RED, OperatorView, TRACKING_GREEN};
use crate::texts::{Texts, tr};

/// The source now, the replay's controls and the choice of source.
pub fn source_ui(ui: &mut egui::Ui, view: &OperatorView, actions: &mut Vec<Action>) {
    let texts = &view.texts;
    let Some(show) = view.show.as_ref() else {
        ui.label(tr!(texts, "waiting-for-show"));
        return;
    };
    match &view.status {
        Some(status) => health_ui(ui, texts, status),
        None => {
            ui.label(tr!(texts, "waiting-for-status"));
        }
    }
    let mut command = |c: Command| actions.push(Action::Command(c));
    // The replay's transport runs the show; choosing the source is setup.
    ui.add_enabled_ui(view.can_control(), |ui| {
        let progress = view
            .status
            .as_ref()
            .and_then(|s| s.source.replay)
            .filter(|_| show.source.playback().is_some());
        if let Some(progress) = progress {
            transport_ui(ui, texts, &show.source, &progress, &mut command);
        }
    });
    ui.separator();
    // The tab's reason to be: never folded away.
    ui.add_enabled_ui(view.can_set_up(), |ui| {
        ui.label(
            RichText::new(tr!(texts, "source-title"))
                .size(20.0)
                .strong(),
        );
        choices_ui(ui, texts, show, view.status.as_ref(), &mut command);
    });
    ui.add_enabled_ui(view.can_control(), |ui| {
        exports_ui(ui, texts, show, actions)
    });
}

/// The path of a take's download for slot `n` (counted from 1): `kind` "bvh" or "glb".
pub fn download_path(take: &str, n: usize, kind: &str) -> String {
    // Take names are plain (letters, digits, '-', '_', '.', spaces): only spaces need escaping.
    // not words: an address.
    format!("/api/takes/{}/slot{n}.{kind}", take.replace(' ', "%20"))
}

/// Each usable take's performers to download, one slot at a time: as BVH, or on the slot's
/// model as an animated GLB.
fn exports_ui(ui: &mut egui::Ui, texts: &Texts, show: &ShowState, actions: &mut Vec<Action>) {
    let usable: Vec<_> = show.takes.iter().filter(|t| t.problem.is_none()).collect();
    if usable.is_empty() {
        return;
    }
    ui.label(RichText::new(tr!(texts, "source-download")).strong());
    for take in usable {
        // not words: the file formats' names.
        for (kind, label) in [("bvh", "BVH"), ("glb", "GLB")] {
            ui.horizontal_wrapped(|ui| {
                ui.label(format!("{} {label}:", take.name));
                for n in 1..=shared::SLOT_COUNT {
                    if ui.button(format!("{label} {n}")).clicked() {
                        actions.push(Action::Download(download_path(&take.name, n, kind)));
                    }
                }
            });
        }
    }
}

fn health_ui(ui: &mut egui::Ui, texts: &Texts, status: &BridgeStatus) {
    let SourceHealth {
        name,
        state,
        restarts,
        ..
    } = &status.source;
    let name = name.as_str();
    let (text, color) = match state {
        SourceState::Starting => (tr!(texts, "source-starting", name = name), Color32::YELLOW),
        SourceState::Running => (
            tr!(
                texts,
                "source-running",
                name = name,
                rate = texts.decimal(f64::from(status.source_frames_per_s), 1),
                age_ms = format!("{:.0}", status.newest_frame_age_ms)
            ),
            TRACKING_GREEN,
        ),
        SourceState::Retrying { reason, attempt } => (
            tr!(
                texts,
                "source-retrying",
                name = name,
                attempt = *attempt,
                reason = reason.as_str()
            ),
            NOT_TRACKING_RED,
        ),
        SourceState::Ended => (tr!(texts, "source-ended", name = name), Color32::YELLOW),
    };
    ui.label(RichText::new(text).size(20.0).color(color));
    if *restarts > 0 {
        ui.label(tr!(texts, "source-restarts", count = *restarts));
    }
    ui.label(tr!(
        texts,
        "uptime",
        duration = duration(status.uptime_s as u64)
    ));
}

fn transport_ui(
    ui: &mut egui::Ui,
    texts: &Texts,
    source: &SourceChoice,
    progress: &ReplayProgress,
    command: &mut impl FnMut(Command),
) {
    ui.separator();
    let position = duration(progress.position_s as u64);
    let length = duration(progress.duration_s as u64);
    ui.label(if progress.paused {
        tr!(
            texts,
            "replay-at-paused",
            position = position,
            length = length
        )
    } else {
        tr!(texts, "replay-at", position = position, length = length)
    });
    ui.horizontal_wrapped(|ui| {
        let (label, transport) = if progress.paused {
            (tr!(texts, "replay-play"), Transport::Play)
        } else {
            (tr!(texts, "replay-pause"), Transport::Pause)
        };
        if ui.button(label).clicked() {
            command(Command::Transport(transport));
        }
        if ui.button(tr!(texts, "replay-to-start")).clicked() {
            command(Command::Transport(Transport::Seek { at_s: 0.0 }));
        }
    });
    let mut at_s = progress.position_s;
    let seek = ui.add(
        egui::Slider::new(&mut at_s, 0.0..=progress.duration_s.max(0.1))
            .show_value(false)
            .text(tr!(texts, "replay-position")),
    );
    if seek.drag_stopped() || (seek.changed() && !seek.dragged()) {
        command(Command::Transport(Transport::Seek { at_s }));
    }
    let Some((speed, looped)) = source.playback() else {
        return;
    };
    let (mut new_speed, mut new_loop) = (speed, looped);
    ui.horizontal_wrapped(|ui| {
        for preset in [0.5_f32, 1.0, 2.0, 4.0] {
            let places = usize::from(preset.fract() != 0.0);
            let label = format!("{}×", texts.decimal(f64::from(preset), places));
            ui.selectable_value(&mut new_speed, preset, label);
        }
        ui.toggle_value(&mut new_loop, tr!(texts, "replay-loop"));
    });
    if (new_speed, new_loop) != (speed, looped) {
        let with = match source.clone() {
            SourceChoice::Take { file, .. } => SourceChoice::Take {
                file,
                speed: new_speed,
                looped: new_loop,
            },
            SourceChoice::File { path, .. } => SourceChoice::File {
                path,
                speed: new_speed,
                looped: new_loop,
            },
            other => other,
        };
        command(Command::SetSource(with));
    }
}

fn choices_ui(
    ui: &mut egui::Ui,
    texts: &Texts,
    show: &ShowState,
    status: Option<&BridgeStatus>,
    command: &mut impl FnMut(Command),
) {
    let current = &show.source;
    let in_use = |choice: &SourceChoice| current.same_source(choice);
    ui.horizontal_wrapped(|ui| {
        let demo = SourceChoice::Demo { seed: 1 };
        if ui
            .add_enabled(
                !matches!(current, SourceChoice::Demo { .. }),
                egui::Button::new(tr!(texts, "source-demo")),
            )
            .clicked()
        {
            command(Command::SetSource(demo));
        }
        if matches!(current, SourceChoice::Demo { .. }) {
            ui.label(RichText::new(tr!(texts, "in-use")).color(TRACKING_GREEN));
        }
        let calm = *current == SourceChoice::CalmDemo;
        if ui
            .add_enabled(!calm, egui::Button::new(tr!(texts, "source-calm-demo")))
            .on_hover_text(tr!(texts, "source-calm-demo-hint"))
            .clicked()
        {
            command(Command::SetSource(SourceChoice::CalmDemo));
        }
        if calm {
            ui.label(RichText::new(tr!(texts, "in-use")).color(TRACKING_GREEN));
        }
    });

    let sensors = status.map_or(&[][..], |s| s.sensors.as_slice());
    for kind in [SensorKind::Kinect2, SensorKind::AzureKinect] {
        let report = sensors.iter().find(|r| r.kind == kind);
        sensor_ui(ui, texts, kind, report, current, command);
    }
    super::nodes::nodes_ui(ui, texts, show, status, command);

    ui.label(RichText::new(tr!(texts, "source-takes")).strong());
    if show.takes.is_empty() {
        ui.label(tr!(texts, "source-no-takes"));
    }
    for take in &show.takes {
        ui.horizontal_wrapped(|ui| {
            let choice = SourceChoice::Take {
                file: take.name.clone(),
                speed: 1.0,
                looped: true,
            };
            // The take being recorded is still being written: not offered until it is closed.
            let recording = show.recording.as_ref().is_some_and(|r| r.file == take.name);
            let usable = take.problem.is_none() && !in_use(&choice) && !recording;
            if ui
                .add_enabled(
                    usable,
                    egui::Button::new(tr!(texts, "source-replay", name = take.name.as_str())),
                )
                .clicked()
            {
                command(Command::SetSource(choice.clone()));
            }
            match &take.problem {
                _ if recording => {
                    ui.label(
                        RichText::new(tr!(texts, "source-take-recording")).color(NOT_TRACKING_RED),
                    );
                }
                Some(problem) => {
                    ui.label(RichText::new(problem).color(NOT_TRACKING_RED));
                }
                None if in_use(&choice) => {
                    ui.label(RichText::new(tr!(texts, "in-use")).color(TRACKING_GREEN));
                }
                None => {
                    ui.label(tr!(
                        texts,
                        "source-take-length",
                        duration = duration(take.duration_s as u64),
                        frames = take.frames
                    ));
                }
            }
            fuse_again_ui(ui, texts, show, take, command);
        });
    }
    cameras_ui(ui, texts, show, status, command);
}

/// A take that kept its sensor nodes' streams: fuse them again with the nodes' places now, into
/// a new take beside it; and how the last fusing went.
fn fuse_again_ui(
    ui: &mut egui::Ui,
    texts: &Texts,
    show: &ShowState,
    take: &shared::source::TakeInfo,
    command: &mut impl FnMut(Command),
) {
    use shared::nodes::FuseAgainStatus;
    if take.node_streams.is_empty() {
        return;
    }
    let fusing = matches!(show.fuse_again, Some(FuseAgainStatus::Fusing { .. }));
    if ui
        .add_enabled(
            !fusing,
            egui::Button::new(tr!(texts, "fuse-again")).min_size(egui::vec2(0.0, 44.0)),
        )
        .on_hover_text(tr!(
            texts,
            "fuse-again-hint",
            nodes = take.node_streams.join(", ")
        ))
        .clicked()
    {
        command(Command::FuseAgain {
            take: take.name.clone(),
        });
    }
    match &show.fuse_again {
        Some(FuseAgainStatus::Fusing { take: t }) if *t == take.name => {
            ui.label(tr!(texts, "fuse-again-fusing"));
        }
        Some(FuseAgainStatus::Done {
            take: t,
            new_take,
            frames,
        }) if *t == take.name => {
            ui.label(
                RichText::new(tr!(
                    texts,
                    "fuse-again-done",
                    take = new_take.as_str(),
                    frames = *frames
                ))
                .color(TRACKING_GREEN),
            );
        }
        Some(FuseAgainStatus::Failed { take: t, why }) if *t == take.name => {
            let text = tr!(texts, "fuse-again-failed", why = why.as_str());
            ui.label(RichText::new(text).color(NOT_TRACKING_RED));
        }
        _ => {
            ui.label(tr!(
                texts,
                "fuse-again-kept",
                count = take.node_streams.len()
            ));
        }
    }
}

/// Cameras (clients with the camera role): how many are connected, and how they are mounted.
fn cameras_ui(
    ui: &mut egui::Ui,
    texts: &Texts,
    show: &ShowState,
    status: Option<&BridgeStatus>,
    command: &mut impl FnMut(Command),
) {
    let current = &show.source;
    let cameras: Vec<_> = status
        .map(|s| {
            s.clients
                .iter()
                .filter(|c| c.role == shared::Role::Camera)
                .collect()
        })
        .unwrap_or_default();
    let rates: Vec<String> = cameras
        .iter()
        .map(|c| {
            let rate = c.stats.as_ref().map_or(0.0, |s| s.frames_drawn_per_s);
            let rate = texts.decimal(f64::from(rate), 1);
            tr!(texts, "camera-rate", name = c.name.as_str(), rate = rate)
        })
        .collect();
    let detail = if rates.is_empty() {
        tr!(texts, "cameras-none")
    } else {
        rates.join(", ")
    };
    let color = if cameras.is_empty() {
        Color32::from_gray(170)
    } else {
        TRACKING_GREEN
    };
    ui.label(RichText::new(tr!(texts, "cameras", detail = detail)).color(color));
    let id = ui.scope_id().with("camera-mount");
    let chosen = matches!(current, SourceChoice::Cameras { .. });
    let mut mount = match current {
        SourceChoice::Cameras { mount, .. } => *mount,
        _ => ui.data(|d| d.get_temp(id)).unwrap_or_default(),
    };
    let slots = match current {
        SourceChoice::Cameras { slots, .. } => slots.clone(),
        _ => Default::default(),
    };
    if chosen {
        camera_slots_ui(ui, texts, &cameras, mount, &slots, command);
    }
    let before = mount;
    use shared::camera::mount_limits as limits;
    egui::CollapsingHeader::new(tr!(texts, "cameras-mount"))
        .id_salt(id)
        .default_open(chosen)
        .show(ui, |ui| {
            slider_row(
                ui,
                tr!(texts, "cameras-height"),
                egui::Slider::new(&mut mount.height_m, limits::HEIGHT_M).fixed_decimals(2),
            );
            slider_row(
                ui,
                tr!(texts, "cameras-tilt"),
                egui::Slider::new(&mut mount.tilt_down_deg, limits::TILT_DOWN_DEG)
                    .fixed_decimals(0),
            );
            slider_row(
                ui,
                tr!(texts, "cameras-fov"),
                egui::Slider::new(&mut mount.vertical_fov_deg, limits::VERTICAL_FOV_DEG)
                    .fixed_decimals(0),
            );
            if chosen {
                measure_ui(ui, texts, show, command);
            }
        });
    ui.data_mut(|d| d.insert_temp(id, mount));
    ui.horizontal_wrapped(|ui| {
        if ui
            .add_enabled(!chosen, egui::Button::new(tr!(texts, "cameras-use")))
            .clicked()
        {
            command(Command::SetSource(SourceChoice::Cameras {
                mount,
                slots: slots.clone(),
            }));
        }
        if chosen {
            ui.label(RichText::new(tr!(texts, "in-use")).color(TRACKING_GREEN));
        }
    });
    if chosen && mount != before {
        command(Command::SetSource(SourceChoice::Cameras { mount, slots }));
    }
}

/// Which camera feeds which slot: a row per camera (connected, or put on a slot), with its
/// picture rate and a choice of "any slot" (the tracker's) or one slot.
fn camera_slots_ui(
    ui: &mut egui::Ui,
    texts: &Texts,
    connected: &[&shared::protocol::ClientSummary],
    mount: shared::camera::CameraMount,
    slots: &shared::camera::CameraSlots,
    command: &mut impl FnMut(Command),
) {
    let mut names: Vec<&str> = connected.iter().map(|c| c.name.as_str()).collect();
    names.extend(slots.iter().flatten().map(String::as_str));
    names.sort_unstable();
    names.dedup();
    let label = |slot: Option<usize>| {
        slot.map_or_else(
            || tr!(texts, "cameras-any-slot"),
            |i| texts.said(&shared::library_files::FileUse::Slot(i + 1).said()),
        )
    };
    for name in names {
        let stats = connected
            .iter()
            .find(|c| c.name == name)
            .map(|c| c.stats.clone().unwrap_or_default());
        let now = slots.iter().position(|s| s.as_deref() == Some(name));
        // The camera's name and rate beside its choice (the choice's own label, so it reads
        // as one control).
        // The age is the bridge's: how old the newest picture was when it arrived.
        let says = match stats {
            Some(s) if s.newest_frame_age_ms > 0.0 => tr!(
                texts,
                "camera-rate-age",
                name = name,
                rate = texts.decimal(f64::from(s.frames_drawn_per_s), 1),
                age_ms = format!("{:.0}", s.newest_frame_age_ms)
            ),
            Some(s) => tr!(
                texts,
                "camera-rate-alone",
                name = name,
                rate = texts.decimal(f64::from(s.frames_drawn_per_s), 1)
            ),
            None => tr!(texts, "camera-not-connected", name = name),
        };
        ui.horizontal_wrapped(|ui| {
            egui::ComboBox::new(("camera-slot", name), says)
                .selected_text(label(now))
                .show_ui(ui, |ui| {
                    for choice in std::iter::once(None).chain((0..shared::SLOT_COUNT).map(Some)) {
                        if ui.selectable_label(choice == now, label(choice)).clicked()
                            && choice != now
                        {
                            command(Command::SetSource(SourceChoice::Cameras {
                                mount,
                                slots: shared::camera::assign_camera(slots, name, choice),
                            }));
                        }
                    }
                });
        });
    }
}

/// The "stand still for 3 s" helper: the bridge measures the tilt and field of view from a
/// person of known height on a mark at a known distance (the camera's height is the slider's).
fn measure_ui(
    ui: &mut egui::Ui,
    texts: &Texts,
    show: &ShowState,
    command: &mut impl FnMut(Command),
) {
    use shared::camera::{MeasureStatus, MountMeasure, measure_limits as limits};
    let id = ui.scope_id().with("camera-measure");
    let mut ask: MountMeasure = ui.data(|d| d.get_temp(id)).unwrap_or_default();
    ui.label(RichText::new(tr!(texts, "measure-how")).color(Color32::from_gray(170)));
    slider_row(
        ui,
        tr!(texts, "measure-person-height"),
        egui::Slider::new(&mut ask.person_height_m, limits::PERSON_HEIGHT_M).fixed_decimals(2),
    );
    slider_row(
        ui,
        tr!(texts, "measure-distance"),
        egui::Slider::new(&mut ask.distance_m, limits::DISTANCE_M).fixed_decimals(2),
    );
    ui.data_mut(|d| d.insert_temp(id, ask));
    let measuring = show.camera_measure == Some(MeasureStatus::Measuring);
    ui.horizontal_wrapped(|ui| {
        if ui
            .add_enabled(!measuring, egui::Button::new(tr!(texts, "measure-start")))
            .clicked()
        {
            command(Command::MeasureCameras(ask));
        }
        match &show.camera_measure {
            None => {}
            Some(MeasureStatus::Measuring) => {
                ui.label(RichText::new(tr!(texts, "measure-measuring")).color(TRACKING_GREEN));
            }
            Some(MeasureStatus::Measured(mount)) => {
                ui.label(
                    RichText::new(tr!(
                        texts,
                        "measure-done",
                        tilt_deg = texts.decimal(f64::from(mount.tilt_down_deg), 1),
                        fov_deg = format!("{:.0}", mount.vertical_fov_deg)
                    ))
                    .color(TRACKING_GREEN),
                );
            }
            Some(MeasureStatus::Failed(why)) => {
                let text = tr!(texts, "measure-failed", why = why.as_str());
                ui.label(RichText::new(text).color(NOT_TRACKING_RED));
            }
        }
    });
}

fn sensor_ui(
    ui: &mut egui::Ui,
    texts: &Texts,
    kind: SensorKind,
    report: Option<&SensorReport>,
    current: &SourceChoice,
    command: &mut impl FnMut(Command),
) {
    let detail_color = match report {
        Some(r) if r.available => TRACKING_GREEN,
        _ => Color32::from_gray(170),
    };
    let title = match kind {
        // not words: the sensors' product names.
        SensorKind::Kinect2 => "Kinect v2",
        // not words: the sensors' product names.
        SensorKind::AzureKinect => "Azure Kinect / Femto",
    };
    let detail = report.map_or_else(
        || tr!(texts, "sensor-not-looked-for"),
        |r| {
            r.said
                .as_ref()
                .map_or_else(|| r.detail.clone(), |said| texts.said(said))
        },
    );
    ui.label(RichText::new(format!("{title}: {detail}")).color(detail_color));
    let runnable = report.is_some_and(|r| r.runnable);
    ui.add_enabled_ui(runnable, |ui| {
        sensor_choice_ui(ui, texts, kind, report, current, command)
    });
}

/// A sensor's controls: "use it", and the Azure Kinect's processing and device.
fn sensor_choice_ui(
    ui: &mut egui::Ui,
    texts: &Texts,
    kind: SensorKind,
    report: Option<&SensorReport>,
    current: &SourceChoice,
    command: &mut impl FnMut(Command),
) {
    ui.horizontal_wrapped(|ui| match kind {
        SensorKind::Kinect2 => {
            let chosen = matches!(current, SourceChoice::Kinect2);
            // Chosen even when unplugged (the bridge keeps trying, and takes it when plugged
            // in), but never where it cannot run: the line above says why.
            if ui
                .add_enabled(!chosen, egui::Button::new(tr!(texts, "sensor-use-kinect2")))
                .clicked()
            {
                command(Command::SetSource(SourceChoice::Kinect2));
            }
            if chosen {
                ui.label(RichText::new(tr!(texts, "in-use")).color(TRACKING_GREEN));
            }
        }
        SensorKind::AzureKinect => {
            let id = ui.scope_id().with("azure-kinect-choice");
            let (mut processing, mut device): (ProcessingMode, u32) = match current {
                SourceChoice::AzureKinect { processing, device } => (*processing, *device),
                _ => ui
                    .data(|d| d.get_temp(id))
                    .unwrap_or((ProcessingMode::Gpu, 0)),
            };
            egui::ComboBox::new(("processing", kind as u8), tr!(texts, "sensor-processing"))
                .selected_text(processing.label())
                .show_ui(ui, |ui| {
                    for mode in ProcessingMode::ALL {
                        ui.selectable_value(&mut processing, mode, mode.label());
                    }
                });
            let devices = report.map_or(0, |r| r.devices.len()).max(1) as u32;
            egui::ComboBox::new(("device", kind as u8), tr!(texts, "sensor-device"))
                .selected_text(format!("#{device}"))
                .show_ui(ui, |ui| {
                    for index in 0..devices.max(device + 1) {
                        ui.selectable_value(&mut device, index, format!("#{index}"));
                    }
                });
            ui.data_mut(|d| d.insert_temp(id, (processing, device)));
            let choice = SourceChoice::AzureKinect { processing, device };
            let chosen = current == &choice;
            if ui
                .add_enabled(!chosen, egui::Button::new(tr!(texts, "sensor-use-this")))
                .clicked()
            {
                command(Command::SetSource(choice));
            }
            if chosen {
                ui.label(RichText::new(tr!(texts, "in-use")).color(TRACKING_GREEN));
            }
        }
    });
}

/// `h:mm:ss`.
pub fn duration(seconds: u64) -> String {
    format!(
        "{}:{:02}:{:02}",
        seconds / 3600,
        seconds / 60 % 60,
        seconds % 60
    )
}

#[cfg(test)]
mod tests {
    use egui_kittest::kittest::Queryable as _;
    use shared::said::Said;
    use shared::source::{SensorKind, SensorReport};

    use super::super::Panel;
    use super::super::test_support::{harness, live_view, quiet_status};
    use super::*;

    fn with_kinect2(runnable: bool, detail: &str, said: Option<Said>) -> OperatorView {
        let mut view = live_view();
        let mut status = quiet_status();
        status.sensors = vec![SensorReport {
            kind: SensorKind::Kinect2,
            runnable,
            available: false,
            devices: Vec::new(),
            detail: detail.to_owned(),
            said,
        }];
        view.status = Some(status);
        view
    }

    #[test]
    fn a_sensor_that_cannot_run_here_says_why_and_cannot_be_chosen() {
        let why = "the Kinect for Windows SDK 2.0 runs only on Windows";
        let said = Some(shared::said!("bridge-kinect2-windows-only"));
        let mut h = harness(
            with_kinect2(false, why, said.clone()),
            Panel::Source,
            egui::vec2(1024.0, 768.0),
        );
        assert!(h.query_by_label(&format!("Kinect v2: {why}")).is_some());
        h.get_by_label("Use the Kinect v2").click();
        h.run();
        assert!(h.state().actions.is_empty(), "{:?}", h.state().actions);
        // In Estonian, the bridge's reason in Estonian.
        let mut view = with_kinect2(false, why, said);
        view.texts = Texts::new(
            crate::texts::Page::Dashboard,
            crate::texts::Language::Estonian,
        );
        let h = harness(view, Panel::Source, egui::vec2(1024.0, 768.0));
        assert!(
            h.query_by_label("Kinect v2: Kinect for Windows SDK 2.0 töötab ainult Windowsis")
                .is_some()
        );

        // Installed but unplugged: chosen, the bridge takes it when it is plugged in.
        let detail = "the SDK is installed, no Kinect v2 is plugged in";
        let mut h = harness(
            with_kinect2(true, detail, None),
            Panel::Source,
            egui::vec2(1024.0, 768.0),
        );
        h.get_by_label("Use the Kinect v2").click();
        h.run();
        assert_eq!(
            h.state().actions,
            [Action::Command(Command::SetSource(SourceChoice::Kinect2))]
        );
    }
}
