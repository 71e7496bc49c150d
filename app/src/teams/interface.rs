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
//! bytes a robot sends over UDP; key from [`SIM_TEAM_SECRET`]).
//!
//! Guarantees: deterministic (seeded noise, logical time); calls the world's noisy sensors in a
//! fixed order (IMU, then camera) and only when due, so a program's results depend only on what it
//! reads; no allocation per tick.

use nbh_hal::body::Side;
use nbh_net::team::{MAX_PLAYER, Receiver, TeamKey, TeamMessage};
use nbh_runtime::ports::{PortDirection, PortSchema, find};
use nbh_runtime::robot::{
    Dive, FieldInfo, Game, GameInfo, Inputs, KickLeg, Localization, MATES, Mate, Outputs, Percept, RobotProgram, Role,
    ServoState, TeamConfig,
};
use nbh_runtime::trace::{TraceRecorder, TraceSchema};
use nbh_runtime::{Pose2, Vec2};
use nbh_sim::network::SIM_TEAM_SECRET;
use nbh_sim::{Kick, Packet, RobotCommand, RobotState};

use super::{Brain, BrainSetup, Hardware, SelfLocalization, ServoBank};

/// A team message every this many ticks (96 ms, about 10 Hz as HL teams send).
const MESSAGE_TICKS: u64 = 8;

/// The interface's ports the adapter serves, each with the program's use of it (`None`: unused).
#[derive(Clone, Copy, Debug, Default)]
struct Schedule {
    servo: Option<PortSchema>,
    goal: Option<PortSchema>,
    imu: Option<PortSchema>,
    ball: Option<PortSchema>,
    ball_velocity: Option<PortSchema>,
    own_goal: Option<PortSchema>,
    opponent_goal: Option<PortSchema>,
    posts: Option<PortSchema>,
    obstacle: Option<PortSchema>,
    localization: Option<PortSchema>,
    game: Option<PortSchema>,
    player_number: Option<PortSchema>,
    field: Option<PortSchema>,
    config: Option<PortSchema>,
    mates: Option<PortSchema>,
    /// The program writes at least one `tell_*` port: it talks to its team.
    tells: bool,
}

impl Schedule {
    fn of(ports: &[PortSchema]) -> Schedule {
        let used = |name: &str, direction| find(ports, name, direction).filter(PortSchema::used);
        let input = |name: &str| used(name, PortDirection::In);
        Schedule {
            servo: input("servo"),
            goal: used("goal", PortDirection::Out).or(used("stiffness", PortDirection::Out)),
            imu: input("imu"),
            ball: input("ball"),
            ball_velocity: input("ball_velocity"),
            own_goal: input("own_goal"),
            opponent_goal: input("opponent_goal"),
            posts: input("posts"),
            obstacle: input("obstacle"),
            localization: input("localization"),
            game: input("game"),
            player_number: input("player_number"),
            field: input("field"),
            config: input("config"),
            mates: input("mates"),
            tells: ports.iter().any(|p| p.direction == PortDirection::Out && p.name.starts_with("tell_") && p.used()),
        }
    }

    /// The bus cycles: on the ticks the servo states are read, or, for a program that only
    /// commands servos, written.
    fn servo_cycle(&self) -> Option<PortSchema> {
        self.servo.or(self.goal)
    }

    fn camera(&self) -> [Option<PortSchema>; 6] {
        [self.ball, self.ball_velocity, self.own_goal, self.opponent_goal, self.posts, self.obstacle]
    }
}

fn due(port: Option<PortSchema>, tick: u64) -> bool {
    port.is_some_and(|p| p.due(tick))
}

/// A received team message is dropped when it arrived this much later than the sender's fastest
/// delivery (far above the simulated network's latency and jitter).
const MAX_MESSAGE_AGE_MS: u32 = 1_000;

/// The team-message receiver of one robot and the newest message of each teammate (by player
/// number − 1, with its sending tick).
#[derive(Clone, Debug, Default)]
struct MateTable {
    /// Made on the first tick, when the robot's team and number are known.
    receiver: Option<Receiver>,
    newest: [Option<(u64, TeamMessage)>; MAX_PLAYER as usize],
}

/// Logical milliseconds of tick `tick` (the simulated robots' shared clock).
fn millis(tick: u64, dt: f64) -> u32 {
    (tick as f64 * dt * 1000.0).round() as u64 as u32
}

impl MateTable {
    /// The receiver of player `number` of team `team` (the simulated network's key).
    fn open(&mut self, team: u8, number: u8) -> &mut Receiver {
        self.receiver.get_or_insert_with(|| {
            let key = TeamKey::derive(SIM_TEAM_SECRET, team).expect("the simulator's team secret is long enough");
            Receiver::new(team, number, key, MAX_MESSAGE_AGE_MS)
        })
    }

    /// Keeps the newest accepted message of each player (its time orders them; whatever the
    /// receiver drops is counted there).
    fn receive(&mut self, now: u64, dt: f64, bytes: &[u8]) {
        let Some(receiver) = self.receiver.as_mut() else { return };
        let Ok(accepted) = receiver.accept(bytes, millis(now, dt)) else { return };
        let m = accepted.message;
        let sent = (f64::from(m.time_ms) / (dt * 1000.0)).round() as u64;
        let slot = &mut self.newest[usize::from(m.player - 1)];
        if slot.is_none_or(|(newest, _)| newest <= sent) {
            *slot = Some((sent, m));
        }
    }

    /// Up to [`MATES`] teammates other than `number`, lowest number first; the rest invalid.
    fn fill(&self, number: u8, tick: u64, dt: f64, mates: &mut [Mate; MATES]) {
        *mates = [Mate::default(); MATES];
        let others = self.newest.iter().enumerate().filter(|(slot, _)| slot + 1 != usize::from(number));
        let known = others.filter_map(|(_, m)| m.as_ref());
        for (mate, (sent, m)) in mates.iter_mut().zip(known) {
            *mate = Mate {
                valid: true,
                number: i64::from(m.player),
                role: match m.role {
                    0 => Role::Striker,
                    1 => Role::Defender,
                    _ => Role::Goalie,
                },
                fallen: m.fallen,
                ball: Vec2::new(f64::from(m.ball[0]), f64::from(m.ball[1])),
                ball_conf: f64::from(m.ball_conf),
                time_to_ball: f64::from(m.time_to_ball),
                pose: Pose2::new(f64::from(m.pose[0]), f64::from(m.pose[1]), f64::from(m.pose[2])),
                age: tick.saturating_sub(*sent) as f64 * dt,
                claim: m.claim,
                utility: f64::from(m.utility),
            };
        }
    }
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
        if s.camera().iter().any(|&p| due(p, n)) || localization_due {
            let seen = hw.vision.frame(hw.world, robot);
            if s.localization.is_some() {
                let localization = self.localization.get_or_insert_with(|| SelfLocalization::new(hw.world));
                let estimate = localization.update(hw.world, robot, Some(&seen));
                if localization_due {
                    inputs.localization = estimate;
                }
            }
            let percept = |p: nbh_sim::Percept| Percept { pos: p.pos, conf: p.conf };
            if due(s.ball, n) {
                inputs.ball = percept(seen.ball);
            }
            if due(s.ball_velocity, n) {
                inputs.ball_velocity = seen.ball_velocity;
            }
            if due(s.own_goal, n) {
                inputs.own_goal = percept(seen.own_goal);
            }
            if due(s.opponent_goal, n) {
                inputs.opponent_goal = percept(seen.opponent_goal);
            }
            if due(s.posts, n) {
                for (slot, p) in inputs.posts.iter_mut().zip(seen.goalposts) {
                    *slot = percept(p);
                }
            }
            if due(s.obstacle, n) {
                inputs.obstacle = percept(seen.obstacle);
            }
        }
        if due(s.game, n) {
            let team_number = hw.world.config().game.team_numbers[state.team.index()];
            inputs.game = game_info(hw.packet, team_number, state.number);
        }
        if due(s.player_number, n) {
            inputs.player_number = i64::from(state.number);
        }
        if due(s.field, n) {
            let f = hw.world.field();
            inputs.field =
                FieldInfo { half_length: f.half_length, half_width: f.half_width, goal_half_width: f.half_goal_width };
        }
        if due(s.config, n) {
            inputs.config = self.config;
        }
        if due(s.mates, n) {
            self.mates.fill(state.number, hw.world.tick(), hw.world.config().dt, &mut inputs.mates);
        }
    }

    /// The team message of this tick, from the program's outputs. The interface has no ports yet
    /// for the pose covariance and the ball velocity: they go out as 0 ("not given").
    fn message(&self, team: u8, number: u8, time_ms: u32) -> TeamMessage {
        let out = &*self.outputs;
        TeamMessage {
            team,
            player: number,
            sequence: self.sequence,
            time_ms,
            role: match out.role {
                Role::Striker => 0,
                Role::Defender => 1,
                Role::Goalie => 2,
            },
            fallen: out.tell_fallen,
            pose: [out.tell_pose.x as f32, out.tell_pose.y as f32, out.tell_pose.theta as f32],
            pose_conf: out.tell_pose_conf as f32,
            ball: [out.tell_ball.x as f32, out.tell_ball.y as f32],
            ball_conf: out.tell_ball_conf as f32,
            time_to_ball: out.tell_time_to_ball.min(999.0) as f32,
            claim: out.tell_claim,
            // A finite number always (the receiver refuses messages with NaN or ∞).
            utility: if out.tell_utility.is_finite() { out.tell_utility.clamp(-1e6, 1e6) as f32 } else { 0.0 },
            ..TeamMessage::default()
        }
    }
}

/// The GameController's newest packet as robot `number` of the team `team_number` reads it.
fn game_info(packet: Option<&Packet>, team_number: u8, number: u8) -> GameInfo {
    let Some(p) = packet else {
        return GameInfo { players: 1, ..GameInfo::default() };
    };
    let ours = p.teams.iter().find(|t| t.team_number == team_number);
    GameInfo {
        state: match p.state {
            nbh_sim::GameState::Initial => Game::Initial,
            nbh_sim::GameState::Ready => Game::Ready,
            nbh_sim::GameState::Set => Game::Set,
            nbh_sim::GameState::Playing => Game::Playing,
            nbh_sim::GameState::Finished => Game::Finished,
        },
        our_kickoff: p.kicking_team == team_number,
        penalized: ours
            .and_then(|t| t.players.get(usize::from(number.saturating_sub(1))))
            .is_some_and(|r| r.penalty != 0),
        players: i64::from(p.players_per_team),
        // The packet lists the team that defends the −x goal first.
        left_side: p.teams[0].team_number == team_number,
    }
}

/// The program's outputs as the world's command.
fn command(out: &Outputs) -> RobotCommand {
    let leg = match out.kick {
        KickLeg::None => None,
        KickLeg::Left => Some(Side::Left),
        KickLeg::Right => Some(Side::Right),
    };
    RobotCommand {
        walk: out.walk,
        kick: leg.map(|leg| Kick { leg, strength: out.kick_strength, yaw: out.kick_yaw }),
        dive: match out.dive {
            Dive::None => None,
            Dive::Left => Some(nbh_sim::Dive::Left),
            Dive::Right => Some(nbh_sim::Dive::Right),
            Dive::Bend => Some(nbh_sim::Dive::Bend),
        },
        gaze: out.gaze,
    }
}

impl Brain for InterfaceBrain {
    fn think(&mut self, hw: &mut Hardware<'_>, robot: usize, trace: Option<&mut TraceRecorder>) -> RobotCommand {
        let Some(state) = hw.world.robot(robot) else { return RobotCommand::default() };
        let tick = hw.world.tick();
        let dt = hw.world.config().dt;
        let team = hw.world.config().game.team_numbers[state.team.index()];
        // The network is drained every tick (a robot's receive thread); `mates` is filled when due.
        self.mates.open(team, state.number);
        while let Some(message) = hw.network.receive(robot, tick) {
            self.mates.receive(tick, dt, &message.bytes);
        }
        self.sense(hw, robot, &state);
        self.program.step(&self.inputs, &mut self.outputs, trace);
        if self.schedule.tells && tick % MESSAGE_TICKS == robot as u64 % MESSAGE_TICKS {
            let key = self.mates.receiver.as_ref().map(Receiver::key);
            let bytes = key.map(|key| self.message(team, state.number, millis(tick, dt)).encode(key));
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
    use nbh_runtime::robot::{Inputs, KickLeg, Lineup, Outputs, Role};
    use nbh_runtime::trace::{TraceRecorder, TraceSchema};
    use nbh_runtime::{Vec2, Vec3};
    use nbh_sim::{Percepts, SimConfig, SimNetwork, World};

    use super::*;
    use crate::teams::{BusMode, Vision};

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
        let mut talker = bench.brain(Box::new(talker)).configured(TeamConfig { solo: true, lineup: Lineup::Field });
        bench.run(&mut talker, 16);
        // The field's size from the world, the variant from the team's name.
        let (field, config) = *seen.lock().expect("seen");
        assert_eq!((field.half_length, field.half_width, field.goal_half_width), (3.0, 2.0, 0.75));
        assert_eq!(config, TeamConfig { solo: true, lineup: Lineup::Field });
        // Robot 0 sends on ticks 0 and 8 to its one teammate.
        assert_eq!(bench.network.stats().queued, 2);
        let mut mates = MateTable::default();
        mates.open(1, 2);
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
