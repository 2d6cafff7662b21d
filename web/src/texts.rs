//! The pages' words, in Estonian and English: Project Fluent bundles (`web/texts/<lang>/*.ftl`)
//! compiled into each page's bundle, one file per page, and [`tr!`] to say one of them.
//!
//! Invariants, each checked by a test in `texts::tests`:
//! - every message is in both languages, with the same variables;
//! - every key the code says is in the bundles;
//! - no words are written in the code outside them (a scan of the pages' sources).
//!
//! Fluent's bidi isolation (U+2068 / U+2069 around each variable) is off: the pages' fonts have
//! no glyph for them, and both languages run left to right.
//!
//! Numbers: Fluent here formats a number as Rust does ("2.5"); Estonian writes "2,5", so a
//! decimal is passed to a message as text from [`Texts::decimal`].

use std::fmt;
use std::rc::Rc;

use fluent_bundle::{FluentBundle, FluentResource};
use shared::said::Said;

pub use fluent_bundle::FluentArgs;

/// A language the pages speak.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum Language {
    /// English, the default where the browser asks for neither.
    #[default]
    English,
    /// Estonian.
    Estonian,
}

impl Language {
    /// Every language, in the order the choice lists them.
    pub const ALL: [Self; 2] = [Self::Estonian, Self::English];

    /// Its BCP 47 code, as stored in the browser and put in `<html lang>`.
    pub fn code(self) -> &'static str {
        match self {
            Self::English => "en",
            Self::Estonian => "et",
        }
    }

    /// The language of a BCP 47 tag ("et", "et-EE", "en-GB"), if the pages speak it.
    pub fn from_tag(tag: &str) -> Option<Self> {
        let primary = tag.split(['-', '_']).next()?.to_ascii_lowercase();
        Self::ALL.into_iter().find(|l| l.code() == primary)
    }

    /// The language a device gets: the one it chose before (`stored`), else the first of the
    /// browser's preferences the pages speak, else English.
    pub fn preferred<'a>(stored: Option<&str>, browser: impl IntoIterator<Item = &'a str>) -> Self {
        stored
            .and_then(Self::from_tag)
            .or_else(|| browser.into_iter().find_map(Self::from_tag))
            .unwrap_or_default()
    }

    /// Its name in itself, as the language choice shows it (the same in either language).
    pub fn own_name(self) -> &'static str {
        match self {
            // not words: each language's own name is the same in every language.
            Self::English => "English",
            Self::Estonian => "Eesti",
        }
    }
}

/// Which page's words.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Page {
    /// The operator dashboard.
    Dashboard,
    /// The stage page's overlay ("M") and its messages.
    Stage,
    /// The camera page.
    Camera,
}

impl Page {
    /// Every page.
    pub const ALL: [Self; 3] = [Self::Dashboard, Self::Stage, Self::Camera];

    /// The page's Fluent source in `language`. A wasm bundle holds only its own page's (the
    /// others are empty there): the dashboard's words are 35 kB the stage need not download.
    pub fn source(self, language: Language) -> &'static str {
        match (self, language) {
            #[cfg(any(not(target_arch = "wasm32"), feature = "operator"))]
            (Self::Dashboard, Language::English) => include_str!("../texts/en/dashboard.ftl"),
            #[cfg(any(not(target_arch = "wasm32"), feature = "operator"))]
            (Self::Dashboard, Language::Estonian) => include_str!("../texts/et/dashboard.ftl"),
            #[cfg(any(not(target_arch = "wasm32"), feature = "render"))]
            (Self::Stage, Language::English) => include_str!("../texts/en/stage.ftl"),
            #[cfg(any(not(target_arch = "wasm32"), feature = "render"))]
            (Self::Stage, Language::Estonian) => include_str!("../texts/et/stage.ftl"),
            #[cfg(any(not(target_arch = "wasm32"), feature = "camera"))]
            (Self::Camera, Language::English) => include_str!("../texts/en/camera.ftl"),
            #[cfg(any(not(target_arch = "wasm32"), feature = "camera"))]
            (Self::Camera, Language::Estonian) => include_str!("../texts/et/camera.ftl"),
            #[cfg(all(
                target_arch = "wasm32",
                not(all(feature = "operator", feature = "render", feature = "camera"))
            ))]
            _ => "",
        }
    }

    /// The bridge's sentences (`shared/texts/<lang>/bridge.ftl`) for the page that says them:
    /// the dashboard, which shows the bridge's refusals.
    pub fn bridge_source(self, language: Language) -> &'static str {
        match (self, language) {
            #[cfg(any(not(target_arch = "wasm32"), feature = "operator"))]
            (Self::Dashboard, Language::English) => shared::said::ENGLISH,
            #[cfg(any(not(target_arch = "wasm32"), feature = "operator"))]
            (Self::Dashboard, Language::Estonian) => shared::said::ESTONIAN,
            _ => "",
        }
    }
}

type Bundle = FluentBundle<FluentResource>;

/// One page's words in one language, English behind it for a message the language lacks.
/// Cheap to clone (the bundles are shared).
#[derive(Clone)]
pub struct Texts {
    language: Language,
    bundles: Rc<[Bundle]>,
}

impl fmt::Debug for Texts {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Texts")
            .field("language", &self.language)
            .finish_non_exhaustive()
    }
}

impl Default for Texts {
    /// The dashboard in English.
    fn default() -> Self {
        Self::new(Page::Dashboard, Language::English)
    }
}

impl PartialEq for Texts {
    fn eq(&self, other: &Self) -> bool {
        self.language == other.language && Rc::ptr_eq(&self.bundles, &other.bundles)
    }
}

fn bundle(page: Page, language: Language) -> Bundle {
    let mut bundle = FluentBundle::new(vec![language_id(language)]);
    bundle.set_use_isolating(false);
    for source in [page.source(language), page.bridge_source(language)] {
        if source.is_empty() {
            continue;
        }
        let resource = FluentResource::try_new(source.to_owned())
            // A message that does not parse is left out (and the tests fail); the rest stand.
            .unwrap_or_else(|(resource, errors)| {
                log::error!("{page:?} in {language:?}: {errors:?}");
                resource
            });
        if let Err(errors) = bundle.add_resource(resource) {
            log::error!("{page:?} in {language:?}: {errors:?}");
        }
    }
    bundle
}

fn language_id(language: Language) -> unic_langid::LanguageIdentifier {
    // Both codes parse; "und" (no language: English plurals) would only come of a typo here.
    language.code().parse().unwrap_or_default()
}

impl Texts {
    /// `page`'s words in `language`.
    pub fn new(page: Page, language: Language) -> Self {
        let mut bundles = vec![bundle(page, language)];
        if language != Language::English {
            bundles.push(bundle(page, Language::English));
        }
        Self {
            language,
            bundles: bundles.into(),
        }
    }

    /// The language they are in.
    pub fn language(&self) -> Language {
        self.language
    }

    /// Message `key` with `args`; the key itself where no bundle has it (and a test fails).
    pub fn format(&self, key: &str, args: Option<&FluentArgs<'_>>) -> String {
        for bundle in self.bundles.iter() {
            let Some(pattern) = bundle.get_message(key).and_then(|m| m.value()) else {
                continue;
            };
            let mut errors = Vec::new();
            let text = bundle.format_pattern(pattern, args, &mut errors);
            if !errors.is_empty() {
                log::warn!("{key}: {errors:?}");
            }
            return text.into_owned();
        }
        log::warn!("no text for {key}");
        key.to_owned()
    }

    /// Message `key` with its variables as `(name, value)` pairs: what [`tr!`] says, one
    /// function for every call (not a copy of the arguments' building at each).
    pub fn format_with(
        &self,
        key: &str,
        args: &[(&str, fluent_bundle::FluentValue<'_>)],
    ) -> String {
        let mut fluent = FluentArgs::with_capacity(args.len());
        for (name, value) in args {
            fluent.set(*name, value.clone());
        }
        self.format(key, Some(&fluent))
    }

    /// A sentence of the bridge's, in this language where the page has the bridge's words
    /// (the dashboard), in English otherwise; the sentences inside it likewise.
    pub fn said(&self, said: &Said) -> String {
        if !self.bundles.iter().any(|b| b.has_message(&said.id)) {
            return said.english();
        }
        let args = said.fluent_args(&|inner| self.said(inner), &|value, places| {
            self.decimal(value, usize::from(places))
        });
        self.format(&said.id, Some(&args))
    }

    /// `value` with `places` decimals, written as the language writes it ("2.5" or "2,5").
    pub fn decimal(&self, value: f64, places: usize) -> String {
        let text = format!("{value:.places$}");
        match self.language {
            Language::English => text,
            Language::Estonian => text.replace('.', ","),
        }
    }
}

/// A value for a Fluent variable: numbers as numbers (for plurals), the rest as text.
pub fn arg<'a>(value: impl Into<fluent_bundle::FluentValue<'a>>) -> fluent_bundle::FluentValue<'a> {
    value.into()
}

/// Says message `$key` of [`Texts`] `$texts`, with Fluent variables `name = value`:
/// `tr!(texts, "slot-title", number = 3)`.
macro_rules! tr {
    ($texts:expr, $key:literal) => {
        $texts.format($key, None)
    };
    ($texts:expr, $key:literal, $($name:ident = $value:expr),+ $(,)?) => {
        $texts.format_with($key, &[$((stringify!($name), $crate::texts::arg($value))),+])
    };
}
pub(crate) use tr;

#[cfg(test)]
mod tests;
