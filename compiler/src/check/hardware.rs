//! The `hardware` blocks of a compilation as a whole: either codegen generates the program's
//! `Inputs` and `Outputs` from their ports, or they are `extern` and name existing Rust structs.
//!
//! Guarantees: [`types`] returns `Some` only when every `hardware` block is `extern` and names the
//! same two well-formed Rust paths; then codegen uses those structs and emits a check that rustc
//! runs, that each port is a field of them with the declared type. A block that is `extern`
//! without two paths, or has paths without `extern`, is E0101 (one error per block); blocks that
//! disagree (an `extern` one next to a plain one, or two naming different structs) are E0427,
//! reported on the later block with the earlier one as context.

use super::rust_path_shape;
use crate::diagnostics::{Code, Diagnostic, Diagnostics};
use crate::hir::HardwareTypes;
use crate::parse::ast;
use crate::resolve::Globals;

const FORM: &str = "extern hardware { ... } = \"crate::module::Inputs\", \"crate::module::Outputs\";";

/// What a well-formed block says about the program's structs: `None` generated, `Some` these.
type Structs<'a> = Option<(&'a ast::RustPath, &'a ast::RustPath)>;

/// The Rust structs the ports are fields of, when the blocks are `extern` and agree.
pub fn types(g: &Globals, diags: &mut Diagnostics) -> Option<HardwareTypes> {
    let mut first: Option<(&ast::Hardware, Structs)> = None;
    let mut agreed = true;
    for &block in &g.hardware {
        let Some(structs) = well_formed(block, diags) else {
            agreed = false;
            continue;
        };
        let Some((earlier, earlier_structs)) = first else {
            first = Some((block, structs));
            continue;
        };
        let paths = |s: Structs| s.map(|(i, o)| (i.path.clone(), o.path.clone()));
        if paths(earlier_structs) == paths(structs) {
            continue;
        }
        agreed = false;
        let describe = |s: Structs| match s {
            Some((i, o)) => format!("`extern` with `{}` and `{}`", i.path, o.path),
            None => "generated (not `extern`)".to_string(),
        };
        let help = match (earlier_structs, structs) {
            (Some((i, o)), None) | (None, Some((i, o))) => format!(
                "the ports of a plain block would be no field of `{}` or `{}`: declare them in the `extern` block's Rust structs, or make every block plain",
                i.path, o.path
            ),
            _ => "a program has one `Inputs` and one `Outputs`: name the same Rust structs in every `extern hardware` block"
                .to_string(),
        };
        diags.push(
            Diagnostic::error(
                Code::HardwareMismatch,
                "the `hardware` blocks disagree on the program's `Inputs` and `Outputs`",
                block.head,
                format!("this block is {}", describe(structs)),
            )
            .with_label(earlier.head, format!("this one is {}", describe(earlier_structs)))
            .with_help(help),
        );
    }
    let (inputs, outputs) = first?.1?;
    agreed.then(|| HardwareTypes { inputs: inputs.path.clone(), outputs: outputs.path.clone() })
}

/// The block's structs, or `None` (reported) when `extern` and the paths do not go together.
fn well_formed<'a>(block: &'a ast::Hardware, diags: &mut Diagnostics) -> Option<Structs<'a>> {
    let error = |span, message: &str, label: &str, help: String| {
        Diagnostic::error(Code::SyntaxError, message, span, label).with_help(help)
    };
    match (block.is_extern, block.rust_types.as_slice()) {
        (false, []) => Some(None),
        (true, [inputs, outputs]) => {
            rust_path_shape(diags, inputs);
            rust_path_shape(diags, outputs);
            Some(Some((inputs, outputs)))
        }
        (true, []) => {
            diags.push(error(
                block.head,
                "`extern hardware` needs the Rust structs of its inputs and outputs",
                "no `= \"inputs\", \"outputs\"`",
                format!("write `{FORM}`, or remove `extern` to generate them"),
            ));
            None
        }
        (true, paths) => {
            let span = paths[0].span.to(paths[paths.len() - 1].span);
            diags.push(error(
                span,
                &format!("`extern hardware` names two Rust structs, not {}", paths.len()),
                "the inputs' struct, then the outputs'",
                format!("write `{FORM}`"),
            ));
            None
        }
        (false, paths) => {
            diags.push(error(
                paths[0].span,
                "this `hardware` block names Rust structs but is not `extern`",
                "only extern items name Rust types",
                format!("write `{FORM}`, or remove the paths to generate the structs"),
            ));
            None
        }
    }
}
