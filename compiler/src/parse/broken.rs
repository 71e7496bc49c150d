//! What a piece of text that failed to parse meant to declare.
//!
//! A statement the grammar skipped (its error is reported) may still show what it declares:
//! `sensor ball = ball.pos +;` declares `ball`, and `input d = distance` without its `;`
//! swallows the next line, `actuator a: real = 0.0;`, which declares `a`. [`declared`] finds every
//! declaring keyword at the chunk's own nesting level and the name after it, so later passes can
//! treat those names as declared with an unknown type and report nothing about their uses.
//!
//! Guarantees: linear in the chunk, never panics (the chunk need not be balanced); only keywords
//! of the block the chunk was skipped in are looked at, and only outside brackets, strings and
//! comments, so `sensor` inside a broken agent's braces is not taken for a layer of that agent.

use super::ast::{Broken, Ident};
use crate::span::{FileId, Span};

/// The keywords that declare something in each kind of block.
pub const ITEM: &[&str] = &["const", "enum", "struct", "fn", "component", "agent", "program"];
pub const AGENT: &[&str] = &["part", "layer"];
pub const LAYER: &[&str] = &["input", "mirror", "sensor", "actuator", "component", "behavior", "inhibit", "priority"];
pub const BEHAVIOR: &[&str] = &["activation", "let"];
pub const HARDWARE: &[&str] = &["in", "out"];
pub const PROGRAM: &[&str] = &["period", "root"];
pub const COMPONENT: &[&str] = &["fn"];

/// Every keyword of `keywords` at nesting depth 0 of `chunk` (which starts at byte `base` of
/// file `file`), with the identifier right after it when there is one.
pub fn declared(file: FileId, chunk: &str, base: usize, keywords: &[&'static str]) -> Vec<Broken> {
    let bytes = chunk.as_bytes();
    let mut out: Vec<Broken> = Vec::new();
    let mut depth = 0usize;
    // The keyword just seen, waiting for its name.
    let mut pending: Option<usize> = None;
    let mut i = 0;
    while i < bytes.len() {
        let b = bytes[i];
        let start = i;
        match b {
            b'/' if bytes.get(i + 1) == Some(&b'/') => {
                while i < bytes.len() && bytes[i] != b'\n' {
                    i += 1;
                }
                continue;
            }
            b'/' if bytes.get(i + 1) == Some(&b'*') => {
                i += 2;
                while i < bytes.len() && !(bytes[i] == b'*' && bytes.get(i + 1) == Some(&b'/')) {
                    i += 1;
                }
                i += 2;
                continue;
            }
            b if b.is_ascii_whitespace() => {
                i += 1;
                continue;
            }
            b if b.is_ascii_alphabetic() || b == b'_' => {
                while i < bytes.len() && (bytes[i].is_ascii_alphanumeric() || bytes[i] == b'_') {
                    i += 1;
                }
                if depth > 0 {
                    continue;
                }
                let word = &chunk[start..i];
                let span = Span::new(file, base + start, base + i);
                if let Some(k) = pending.take()
                    && !super::is_keyword(word)
                {
                    out[k].name = Some(Ident { name: word.to_string(), span });
                }
                if let Some(keyword) = keywords.iter().find(|k| **k == word) {
                    pending = Some(out.len());
                    out.push(Broken { keyword, name: None, span });
                }
                continue;
            }
            b'"' => {
                i += 1;
                while i < bytes.len() && bytes[i] != b'"' && bytes[i] != b'\n' {
                    i += 1;
                }
            }
            b'(' | b'[' | b'{' => depth += 1,
            b')' | b']' | b'}' => depth = depth.saturating_sub(1),
            _ => {}
        }
        pending = None;
        i += 1;
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn names(chunk: &str, keywords: &[&'static str]) -> Vec<(String, Option<String>)> {
        declared(FileId(0), chunk, 0, keywords)
            .into_iter()
            .map(|b| (b.keyword.to_string(), b.name.map(|n| n.name)))
            .collect()
    }

    fn some(k: &str, n: &str) -> (String, Option<String>) {
        (k.to_string(), Some(n.to_string()))
    }

    #[test]
    fn a_missing_semicolon_swallows_the_next_declaration_and_both_are_found() {
        let chunk = "input distance = distance\n        actuator a: real = 0.0 -> goal;";
        assert_eq!(names(chunk, LAYER), [some("input", "distance"), some("actuator", "a")]);
    }

    #[test]
    fn only_the_chunks_own_level_counts() {
        let chunk = "agent A(x: ) { layer l period 12 ms { sensor s = 1; } } // agent B\n/* const C */";
        assert_eq!(names(chunk, ITEM), [some("agent", "A")]);
        assert_eq!(names("layer main period 12 {\n part p: P; }", AGENT), [some("layer", "main")]);
    }

    #[test]
    fn a_keyword_without_a_name_is_kept_nameless() {
        assert_eq!(names("activation = 1 +;", BEHAVIOR), [("activation".to_string(), None)]);
        assert_eq!(names("sensor = 3;", LAYER), [("sensor".to_string(), None)]);
        assert_eq!(names("sensor if = 3;", LAYER), [("sensor".to_string(), None)], "a keyword is no name");
        assert_eq!(names("in \"x\" real;", HARDWARE), [("in".to_string(), None)]);
    }

    #[test]
    fn spans_are_in_the_file() {
        let found = declared(FileId(3), "  let x = ;", 100, BEHAVIOR);
        let name = found[0].name.as_ref().unwrap();
        assert_eq!((name.span.file, name.span.start, name.span.end), (FileId(3), 106, 107));
    }

    #[test]
    fn unbalanced_and_odd_text_does_not_panic() {
        for chunk in ["}}} sensor x", "\"unterminated", "/* open", "é sensor é", "sensor"] {
            let _ = names(chunk, LAYER);
        }
        assert_eq!(names("}}} sensor x", LAYER), [some("sensor", "x")]);
    }
}
