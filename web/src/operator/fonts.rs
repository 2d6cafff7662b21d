//! The dashboard's fonts: Ubuntu Light for all its text (cut to the scripts a theatre's names are
//! written in, `web/fonts/README.md`) and the handful of egui icons after it. egui's defaults
//! also carry Hack for monospaced text, which the dashboard never shows: 309 kB of the bundle
//! the tablet downloads (about 170 kB with brotli).

use std::sync::Arc;

use egui::{FontData, FontDefinitions, FontFamily, FontTweak};

/// egui's Ubuntu Light without its Greek Extended, its private-use glyphs and its hinting
/// instructions (egui's renderer hints outlines itself): 137 kB instead of 362 kB, 47 kB
/// instead of 140 kB with brotli. Made by `cargo xtask font`.
const UBUNTU_LIGHT_DERIVATIVE: &[u8] =
    // not words: the font's file.
    include_bytes!("../../fonts/UbuntuLight-derivative-Kehastus.ttf");

/// The fonts to install in the dashboard's context, before its first frame.
pub fn definitions() -> FontDefinitions {
    // not words, below: the fonts' names.
    let mut fonts = FontDefinitions::empty();
    fonts.font_data.insert(
        "Ubuntu-Light".to_owned(),
        Arc::new(FontData::from_static(UBUNTU_LIGHT_DERIVATIVE)),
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

    /// Every character `text` has, missing from the dashboard's fonts.
    fn missing(text: &str) -> Vec<char> {
        let ctx = egui::Context::default();
        ctx.set_fonts(definitions());
        let mut output = ctx.run_ui(egui::RawInput::default(), |_| {});
        output.textures_delta.clear();
        let mut missing: Vec<char> = Vec::new();
        ctx.fonts_mut(|fonts| {
            for family in [FontFamily::Proportional, FontFamily::Monospace] {
                let font = egui::FontId::new(14.0, family.clone());
                for c in text.chars().filter(|c| !c.is_control()) {
                    if !fonts.has_glyph(&font, c) && !missing.contains(&c) {
                        missing.push(c);
                    }
                }
            }
        });
        missing
    }

    /// The letters of the names a theatre gives its performers, models and takes: Estonian,
    /// Finnish, German, French, Nordic, Baltic, Polish, Czech, Hungarian, Romanian, Turkish,
    /// Greek, Russian and Ukrainian: every letter of these egui's Ubuntu Light has (it has no
    /// Vietnamese and no combining accents, so a name typed decomposed shows boxes, as before).
    #[test]
    fn the_font_covers_the_names_of_a_cast() {
        let names = "ÕÄÖÜ õäöü Šš Žž ßéèêàçñøåæ ĀāĒēĪīŪū ĄąĘęŁłŃńŚśŹźŻż ČčĎďĚěŇňŘřŤťŮů \
                     ŐőŰű ȘșȚț ĞğİıŞş Ελένη Παπαδοπούλου Анна Каренина \
                     Їжак ґ є і ў «» „“ ‘’ – — … € £ № ™";
        assert_eq!(missing(names), Vec::<char>::new());
    }

    /// Every character of every sentence the dashboard can say, in both its languages, and of
    /// the bridge's sentences it says for it.
    #[test]
    fn the_font_covers_every_sentence() {
        use crate::texts::{Language, Page};
        for language in [Language::English, Language::Estonian] {
            let page = Page::Dashboard.source(language);
            let bridge = Page::Dashboard.bridge_source(language);
            assert!(page.len() > 10_000 && bridge.len() > 5_000, "{language:?}");
            assert_eq!(missing(page), Vec::<char>::new(), "{language:?}");
            assert_eq!(missing(bridge), Vec::<char>::new(), "{language:?}");
        }
    }
}
