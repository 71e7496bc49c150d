//! A part's arguments: which are parameters of the child agent and which bind its mirrors.
//!
//! `part knee: Joint(id = first + 3, mirror target = knee)`: an argument written with `mirror`
//! binds a mirror without a source (`mirror target: real;`) of the child's top layer to an
//! actuator of this agent's lowest layer (`knee`) or of a sibling part (`trunk.legs`,
//! `trunk.skills.legs`); every other argument gives a parameter a value. The old form without
//! `mirror` (`target = knee`) still binds a mirror when the name is one and no parameter, with
//! W0507.
//!
//! Guarantees: every `mirror` argument names an unbound mirror of the child's top layer (E0209
//! otherwise, unless that layer's declaration of it failed to parse) and is bound to a name path
//! (E0209 for an expression); the arguments returned as parameters are the others, for
//! [`crate::check::agents::named_args`].

use crate::check::Env;
use crate::diagnostics::{Code, Diagnostic, Diagnostics};
use crate::hir::*;
use crate::parse::ast;
use crate::suggest;

/// The arguments of `part`, whose agent is `child`, split into parameter arguments and mirror
/// bindings.
pub fn split(
    env: &Env,
    diags: &mut Diagnostics,
    part: &ast::Part,
    child: AgentId,
    child_params: &[(String, Ty)],
    built: &[Option<AgentDef>],
) -> (Vec<ast::NamedArg>, Vec<(String, BindingSource)>) {
    let child_ast = env.g.agents[child.index()];
    let child_name = &child_ast.name.name;
    // The mirrors a parent may bind; unknown while the child is not checked (a part cycle).
    let unbound: Option<Vec<&str>> = built[child.index()].as_ref().map(|def| {
        def.layers.last().map_or(Vec::new(), |top| {
            top.sensors
                .iter()
                .filter(|s| matches!(s.kind, SensorKind::Mirror { actuator: None }))
                .map(|s| s.name.as_str())
                .collect()
        })
    });
    let top_broken = child_ast.layers.last().map_or(&[][..], |l| &l.broken[..]);
    let is_param = |name: &str| child_params.iter().any(|(n, _)| n == name);
    let mut params = Vec::new();
    let mut bindings = Vec::new();
    for arg in &part.args {
        let name = arg.name.name.as_str();
        let is_unbound_mirror = unbound.as_ref().is_some_and(|u| u.contains(&name));
        match arg.mirror {
            None if is_unbound_mirror && !is_param(name) => {
                diags.push(
                    Diagnostic::warning(
                        Code::MirrorBindingWithoutKeyword,
                        format!("argument `{name}` binds a mirror of `{child_name}` but does not say so"),
                        arg.name.span,
                        "binds mirror `".to_string() + name + "`",
                    )
                    .with_help(format!(
                        "write `mirror {name} = {}`: `mirror` marks the arguments that bind mirrors, the others \
                         are parameters",
                        written_path(&arg.value)
                    )),
                );
            }
            // Not checked (a part cycle), or declared by a mirror that failed to parse: reported.
            None if !is_param(name) && (unbound.is_none() || ast::declares(top_broken, &["mirror"], name)) => {
                continue;
            }
            None => {
                params.push(arg.clone());
                continue;
            }
            Some(_) if is_unbound_mirror => {}
            Some(_) => {
                let known = unbound.is_none() || ast::declares(top_broken, &["mirror"], name);
                if !known {
                    diags.push(not_a_mirror(arg, child_name, unbound.as_deref().unwrap_or(&[]), is_param(name)));
                }
                // Reported; as the parameter it names, it is not also missing.
                if is_param(name) {
                    params.push(ast::NamedArg { mirror: None, ..arg.clone() });
                }
                continue;
            }
        }
        let sibling = |part: &ast::Ident, layer: Option<&ast::Ident>, actuator: &ast::Ident| BindingSource::Sibling {
            part: part.name.clone(),
            layer: layer.map(|l| l.name.clone()),
            actuator: actuator.name.clone(),
            span: arg.value.span,
        };
        match crate::check::agents::binding_path(&arg.value).as_deref() {
            Some([actuator]) => bindings.push((name.to_string(), BindingSource::Parent(actuator.name.clone()))),
            Some([part, actuator]) => bindings.push((name.to_string(), sibling(part, None, actuator))),
            Some([part, layer, actuator]) => bindings.push((name.to_string(), sibling(part, Some(layer), actuator))),
            _ => diags.push(
                Diagnostic::error(
                    Code::BadArguments,
                    format!("mirror `{name}` is bound to an expression"),
                    arg.value.span,
                    "not an actuator name",
                )
                .with_help(format!(
                    "bind a mirror to an actuator of this agent's lowest layer (`mirror {name} = actuator`) or of \
                     a sibling part (`mirror {name} = part.actuator`, `mirror {name} = part.layer.actuator`)"
                )),
            ),
        }
    }
    (params, bindings)
}

/// E0209 for `mirror name = ...` where the child has no such mirror to bind.
fn not_a_mirror(arg: &ast::NamedArg, child: &str, unbound: &[&str], is_param: bool) -> Diagnostic {
    let name = &arg.name.name;
    let d = Diagnostic::error(
        Code::BadArguments,
        format!("`{child}` has no mirror `{name}` to bind"),
        arg.name.span,
        "not a mirror of the part's top layer",
    );
    if is_param {
        return d.with_help(format!("`{name}` is a parameter of `{child}`: write `{name} = ...` without `mirror`"));
    }
    match suggest::help(name, unbound.iter().copied()) {
        Some(h) => d.with_help(h),
        None if unbound.is_empty() => d.with_help(format!(
            "the top layer of `{child}` has no mirror without a source (`mirror {name}: T;`) for a part to bind"
        )),
        None => d.with_help(format!(
            "the mirrors a part of `{child}` binds: {}",
            unbound.iter().map(|m| format!("`{m}`")).collect::<Vec<_>>().join(", ")
        )),
    }
}

/// The binding as written, for the help text: `trunk.legs`.
fn written_path(e: &ast::Expr) -> String {
    match crate::check::agents::binding_path(e) {
        Some(path) => path.iter().map(|i| i.name.as_str()).collect::<Vec<_>>().join("."),
        None => "...".to_string(),
    }
}
