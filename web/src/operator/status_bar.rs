//! The status bar, on every tab and never scrolled away: the link, the source's health, REC with
//! its length, the cue on stage and the next, and each stage output's slowest screen. It turns
//! red when the stage is empty because the source failed.
//!
//! [`bar_items`] decides (pure, tested); [`status_bar_ui`] draws.

use egui::{Color32, RichText};
use shared::Role;
use shared::look::MAIN_OUTPUT;
use shared::source::SourceState;

use super::{LinkStatus, NOT_TRACKING_RED, OperatorView, TRACKING_GREEN};
use crate::texts::tr;

/// A stage drawing fewer frames a second than this is amber.
pub const AMBER_BELOW_FPS: f32 = 24.0;
/// And fewer than this red.
pub const RED_BELOW_FPS: f32 = 15.0;
/// Amber: look at it.
pub const AMBER: Color32 = Color32::from_rgb(240, 170, 40);

/// How an item of the bar stands.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum Level {
    /// Healthy.
    Good,
    /// Worth a look.
    Warn,
    /// Wrong now.
    Bad,
}

impl Level {
    fn color(self) -> Color32 {
        match self {
            Self::Good => TRACKING_GREEN,
            Self::Warn => AMBER,
            Self::Bad => NOT_TRACKING_RED,
        }
    }
}

/// One item of the bar.
#[derive(Clone, Debug, PartialEq)]
pub struct Item {
    /// What it says.
    pub text: String,
    /// How it stands.
    pub level: Level,
}

fn item(text: impl Into<String>, level: Level) -> Item {
    Item {
        text: text.into(),
        level,
    }
}

/// What the bar says, left to right, and whether the whole bar is red: the stage is empty
/// because the source failed (or the link to the bridge is gone).
pub fn bar_items(view: &OperatorView) -> (Vec<Item>, bool) {
    let texts = &view.texts;
    let mut items = Vec::new();
    let link_lost = match &view.link {
        LinkStatus::Connected => {
            let level = if view.frames_per_s < RED_BELOW_FPS {
                Level::Bad
            } else if view.frames_per_s < AMBER_BELOW_FPS {
                Level::Warn
            } else {
                Level::Good
            };
            let rate = format!("{:.0}", view.frames_per_s);
            items.push(item(tr!(texts, "bar-link", rate = rate), level));
            false
        }
        LinkStatus::Connecting => {
            items.push(item(tr!(texts, "bar-connecting"), Level::Warn));
            true
        }
        LinkStatus::Lost { .. } | LinkStatus::Refused { .. } => {
            items.push(item(tr!(texts, "bar-no-link"), Level::Bad));
            true
        }
    };
    let Some(show) = &view.show else {
        return (items, link_lost);
    };
    let on_stage = view.latest.as_ref().is_some_and(|frame| {
        frame
            .slots
            .iter()
            .any(|slot| slot.visibility > 0.0 && slot.state.is_tracking())
    });
    let mut source_failed = false;
    if let Some(status) = &view.status {
        let name = status.source.name.as_str();
        items.push(match &status.source.state {
            SourceState::Running if status.newest_frame_age_ms > 1_000.0 => {
                source_failed = true;
                let seconds = texts.decimal(f64::from(status.newest_frame_age_ms) / 1_000.0, 1);
                item(
                    tr!(texts, "bar-no-frame", name = name, seconds = seconds),
                    Level::Bad,
                )
            }
            SourceState::Running => item(
                tr!(
                    texts,
                    "bar-source",
                    name = name,
                    rate = format!("{:.0}", status.source_frames_per_s)
                ),
                Level::Good,
            ),
            SourceState::Starting => item(tr!(texts, "bar-starting", name = name), Level::Warn),
            SourceState::Retrying { reason, .. } => {
                source_failed = true;
                item(
                    tr!(texts, "bar-failed", name = name, reason = reason.as_str()),
                    Level::Bad,
                )
            }
            SourceState::Ended => item(tr!(texts, "bar-ended", name = name), Level::Warn),
        });
    }
    if let Some(take) = &show.recording {
        let elapsed_s = view
            .now_unix_micros
            .saturating_sub(take.started_unix_micros)
            / 1_000_000;
        items.push(item(
            // not words: REC, as every recorder writes it.
            format!("REC {:02}:{:02}", elapsed_s / 60, elapsed_s % 60),
            Level::Bad,
        ));
    } else if show.recording_failed.is_some() {
        items.push(item(tr!(texts, "bar-rec-stopped"), Level::Bad));
    }
    let cues = &show.cues;
    if !cues.cues.is_empty() {
        let name = |i: usize| cues.cues.get(i).map(|c| format!("{} {}", i + 1, c.name));
        let now = cues
            .current
            .and_then(|i| name(usize::from(i)))
            .unwrap_or_else(|| tr!(texts, "bar-no-cue"));
        let next = cues
            .find(&shared::cue::CueTarget::Next)
            .ok()
            .and_then(name)
            .unwrap_or_else(|| tr!(texts, "bar-cue-end"));
        items.push(item(
            tr!(texts, "bar-cue", now = now, next = next),
            Level::Good,
        ));
    }
    if show.blackout {
        items.push(item(tr!(texts, "bar-blackout"), Level::Warn));
    }
    if let Some(status) = &view.status {
        for output in show.stage_outputs.all() {
            let slowest = status
                .clients
                .iter()
                .filter(|c| c.role == Role::Stage)
                .filter_map(|c| c.stats.as_ref())
                .filter(|s| s.output.as_deref().unwrap_or(MAIN_OUTPUT) == output.name)
                .map(|s| s.frames_drawn_per_s)
                .reduce(f32::min);
            items.push(match slowest {
                None => item(
                    tr!(texts, "bar-no-screen", name = output.name.as_str()),
                    Level::Warn,
                ),
                Some(fps) => item(
                    format!("{} {fps:.0}/s", output.name),
                    if fps < RED_BELOW_FPS {
                        Level::Bad
                    } else if fps < AMBER_BELOW_FPS {
                        Level::Warn
                    } else {
                        Level::Good
                    },
                ),
            });
        }
    }
    let empty_because_failed = source_failed && !on_stage;
    if empty_because_failed {
        items.insert(0, item(tr!(texts, "bar-stage-empty"), Level::Bad));
    }
    (items, link_lost || empty_because_failed)
}

/// The bar.
pub fn status_bar_ui(ui: &mut egui::Ui, view: &OperatorView) {
    let (items, alarm) = bar_items(view);
    let phone = super::is_phone(ui);
    let fill = if alarm {
        Color32::from_rgb(120, 20, 20)
    } else {
        Color32::from_gray(24)
    };
    egui::Frame::new()
        .fill(fill)
        .inner_margin(egui::Margin::symmetric(8, 4))
        .show(ui, |ui| {
            ui.set_width(ui.available_width());
            // Lines of text, not controls: as tall as the text.
            ui.spacing_mut().interact_size.y = 0.0;
            ui.spacing_mut().item_spacing.y = 2.0;
            ui.horizontal_wrapped(|ui| {
                for (i, it) in items.iter().enumerate() {
                    if i > 0 {
                        ui.label(RichText::new("|").color(Color32::GRAY));
                    }
                    let color = if alarm && it.level == Level::Bad {
                        Color32::WHITE
                    } else {
                        it.level.color()
                    };
                    let text = if phone {
                        super::undo::shortened(&it.text, 34)
                    } else {
                        it.text.clone()
                    };
                    let text = RichText::new(text).color(color);
                    ui.label(if it.level == Level::Bad {
                        text.strong()
                    } else {
                        text
                    });
                }
            });
        });
}

#[cfg(test)]
mod tests {
    use shared::protocol::{ClientStats, ClientSummary};

    use super::super::test_support::{live_view, quiet_status};
    use super::*;

    fn stage(output: Option<&str>, fps: f32) -> ClientSummary {
        ClientSummary {
            id: 1,
            role: Role::Stage,
            name: "stage".to_owned(),
            access: shared::protocol::Access::Watch,
            connected_s: 10.0,
            stats: Some(ClientStats {
                frames_drawn_per_s: fps,
                output: output.map(str::to_owned),
                ..ClientStats::default()
            }),
            frames_skipped: 0,
        }
    }

    fn texts(items: &[Item]) -> Vec<&str> {
        items.iter().map(|i| i.text.as_str()).collect()
    }

    #[test]
    fn a_healthy_show_is_green_with_its_cue_rec_and_screens() {
        let mut view = live_view();
        let mut status = quiet_status();
        status.clients = vec![stage(None, 58.0), stage(Some("main"), 40.0)];
        view.status = Some(status);
        view.now_unix_micros = 200_000_000;
        if let Some(show) = view.show.as_mut() {
            show.recording = Some(shared::show::RecordingStatus {
                file: "t.take".to_owned(),
                started_unix_micros: 67_000_000,
            });
            for name in ["Open", "Forest"] {
                let cue = show.cue_of_now(name, 1.0);
                show.cues.cues.push(cue);
            }
            show.cues.current = Some(0);
        }
        let (items, alarm) = bar_items(&view);
        assert!(!alarm);
        assert_eq!(
            texts(&items),
            [
                "Link 30/s",
                "demo 30/s",
                "REC 02:13",
                "Cue 1 Open · next 2 Forest",
                "main 40/s"
            ]
        );
        assert_eq!(items[4].level, Level::Good);
    }

    #[test]
    fn slow_screens_are_amber_then_red_and_an_output_nobody_shows_is_said() {
        let mut view = live_view();
        let mut status = quiet_status();
        if let Some(show) = view.show.as_mut() {
            show.stage_outputs
                .set(shared::look::StageOutput::named("side"))
                .unwrap();
            show.stage_outputs
                .set(shared::look::StageOutput::named("rear"))
                .unwrap();
        }
        status.clients = vec![
            stage(None, 20.0),
            stage(Some("side"), 60.0),
            stage(Some("side"), 4.0),
        ];
        view.status = Some(status);
        let (items, _) = bar_items(&view);
        let level_of = |text: &str| items.iter().find(|i| i.text == text).map(|i| i.level);
        assert_eq!(level_of("main 20/s"), Some(Level::Warn));
        assert_eq!(level_of("side 4/s"), Some(Level::Bad), "{items:?}");
        assert_eq!(level_of("rear: no screen"), Some(Level::Warn));
    }

    #[test]
    fn the_bar_turns_red_when_the_stage_is_empty_because_the_source_failed() {
        let mut view = live_view();
        let mut status = quiet_status();
        status.source.state = SourceState::Retrying {
            reason: "the Kinect v2 is unplugged".to_owned(),
            attempt: 2,
        };
        view.status = Some(status.clone());
        // Performers still held on stage: the source is red, the bar not yet.
        let (items, alarm) = bar_items(&view);
        assert!(!alarm);
        assert!(texts(&items).contains(&"demo FAILED: the Kinect v2 is unplugged"));
        // The stage empties.
        if let Some(frame) = view.latest.as_mut() {
            for slot in &mut frame.slots {
                slot.visibility = 0.0;
            }
        }
        let (items, alarm) = bar_items(&view);
        assert!(alarm);
        assert_eq!(items[0].text, "STAGE EMPTY: the source failed");
        // Running, but no frame for two seconds, is a failure too.
        status.source.state = SourceState::Running;
        status.newest_frame_age_ms = 2_000.0;
        view.status = Some(status);
        let (items, alarm) = bar_items(&view);
        assert!(alarm, "{items:?}");
        // A lost link is red whatever the rest says.
        let lost = OperatorView {
            link: LinkStatus::Lost {
                reason: "closed".to_owned(),
            },
            ..live_view()
        };
        let (items, alarm) = bar_items(&lost);
        assert!(alarm);
        assert_eq!(items[0].text, "NO LINK to the bridge");
    }
}
