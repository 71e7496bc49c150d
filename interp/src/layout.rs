//! How the interpreter lays out `.nbh` values as words, and how those words meet Rust types.
//!
//! A value of type `ty` is `width(ty)` consecutive [`Word`]s: `real` its bits, `int` its two's
//! complement, `bool` 0 or 1, an enum its variant index in declaration order, `vec2`/`vec3` and
//! `pose2` their components (`x, y[, z | theta]`), a struct its fields in declaration order. So a
//! field of a value is a sub-range of its words, and reading it costs nothing.
//!
//! Guarantees: [`Layout::new`] accepts a checked HIR only if every `extern` type the interpreter
//! knows (`reflect.rs`) agrees with its Rust type: an `extern enum` has the Rust variants in the
//! Rust order (so a variant index is the Rust discriminant, which traces record), an `extern
//! struct` names Rust fields of matching types (any subset, any order); an extern type it does not
//! know is laid out as declared, with the default of a generated type (zeros, the first
//! variant). Values are encoded the way codegen writes them (`codegen::expr::value`, `real`),
//! including its one quirk: a constant real `-0.0` is written as `0.0`.

use nbh_compiler::check::consts::Value;
use nbh_compiler::hir::{Hir, StructId, Ty};

use crate::reflect::{Shape, Word, known_type};

/// One scalar word of a value: how it is traced and how an input file gives it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Scalar {
    Real,
    Int,
    Bool,
    /// A variant index of the enum with this many variants.
    Enum(u32),
}

/// Word pairs `(hir word, canonical Rust word)` that carry a `.nbh` value to a Rust one and back.
pub type Projection = Vec<(u32, u32)>;

/// Widths, field offsets and defaults of every type of one HIR.
pub struct Layout<'h> {
    hir: &'h Hir,
    /// Per struct: its width and the offset of each field.
    structs: Vec<(usize, Vec<usize>)>,
    /// Per struct: the default words (a known extern struct: its Rust default, projected).
    struct_defaults: Vec<Vec<Word>>,
    /// Per enum: the default variant.
    enum_defaults: Vec<Word>,
}

impl<'h> Layout<'h> {
    pub fn new(hir: &'h Hir) -> Result<Layout<'h>, String> {
        let mut layout = Layout { hir, structs: Vec::new(), struct_defaults: Vec::new(), enum_defaults: Vec::new() };
        for e in &hir.enums {
            let mut default = 0;
            if let Some(known) = e.rust_path.as_deref().and_then(known_type) {
                let Shape::Enum { rust, variants } = (known.shape)() else {
                    return Err(format!(
                        "`extern enum {}` names `{}`, which is a struct",
                        e.name,
                        rust_name(&e.rust_path)
                    ));
                };
                if e.variants.iter().map(String::as_str).ne(variants.iter().copied()) {
                    return Err(format!(
                        "`extern enum {}` must list the variants of `{rust}` in their Rust order to be interpreted: \
                         {{ {} }} (it lists {{ {} }})",
                        e.name,
                        variants.join(", "),
                        e.variants.join(", ")
                    ));
                }
                default = (known.default)()[0];
            }
            layout.enum_defaults.push(default);
        }
        // Struct widths in an order where fields come first (structs do not contain themselves).
        let n = hir.structs.len();
        layout.structs = vec![(0, Vec::new()); n];
        let mut done = vec![false; n];
        for s in 0..n {
            layout.size_struct(s, &mut done, 0)?;
        }
        layout.struct_defaults = vec![Vec::new(); n];
        let mut filled = vec![false; n];
        for s in 0..n {
            layout.fill_default(s, &mut filled)?;
        }
        Ok(layout)
    }

    pub fn hir(&self) -> &'h Hir {
        self.hir
    }

    fn size_struct(&mut self, s: usize, done: &mut [bool], depth: usize) -> Result<usize, String> {
        if done[s] {
            return Ok(self.structs[s].0);
        }
        if depth > self.hir.structs.len() {
            return Err(format!("struct `{}` contains itself", self.hir.structs[s].name));
        }
        let mut offsets = Vec::new();
        let mut at = 0;
        for (_, ty) in &self.hir.structs[s].fields {
            offsets.push(at);
            at += match *ty {
                Ty::Struct(id) => self.size_struct(id.index(), done, depth + 1)?,
                t => self.width(t),
            };
        }
        self.structs[s] = (at, offsets);
        done[s] = true;
        Ok(at)
    }

    fn fill_default(&mut self, s: usize, filled: &mut [bool]) -> Result<(), String> {
        if filled[s] {
            return Ok(());
        }
        let def = &self.hir.structs[s];
        let mut words = Vec::with_capacity(self.structs[s].0);
        for (_, ty) in &def.fields {
            if let Ty::Struct(id) = *ty {
                self.fill_default(id.index(), filled)?;
            }
            words.extend(self.default_words(*ty));
        }
        if let Some(known) = def.rust_path.as_deref().and_then(known_type) {
            let projection = self.project(Ty::Struct(StructId(s as u32)), &(known.shape)())?;
            let rust = (known.default)();
            for (h, c) in projection {
                words[h as usize] = rust[c as usize];
            }
        }
        self.struct_defaults[s] = words;
        filled[s] = true;
        Ok(())
    }

    /// Words of a value of type `ty`.
    pub fn width(&self, ty: Ty) -> usize {
        match ty {
            Ty::Bool | Ty::Int | Ty::Real | Ty::Enum(_) => 1,
            Ty::Vec2 => 2,
            Ty::Vec3 | Ty::Pose2 => 3,
            Ty::Struct(id) => self.structs.get(id.index()).map_or(0, |s| s.0),
            Ty::Error => 0,
        }
    }

    /// Offset of field `field` within a value of struct `id`.
    pub fn field_offset(&self, id: StructId, field: u32) -> usize {
        self.structs[id.index()].1[field as usize]
    }

    /// `Default::default()` of `ty`, as generated code has it.
    pub fn default_words(&self, ty: Ty) -> Vec<Word> {
        match ty {
            Ty::Enum(id) => vec![self.enum_defaults[id.index()]],
            Ty::Struct(id) => self.struct_defaults[id.index()].clone(),
            t => vec![0; self.width(t)],
        }
    }

    /// A constant as generated code writes it (`codegen::expr::value`) in the type `ty`.
    pub fn encode(&self, value: &Value, ty: Ty, out: &mut Vec<Word>) {
        match (value, ty) {
            (Value::Bool(b), _) => out.push(u64::from(*b)),
            (Value::Int(i), Ty::Real) => out.push(codegen_real(*i as f64).to_bits()),
            (Value::Int(i), _) => out.push(*i as u64),
            (Value::Real(r), _) => out.push(codegen_real(*r).to_bits()),
            (Value::Vec2(v), _) => out.extend(v.iter().map(|x| codegen_real(*x).to_bits())),
            (Value::Vec3(v) | Value::Pose2(v), _) => out.extend(v.iter().map(|x| codegen_real(*x).to_bits())),
            (Value::Enum(i), _) => out.push(u64::from(*i)),
            (Value::Struct(fields), Ty::Struct(id)) => {
                for ((_, fty), v) in self.hir.structs[id.index()].fields.iter().zip(fields) {
                    self.encode(v, *fty, out);
                }
            }
            // Codegen writes `Default::default()` for anything else.
            _ => out.extend(self.default_words(ty)),
        }
    }

    /// The scalar words of `ty`, in order, each with its name after `prefix` (`.x`, `.pos.y`).
    pub fn scalars(&self, ty: Ty, prefix: &str, out: &mut Vec<(String, Scalar)>) {
        let named = |out: &mut Vec<(String, Scalar)>, names: &[&str]| {
            for n in names {
                out.push((format!("{prefix}.{n}"), Scalar::Real));
            }
        };
        match ty {
            Ty::Real => out.push((prefix.to_string(), Scalar::Real)),
            Ty::Int => out.push((prefix.to_string(), Scalar::Int)),
            Ty::Bool => out.push((prefix.to_string(), Scalar::Bool)),
            Ty::Enum(id) => {
                out.push((prefix.to_string(), Scalar::Enum(self.hir.enums[id.index()].variants.len() as u32)))
            }
            Ty::Vec2 => named(out, &["x", "y"]),
            Ty::Vec3 => named(out, &["x", "y", "z"]),
            Ty::Pose2 => named(out, &["x", "y", "theta"]),
            Ty::Struct(id) => {
                for (f, fty) in &self.hir.structs[id.index()].fields {
                    self.scalars(*fty, &format!("{prefix}.{f}"), out);
                }
            }
            Ty::Error => {}
        }
    }

    /// Where the words of a `.nbh` value of type `ty` sit among the canonical words of the Rust
    /// type `shape`; `Err` says why they do not fit.
    pub fn project(&self, ty: Ty, shape: &Shape) -> Result<Projection, String> {
        let mut out = Vec::new();
        self.project_into(ty, shape, 0, 0, &mut out)?;
        Ok(out)
    }

    fn project_into(&self, ty: Ty, shape: &Shape, at: u32, canon: u32, out: &mut Projection) -> Result<(), String> {
        let mismatch = || {
            format!("the `.nbh` type `{}` does not match the Rust type {}", self.hir.type_name(ty), shape.describe())
        };
        match (ty, shape) {
            (Ty::Real, Shape::Real) | (Ty::Int, Shape::Int) | (Ty::Bool, Shape::Bool) => out.push((at, canon)),
            (Ty::Vec2, Shape::Vec2) => out.extend((0..2).map(|i| (at + i, canon + i))),
            (Ty::Vec3, Shape::Vec3) | (Ty::Pose2, Shape::Pose2) => out.extend((0..3).map(|i| (at + i, canon + i))),
            (Ty::Enum(id), Shape::Enum { rust, variants }) => {
                let e = &self.hir.enums[id.index()];
                if e.rust_path.as_deref() != Some(*rust)
                    || e.variants.iter().map(String::as_str).ne(variants.iter().copied())
                {
                    return Err(format!(
                        "{}: `enum {}` must be `extern enum {} {{ {} }} = \"{rust}\";`",
                        mismatch(),
                        e.name,
                        e.name,
                        variants.join(", ")
                    ));
                }
                out.push((at, canon));
            }
            (Ty::Struct(id), Shape::Struct { rust, fields }) => {
                let s = &self.hir.structs[id.index()];
                if s.rust_path.as_deref() != Some(*rust) {
                    return Err(format!("{}: `struct {}` is not `extern struct ... = \"{rust}\"`", mismatch(), s.name));
                }
                for (i, (name, fty)) in s.fields.iter().enumerate() {
                    let mut c = canon;
                    let mut found = None;
                    for (rname, rshape) in fields {
                        if rname == name {
                            found = Some(rshape);
                            break;
                        }
                        c += rshape.width() as u32;
                    }
                    let Some(rshape) = found else {
                        return Err(format!("`{rust}` has no field `{name}` (declared in `extern struct {}`)", s.name));
                    };
                    let offset = at + self.field_offset(id, i as u32) as u32;
                    self.project_into(*fty, rshape, offset, c, out)
                        .map_err(|e| format!("field `{name}` of `extern struct {}`: {e}", s.name))?;
                }
            }
            _ => return Err(mismatch()),
        }
        Ok(())
    }
}

/// The real generated code holds for the constant `v`: `codegen::expr::real` writes `v.abs()` and
/// negates it when `v` is negative and not zero, so `-0.0` becomes `0.0`; NaN is `f64::NAN`.
pub fn codegen_real(v: f64) -> f64 {
    if v.is_nan() {
        f64::NAN
    } else if v.is_sign_negative() && v != 0.0 {
        -v.abs()
    } else {
        v.abs()
    }
}

fn rust_name(path: &Option<String>) -> &str {
    path.as_deref().unwrap_or("")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn negative_zero_constants_are_written_as_codegen_writes_them() {
        assert_eq!(codegen_real(-0.0).to_bits(), 0.0f64.to_bits());
        assert_eq!(codegen_real(-1.5), -1.5);
        assert_eq!(codegen_real(f64::NEG_INFINITY), f64::NEG_INFINITY);
        assert_eq!(codegen_real(f64::from_bits(0x7ff8_0000_0000_0001)).to_bits(), f64::NAN.to_bits());
    }
}
