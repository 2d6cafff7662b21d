//! Sentences the bridge says to a person (a refusal, why a sensor warns) as data: a message of
//! the bridge's words with its values, so that each page says it in its operator's language.
//!
//! The words are Project Fluent files, `shared/texts/<lang>/bridge.ftl`, one message per kind
//! of sentence (ids start with `bridge-`). The dashboard adds them to its own bundles and says a
//! [`Said`] in Estonian or English; everywhere else (logs, the HTTP API, OSC, a third-party
//! client) a [`Said`]'s [`Display`](fmt::Display) is its English, from the same file.
//!
//! Invariants, each checked by a test: every message is in both languages with the same
//! variables (`web::texts::tests`); every [`said!`] in the sources names a message of the
//! English file and only variables it has (`said::tests`).

use std::borrow::Cow;
use std::fmt;
use std::sync::OnceLock;

use fluent_bundle::{FluentArgs, FluentResource, FluentValue};
use serde::{Deserialize, Serialize};

/// The bridge's sentences in English.
pub const ENGLISH: &str = include_str!("../texts/en/bridge.ftl");
/// The bridge's sentences in Estonian.
pub const ESTONIAN: &str = include_str!("../texts/et/bridge.ftl");

/// How deep sentences may sit inside sentences in a message read from the wire (the deepest
/// the bridge says is three: a version not restored because a cue's slot has no model).
pub const MAX_DEPTH: usize = 8;

/// A sentence for a person: the id of its message in `bridge.ftl` and its values.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Said {
    /// The message id ("bridge-nothing-to-undo").
    pub id: String,
    /// Its variables, by name.
    pub args: Vec<(String, SaidValue)>,
}

/// What [`Said`] reads from the wire, before its depth is checked.
#[derive(Deserialize)]
struct SaidFields {
    id: String,
    args: Vec<(String, SaidValue)>,
}

thread_local! {
    static DEPTH: std::cell::Cell<usize> = const { std::cell::Cell::new(0) };
}

/// One level of [`Said`] being read; the level is left when this drops (also on an error).
struct Level;

impl Level {
    fn enter() -> Option<Self> {
        DEPTH.with(|depth| {
            (depth.get() < MAX_DEPTH).then(|| {
                depth.set(depth.get() + 1);
                Self
            })
        })
    }
}

impl Drop for Level {
    fn drop(&mut self) {
        DEPTH.with(|depth| depth.set(depth.get().saturating_sub(1)));
    }
}

impl<'de> Deserialize<'de> for Said {
    /// Refuses sentences nested deeper than [`MAX_DEPTH`]: a message of a few bytes per level
    /// would otherwise recurse until the stack is gone.
    fn deserialize<D: serde::Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        let Some(_level) = Level::enter() else {
            return Err(serde::de::Error::custom(format!(
                "sentences nested deeper than {MAX_DEPTH}"
            )));
        };
        let SaidFields { id, args } = SaidFields::deserialize(deserializer)?;
        Ok(Self { id, args })
    }
}

/// The value of one variable of a [`Said`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum SaidValue {
    /// A name or the text of a lower layer's error, said as it is.
    Text(String),
    /// A whole number: a slot, a count (a message may choose its plural by it).
    Count(i64),
    /// A measure, written with `places` decimals as the language writes them ("2.5", "2,5").
    Decimal {
        /// The value.
        value: f64,
        /// Decimals shown.
        places: u8,
    },
    /// A sentence inside the sentence, said in the same language.
    Said(Box<Said>),
    /// Sentences said one after another, separated by commas ("slot 1, cue 2 Forest").
    List(Vec<Said>),
}

impl From<&str> for SaidValue {
    fn from(text: &str) -> Self {
        Self::Text(text.to_owned())
    }
}

impl From<String> for SaidValue {
    fn from(text: String) -> Self {
        Self::Text(text)
    }
}

impl From<&String> for SaidValue {
    fn from(text: &String) -> Self {
        Self::Text(text.clone())
    }
}

macro_rules! counts {
    ($($t:ty),*) => {
        $(impl From<$t> for SaidValue {
            fn from(n: $t) -> Self {
                Self::Count(i64::try_from(n).unwrap_or(i64::MAX))
            }
        })*
    };
}
counts!(u8, u16, u32, u64, usize, i32, i64);

impl From<Said> for SaidValue {
    fn from(said: Said) -> Self {
        Self::Said(Box::new(said))
    }
}

impl From<Vec<Said>> for SaidValue {
    fn from(list: Vec<Said>) -> Self {
        Self::List(list)
    }
}

/// A decimal value for a [`Said`]: `decimal(14.2, 1)`.
pub fn decimal(value: impl Into<f64>, places: u8) -> SaidValue {
    SaidValue::Decimal {
        value: value.into(),
        places,
    }
}

impl Said {
    /// Message `id` with no variables yet.
    pub fn new(id: &str) -> Self {
        Self {
            id: id.to_owned(),
            args: Vec::new(),
        }
    }

    /// With variable `name` set to `value`.
    #[must_use]
    pub fn with(mut self, name: &str, value: impl Into<SaidValue>) -> Self {
        self.args.push((name.to_owned(), value.into()));
        self
    }

    /// Its variables as Fluent's, each said as the caller's language says it: `say` for a
    /// sentence inside, `decimal` for a measure.
    pub fn fluent_args(
        &self,
        say: &dyn Fn(&Said) -> String,
        decimal: &dyn Fn(f64, u8) -> String,
    ) -> FluentArgs<'static> {
        let mut args = FluentArgs::with_capacity(self.args.len());
        for (name, value) in &self.args {
            let value: FluentValue<'static> = match value {
                SaidValue::Text(text) => FluentValue::String(Cow::Owned(text.clone())),
                // Fluent's numbers are f64: exact for every count a sentence says.
                #[expect(clippy::cast_precision_loss, reason = "counts far below 2^53")]
                SaidValue::Count(n) => FluentValue::from(*n as f64),
                SaidValue::Decimal { value, places } => {
                    FluentValue::String(Cow::Owned(decimal(*value, *places)))
                }
                SaidValue::Said(inner) => FluentValue::String(Cow::Owned(say(inner))),
                SaidValue::List(list) => FluentValue::String(Cow::Owned(
                    list.iter().map(say).collect::<Vec<_>>().join(", "),
                )),
            };
            args.set(name.clone(), value);
        }
        args
    }

    /// In English.
    pub fn english(&self) -> String {
        let bundle = ENGLISH_BUNDLE.get_or_init(english_bundle);
        let Some(pattern) = bundle.get_message(&self.id).and_then(|m| m.value()) else {
            // A message the file lacks (a test fails): still readable in a log.
            return format!("{} {:?}", self.id, self.args);
        };
        let args = self.fluent_args(&Said::english, &|value, places| {
            format!("{value:.*}", usize::from(places))
        });
        let mut errors = Vec::new();
        bundle
            .format_pattern(pattern, Some(&args), &mut errors)
            .into_owned()
    }
}

impl fmt::Display for Said {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.english())
    }
}

/// Says message `$id` of the bridge's words with variables `name = value`:
/// `said!("bridge-no-take", name = file)`.
#[macro_export]
macro_rules! said {
    ($id:literal) => {
        $crate::said::Said::new($id)
    };
    ($id:literal, $($name:ident = $value:expr),+ $(,)?) => {
        $crate::said::Said::new($id)$(.with(stringify!($name), $value))+
    };
}

type EnglishBundle = fluent_bundle::concurrent::FluentBundle<FluentResource>;

static ENGLISH_BUNDLE: OnceLock<EnglishBundle> = OnceLock::new();

fn english_bundle() -> EnglishBundle {
    // A message that does not parse is left out (and the tests fail); the rest stand.
    let resource =
        FluentResource::try_new(ENGLISH.to_owned()).unwrap_or_else(|(resource, _)| resource);
    let english: unic_langid::LanguageIdentifier = "en".parse().unwrap_or_default();
    let mut bundle = EnglishBundle::new_concurrent(vec![english]);
    // The pages' fonts have no glyph for Fluent's isolation marks, and logs need none.
    bundle.set_use_isolating(false);
    // Ids are unique in the file (a test checks it), so nothing is refused here.
    let _duplicates = bundle.add_resource(resource);
    bundle
}

#[cfg(test)]
mod tests;
