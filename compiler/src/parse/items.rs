//! Pairs → AST for items, agents, layers and behaviors.
//!
//! The grammar already guarantees the shape of each pair; the `next()` calls below that could
//! only fail on a grammar bug fall back to empty values instead of panicking.

use pest::iterators::Pair;

use super::ast::*;
use super::{Cx, Rule};
use crate::diagnostics::{Code, Diagnostic};
use crate::span::Span;

impl Cx<'_> {
    pub(super) fn file(&self, pair: Pair<'_, Rule>) -> File {
        let mut items = Vec::new();
        let mut broken = Vec::new();
        for p in pair.into_inner() {
            match p.as_rule() {
                Rule::EOI => {}
                Rule::recover => broken.extend(self.recovered(p, Rule::item_strict)),
                Rule::stray_close => self.report(
                    Diagnostic::error(
                        Code::UnclosedDelimiter,
                        "unexpected `}`",
                        self.span(&p),
                        "nothing to close here",
                    )
                    .with_help("remove it"),
                ),
                _ => {
                    if let Some(item) = self.item(p) {
                        items.push(item);
                    }
                }
            }
        }
        File { items, broken }
    }

    fn item(&self, p: Pair<'_, Rule>) -> Option<Item> {
        Some(match p.as_rule() {
            Rule::use_item => {
                let span = self.span(&p);
                let path = p.into_inner().next().map(|s| unquote(s.as_str())).unwrap_or_default();
                Item::Use(Use { path, span })
            }
            Rule::const_item => {
                let mut it = p.into_inner();
                let name = self.ident(it.next()?);
                let ty = self.type_ref(it.next()?);
                let value = self.expr(it.next()?);
                Item::Const(Const { name, ty, value })
            }
            Rule::enum_item => {
                let mut is_extern = false;
                let mut name = None;
                let mut variants = Vec::new();
                let mut rust_path = None;
                for c in p.into_inner() {
                    match c.as_rule() {
                        Rule::extern_kw => is_extern = true,
                        Rule::ident if name.is_none() => name = Some(self.ident(c)),
                        Rule::ident => variants.push(self.ident(c)),
                        Rule::rust_path => rust_path = Some(self.rust_path(c)),
                        _ => {}
                    }
                }
                Item::Enum(EnumDef { name: name?, variants, rust_path, is_extern })
            }
            Rule::struct_item => {
                let mut is_extern = false;
                let mut name = None;
                let mut fields = Vec::new();
                let mut rust_path = None;
                for c in p.into_inner() {
                    match c.as_rule() {
                        Rule::extern_kw => is_extern = true,
                        Rule::ident => name = Some(self.ident(c)),
                        Rule::struct_field => fields.push(self.param(c)?),
                        Rule::rust_path => rust_path = Some(self.rust_path(c)),
                        _ => {}
                    }
                }
                Item::Struct(StructDef { name: name?, fields, rust_path, is_extern })
            }
            Rule::extern_fn => {
                let mut it = p.into_inner();
                let name = self.ident(it.next()?);
                let params = self.params(it.next()?);
                let ret = self.return_type(it.next()?)?;
                let rust_path = self.rust_path(it.next()?);
                Item::ExternFn(ExternFn { name, params, ret, rust_path })
            }
            Rule::extern_component => {
                let mut name = None;
                let mut params = Vec::new();
                let mut rust_path = None;
                let mut methods = Vec::new();
                for c in p.into_inner() {
                    match c.as_rule() {
                        Rule::ident => name = Some(self.ident(c)),
                        Rule::params => params = self.params(c),
                        Rule::rust_path => rust_path = Some(self.rust_path(c)),
                        Rule::component_method => {
                            let mut it = c.into_inner();
                            let name = self.ident(it.next()?);
                            let params = self.params(it.next()?);
                            let ret = self.return_type(it.next()?)?;
                            methods.push(Method { name, params, ret });
                        }
                        Rule::recover => {
                            self.recovered(c, Rule::component_method_strict);
                        }
                        _ => {}
                    }
                }
                Item::Component(ComponentDef { name: name?, params, rust_path: rust_path?, methods })
            }
            Rule::hardware => {
                let span = self.span(&p);
                let mut ports = Vec::new();
                let mut is_extern = false;
                let mut rust_types = Vec::new();
                let mut broken = Vec::new();
                let mut head = span;
                for c in p.into_inner() {
                    match c.as_rule() {
                        Rule::extern_kw => is_extern = true,
                        Rule::hardware_kw => head = Span { end: self.span(&c).end, ..span },
                        Rule::hardware_port => {
                            if let Some(port) = self.port(c) {
                                ports.push(port);
                            }
                        }
                        Rule::hardware_rust => {
                            let paths =
                                c.into_inner().map(|s| RustPath { path: unquote(s.as_str()), span: self.span(&s) });
                            rust_types = paths.collect();
                        }
                        Rule::recover => broken.extend(self.recovered(c, Rule::hardware_port_strict)),
                        _ => {}
                    }
                }
                Item::Hardware(Hardware { ports, rust_types, is_extern, head, broken, span })
            }
            Rule::agent => Item::Agent(self.agent(p)?),
            Rule::program => {
                let span = self.span(&p);
                let mut name = None;
                let mut period = None;
                let mut root = None;
                let mut broken = Vec::new();
                for c in p.into_inner() {
                    match c.as_rule() {
                        Rule::ident => name = Some(self.ident(c)),
                        Rule::program_period => {
                            let keyword = Broken { keyword: "period", name: None, span: self.span(&c) };
                            period = c.into_inner().next().and_then(|d| self.duration(d));
                            if period.is_none() {
                                broken.push(keyword);
                            }
                        }
                        Rule::program_root => root = self.part(c),
                        Rule::recover => broken.extend(self.recovered(c, Rule::program_member_strict)),
                        _ => {}
                    }
                }
                Item::Program(Program { name: name?, period, root, broken, span })
            }
            Rule::test_item => Item::Test(self.test(p)?),
            _ => return None,
        })
    }

    fn port(&self, p: Pair<'_, Rule>) -> Option<Port> {
        let span = self.span(&p);
        let mut it = p.into_inner();
        let direction = match it.next()?.as_str() {
            "in" => PortDirection::In,
            _ => PortDirection::Out,
        };
        let name = self.ident(it.next()?);
        let mut next = it.next()?;
        let mut size = None;
        if next.as_rule() == Rule::port_size {
            let n = next.clone().into_inner().next()?;
            size = Some((self.int_literal(&n).map_or(0, |v| v.clamp(0, u32::MAX as i64) as u32), self.span(&n)));
            next = it.next()?;
        }
        let ty = self.type_ref(next);
        Some(Port { direction, name, size, ty, span })
    }

    fn rust_path(&self, p: Pair<'_, Rule>) -> RustPath {
        let span = self.span(&p);
        let path = p.into_inner().next().map(|s| unquote(s.as_str())).unwrap_or_default();
        RustPath { path, span }
    }

    pub(super) fn type_ref(&self, p: Pair<'_, Rule>) -> TypeRef {
        TypeRef { name: p.as_str().to_string(), span: self.span(&p) }
    }

    fn param(&self, p: Pair<'_, Rule>) -> Option<Param> {
        let mut it = p.into_inner();
        let name = self.ident(it.next()?);
        let ty = self.type_ref(it.next()?);
        Some(Param { name, ty })
    }

    fn params(&self, p: Pair<'_, Rule>) -> Vec<Param> {
        p.into_inner().filter_map(|c| self.param(c)).collect()
    }

    fn return_type(&self, p: Pair<'_, Rule>) -> Option<TypeRef> {
        p.into_inner().next().map(|t| self.type_ref(t))
    }

    pub(super) fn duration(&self, p: Pair<'_, Rule>) -> Option<Duration> {
        self.duration_from(p, 1)
    }

    /// A duration of at least `min_micros` (1 for periods, 0 for the times of a test).
    fn duration_from(&self, p: Pair<'_, Rule>, min_micros: u64) -> Option<Duration> {
        let span = self.span(&p);
        let text = p.as_str().to_string();
        let mut it = p.into_inner();
        let number = it.next()?;
        let unit = it.next()?;
        let scale: f64 = match unit.as_str() {
            "s" => 1e6,
            "ms" => 1e3,
            _ => 1.0,
        };
        let value: f64 = number.as_str().replace('_', "").parse().ok()?;
        let micros = value * scale;
        let min = min_micros as f64;
        if !(micros.is_finite() && (min..=1e12).contains(&micros) && (micros - micros.round()).abs() < 1e-6) {
            let help = if min_micros == 0 {
                "times in a test are exact: write e.g. `0 s`, `1.5 s` or `250 ms`"
            } else {
                "periods are exact: write e.g. `12 ms`, `24 ms` or `500 us`"
            };
            self.report(
                Diagnostic::error(
                    Code::BadDuration,
                    format!("`{text}` is not a whole number of microseconds ≥ {min_micros} µs"),
                    span,
                    "invalid duration",
                )
                .with_help(help),
            );
            return None;
        }
        Some(Duration { micros: micros.round() as u64, span })
    }

    fn test(&self, p: Pair<'_, Rule>) -> Option<Test> {
        let span = self.span(&p);
        let mut name = None;
        let mut programs = Vec::new();
        let mut steps = Vec::new();
        for c in p.into_inner() {
            match c.as_rule() {
                Rule::string => name = Some((unquote(c.as_str()), self.span(&c))),
                Rule::test_program => programs.extend(c.into_inner().next().map(|i| self.ident(i))),
                Rule::test_step => steps.extend(self.test_step(c)),
                Rule::recover => {
                    // A test declares no names: nothing to keep from a broken member.
                    self.recovered(c, Rule::test_member_strict);
                }
                _ => {}
            }
        }
        let (name, name_span) = name?;
        Some(Test { name, name_span, programs, steps, span })
    }

    fn test_step(&self, p: Pair<'_, Rule>) -> Option<TestStep> {
        let span = self.span(&p);
        let mut it = p.into_inner();
        let when = it.next()?;
        let rule = when.as_rule();
        // Each time rule is its word, then one or two durations; a bad duration was reported.
        let mut times = when.into_inner().skip(1).map(|d| self.duration_from(d, 0));
        let time = match rule {
            Rule::test_at => TestTime::At(times.next()??),
            Rule::test_after => TestTime::After(times.next()??),
            _ => TestTime::During(times.next()??, times.next()??),
        };
        let mut actions = Vec::new();
        for a in it {
            match a.as_rule() {
                Rule::test_expect => actions.extend(a.into_inner().nth(1).map(|e| TestAction::Expect(self.expr(e)))),
                Rule::test_write => actions.extend(self.test_write(a).map(TestAction::Write)),
                _ => {}
            }
        }
        Some(TestStep { time, actions, span })
    }

    fn test_write(&self, p: Pair<'_, Rule>) -> Option<TestWrite> {
        let span = self.span(&p);
        let mut port = None;
        let mut index = None;
        let mut fields = Vec::new();
        let mut value = None;
        let mut place = span;
        for c in p.into_inner() {
            match c.as_rule() {
                Rule::ident => {
                    place = self.span(&c);
                    port = Some(self.ident(c));
                }
                Rule::test_field => {
                    place = place.to(self.span(&c));
                    fields.extend(c.into_inner().next().map(|i| self.ident(i)));
                }
                Rule::test_index => {
                    place = place.to(self.span(&c));
                    index = c.into_inner().next().map(|e| self.expr(e));
                }
                Rule::expr => value = Some(self.expr(c)),
                _ => {}
            }
        }
        Some(TestWrite { port: port?, index, fields, value: value?, place, span })
    }

    fn agent(&self, p: Pair<'_, Rule>) -> Option<Agent> {
        let span = self.span(&p);
        let mut name = None;
        let mut params = Vec::new();
        let mut parts = Vec::new();
        let mut layers = Vec::new();
        let mut incomplete = false;
        let mut broken = Vec::new();
        for c in p.into_inner() {
            match c.as_rule() {
                Rule::ident => name = Some(self.ident(c)),
                Rule::params => params = self.params(c),
                Rule::part => parts.extend(self.part(c)),
                Rule::layer => layers.extend(self.layer(c)),
                Rule::recover => {
                    broken.extend(self.recovered(c, Rule::agent_member_strict));
                    incomplete = true;
                }
                _ => {}
            }
        }
        Some(Agent { name: name?, params, parts, layers, incomplete, broken, span })
    }

    fn part(&self, p: Pair<'_, Rule>) -> Option<Part> {
        let span = self.span(&p);
        let mut it = p.into_inner();
        let name = self.ident(it.next()?);
        let mut next = it.next()?;
        let mut array = None;
        if next.as_rule() == Rule::array_spec {
            array = self.array_spec(next);
            next = it.next()?;
        }
        let agent = self.ident(next);
        let args = it.next().map(|a| self.named_args(a)).unwrap_or_default();
        Some(Part { name, array, agent, args, span })
    }

    fn named_args(&self, p: Pair<'_, Rule>) -> Vec<NamedArg> {
        p.into_inner()
            .filter_map(|a| {
                let mut it = a.into_inner().peekable();
                let mirror = it.next_if(|p| p.as_rule() == Rule::mirror_kw).map(|p| self.span(&p));
                let name = self.ident(it.next()?);
                let value = self.expr(it.next()?);
                Some(NamedArg { mirror, name, value })
            })
            .collect()
    }

    fn layer(&self, p: Pair<'_, Rule>) -> Option<Layer> {
        let span = self.span(&p);
        let mut it = p.into_inner();
        let name = self.ident(it.next()?);
        let period = self.duration(it.next()?).unwrap_or(Duration { micros: 0, span });
        let mut decls = Vec::new();
        let mut broken = Vec::new();
        for c in it {
            if c.as_rule() == Rule::recover {
                broken.extend(self.recovered(c, Rule::layer_decl_strict));
            } else if let Some(d) = self.decl(c) {
                decls.push(d);
            }
        }
        Some(Layer { name, period, decls, broken, span })
    }

    fn port_ref(&self, p: Pair<'_, Rule>) -> Option<PortRef> {
        let span = self.span(&p);
        let mut it = p.into_inner();
        let name = self.ident(it.next()?);
        let index = it.next().map(|e| self.expr(e));
        Some(PortRef { name, index, span })
    }

    fn decl(&self, p: Pair<'_, Rule>) -> Option<Decl> {
        let span = self.span(&p);
        Some(match p.as_rule() {
            Rule::input => {
                let mut name = None;
                let mut ty = None;
                let mut port = None;
                let mut init = None;
                let mut array = None;
                for c in p.into_inner() {
                    match c.as_rule() {
                        Rule::ident => name = Some(self.ident(c)),
                        Rule::array_spec => array = self.array_spec(c),
                        Rule::type_annot => ty = c.into_inner().next().map(|t| self.type_ref(t)),
                        Rule::port_ref => port = self.port_ref(c),
                        Rule::init_clause => init = c.into_inner().next().map(|e| self.expr(e)),
                        _ => {}
                    }
                }
                Decl::Input(Input { name: name?, array, ty, port: port?, init, span })
            }
            Rule::mirror => {
                let mut it = p.into_inner();
                let name = self.ident(it.next()?);
                let ty = self.type_ref(it.next()?.into_inner().next()?);
                let (mut layer, mut actuator, mut init) = (None, None, None);
                for c in it {
                    match c.as_rule() {
                        Rule::mirror_source => {
                            let mut source: Vec<Ident> = c.into_inner().map(|i| self.ident(i)).collect();
                            actuator = source.pop();
                            layer = source.pop();
                        }
                        Rule::init_clause => init = c.into_inner().next().map(|e| self.expr(e)),
                        _ => {}
                    }
                }
                Decl::Mirror(Mirror { name, ty, layer, actuator, init, span })
            }
            Rule::sensor => {
                let mut name = None;
                let mut ty = None;
                let mut value = None;
                let mut init = None;
                let mut array = None;
                for c in p.into_inner() {
                    match c.as_rule() {
                        Rule::ident => name = Some(self.ident(c)),
                        Rule::array_spec => array = self.array_spec(c),
                        Rule::type_annot => ty = c.into_inner().next().map(|t| self.type_ref(t)),
                        Rule::expr => value = Some(self.expr(c)),
                        Rule::init_clause => init = c.into_inner().next().map(|e| self.expr(e)),
                        _ => {}
                    }
                }
                Decl::Sensor(Sensor { name: name?, array, ty, value: value?, init, span })
            }
            Rule::actuator => {
                let mut it = p.into_inner();
                let name = self.ident(it.next()?);
                let mut next = it.next()?;
                let mut array = None;
                if next.as_rule() == Rule::array_spec {
                    array = self.array_spec(next);
                    next = it.next()?;
                }
                let ty = self.type_ref(next.into_inner().next()?);
                let default = self.expr(it.next()?);
                let mut tau = None;
                let mut hold = None;
                let mut output = None;
                for c in it {
                    match c.as_rule() {
                        Rule::tau_clause => tau = c.into_inner().next().map(|e| self.expr(e)),
                        Rule::hold_flag => hold = Some(self.span(&c)),
                        Rule::output_clause => output = c.into_inner().next().and_then(|r| self.port_ref(r)),
                        _ => {}
                    }
                }
                Decl::Actuator(Actuator { name, array, ty, default, tau, hold, output, span })
            }
            Rule::component => {
                let mut it = p.into_inner();
                let name = self.ident(it.next()?);
                let component = self.ident(it.next()?);
                let args = it.next().map(|a| self.named_args(a)).unwrap_or_default();
                Decl::Component(ComponentInstance { name, component, args, span })
            }
            Rule::behavior => Decl::Behavior(self.behavior(p)?),
            Rule::inhibit => {
                let mut it = p.into_inner();
                let targets = it.next()?.into_inner().map(|i| self.ident(i)).collect();
                let by = it.next()?.into_inner().map(|i| self.ident(i)).collect();
                Decl::Inhibit(Inhibit { targets, by, span })
            }
            Rule::priority => Decl::Priority(Priority { chain: p.into_inner().map(|i| self.ident(i)).collect(), span }),
            _ => return None,
        })
    }

    /// `[4]`, `[m in mates]`, `[k in 1..3]`.
    fn array_spec(&self, p: Pair<'_, Rule>) -> Option<Box<ArraySpec>> {
        let span = self.span(&p);
        let inner = p.into_inner().next()?;
        match inner.as_rule() {
            Rule::array_binder => {
                let mut it = inner.into_inner();
                let binder = self.ident(it.next()?);
                let _in = it.next()?;
                let domain = self.domain(it.next()?)?;
                Some(Box::new(ArraySpec { binder: Some(binder), domain, span }))
            }
            _ => Some(Box::new(ArraySpec { binder: None, domain: Domain::Count(self.expr(inner)), span })),
        }
    }

    fn behavior(&self, p: Pair<'_, Rule>) -> Option<Behavior> {
        let span = self.span(&p);
        let mut name = None;
        let mut follows = None;
        let mut body = Vec::new();
        let mut broken = Vec::new();
        for c in p.into_inner() {
            match c.as_rule() {
                Rule::ident => name = Some(self.ident(c)),
                Rule::follows => follows = Some(c.into_inner().map(|i| self.ident(i)).collect()),
                Rule::activation => {
                    let s = self.span(&c);
                    if let Some(e) = c.into_inner().next() {
                        body.push(BehaviorStmt::Activation(self.expr(e), s));
                    }
                }
                Rule::let_stmt => body.extend(self.let_stmt(c).map(BehaviorStmt::Let)),
                Rule::target => {
                    let s = self.span(&c);
                    let mut it = c.into_inner().peekable();
                    let Some(actuator) = it.next() else { continue };
                    let index = match it.peek() {
                        Some(i) if i.as_rule() == Rule::array_spec => it.next().and_then(|i| self.array_spec(i)),
                        _ => None,
                    };
                    let Some(value) = it.next() else { continue };
                    let tau = it.next().and_then(|t| t.into_inner().next()).map(|e| self.expr(e));
                    body.push(BehaviorStmt::Target(Target {
                        actuator: self.ident(actuator),
                        index,
                        value: self.expr(value),
                        tau,
                        span: s,
                    }));
                }
                Rule::recover => broken.extend(self.recovered(c, Rule::behavior_stmt_strict)),
                _ => {}
            }
        }
        Some(Behavior { name: name?, follows, body, broken, span })
    }

    pub(super) fn let_stmt(&self, p: Pair<'_, Rule>) -> Option<Let> {
        let span = self.span(&p);
        let mut name = None;
        let mut ty = None;
        let mut value = None;
        for c in p.into_inner() {
            match c.as_rule() {
                Rule::ident => name = Some(self.ident(c)),
                Rule::type_ref => ty = Some(self.type_ref(c)),
                Rule::expr => value = Some(self.expr(c)),
                _ => {}
            }
        }
        Some(Let { name: name?, ty, value: value?, span })
    }

    pub(super) fn int_literal(&self, p: &Pair<'_, Rule>) -> Option<i64> {
        match p.as_str().replace('_', "").parse::<i64>() {
            Ok(v) => Some(v),
            Err(_) => {
                self.report(
                    Diagnostic::error(Code::BadLiteral, "integer literal too large", self.span(p), "does not fit in 64 bits")
                        .with_help("integers range from -9223372036854775808 to 9223372036854775807; write a `real` like `1.0e20` for larger values"),
                );
                None
            }
        }
    }

    pub(super) fn span_of(&self, p: &Pair<'_, Rule>) -> Span {
        self.span(p)
    }
}

fn unquote(s: &str) -> String {
    s.strip_prefix('"').and_then(|s| s.strip_suffix('"')).unwrap_or(s).to_string()
}
