//! Everything the interpreter does with traces, in one place (the recorder's API is being
//! reworked on another branch; this is the module that meets it): which words of a frame each
//! trace column reads, one row per due layer, the trace layout of a program.
//!
//! Guarantees: the columns, their names and kinds are the generated code's
//! (`nbh_compiler::codegen::trace_columns`, the one name function); a row holds the numbers the
//! generated `record` writes (ints and enums `as i64 as f64`, bools 1 or 0, a target NaN while
//! its behavior's α is not > 0); no allocation per row.

use nbh_compiler::hir::{Hir, LayerDef};
use nbh_compiler::ir::Ir;
use nbh_runtime::trace::{ColumnKind, LayoutLayer, TraceColumn, TraceLayout, TraceRecorder, TraceSchema};

use crate::code::Slot;
use crate::layout::{Layout, Scalar};
use crate::reflect::Word;

/// Where one trace column's number comes from.
#[derive(Clone, Copy, Debug)]
pub enum ColumnSource {
    /// A word of the frame.
    Value { slot: Slot, scalar: Scalar },
    /// A word of a kept target, NaN while the behavior's activation at `alpha` is not > 0.
    Target { alpha: Slot, slot: Slot, scalar: Scalar },
}

/// The sources of a layer's columns, in `codegen::layer::columns` order: activations, desired
/// activations, targets of traced actuators, actuators.
pub fn columns(
    layout: &Layout<'_>,
    layer: &LayerDef,
    alpha: &[Slot],
    desired: &[Slot],
    kept: &[Vec<Option<Slot>>],
    actuators: &[Slot],
) -> Vec<ColumnSource> {
    let scalars = |ty| {
        let mut out = Vec::new();
        layout.scalars(ty, "", &mut out);
        out.into_iter().map(|(_, s)| s).collect::<Vec<_>>()
    };
    let mut cols = Vec::new();
    cols.extend(alpha.iter().map(|&slot| ColumnSource::Value { slot, scalar: Scalar::Real }));
    cols.extend(desired.iter().map(|&slot| ColumnSource::Value { slot, scalar: Scalar::Real }));
    for (j, b) in layer.behaviors.iter().enumerate() {
        for (k, t) in b.targets.iter().enumerate() {
            if let Some(slot) = kept[j][k] {
                for (i, scalar) in scalars(layer.actuators[t.actuator.index()].ty).into_iter().enumerate() {
                    cols.push(ColumnSource::Target { alpha: alpha[j], slot: slot + i as Slot, scalar });
                }
            }
        }
    }
    for (a, &slot) in layer.actuators.iter().zip(actuators) {
        if crate::compile::traced(a.ty) {
            for (i, scalar) in scalars(a.ty).into_iter().enumerate() {
                cols.push(ColumnSource::Value { slot: slot + i as Slot, scalar });
            }
        }
    }
    cols
}

#[inline]
fn number(w: Word, scalar: Scalar) -> f64 {
    match scalar {
        Scalar::Real => f64::from_bits(w),
        Scalar::Int | Scalar::Enum(_) => (w as i64) as f64,
        Scalar::Bool => {
            if w != 0 {
                1.0
            } else {
                0.0
            }
        }
    }
}

/// Writes layer `layer`'s row for tick `tick`: the generated `record(trace.row(layer, tick))`.
#[inline]
pub fn record(trace: &mut TraceRecorder, layer: usize, tick: u64, columns: &[ColumnSource], frame: &[Word]) {
    let row = trace.row(layer, tick);
    if columns.is_empty() {
        return;
    }
    if let Some(row) = row.get_mut(..columns.len()) {
        for (out, c) in row.iter_mut().zip(columns) {
            *out = match *c {
                ColumnSource::Value { slot, scalar } => number(frame[slot as usize], scalar),
                ColumnSource::Target { alpha, slot, scalar } => {
                    if f64::from_bits(frame[alpha as usize]) > 0.0 {
                        number(frame[slot as usize], scalar)
                    } else {
                        f64::NAN
                    }
                }
            };
        }
    }
}

fn kind(name: &str) -> ColumnKind {
    match name {
        "Activation" => ColumnKind::Activation,
        "DesiredActivation" => ColumnKind::DesiredActivation,
        "Target" => ColumnKind::Target,
        "Actuator" => ColumnKind::Actuator,
        _ => ColumnKind::Sensor,
    }
}

/// The trace layout of a program: the generated `SCHEMA`, with owned names.
pub fn layout(hir: &Hir, ir: &Ir) -> TraceLayout {
    let layers = ir
        .layers
        .iter()
        .enumerate()
        .map(|(i, l)| {
            let def = ir.layer_def(hir, nbh_compiler::ir::LayerInstId(i as u32));
            let columns = nbh_compiler::codegen::trace_columns(def)
                .into_iter()
                .map(|(name, k)| TraceColumn { name, kind: kind(k) })
                .collect();
            LayoutLayer { path: l.path.clone(), period_ticks: l.period_ticks.min(u64::from(u32::MAX)) as u32, columns }
        })
        .collect();
    TraceLayout { program: ir.program.clone(), base_period_us: ir.base_period_us, layers }
}

/// `layout` as a `&'static TraceSchema`, for drivers that take one (leaked: call once per loaded
/// program).
pub fn leak_schema(layout: &TraceLayout) -> &'static TraceSchema {
    let leak = |s: &str| -> &'static str { Box::leak(s.to_owned().into_boxed_str()) };
    let layers: Vec<nbh_runtime::trace::LayerSchema> = layout
        .layers
        .iter()
        .map(|l| {
            let columns: Vec<nbh_runtime::trace::Column> =
                l.columns.iter().map(|c| nbh_runtime::trace::Column { name: leak(&c.name), kind: c.kind }).collect();
            nbh_runtime::trace::LayerSchema {
                path: leak(&l.path),
                period_ticks: l.period_ticks,
                columns: Box::leak(columns.into_boxed_slice()),
            }
        })
        .collect();
    Box::leak(Box::new(TraceSchema {
        program: leak(&layout.program),
        base_period_us: layout.base_period_us,
        layers: Box::leak(layers.into_boxed_slice()),
    }))
}
