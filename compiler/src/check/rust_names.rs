//! Names in the generated Rust: each layer definition becomes a struct named after its agent and
//! layer in CamelCase (`JointServoLayer`, `codegen/layer.rs`), next to the enums and structs of
//! the program under their own names.
//!
//! Guarantees: no two of these names are equal (E0424, at the second layer's name, with the first
//! owner), so code generation, which assumes it, never meets a clash.

use std::collections::BTreeMap;

use crate::check::Env;
use crate::codegen::names::camel;
use crate::diagnostics::{Code, Diagnostic, Diagnostics};
use crate::hir::AgentDef;
use crate::span::Span;

/// Reports every layer whose generated struct name is already taken.
pub fn clashes(env: &Env, diags: &mut Diagnostics, agents: &[Option<AgentDef>]) {
    let mut taken: BTreeMap<String, (String, Span)> = BTreeMap::new();
    for e in &env.hir.enums {
        taken.insert(e.name.clone(), (format!("enum `{}`", e.name), e.span));
    }
    for s in &env.hir.structs {
        taken.insert(s.name.clone(), (format!("struct `{}`", s.name), s.span));
    }
    for (agent, ast) in agents.iter().zip(&env.g.agents) {
        let Some(agent) = agent else { continue };
        let mut names = std::collections::BTreeSet::new();
        for (layer, layer_ast) in agent.layers.iter().zip(&ast.layers) {
            if !names.insert(layer.name.as_str()) {
                continue; // two layers of one name: E0202
            }
            let name = format!("{}{}Layer", camel(&agent.name), camel(&layer.name));
            let what = format!("layer `{}` of agent `{}`", layer.name, agent.name);
            let here = layer_ast.name.span;
            match taken.get(&name) {
                Some((other, first)) => diags.push(
                    Diagnostic::error(
                        Code::RustNameClash,
                        format!("{what} and {other} both become `{name}` in the generated Rust"),
                        here,
                        format!("this layer becomes `{name}`"),
                    )
                    .with_label(*first, format!("{other} is `{name}` too"))
                    .with_note("a layer's Rust struct is named after its agent and layer in CamelCase")
                    .with_help("rename one of them"),
                ),
                None => {
                    taken.insert(name, (what, here));
                }
            }
        }
    }
}
