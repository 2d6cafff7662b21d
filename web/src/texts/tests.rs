//! The bundles against each other and against the code that says them.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

use fluent_syntax::ast;

use super::*;

/// Each message's variables, by id (attributes are not used by the pages).
fn messages(page: Page, language: Language) -> BTreeMap<String, BTreeSet<String>> {
    messages_in(&format!("{page:?}"), page.source(language), language)
}

/// The bridge's sentences' variables, by id.
fn bridge_messages(language: Language) -> BTreeMap<String, BTreeSet<String>> {
    messages_in(
        "bridge.ftl",
        Page::Dashboard.bridge_source(language),
        language,
    )
}

/// Each message's variables in one file, by id.
fn messages_in(page: &str, source: &str, language: Language) -> BTreeMap<String, BTreeSet<String>> {
    let resource = fluent_syntax::parser::parse(source).unwrap_or_else(|(_, errors)| {
        panic!("{page:?} in {language:?} does not parse: {errors:?}")
    });
    let mut out = BTreeMap::new();
    for entry in resource.body {
        match entry {
            ast::Entry::Message(message) => {
                let mut variables = BTreeSet::new();
                if let Some(pattern) = &message.value {
                    pattern_variables(pattern, &mut variables);
                } else {
                    panic!("{page:?} in {language:?}: {} has no value", message.id.name);
                }
                let earlier = out.insert(message.id.name.to_owned(), variables);
                assert!(earlier.is_none(), "{} twice", message.id.name);
            }
            ast::Entry::Junk { content } => panic!("{page:?} in {language:?}: junk {content:?}"),
            _ => {}
        }
    }
    out
}

fn pattern_variables(pattern: &ast::Pattern<&str>, out: &mut BTreeSet<String>) {
    for element in &pattern.elements {
        if let ast::PatternElement::Placeable { expression } = element {
            expression_variables(expression, out);
        }
    }
}

fn expression_variables(expression: &ast::Expression<&str>, out: &mut BTreeSet<String>) {
    match expression {
        ast::Expression::Select { selector, variants } => {
            inline_variables(selector, out);
            for variant in variants {
                pattern_variables(&variant.value, out);
            }
        }
        ast::Expression::Inline(inline) => inline_variables(inline, out),
    }
}

fn inline_variables(inline: &ast::InlineExpression<&str>, out: &mut BTreeSet<String>) {
    match inline {
        ast::InlineExpression::VariableReference { id } => {
            out.insert(id.name.to_owned());
        }
        ast::InlineExpression::FunctionReference { arguments, .. } => {
            for argument in &arguments.positional {
                inline_variables(argument, out);
            }
        }
        ast::InlineExpression::Placeable { expression } => expression_variables(expression, out),
        _ => {}
    }
}

/// A file's messages and their variables, by id.
type Words = BTreeMap<String, BTreeSet<String>>;

/// Every file of words, by name, in both languages.
fn all_words() -> Vec<(String, [Words; 2])> {
    let mut all: Vec<_> = Page::ALL
        .iter()
        .map(|&page| {
            (
                format!("{page:?}"),
                Language::ALL.map(|language| messages(page, language)),
            )
        })
        .collect();
    all.push(("bridge.ftl".to_owned(), Language::ALL.map(bridge_messages)));
    all
}

#[test]
fn every_message_is_in_both_languages_with_the_same_variables() {
    for (page, [estonian, english]) in all_words() {
        let only_english: Vec<_> = english
            .keys()
            .filter(|k| !estonian.contains_key(*k))
            .collect();
        let only_estonian: Vec<_> = estonian
            .keys()
            .filter(|k| !english.contains_key(*k))
            .collect();
        assert!(
            only_english.is_empty() && only_estonian.is_empty(),
            "{page:?}: only in English {only_english:?}, only in Estonian {only_estonian:?}"
        );
        for (key, variables) in &english {
            assert_eq!(
                Some(variables),
                estonian.get(key),
                "{page:?}: {key} has other variables in Estonian"
            );
        }
    }
}

#[test]
fn the_bridges_sentences_have_ids_of_their_own() {
    // The dashboard's bundles hold its words and the bridge's: no id may be in both.
    for language in Language::ALL {
        let bridge = bridge_messages(language);
        assert!(
            bridge.len() >= 60,
            "only {} of the bridge's sentences",
            bridge.len()
        );
        assert!(bridge.keys().all(|k| k.starts_with("bridge-")));
        for page in Page::ALL {
            let words = messages(page, language);
            let theirs: Vec<_> = words.keys().filter(|k| k.starts_with("bridge-")).collect();
            assert!(
                theirs.is_empty(),
                "{page:?} uses the bridge's prefix: {theirs:?}"
            );
        }
    }
}

#[test]
fn the_bridges_sentences_are_said_in_the_dashboards_language_and_english_elsewhere() {
    let refusal = shared::said!(
        "bridge-cannot-go-back",
        id = 7_u64,
        why = shared::said!(
            "bridge-file-in-use",
            name = "pink.glb",
            doing = "deleted",
            uses = vec![
                shared::said!("bridge-use-slot", number = 2_usize),
                shared::said!("bridge-use-cue", number = 3_usize, name = "Metsas"),
            ]
        )
    );
    assert_eq!(
        Texts::new(Page::Dashboard, Language::Estonian).said(&refusal),
        "versioonile 7 ei saa tagasi minna: pink.glb ei saa kustutada: seda kasutab koht 2, \
         märk 3 Metsas; vali seal enne midagi muud"
    );
    let english = "cannot go back to version 7: pink.glb cannot be deleted: slot 2, cue 3 Metsas \
                   uses it; choose another there first";
    assert_eq!(
        Texts::new(Page::Dashboard, Language::English).said(&refusal),
        english
    );
    assert_eq!(refusal.to_string(), english);
    // A page without the bridge's words says its English.
    assert_eq!(
        Texts::new(Page::Stage, Language::Estonian).said(&refusal),
        english
    );
    // A plural chosen by the count, as each language chooses it.
    let found = |n: u32| shared::said!("bridge-sensors-found", count = n);
    let et = Texts::new(Page::Dashboard, Language::Estonian);
    assert_eq!(found(1).to_string(), "1 sensor found");
    assert_eq!(found(3).to_string(), "3 sensors found");
    assert_eq!(et.said(&found(1)), "leitud 1 andur");
    assert_eq!(et.said(&found(3)), "leitud 3 andurit");
    // A choice made by a value.
    let renamed = shared::said!("bridge-name-taken", library = "sets", name = "Mets.glb");
    assert_eq!(
        Texts::new(Page::Dashboard, Language::Estonian).said(&renamed),
        "dekoratsioon nimega Mets.glb on juba olemas"
    );
}

#[test]
fn every_message_formats_without_errors_in_both_languages() {
    for page in Page::ALL {
        for language in Language::ALL {
            let texts = Texts::new(page, language);
            let mut all = messages(page, language);
            if page == Page::Dashboard {
                all.extend(bridge_messages(language));
            }
            for (key, variables) in all {
                let mut args = FluentArgs::new();
                for name in &variables {
                    args.set(name.as_str(), "x");
                }
                let bundle = &texts.bundles[0];
                let message = bundle.get_message(&key).expect("parsed above");
                let mut errors = Vec::new();
                let text = bundle.format_pattern(
                    message.value().expect("checked above"),
                    Some(&args),
                    &mut errors,
                );
                assert!(errors.is_empty(), "{page:?} {language:?} {key}: {errors:?}");
                assert!(
                    !text.trim().is_empty(),
                    "{page:?} {language:?} {key} says nothing"
                );
                assert!(
                    !text.contains(['\u{2068}', '\u{2069}']),
                    "{key}: bidi isolation is on, and the fonts have no glyph for it"
                );
            }
        }
    }
}

#[test]
fn a_number_is_written_as_each_language_writes_it() {
    let en = Texts::new(Page::Dashboard, Language::English);
    let et = Texts::new(Page::Dashboard, Language::Estonian);
    assert_eq!(en.decimal(2.46, 1), "2.5");
    assert_eq!(et.decimal(2.46, 1), "2,5");
    assert_eq!(et.decimal(-0.5, 2), "-0,50");
}

#[test]
fn a_device_keeps_its_choice_and_otherwise_gets_its_browsers_language() {
    assert_eq!(
        Language::preferred(None, ["et-EE", "en"]),
        Language::Estonian
    );
    assert_eq!(
        Language::preferred(None, ["de", "EN-gb"]),
        Language::English
    );
    assert_eq!(Language::preferred(None, ["fi", "ru"]), Language::English);
    assert_eq!(Language::preferred(Some("et"), ["en"]), Language::Estonian);
    assert_eq!(Language::preferred(Some("en"), ["et"]), Language::English);
    // A stored value the pages do not speak (an older page's, a hand edit) is ignored.
    assert_eq!(
        Language::preferred(Some("klingon"), ["et"]),
        Language::Estonian
    );
}

#[test]
fn a_missing_message_says_its_key_and_estonian_falls_back_to_english() {
    let et = Texts::new(Page::Dashboard, Language::Estonian);
    assert_eq!(et.format("no-such-message", None), "no-such-message");
}

// The code against the bundles.

fn web_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn www_dir() -> PathBuf {
    web_dir().join("../www")
}

/// The Rust sources whose words are `page`'s: everything they show is said through [`tr!`].
fn rust_sources(page: Page) -> Vec<PathBuf> {
    let src = web_dir().join("src");
    match page {
        Page::Dashboard => {
            let mut files: Vec<PathBuf> = std::fs::read_dir(src.join("operator"))
                .expect("web/src/operator")
                .map(|entry| entry.expect("a directory entry").path())
                .filter(|path| path.extension().is_some_and(|e| e == "rs"))
                .collect();
            files.push(src.join("wasm/operator_app.rs"));
            files.sort();
            files
        }
        // The stage's Rust says nothing on the projection: its sentences are logs and problems
        // reported to the dashboard (which shows the bridge's and stages' own words as detail).
        Page::Stage => Vec::new(),
        Page::Camera => vec![src.join("wasm/camera_page.rs")],
    }
}

/// The page's own HTML and scripts.
fn www_sources(page: Page) -> Vec<PathBuf> {
    let www = www_dir();
    match page {
        Page::Dashboard => vec![www.join("operator.html")],
        Page::Stage => vec![www.join("stage.html"), www.join("stage.js")],
        Page::Camera => vec![www.join("camera.html"), www.join("camera.js")],
    }
}

/// A string literal in Rust code, and the line it is on.
#[derive(Debug)]
struct Literal {
    line: usize,
    text: String,
}

/// Which lines (from 1) of `source` show no words, by their authors' say: a line whose comment
/// (or the line above's) says `not words:`, and the lines between `// not words, below:` and
/// `// words again`.
fn exempt_lines(source: &str) -> Vec<bool> {
    let lines: Vec<&str> = source.lines().collect();
    let mut out = vec![false; lines.len() + 2];
    let mut region = false;
    for (i, line) in lines.iter().enumerate() {
        if line.contains("// not words, below:") {
            region = true;
        }
        if line.contains("// words again") {
            region = false;
        }
        let marked = |l: Option<&&str>| l.is_some_and(|l| l.contains("not words:"));
        out[i + 1] = region || marked(Some(line)) || (i >= 1 && marked(lines.get(i - 1)));
    }
    out
}

/// The string literals of `source` before its tests (the first `#[cfg(test)]`), without those
/// in comments or on [`exempt_lines`].
fn rust_literals(source: &str) -> Vec<Literal> {
    let code = source.split("#[cfg(test)]").next().unwrap_or(source);
    let mut out = Vec::new();
    let chars: Vec<char> = code.chars().collect();
    let exempted = exempt_lines(code);
    let push = |out: &mut Vec<Literal>, line: usize, text: String| {
        if !exempted.get(line).copied().unwrap_or(false) {
            out.push(Literal { line, text });
        }
    };
    let (mut i, mut line) = (0, 1);
    while i < chars.len() {
        let c = chars[i];
        let next = chars.get(i + 1).copied();
        match c {
            '\n' => line += 1,
            '/' if next == Some('/') => {
                while i < chars.len() && chars[i] != '\n' {
                    i += 1;
                }
                continue;
            }
            '/' if next == Some('*') => {
                while i + 1 < chars.len() && !(chars[i] == '*' && chars[i + 1] == '/') {
                    if chars[i] == '\n' {
                        line += 1;
                    }
                    i += 1;
                }
                i += 2;
                continue;
            }
            '\'' => {
                // A char literal ('a', '\n', '"'), or a lifetime ('a): skip the former.
                if next == Some('\\') {
                    i += 2;
                    while i < chars.len() && chars[i] != '\'' {
                        i += 1;
                    }
                } else if chars.get(i + 2) == Some(&'\'') {
                    i += 2;
                }
            }
            'r' if matches!(next, Some('"') | Some('#'))
                && !chars
                    .get(i.wrapping_sub(1))
                    .is_some_and(|p| p.is_alphanumeric() || *p == '_') =>
            {
                let mut j = i + 1;
                let mut hashes = 0;
                while chars.get(j) == Some(&'#') {
                    hashes += 1;
                    j += 1;
                }
                if chars.get(j) == Some(&'"') {
                    let start_line = line;
                    let mut text = String::new();
                    j += 1;
                    while let Some(&ch) = chars.get(j) {
                        if ch == '"' && (1..=hashes).all(|h| chars.get(j + h) == Some(&'#')) {
                            j += 1 + hashes;
                            break;
                        }
                        if ch == '\n' {
                            line += 1;
                        }
                        text.push(ch);
                        j += 1;
                    }
                    push(&mut out, start_line, text);
                    i = j;
                    continue;
                }
            }
            '"' => {
                let start_line = line;
                let mut text = String::new();
                i += 1;
                while i < chars.len() && chars[i] != '"' {
                    if chars[i] == '\\' {
                        i += 1;
                    }
                    if chars.get(i) == Some(&'\n') {
                        line += 1;
                    }
                    if let Some(&ch) = chars.get(i) {
                        text.push(ch);
                    }
                    i += 1;
                }
                push(&mut out, start_line, text);
            }
            _ => {}
        }
        i += 1;
    }
    out
}

/// Units and symbols that are the same in both languages.
const SAME_IN_BOTH: [&str; 14] = [
    "m", "cm", "mm", "ms", "s", "px", "Hz", "MB", "kB", "KB", "GB", "B", "fps", "x",
];

/// Whether `text` (a literal or a text node) holds words a reader reads: a run of two letters
/// or more outside `{…}` placeholders that is not a unit.
fn has_words(text: &str) -> bool {
    let mut outside = String::new();
    let mut depth = 0;
    for c in text.chars() {
        match c {
            '{' => depth += 1,
            '}' => depth = i32::max(depth - 1, 0),
            _ if depth == 0 => outside.push(c),
            _ => {}
        }
    }
    outside
        .split(|c: char| !c.is_alphabetic())
        .any(|word| word.chars().count() >= 2 && !SAME_IN_BOTH.contains(&word))
}

/// The keys `source` says: `tr!(…, "key"` in Rust; `t('key'` and `data-l10n-id="key"` on a page.
fn keys_said(source: &str) -> BTreeSet<String> {
    let mut out = BTreeSet::new();
    let mut take = |rest: &str, quote: char| {
        if let Some(rest) = rest.strip_prefix(quote)
            && let Some(end) = rest.find(quote)
        {
            out.insert(rest[..end].to_owned());
        }
    };
    for (at, _) in source.match_indices("tr!(") {
        // The key is the first literal after the texts' expression.
        let rest = &source[at..];
        if let Some(quote) = rest.find('"') {
            take(&rest[quote..], '"');
        }
    }
    for marker in ["t('", "data-l10n-id=\"", "data-l10n-title=\""] {
        for (at, _) in source.match_indices(marker) {
            // `t('…')`, not `get('…')`.
            let before = source[..at].chars().next_back();
            if marker == "t('"
                && before.is_some_and(|c| c.is_alphanumeric() || c == '_' || c == '.')
            {
                continue;
            }
            let quote = marker.chars().last().expect("a quote");
            take(&source[at + marker.len() - 1..], quote);
        }
    }
    out
}

fn read(path: &Path) -> String {
    std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

#[test]
fn every_key_the_pages_say_is_in_the_bundles_and_every_message_is_said() {
    for page in Page::ALL {
        let known = messages(page, Language::English);
        let mut said = BTreeSet::new();
        for path in rust_sources(page).iter().chain(&www_sources(page)) {
            let source = read(path);
            // A key kept in a table (`("tint-warm", [255, 205, 150])`) is said where it is used.
            said.extend(
                rust_literals(&source)
                    .into_iter()
                    .map(|l| l.text)
                    .filter(|t| known.contains_key(t)),
            );
            // And in a page's script, a key in quotes ('upload-in-models').
            said.extend(
                known
                    .keys()
                    .filter(|k| source.contains(&format!("'{k}'")))
                    .cloned(),
            );
            for key in keys_said(&source) {
                assert!(
                    known.contains_key(&key),
                    "{}: {key} is in no {page:?} bundle",
                    path.display()
                );
                said.insert(key);
            }
        }
        let unsaid: Vec<_> = known.keys().filter(|k| !said.contains(*k)).collect();
        assert!(unsaid.is_empty(), "{page:?}: nobody says {unsaid:?}");
    }
}

#[test]
fn no_words_are_written_in_the_pages_code_outside_the_bundles() {
    let mut found = Vec::new();
    for page in Page::ALL {
        let keys = messages(page, Language::English);
        for path in rust_sources(page) {
            let source = read(&path);
            let lines: Vec<&str> = source.lines().collect();
            for literal in rust_literals(&source) {
                let line = lines.get(literal.line - 1).copied().unwrap_or_default();
                // Ids, logs and the page's own names, which nobody reads on the screen.
                let machine = [
                    "Id::new(",
                    "Id::unique(",
                    "id_salt(",
                    "push_id(",
                    "make_persistent_id(",
                    ".with(\"",
                    "Grid::new(",
                    "Panel::top(",
                    "Panel::bottom(",
                    "ComboBox::new((",
                    "get_temp",
                    "section_ui(",
                    "query_param(",
                    "call_global",
                    "log::",
                    "reason = ",
                ]
                .iter()
                .any(|m| line.contains(m));
                if has_words(&literal.text) && !keys.contains_key(&literal.text) && !machine {
                    found.push(format!(
                        "{}:{}: {:?}",
                        path.display(),
                        literal.line,
                        literal.text
                    ));
                }
            }
        }
        for path in www_sources(page) {
            found.extend(page_words(&path, &read(&path)));
        }
    }
    assert!(
        found.is_empty(),
        "words written outside web/texts (say them with tr! or t(), or mark a line that \
         shows no words with `// not words: why`):\n{}",
        found.join("\n")
    );
}

/// Words on a page outside the bundles: an HTML element's text without `data-l10n-id`, or a
/// script's `textContent =` / `fail(` with a quoted word.
fn page_words(path: &Path, source: &str) -> Vec<String> {
    let mut found = Vec::new();
    let is_html = path.extension().is_some_and(|e| e == "html");
    let exempted = exempt_lines(source);
    let mut in_code = !is_html;
    for (number, line) in source.lines().enumerate() {
        let trimmed = line.trim_start();
        if is_html && (trimmed.starts_with("<script") || trimmed.starts_with("<style")) {
            in_code = !(line.contains("</script>") || line.contains("</style>"));
            continue;
        }
        if is_html && (trimmed.starts_with("</script>") || trimmed.starts_with("</style>")) {
            in_code = false;
            continue;
        }
        let comment = ["//", "<!--", "*"].iter().any(|c| trimmed.starts_with(c));
        if comment || exempted[number + 1] {
            continue;
        }
        let shown = ["textContent =", "fail(", "title =", "confirm(", "alert("]
            .iter()
            .any(|m| line.contains(m));
        if shown && quoted_words(line) {
            found.push(format!(
                "{}:{}: {}",
                path.display(),
                number + 1,
                line.trim()
            ));
        }
        if !in_code {
            // `<tag …>text<`: the text needs the tag's data-l10n-id.
            for (at, _) in line.match_indices('>') {
                let text = line[at + 1..].split('<').next().unwrap_or_default();
                let tag = line[..at].rsplit('<').next().unwrap_or_default();
                let code = tag.starts_with("script") || tag.starts_with("style");
                if has_words(text) && !tag.contains("data-l10n-id") && !code {
                    found.push(format!(
                        "{}:{}: {}",
                        path.display(),
                        number + 1,
                        text.trim()
                    ));
                }
            }
        }
    }
    found
}

/// Whether a script line has a quoted literal (', " or `) with words, `t('key')` aside.
fn quoted_words(line: &str) -> bool {
    let mut rest = line;
    while let Some(start) = rest.find(['\'', '"', '`']) {
        let quote = rest[start..].chars().next().expect("found above");
        let after = &rest[start + 1..];
        let Some(end) = after.find(quote) else { break };
        let literal = &after[..end];
        let before = rest[..start].trim_end();
        // A key, or a code compared with (`phase !== 'running'`).
        let is_key = before.ends_with("t(") || before.ends_with("===") || before.ends_with("!==");
        // A template's `${…}` is code, not words.
        let words = literal.replace("${", "{");
        if !is_key && has_words(&words) {
            return true;
        }
        rest = &after[end + 1..];
    }
    false
}

#[test]
fn the_scanner_finds_words_and_leaves_code_alone() {
    let source = r##"
fn a(ui: &mut egui::Ui) {
    ui.label("Hide avatar"); // found
    ui.label(tr!(view.texts, "slot-hide"));
    let c = '"'; let d: &'static str = "{:.1} m";
    ui.push_id("cue_rows", |ui| {});
    // ui.label("in a comment");
    // not words: a font's name
    let font = "Ubuntu-Light";
    let raw = r#"Raw "words""#;
}
#[cfg(test)]
mod tests { fn b() { ui.label("in a test"); } }
"##;
    let texts: Vec<String> = rust_literals(source)
        .into_iter()
        .filter(|l| has_words(&l.text))
        .map(|l| format!("{}:{}", l.line, l.text))
        .collect();
    assert_eq!(
        texts,
        [
            "3:Hide avatar",
            "4:slot-hide",
            "6:cue_rows",
            "10:Raw \"words\""
        ]
    );
    assert!(!has_words("{:.1} m · {} ms"));
    assert!(has_words("{count} frames/s"));
    assert!(quoted_words("box.textContent = `starting…`;"));
    assert!(!quoted_words("box.textContent = t('stage-starting');"));
    assert!(!quoted_words("box.textContent = `${a} · ${b}`;"));
    assert_eq!(
        keys_said(r#"tr!(view.texts, "a-b", n = 1) t('c-d') <p data-l10n-id="e">"#),
        ["a-b", "c-d", "e"].map(str::to_owned).into()
    );
}
