//! `nbhc explain CODE`: the full explanation of a diagnostic code, from docs/language.md.
//!
//! The text is the code's entry in section 15.3 of docs/language.md, embedded when the compiler
//! is built, so the reference and the tool cannot disagree. An entry runs from its
//! `#### CODE title` heading to the next heading of any level (headings inside code fences do not
//! count). It is printed as written, for a terminal: the heading becomes `CODE: title`, the
//! `<!-- ... -->` lines (the annotations that `compiler/tests/language_doc.rs` checks the
//! examples by) are left out, links inside the document show their text only, and the
//! ```` ```nbh ```` fences stay. `compiler/tests/language_doc.rs` checks that every code of
//! [`Code::ALL`] has an entry with prose, an example that gives that code (except E0901, which no
//! program gives), and a fix.

use crate::diagnostics::Code;

/// The language reference, as the compiler was built with it.
const LANGUAGE_MD: &str = include_str!("../../docs/language.md");

/// The explanation of `code` as `nbhc explain` prints it (ending in a newline); `None` only if
/// docs/language.md has no entry for it, which the tests rule out.
pub fn explanation(code: Code) -> Option<String> {
    entry(LANGUAGE_MD, code.as_str())
}

/// The code a user typed: `E0401`, `e0401`, or the number alone, `0401`, as rustc accepts it
/// (numbers are unique across errors and warnings). Surrounding white space is ignored.
pub fn parse_code(text: &str) -> Option<Code> {
    let text = text.trim();
    let digits_only = text.len() == 4 && text.bytes().all(|b| b.is_ascii_digit());
    Code::ALL.iter().copied().find(|c| {
        let written = c.as_str();
        written.eq_ignore_ascii_case(text) || (digits_only && written[1..] == *text)
    })
}

/// The codes that docs/language.md has an entry for, as their headings write them, in order.
/// The tests compare them with [`Code::ALL`], so an entry of a deleted code cannot linger.
pub fn documented() -> Vec<&'static str> {
    headings(LANGUAGE_MD).filter_map(|(_, text)| entry_code(text).map(|(code, _)| code)).collect()
}

/// `(line index, heading text without the `#`s)` of every markdown heading outside code fences.
fn headings(doc: &str) -> impl Iterator<Item = (usize, &str)> {
    let mut in_fence = false;
    doc.lines().enumerate().filter_map(move |(i, line)| {
        if line.trim_start().starts_with("```") {
            in_fence = !in_fence;
            return None;
        }
        let text = line.trim_start_matches('#');
        let level = line.len() - text.len();
        let is_heading = !in_fence && (1..=6).contains(&level) && text.starts_with(' ');
        is_heading.then(|| (i, text.trim()))
    })
}

/// `("E0401", "inhibition cycle")` for the heading text of a code's entry: a letter, four digits,
/// then the title.
fn entry_code(heading: &str) -> Option<(&str, &str)> {
    let (code, title) = heading.split_once(' ').unwrap_or((heading, ""));
    let mut chars = code.chars();
    let letter = chars.next().is_some_and(|c| c.is_ascii_uppercase());
    let digits = chars.as_str();
    (letter && digits.len() == 4 && digits.bytes().all(|b| b.is_ascii_digit())).then(|| (code, title.trim()))
}

/// The entry of `code` in `doc`, rendered for a terminal.
fn entry(doc: &str, code: &str) -> Option<String> {
    let mut found = headings(doc).skip_while(|(_, text)| entry_code(text).is_none_or(|(c, _)| c != code));
    let (start, heading) = found.next()?;
    let (_, title) = entry_code(heading)?;
    let lines: Vec<&str> = doc.lines().collect();
    let end = found.next().map_or(lines.len(), |(i, _)| i);
    let mut out = format!("{code}: {title}\n");
    let mut in_fence = false;
    let mut in_comment = false;
    for line in &lines[start + 1..end] {
        let trimmed = line.trim();
        if in_comment || (!in_fence && trimmed.starts_with("<!--")) {
            in_comment = !trimmed.ends_with("-->");
            continue;
        }
        if trimmed.starts_with("```") {
            in_fence = !in_fence;
        }
        // One blank line between paragraphs, also where a comment line was left out.
        if trimmed.is_empty() && out.ends_with("\n\n") {
            continue;
        }
        if in_fence || trimmed.starts_with("```") {
            out.push_str(line);
        } else {
            push_without_links(&mut out, line);
        }
        out.push('\n');
    }
    while out.ends_with("\n\n") {
        out.pop();
    }
    Some(out)
}

/// Appends `line` with every link inside the document, `[text](#anchor)`, replaced by its text:
/// a terminal cannot follow the anchor. Other links stay as written.
fn push_without_links(out: &mut String, line: &str) {
    let mut rest = line;
    while let Some(open) = rest.find('[') {
        let after = &rest[open + 1..];
        let link = after.find("](#").and_then(|close| {
            let target = &after[close + 2..];
            let end = target.find(')')?;
            (!after[..close].contains(['[', ']'])).then_some((close, close + 2 + end + 1))
        });
        match link {
            Some((close, end)) => {
                out.push_str(&rest[..open]);
                out.push_str(&after[..close]);
                rest = &after[end..];
            }
            None => {
                out.push_str(&rest[..open + 1]);
                rest = after;
            }
        }
    }
    out.push_str(rest);
}

#[cfg(test)]
mod tests {
    use super::*;

    const DOC: &str = "\
## 15. Diagnostics

#### E0001 first thing

Prose with a [link](#9-sensors) and [another](semantics.md).

<!-- expect: E0001 -->
```nbh
# not a heading inside a fence
agent A { }
```


To fix it, do this.

<!-- expect: clean -->
```nbh
agent B { }
```

#### W0002 second thing

Last.
<!--
a comment over
two lines
-->
## 16. Next section
";

    #[test]
    fn an_entry_runs_from_its_heading_to_the_next_without_comments() {
        let first = entry(DOC, "E0001").unwrap();
        assert_eq!(
            first,
            "E0001: first thing\n\nProse with a link and [another](semantics.md).\n\n```nbh\n# not a heading \
             inside a fence\nagent A { }\n```\n\nTo fix it, do this.\n\n```nbh\nagent B { }\n```\n"
        );
        assert_eq!(entry(DOC, "W0002").unwrap(), "W0002: second thing\n\nLast.\n");
        assert_eq!(entry(DOC, "E0003"), None);
        assert_eq!(entry(DOC, "15."), None, "section headings are not entries");
    }

    #[test]
    fn headings_in_fences_do_not_count() {
        let texts: Vec<&str> = headings(DOC).map(|(_, t)| t).collect();
        assert_eq!(texts, ["15. Diagnostics", "E0001 first thing", "W0002 second thing", "16. Next section"]);
    }

    #[test]
    fn codes_are_typed_in_any_case_or_as_a_number() {
        for typed in ["E0401", "e0401", "0401", " E0401\n"] {
            assert_eq!(parse_code(typed), Some(Code::InhibitionCycle), "{typed:?}");
        }
        assert_eq!(parse_code("w0501"), Some(Code::ActuatorNeverWritten));
        assert_eq!(parse_code("0501"), Some(Code::ActuatorNeverWritten));
        for typed in ["", "E9999", "9999", "E04011", "401", "X0401", "E0401 E0402", "W0401"] {
            assert_eq!(parse_code(typed), None, "{typed:?}");
        }
    }

    #[test]
    fn every_code_has_an_explanation_with_its_title_and_an_example() {
        for &code in Code::ALL {
            let text = explanation(code).unwrap_or_else(|| panic!("no entry for {}", code.as_str()));
            assert!(text.starts_with(&format!("{}: {}\n\n", code.as_str(), code.title())), "{text}");
            // No program gives an internal compiler error, so it has no example.
            let example_expected = code != Code::InternalError;
            assert_eq!(text.contains("```nbh\n"), example_expected, "{}: example", code.as_str());
            assert!(text.contains("To fix it"), "{}: no fix", code.as_str());
            assert!(!text.contains("<!--"), "{}: annotation left in", code.as_str());
            assert!(!text.contains("](#"), "{}: link left in", code.as_str());
            assert!(!text.contains("\n\n\n"), "{}: double blank line", code.as_str());
        }
    }

    #[test]
    fn the_documented_codes_are_exactly_the_codes() {
        let all: Vec<&str> = Code::ALL.iter().map(|c| c.as_str()).collect();
        assert_eq!(documented(), all, "one entry per code, in the order of the code table");
    }
}
