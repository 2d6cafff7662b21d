//! The settings panels: filters (with the live jitter and lag readout) and tracking, and the
//! calibration. Each edit sends the whole settings block; the bridge checks the ranges again.

use egui::{RichText, Slider};
use shared::filter::{FilterSettings, PositionFilterKind};
use shared::show::{CalibrationSettings, Command};
use shared::track::{TrackPolicy, TrackSettings};

use super::{Action, OperatorView};
use crate::texts::{Texts, tr};

/// Filter kind, its parameters, the readout, and the tracking rule.
pub fn filters_ui(ui: &mut egui::Ui, view: &OperatorView, actions: &mut Vec<Action>) {
    let show = view.show.clone().unwrap_or_default();
    let texts = &view.texts;
    readout_ui(ui, view);
    ui.add_enabled_ui(view.can_set_up(), |ui| {
        let mut filter = show.filter;
        filter_settings_ui(ui, texts, &mut filter);
        if filter != show.filter {
            actions.push(Action::Command(Command::SetFilter(filter)));
        }
        ui.separator();
        let mut track = show.track;
        track_settings_ui(ui, texts, &mut track);
        if track != show.track {
            actions.push(Action::Command(Command::SetTrack(track)));
        }
    });
}

fn readout_ui(ui: &mut egui::Ui, view: &OperatorView) {
    let texts = &view.texts;
    let text = match view.status.as_ref().and_then(|s| s.filter) {
        Some(r) => tr!(
            texts,
            "filter-live",
            raw_mm = texts.decimal(f64::from(r.raw_jitter_mm), 1),
            filtered_mm = texts.decimal(f64::from(r.jitter_mm), 1),
            lag_ms = format!("{:.0}", r.lag_ms)
        ),
        None => tr!(texts, "filter-live-none"),
    };
    ui.label(RichText::new(text).size(20.0).strong());
}

fn filter_settings_ui(ui: &mut egui::Ui, texts: &Texts, filter: &mut FilterSettings) {
    ui.label(
        RichText::new(tr!(texts, "filter-title"))
            .size(20.0)
            .strong(),
    );
    ui.horizontal_wrapped(|ui| {
        for (kind, label) in [
            (PositionFilterKind::None, tr!(texts, "filter-none")),
            (
                PositionFilterKind::MovingAverage,
                tr!(texts, "filter-average"),
            ),
            (PositionFilterKind::Holt, tr!(texts, "filter-holt")),
            (PositionFilterKind::OneEuro, tr!(texts, "filter-one-euro")),
        ] {
            ui.selectable_value(&mut filter.kind, kind, label);
        }
    });
    match filter.kind {
        PositionFilterKind::None => {
            ui.label(tr!(texts, "filter-none-note"));
        }
        PositionFilterKind::MovingAverage => {
            slider_row(
                ui,
                tr!(texts, "filter-frames-averaged"),
                Slider::new(&mut filter.moving_average_frames, 1..=30),
            );
        }
        PositionFilterKind::Holt => {
            let holt = &mut filter.holt;
            slider_row(
                ui,
                tr!(texts, "filter-smoothing"),
                Slider::new(&mut holt.smoothing, 0.0..=0.99),
            );
            slider_row(
                ui,
                tr!(texts, "filter-correction"),
                Slider::new(&mut holt.correction, 0.0..=1.0),
            );
            slider_row(
                ui,
                tr!(texts, "filter-prediction"),
                Slider::new(&mut holt.prediction, 0.0..=3.0),
            );
            slider_row(
                ui,
                tr!(texts, "filter-jitter-radius"),
                Slider::new(&mut holt.jitter_radius_m, 0.0..=0.2),
            );
            slider_row(
                ui,
                tr!(texts, "filter-max-deviation"),
                Slider::new(&mut holt.max_deviation_radius_m, 0.0..=0.5),
            );
        }
        PositionFilterKind::OneEuro => {
            let one_euro = &mut filter.one_euro;
            slider_row(
                ui,
                tr!(texts, "filter-steadiness"),
                Slider::new(&mut one_euro.min_cutoff_hz, 0.05..=10.0).logarithmic(true),
            );
            slider_row(
                ui,
                tr!(texts, "filter-speed"),
                Slider::new(&mut one_euro.beta_hz_per_m_s, 0.0..=50.0),
            );
        }
    }
    slider_row(
        ui,
        tr!(texts, "filter-guessed"),
        Slider::new(&mut filter.inferred_factor, 1.0..=10.0),
    );
    slider_row(
        ui,
        tr!(texts, "filter-outlier"),
        Slider::new(&mut filter.outlier_jump_m, 0.0..=1.0),
    );
}

fn track_settings_ui(ui: &mut egui::Ui, texts: &Texts, track: &mut TrackSettings) {
    ui.label(RichText::new(tr!(texts, "track-title")).size(20.0).strong());
    ui.horizontal_wrapped(|ui| {
        ui.selectable_value(
            &mut track.policy,
            TrackPolicy::Default,
            tr!(texts, "track-hold"),
        );
        ui.selectable_value(
            &mut track.policy,
            TrackPolicy::Seed,
            tr!(texts, "track-seed"),
        );
    });
    if track.policy == TrackPolicy::Default {
        slider_row(
            ui,
            tr!(texts, "track-grace"),
            Slider::new(&mut track.grace_s, 0.0..=10.0),
        );
        slider_row(
            ui,
            tr!(texts, "track-reid"),
            Slider::new(&mut track.reid_radius_m, 0.0..=3.0),
        );
    }
    slider_row(
        ui,
        tr!(texts, "track-fade-in"),
        Slider::new(&mut track.fade_in_s, 0.0..=3.0),
    );
    slider_row(
        ui,
        tr!(texts, "track-fade-out"),
        Slider::new(&mut track.fade_out_s, 0.0..=3.0),
    );
}

/// A slider with its label: beside it where there is room, above it on a narrow screen (a
/// phone), so neither reaches past the edge.
pub(super) fn slider_row(
    ui: &mut egui::Ui,
    label: impl Into<egui::WidgetText>,
    slider: Slider<'_>,
) {
    let label = label.into();
    // The rail, its value box, and the label as it is written.
    let label_width = label
        .clone()
        .into_galley(
            ui,
            Some(egui::TextWrapMode::Extend),
            f32::INFINITY,
            egui::TextStyle::Body,
        )
        .size()
        .x;
    let beside = ui.spacing().slider_width + 130.0 + label_width;
    if ui.available_width() >= beside.max(ui.spacing().slider_width + 330.0) {
        ui.add(slider.text(label));
        return;
    }
    let label = ui.label(label);
    // What the slider's value box and spacing take beside the rail.
    let rail = (ui.available_width() - 110.0).max(80.0);
    ui.scope(|ui| {
        ui.spacing_mut().slider_width = rail;
        ui.add(slider).labelled_by(label.id);
    });
}

/// Sensor height and tilt from the floor plane, yaw, offset, mirror.
pub fn calibration_ui(ui: &mut egui::Ui, view: &OperatorView, actions: &mut Vec<Action>) {
    let show = view.show.clone().unwrap_or_default();
    let before = show.calibration;
    let mut calibration = before;
    let texts = &view.texts;
    let measured = match view.status.as_ref().and_then(|s| s.sensor) {
        Some(s) => {
            let height_m = texts.decimal(f64::from(s.height_m), 2);
            let tilt_deg = texts.decimal(f64::from(s.tilt_deg.abs()), 1);
            let roll_deg = texts.decimal(f64::from(s.roll_deg), 1);
            if s.tilt_deg >= 0.0 {
                tr!(
                    texts,
                    "calibration-measured-down",
                    height_m = height_m,
                    tilt_deg = tilt_deg,
                    roll_deg = roll_deg
                )
            } else {
                tr!(
                    texts,
                    "calibration-measured-up",
                    height_m = height_m,
                    tilt_deg = tilt_deg,
                    roll_deg = roll_deg
                )
            }
        }
        None => tr!(texts, "calibration-no-floor"),
    };
    ui.label(RichText::new(measured).size(20.0));
    ui.add_enabled_ui(view.can_set_up(), |ui| {
        ui.checkbox(
            &mut calibration.use_floor_plane,
            tr!(texts, "calibration-use-floor"),
        );
        ui.add_enabled_ui(!calibration.use_floor_plane, |ui| {
            slider_row(
                ui,
                tr!(texts, "calibration-height"),
                Slider::new(&mut calibration.sensor_height_m, 0.0..=3.0),
            );
        });
        slider_row(
            ui,
            tr!(texts, "calibration-yaw"),
            Slider::new(&mut calibration.yaw_deg, -180.0..=180.0),
        );
        let axes = [
            tr!(texts, "calibration-offset-x"),
            tr!(texts, "calibration-offset-y"),
            tr!(texts, "calibration-offset-z"),
        ];
        for (axis, value) in axes.into_iter().zip(calibration.offset_m.iter_mut()) {
            slider_row(ui, axis, Slider::new(value, -5.0..=5.0));
        }
        ui.checkbox(&mut calibration.mirror, tr!(texts, "calibration-mirror"));
        // Every turn and shift measured for this stage, gone: held, never a tap.
        if super::hold::hold_button(ui, texts, true, &tr!(texts, "calibration-hold-to-reset")) {
            calibration = CalibrationSettings::default();
        }
    });
    if calibration != before {
        actions.push(Action::Command(Command::SetCalibration(calibration)));
    }
}

#[cfg(test)]
mod tests {
    use egui_kittest::kittest::Queryable as _;
    use shared::protocol::{BridgeStatus, FilterReadout};

    use super::super::Panel;
    use super::super::test_support::{harness, live_view, quiet_status};
    use super::*;

    #[test]
    fn the_readout_shows_and_a_filter_choice_is_sent() {
        let mut view = live_view();
        view.status = Some(BridgeStatus {
            filter: Some(FilterReadout {
                raw_jitter_mm: 6.04,
                jitter_mm: 1.26,
                lag_ms: 17.4,
            }),
            sensor: Some(shared::protocol::SensorPlacement {
                height_m: 1.32,
                tilt_deg: 8.14,
                roll_deg: -0.4,
            }),
            ..quiet_status()
        });
        let h = harness(view.clone(), Panel::Calibration, egui::vec2(1024.0, 768.0));
        assert!(
            h.query_by_label(
                "Measured from the floor: sensor 1.32 m high, tilted 8.1° down, roll -0.4°"
            )
            .is_some()
        );
        let mut h = harness(view, Panel::Filters, egui::vec2(1024.0, 768.0));
        assert!(
            h.query_by_label("Live: jitter 6.0 mm raw, 1.3 mm filtered · lag 17 ms")
                .is_some()
        );
        h.get_by_label("Moving average").click();
        h.run();
        let expected = FilterSettings {
            kind: PositionFilterKind::MovingAverage,
            ..FilterSettings::default()
        };
        assert_eq!(
            h.state().actions,
            vec![Action::Command(Command::SetFilter(expected))]
        );
    }

    #[test]
    fn calibration_toggles_are_sent_whole() {
        let mut h = harness(live_view(), Panel::Calibration, egui::vec2(768.0, 1024.0));
        h.get_by_label("Mirror (performers see themselves)").click();
        h.run();
        let expected = CalibrationSettings {
            mirror: true,
            ..CalibrationSettings::default()
        };
        assert_eq!(
            h.state().actions,
            vec![Action::Command(Command::SetCalibration(expected))]
        );
    }
}
