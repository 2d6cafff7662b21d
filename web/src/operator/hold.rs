//! Hold to confirm: a button that acts only once it has been held down for [`HOLD_S`], filling
//! as it is held, for whatever destroys work or empties the stage. A stray tap does nothing.

use egui::{Color32, Response};

use crate::texts::{Texts, tr};

/// How long a destructive button must be held, seconds.
pub const HOLD_S: f64 = 0.8;

/// A button labelled `label` that returns true once, on the frame it has been held for
/// [`HOLD_S`]; letting go earlier does nothing.
pub fn hold_button(ui: &mut egui::Ui, texts: &Texts, enabled: bool, label: &str) -> bool {
    // Held still longer than a click, a press is a drag to egui: the button must take both.
    let button = egui::Button::new(label).sense(egui::Sense::click_and_drag());
    let response: Response = ui.add_enabled(enabled, button);
    let id = response.id.with("held since");
    let now = ui.input(|input| input.time);
    if !(enabled && response.is_pointer_button_down_on()) {
        ui.data_mut(|data| data.remove::<f64>(id));
        // Not while held: a tooltip over the button would take the press away.
        let seconds = texts.decimal(HOLD_S, 1);
        response.on_hover_text(tr!(texts, "hold-hint", seconds = seconds));
        return false;
    }
    let since = ui.data_mut(|data| *data.get_temp_mut_or(id, now));
    if since.is_infinite() {
        // Already acted on this press.
        return false;
    }
    let held = ((now - since) / HOLD_S).clamp(0.0, 1.0) as f32;
    let mut bar = response.rect;
    bar.set_width(bar.width() * held);
    ui.painter()
        .rect_filled(bar, 4.0, Color32::from_rgba_unmultiplied(220, 60, 60, 110));
    if held >= 1.0 {
        ui.data_mut(|data| data.insert_temp(id, f64::INFINITY));
        return true;
    }
    ui.ctx().request_repaint();
    false
}

#[cfg(test)]
mod tests {
    use egui_kittest::Harness;
    use egui_kittest::kittest::Queryable as _;

    use super::*;

    #[test]
    fn a_tap_does_nothing_and_a_hold_acts_once() {
        let mut h = Harness::builder()
            .with_size(egui::vec2(400.0, 200.0))
            .with_context_setup(|ctx| ctx.set_fonts(super::super::fonts::definitions()))
            .build_ui_state(
                |ui, fired: &mut u32| {
                    if hold_button(ui, &Texts::default(), true, "Hold to delete cue 1") {
                        *fired += 1;
                    }
                },
                0u32,
            );
        h.get_by_label("Hold to delete cue 1").click();
        h.run_steps(8);
        assert_eq!(*h.state(), 0, "a tap");
        super::super::test_support::press_for(&mut h, "Hold to delete cue 1", 2);
        assert_eq!(*h.state(), 0, "let go after half a second");
        super::super::test_support::press_for(&mut h, "Hold to delete cue 1", 6);
        assert_eq!(*h.state(), 1, "held 1.5 s: once");
    }
}
