use std::path::{Path, PathBuf};

use super::*;

/// Every `.rs` file under `dir`.
fn sources(dir: &Path, found: &mut Vec<PathBuf>) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for entry in entries.flatten() {
        let path = entry.path();
        if path.is_dir() {
            sources(&path, found);
        } else if path.extension().is_some_and(|e| e == "rs") {
            found.push(path);
        }
    }
}

/// Each `said!("id", a = …, b = …)` in `code`: its id and its variables' names.
fn said_calls(code: &str) -> Vec<(String, Vec<String>)> {
    let mut calls = Vec::new();
    let mut rest = code;
    while let Some(at) = rest.find("said!(\"") {
        rest = &rest[at + 7..];
        let Some(end) = rest.find('"') else { break };
        let id = rest[..end].to_owned();
        // The variables: `name =` at the call's own depth, up to its closing parenthesis.
        let mut names = Vec::new();
        let mut depth = 0_i32;
        let mut word = String::new();
        let mut in_string = false;
        let mut chars = rest[end + 1..].chars().peekable();
        while let Some(c) = chars.next() {
            if in_string {
                if c == '\\' {
                    chars.next();
                } else if c == '"' {
                    in_string = false;
                }
                continue;
            }
            match c {
                '"' => in_string = true,
                '(' | '[' | '{' => depth += 1,
                ')' | ']' | '}' if depth == 0 => break,
                ')' | ']' | '}' => depth -= 1,
                '=' if depth == 0 && chars.peek() != Some(&'=') && !word.is_empty() => {
                    names.push(std::mem::take(&mut word));
                }
                c if c.is_alphanumeric() || c == '_' => word.push(c),
                c if c.is_whitespace() => {}
                _ => word.clear(),
            }
            if !(c.is_alphanumeric() || c == '_' || c.is_whitespace()) {
                word.clear();
            }
        }
        calls.push((id, names));
    }
    calls
}

/// The source of message `id` in an FTL file, up to the next message.
fn message_source<'a>(ftl: &'a str, id: &str) -> Option<&'a str> {
    let start = ftl
        .match_indices(&format!("{id} ="))
        .find(|(at, _)| *at == 0 || ftl.as_bytes()[at - 1] == b'\n')?
        .0;
    let body = &ftl[start + id.len() + 2..];
    let end = body
        .match_indices('\n')
        .find(|(at, _)| {
            body[at + 1..]
                .chars()
                .next()
                .is_some_and(|c| c.is_ascii_alphabetic() || c == '#')
        })
        .map_or(body.len(), |(at, _)| at);
    Some(&body[..end])
}

#[test]
fn every_sentence_the_sources_say_is_in_the_words_with_its_variables() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let mut files = Vec::new();
    for dir in ["shared/src", "bridge/src"] {
        sources(&root.join(dir), &mut files);
    }
    let mut problems = Vec::new();
    let mut count = 0;
    for file in &files {
        if file.ends_with("said/tests.rs") || file.ends_with("said.rs") {
            continue;
        }
        let code = std::fs::read_to_string(file).unwrap_or_default();
        for (id, names) in said_calls(&code) {
            count += 1;
            let Some(message) = message_source(ENGLISH, &id) else {
                problems.push(format!("{}: {id} is not in bridge.ftl", file.display()));
                continue;
            };
            for name in names {
                if !message.contains(&format!("${name}")) {
                    problems.push(format!("{}: {id} has no variable ${name}", file.display()));
                }
            }
        }
    }
    assert!(problems.is_empty(), "{}", problems.join("\n"));
    assert!(
        count >= 40,
        "only {count} sentences found: is the scan broken?"
    );
}

#[test]
fn the_scan_finds_ids_and_variables() {
    let code = r#"x(said!("bridge-a", name = f(a, b), count = [1, 2].len())); said!("bridge-b");
        said!("bridge-c", why = format!("{x} = {y}"))"#;
    assert_eq!(
        said_calls(code),
        [
            (
                "bridge-a".to_owned(),
                vec!["name".to_owned(), "count".to_owned()]
            ),
            ("bridge-b".to_owned(), vec![]),
            ("bridge-c".to_owned(), vec!["why".to_owned()]),
        ]
    );
    let ftl = "a = one { $x }\n    two { $y }\nb = three\n";
    assert_eq!(
        message_source(ftl, "a"),
        Some(" one { $x }\n    two { $y }")
    );
    assert_eq!(message_source(ftl, "b"), Some(" three\n"));
}

#[test]
fn english_is_said_from_the_file_with_its_values() {
    let said = said!("bridge-no-slot", number = 9_u16, count = 6_usize);
    assert_eq!(said.to_string(), "there is no slot 9: slots are 1 to 6");
    let inner = said!("bridge-nothing-to-undo");
    let outer = said!("bridge-cannot-go-back", id = 7_u64, why = inner);
    assert_eq!(
        outer.to_string(),
        "cannot go back to version 7: there is nothing to undo"
    );
    // An id the file lacks still reads in a log.
    assert!(
        Said::new("bridge-nonexistent")
            .to_string()
            .contains("bridge-nonexistent")
    );
}

#[test]
fn a_sentence_goes_over_the_wire_and_back() {
    let said = said!(
        "bridge-file-in-use",
        name = "pink.glb",
        doing = "deleted",
        uses = vec![said!("bridge-use-slot", number = 1_usize)]
    )
    .with("moved_cm", decimal(14.25_f32, 1));
    let json = serde_json::to_string(&said).unwrap_or_default();
    assert_eq!(serde_json::from_str::<Said>(&json).ok(), Some(said.clone()));
    let bytes = postcard::to_allocvec(&said).unwrap_or_default();
    assert_eq!(postcard::from_bytes::<Said>(&bytes).ok(), Some(said));
}

#[test]
fn a_sentence_nested_too_deep_is_refused_and_the_next_one_reads() {
    let mut said = said!("bridge-nothing-to-undo");
    for _ in 0..MAX_DEPTH {
        said = said!("bridge-cannot-go-back", id = 1_u64, why = said);
    }
    let bytes = postcard::to_allocvec(&said).unwrap_or_default();
    assert!(postcard::from_bytes::<Said>(&bytes).is_err());
    // The postcard form of one level: id, one variable, its name, the tag of a sentence.
    let mut deep = Vec::new();
    for _ in 0..100_000 {
        deep.extend([0, 1, 0, 3]);
    }
    assert!(postcard::from_bytes::<Said>(&deep).is_err());
    // The depth is left behind by an error: a sentence as deep as allowed still reads.
    let mut said = said!("bridge-nothing-to-undo");
    for _ in 1..MAX_DEPTH {
        said = said!("bridge-cannot-go-back", id = 1_u64, why = said);
    }
    let bytes = postcard::to_allocvec(&said).unwrap_or_default();
    assert_eq!(
        postcard::from_bytes::<Said>(&bytes).ok(),
        Some(said.clone())
    );
    let json = serde_json::to_string(&said).unwrap_or_default();
    assert_eq!(serde_json::from_str::<Said>(&json).ok(), Some(said));
}
