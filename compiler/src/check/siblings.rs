//! Mirrors bound to an actuator of a sibling part: `part leg: Leg(mirror pose = trunk.legs)`.
//!
//! Guarantees (when no error is reported): the sibling is another part of the same parent; the
//! named layer exists in it (without a name, its top layer); the actuator exists in that layer
//! with the mirror's type; that layer has the period of the mirroring layer, so both step
//! together. [`edges`] gives the "acts before" relation these bindings put on the parent's parts;
//! its cycles are reported with the master/slave ones (E0412, `agents.rs`).

use crate::check::Env;
use crate::check::agents::show;
use crate::diagnostics::{Code, Diagnostic, Diagnostics};
use crate::hir::*;
use crate::parse::ast;
use crate::span::Span;
use crate::suggest;

/// The part whose top-layer mirror is bound, with its parent.
pub struct SiblingTarget<'a> {
    pub part: &'a PartDef,
    pub parent: &'a AgentDef,
    /// The top layer of the part's agent (holds the mirror).
    pub top: Option<&'a LayerDef>,
    /// Every checked agent, by [`AgentId`].
    pub agents: &'a [Option<AgentDef>],
    /// The parent's parts and layers whose declaration failed (reported).
    pub broken: &'a std::collections::BTreeSet<String>,
}

/// The binding as written: `part.actuator` or `part.layer.actuator`.
pub struct SiblingSource<'a> {
    pub part: &'a ast::Ident,
    pub layer: Option<&'a ast::Ident>,
    pub actuator: &'a ast::Ident,
    /// The whole binding value.
    pub span: Span,
}

/// Checks one mirror `m` bound by `target.part` to an actuator of a sibling.
pub fn mirror(
    env: &Env,
    diags: &mut Diagnostics,
    m: &ast::Mirror,
    target: &SiblingTarget<'_>,
    source: &SiblingSource<'_>,
) {
    let (part, parent) = (target.part, target.parent);
    let written = match source.layer {
        Some(l) => format!("{}.{}.{}", source.part.name, l.name, source.actuator.name),
        None => format!("{}.{}", source.part.name, source.actuator.name),
    };
    if source.part.name == part.name {
        diags.push(
            Diagnostic::error(
                Code::MirrorNotAbove,
                format!("part `{}` binds its mirror `{}` to its own actuator `{written}`", part.name, m.name.name),
                source.span,
                "the part itself",
            )
            .with_label(m.span, "this mirror")
            .with_note("a part acts after the siblings it mirrors, in the same tick, so it cannot mirror itself")
            .with_help(format!(
                "bind it to an actuator of `{}`'s lowest layer or of another part of `{}`",
                parent.name, parent.name
            )),
        );
        return;
    }
    let Some(sibling) = parent.parts.iter().find(|p| p.name == source.part.name) else {
        if target.broken.contains(&source.part.name) {
            return;
        }
        let others: Vec<&str> = parent.parts.iter().filter(|p| p.name != part.name).map(|p| p.name.as_str()).collect();
        let mut d = Diagnostic::error(
            Code::UnknownLowerSensor,
            format!("`{}` has no part `{}` to mirror", parent.name, source.part.name),
            source.part.span,
            "unknown part",
        );
        d = if let Some(l) = parent.layers.iter().find(|l| l.name == source.part.name) {
            d.with_help(format!(
                "`{}` is a layer of `{}`; bind an actuator of its lowest layer by its name alone: `{} = {}`",
                l.name, parent.name, m.name.name, source.actuator.name
            ))
        } else {
            match suggest::help(&source.part.name, others.iter().copied()) {
                Some(h) => d.with_help(h),
                None if others.is_empty() => {
                    d.with_help(format!("`{}` has no other part; bind an actuator of its lowest layer", parent.name))
                }
                None => d.with_help(format!("the other parts of `{}`: {}", parent.name, others.join(", "))),
            }
        };
        diags.push(d);
        return;
    };
    // Not checked (an error was reported about it).
    let Some(sibling_def) = target.agents.get(sibling.agent.index()).and_then(Option::as_ref) else { return };
    let sibling_ast = env.g.agents[sibling.agent.index()];
    let layer = match source.layer {
        None => sibling_def.layers.last(),
        Some(l) => {
            let found = sibling_def.layers.iter().find(|x| x.name == l.name);
            // A layer that failed to parse was reported.
            if found.is_none() && ast::declares(&sibling_ast.broken, &["layer"], &l.name) {
                return;
            }
            if found.is_none() {
                let mut d = Diagnostic::error(
                    Code::UnknownLowerSensor,
                    format!("part `{}` has no layer `{}`", sibling.name, l.name),
                    l.span,
                    "unknown layer",
                );
                if let Some(h) = suggest::help(&l.name, sibling_def.layers.iter().map(|x| x.name.as_str())) {
                    d = d.with_help(h);
                }
                diags.push(d);
                return;
            }
            found
        }
    };
    let (Some(layer), Some(top)) = (layer, target.top) else { return };
    let Some(actuator) = layer.actuators.iter().find(|a| a.name == source.actuator.name) else {
        let layer_ast = sibling_ast.layers.iter().find(|l| l.name.name == layer.name);
        if layer_ast.is_some_and(|l| ast::declares(&l.broken, &["actuator"], &source.actuator.name)) {
            return;
        }
        let mut d = Diagnostic::error(
            Code::UnknownActuator,
            format!(
                "no actuator `{}` in layer `{}` of part `{}` to mirror",
                source.actuator.name, layer.name, sibling.name
            ),
            source.actuator.span,
            "unknown actuator",
        );
        let elsewhere = sibling_def
            .layers
            .iter()
            .find(|l| !std::ptr::eq(*l, layer) && l.actuators.iter().any(|a| a.name == source.actuator.name));
        d = if layer.sensors.iter().any(|s| s.name == source.actuator.name) {
            d.with_help(format!("`{}` is a sensor there; mirrors read actuators", source.actuator.name))
        } else if let Some(other) = elsewhere {
            d.with_help(format!(
                "`{}` is an actuator of layer `{}`; name the layer: `{} = {}.{}.{}`",
                source.actuator.name, other.name, m.name.name, sibling.name, other.name, source.actuator.name
            ))
        } else {
            match suggest::help(&source.actuator.name, layer.actuators.iter().map(|a| a.name.as_str())) {
                Some(h) => d.with_help(h),
                None => d.with_help(format!("declare `actuator {}` in layer `{}`", source.actuator.name, layer.name)),
            }
        };
        diags.push(d);
        return;
    };
    let mirror_ty = env.g.ty(&m.ty, &mut Diagnostics::new());
    if actuator.ty != mirror_ty && actuator.ty != Ty::Error && mirror_ty != Ty::Error {
        let (an, mn) = (env.hir.type_name(actuator.ty), env.hir.type_name(mirror_ty));
        diags.push(
            Diagnostic::error(
                Code::TypeMismatch,
                format!("mirror `{}` is `{mn}` but actuator `{written}` is `{an}`", m.name.name),
                m.ty.span,
                format!("declared `{mn}`"),
            )
            .with_label(actuator.span, format!("actuator of type `{an}`"))
            .with_label(source.span, format!("bound by part `{}` here", part.name))
            .with_help(format!("declare the mirror as `{an}`")),
        );
    }
    if layer.period_us != top.period_us {
        diags.push(
            Diagnostic::error(
                Code::SiblingPeriodMismatch,
                format!(
                    "mirror `{}` runs every {} but the actuator `{written}` it is bound to every {}",
                    m.name.name,
                    show(top.period_us),
                    show(layer.period_us)
                ),
                source.span,
                "periods differ",
            )
            .with_label(m.span, format!("mirror in layer `{}` ({})", top.name, show(top.period_us)))
            .with_label(actuator.span, format!("actuator of layer `{}` ({})", layer.name, show(layer.period_us)))
            .with_note("a mirror of a sibling takes its value of the same tick, so both layers must step together")
            .with_help("bind it to a sibling layer of the same period, or pass the value through the parent"),
        );
    }
}

/// One "acts before" relation between two parts of a parent, from one sibling binding.
pub struct Edge {
    /// The part whose actuator is mirrored (acts first).
    pub from: usize,
    /// The mirroring part.
    pub to: usize,
    pub span: Span,
    /// `` `left` mirrors `trunk.legs` ``
    pub label: String,
}

/// The edges of every sibling binding of `parent`'s parts (self-bindings and unknown parts are
/// left out: they are reported by [`mirror`]), in part and binding order.
pub fn edges(parent: &AgentDef) -> Vec<Edge> {
    let mut out = Vec::new();
    for (to, part) in parent.parts.iter().enumerate() {
        for (_, source) in &part.bindings {
            let BindingSource::Sibling { part: sibling, layer, actuator, span } = source else { continue };
            let Some(from) = parent.parts.iter().position(|p| p.name == *sibling) else { continue };
            if from == to {
                continue;
            }
            let written = match layer {
                Some(l) => format!("{sibling}.{l}.{actuator}"),
                None => format!("{sibling}.{actuator}"),
            };
            out.push(Edge { from, to, span: *span, label: format!("`{}` mirrors `{written}`", part.name) });
        }
    }
    out
}
