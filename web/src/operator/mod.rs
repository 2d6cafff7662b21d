//! The operator dashboard's panels: plain `_ui` functions over [`OperatorView`] that return the
//! operator's [`Action`]s, so they run natively in tests and in the browser alike.
//!
//! Tablet first: big text and touch targets, and a layout that works at 1024×768 in portrait
//! and landscape. Without the operator token every control is shown but disabled.

mod cues;
pub mod fonts;
mod hold;
mod library;
mod looks;
mod nodes;
mod outputs;
mod projection;
mod settings;
mod slots;
mod source;
mod stage_map;
mod status;
mod status_bar;
mod toast;
mod undo;

use egui::{Color32, RichText};
use shared::protocol::{Access, BridgeStatus};
use shared::show::{Command, ShowState};
use shared::show_mode::ShowMode;
use shared::{SLOT_COUNT, StageFrame};

use crate::texts::{Language, Texts, tr};

pub use self::cues::cues_ui;
pub use self::looks::looks_ui;
pub use self::projection::projection_ui;
pub use self::settings::{calibration_ui, filters_ui};
pub use self::slots::{slot_card_ui, slots_ui, state_name};
pub use self::stage_map::stage_map_ui;
pub use self::status::{clients_ui, source_ui};
pub use self::toast::{ERROR_S, notice, notice_words, refusal};

/// The seed's "Tracking" green.
pub const TRACKING_GREEN: Color32 = Color32::from_rgb(40, 190, 80);
/// The seed's "Not Tracking" red.
pub const NOT_TRACKING_RED: Color32 = Color32::from_rgb(215, 50, 50);

/// The slot's colour as the stage draws its avatar: the mannequin's linear colour, encoded for
/// the screen (the stage's output is sRGB).
pub fn slot_color(index: u8) -> Color32 {
    use shared::avatar::mannequin::SLOT_COLORS;
    let [r, g, b] = SLOT_COLORS[usize::from(index) % SLOT_COLORS.len()];
    Color32::from(egui::Rgba::from_rgb(r, g, b))
}

/// How the dashboard's link to the bridge stands.
#[derive(Clone, Debug, Default, PartialEq)]
pub enum LinkStatus {
    /// Trying to reach the bridge.
    #[default]
    Connecting,
    /// Receiving frames.
    Connected,
    /// The bridge cannot be reached; retrying.
    Lost {
        /// Why, as far as the browser says.
        reason: String,
    },
    /// The bridge refused this page (e.g. another protocol version).
    Refused {
        /// The bridge's reason.
        reason: String,
    },
}

/// A line for the operator: the answer to their last action.
#[derive(Clone, Debug, PartialEq)]
pub struct Notice {
    /// What happened, in English (the bridge's words, or the page script's).
    pub text: String,
    /// The same as the bridge's sentence, to say in the dashboard's language.
    pub said: Option<shared::said::Said>,
    /// Whether it went wrong.
    pub error: bool,
    /// When it came, microseconds since the Unix epoch (the toast goes a few seconds after).
    pub at_unix_micros: u64,
}

/// Everything the dashboard shows.
#[derive(Clone, Debug, Default)]
pub struct OperatorView {
    /// The link to the bridge.
    pub link: LinkStatus,
    /// The newest frame.
    pub latest: Option<StageFrame>,
    /// The bridge's version, from its Hello.
    pub bridge_version: Option<String>,
    /// Frames received per second.
    pub frames_per_s: f32,
    /// What this dashboard may do, once the bridge said.
    pub access: Option<Access>,
    /// Why it may only watch.
    pub access_note: Option<String>,
    /// The show, as the bridge last sent it.
    pub show: Option<ShowState>,
    /// The bridge's health, once a second.
    pub status: Option<BridgeStatus>,
    /// The answer to the last command or upload.
    pub notice: Option<Notice>,
    /// The time now, microseconds since the Unix epoch (for the recording's length).
    pub now_unix_micros: u64,
    /// The dashboard's words, in this device's language.
    pub texts: Texts,
}

impl OperatorView {
    /// For each slot, whether it shows "Tracking".
    pub fn tracking(&self) -> [bool; SLOT_COUNT] {
        let mut out = [false; SLOT_COUNT];
        if let Some(frame) = &self.latest {
            for (flag, slot) in out.iter_mut().zip(&frame.slots) {
                *flag = slot.state.is_tracking();
            }
        }
        out
    }

    /// Whether the controls work: connected, with the operator token, and the show known.
    pub fn can_control(&self) -> bool {
        self.link == LinkStatus::Connected
            && self.access == Some(Access::Control)
            && self.show.is_some()
    }

    /// Whether the setup's controls work: as [`Self::can_control`], and not in show mode.
    pub fn can_set_up(&self) -> bool {
        self.can_control() && !self.locked()
    }

    /// Whether the show is in show mode, its setup locked.
    pub fn locked(&self) -> bool {
        self.show
            .as_ref()
            .is_some_and(|show| show.mode == ShowMode::Show)
    }
}

/// What the operator asked for.
#[derive(Clone, Debug, PartialEq)]
pub enum Action {
    /// A command for the bridge.
    Command(Command),
    /// Pick a model file and upload it (the page opens the file chooser).
    UploadModel,
    /// Pick a recording and upload it to the takes folder.
    UploadTake,
    /// Pick a set (a glTF or GLB scene) and upload it to the sets library.
    UploadSet,
    /// Fetch this path from the bridge with the operator token and save what comes (the page
    /// does it; a refusal's sentence shows like an upload's).
    Download(String),
    /// Speak this language on this device from now on (the page remembers it).
    SetLanguage(Language),
}

/// The dashboard's own state: which panel is open.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Panel {
    /// The six slot cards.
    #[default]
    Slots,
    /// The cue list: GO, back, storing looks.
    Cues,
    /// The outputs' framing, background, light; each slot's look.
    Looks,
    /// Each output onto its projector: pin, warp, soft edges, masks, trim, test patterns.
    Projection,
    /// The top-down map.
    StageMap,
    /// Filter and tracking settings.
    Filters,
    /// Sensor placement.
    Calibration,
    /// Who is connected.
    Clients,
    /// What feeds the stage, recording, uploads.
    Source,
}

impl Panel {
    /// Every panel, in tab order.
    pub const ALL: [Self; 9] = [
        Self::Slots,
        Self::Cues,
        Self::Looks,
        Self::Projection,
        Self::StageMap,
        Self::Filters,
        Self::Calibration,
        Self::Clients,
        Self::Source,
    ];

    /// Whether the panel is setup that show mode locks (the cue list locks only its storing).
    pub fn is_setup(self) -> bool {
        matches!(
            self,
            Self::Looks | Self::Projection | Self::Filters | Self::Calibration | Self::Source
        )
    }

    /// The tab's label.
    pub fn label(self, texts: &Texts) -> String {
        match self {
            Self::Slots => tr!(texts, "tab-slots"),
            Self::Cues => tr!(texts, "tab-cues"),
            Self::Looks => tr!(texts, "tab-look"),
            Self::Projection => tr!(texts, "tab-projection"),
            Self::StageMap => tr!(texts, "tab-stage-map"),
            Self::Filters => tr!(texts, "tab-filters"),
            Self::Calibration => tr!(texts, "tab-calibration"),
            Self::Clients => tr!(texts, "tab-clients"),
            Self::Source => tr!(texts, "tab-source"),
        }
    }
}

/// The dashboard filling the page: the top bar, the status bar and the tabs stay in view (a
/// panel of their own), the open panel scrolls under them. What the operator page runs (and what
/// a test that clicks the page by position lays out to find where things are).
pub fn dashboard_ui(ui: &mut egui::Ui, view: &OperatorView, panel: &mut Panel) -> Vec<Action> {
    let mut actions = Vec::new();
    egui::Panel::top("show bar").show(ui, |ui| {
        tablet_style(ui);
        top_ui(ui, view, panel, &mut actions);
    });
    if is_phone(ui) {
        egui::Panel::bottom("tabs").show(ui, |ui| {
            tablet_style(ui);
            ui.add_space(4.0);
            tabs_ui(ui, view, panel);
        });
    }
    let within = egui::CentralPanel::default()
        .show(ui, |ui| {
            tablet_style(ui);
            egui::ScrollArea::vertical().show(ui, |ui| panel_ui(ui, view, *panel, &mut actions));
        })
        .response
        .rect;
    // Between what stays in view: a refusal never hides the status or a tab.
    toast::toast_ui(ui, view, within);
    actions
}

/// The whole dashboard in one column, unscrolled (the panels' tests).
pub fn operator_ui(ui: &mut egui::Ui, view: &OperatorView, panel: &mut Panel) -> Vec<Action> {
    tablet_style(ui);
    let mut actions = Vec::new();
    top_ui(ui, view, panel, &mut actions);
    if is_phone(ui) {
        tabs_ui(ui, view, panel);
    }
    panel_ui(ui, view, *panel, &mut actions);
    toast::toast_ui(ui, view, ui.ctx().content_rect());
    actions
}

/// What stays in view: the top bar, the status bar, the tabs (at the bottom on a phone).
fn top_ui(ui: &mut egui::Ui, view: &OperatorView, panel: &mut Panel, actions: &mut Vec<Action>) {
    link_ui(ui, view, actions);
    status_bar::status_bar_ui(ui, view);
    if !is_phone(ui) {
        tabs_ui(ui, view, panel);
    }
    ui.add_space(4.0);
}

/// Narrower than this the tabs go to the bottom, under the thumb, as phone apps have them.
const PHONE_WIDTH: f32 = 600.0;

fn is_phone(ui: &egui::Ui) -> bool {
    ui.ctx().content_rect().width() < PHONE_WIDTH
}

/// The open panel.
fn panel_ui(ui: &mut egui::Ui, view: &OperatorView, panel: Panel, actions: &mut Vec<Action>) {
    if panel.is_setup() {
        locked_note_ui(ui, view);
    }
    match panel {
        Panel::Slots => slots_ui(ui, view, actions),
        Panel::Cues => cues_ui(ui, view, actions),
        Panel::Looks => looks_ui(ui, view, actions),
        Panel::Projection => projection_ui(ui, view, actions),
        Panel::StageMap => stage_map_ui(ui, view),
        Panel::Filters => filters_ui(ui, view, actions),
        Panel::Calibration => calibration_ui(ui, view, actions),
        Panel::Clients => clients_ui(ui, view),
        Panel::Source => source_ui(ui, view, actions),
    }
}

/// Large text and finger-sized targets.
fn tablet_style(ui: &mut egui::Ui) {
    let style = ui.style_mut();
    style.spacing.item_spacing = egui::vec2(12.0, 10.0);
    style.spacing.interact_size.y = 44.0;
    style.spacing.button_padding = egui::vec2(14.0, 10.0);
    style.spacing.slider_width = 260.0;
    for (text_style, size) in [
        (egui::TextStyle::Body, 18.0),
        (egui::TextStyle::Button, 18.0),
        (egui::TextStyle::Small, 14.0),
        (egui::TextStyle::Heading, 26.0),
    ] {
        if let Some(font) = style.text_styles.get_mut(&text_style) {
            font.size = size;
        }
    }
}

/// The top bar: title, the link to the bridge, the blackout, undo and redo, what this dashboard may do, the
/// last notice.
pub fn link_ui(ui: &mut egui::Ui, view: &OperatorView, actions: &mut Vec<Action>) {
    ui.horizontal_wrapped(|ui| {
        blackout_ui(ui, view, actions);
        undo::undo_ui(ui, view, actions);
        mode_ui(ui, view, actions);
        language_ui(ui, view, actions);
        // Connected, the status bar says it (the link's rate); otherwise this is what matters.
        let text = match &view.link {
            LinkStatus::Connecting => Some((tr!(view.texts, "link-connecting"), Color32::YELLOW)),
            LinkStatus::Connected => None,
            LinkStatus::Lost { reason } => Some((
                tr!(view.texts, "link-lost", reason = reason.as_str()),
                NOT_TRACKING_RED,
            )),
            LinkStatus::Refused { reason } => Some((
                tr!(view.texts, "link-refused", reason = reason.as_str()),
                NOT_TRACKING_RED,
            )),
        };
        if let Some((text, color)) = text {
            ui.label(RichText::new(text).color(color));
        }
    });
    if view.link == LinkStatus::Connected && view.access != Some(Access::Control) {
        let note = view
            .access_note
            .clone()
            .unwrap_or_else(|| tr!(view.texts, "view-only-default"));
        ui.label(RichText::new(tr!(view.texts, "view-only", note = note)).color(Color32::YELLOW));
    }
    if let Some(reason) = view.show.as_ref().and_then(|s| s.unsaved.as_ref()) {
        ui.label(
            RichText::new(tr!(view.texts, "not-saved", reason = reason.as_str()))
                .strong()
                .color(NOT_TRACKING_RED),
        );
    }
    if let Some(reason) = view.show.as_ref().and_then(|s| s.recording_failed.as_ref()) {
        ui.label(
            RichText::new(tr!(
                view.texts,
                "recording-stopped",
                reason = reason.as_str()
            ))
            .strong()
            .color(NOT_TRACKING_RED),
        );
    }
}

/// The blackout, on every tab: one tap takes every avatar off every output (a 1 s fade), one
/// tap brings them back as they were.
fn blackout_ui(ui: &mut egui::Ui, view: &OperatorView, actions: &mut Vec<Action>) {
    let Some(show) = &view.show else {
        return;
    };
    let can = view.can_control();
    let size = egui::vec2(150.0, 44.0);
    if show.blackout {
        let back = egui::Button::new(RichText::new(tr!(view.texts, "blackout-back")).strong())
            .min_size(size);
        if ui.add_enabled(can, back).clicked() {
            actions.push(Action::Command(Command::SetBlackout(false)));
        }
        ui.label(
            RichText::new(tr!(view.texts, "blackout-on"))
                .strong()
                .color(NOT_TRACKING_RED),
        );
    } else {
        let out = egui::Button::new(
            RichText::new(tr!(view.texts, "blackout"))
                .strong()
                .color(Color32::WHITE),
        )
        .fill(Color32::from_gray(10))
        .stroke(egui::Stroke::new(2.0, Color32::from_gray(140)))
        .min_size(size);
        if ui
            .add_enabled(can, out)
            .on_hover_text(tr!(view.texts, "blackout-hint"))
            .clicked()
        {
            actions.push(Action::Command(Command::SetBlackout(true)));
        }
    }
}

/// Rehearsal or show: one tap locks the setup for the show, unlocking it takes a hold.
fn mode_ui(ui: &mut egui::Ui, view: &OperatorView, actions: &mut Vec<Action>) {
    if view.show.is_none() {
        return;
    }
    let can = view.can_control();
    if view.locked() {
        ui.label(
            RichText::new(tr!(view.texts, "mode-locked"))
                .strong()
                .color(Color32::from_rgb(240, 170, 40)),
        );
        if hold::hold_button(
            ui,
            &view.texts,
            can,
            &tr!(view.texts, "mode-hold-to-unlock"),
        ) {
            actions.push(Action::Command(Command::SetMode(ShowMode::Rehearsal)));
        }
    } else {
        let lock = egui::Button::new(tr!(view.texts, "mode-lock")).min_size(egui::vec2(0.0, 44.0));
        if ui
            .add_enabled(can, lock)
            .on_hover_text(tr!(view.texts, "mode-lock-hint"))
            .clicked()
        {
            actions.push(Action::Command(Command::SetMode(ShowMode::Show)));
        }
    }
}

/// The device's language: one button with the other language's code ("ET", "EN", as Estonian
/// sites have them), that switches to it.
fn language_ui(ui: &mut egui::Ui, view: &OperatorView, actions: &mut Vec<Action>) {
    let spoken = view.texts.language();
    let Some(other) = Language::ALL.into_iter().find(|l| *l != spoken) else {
        return;
    };
    let hint = tr!(view.texts, "language-hint", language = other.own_name());
    if ui
        .add(egui::Button::new(other.code().to_uppercase()).min_size(egui::vec2(50.0, 44.0)))
        .on_hover_text(hint)
        .clicked()
    {
        actions.push(Action::SetLanguage(other));
    }
}

/// A section of a long tab under its title, which folds it away (open at first; egui keeps
/// each section's state for the page's life).
pub(crate) fn section_ui<R>(
    ui: &mut egui::Ui,
    title: String,
    id: &str,
    add_contents: impl FnOnce(&mut egui::Ui) -> R,
) {
    egui::CollapsingHeader::new(RichText::new(title).size(20.0).strong())
        .id_salt(("section", id))
        .default_open(true)
        .show(ui, add_contents);
}

/// Said at the top of a panel of setup while the show has it locked.
fn locked_note_ui(ui: &mut egui::Ui, view: &OperatorView) {
    if view.locked() {
        ui.label(
            RichText::new(tr!(view.texts, "locked-note")).color(Color32::from_rgb(240, 170, 40)),
        );
    }
}

/// The tabs: one row on a tablet, compact (still 44 points tall); on a phone one row that
/// swipes sideways, as phone apps' bottom bars do.
fn tabs_ui(ui: &mut egui::Ui, view: &OperatorView, panel: &mut Panel) {
    let tabs = |ui: &mut egui::Ui| {
        ui.spacing_mut().item_spacing.x = 6.0;
        ui.spacing_mut().button_padding.x = 10.0;
        for tab in Panel::ALL {
            let text = RichText::new(tab.label(&view.texts)).size(18.0);
            if ui.selectable_label(*panel == tab, text).clicked() {
                *panel = tab;
            }
        }
    };
    if is_phone(ui) {
        egui::ScrollArea::horizontal()
            .id_salt("tabs")
            .show(ui, |ui| ui.horizontal(tabs));
    } else {
        ui.horizontal_wrapped(tabs);
    }
}

#[cfg(test)]
pub(crate) mod test_support {
    //! A dashboard on a simulated tablet, driven by egui_kittest.

    use egui_kittest::Harness;
    use shared::protocol::{Access, BridgeStatus};
    use shared::show::{ModelInfo, ShowState};
    use shared::{SlotState, StageFrame};

    use super::*;

    /// What the harness holds between frames.
    pub struct Dashboard {
        pub view: OperatorView,
        pub panel: Panel,
        pub actions: Vec<Action>,
    }

    /// A dashboard of `size` points over `view`.
    pub fn harness(
        view: OperatorView,
        panel: Panel,
        size: egui::Vec2,
    ) -> Harness<'static, Dashboard> {
        Harness::builder()
            .with_size(size)
            .with_context_setup(|ctx| ctx.set_fonts(fonts::definitions()))
            .build_ui_state(
                |ui, state: &mut Dashboard| {
                    let mut panel = state.panel;
                    let actions = operator_ui(ui, &state.view, &mut panel);
                    state.panel = panel;
                    state.actions.extend(actions);
                },
                Dashboard {
                    view,
                    panel,
                    actions: Vec::new(),
                },
            )
    }

    /// Holds the control labelled `label` down for `steps` frames (a quarter of a second
    /// each), then lets go.
    pub fn press_for<S>(h: &mut Harness<'_, S>, label: &str, steps: usize) {
        use egui_kittest::kittest::Queryable as _;
        let at = h.get_by_label(label).rect().center();
        let press = |pressed| egui::Event::PointerButton {
            pos: at,
            button: egui::PointerButton::Primary,
            pressed,
            modifiers: egui::Modifiers::default(),
        };
        h.event(egui::Event::PointerMoved(at));
        h.event(press(true));
        h.run_steps(steps);
        h.event(press(false));
        h.run_steps(2);
    }

    /// Holds the control labelled `label` for more than a second: what a hold-to-confirm
    /// button asks.
    pub fn hold<S>(h: &mut Harness<'_, S>, label: &str) {
        press_for(h, label, 5);
    }

    /// The bridge's status for a demo run with nobody else connected and nothing measured.
    pub fn quiet_status() -> BridgeStatus {
        BridgeStatus {
            source: shared::source::SourceHealth {
                name: "demo".to_owned(),
                state: shared::source::SourceState::Running,
                ..Default::default()
            },
            sensors: Vec::new(),
            source_frames_per_s: 30.0,
            newest_frame_age_ms: 4.0,
            uptime_s: 10.0,
            clients: Vec::new(),
            clients_total: 0,
            filter: None,
            sensor: None,
            outputs: Vec::new(),
            door: shared::protocol::DoorStatus {
                open: 2,
                limit: 1024,
                ..Default::default()
            },
            nodes: None,
        }
    }

    /// A connected operator with control, two performers (slots 1 and 3) and a model library.
    pub fn live_view() -> OperatorView {
        let mut frame = StageFrame::empty(5);
        for index in [0usize, 2] {
            frame.slots[index].state = SlotState::Tracked;
            frame.slots[index].visibility = 1.0;
            frame.slots[index].tracking_id = Some(1000 + index as u64);
            frame.slots[index].performer = Some(index as u32 + 1);
        }
        let show = ShowState {
            models: ["robot.glb", "Alicia.vrm", "broken.glb"]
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
        OperatorView {
            link: LinkStatus::Connected,
            latest: Some(frame),
            bridge_version: Some("0.1.0".to_owned()),
            frames_per_s: 30.0,
            access: Some(Access::Control),
            show: Some(show),
            ..OperatorView::default()
        }
    }
}

#[cfg(test)]
mod tests {
    use egui_kittest::kittest::Queryable as _;

    use super::test_support::{harness, live_view};
    use super::*;

    #[test]
    fn blackout_is_one_tap_away_on_every_tab_and_one_tap_brings_them_back() {
        for panel in Panel::ALL {
            let mut h = harness(live_view(), panel, egui::vec2(1024.0, 768.0));
            h.get_by_label("Blackout").click();
            h.run();
            assert_eq!(
                h.state().actions,
                [Action::Command(Command::SetBlackout(true))],
                "{panel:?}"
            );
        }
        let mut dark = live_view();
        if let Some(show) = dark.show.as_mut() {
            show.blackout = true;
        }
        let mut h = harness(dark.clone(), Panel::Cues, egui::vec2(390.0, 844.0));
        assert!(
            h.query_by_label("BLACKOUT: no performer on any output")
                .is_some()
        );
        assert!(h.query_by_label("Blackout").is_none());
        h.get_by_label("Bring them back").click();
        h.run();
        assert_eq!(
            h.state().actions,
            [Action::Command(Command::SetBlackout(false))]
        );
        // A dashboard that may only watch cannot black out the show.
        let watching = OperatorView {
            access: Some(Access::Watch),
            ..live_view()
        };
        let mut h = harness(watching, Panel::Slots, egui::vec2(1024.0, 768.0));
        h.get_by_label("Blackout").click();
        h.run();
        assert!(h.state().actions.is_empty());
    }

    #[test]
    fn show_mode_locks_the_setup_panels_and_a_hold_unlocks() {
        let mut h = harness(live_view(), Panel::Cues, egui::vec2(1024.0, 768.0));
        h.get_by_label("Lock for the show").click();
        h.run();
        assert_eq!(
            h.state().actions,
            [Action::Command(Command::SetMode(ShowMode::Show))]
        );

        let mut locked = live_view();
        if let Some(show) = locked.show.as_mut() {
            show.mode = ShowMode::Show;
        }
        let mut h = harness(locked.clone(), Panel::Filters, egui::vec2(1024.0, 768.0));
        assert!(h.query_by_label("SHOW: setup locked").is_some());
        assert!(h.query_by_label_contains("Locked for the show").is_some());
        h.get_by_label("Holt (Kinect SDK)").click();
        h.run();
        assert!(h.state().actions.is_empty(), "{:?}", h.state().actions);
        // A tap does not unlock; a hold does.
        h.get_by_label("Hold to unlock").click();
        h.run();
        assert!(h.state().actions.is_empty());
        test_support::hold(&mut h, "Hold to unlock");
        assert_eq!(
            h.state().actions,
            [Action::Command(Command::SetMode(ShowMode::Rehearsal))]
        );
        // Hide and show still work in show mode.
        let mut h = harness(locked, Panel::Slots, egui::vec2(1024.0, 768.0));
        h.get_all_by_label("Hide avatar").next().unwrap().click();
        h.run();
        assert!(
            matches!(
                h.state().actions.as_slice(),
                [Action::Command(Command::SetVisible { visible: false, .. })]
            ),
            "{:?}",
            h.state().actions
        );
    }

    #[test]
    fn a_lost_bridge_and_a_missing_token_are_shown() {
        let view = OperatorView {
            link: LinkStatus::Lost {
                reason: "closed".to_owned(),
            },
            ..OperatorView::default()
        };
        let h = harness(view, Panel::Slots, egui::vec2(1024.0, 768.0));
        assert!(h.query_by_label_contains("Bridge unreachable").is_some());
        assert_eq!(h.query_all_by_label("Not Tracking").count(), 6);

        let view = OperatorView {
            access: Some(Access::Watch),
            access_note: Some("the operator token is wrong".to_owned()),
            ..live_view()
        };
        let mut h = harness(view, Panel::Slots, egui::vec2(1024.0, 768.0));
        assert!(
            h.query_by_label_contains("View only: the operator token is wrong")
                .is_some()
        );
        // The controls are there but do nothing.
        if let Some(button) = h.get_all_by_label("Hide avatar").next() {
            button.click();
        }
        h.run();
        assert!(h.state().actions.is_empty(), "{:?}", h.state().actions);
    }

    #[test]
    fn every_tab_opens_at_tablet_size() {
        for size in [egui::vec2(1024.0, 768.0), egui::vec2(768.0, 1024.0)] {
            let mut h = harness(live_view(), Panel::Slots, size);
            for (tab, expected) in [
                ("Cues", "No cues yet"),
                ("Look", "Each slot's look"),
                ("Stage map", "sensor"),
                ("Filters", "Position filter"),
                ("Calibration", "Sensor height"),
                ("Clients", "No client list yet"),
                ("Source & REC", "Start recording"),
                ("Slots", "Slot 6"),
            ] {
                h.get_by_label(tab).click();
                h.run();
                assert!(
                    h.query_all_by_label_contains(expected).next().is_some(),
                    "{tab} at {size:?}: no {expected:?}"
                );
            }
        }
    }
}
