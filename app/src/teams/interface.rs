//! The one adapter from the simulator to every program written against the robot interface
//! (`behaviors/lib/robot.nbh`, Rust types `nbh_runtime::robot`).
//!
//! In, each port only on the ticks its program's `PORTS` table says a layer reads it (never for
//! an unused port): the 20 servo states ([`ServoBank`], direct or through the emulated Dynamixel
//! bus, one bus cycle per servo read, sending the goals of the tick before); the IMU; the camera
//! percepts (one frame from the [`Vision`](super::Vision) seam when any camera port or the
//! localization is due); the self-localization fed by that frame and the gait's odometry
//! ([`SelfLocalization`]); the GameController's newest packet and
//! the player number; the field's size (the world's configuration) and the team's variant
//! ([`TeamConfig`], fixed for the game); the teammates' newest [`TeamMessage`]s (the network is drained every tick,
//! as a robot's receive thread would, each datagram checked by `nbh_net`'s [`Receiver`], and the
//! port filled when due). Out: the `RobotCommand` (walk, kick with the program's strength, dive,
//! gaze) every tick, and, for a program that writes any of the `tell_*` ports, a team message
//! every 96 ms with its `role` and `tell_*` outputs, encoded and signed by `nbh_net` (the same
//! bytes a robot sends over UDP; key from [`SIM_TEAM_SECRET`]). What does not depend on the
//! simulator (the schedule, the packet, the mates, the camera ports, the message, the command) is
//! in `ports.rs`, shared with the robot process (`crate::robot`).
//!
//! Guarantees: deterministic (seeded noise, logical time); calls the world's noisy sensors in a
//! fixed order (IMU, then camera) and only when due, so a program's results depend only on what it
//! reads; no allocation per tick.

use nbh_net::team::{Receiver, TeamKey};
use nbh_runtime::robot::{Inputs, Localization, Outputs, RobotProgram, ServoState, TeamConfig};
use nbh_runtime::trace::{TraceRecorder, TraceSchema};
use nbh_sim::network::SIM_TEAM_SECRET;
use nbh_sim::{RobotCommand, RobotState};

use super::ports::{
    MESSAGE_TICKS, MateTable, Schedule, command, due, field_info, fill_camera, game_info, millis, team_message,
};
use super::{Brain, BrainSetup, Hardware, SelfLocalization, ServoBank};

/// The key of team `team` on the simulated network.
fn sim_key(team: u8) -> TeamKey {
    TeamKey::derive(SIM_TEAM_SECRET, team).expect("the simulator's team secret is long enough")
}

/// One robot's program written against the robot interface, on the simulated hardware.
pub struct InterfaceBrain {
    program: RobotProgram,
    inputs: Box<Inputs>,
    outputs: Box<Outputs>,
    schedule: Schedule,
    /// Present when the program reads or commands servos.
    servos: Option<ServoBank>,
    /// Present once a program that reads `localization` has run a tick.
    localization: Option<SelfLocalization>,
    mates: MateTable,
    /// The sequence number of the next team message.
    sequence: u32,
    /// Bus cycles that failed (emulated bus only).
    bus_failures: u64,
    /// The team's variant (the `config` port).
    config: TeamConfig,
}

impl InterfaceBrain {
    /// `program` (in its initial state) on robot `setup.robot`.
    pub fn new(program: RobotProgram, setup: &BrainSetup) -> Result<InterfaceBrain, String> {
        let schedule = Schedule::of(program.ports());
        let servos = match schedule.servo_cycle() {
            Some(cycle) => {
                // A servo's speed is its change over one bus cycle.
                let period = f64::from(cycle.period_ticks.unwrap_or(1));
                Some(ServoBank::new(setup.bus, nbh_runtime::robot::SERVOS, setup.dt * period)?)
            }
            None => None,
        };
        Ok(InterfaceBrain {
            program,
            inputs: Box::default(),
            outputs: Box::default(),
            schedule,
            servos,
            localization: None,
            mates: MateTable::default(),
            sequence: 0,
            bus_failures: 0,
            config: TeamConfig::default(),
        })
    }

    /// The brain of a team variant: `config` is what the program reads on its `config` port.
    pub fn configured(mut self, config: TeamConfig) -> InterfaceBrain {
        self.config = config;
        self
    }

    /// The inputs of the tick about to run, each refreshed only if its layer is due.
    fn sense(&mut self, hw: &mut Hardware<'_>, robot: usize, state: &RobotState) {
        let s = self.schedule;
        let n = self.program.tick();
        let inputs = &mut *self.inputs;

        if let Some(servos) = self.servos.as_mut().filter(|_| due(s.servo_cycle(), n)) {
            // The goals of the last tick go out, the states come back.
            match servos.exchange(&self.outputs.goal, &self.outputs.stiffness) {
                Ok(readings) => {
                    for (slot, r) in inputs.servo.iter_mut().zip(readings) {
                        *slot = ServoState {
                            position: r.position,
                            speed: r.speed,
                            load: r.load,
                            temperature: r.temperature,
                            voltage: r.voltage,
                        };
                    }
                }
                // A bus that fails keeps the last states (the program sees them age); counted.
                Err(_) => self.bus_failures += 1,
            }
        }
        if due(s.imu, n) {
            let imu = hw.world.imu(robot);
            inputs.imu.accel = imu.accel;
            inputs.imu.gyro = imu.gyro;
        }
        let localization_due = due(s.localization, n);
        if s.frame_due(n) {
            let seen = hw.vision.frame(hw.world, robot);
            if s.localization.is_some() {
                let localization = self.localization.get_or_insert_with(|| SelfLocalization::new(hw.world));
                let estimate = localization.update(hw.world, robot, Some(&seen));
                if localization_due {
                    inputs.localization = estimate;
                }
            }
            fill_camera(&s, n, &seen, inputs);
        }
        if due(s.game, n) {
            let team_number = hw.world.config().game.team_numbers[state.team.index()];
            inputs.game = game_info(hw.packet, team_number, state.number);
        }
        if due(s.player_number, n) {
            inputs.player_number = i64::from(state.number);
        }
        if due(s.field, n) {
            inputs.field = field_info(hw.world.field());
        }
        if due(s.config, n) {
            inputs.config = self.config;
        }
        if due(s.mates, n) {
            self.mates.fill(state.number, hw.world.tick(), hw.world.config().dt, &mut inputs.mates);
        }
    }
}

impl Brain for InterfaceBrain {
    fn think(&mut self, hw: &mut Hardware<'_>, robot: usize, trace: Option<&mut TraceRecorder>) -> RobotCommand {
        let Some(state) = hw.world.robot(robot) else { return RobotCommand::default() };
        let tick = hw.world.tick();
        let dt = hw.world.config().dt;
        let team = hw.world.config().game.team_numbers[state.team.index()];
        // The network is drained every tick (a robot's receive thread); `mates` is filled when due.
        self.mates.open(team, state.number, || sim_key(team));
        while let Some(message) = hw.network.receive(robot, tick) {
            self.mates.receive(tick, dt, &message.bytes);
        }
        self.sense(hw, robot, &state);
        self.program.step(&self.inputs, &mut self.outputs, trace);
        if self.schedule.tells && tick % MESSAGE_TICKS == robot as u64 % MESSAGE_TICKS {
            let key = self.mates.receiver.as_ref().map(Receiver::key);
            let bytes = key.map(|key| {
                team_message(&self.outputs, team, state.number, self.sequence, millis(tick, dt)).encode(key)
            });
            // A refused send (queue full) is counted by the network; the next one follows.
            if let Some(bytes) = bytes {
                let _ = hw.network.send(robot, tick, &bytes);
            }
            self.sequence = self.sequence.wrapping_add(1);
        }
        command(&self.outputs)
    }

    fn schema(&self) -> &'static TraceSchema {
        self.program.schema()
    }

    fn role(&self) -> &'static str {
        self.outputs.role.label()
    }

    fn bus_failures(&self) -> u64 {
        self.bus_failures
    }

    fn localization(&self) -> Option<Localization> {
        self.localization.as_ref().map(SelfLocalization::newest)
    }
}

#[cfg(test)]
mod tests {
    use std::sync::{Arc, Mutex};

    use nbh_runtime::ports::{PortDirection, PortSchema};
    use nbh_runtime::program::Program;
    use nbh_runtime::robot::{FieldInfo, Inputs, KickLeg, Lineup, Outputs, Role};
    use nbh_runtime::trace::{TraceRecorder, TraceSchema};
    use nbh_runtime::{Vec2, Vec3};
    use nbh_sim::{Percepts, SimConfig, SimNetwork, World};

    use super::*;
    use crate::teams::{BusMode, Vision};
    use nbh_hal::body::Side;
    use nbh_runtime::ports::find;
    use nbh_runtime::robot::{MATES, Mate};

    /// A camera that counts its frames and reports the count as the ball's x.
    #[derive(Default)]
    struct CountingVision {
        frames: Vec<u64>,
    }

    impl Vision for CountingVision {
        fn frame(&mut self, world: &mut World, _robot: usize) -> Percepts {
            self.frames.push(world.tick());
            let mut seen = Percepts::default();
            seen.ball.pos = Vec2::new(self.frames.len() as f64, 0.0);
            seen.ball.conf = 1.0;
            seen
        }
    }

    const fn port(name: &'static str, direction: PortDirection, period: Option<u32>) -> PortSchema {
        PortSchema { name, direction, len: None, period_ticks: period }
    }

    /// A program with a 24 ms layer that reads `ball` (and 12 ms ones for `imu` and `walk`): it
    /// records the ball it sees each tick and kicks softly, as its outputs say.
    #[derive(Default)]
    struct Recorder {
        tick: u64,
        seen: Arc<Mutex<Vec<f64>>>,
    }

    static SCHEMA: TraceSchema = TraceSchema { program: "Recorder", base_period_us: 12_000, layers: &[] };
    static PORTS: [PortSchema; 4] = [
        port("imu", PortDirection::In, Some(1)),
        port("ball", PortDirection::In, Some(2)),
        port("localization", PortDirection::In, None),
        port("walk", PortDirection::Out, Some(1)),
    ];
    static TELLING: [PortSchema; 4] = [
        port("ball", PortDirection::In, Some(2)),
        port("field", PortDirection::In, Some(4)),
        port("config", PortDirection::In, Some(4)),
        port("tell_ball", PortDirection::Out, Some(4)),
    ];

    impl Program for Recorder {
        type Inputs = Inputs;
        type Outputs = Outputs;
        const SCHEMA: &'static TraceSchema = &SCHEMA;
        const PORTS: &'static [PortSchema] = &PORTS;

        fn step(&mut self, inputs: &Inputs, outputs: &mut Outputs, _: Option<&mut TraceRecorder>) {
            self.seen.lock().expect("seen").push(inputs.ball.pos.x);
            outputs.walk = Vec3::new(0.1, 0.0, 0.0);
            outputs.kick = KickLeg::Right;
            outputs.kick_strength = 0.3;
            outputs.role = Role::Goalie;
            self.tick += 1;
        }
        fn tick(&self) -> u64 {
            self.tick
        }
        fn faults(&self) -> u64 {
            0
        }
    }

    /// A `Recorder` whose ports say it talks to its team (and read the field and the variant,
    /// kept as it saw them last).
    #[derive(Default)]
    struct Talker(Recorder, Arc<Mutex<(FieldInfo, TeamConfig)>>);

    impl Program for Talker {
        type Inputs = Inputs;
        type Outputs = Outputs;
        const SCHEMA: &'static TraceSchema = &SCHEMA;
        const PORTS: &'static [PortSchema] = &TELLING;

        fn step(&mut self, inputs: &Inputs, outputs: &mut Outputs, trace: Option<&mut TraceRecorder>) {
            Program::step(&mut self.0, inputs, outputs, trace);
            *self.1.lock().expect("seen") = (inputs.field, inputs.config);
            outputs.tell_ball = Vec2::new(1.0, 2.0);
            outputs.tell_claim = true;
            outputs.tell_utility = -1.5;
        }
        fn tick(&self) -> u64 {
            self.0.tick
        }
        fn faults(&self) -> u64 {
            0
        }
    }

    struct Bench {
        config: SimConfig,
        world: World,
        network: SimNetwork,
        vision: CountingVision,
    }

    impl Bench {
        fn new() -> Bench {
            let config = SimConfig::kid_size();
            let world = World::new(&config, 1, 2, 0).expect("world");
            let network = SimNetwork::new(&config.network, config.dt, 1, 2, 0);
            Bench { config, world, network, vision: CountingVision::default() }
        }

        fn brain(&self, program: RobotProgram) -> InterfaceBrain {
            let setup = BrainSetup { robot: 0, seed: 1, bus: BusMode::Direct, dt: self.config.dt };
            InterfaceBrain::new(program, &setup).expect("brain")
        }

        /// `ticks` ticks of robot 0; the commands it gave.
        fn run(&mut self, brain: &mut InterfaceBrain, ticks: usize) -> Vec<RobotCommand> {
            let mut commands = Vec::new();
            for _ in 0..ticks {
                let mut hw = Hardware {
                    world: &mut self.world,
                    vision: &mut self.vision,
                    packet: None,
                    network: &mut self.network,
                };
                let command = brain.think(&mut hw, 0, None);
                commands.push(command);
                self.world.step(&[command, RobotCommand::default()]);
            }
            commands
        }
    }

    #[test]
    fn a_port_read_by_a_24_ms_layer_is_refreshed_only_every_second_tick() {
        let mut bench = Bench::new();
        let recorder = Recorder::default();
        let seen = Arc::clone(&recorder.seen);
        let mut brain = bench.brain(Box::new(recorder));
        bench.run(&mut brain, 7);
        assert_eq!(bench.vision.frames, [0, 2, 4, 6], "one camera frame per tick of the 24 ms layer");
        // What the program saw: each frame on its tick and the tick after (its layer's period).
        assert_eq!(*seen.lock().expect("seen"), [1.0, 1.0, 2.0, 2.0, 3.0, 3.0, 4.0]);
        // The unused `localization` is never filled.
        assert_eq!(brain.inputs.localization, Localization::default());
    }

    #[test]
    fn the_command_and_the_role_are_the_programs_outputs() {
        let mut bench = Bench::new();
        let mut brain = bench.brain(Box::new(Recorder::default()));
        let commands = bench.run(&mut brain, 2);
        let kick = commands[1].kick.expect("a kick");
        assert_eq!((kick.leg, kick.strength), (Side::Right, 0.3));
        assert_eq!(commands[1].walk, Vec3::new(0.1, 0.0, 0.0));
        assert_eq!(brain.role(), "goalie");
        assert!(brain.servos.is_none(), "no servo port, no bus");
    }

    #[test]
    fn only_a_program_that_writes_tell_ports_sends_team_messages() {
        let mut bench = Bench::new();
        let mut quiet = bench.brain(Box::new(Recorder::default()));
        bench.run(&mut quiet, 16);
        assert_eq!(bench.network.stats().queued, 0);
        let mut bench = Bench::new();
        let talker = Talker::default();
        let seen = Arc::clone(&talker.1);
        let mut talker = bench.brain(Box::new(talker)).configured(TeamConfig {
            solo: true,
            lineup: Lineup::Field,
            ..TeamConfig::default()
        });
        bench.run(&mut talker, 16);
        // The field's size from the world, the variant from the team's name.
        let (field, config) = *seen.lock().expect("seen");
        assert_eq!((field.half_length, field.half_width, field.goal_half_width), (3.0, 2.0, 0.75));
        assert_eq!(config, TeamConfig { solo: true, lineup: Lineup::Field, ..TeamConfig::default() });
        // Robot 0 sends on ticks 0 and 8 to its one teammate.
        assert_eq!(bench.network.stats().queued, 2);
        let mut mates = MateTable::default();
        mates.open(1, 2, || sim_key(1));
        while let Some(m) = bench.network.receive(1, 100) {
            mates.receive(100, 0.012, &m.bytes);
        }
        assert_eq!(mates.receiver.as_ref().map(|r| r.counts().accepted), Some(2));
        let mut got = [Mate::default(); MATES];
        mates.fill(2, 100, 0.012, &mut got);
        assert!(got[0].valid && !got[1].valid);
        assert_eq!((got[0].number, got[0].role, got[0].ball), (1, Role::Goalie, Vec2::new(1.0, 2.0)));
        // The ball-control claim and its utility travel in the message.
        assert_eq!((got[0].claim, got[0].utility), (true, -1.5));
    }

    #[test]
    fn each_team_of_the_build_reads_its_camera_at_its_player_level_rate() {
        for team in crate::teams::TeamName::all() {
            let mut bench = Bench::new();
            let setup = BrainSetup { robot: 0, seed: 1, bus: BusMode::Direct, dt: bench.config.dt };
            let program = (nbh_behaviors::TEAMS.iter().find(|t| t.name == team.name()).expect("team").new)();
            let ball = find(program.ports(), "ball", PortDirection::In).expect("every team reads the ball");
            assert_eq!(ball.period_ticks, Some(2), "{}: a 24 ms player level", team.name());
            let mut brain = InterfaceBrain::new(program, &setup).expect("brain");
            bench.run(&mut brain, 6);
            assert_eq!(bench.vision.frames, [0, 2, 4], "{}", team.name());
        }
    }
}
