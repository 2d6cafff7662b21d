//! The page's language: chosen once per device (kept in the browser's `localStorage`), else the
//! browser's own; and `text(key, args)` for the page's scripts, from the same bundles as the
//! Rust code's words.

use std::cell::RefCell;

use fluent_bundle::{FluentArgs, FluentValue};
use wasm_bindgen::prelude::*;

use crate::texts::{Language, Page, Texts};

/// Where the device keeps its choice (the same key on every page of the bridge's origin).
const STORAGE_KEY: &str = "kehastus-language";

/// This bundle's page.
fn page() -> Page {
    if cfg!(feature = "operator") {
        Page::Dashboard
    } else if cfg!(feature = "camera") {
        Page::Camera
    } else {
        Page::Stage
    }
}

thread_local! {
    static TEXTS: RefCell<Option<Texts>> = const { RefCell::new(None) };
}

fn storage() -> Option<web_sys::Storage> {
    web_sys::window()?.local_storage().ok().flatten()
}

/// The device's language: `?lang=` for this visit, else its choice, else the browser's.
pub fn device_language() -> Language {
    if let Some(language) = super::page::query_param("lang").and_then(|l| Language::from_tag(&l)) {
        return language;
    }
    let stored = storage().and_then(|s| s.get_item(STORAGE_KEY).ok().flatten());
    let browser: Vec<String> = web_sys::window()
        .map(|w| {
            w.navigator()
                .languages()
                .iter()
                .filter_map(|l| l.as_string())
                .collect()
        })
        .unwrap_or_default();
    Language::preferred(stored.as_deref(), browser.iter().map(String::as_str))
}

/// Remembers `language` for this device, and says it to the document (`<html lang>`). (The
/// dashboard's choice; the stage and camera pages follow it on the same origin.)
#[cfg_attr(
    not(feature = "operator"),
    expect(dead_code, reason = "only the dashboard has a language choice")
)]
pub fn remember_language(language: Language) {
    if let Some(storage) = storage()
        && let Err(err) = storage.set_item(STORAGE_KEY, language.code())
    {
        log::warn!("the language is not remembered: {err:?}");
    }
    set_document_language(language);
    TEXTS.with(|t| *t.borrow_mut() = Some(Texts::new(page(), language)));
}

fn set_document_language(language: Language) {
    if let Some(root) = web_sys::window()
        .and_then(|w| w.document())
        .and_then(|d| d.document_element())
        && let Err(err) = root.set_attribute("lang", language.code())
    {
        log::warn!("<html lang> not set: {err:?}");
    }
}

/// The page's words in the device's language (made once).
pub fn texts() -> Texts {
    TEXTS.with(|t| {
        t.borrow_mut()
            .get_or_insert_with(|| {
                let language = device_language();
                set_document_language(language);
                Texts::new(page(), language)
            })
            .clone()
    })
}

/// Message `key` of this page in the device's language, for the page's script: `args` is an
/// object of its variables (numbers stay numbers, for plurals; the rest become text).
#[wasm_bindgen]
pub fn text(key: &str, args: JsValue) -> String {
    let mut fluent = FluentArgs::new();
    if let Some(object) = args.dyn_ref::<js_sys::Object>() {
        for entry in js_sys::Object::entries(object).iter() {
            let pair: js_sys::Array = entry.unchecked_into();
            let Some(name) = pair.get(0).as_string() else {
                continue;
            };
            let value = pair.get(1);
            let value = match value.as_f64() {
                Some(number) => FluentValue::from(number),
                None => FluentValue::from(value.as_string().unwrap_or_default()),
            };
            fluent.set(name, value);
        }
    }
    texts().format(key, Some(&fluent))
}

/// The device's language code ("et", "en"), for the page's script.
#[wasm_bindgen]
pub fn language() -> String {
    texts().language().code().to_owned()
}

/// Fills every element with a `data-l10n-id` with its message (the page's fixed words), and
/// gives every element with a `data-l10n-title` its message as its tooltip.
#[wasm_bindgen]
pub fn translate_page() {
    let Some(document) = web_sys::window().and_then(|w| w.document()) else {
        return;
    };
    let Ok(elements) = document.query_selector_all("[data-l10n-id], [data-l10n-title]") else {
        return;
    };
    let texts = texts();
    for index in 0..elements.length() {
        let Some(element) = elements
            .item(index)
            .and_then(|n| n.dyn_into::<web_sys::Element>().ok())
        else {
            continue;
        };
        if let Some(key) = element.get_attribute("data-l10n-id") {
            element.set_text_content(Some(&texts.format(&key, None)));
        }
        if let Some(key) = element.get_attribute("data-l10n-title")
            && let Err(err) = element.set_attribute("title", &texts.format(&key, None))
        {
            log::warn!("{key}: {err:?}");
        }
    }
}
