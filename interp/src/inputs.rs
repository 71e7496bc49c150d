//! The physical inputs of `nbh run PATH --inputs FILE` for any program, per port, from a trace
//! file (CSV or MCAP, as nbh writes them: `nbh_runtime::trace::read_trace`).
//!
//! Every scalar word of an `in` port has a column name: the port, the element of an array port,
//! then the fields and components down to one number: `imu.accel.x`, `servo[3].temperature`,
//! `game.state`, `ball.pos.y`, `player_number`. A column of the file (in any layer; the layer's
//! path does not matter) gives that scalar from each of its rows' ticks on, until its next row:
//! a real as it is, an int as a whole number, a bool as 0 or 1, an enum as its variant's index in
//! declaration order. Ports no column names keep their defaults.
//!
//! Guarantees: every problem of the file is found when it is read, before the first tick, and
//! named (the file, the column, the tick, what was expected): an unknown column (with the list
//! of the program's input columns), a column given twice, a value of the wrong type; applying
//! the rows of a tick does not allocate.

use std::path::Path;

use nbh_compiler::hir::PortDirection;
use nbh_runtime::trace::read_trace;

use crate::layout::Scalar;
use crate::program::Plan;
use crate::reflect::Word;

/// One scalar word of an input port.
#[derive(Clone, Debug, PartialEq)]
pub struct InputScalar {
    pub name: String,
    /// Its word in the input buffer.
    pub word: usize,
    pub scalar: Scalar,
}

/// Every scalar of the plan's `in` ports, in buffer order.
pub fn input_scalars(plan: &Plan) -> Vec<InputScalar> {
    let mut out = Vec::new();
    for port in plan.ports().iter().filter(|p| p.direction == PortDirection::In) {
        for e in 0..port.len() {
            let prefix = match port.size {
                Some(_) => format!("{}[{e}]", port.name),
                None => port.name.clone(),
            };
            for (k, (suffix, scalar)) in port.scalars.iter().enumerate() {
                out.push(InputScalar {
                    name: format!("{prefix}{suffix}"),
                    word: port.offset + e * port.width + k,
                    scalar: *scalar,
                });
            }
        }
    }
    out
}

/// One layer of the file: the words its columns set, and its rows.
struct Track {
    words: Vec<usize>,
    ticks: Vec<u64>,
    /// Row-major, already words.
    values: Vec<Word>,
    next: usize,
}

/// The rows of an inputs file, applied tick by tick.
pub struct InputFeed {
    tracks: Vec<Track>,
    columns: usize,
}

impl InputFeed {
    /// Reads `path` for `plan`; `Err` names the file and the first problem.
    pub fn read(path: &Path, plan: &Plan) -> Result<InputFeed, String> {
        let trace = read_trace(path).map_err(|e| e.to_string())?;
        let scalars = input_scalars(plan);
        let file = path.display();
        let mut tracks = Vec::new();
        let mut seen: Vec<&str> = Vec::new();
        let mut columns = 0;
        for layer in &trace.layers {
            let mut words = Vec::new();
            let mut kinds = Vec::new();
            for c in &layer.columns {
                let Some(s) = scalars.iter().find(|s| s.name == c.name) else {
                    return Err(format!(
                        "{file}: column `{}/{}` is no input of program `{}`; its input columns are {}",
                        layer.path,
                        c.name,
                        plan.program(),
                        list(&scalars)
                    ));
                };
                if seen.contains(&c.name.as_str()) {
                    return Err(format!("{file}: input `{}` is given by two columns; keep one", c.name));
                }
                seen.push(&c.name);
                words.push(s.word);
                kinds.push((s.name.as_str(), s.scalar));
            }
            let width = words.len();
            let mut values = Vec::with_capacity(layer.values.len());
            for (r, &tick) in layer.ticks.iter().enumerate() {
                for (k, &(name, scalar)) in kinds.iter().enumerate() {
                    let v = layer.values[r * width + k];
                    values.push(word(v, scalar).map_err(|e| format!("{file}: input `{name}` at tick {tick}: {e}"))?);
                }
            }
            if layer.ticks.windows(2).any(|w| w[0] >= w[1]) {
                return Err(format!("{file}: the rows of layer `{}` are not in ascending tick order", layer.path));
            }
            columns += width;
            tracks.push(Track { words, ticks: layer.ticks.clone(), values, next: 0 });
        }
        Ok(InputFeed { tracks, columns })
    }

    /// Columns the file gives.
    pub fn columns(&self) -> usize {
        self.columns
    }

    /// Writes every row up to tick `tick` that was not applied yet into `buffer` (call with the
    /// ticks in order).
    pub fn apply(&mut self, tick: u64, buffer: &mut [Word]) {
        for t in &mut self.tracks {
            let width = t.words.len();
            while t.next < t.ticks.len() && t.ticks[t.next] <= tick {
                let row = &t.values[t.next * width..(t.next + 1) * width];
                for (&w, &v) in t.words.iter().zip(row) {
                    buffer[w] = v;
                }
                t.next += 1;
            }
        }
    }
}

/// The word of a number given for a scalar, or what is wrong with it.
fn word(v: f64, scalar: Scalar) -> Result<Word, String> {
    let whole = |v: f64| v.is_finite() && v.fract() == 0.0;
    match scalar {
        Scalar::Real => Ok(v.to_bits()),
        Scalar::Int if whole(v) && v.abs() < 9.2e18 => Ok((v as i64) as u64),
        Scalar::Int => Err(format!("an int must be a whole number, not {v}")),
        Scalar::Bool if v == 0.0 || v == 1.0 => Ok(u64::from(v == 1.0)),
        Scalar::Bool => Err(format!("a bool must be 0 or 1, not {v}")),
        Scalar::Enum(n) if whole(v) && v >= 0.0 && v < f64::from(n) => Ok(v as u64),
        Scalar::Enum(n) => Err(format!("an enum must be a variant index from 0 to {}, not {v}", n.saturating_sub(1))),
    }
}

/// The names of `scalars`, shortened when there are many.
fn list(scalars: &[InputScalar]) -> String {
    if scalars.is_empty() {
        return "none (the program reads no input port)".into();
    }
    const SHOWN: usize = 40;
    let names: Vec<&str> = scalars.iter().take(SHOWN).map(|s| s.name.as_str()).collect();
    let more = if scalars.len() > SHOWN { format!(", … ({} in all)", scalars.len()) } else { String::new() };
    format!("{}{more}", names.join(", "))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn values_must_fit_their_scalar() {
        assert_eq!(word(0.25, Scalar::Real), Ok(0.25f64.to_bits()));
        assert_eq!(word(-3.0, Scalar::Int), Ok((-3i64) as u64));
        assert!(word(0.5, Scalar::Int).unwrap_err().contains("whole number"));
        assert!(word(f64::NAN, Scalar::Int).is_err());
        assert_eq!(word(1.0, Scalar::Bool), Ok(1));
        assert!(word(2.0, Scalar::Bool).unwrap_err().contains("0 or 1"));
        assert_eq!(word(2.0, Scalar::Enum(3)), Ok(2));
        assert!(word(3.0, Scalar::Enum(3)).unwrap_err().contains("from 0 to 2"));
    }
}
