//! Parsing: source text of one file → [`ast::File`] plus syntax diagnostics.
//!
//! Guarantees: never panics, whatever the bytes; reports every syntax error it can find in one
//! run (each broken statement once, at its exact position with the tokens that were expected);
//! the returned AST holds everything that did parse, so later passes can still check it.
//! Expressions are at most [`expr::MAX_EXPR_DEPTH`] deep, so later recursive passes are bounded.

pub mod ast;
mod broken;
mod expr;
mod items;
mod prescan;

use std::cell::RefCell;
use std::ops::Range;
use std::sync::{Mutex, PoisonError};

use pest::Parser as _;
use pest::error::InputLocation;
use pest::iterators::Pair;
use pest_derive::Parser;

use crate::diagnostics::{Code, Diagnostic};
use crate::span::{FileId, Span};

#[derive(Parser)]
#[grammar = "parse/nbh.pest"]
struct NbhParser;

/// Files larger than this are split at top-level items and parsed on several threads.
const PARALLEL_BYTES: usize = 256 << 10;

/// pest's "error detail" (the expected tokens of an error) is a process-wide flag that costs 2.5x
/// parse time. It is on only while broken chunks are parsed again, and this lock keeps two
/// compilations in one process from seeing each other's setting.
static DETAIL_LOCK: Mutex<()> = Mutex::new(());

/// Parses one file. Syntax errors go to the returned diagnostics; the AST holds what parsed.
pub fn parse_file(file: FileId, text: &str) -> (ast::File, Vec<Diagnostic>) {
    let mut item_ends = Vec::new();
    let pre = prescan::prescan(file, text, &mut item_ends);
    if !pre.is_empty() {
        // Nothing of the file is parsed, but the items it declares are still known by name.
        let broken = broken::declared(file, text, 0, broken::ITEM);
        return (ast::File { items: Vec::new(), broken }, pre);
    }
    let _guard = DETAIL_LOCK.lock().unwrap_or_else(PoisonError::into_inner);
    pest::set_error_detail(false);
    let groups = split(text.len(), &item_ends);
    let parsed: Vec<Parsed> = if groups.len() == 1 {
        vec![parse_group(file, text, 0..text.len())]
    } else {
        std::thread::scope(|scope| {
            let handles: Vec<_> = groups.iter().map(|g| scope.spawn(|| parse_group(file, text, g.clone()))).collect();
            // A panicking worker is a bug; re-raise it on this thread.
            handles.into_iter().map(|h| h.join().unwrap_or_else(|p| std::panic::resume_unwind(p))).collect()
        })
    };
    let cx = Cx::new(file, text, 0);
    let mut items = Vec::new();
    let mut broken = Vec::new();
    let mut pending = Vec::new();
    for p in parsed {
        items.extend(p.file.items);
        broken.extend(p.file.broken);
        cx.diags.borrow_mut().extend(p.diags);
        pending.extend(p.pending);
    }
    if !pending.is_empty() {
        pest::set_error_detail(true);
        for p in pending {
            cx.reparse(p);
        }
        pest::set_error_detail(false);
    }
    (ast::File { items, broken }, cx.diags.into_inner())
}

/// Contiguous byte ranges of whole top-level items, one per thread.
fn split(len: usize, item_ends: &[usize]) -> Vec<Range<usize>> {
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get()).min(4);
    if len < PARALLEL_BYTES || threads < 2 {
        return std::iter::once(0..len).collect();
    }
    let mut groups = Vec::new();
    let mut start = 0;
    for k in 1..threads {
        let target = len * k / threads;
        // The first item end at or after the target (item_ends is sorted).
        let at = item_ends.partition_point(|&e| e < target);
        if let Some(&end) = item_ends.get(at)
            && end > start
        {
            groups.push(start..end);
            start = end;
        }
    }
    groups.push(start..len);
    groups
}

struct Parsed {
    file: ast::File,
    diags: Vec<Diagnostic>,
    pending: Vec<Pending>,
}

/// A chunk the recovering grammar skipped, to be parsed again with error detail.
struct Pending {
    range: Range<usize>,
    strict: Rule,
}

fn parse_group(file: FileId, text: &str, range: Range<usize>) -> Parsed {
    let cx = Cx::new(file, text, range.start);
    let piece = &text[range];
    let ast = match NbhParser::parse(Rule::file, piece) {
        Ok(mut pairs) => match pairs.next() {
            Some(file_pair) => cx.file(file_pair),
            None => ast::File::default(),
        },
        Err(error) => {
            // The recovering grammar accepts any balanced input, so this means the parser gave up
            // (its stack or call budget ran out); report that instead of failing silently.
            cx.pest_error(&error, cx.base);
            ast::File::default()
        }
    };
    Parsed { file: ast, diags: cx.diags.into_inner(), pending: cx.pending.into_inner() }
}

/// Parsing context: the file, its text, where the piece being parsed starts, and what was found.
pub(crate) struct Cx<'t> {
    file: FileId,
    text: &'t str,
    /// Offset of the parsed piece in `text`: pest's positions are relative to the piece.
    base: usize,
    diags: RefCell<Vec<Diagnostic>>,
    pending: RefCell<Vec<Pending>>,
}

impl<'t> Cx<'t> {
    fn new(file: FileId, text: &'t str, base: usize) -> Self {
        Self { file, text, base, diags: RefCell::new(Vec::new()), pending: RefCell::new(Vec::new()) }
    }

    fn span(&self, pair: &Pair<'_, Rule>) -> Span {
        let s = pair.as_span();
        Span::new(self.file, self.base + s.start(), self.base + s.end())
    }

    fn report(&self, diagnostic: Diagnostic) {
        self.diags.borrow_mut().push(diagnostic);
    }

    fn ident(&self, pair: Pair<'_, Rule>) -> ast::Ident {
        ast::Ident { name: pair.as_str().to_string(), span: self.span(&pair) }
    }

    /// A chunk the recovering grammar skipped: it is parsed again, after the whole file, with
    /// the rule it should have matched, to learn exactly where it breaks and what was expected.
    /// Returns what the chunk declares in its block (nothing, if it belongs in another block).
    fn recovered(&self, pair: Pair<'_, Rule>, strict: Rule) -> Vec<ast::Broken> {
        let span = self.span(&pair);
        let chunk = pair.as_str();
        let first = chunk.split(|c: char| !(c.is_ascii_alphanumeric() || c == '_')).next().unwrap_or("");
        // `test "name" { ... }` inside another item (`test` is no keyword: only the string says so).
        let misplaced_test = first == "test"
            && strict != Rule::item_strict
            && chunk.get(4..).unwrap_or("").trim_start().starts_with('"');
        if belongs_elsewhere(first, strict) || misplaced_test {
            self.misplaced(span, chunk);
            return Vec::new();
        }
        self.pending.borrow_mut().push(Pending { range: span.range(), strict });
        let keywords = match strict {
            Rule::item_strict => broken::ITEM,
            Rule::agent_member_strict => broken::AGENT,
            Rule::layer_decl_strict => broken::LAYER,
            Rule::behavior_stmt_strict => broken::BEHAVIOR,
            Rule::hardware_port_strict => broken::HARDWARE,
            Rule::program_member_strict => broken::PROGRAM,
            Rule::component_method_strict => broken::COMPONENT,
            _ => &[],
        };
        broken::declared(self.file, chunk, span.start as usize, keywords)
    }

    fn reparse(&self, p: Pending) {
        let chunk = self.text.get(p.range.clone()).unwrap_or("");
        match NbhParser::parse(p.strict, chunk) {
            Err(error) => {
                // The shape of a test's step is new to most readers: show it when nothing more
                // precise applies.
                let fallback = (p.strict == Rule::test_member_strict).then_some(
                    "a step of a test is `at TIME: expect CONDITION;` or `at TIME: port.field = VALUE;` \
                     (also `after TIME:` and `during FROM .. TO:`), actions separated by `,`",
                );
                self.pest_error_with(&error, p.range.start, fallback)
            }
            // The chunk parses on its own but not in this position.
            Ok(_) => self.misplaced(Span::new(self.file, p.range.start, p.range.end), chunk),
        }
    }

    fn misplaced(&self, span: Span, chunk: &str) {
        let first = chunk.split_whitespace().next().unwrap_or("");
        let (what, help) = match first {
            "input" | "mirror" | "sensor" | "actuator" | "behavior" | "inhibit" | "priority" | "component" => (
                format!("`{first}` declarations belong in a layer"),
                "move it into a `layer NAME period N ms { ... }` block of an agent",
            ),
            "part" | "layer" => {
                (format!("`{first}` belongs in an agent"), "move it into an `agent NAME { ... }` block")
            }
            "test" => {
                ("`test` blocks are items".to_string(), "move it to the top level of a file, outside every other item")
            }
            "activation" | "let" => {
                (format!("`{first}` belongs in a behavior"), "move it into a `behavior NAME { ... }` block")
            }
            _ => ("this is not valid here".to_string(), "see docs/language.md for what each block may contain"),
        };
        self.report(Diagnostic::error(Code::SyntaxError, what, span, "not allowed here").with_help(help));
    }

    fn pest_error(&self, error: &pest::error::Error<Rule>, offset: usize) {
        self.pest_error_with(error, offset, None)
    }

    /// A syntax error; `fallback` is the help when no more precise one applies.
    fn pest_error_with(&self, error: &pest::error::Error<Rule>, offset: usize, fallback: Option<&str>) {
        let located = match error.location {
            InputLocation::Pos(p) => p,
            InputLocation::Span((s, _)) => s,
        };
        // Token-level attempts reach further than rule-level ones (`gait = 3` fails at `=`, not
        // at `gait`), except inside a keyword look-ahead, which stops on white space.
        let pos = match error.parse_attempts() {
            Some(attempts) if attempts.max_position > located => {
                let text = self.text.get(offset..).unwrap_or("");
                let at = text.get(attempts.max_position..).and_then(|t| t.chars().next());
                if at.is_some_and(|c| !c.is_whitespace()) { attempts.max_position } else { located }
            }
            _ => located,
        };
        let at = offset + pos;
        let found = found_token(self.text, at);
        let end = (at + found.1).max(at + 1).min(self.text.len().max(at));
        let expected = expected_list(error);
        let message = match (&expected, found.0.as_str()) {
            (Some(list), found) => format!("expected {list}, found {found}"),
            (None, found) => format!("unexpected {found}"),
        };
        let mut d = Diagnostic::error(Code::SyntaxError, message, Span::new(self.file, at, end), "unexpected here");
        if let Some(help) = syntax_help(self.text, at, &expected).or(fallback.map(str::to_string)) {
            d = d.with_help(help);
        }
        self.report(d);
    }
}

/// Whether a chunk starting with keyword `first` is a construct of another block than the one
/// whose `strict` rule failed (then "belongs in a layer" says more than "expected ...").
fn belongs_elsewhere(first: &str, strict: Rule) -> bool {
    const ITEM: &[&str] = &["use", "const", "enum", "struct", "extern", "hardware", "agent", "program"];
    const AGENT: &[&str] = &["part", "layer"];
    const LAYER: &[&str] = &["input", "mirror", "sensor", "actuator", "component", "behavior", "inhibit", "priority"];
    const BEHAVIOR: &[&str] = &["activation", "let"];
    let here: &[&str] = match strict {
        Rule::item_strict => ITEM,
        Rule::agent_member_strict => AGENT,
        Rule::layer_decl_strict => LAYER,
        Rule::behavior_stmt_strict => BEHAVIOR,
        _ => return false,
    };
    let elsewhere = [ITEM, AGENT, LAYER, BEHAVIOR].iter().any(|set| set.contains(&first));
    elsewhere && !here.contains(&first)
}

/// The token at `at` as shown in a message, and its length in bytes.
fn found_token(text: &str, at: usize) -> (String, usize) {
    let rest = text.get(at..).unwrap_or("");
    let Some(c) = rest.chars().next() else {
        return ("end of file".to_string(), 0);
    };
    let len = if c.is_ascii_alphanumeric() || c == '_' {
        rest.find(|c: char| !(c.is_ascii_alphanumeric() || c == '_' || c == '.')).unwrap_or(rest.len())
    } else {
        ["<-", "->", "::", "==", "!=", "<=", ">=", "&&", "||"]
            .iter()
            .find(|op| rest.starts_with(**op))
            .map_or(c.len_utf8(), |op| op.len())
    };
    (format!("`{}`", &rest[..len]), len)
}

/// "`;`, `+` or an expression": the tokens and rules pest tried at the error position.
fn expected_list(error: &pest::error::Error<Rule>) -> Option<String> {
    let mut items: Vec<String> = Vec::new();
    let mut operator_expected = false;
    if let Some(attempts) = error.parse_attempts() {
        let tokens: Vec<String> = attempts.expected_tokens().iter().map(ToString::to_string).collect();
        // The `infix_start` guard of the grammar is the only place with the range `<..>`: where
        // it was tried, an operator could have come next.
        operator_expected = tokens.iter().any(|t| t == "<..>");
        let guard = ["-", "!", "|"];
        for token in tokens {
            // Ranges, built-in rules, the comment start `/` and white space say nothing to a user.
            let noise = ["BUILTIN_RULE", "/", "_", "\u{feff}"];
            let is_guard = operator_expected && guard.contains(&token.as_str());
            if !token.contains("..") && !noise.contains(&token.as_str()) && !token.trim().is_empty() && !is_guard {
                items.push(format!("`{token}`"));
            }
        }
        for stack in attempts.call_stacks() {
            if let Some(name) = stack.deepest.get_rule().copied().and_then(rule_name) {
                items.push(name.to_string());
            }
        }
    }
    if let pest::error::ErrorVariant::ParsingError { positives, .. } = &error.variant {
        items.extend(positives.iter().filter_map(|r| rule_name(*r)).map(str::to_string));
    }
    if items.iter().any(|i| i == "`(`" || i == "`[`") && items.iter().any(|i| i == "`if`") {
        items.push("an expression".to_string());
    }
    if items.iter().any(|i| i == "an expression") {
        // An expression can start with these; listing them separately is noise.
        let starts = ["an identifier", "`-`", "`!`", "`(`", "`[`", "`{`", "`if`", "`true`", "`false`"];
        items.retain(|i| !starts.contains(&i.as_str()));
    }
    // Operators clutter the list: fold them into one entry.
    let operators =
        ["`||`", "`&&`", "`==`", "`!=`", "`<`", "`<=`", "`>`", "`>=`", "`+`", "`-`", "`*`", "`/`", "`%`", "`.`"];
    let had_operator = operator_expected || items.iter().any(|i| operators.contains(&i.as_str()));
    items.retain(|i| !operators.contains(&i.as_str()));
    if had_operator {
        items.push("an operator".to_string());
    }
    if items.iter().any(|i| i == "an argument `name = value`") {
        // An argument starts with its name (or `mirror`): the argument says it.
        items.retain(|i| i != "an identifier" && i != "`mirror`");
    }
    if items.iter().any(|i| i == "a type") {
        let builtins = ["`bool`", "`int`", "`real`", "`vec2`", "`vec3`", "`pose2`", "an identifier"];
        items.retain(|i| !builtins.contains(&i.as_str()));
    }
    items.sort_by_key(|i| (!i.starts_with('`'), i.clone()));
    items.dedup();
    match items.len() {
        0 => None,
        1 => Some(items.remove(0)),
        n => {
            let last = items.remove(n - 1);
            Some(format!("{} or {last}", items.join(", ")))
        }
    }
}

/// Human names of the grammar rules that can appear in "expected ..." lists.
fn rule_name(rule: Rule) -> Option<&'static str> {
    Some(match rule {
        Rule::ident => "an identifier",
        Rule::paren
        | Rule::vector
        | Rule::named
        | Rule::if_expr
        | Rule::block
        | Rule::real
        | Rule::int
        | Rule::boolean => "an expression",
        Rule::type_ref | Rule::builtin_type => "a type",
        Rule::string => "a string",
        Rule::duration => "a duration (`12 ms`)",
        Rule::tau_clause => "`tau`",
        Rule::init_clause => "`init`",
        Rule::output_clause => "`->`",
        Rule::hold_flag => "`hold`",
        Rule::type_annot => "`:`",
        Rule::agent_args | Rule::call_args => "`(`",
        Rule::named_arg => "an argument `name = value`",
        Rule::port_direction => "`in` or `out`",
        Rule::follows => "`follows`",
        Rule::keyword => return None,
        _ => return None,
    })
}

fn syntax_help(text: &str, at: usize, expected: &Option<String>) -> Option<String> {
    let rest = text.get(at..).unwrap_or("");
    let word: String = rest.chars().take_while(|c| c.is_ascii_alphanumeric() || *c == '_').collect();
    if expected.as_deref().is_some_and(|e| e.contains("an identifier")) && is_keyword(&word) {
        return Some(format!("`{word}` is a keyword and cannot be used as a name"));
    }
    if expected.as_deref().is_some_and(|e| e.contains("an expression")) && rest.starts_with(';') {
        return Some("a value is missing before `;`".to_string());
    }
    if expected.as_deref().is_some_and(|e| e.contains("`;`")) {
        return Some("declarations and statements end with `;`".to_string());
    }
    if rest.starts_with('=') && expected.as_deref().is_some_and(|e| e.contains("`<-`")) {
        return Some("targets are written `actuator <- value;`".to_string());
    }
    None
}

pub(crate) fn is_keyword(word: &str) -> bool {
    matches!(
        word,
        "activation"
            | "actuator"
            | "agent"
            | "behavior"
            | "by"
            | "component"
            | "const"
            | "else"
            | "enum"
            | "extern"
            | "false"
            | "fn"
            | "follows"
            | "hardware"
            | "if"
            | "inhibit"
            | "init"
            | "input"
            | "layer"
            | "let"
            | "mirror"
            | "part"
            | "period"
            | "priority"
            | "program"
            | "root"
            | "sensor"
            | "struct"
            | "tau"
            | "true"
            | "use"
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn errors(src: &str) -> Vec<String> {
        parse_file(FileId(0), src).1.into_iter().map(|d| d.message).collect()
    }

    #[test]
    fn reports_every_broken_statement() {
        let src = "agent A { layer l period 12 ms {\n sensor x = 1 +;\n sensor y = ;\n sensor z = 3;\n } }";
        let errs = errors(src);
        assert_eq!(errs.len(), 2, "{errs:?}");
        assert!(errs[0].starts_with("expected"), "{errs:?}");
    }

    #[test]
    fn unbalanced_input_is_reported_once() {
        assert_eq!(errors("agent A { layer l period 12 ms {").len(), 1);
        assert_eq!(errors("agent A ) ").len(), 1);
    }
}
