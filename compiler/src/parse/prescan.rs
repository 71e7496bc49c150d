//! A lexical pre-pass over a file before pest sees it.
//!
//! Guarantees to the parser: delimiters `()[]{}` are balanced and properly nested, strings and
//! block comments are closed, nesting is at most [`MAX_DEPTH`] deep and runs of prefix
//! operators are short. So the recovering grammar always finds block ends, and no input can
//! exhaust the stack of the parser or of the recursive passes after it.

use crate::diagnostics::{Code, Diagnostic};
use crate::span::{FileId, Span};

/// Deepest nesting of brackets accepted (hand-written programs stay far below).
pub const MAX_DEPTH: usize = 32;
/// Longest run of prefix operators (`- - !x`) accepted.
pub const MAX_PREFIX_RUN: usize = 16;

/// Checks `text`; `item_ends` receives the offsets just after each `;` or `}` at nesting depth 0
/// (where a top-level item can end), so the parser can split a large file between threads.
pub fn prescan(file: FileId, text: &str, item_ends: &mut Vec<usize>) -> Vec<Diagnostic> {
    let bytes = text.as_bytes();
    let mut errors = Vec::new();
    let mut stack: Vec<(u8, usize)> = Vec::new();
    let mut too_deep_reported = false;
    let mut prefix_run = 0usize;
    let mut prefix_start = 0usize;
    let mut i = 0;
    while i < bytes.len() {
        let b = bytes[i];
        match b {
            b'/' if bytes.get(i + 1) == Some(&b'/') => {
                while i < bytes.len() && bytes[i] != b'\n' {
                    i += 1;
                }
                continue;
            }
            b'/' if bytes.get(i + 1) == Some(&b'*') => match find(bytes, i + 2, b"*/") {
                Some(end) => {
                    i = end + 2;
                    continue;
                }
                None => {
                    errors.push(
                        Diagnostic::error(
                            Code::UnclosedDelimiter,
                            "unterminated block comment",
                            Span::new(file, i, i + 2),
                            "this comment is never closed",
                        )
                        .with_help("close it with `*/`"),
                    );
                    return errors;
                }
            },
            b'"' => {
                let mut j = i + 1;
                while j < bytes.len() && bytes[j] != b'"' && bytes[j] != b'\n' {
                    j += 1;
                }
                if j >= bytes.len() || bytes[j] != b'"' {
                    errors.push(
                        Diagnostic::error(
                            Code::UnclosedDelimiter,
                            "unterminated string",
                            Span::new(file, i, i + 1),
                            "this string is never closed",
                        )
                        .with_help("strings end with `\"` on the same line"),
                    );
                    return errors;
                }
                i = j + 1;
                prefix_run = 0;
                continue;
            }
            b'(' | b'[' | b'{' => {
                stack.push((b, i));
                if stack.len() > MAX_DEPTH && !too_deep_reported {
                    too_deep_reported = true;
                    errors.push(
                        Diagnostic::error(
                            Code::TooDeep,
                            format!("brackets nested more than {MAX_DEPTH} deep"),
                            Span::new(file, i, i + 1),
                            "too deep here",
                        )
                        .with_help("split the expression with `let` or into several sensors"),
                    );
                }
            }
            b')' | b']' | b'}' => {
                let open = match b {
                    b')' => b'(',
                    b']' => b'[',
                    _ => b'{',
                };
                match stack.pop() {
                    Some((o, _)) if o == open => {
                        if stack.is_empty() && b == b'}' {
                            item_ends.push(i + 1);
                        }
                    }
                    Some((o, at)) => {
                        errors.push(
                            Diagnostic::error(
                                Code::UnclosedDelimiter,
                                format!("mismatched closing delimiter `{}`", b as char),
                                Span::new(file, i, i + 1),
                                format!("`{}` expected here", closing(o) as char),
                            )
                            .with_label(Span::new(file, at, at + 1), "to close this")
                            .with_help("every `(`, `[` and `{` needs its own closing delimiter"),
                        );
                        return errors;
                    }
                    None => {
                        errors.push(
                            Diagnostic::error(
                                Code::UnclosedDelimiter,
                                format!("unexpected closing delimiter `{}`", b as char),
                                Span::new(file, i, i + 1),
                                "nothing to close here",
                            )
                            .with_help("remove it, or add the opening delimiter it belongs to"),
                        );
                        return errors;
                    }
                }
            }
            b';' if stack.is_empty() => item_ends.push(i + 1),
            _ => {}
        }
        if b == b'-' || b == b'!' {
            if bytes.get(i + 1) != Some(&b'=') && !(b == b'-' && bytes.get(i + 1) == Some(&b'>')) {
                if prefix_run == 0 {
                    prefix_start = i;
                }
                prefix_run += 1;
                if prefix_run == MAX_PREFIX_RUN + 1 {
                    errors.push(
                        Diagnostic::error(
                            Code::TooDeep,
                            format!("more than {MAX_PREFIX_RUN} operators in a row"),
                            Span::new(file, prefix_start, i + 1),
                            "too many operators",
                        )
                        .with_help("remove the repeated signs"),
                    );
                }
            }
        } else if !b.is_ascii_whitespace() {
            prefix_run = 0;
        }
        i += 1;
    }
    if let Some(&(open, at)) = stack.last() {
        errors.push(
            Diagnostic::error(
                Code::UnclosedDelimiter,
                format!("unclosed delimiter `{}`", open as char),
                Span::new(file, at, at + 1),
                "this is never closed",
            )
            .with_help(format!("add the matching `{}`", closing(open) as char)),
        );
    }
    errors
}

fn closing(open: u8) -> u8 {
    match open {
        b'(' => b')',
        b'[' => b']',
        _ => b'}',
    }
}

fn find(bytes: &[u8], from: usize, needle: &[u8]) -> Option<usize> {
    bytes.get(from..)?.windows(needle.len()).position(|w| w == needle).map(|p| p + from)
}
