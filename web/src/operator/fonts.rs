//! The dashboard's fonts: egui's Ubuntu Light for all its text and the handful of egui icons
//! after it. egui's defaults also carry Hack for monospaced text, which the dashboard never
//! shows: 309 kB of the bundle the tablet downloads (about 170 kB with brotli).

use std::sync::Arc;

use egui::{FontData, FontDefinitions, FontFamily, FontTweak};

/// The fonts to install in the dashboard's context, before its first frame.
pub fn definitions() -> FontDefinitions {
    // not words, below: the fonts' names.
    let mut fonts = FontDefinitions::empty();
    fonts.font_data.insert(
        "Ubuntu-Light".to_owned(),
        Arc::new(FontData::from_static(epaint_default_fonts::UBUNTU_LIGHT)),
    );
    // As egui's defaults have them: the icons a little smaller than the text.
    fonts.font_data.insert(
        "egui-icons".to_owned(),
        Arc::new(
            FontData::from_static(epaint_default_fonts::EGUI_ICONS).tweak(FontTweak {
                scale: 0.90,
                ..Default::default()
            }),
        ),
    );
    for family in [FontFamily::Proportional, FontFamily::Monospace] {
        fonts.families.insert(
            family,
            vec!["Ubuntu-Light".to_owned(), "egui-icons".to_owned()],
        );
    }
    fonts
    // words again
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every character the dashboard writes, and the letters of the names a theatre gives its
    /// models and takes (Estonian, German, French, Nordic…), has a glyph.
    #[test]
    fn the_font_covers_the_dashboards_text() {
        let ctx = egui::Context::default();
        ctx.set_fonts(definitions());
        let mut output = ctx.run_ui(egui::RawInput::default(), |_| {});
        output.textures_delta.clear();
        let text = "Slot 1 · tracked… 2.0 m, 70° — × – ≤ ÕÄÖÜ õäöü Šš Žž ßéèêàçñøåæ";
        ctx.fonts_mut(|fonts| {
            for family in [FontFamily::Proportional, FontFamily::Monospace] {
                let font = egui::FontId::new(14.0, family.clone());
                for c in text.chars() {
                    assert!(fonts.has_glyph(&font, c), "{family:?} has no {c:?}");
                }
            }
        });
    }
}
