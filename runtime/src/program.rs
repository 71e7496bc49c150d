//! The contract between a generated robot program and whatever runs it (drivers, simulator, hal).
//!
//! Guarantees to implementors: a driver calls `step` once per base tick, after filling the inputs
//! through a [`Plant`], and hands the outputs to the plant right after; it never reads the wall
//! clock into the program (all time is logical, [`Tick`]). [`Program::PORTS`] says which ports the
//! program reads and writes, and how often (see [`crate::ports`]), so a plant can fill an input
//! only when the layer that reads it is due. [`DynProgram`] is a program behind a pointer, for
//! drivers that pick one of several programs with the same `Inputs` and `Outputs` at run time.

use crate::clock::Tick;
use crate::ports::PortSchema;
use crate::trace::{TraceRecorder, TraceSchema};

/// A program the compiler generated from `.nbh` (or one written by hand in the same shape).
pub trait Program {
    /// Physical sensors, filled by the hal or the simulator before each tick.
    type Inputs: Default;
    /// Physical actuators, read after each tick.
    type Outputs: Default;
    /// The layers and columns the program records into a trace.
    const SCHEMA: &'static TraceSchema;
    /// Every hardware port with its direction and the period of the layer that uses it, in
    /// declaration order. Programs written by hand without ports keep the empty default.
    const PORTS: &'static [PortSchema] = &[];

    /// Runs one base tick: every layer due at `self.tick()`, sense up then act down. When `trace`
    /// is `Some`, each due layer writes one row into it.
    fn step(&mut self, inputs: &Self::Inputs, outputs: &mut Self::Outputs, trace: Option<&mut TraceRecorder>);

    /// Number of base ticks done (the index of the next tick).
    fn tick(&self) -> u64;

    /// Non-finite actuator values held back so far (see [`crate::guard`]).
    fn faults(&self) -> u64;
}

/// A [`Program`] whose `Inputs` are `I` and `Outputs` are `O`, callable through `dyn` (the
/// constants become methods). Every program is one.
pub trait DynProgram<I, O> {
    /// [`Program::step`].
    fn step(&mut self, inputs: &I, outputs: &mut O, trace: Option<&mut TraceRecorder>);
    /// [`Program::tick`].
    fn tick(&self) -> u64;
    /// [`Program::faults`].
    fn faults(&self) -> u64;
    /// [`Program::SCHEMA`].
    fn schema(&self) -> &'static TraceSchema;
    /// [`Program::PORTS`].
    fn ports(&self) -> &'static [PortSchema];
}

impl<P: Program> DynProgram<P::Inputs, P::Outputs> for P {
    #[inline]
    fn step(&mut self, inputs: &P::Inputs, outputs: &mut P::Outputs, trace: Option<&mut TraceRecorder>) {
        Program::step(self, inputs, outputs, trace);
    }
    fn tick(&self) -> u64 {
        Program::tick(self)
    }
    fn faults(&self) -> u64 {
        Program::faults(self)
    }
    fn schema(&self) -> &'static TraceSchema {
        P::SCHEMA
    }
    fn ports(&self) -> &'static [PortSchema] {
        P::PORTS
    }
}

/// What a program is connected to: the robot through the hal, or the simulator.
pub trait Plant<P: Program + ?Sized> {
    /// Fills the physical sensors for the tick about to run.
    fn sense(&mut self, tick: Tick, inputs: &mut P::Inputs);
    /// Takes the physical actuators the tick produced (sends them to the servos, or the sim).
    fn actuate(&mut self, tick: Tick, outputs: &P::Outputs);
}

/// Runs one tick of `program` against `plant`: sense, step, actuate. Used by both drivers.
#[inline]
pub fn run_tick<P: Program, L: Plant<P>>(
    program: &mut P,
    plant: &mut L,
    inputs: &mut P::Inputs,
    outputs: &mut P::Outputs,
    trace: Option<&mut TraceRecorder>,
) -> Tick {
    let tick = Tick::new(program.tick(), P::SCHEMA.base_period_us);
    plant.sense(tick, inputs);
    program.step(inputs, outputs, trace);
    plant.actuate(tick, outputs);
    tick
}
