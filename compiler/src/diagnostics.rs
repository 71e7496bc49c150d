//! The one diagnostic type of the compiler, its stable error codes, and its renderers.
//!
//! Every pass reports problems as [`Diagnostic`]s into a [`Diagnostics`] sink and keeps going.
//! Codes are stable: E01xx syntax, E02xx names, E03xx types, E04xx structure, W05xx warnings,
//! E06xx tests.
//! E09xx failures of the compiler itself. Each code has one meaning and one [`Severity`], both
//! in the code table below: a diagnostic's severity is its code's.
//! This module is the only place that talks to codespan-reporting; it renders for terminals
//! (coloured or plain) and as JSON lines for editors and CI.

use codespan_reporting::diagnostic as cs;
use codespan_reporting::files::{self, Files};
use codespan_reporting::term::{self, termcolor};
use serde::Serialize;

use crate::span::{FileId, SourceMap, Span};

macro_rules! codes {
    ($($name:ident = $code:literal, $severity:ident, $title:literal;)*) => {
        /// A stable diagnostic code. The numbers never change meaning; docs/language.md lists them
        /// with an example each.
        #[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
        pub enum Code { $($name,)* }

        impl Code {
            pub const ALL: &'static [Code] = &[$(Code::$name,)*];

            /// The code as printed: `E0401`.
            pub fn as_str(self) -> &'static str {
                match self { $(Code::$name => $code,)* }
            }

            /// A one-line title of what the code means.
            pub fn title(self) -> &'static str {
                match self { $(Code::$name => $title,)* }
            }

            /// How bad it is: every diagnostic of this code has this severity.
            pub fn severity(self) -> Severity {
                match self { $(Code::$name => Severity::$severity,)* }
            }
        }
    };
}

codes! {
    // E01xx: syntax
    SyntaxError = "E0101", Error, "syntax error";
    UnclosedDelimiter = "E0102", Error, "unclosed or mismatched delimiter";
    TooDeep = "E0103", Error, "nesting too deep";
    BadLiteral = "E0104", Error, "invalid literal";
    BadDuration = "E0105", Error, "invalid duration";
    UseNotFound = "E0106", Error, "file named by `use` cannot be read";
    // E02xx: names
    UnknownName = "E0201", Error, "unknown name";
    DuplicateName = "E0202", Error, "duplicate definition";
    UnknownType = "E0203", Error, "unknown type";
    UnknownAgent = "E0204", Error, "unknown agent";
    UnknownField = "E0205", Error, "unknown field";
    UnknownFunction = "E0206", Error, "unknown function";
    UnknownVariant = "E0207", Error, "unknown enum variant";
    UnknownLowerSensor = "E0208", Error, "unknown child, layer or sensor below";
    BadArguments = "E0209", Error, "missing or unknown argument";
    RecursiveAgent = "E0210", Error, "agent contains itself";
    UnknownPort = "E0211", Error, "unknown hardware port";
    UnknownActuator = "E0212", Error, "unknown actuator";
    UnknownBehavior = "E0213", Error, "unknown behavior";
    NotAnArray = "E0214", Error, "not an array, or an array used as a value";
    // E03xx: types
    TypeMismatch = "E0301", Error, "mismatched types";
    WrongArity = "E0302", Error, "wrong number of arguments";
    NotBlendable = "E0303", Error, "type cannot be blended";
    ConditionNotBool = "E0304", Error, "condition is not `bool`";
    BadOperand = "E0305", Error, "operator not defined for this type";
    BadAggregate = "E0306", Error, "aggregate not defined for this type";
    NotConstant = "E0307", Error, "expression must be a constant";
    TauOutOfRange = "E0308", Error, "gain `tau` outside (0, 1]";
    BadIndex = "E0309", Error, "port index out of range";
    StructCycle = "E0310", Error, "struct contains itself";
    ArrayIndex = "E0311", Error, "array index not a constant in range";
    BadReduction = "E0312", Error, "unknown reduction, or reduction not defined for this type";
    BadArraySize = "E0313", Error, "array size or range not a constant in bounds";
    // E04xx: structure
    InhibitionCycle = "E0401", Error, "inhibition cycle";
    PeriodNotMultiple = "E0402", Error, "layer period is not a multiple of the layer below";
    PeriodDecreasing = "E0403", Error, "layer period is shorter than the layer below";
    PeriodNotBase = "E0404", Error, "period is not a multiple of the base period";
    SensorConnectedTwice = "E0405", Error, "physical sensor connected to more than one layer";
    MirrorNotAbove = "E0406", Error, "mirror of an actuator not in the layer directly above";
    AggregateOfMirror = "E0407", Error, "aggregate of a sensor that depends on a mirror";
    SensorCycle = "E0408", Error, "derived-sensor cycle without `prev`";
    UnknownMaster = "E0409", Error, "unknown master behavior";
    SlaveWithActivation = "E0410", Error, "slave behavior with its own activation";
    MasterPeriodMismatch = "E0411", Error, "master in a layer of a different period";
    MasterSlaveCycle = "E0412", Error, "master/slave cycle";
    PrevWithoutInit = "E0413", Error, "`prev` of a sensor without an initial value";
    MissingActivation = "E0414", Error, "behavior without activation";
    BadTarget = "E0415", Error, "target is not an actuator of this layer";
    OutputBoundTwice = "E0416", Error, "physical actuator bound more than once";
    LowerSensorWithoutAggregate = "E0417", Error, "sensor of the layer below read without an aggregate";
    BadPrev = "E0418", Error, "invalid `prev`";
    MisplacedBuiltin = "E0419", Error, "built-in used where it has no meaning";
    DuplicateTarget = "E0420", Error, "actuator written twice by one behavior";
    NoProgram = "E0421", Error, "no program to check instances of";
    EmptyLayerBelow = "E0422", Error, "aggregate in a layer with nothing below";
    UnboundMirror = "E0423", Error, "mirror without a source";
    RustNameClash = "E0424", Error, "two layers get the same name in the generated Rust";
    AgentWithoutLayers = "E0425", Error, "agent without layers";
    SiblingPeriodMismatch = "E0426", Error, "mirror of a sibling layer of a different period";
    HardwareMismatch = "E0427", Error, "`hardware` blocks that disagree on their Rust types";
    TooManyInstances = "E0428", Error, "program with too many agent instances";
    // W05xx: warnings
    ActuatorNeverWritten = "W0501", Warning, "actuator that no behavior writes";
    SensorNeverRead = "W0502", Warning, "sensor that nothing reads";
    ActivationAlwaysZero = "W0503", Warning, "behavior whose activation is always 0";
    GainsOvershoot = "W0504", Warning, "writers of an actuator whose gains can sum above 1";
    NeverWins = "W0505", Warning, "behavior inhibited by a behavior that is always fully active";
    DiscreteTie = "W0506", Warning, "discrete actuator that two behaviors can write with equal priority";
    MirrorBindingWithoutKeyword = "W0507", Warning, "mirror bound in a part without `mirror`";
    // E06xx: tests
    TestProgram = "E0601", Error, "test without a program to run";
    TestPath = "E0602", Error, "unknown or ambiguous path in a test";
    TestWrite = "E0603", Error, "test writes something other than an input";
    TestTime = "E0604", Error, "invalid time in a test";
    NotInTest = "E0605", Error, "expression not available in a test";
    // E09xx: the compiler itself
    InternalError = "E0901", Bug, "internal compiler error";
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Severity {
    /// The program is wrong: nothing is generated.
    Error,
    /// Legal but almost certainly not meant.
    Warning,
    /// The compiler failed, not the program (an internal compiler error): nothing is generated,
    /// and the message asks for a report.
    Bug,
}

/// A labelled span: the primary label says what is wrong here, secondary ones give context.
#[derive(Clone, Debug, PartialEq)]
pub struct Label {
    pub span: Span,
    pub message: String,
}

#[derive(Clone, Debug, PartialEq)]
pub struct Diagnostic {
    pub code: Code,
    pub severity: Severity,
    pub message: String,
    pub primary: Label,
    pub secondary: Vec<Label>,
    pub notes: Vec<String>,
    pub help: Option<String>,
}

impl Diagnostic {
    /// A diagnostic of `code`, with the code's severity.
    pub fn error(code: Code, message: impl Into<String>, span: Span, label: impl Into<String>) -> Self {
        Self {
            code,
            severity: code.severity(),
            message: message.into(),
            primary: Label { span, message: label.into() },
            secondary: Vec::new(),
            notes: Vec::new(),
            help: None,
        }
    }

    /// Same as [`Diagnostic::error`]; the severity follows the code (`W…` codes are warnings).
    pub fn warning(code: Code, message: impl Into<String>, span: Span, label: impl Into<String>) -> Self {
        Self::error(code, message, span, label)
    }

    /// An internal compiler error: `what` failed inside the compiler, at no place of the
    /// program (E0901, severity [`Severity::Bug`]). It is rendered without source lines.
    pub fn internal(what: impl std::fmt::Display) -> Self {
        Self::error(Code::InternalError, format!("internal compiler error: {what}"), Span::default(), "")
            .with_note("this is a bug in the nbh compiler, not a mistake in the program")
            .with_help("please report it, with the files that caused it")
    }

    pub fn with_label(mut self, span: Span, message: impl Into<String>) -> Self {
        self.secondary.push(Label { span, message: message.into() });
        self
    }

    pub fn with_note(mut self, note: impl Into<String>) -> Self {
        self.notes.push(note.into());
        self
    }

    pub fn with_help(mut self, help: impl Into<String>) -> Self {
        self.help = Some(help.into());
        self
    }

    /// Errors and internal compiler errors: both stop the build.
    pub fn is_error(&self) -> bool {
        matches!(self.severity, Severity::Error | Severity::Bug)
    }

    /// Whether the primary label points into the program (internal errors point nowhere).
    fn has_place(&self) -> bool {
        self.severity != Severity::Bug
    }
}

/// The sink every pass writes into. Passes keep going after errors.
#[derive(Clone, Debug, Default)]
pub struct Diagnostics {
    list: Vec<Diagnostic>,
}

impl Diagnostics {
    pub fn new() -> Self {
        Self::default()
    }

    pub fn push(&mut self, diagnostic: Diagnostic) {
        self.list.push(diagnostic);
    }

    pub fn has_errors(&self) -> bool {
        self.list.iter().any(Diagnostic::is_error)
    }

    pub fn error_count(&self) -> usize {
        self.list.iter().filter(|d| d.is_error()).count()
    }

    pub fn warning_count(&self) -> usize {
        self.list.len() - self.error_count()
    }

    pub fn iter(&self) -> impl Iterator<Item = &Diagnostic> {
        self.list.iter()
    }

    pub fn len(&self) -> usize {
        self.list.len()
    }

    pub fn is_empty(&self) -> bool {
        self.list.is_empty()
    }

    /// Sorts by file, position and code and drops exact duplicates, so that output does not
    /// depend on the order in which passes ran (the same definition can be reached through
    /// several instances).
    pub fn finish(mut self) -> Vec<Diagnostic> {
        self.list.sort_by(|a, b| (a.primary.span, a.code, &a.message).cmp(&(b.primary.span, b.code, &b.message)));
        self.list.dedup();
        self.list
    }
}

// ---------------------------------------------------------------- rendering

/// Adapter so codespan-reporting can read our [`SourceMap`].
struct FilesView<'a>(&'a SourceMap);

impl<'a> Files<'a> for FilesView<'a> {
    type FileId = FileId;
    type Name = &'a str;
    type Source = &'a str;

    fn name(&'a self, id: FileId) -> Result<&'a str, files::Error> {
        Ok(&self.0.get(id).name)
    }

    fn source(&'a self, id: FileId) -> Result<&'a str, files::Error> {
        Ok(&self.0.get(id).text)
    }

    fn line_index(&'a self, id: FileId, byte_index: usize) -> Result<usize, files::Error> {
        let starts = self.0.get(id).line_starts();
        Ok(starts.binary_search(&byte_index).unwrap_or_else(|next| next - 1))
    }

    fn line_range(&'a self, id: FileId, line_index: usize) -> Result<std::ops::Range<usize>, files::Error> {
        let file = self.0.get(id);
        let starts = file.line_starts();
        let start =
            *starts.get(line_index).ok_or(files::Error::LineTooLarge { given: line_index, max: starts.len() - 1 })?;
        let end = starts.get(line_index + 1).copied().unwrap_or(file.text.len());
        Ok(start..end)
    }
}

fn to_codespan(d: &Diagnostic) -> cs::Diagnostic<FileId> {
    let severity = match d.severity {
        Severity::Error => cs::Severity::Error,
        Severity::Warning => cs::Severity::Warning,
        Severity::Bug => cs::Severity::Bug,
    };
    let mut labels = Vec::new();
    if d.has_place() {
        labels.push(cs::Label::primary(d.primary.span.file, d.primary.span.range()).with_message(&d.primary.message));
        labels.extend(
            d.secondary.iter().map(|l| cs::Label::secondary(l.span.file, l.span.range()).with_message(&l.message)),
        );
    }
    let mut notes: Vec<String> = d.notes.iter().map(|n| format!("note: {n}")).collect();
    if let Some(help) = &d.help {
        notes.push(format!("help: {help}"));
    }
    cs::Diagnostic::new(severity)
        .with_code(d.code.as_str())
        .with_message(&d.message)
        .with_labels(labels)
        .with_notes(notes)
}

/// Colour choice for terminal rendering.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Color {
    Always,
    Never,
}

/// Renders diagnostics as rustc-style text, with ANSI colours or plain.
pub fn render_human(sources: &SourceMap, diagnostics: &[Diagnostic], color: Color) -> String {
    let as_codespan: Vec<cs::Diagnostic<FileId>> = diagnostics.iter().map(to_codespan).collect();
    emit(sources, &as_codespan, color)
}

/// A problem found by running a program rather than by compiling it (a `test` expectation that
/// failed): shown like a diagnostic, at its place in the source, but without a code.
#[derive(Clone, Debug, PartialEq)]
pub struct Finding {
    pub message: String,
    pub primary: Label,
    pub secondary: Vec<Label>,
    pub notes: Vec<String>,
}

/// Renders findings like [`render_human`] renders diagnostics: `error: message`, the source.
pub fn render_findings(sources: &SourceMap, findings: &[Finding], color: Color) -> String {
    let as_diagnostics: Vec<cs::Diagnostic<FileId>> = findings
        .iter()
        .map(|f| {
            let mut labels =
                vec![cs::Label::primary(f.primary.span.file, f.primary.span.range()).with_message(&f.primary.message)];
            labels.extend(
                f.secondary.iter().map(|l| cs::Label::secondary(l.span.file, l.span.range()).with_message(&l.message)),
            );
            let notes = f.notes.iter().map(|n| format!("note: {n}")).collect();
            cs::Diagnostic::error().with_message(&f.message).with_labels(labels).with_notes(notes)
        })
        .collect();
    emit(sources, &as_diagnostics, color)
}

fn emit(sources: &SourceMap, diagnostics: &[cs::Diagnostic<FileId>], color: Color) -> String {
    let config = term::Config::default();
    let files = FilesView(sources);
    let mut out = Vec::new();
    for cs in diagnostics {
        let result = match color {
            Color::Always => {
                let mut buffer = termcolor::Buffer::ansi();
                let r = term::emit_to_write_style(&mut buffer, &config, &files, cs);
                out.extend_from_slice(buffer.as_slice());
                r
            }
            Color::Never => term::emit_to_io_write(&mut out, &config, &files, cs),
        };
        if let Err(error) = result {
            // Only reachable if a span points outside its file: say so rather than lose the error.
            let severity = match cs.severity {
                cs::Severity::Warning => "warning",
                cs::Severity::Bug => "bug",
                _ => "error",
            };
            let code = cs.code.as_ref().map(|c| format!("[{c}]")).unwrap_or_default();
            out.extend_from_slice(
                format!("{severity}{code}: {} (could not show source: {error})\n", cs.message).as_bytes(),
            );
        }
    }
    String::from_utf8_lossy(&out).into_owned()
}

/// The summary line printed after the diagnostics, like cargo's.
pub fn summary(diagnostics: &[Diagnostic]) -> Option<String> {
    let errors = diagnostics.iter().filter(|d| d.is_error()).count();
    let warnings = diagnostics.len() - errors;
    let plural = |n: usize, word: &str| format!("{n} {word}{}", if n == 1 { "" } else { "s" });
    match (errors, warnings) {
        (0, 0) => None,
        (0, w) => Some(format!("{} emitted", plural(w, "warning"))),
        (e, 0) => Some(format!("could not compile due to {}", plural(e, "error"))),
        (e, w) => Some(format!("could not compile due to {}; {} emitted", plural(e, "error"), plural(w, "warning"))),
    }
}

#[derive(Serialize)]
struct JsonLabel<'a> {
    primary: bool,
    message: &'a str,
    file: &'a str,
    line: usize,
    column: usize,
    end_line: usize,
    end_column: usize,
    byte_start: u32,
    byte_end: u32,
}

#[derive(Serialize)]
struct JsonDiagnostic<'a> {
    code: &'static str,
    severity: Severity,
    message: &'a str,
    file: &'a str,
    line: usize,
    column: usize,
    byte_start: u32,
    byte_end: u32,
    labels: Vec<JsonLabel<'a>>,
    notes: &'a [String],
    help: Option<&'a str>,
    rendered: String,
}

fn json_label<'a>(sources: &'a SourceMap, label: &'a Label, primary: bool) -> JsonLabel<'a> {
    // An internal error may come before any file was read: then it points nowhere (line 0).
    let Some((_, file)) = sources.files().find(|(id, _)| *id == label.span.file) else {
        return JsonLabel {
            primary,
            message: &label.message,
            file: "",
            line: 0,
            column: 0,
            end_line: 0,
            end_column: 0,
            byte_start: 0,
            byte_end: 0,
        };
    };
    let (line, column) = file.line_column(label.span.start as usize);
    let (end_line, end_column) = file.line_column(label.span.end as usize);
    JsonLabel {
        primary,
        message: &label.message,
        file: &file.name,
        line,
        column,
        end_line,
        end_column,
        byte_start: label.span.start,
        byte_end: label.span.end,
    }
}

/// Renders one JSON object per line per diagnostic (for editors and CI).
pub fn render_json(sources: &SourceMap, diagnostics: &[Diagnostic]) -> String {
    let mut out = String::new();
    for d in diagnostics {
        let primary = json_label(sources, &d.primary, true);
        let mut labels = Vec::new();
        if d.has_place() {
            labels.push(json_label(sources, &d.primary, true));
            labels.extend(d.secondary.iter().map(|l| json_label(sources, l, false)));
        }
        let object = JsonDiagnostic {
            code: d.code.as_str(),
            severity: d.severity,
            message: &d.message,
            file: primary.file,
            line: primary.line,
            column: primary.column,
            byte_start: d.primary.span.start,
            byte_end: d.primary.span.end,
            labels,
            notes: &d.notes,
            help: d.help.as_deref(),
            rendered: render_human(sources, std::slice::from_ref(d), Color::Never),
        };
        // Serialising plain structs of strings and numbers cannot fail.
        out.push_str(&serde_json::to_string(&object).unwrap_or_default());
        out.push('\n');
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_code_table_gives_each_code_one_severity() {
        for &code in Code::ALL {
            let want = match code.as_str().as_bytes()[0] {
                b'W' => Severity::Warning,
                _ if code == Code::InternalError => Severity::Bug,
                _ => Severity::Error,
            };
            assert_eq!(code.severity(), want, "{}", code.as_str());
            let d = Diagnostic::error(code, "m", Span::default(), "l");
            assert_eq!(d.severity, want);
            assert_eq!(d.is_error(), want != Severity::Warning, "{}", code.as_str());
        }
        let numbers: std::collections::BTreeSet<&str> = Code::ALL.iter().map(|c| &c.as_str()[1..]).collect();
        assert_eq!(numbers.len(), Code::ALL.len(), "numbers are unique across letters");
    }

    #[test]
    fn an_internal_error_renders_without_a_place_even_with_no_file() {
        let d = Diagnostic::internal("code generation failed: oops");
        assert_eq!((d.code, d.severity), (Code::InternalError, Severity::Bug));
        let sources = SourceMap::new();
        let text = render_human(&sources, std::slice::from_ref(&d), Color::Never);
        assert_eq!(
            text,
            "bug[E0901]: internal compiler error: code generation failed: oops\n = note: this is a bug in the nbh \
             compiler, not a mistake in the program\n = help: please report it, with the files that caused it\n\n"
        );
        let json: serde_json::Value =
            serde_json::from_str(render_json(&sources, std::slice::from_ref(&d)).trim()).unwrap();
        assert_eq!(json["severity"], "bug");
        assert_eq!(json["code"], "E0901");
        assert_eq!((json["file"].as_str(), json["line"].as_u64()), (Some(""), Some(0)));
        assert_eq!(json["labels"].as_array().map(Vec::len), Some(0));
        assert_eq!(summary(&[d]).as_deref(), Some("could not compile due to 1 error"));
    }
}
