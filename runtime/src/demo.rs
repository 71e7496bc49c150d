//! A small program written by hand in the shape the compiler generates: a player's soccer layer
//! (24 ms) above its body's skills layer (12 ms). Tests, benches, examples and docs/runtime.md
//! use it to exercise the drivers, traces and plots, and it shows codegen how the runtime's pieces
//! fit together.
//!
//! Guarantees: deterministic; zero allocation per tick; follows semantics §6 (sense bottom-up,
//! act top-down) and keeps non-finite values off its physical actuator.

use crate::aggregate::Any;
use crate::arbitration::{Blend, Discrete, clamp_activation, inhibit};
use crate::clock::Tick;
use crate::guard::{FaultCounter, guard_finite};
use crate::program::{Plant, Program};
use crate::timers::ActiveTimer;
use crate::trace::{Column, ColumnKind, LayerSchema, TraceRecorder, TraceSchema};
use crate::value::Vec3;

/// Physical sensors of the demo robot.
#[derive(Clone, Copy, Debug, Default)]
pub struct DemoInputs {
    /// Ball percept confidence in [0, 1].
    pub ball_conf: f64,
    /// Distance to the ball, m.
    pub ball_dist: f64,
    /// Trunk tilt, rad.
    pub tilt: f64,
}

/// Physical actuators of the demo robot.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct DemoOutputs {
    /// Walking velocity sent to the gait (vx, vy, vθ).
    pub walk: Vec3,
    /// Kick trigger.
    pub kick: bool,
}

const fn col(name: &'static str, kind: ColumnKind) -> Column {
    Column { name, kind }
}

/// The demo's trace schema: layer 0 = skills (every tick), layer 1 = soccer (every 2nd tick).
pub static DEMO_SCHEMA: TraceSchema = TraceSchema {
    program: "demo",
    base_period_us: 12_000,
    layers: &[
        LayerSchema {
            path: "player/body/skills",
            period_ticks: 1,
            columns: &[
                col("Walk", ColumnKind::Activation),
                col("Stand", ColumnKind::Activation),
                col("walk.x", ColumnKind::Actuator),
                col("walk.y", ColumnKind::Actuator),
                col("walk.theta", ColumnKind::Actuator),
            ],
        },
        LayerSchema {
            path: "player/soccer",
            period_ticks: 2,
            columns: &[
                col("SearchBall", ColumnKind::Activation),
                col("WalkToBall", ColumnKind::Activation),
                col("KickBall", ColumnKind::Activation),
                col("desired.SearchBall", ColumnKind::DesiredActivation),
                col("desired.WalkToBall", ColumnKind::DesiredActivation),
                col("desired.KickBall", ColumnKind::DesiredActivation),
                col("gait.x", ColumnKind::Actuator),
                col("gait.theta", ColumnKind::Actuator),
                col("kick", ColumnKind::Actuator),
                col("fallen", ColumnKind::Sensor),
            ],
        },
    ],
};

/// `ramp(x, lo, hi)`: 0 below lo, 1 above hi, linear between.
fn ramp(x: f64, lo: f64, hi: f64) -> f64 {
    clamp_activation((x - lo) / (hi - lo))
}

/// The demo program's state: every piece of state is a field (semantics §7).
#[derive(Clone, Debug)]
pub struct DemoProgram {
    tick: u64,
    faults: FaultCounter,
    // soccer layer
    fallen: Any,
    gait: Vec3,
    walk_request: f64,
    kick: bool,
    search_time: ActiveTimer,
    // skills layer
    walk_velocity: Vec3,
}

impl Default for DemoProgram {
    fn default() -> Self {
        Self::new()
    }
}

impl DemoProgram {
    /// The program before its first tick.
    pub fn new() -> Self {
        Self {
            tick: 0,
            faults: FaultCounter::new(),
            fallen: Any::new(false),
            gait: Vec3::zeros(),
            walk_request: 0.0,
            kick: false,
            search_time: ActiveTimer::new(),
            walk_velocity: Vec3::zeros(),
        }
    }

    fn act_soccer(&mut self, inputs: &DemoInputs, trace: Option<&mut TraceRecorder>) {
        const DT: f64 = 0.024;
        let fallen = self.fallen.take();
        let near = ramp(0.6 - inputs.ball_dist, 0.0, 0.4);
        let want_search = clamp_activation(1.0 - ramp(inputs.ball_conf, 0.2, 0.5));
        let want_walk = clamp_activation(ramp(inputs.ball_conf, 0.2, 0.5) * (1.0 - near * 0.5));
        let want_kick = clamp_activation(if fallen { 0.0 } else { near * ramp(inputs.ball_conf, 0.5, 0.8) });
        // priority KickBall > WalkToBall > SearchBall, expanded to transitive edges.
        let kick_a = inhibit(want_kick, &[]);
        let walk_a = inhibit(want_walk, &[want_kick]);
        let search_a = inhibit(want_search, &[want_kick, want_walk]);
        let searching = self.search_time.update(search_a, DT);

        let prev = self.gait;
        let mut next = prev;
        if search_a > 0.0 {
            let turn = if (searching * 0.5).fract() < 0.5 { 0.5 } else { -0.5 };
            next += Vec3::blend_term(prev, 0.4, search_a, Vec3::new(0.0, 0.0, turn));
        }
        if walk_a > 0.0 {
            next += Vec3::blend_term(prev, 0.4, walk_a, Vec3::new((inputs.ball_dist - 0.1).clamp(0.0, 0.3), 0.0, 0.0));
        }
        if kick_a > 0.0 {
            next += Vec3::blend_term(prev, 1.0, kick_a, Vec3::zeros());
        }
        self.gait = next;
        self.walk_request = search_a + walk_a;
        let mut kick = Discrete::new();
        kick.offer(kick_a, true);
        self.kick = kick.resolve_default(false);

        if let Some(rec) = trace {
            let row = rec.row(1, self.tick);
            row.copy_from_slice(&[
                search_a,
                walk_a,
                kick_a,
                want_search,
                want_walk,
                want_kick,
                self.gait.x,
                self.gait.z,
                self.kick as u8 as f64,
                fallen as u8 as f64,
            ]);
        }
    }

    fn act_skills(&mut self, outputs: &mut DemoOutputs, trace: Option<&mut TraceRecorder>) {
        // mirrors of the soccer layer's actuators (sample-and-hold)
        let gait = self.gait;
        let want_walk = clamp_activation(self.walk_request);
        let walk_a = inhibit(want_walk, &[]);
        let stand_a = inhibit(1.0, &[want_walk]);
        let prev = self.walk_velocity;
        let mut next = prev;
        if walk_a > 0.0 {
            next += Vec3::blend_term(prev, 1.0, walk_a, gait);
        }
        if stand_a > 0.0 {
            next += Vec3::blend_term(prev, 0.5, stand_a, Vec3::zeros());
        }
        // physical actuator: a non-finite value never reaches the gait.
        self.walk_velocity = guard_finite(prev, next, &mut self.faults);
        outputs.walk = self.walk_velocity;
        outputs.kick = self.kick;
        if let Some(rec) = trace {
            let row = rec.row(0, self.tick);
            let v = self.walk_velocity;
            row.copy_from_slice(&[walk_a, stand_a, v.x, v.y, v.z]);
        }
    }
}

impl Program for DemoProgram {
    type Inputs = DemoInputs;
    type Outputs = DemoOutputs;
    const SCHEMA: &'static TraceSchema = &DEMO_SCHEMA;

    fn step(&mut self, inputs: &DemoInputs, outputs: &mut DemoOutputs, mut trace: Option<&mut TraceRecorder>) {
        let now = Tick::new(self.tick, DEMO_SCHEMA.base_period_us);
        let soccer_due = now.is_due(2);
        // sense, bottom-up: skills every tick feeds the soccer layer's aggregate
        self.fallen.push(inputs.tilt.abs() > 0.8);
        // act, top-down
        if soccer_due {
            self.act_soccer(inputs, trace.as_deref_mut());
        }
        self.act_skills(outputs, trace);
        self.tick += 1;
    }

    fn tick(&self) -> u64 {
        self.tick
    }

    fn faults(&self) -> u64 {
        self.faults.count()
    }
}

/// A scripted world: the ball is lost for 1 s, then seen 2 m away and approached at 0.25 m/s
/// until it is kicked away; `nan_ticks` inject a broken distance reading.
#[derive(Clone, Debug, Default)]
pub struct DemoPlant {
    /// Ticks at which the distance reading is NaN (a sensor fault).
    pub nan_ticks: std::ops::Range<u64>,
    /// The last outputs received.
    pub last: DemoOutputs,
    /// Kicks seen.
    pub kicks: u64,
    dist: f64,
}

impl DemoPlant {
    /// The scripted world with a working distance sensor.
    pub fn new() -> Self {
        Self { nan_ticks: 0..0, last: DemoOutputs::default(), kicks: 0, dist: 2.0 }
    }
}

impl Plant<DemoProgram> for DemoPlant {
    fn sense(&mut self, tick: Tick, inputs: &mut DemoInputs) {
        let t = tick.seconds();
        inputs.ball_conf = if t < 1.0 { 0.0 } else { ramp(t, 1.0, 1.5) };
        inputs.ball_dist = if self.nan_ticks.contains(&tick.index) { f64::NAN } else { self.dist };
        inputs.tilt = 0.0;
    }

    fn actuate(&mut self, _tick: Tick, outputs: &DemoOutputs) {
        self.dist = (self.dist - outputs.walk.x * 0.012).max(0.0);
        if outputs.kick && !self.last.kick {
            self.kicks += 1;
            self.dist += 2.0;
        }
        self.last = *outputs;
    }
}
