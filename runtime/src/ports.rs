//! The port schema of a generated program: for every hardware port, its name, its direction and
//! how often the program reads or writes it.
//!
//! Guarantees: codegen emits one [`PortSchema`] per port of the program's `hardware` blocks, in
//! declaration order. `period_ticks` is `None` exactly when no layer instance of the program
//! connects the port (an unused port); otherwise it is the period, in base ticks, of the layer
//! that reads it (an `in` port) or writes it (an `out` port). The elements of an array port may
//! belong to layers of different periods; then it is the greatest common divisor of those
//! periods, so that refreshing the port on the ticks where [`PortSchema::due`] holds serves every
//! reader. A driver that fills an input only when it is due gives the program exactly what
//! filling it every tick would: a layer copies its physical inputs only on its own ticks.

/// Whether the program reads a port or writes it.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum PortDirection {
    /// A physical sensor (`in`), filled by the plant before a tick.
    In,
    /// A physical actuator (`out`), read by the plant after a tick.
    Out,
}

/// One hardware port as the program uses it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct PortSchema {
    /// The port's name in `.nbh` (the field of `Inputs` or `Outputs`).
    pub name: &'static str,
    pub direction: PortDirection,
    /// `Some(n)` for an array of n ports.
    pub len: Option<u32>,
    /// Period in base ticks of the layer that reads or writes the port; `None`: unused.
    pub period_ticks: Option<u32>,
}

impl PortSchema {
    /// Some layer of the program reads or writes this port.
    pub fn used(&self) -> bool {
        self.period_ticks.is_some()
    }

    /// The program's layer that reads (or writes) the port runs at `tick`: an input must be fresh
    /// for this tick, an output may have changed in it. Never for an unused port.
    pub fn due(&self, tick: u64) -> bool {
        self.period_ticks.is_some_and(|p| tick.is_multiple_of(u64::from(p.max(1))))
    }
}

/// The port named `name` with direction `direction` in `ports`, if the program has it.
pub fn find(ports: &[PortSchema], name: &str, direction: PortDirection) -> Option<PortSchema> {
    ports.iter().copied().find(|p| p.name == name && p.direction == direction)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_port_is_due_on_the_ticks_of_its_layer_and_an_unused_one_never() {
        let ball = PortSchema { name: "ball", direction: PortDirection::In, len: None, period_ticks: Some(2) };
        let due: Vec<u64> = (0..7).filter(|&t| ball.due(t)).collect();
        assert_eq!(due, [0, 2, 4, 6]);
        let unused = PortSchema { period_ticks: None, ..ball };
        assert!(!unused.used());
        assert!((0..100).all(|t| !unused.due(t)));
    }

    #[test]
    fn find_matches_name_and_direction() {
        let ports = [
            PortSchema { name: "a", direction: PortDirection::In, len: None, period_ticks: Some(1) },
            PortSchema { name: "b", direction: PortDirection::Out, len: Some(3), period_ticks: None },
        ];
        assert_eq!(find(&ports, "b", PortDirection::Out).map(|p| p.len), Some(Some(3)));
        assert_eq!(find(&ports, "b", PortDirection::In), None);
        assert_eq!(find(&ports, "c", PortDirection::In), None);
    }
}
