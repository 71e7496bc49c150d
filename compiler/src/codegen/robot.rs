//! One program's [`Ir`] → a module with its `Inputs`, `Outputs`, trace `SCHEMA` and the `Robot`
//! struct that steps one base tick.
//!
//! Guarantees: `Robot::step` runs the static schedule of the IR literally: for every layer due
//! at tick n, physical inputs then `sense` then pushes into the parents' aggregates, bottom-up;
//! then mirror and master copies then `act`, top-down; then physical outputs; then, when
//! tracing, one trace frame for the tick and a row of it per due layer. Straight-line code, no allocation, no dynamic dispatch.
//! `PORTS` lists every hardware port with the period of the layer that uses it (`None`: unused).
//! With `extern hardware`, `Inputs` and `Outputs` are the named Rust structs, and the module
//! holds a function that makes rustc check each port's field and type.

use proc_macro2::{Literal, TokenStream};
use quote::{format_ident, quote};

use super::expr::{rust_type, value};
use super::layer::{columns, struct_name};
use super::names::{ident, instance_field, prefixed, snake};
use crate::hir::*;
use crate::ir::*;

pub fn generate(hir: &Hir, ir: &Ir) -> Result<TokenStream, String> {
    let module = format_ident!("{}", snake(&ir.program));
    let field = |lid: LayerInstId| instance_field(&ir.layers[lid.index()].path);
    let def = |lid: LayerInstId| ir.layer_def(hir, lid);

    let port_fields = |dir: PortDirection| {
        hir.ports
            .iter()
            .filter(move |p| p.direction == dir)
            .map(|p| {
                let (n, t) = (ident(&p.name), rust_type(hir, p.ty));
                match p.size {
                    Some(size) => {
                        let size = Literal::usize_unsuffixed(size as usize);
                        (quote!(pub #n: [#t; #size]), quote!(#n: [::core::default::Default::default(); #size]))
                    }
                    None => (quote!(pub #n: #t), quote!(#n: ::core::default::Default::default())),
                }
            })
            .collect::<Vec<_>>()
    };
    let (in_fields, in_defaults): (Vec<_>, Vec<_>) = port_fields(PortDirection::In).into_iter().unzip();
    let (out_fields, out_defaults): (Vec<_>, Vec<_>) = port_fields(PortDirection::Out).into_iter().unzip();
    let io_types = match &hir.hardware {
        Some(types) => extern_io(hir, types)?,
        None => quote! {
            /// Physical sensors: every `in` port of the `hardware` blocks.
            #[derive(Clone, Copy, Debug, PartialEq)]
            pub struct Inputs { #(#in_fields,)* }

            impl ::core::default::Default for Inputs {
                fn default() -> Self {
                    Self { #(#in_defaults,)* }
                }
            }

            /// Physical actuators: every `out` port of the `hardware` blocks.
            #[derive(Clone, Copy, Debug, PartialEq)]
            pub struct Outputs { #(#out_fields,)* }

            impl ::core::default::Default for Outputs {
                fn default() -> Self {
                    Self { #(#out_defaults,)* }
                }
            }
        },
    };
    let ports = port_schema(hir, ir);

    // Trace schema: one layer entry per layer instance, in instance order.
    let schema_layers = ir.layers.iter().enumerate().map(|(i, l)| {
        let path = &l.path;
        let period = Literal::u32_suffixed(l.period_ticks.min(u32::MAX as u64) as u32);
        let cols = columns(def(LayerInstId(i as u32))).into_iter().map(|(name, kind)| {
            let kind = format_ident!("{}", kind);
            quote!(::nbh_runtime::trace::Column { name: #name, kind: ::nbh_runtime::trace::ColumnKind::#kind })
        });
        quote!(::nbh_runtime::trace::LayerSchema { path: #path, period_ticks: #period, columns: &[#(#cols),*] })
    });
    let program_name = &ir.program;
    let base = Literal::u64_suffixed(ir.base_period_us);

    // Robot fields and constructor.
    let mut fields = Vec::new();
    let mut inits = Vec::new();
    for (i, l) in ir.layers.iter().enumerate() {
        let lid = LayerInstId(i as u32);
        let inst = &ir.instances[l.instance.index()];
        let agent = &hir.agents[inst.agent.index()];
        let (f, s) = (field(lid), struct_name(agent, def(lid)));
        let args = agent.params.iter().zip(&inst.params).map(|((_, t), v)| value(hir, v, *t));
        fields.push(quote!(pub #f: #s));
        inits.push(quote!(#f: #s::new(#(#args),*)));
    }

    let due = |lid: LayerInstId, body: Vec<TokenStream>| -> TokenStream {
        let p = ir.layers[lid.index()].period_ticks;
        if p == 1 {
            quote!(#(#body)*)
        } else {
            let p = Literal::u64_suffixed(p);
            quote!(if n % #p == 0 { #(#body)* })
        }
    };

    let mut sense = Vec::new();
    for &lid in &ir.sense_order {
        let f = field(lid);
        let mut body = Vec::new();
        for b in ir.inputs.iter().filter(|b| b.layer == lid) {
            let s = prefixed("s", &def(lid).sensors[b.item as usize].name);
            let port = ident(&hir.ports[b.port.index()].name);
            body.push(match b.index {
                Some(i) => {
                    let i = Literal::usize_unsuffixed(i as usize);
                    quote!(self.#f.#s = inputs.#port[#i];)
                }
                None => quote!(self.#f.#s = inputs.#port;),
            });
        }
        body.push(quote!(self.#f.sense();));
        for a in ir.aggregates.iter().filter(|a| a.from == lid) {
            let (to, st) = (field(a.to), format_ident!("st{}", a.state.0));
            let s = prefixed("s", &def(lid).sensors[a.sensor.index()].name);
            body.push(quote!(self.#to.#st.push(self.#f.#s);));
        }
        sense.push(due(lid, body));
    }

    let mut act = Vec::new();
    for &lid in &ir.act_order {
        let f = field(lid);
        let mut body = Vec::new();
        for m in ir.mirrors.iter().filter(|m| m.to == lid) {
            let from = field(m.from);
            let a = prefixed("a", &def(m.from).actuators[m.actuator.index()].name);
            let s = prefixed("s", &def(lid).sensors[m.sensor.index()].name);
            body.push(quote!(self.#f.#s = self.#from.#a;));
        }
        for m in ir.masters.iter().filter(|m| m.slave == lid) {
            let from = field(m.master);
            let a = prefixed("alpha", &def(m.master).behaviors[m.master_behavior.index()].name);
            let s = prefixed("master", &def(lid).behaviors[m.slave_behavior.index()].name);
            body.push(quote!(self.#f.#s = self.#from.#a;));
        }
        body.push(quote!(self.#f.act();));
        act.push(due(lid, body));
    }

    let outputs = ir.outputs.iter().map(|b| {
        let f = field(b.layer);
        let a = prefixed("a", &def(b.layer).actuators[b.item as usize].name);
        let port = ident(&hir.ports[b.port.index()].name);
        match b.index {
            Some(i) => {
                let i = Literal::usize_unsuffixed(i as usize);
                quote!(outputs.#port[#i] = self.#f.#a;)
            }
            None => quote!(outputs.#port = self.#f.#a;),
        }
    });

    let records = (0..ir.layers.len()).map(|i| {
        let lid = LayerInstId(i as u32);
        let f = field(lid);
        let i = Literal::usize_unsuffixed(i);
        due(lid, vec![quote!(self.#f.record(frame.row(#i));)])
    });
    let faults = (0..ir.layers.len()).map(|i| {
        let f = field(LayerInstId(i as u32));
        quote!(self.#f.faults.count())
    });
    let doc = format!(
        " Program `{}`: {} agent instances, {} layer instances.",
        ir.program,
        ir.instances.len(),
        ir.layers.len()
    );

    Ok(quote! {
        #[doc = #doc]
        pub mod #module {
            use super::*;

            #io_types

            /// Every hardware port: its direction and the period (base ticks) of the layer that
            /// reads or writes it; `None` for a port no layer uses.
            pub const PORTS: &[::nbh_runtime::ports::PortSchema] = &[#(#ports),*];

            /// What every layer instance records per step.
            pub const SCHEMA: ::nbh_runtime::trace::TraceSchema = ::nbh_runtime::trace::TraceSchema {
                program: #program_name,
                base_period_us: #base,
                layers: &[#(#schema_layers),*],
            };

            pub struct Robot {
                tick: u64,
                #(#fields,)*
            }

            impl Robot {
                pub fn new() -> Self {
                    Self { tick: 0, #(#inits,)* }
                }
            }

            impl ::core::default::Default for Robot {
                fn default() -> Self {
                    Self::new()
                }
            }

            impl ::nbh_runtime::program::Program for Robot {
                type Inputs = Inputs;
                type Outputs = Outputs;
                const SCHEMA: &'static ::nbh_runtime::trace::TraceSchema = &SCHEMA;
                const PORTS: &'static [::nbh_runtime::ports::PortSchema] = PORTS;

                fn step(&mut self, inputs: &Inputs, outputs: &mut Outputs, trace: Option<&mut ::nbh_runtime::trace::TraceRecorder>) {
                    let n = self.tick;
                    // Sense, bottom-up.
                    #(#sense)*
                    // Act, top-down.
                    #(#act)*
                    // Physical actuators.
                    #(#outputs)*
                    if let Some(trace) = trace {
                        let mut frame = trace.frame(n);
                        #(#records)*
                    }
                    self.tick = n + 1;
                }

                fn tick(&self) -> u64 {
                    self.tick
                }

                fn faults(&self) -> u64 {
                    0 #(+ #faults)*
                }
            }
        }
    })
}

/// `extern hardware`: `Inputs` and `Outputs` are the named Rust structs, and a function that is
/// never called makes rustc check that each port is a field of them with the declared type (a
/// field that a layer never copies would otherwise go unchecked).
fn extern_io(hir: &Hir, types: &HardwareTypes) -> Result<TokenStream, String> {
    let path = |p: &str| syn::parse_str::<syn::Path>(p).map_err(|e| format!("bad Rust path `{p}`: {e}"));
    let (inputs, outputs) = (path(&types.inputs)?, path(&types.outputs)?);
    let checks = hir.ports.iter().map(|p| {
        let (n, t) = (ident(&p.name), rust_type(hir, p.ty));
        let side = match p.direction {
            PortDirection::In => quote!(inputs),
            PortDirection::Out => quote!(outputs),
        };
        match p.size {
            Some(size) => {
                let size = Literal::usize_unsuffixed(size as usize);
                quote!(let _: &[#t; #size] = &#side.#n;)
            }
            None => quote!(let _: &#t = &#side.#n;),
        }
    });
    let (in_doc, out_doc) = (
        format!(" Physical sensors: the `extern hardware` blocks' `{}`.", types.inputs),
        format!(" Physical actuators: the `extern hardware` blocks' `{}`.", types.outputs),
    );
    Ok(quote! {
        #[doc = #in_doc]
        pub use #inputs as Inputs;
        #[doc = #out_doc]
        pub use #outputs as Outputs;

        /// Never called: rustc checks here that every port of the `.nbh` is a field of `Inputs` or
        /// `Outputs` with the declared type.
        #[allow(dead_code)]
        fn declared_ports_match(inputs: &Inputs, outputs: &Outputs) {
            #(#checks)*
        }
    })
}

/// One `PortSchema` per port, in declaration order: the period of the layers bound to it (the
/// greatest common divisor when the elements of an array belong to layers of different periods),
/// `None` when no layer instance is.
fn port_schema(hir: &Hir, ir: &Ir) -> Vec<TokenStream> {
    let periods = port_periods(hir, ir);
    hir.ports
        .iter()
        .zip(periods)
        .map(|(p, period)| {
            let name = &p.name;
            let direction = match p.direction {
                PortDirection::In => quote!(In),
                PortDirection::Out => quote!(Out),
            };
            let len = match p.size {
                Some(n) => {
                    let n = Literal::u32_suffixed(n);
                    quote!(::core::option::Option::Some(#n))
                }
                None => quote!(::core::option::Option::None),
            };
            let period = match period {
                0 => quote!(::core::option::Option::None),
                p => {
                    let p = Literal::u32_suffixed(p.min(u64::from(u32::MAX)) as u32);
                    quote!(::core::option::Option::Some(#p))
                }
            };
            quote!(::nbh_runtime::ports::PortSchema {
                name: #name,
                direction: ::nbh_runtime::ports::PortDirection::#direction,
                len: #len,
                period_ticks: #period,
            })
        })
        .collect()
}

/// Per port, the gcd of the periods of the layers bound to it; 0 when none is.
pub(super) fn port_periods(hir: &Hir, ir: &Ir) -> Vec<u64> {
    let mut periods: Vec<u64> = vec![0; hir.ports.len()];
    for b in ir.inputs.iter().chain(&ir.outputs) {
        let p = &mut periods[b.port.index()];
        *p = gcd(*p, ir.layers[b.layer.index()].period_ticks);
    }
    periods
}

/// `gcd(0, p) = p`.
fn gcd(a: u64, b: u64) -> u64 {
    let (mut a, mut b) = (a, b);
    while b != 0 {
        (a, b) = (b, a % b);
    }
    a
}
