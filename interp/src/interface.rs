//! An interpreted program written against the robot interface (`behaviors/lib/robot.nbh`) as a
//! `DynProgram<robot::Inputs, robot::Outputs>`, so the one adapter that runs every compiled team
//! runs it the same way.
//!
//! The port table is built once per plan: each `in` port's words come from the field of
//! `nbh_runtime::robot::Inputs` of its name (by the projection of `layout.rs`), and each output
//! word a layer writes goes to its field of `Outputs`. Guarantees: a step gives the generated
//! program's outputs bit for bit: the fields no layer writes keep the caller's values, as the
//! generated `step` leaves them; no allocation per step.

use std::sync::Arc;

use nbh_compiler::hir::PortDirection;
use nbh_runtime::ports::PortSchema;
use nbh_runtime::program::DynProgram;
use nbh_runtime::robot::{Inputs, Outputs};
use nbh_runtime::trace::{TraceRecorder, TraceSchema};

use crate::layout::Layout;
use crate::program::{Machine, Plan, Port};
use crate::reflect::{Reflect, Shape, Word};

/// The robot interface's Rust structs.
pub const INTERFACE: (&str, &str) = ("nbh_runtime::robot::Inputs", "nbh_runtime::robot::Outputs");

/// Word pairs between the robot interface's canonical words and a plan's port buffers.
pub struct Table {
    /// `(canonical Inputs word, input buffer word)`.
    inputs: Vec<(u32, u32)>,
    /// `(output buffer word, canonical Outputs word)`, for the words a layer writes.
    outputs: Vec<(u32, u32)>,
}

impl Table {
    /// The table of a program with ports `ports`, of which the output words `written` are
    /// written, or why it is not written against the robot interface.
    pub(crate) fn of(program: &str, layout: &Layout<'_>, ports: &[Port], written: &[usize]) -> Result<Table, String> {
        let on_interface =
            layout.hir().hardware.as_ref().is_some_and(|h| (h.inputs.as_str(), h.outputs.as_str()) == INTERFACE);
        if !on_interface {
            return Err(format!(
                "program `{program}` is not written against the robot interface: its hardware must be the robot \
                 interface's (`use \"behaviors/lib/robot.nbh\";` and no `hardware` block of its own)"
            ));
        }
        let (in_shape, out_shape) = (Inputs::shape(), Outputs::shape());
        let mut inputs = Vec::new();
        let mut outputs = Vec::new();
        for port in ports {
            let (shape, dst) = match port.direction {
                PortDirection::In => (&in_shape, &mut inputs),
                PortDirection::Out => (&out_shape, &mut outputs),
            };
            let Shape::Struct { fields, .. } = shape else { continue };
            let mut canon = 0;
            let mut field = None;
            for (name, s) in fields {
                if *name == port.name {
                    field = Some(s);
                    break;
                }
                canon += s.width();
            }
            let field = field.ok_or_else(|| format!("the robot interface has no port `{}`", port.name))?;
            let (len, element) = match (port.size, field) {
                (Some(n), Shape::Array { len, of }) if n as usize == *len => (*len, &**of),
                (None, Shape::Array { .. }) | (Some(_), _) => {
                    return Err(format!("port `{}` does not have the robot interface's size", port.name));
                }
                (None, s) => (1, s),
            };
            let projection = layout.project(port.ty, element).map_err(|e| format!("port `{}`: {e}", port.name))?;
            for i in 0..len {
                for &(h, c) in &projection {
                    let word = port.offset + i * port.width + h as usize;
                    let canonical = canon + i * element.width() + c as usize;
                    match port.direction {
                        PortDirection::In => dst.push((canonical as u32, word as u32)),
                        PortDirection::Out if written.binary_search(&word).is_ok() => {
                            dst.push((word as u32, canonical as u32))
                        }
                        PortDirection::Out => {}
                    }
                }
            }
        }
        Ok(Table { inputs, outputs })
    }
}

/// An interpreted robot behind the robot interface.
pub struct InterfaceProgram {
    plan: Arc<Plan>,
    machine: Machine,
    canon_in: Vec<Word>,
    canon_out: Vec<Word>,
}

impl InterfaceProgram {
    /// A robot of `plan` in its initial state; `Err` if the program is not written against the
    /// robot interface.
    pub fn new(plan: Arc<Plan>) -> Result<InterfaceProgram, String> {
        plan.interface_table().as_ref().map_err(Clone::clone)?;
        Ok(InterfaceProgram {
            machine: Machine::new(Arc::clone(&plan)),
            plan,
            canon_in: vec![0; Inputs::WIDTH],
            canon_out: vec![0; Outputs::WIDTH],
        })
    }

    pub fn machine(&self) -> &Machine {
        &self.machine
    }
}

impl DynProgram<Inputs, Outputs> for InterfaceProgram {
    fn step(&mut self, inputs: &Inputs, outputs: &mut Outputs, trace: Option<&mut TraceRecorder>) {
        let Ok(table) = self.plan.interface_table() else { return };
        inputs.put(&mut self.canon_in);
        let buffer = self.machine.inputs_mut();
        for &(c, p) in &table.inputs {
            buffer[p as usize] = self.canon_in[c as usize];
        }
        self.machine.step(trace);
        outputs.put(&mut self.canon_out);
        let buffer = self.machine.outputs();
        for &(p, c) in &table.outputs {
            self.canon_out[c as usize] = buffer[p as usize];
        }
        *outputs = Outputs::take(&self.canon_out);
    }

    fn tick(&self) -> u64 {
        self.machine.tick()
    }

    fn faults(&self) -> u64 {
        self.machine.faults()
    }

    fn schema(&self) -> &'static TraceSchema {
        self.machine.plan().schema()
    }

    fn ports(&self) -> &'static [PortSchema] {
        self.machine.plan().port_schema()
    }
}
