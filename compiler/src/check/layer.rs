//! Checking one layer: its sensors, actuators, components, behaviors and inhibitions.
//!
//! Guarantees: the returned [`LayerDef`] has every declaration of the layer that could be
//! checked, with typed expressions; names inside the layer are unique; targets name actuators
//! of this layer with matching types and valid gains; slaves have no activation of their own;
//! the inhibition graph is acyclic (see `check/inhibition.rs`) and the derived sensors are in
//! dependency order with their phase (see `check/sensors.rs`). A name whose declaration failed
//! (it did not parse, or named an unknown component) is declared with an unknown type: its uses
//! report nothing more.

use std::collections::BTreeMap;

use crate::check::Env;
use crate::check::builtins::Report;
use crate::check::consts;
use crate::diagnostics::{Code, Diagnostic, Diagnostics};
use crate::hir::*;
use crate::parse::ast;
use crate::resolve::Global;
use crate::span::Span;
use crate::suggest;

/// What the expression being checked belongs to; decides what it may read.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Place {
    /// A constant: `what` names it in messages ("the default of an actuator").
    Const(&'static str),
    Sensor(SensorId),
    Behavior(BehaviorId),
}

impl Place {
    pub fn is_constant(self) -> bool {
        matches!(self, Place::Const(_))
    }

    pub fn describe(self) -> &'static str {
        match self {
            Place::Const(what) => what,
            Place::Sensor(_) => "a sensor",
            Place::Behavior(_) => "a behavior",
        }
    }
}

/// A child agent seen from the parent's lowest layer.
pub struct PartBelow<'a> {
    pub name: String,
    pub part: PartId,
    pub top: Option<&'a LayerDef>,
    /// Declarations of that top layer that failed to parse.
    pub broken: &'a [ast::Broken],
}

/// What lies directly below the layer being checked.
pub enum Below<'a> {
    Nothing,
    /// The lowest layer of an agent whose part list has a syntax error: aggregates cannot be
    /// checked (and are not reported: the syntax error is the cause).
    Unknown,
    /// The lowest layer of an agent with parts: the parts' top layers.
    Parts(Vec<PartBelow<'a>>),
    /// A higher layer of an agent: its layer directly below.
    Layer {
        index: u32,
        name: String,
        layer: &'a LayerDef,
        broken: &'a [ast::Broken],
    },
}

impl Below<'_> {
    pub fn part_names(&self) -> impl Iterator<Item = &str> {
        let parts: &[PartBelow<'_>] = match self {
            Below::Parts(p) => p,
            _ => &[],
        };
        parts.iter().map(|p| p.name.as_str())
    }

    pub fn layer_name(&self) -> Option<&str> {
        match self {
            Below::Layer { name, .. } => Some(name),
            _ => None,
        }
    }
}

#[derive(Clone, Copy, PartialEq, Eq)]
pub enum Visit {
    Pending,
    InProgress,
    Done,
}

#[derive(Clone, Copy)]
pub enum SensorDecl<'a> {
    Input(&'a ast::Input),
    Mirror(&'a ast::Mirror),
    Derived(&'a ast::Sensor),
}

impl<'a> SensorDecl<'a> {
    pub fn name(self) -> &'a ast::Ident {
        match self {
            SensorDecl::Input(i) => &i.name,
            SensorDecl::Mirror(m) => &m.name,
            SensorDecl::Derived(s) => &s.name,
        }
    }

    fn init(self) -> Option<&'a ast::Expr> {
        match self {
            SensorDecl::Input(i) => i.init.as_ref(),
            SensorDecl::Mirror(m) => m.init.as_ref(),
            SensorDecl::Derived(s) => s.init.as_ref(),
        }
    }

    pub fn span(self) -> Span {
        match self {
            SensorDecl::Input(i) => i.span,
            SensorDecl::Mirror(m) => m.span,
            SensorDecl::Derived(s) => s.span,
        }
    }
}

pub struct SensorSlot<'a> {
    pub decl: SensorDecl<'a>,
    /// For an element of an array: its name (`w[2]`) and what its binder stands for. Boxed:
    /// most sensors are no elements, and a layer may have thousands.
    pub element: Option<Box<(String, crate::check::arrays::Element)>>,
    pub ty: Option<Ty>,
    pub visit: Visit,
    pub value: Option<TExpr>,
    pub init: Option<TExpr>,
    pub port: Option<(PortId, Option<TExpr>)>,
    /// Non-`prev` reads of other sensors by this sensor's expression.
    pub reads: Vec<(SensorId, Span)>,
    /// Read anywhere in this layer.
    pub read: bool,
    pub prev_depth: u32,
    pub prev_uses: Vec<Span>,
}

impl SensorSlot<'_> {
    /// The sensor's name: the declared one, or `w[2]` for an element of an array.
    pub fn name(&self) -> &str {
        match &self.element {
            Some(e) => &e.0,
            None => &self.decl.name().name,
        }
    }
}

pub struct LayerCx<'a> {
    pub env: &'a Env<'a>,
    pub diags: &'a mut Diagnostics,
    pub params: &'a [(String, Ty)],
    pub params_allowed: bool,
    pub below: Below<'a>,
    pub sensors: Vec<SensorSlot<'a>>,
    pub sensor_names: BTreeMap<String, SensorId>,
    pub actuator_names: BTreeMap<String, (ActuatorId, Ty)>,
    pub actuator_prev_depth: Vec<u32>,
    pub behavior_names: BTreeMap<String, BehaviorId>,
    pub component_names: BTreeMap<String, (u32, ComponentId)>,
    pub states: Vec<StateSlot>,
    pub locals: Vec<(String, Ty)>,
    pub scope: Vec<(String, LocalId)>,
    /// Binders of the reductions and array elements being checked, innermost last.
    pub binders: Vec<crate::check::arrays::Binding>,
    /// The element of an array being checked (`mate[3]`), for messages that depend on its index.
    pub current_element: Option<String>,
    /// Reduction bodies unrolled so far in this layer (see `arrays::MAX_UNROLLED`).
    pub unrolled: u64,
    /// The arrays of sensors of this layer: first element and length.
    pub arrays: BTreeMap<String, (SensorId, u32)>,
    pub place: Place,
    pub current_reads: Vec<(SensorId, Span)>,
    /// Names of this layer whose declaration failed (reported): sensors, actuators, components
    /// and behaviors of unknown type, whose uses report nothing more.
    pub broken: std::collections::BTreeSet<String>,
    /// The same for the `let`s of the behavior being checked.
    pub broken_lets: Vec<String>,
    /// Parts and layers of the agent whose declaration failed (reported), so that aggregates of
    /// them report nothing more.
    pub broken_below: std::collections::BTreeSet<String>,
}

impl<'a> LayerCx<'a> {
    /// A context with nothing in scope but constants (and `params`, when allowed).
    pub fn constant(
        env: &'a Env<'a>,
        diags: &'a mut Diagnostics,
        params: &'a [(String, Ty)],
        what: &'static str,
    ) -> Self {
        Self {
            env,
            diags,
            params,
            params_allowed: true,
            below: Below::Nothing,
            sensors: Vec::new(),
            sensor_names: BTreeMap::new(),
            actuator_names: BTreeMap::new(),
            actuator_prev_depth: Vec::new(),
            behavior_names: BTreeMap::new(),
            component_names: BTreeMap::new(),
            states: Vec::new(),
            locals: Vec::new(),
            scope: Vec::new(),
            binders: Vec::new(),
            current_element: None,
            unrolled: 0,
            arrays: BTreeMap::new(),
            place: Place::Const(what),
            current_reads: Vec::new(),
            broken: Default::default(),
            broken_lets: Vec::new(),
            broken_below: Default::default(),
        }
    }

    /// Whether `name` was meant to be declared in scope but its declaration failed (reported).
    pub fn is_broken(&self, name: &str) -> bool {
        self.broken.contains(name) || self.broken_lets.iter().any(|n| n == name) || self.env.g.is_broken(name)
    }

    pub fn note_read(&mut self, sid: SensorId, span: Span) {
        self.sensors[sid.index()].read = true;
        if matches!(self.place, Place::Sensor(_)) {
            self.current_reads.push((sid, span));
        }
    }

    pub fn with_constant_place<T>(&mut self, f: impl FnOnce(&mut Self) -> T) -> T {
        let saved = self.place;
        self.place = Place::Const("the step count of `prev`");
        let r = f(self);
        self.place = saved;
        r
    }

    /// A constant expression of type `want`, in a constant place; one that cannot be computed
    /// (int overflow, division by zero, a real that is not finite) is E0307 here, unless it
    /// reads agent parameters, which `check/programs.rs` evaluates per instance.
    pub fn constant_expr(&mut self, e: &ast::Expr, want: Ty, what: &'static str) -> TExpr {
        let t = self.typed_constant(e, want, what);
        if let Err(why) = consts::fold(&t, self.env.const_values, None)
            && let Some(d) = consts::no_value_diagnostic(why, what)
        {
            self.diags.push(d);
        }
        t
    }

    /// Reports the parts of a run-time expression that are computed from constants alone but
    /// give a real that is not finite (`x + 1.0 / 0.0`), as E0307: such a value is a mistake,
    /// and at run time it would only be caught by the actuator guard. Int overflow in a run-time
    /// expression is not an error: it wraps, as documented.
    pub fn reject_non_finite_constants(&mut self, e: &TExpr) {
        match consts::fold(e, self.env.const_values, None) {
            Ok(_) | Err(consts::NoValue::Overflow(_) | consts::NoValue::DivisionByZero(_)) => {}
            Err(why @ consts::NoValue::NotFinite { .. }) => {
                if let Some(d) = consts::no_value_diagnostic(why, "a constant part of this expression") {
                    self.diags.push(d);
                }
            }
            Err(consts::NoValue::Unknown) => e.for_each_child(|c| self.reject_non_finite_constants(c)),
        }
    }

    /// [`Self::constant_expr`] without evaluating it (the caller does).
    pub fn typed_constant(&mut self, e: &ast::Expr, want: Ty, what: &'static str) -> TExpr {
        let (saved_place, saved_scope) = (self.place, std::mem::take(&mut self.scope));
        self.place = Place::Const(what);
        let t = self.expect(e, want, what);
        self.place = saved_place;
        self.scope = saved_scope;
        t
    }

    /// The type of a sensor, checking its definition first if needed (types are inferred).
    pub fn sensor_type(&mut self, sid: SensorId) -> Ty {
        if let Some(ty) = self.sensors[sid.index()].ty {
            return ty;
        }
        match self.sensors[sid.index()].visit {
            Visit::Pending => {
                self.check_sensor(sid);
                self.sensors[sid.index()].ty.unwrap_or(Ty::Error)
            }
            // A cycle without `prev`: reported by the sensor-order pass.
            _ => Ty::Error,
        }
    }

    fn check_sensor(&mut self, sid: SensorId) {
        let slot = &mut self.sensors[sid.index()];
        if slot.visit != Visit::Pending {
            return;
        }
        slot.visit = Visit::InProgress;
        let decl = slot.decl;
        let SensorDecl::Derived(s) = decl else {
            self.sensors[sid.index()].visit = Visit::Done;
            return;
        };
        let annotated = self.sensors[sid.index()].ty;
        // Without an annotation, the initial value gives the type early, so that the sensor can
        // refer to its own `prev` (`sensor leg = if ... { prev(leg) } init Leg::Left`).
        let mut from_init = None;
        if annotated.is_none()
            && let Some(init) = &s.init
        {
            let t = self.constant_expr(init, Ty::Error, "the initial value of a sensor");
            if t.ty != Ty::Error {
                self.sensors[sid.index()].ty = Some(t.ty);
                from_init = Some(t.ty);
            }
        }
        // A sensor checked on demand from inside another one sees none of its lets or binders.
        let saved = (self.place, std::mem::take(&mut self.scope), std::mem::take(&mut self.current_reads));
        let saved_binders = std::mem::take(&mut self.binders);
        self.place = Place::Sensor(sid);
        let mut value = self.with_element(sid, |cx| cx.expr(&s.value));
        self.reject_non_finite_constants(&value);
        let reads = std::mem::replace(&mut self.current_reads, saved.2);
        self.place = saved.0;
        self.scope = saved.1;
        self.binders = saved_binders;
        let ty = match (annotated, from_init) {
            (Some(t), _) => {
                value = self.coerce(value, t, &format!("the value of sensor `{}`", s.name.name));
                t
            }
            (None, Some(Ty::Int)) if value.ty == Ty::Real => Ty::Real,
            (None, Some(t)) => {
                value = self.coerce(value, t, &format!("the value of sensor `{}` (typed by its `init`)", s.name.name));
                t
            }
            (None, None) => value.ty,
        };
        let slot = &mut self.sensors[sid.index()];
        slot.ty = Some(ty);
        slot.value = Some(value);
        slot.reads = reads;
        slot.visit = Visit::Done;
    }
}

/// Checks one layer of an agent; `broken_below` names the agent's parts and layers whose
/// declaration failed.
pub fn check_layer<'a>(
    env: &'a Env<'a>,
    diags: &'a mut Diagnostics,
    params: &'a [(String, Ty)],
    below: Below<'a>,
    broken_below: std::collections::BTreeSet<String>,
    layer: &'a ast::Layer,
) -> (LayerDef, Vec<(bool, Span)>) {
    let mut cx = LayerCx::constant(env, diags, params, "a constant");
    cx.below = below;
    cx.broken_below = broken_below;
    cx.broken.extend(layer.broken.iter().filter_map(|b| b.name.as_ref()).map(|n| n.name.clone()));
    let mut seen: BTreeMap<&str, Span> = BTreeMap::new();
    let mut actuator_decls = Vec::new();
    let mut component_decls = Vec::new();
    let mut behavior_decls = Vec::new();
    let mut edges = Vec::new();
    let mut elements = cx.array_elements(layer);
    for decl in &layer.decls {
        let name = match decl {
            ast::Decl::Input(i) => Some(&i.name),
            ast::Decl::Mirror(m) => Some(&m.name),
            ast::Decl::Sensor(s) => Some(&s.name),
            ast::Decl::Actuator(a) => Some(&a.name),
            ast::Decl::Component(c) => Some(&c.name),
            ast::Decl::Behavior(b) => Some(&b.name),
            ast::Decl::Inhibit(_) | ast::Decl::Priority(_) => None,
        };
        if let Some(name) = name {
            if let Some(first) = seen.get(name.name.as_str()) {
                cx.diags.push(
                    Diagnostic::error(
                        Code::DuplicateName,
                        format!("`{}` is declared twice in layer `{}`", name.name, layer.name.name),
                        name.span,
                        "declared again here",
                    )
                    .with_label(*first, "first declared here")
                    .with_help("sensors, actuators, components and behaviors of a layer share one namespace"),
                );
                continue;
            }
            seen.insert(&name.name, name.span);
        }
        match decl {
            ast::Decl::Input(i) => cx.add_sensors(SensorDecl::Input(i), &mut elements),
            ast::Decl::Mirror(m) => cx.add_sensors(SensorDecl::Mirror(m), &mut elements),
            ast::Decl::Sensor(s) => cx.add_sensors(SensorDecl::Derived(s), &mut elements),
            ast::Decl::Actuator(a) => {
                let ty = env.g.ty(&a.ty, cx.diags);
                let id = ActuatorId(actuator_decls.len() as u32);
                cx.actuator_names.insert(a.name.name.clone(), (id, ty));
                cx.actuator_prev_depth.push(0);
                actuator_decls.push((a, ty));
            }
            ast::Decl::Component(c) => component_decls.push(c),
            ast::Decl::Behavior(b) => {
                cx.behavior_names.insert(b.name.name.clone(), BehaviorId(behavior_decls.len() as u32));
                behavior_decls.push(b);
            }
            ast::Decl::Inhibit(_) | ast::Decl::Priority(_) => edges.push(decl),
        }
    }
    cx.resolve_sensor_sources();
    let components = cx.check_components(&component_decls);
    for i in 0..cx.sensors.len() {
        cx.check_sensor(SensorId(i as u32));
    }
    cx.check_inits();
    let actuators = cx.check_actuators(&actuator_decls);
    let behaviors: Vec<BehaviorDef> = behavior_decls
        .iter()
        .enumerate()
        .map(|(i, b)| cx.check_behavior(BehaviorId(i as u32), b, &actuators))
        .collect();
    // `prev(actuator)` is mostly read by behaviors, checked after the actuators.
    let mut actuators = actuators;
    for (a, depth) in actuators.iter_mut().zip(&cx.actuator_prev_depth) {
        a.prev_depth = *depth;
    }
    let inhibitions =
        crate::check::inhibition::check(cx.diags, layer, &edges, &cx.behavior_names, &cx.broken, &behaviors);
    let (sensors, sensor_order) = crate::check::sensors::finish(&mut cx, layer);
    let used: Vec<(bool, Span)> = cx.sensors.iter().map(|s| (s.read, s.decl.name().span)).collect();
    crate::check::warnings::layer(cx.diags, layer, &actuators, &behaviors, env);
    crate::check::writers::layer(env, cx.diags, layer, &sensors, &actuators, &behaviors, &inhibitions);
    let LayerCx { states, locals, .. } = cx;
    let def = LayerDef {
        name: layer.name.name.clone(),
        period_us: layer.period.micros,
        sensors,
        sensor_order,
        actuators,
        components,
        behaviors,
        inhibitions,
        states,
        locals,
        span: layer.span,
    };
    (def, used)
}

impl<'a> LayerCx<'a> {
    /// Declares the sensor of `decl`, or one sensor per element when it declares an array (none
    /// when the array's size failed: reported, and its name is broken).
    fn add_sensors(
        &mut self,
        decl: SensorDecl<'a>,
        elements: &mut BTreeMap<String, Vec<crate::check::arrays::Element>>,
    ) {
        let base = &decl.name().name;
        if !crate::check::arrays::is_array(decl) {
            self.add_sensor(decl, base.clone(), None);
            return;
        }
        let Some(list) = elements.remove(base) else { return };
        let first = SensorId(self.sensors.len() as u32);
        self.arrays.insert(base.clone(), (first, list.len() as u32));
        for (k, element) in list.into_iter().enumerate() {
            self.add_sensor(decl, crate::check::arrays::element_name(base, k), Some(element));
        }
    }

    fn add_sensor(&mut self, decl: SensorDecl<'a>, name: String, element: Option<crate::check::arrays::Element>) {
        let id = SensorId(self.sensors.len() as u32);
        let element = element.map(|e| Box::new((name.clone(), e)));
        self.sensor_names.insert(name, id);
        self.sensors.push(SensorSlot {
            decl,
            element,
            ty: None,
            visit: Visit::Pending,
            value: None,
            init: None,
            port: None,
            reads: Vec::new(),
            read: false,
            prev_depth: 0,
            prev_uses: Vec::new(),
        });
    }

    /// Types of inputs (from their port) and mirrors and annotated sensors (as written).
    fn resolve_sensor_sources(&mut self) {
        for i in 0..self.sensors.len() {
            let decl = self.sensors[i].decl;
            match decl {
                SensorDecl::Input(input) => {
                    let annotated = input.ty.as_ref().map(|t| self.env.g.ty(t, self.diags));
                    let port = self.with_element(SensorId(i as u32), |cx| cx.port(&input.port, PortDirection::In));
                    let ty = match (annotated, &port) {
                        (Some(a), Some((pid, _))) => {
                            let pty = self.env.hir.ports[pid.index()].ty;
                            if a != pty && a != Ty::Error && pty != Ty::Error {
                                let (an, pn) = (self.type_name(a), self.type_name(pty));
                                self.diags.push(
                                    Diagnostic::error(
                                        Code::TypeMismatch,
                                        format!(
                                            "input `{}` is declared `{an}` but port `{}` gives `{pn}`",
                                            input.name.name, input.port.name.name
                                        ),
                                        input.port.span,
                                        format!("this port is `{pn}`"),
                                    )
                                    .with_label(self.env.hir.ports[pid.index()].span, "port declared here")
                                    .with_help("drop the type annotation; inputs take the type of their port"),
                                );
                            }
                            a
                        }
                        (Some(a), None) => a,
                        (None, Some((pid, _))) => self.env.hir.ports[pid.index()].ty,
                        (None, None) => Ty::Error,
                    };
                    self.sensors[i].ty = Some(ty);
                    self.sensors[i].port = port;
                    self.sensors[i].visit = Visit::Done;
                }
                SensorDecl::Mirror(m) => {
                    let ty = self.env.g.ty(&m.ty, self.diags);
                    self.sensors[i].ty = Some(ty);
                    self.sensors[i].visit = Visit::Done;
                }
                SensorDecl::Derived(s) => {
                    if let Some(t) = &s.ty {
                        let ty = self.env.g.ty(t, self.diags);
                        self.sensors[i].ty = Some(ty);
                    }
                }
            }
        }
    }

    /// Resolves a port reference (`servo[id]`) of the given direction.
    pub fn port(&mut self, r: &ast::PortRef, direction: PortDirection) -> Option<(PortId, Option<TExpr>)> {
        let pid = match self.env.g.lookup(&r.name.name) {
            Some(Global::Port(pid)) => pid,
            _ if self.env.g.is_broken(&r.name.name) => {
                if let Some(i) = &r.index {
                    self.constant_expr(i, Ty::Int, "a port index");
                }
                return None;
            }
            _ => {
                let mut d = Diagnostic::error(
                    Code::UnknownPort,
                    format!("no hardware port `{}`", r.name.name),
                    r.name.span,
                    "unknown port",
                );
                let candidates: Vec<&str> = self.env.g.names_of(|g| matches!(g, Global::Port(_))).collect();
                d = match suggest::help(&r.name.name, candidates) {
                    Some(h) => d.with_help(h),
                    None => d.with_help("declare it in a `hardware { in NAME: TYPE; out NAME: TYPE; }` block"),
                };
                self.diags.push(d);
                if let Some(i) = &r.index {
                    self.constant_expr(i, Ty::Int, "a port index");
                }
                return None;
            }
        };
        let port = &self.env.hir.ports[pid.index()];
        if port.direction != direction {
            let (is, want) = match direction {
                PortDirection::In => ("an output", "`input` reads `in` ports"),
                PortDirection::Out => ("an input", "`->` writes `out` ports"),
            };
            self.diags.push(
                Diagnostic::error(
                    Code::UnknownPort,
                    format!("port `{}` is {is} port", port.name),
                    r.name.span,
                    "wrong direction",
                )
                .with_label(port.span, "declared here")
                .with_help(want),
            );
        }
        let index = match (&r.index, port.size) {
            (None, None) => None,
            (Some(i), Some(size)) => {
                let t = self.constant_expr(i, Ty::Int, "a port index");
                if let Some(v) = consts::eval_int(&t, self.env)
                    && !(0..size as i64).contains(&v)
                {
                    self.diags.push(
                        Diagnostic::error(
                            Code::BadIndex,
                            format!(
                                "index {v} is out of range for port `{}` of {size}{}",
                                port.name,
                                self.in_element()
                            ),
                            i.span,
                            format!("valid indices are 0 to {}", size.saturating_sub(1)),
                        )
                        .with_label(port.span, "declared here"),
                    );
                }
                Some(t)
            }
            (None, Some(size)) => {
                self.diags.push(
                    Diagnostic::error(
                        Code::BadIndex,
                        format!("port `{}` is an array of {size} and needs an index", port.name),
                        r.span,
                        "no index",
                    )
                    .with_help(format!("write `{}[i]`", port.name)),
                );
                None
            }
            (Some(i), None) => {
                self.diags.push(
                    Diagnostic::error(
                        Code::BadIndex,
                        format!("port `{}` is not an array", port.name),
                        i.span,
                        "unexpected index",
                    )
                    .with_label(port.span, "declared here")
                    .with_help(format!("write `{}` without an index", port.name)),
                );
                None
            }
        };
        Some((pid, index))
    }

    fn check_components(&mut self, decls: &[&'a ast::ComponentInstance]) -> Vec<ComponentInstance> {
        let mut out = Vec::new();
        for c in decls {
            let Some(Global::Component(cid)) = self.env.g.lookup(&c.component.name) else {
                // Declared, of an unknown component: calls of its methods report nothing more.
                self.broken.insert(c.name.name.clone());
                if self.env.g.is_broken(&c.component.name) {
                    continue;
                }
                let mut d = Diagnostic::error(
                    Code::UnknownType,
                    format!("unknown component `{}`", c.component.name),
                    c.component.span,
                    "not a component",
                );
                d = match suggest::help(&c.component.name, self.env.g.names_of(|g| matches!(g, Global::Component(_)))) {
                    Some(h) => d.with_help(h),
                    None => d.with_help("declare native components with `extern component NAME = \"rust::Path\" { fn method(...) -> T; }`"),
                };
                self.diags.push(d);
                continue;
            };
            let def = &self.env.hir.components[cid.index()];
            let args =
                crate::check::agents::named_args(self, &def.name, &def.params, &c.args, c.span, "a component argument");
            self.component_names.insert(c.name.name.clone(), (out.len() as u32, cid));
            out.push(ComponentInstance { name: c.name.name.clone(), component: cid, args, span: c.span });
        }
        out
    }

    fn check_inits(&mut self) {
        for i in 0..self.sensors.len() {
            let decl = self.sensors[i].decl;
            let Some(init) = decl.init() else { continue };
            let ty = self.sensors[i].ty.unwrap_or(Ty::Error);
            let t =
                self.with_element(SensorId(i as u32), |cx| cx.constant_expr(init, ty, "the initial value of a sensor"));
            self.sensors[i].init = Some(t);
        }
    }

    fn check_actuators(&mut self, decls: &[(&'a ast::Actuator, Ty)]) -> Vec<ActuatorDef> {
        let mut out = Vec::new();
        for (i, (a, ty)) in decls.iter().enumerate() {
            let default = self.constant_expr(&a.default, *ty, "the default of an actuator");
            let kind = if ty.is_blendable() {
                if let Some(h) = a.hold {
                    self.diags.push(
                        Diagnostic::error(
                            Code::NotBlendable,
                            format!("`hold` on continuous actuator `{}`", a.name.name),
                            h,
                            "only for discrete actuators",
                        )
                        .with_help("continuous actuators always keep their value between updates; remove `hold`"),
                    );
                }
                let tau = match &a.tau {
                    Some(t) => self.gain(t),
                    None => TExpr { kind: TExprKind::Real(1.0), ty: Ty::Real, span: a.name.span },
                };
                ActuatorKind::Continuous { tau }
            } else {
                if let Some(t) = &a.tau {
                    let tn = self.type_name(*ty);
                    self.diags.push(
                        Diagnostic::error(
                            Code::NotBlendable,
                            format!("actuator `{}` of type `{tn}` cannot be blended", a.name.name),
                            t.span,
                            "a gain needs a blendable type",
                        )
                        .with_label(a.ty.span, format!("`{tn}` is discrete"))
                        .with_note("discrete actuators take the value of their strongest writer with activation ≥ 0.5")
                        .with_help("remove `tau`, or make the actuator `real`, `vec2` or `vec3`"),
                    );
                }
                ActuatorKind::Discrete { hold: a.hold.is_some() }
            };
            let output = a.output.as_ref().and_then(|o| {
                let port = self.port(o, PortDirection::Out)?;
                let pty = self.env.hir.ports[port.0.index()].ty;
                if pty != *ty && pty != Ty::Error && *ty != Ty::Error {
                    let (an, pn) = (self.type_name(*ty), self.type_name(pty));
                    self.diags.push(
                        Diagnostic::error(
                            Code::TypeMismatch,
                            format!("actuator `{}` is `{an}` but port `{}` takes `{pn}`", a.name.name, o.name.name),
                            o.span,
                            format!("this port takes `{pn}`"),
                        )
                        .with_label(a.ty.span, format!("`{an}`")),
                    );
                }
                Some(port)
            });
            out.push(ActuatorDef {
                name: a.name.name.clone(),
                ty: *ty,
                default,
                kind,
                output,
                prev_depth: self.actuator_prev_depth[i],
                span: a.span,
            });
        }
        out
    }

    /// A gain τ: a constant real in (0, 1].
    fn gain(&mut self, e: &ast::Expr) -> TExpr {
        let t = self.constant_expr(e, Ty::Real, "a gain `tau`");
        if let Some(v) = consts::eval_real(&t, self.env)
            && !(v > 0.0 && v <= 1.0)
        {
            self.diags.push(
                Diagnostic::error(
                    Code::TauOutOfRange,
                    format!("gain `tau` is {v}, outside (0, 1]"),
                    e.span,
                    "out of range",
                )
                .with_note("each step moves the actuator the fraction τ·α of the way to the target")
                .with_help("use a value above 0 and at most 1 (1 = reach the target in one step)"),
            );
        }
        t
    }

    fn check_behavior(&mut self, id: BehaviorId, b: &'a ast::Behavior, actuators: &[ActuatorDef]) -> BehaviorDef {
        self.place = Place::Behavior(id);
        self.scope.clear();
        let mut activation: Option<(TExpr, Span)> = None;
        let mut lets = Vec::new();
        let mut targets: Vec<TargetDef> = Vec::new();
        let mut written: BTreeMap<ActuatorId, Span> = BTreeMap::new();
        self.broken_lets =
            b.broken.iter().filter(|x| x.keyword == "let").filter_map(|x| x.name.clone()).map(|n| n.name).collect();
        for stmt in &b.body {
            match stmt {
                ast::BehaviorStmt::Let(l) => lets.push(self.let_binding(l)),
                ast::BehaviorStmt::Activation(e, span) => {
                    let t = self.activation(e);
                    self.reject_non_finite_constants(&t);
                    if let Some((_, first)) = &activation {
                        self.diags.push(
                            Diagnostic::error(
                                Code::DuplicateName,
                                format!("behavior `{}` has two activations", b.name.name),
                                *span,
                                "second activation",
                            )
                            .with_label(*first, "first activation"),
                        );
                    } else {
                        activation = Some((t, *span));
                    }
                }
                ast::BehaviorStmt::Target(t) => {
                    if let Some(target) = self.target(t, actuators, &mut written) {
                        targets.push(target);
                    }
                }
            }
        }
        let master = b.follows.as_ref().and_then(|path| {
            let span = path.first()?.span.to(path.last()?.span);
            let (part, rest) = path.split_first()?;
            let (behavior, layer) = rest.split_last()?;
            if layer.len() > 1 {
                self.diags.push(
                    Diagnostic::error(
                        Code::UnknownMaster,
                        "a master is named `part.Behavior` or `part.layer.Behavior`",
                        span,
                        "too many parts",
                    )
                    .with_help("masters are behaviors of a sibling agent"),
                );
                return None;
            }
            Some(MasterRef {
                part: part.name.clone(),
                layer: layer.first().map(|l| l.name.clone()),
                behavior: behavior.name.clone(),
                span,
            })
        });
        match (&master, &activation) {
            (Some(m), Some((_, span))) => {
                self.diags.push(
                    Diagnostic::error(
                        Code::SlaveWithActivation,
                        format!("slave behavior `{}` has its own activation", b.name.name),
                        *span,
                        "a slave cannot compute an activation",
                    )
                    .with_label(m.span, "it follows this master")
                    .with_note("a slave takes the final activation of its master in the same tick")
                    .with_help("remove the activation, or remove `follows` to make it an ordinary behavior"),
                );
            }
            // A broken `activation` statement was reported as a syntax error.
            (None, None) if b.follows.is_none() && !ast::has(&b.broken, "activation") => {
                self.diags.push(
                    Diagnostic::error(
                        Code::MissingActivation,
                        format!("behavior `{}` has no activation", b.name.name),
                        b.name.span,
                        "no `activation = ...;`",
                    )
                    .with_help(
                        "give it `activation = <expression in [0, 1]>;`, or make it a slave with `follows part.Master`",
                    ),
                );
            }
            _ => {}
        }
        self.place = Place::Const("a constant");
        self.scope.clear();
        self.broken_lets.clear();
        BehaviorDef {
            name: b.name.name.clone(),
            activation: activation.map(|(t, _)| t),
            master,
            lets,
            targets,
            span: b.span,
        }
    }

    /// An activation: a `real` (ints widen), or a `bool`, which means exactly what
    /// `if cond { 1.0 } else { 0.0 }` means (the same typed expression, so the same code).
    fn activation(&mut self, e: &ast::Expr) -> TExpr {
        let t = self.expr(e);
        if t.ty != Ty::Bool {
            return self.coerce(t, Ty::Real, "an activation");
        }
        let span = t.span;
        let real = |v| TExpr { kind: TExprKind::Real(v), ty: Ty::Real, span };
        TExpr { kind: TExprKind::If(vec![(t, real(1.0))], Box::new(real(0.0))), ty: Ty::Real, span }
    }

    fn target(
        &mut self,
        t: &'a ast::Target,
        actuators: &[ActuatorDef],
        written: &mut BTreeMap<ActuatorId, Span>,
    ) -> Option<TargetDef> {
        let name = &t.actuator.name;
        let Some(&(aid, ty)) = self.actuator_names.get(name) else {
            let value = self.expr(&t.value);
            let _ = value;
            if self.is_broken(name) {
                return None;
            }
            let mut d = if self.sensor_names.contains_key(name) {
                Diagnostic::error(
                    Code::BadTarget,
                    format!("`{name}` is a sensor; behaviors write actuators"),
                    t.actuator.span,
                    "not an actuator",
                )
                .with_help("declare an actuator in this layer and write it; sensors are computed from their definition")
            } else {
                let mut d = Diagnostic::error(
                    Code::UnknownActuator,
                    format!("no actuator `{name}` in this layer"),
                    t.actuator.span,
                    "unknown actuator",
                );
                d = match suggest::help(name, self.actuator_names.keys().map(String::as_str)) {
                    Some(h) => d.with_help(h),
                    None => d.with_help(format!("declare it: `actuator {name}: real = 0.0;`")),
                };
                d
            };
            if self.sensor_names.contains_key(name) {
                d = d.with_note("a behavior can only write actuators of its own layer");
            }
            self.diags.push(d);
            return None;
        };
        if let Some(first) = written.get(&aid) {
            self.diags.push(
                Diagnostic::error(
                    Code::DuplicateTarget,
                    format!("actuator `{name}` is written twice by one behavior"),
                    t.span,
                    "second target",
                )
                .with_label(*first, "first target")
                .with_help("give one target per actuator; combine the values in one expression"),
            );
            return None;
        }
        written.insert(aid, t.span);
        let value = self.expect(&t.value, ty, &format!("the target of `{name}`"));
        self.reject_non_finite_constants(&value);
        let def = &actuators[aid.index()];
        let tau = match (&def.kind, &t.tau) {
            (ActuatorKind::Continuous { .. }, Some(e)) => Some(self.gain(e)),
            (ActuatorKind::Continuous { tau }, None) => Some(tau.clone()),
            (ActuatorKind::Discrete { .. }, Some(e)) => {
                let tn = self.type_name(ty);
                self.diags.push(
                    Diagnostic::error(
                        Code::NotBlendable,
                        format!("`{name}` is a discrete actuator (`{tn}`) and cannot be blended"),
                        e.span,
                        "no gain for discrete actuators",
                    )
                    .with_label(def.span, "declared here")
                    .with_note("discrete actuators take the value of their strongest writer with activation ≥ 0.5")
                    .with_help("remove `tau`"),
                );
                None
            }
            (ActuatorKind::Discrete { .. }, None) => None,
        };
        Some(TargetDef { actuator: aid, value, tau, span: t.span })
    }
}

#[cfg(test)]
mod tests {
    fn generated(activation: &str) -> String {
        let src = format!(
            "hardware {{ in flag: bool; }}\nagent A {{\n    layer main period 12 ms {{\n        input flag = flag;\n        \
             actuator a: real = 0.0;\n        behavior B {{ activation = {activation}; a <- 1.0; }}\n    }}\n}}\n\
             program P {{ root a: A; }}\n"
        );
        let mut memory = crate::loader::MemoryLoader::new([("a.nbh".to_string(), src)]);
        let (checked, code) = crate::build_files(&["a.nbh".into()], &mut memory).unwrap();
        assert!(checked.diagnostics.is_empty(), "{:?}", checked.diagnostics);
        code.unwrap()
    }

    #[test]
    fn a_bool_activation_is_the_if_of_one_and_zero() {
        let plain = generated("flag");
        assert_eq!(plain, generated("if flag { 1.0 } else { 0.0 }"), "the same generated code");
        assert_eq!(generated("!flag"), generated("if !flag { 1.0 } else { 0.0 }"));
        assert_ne!(plain, generated("if flag { 0.5 } else { 0.0 }"), "the comparison sees a difference");
    }
}
