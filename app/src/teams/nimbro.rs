//! The `nimbro` team's adapter: the full robot on the simulated hardware.
//!
//! In: 20 servo states (from [`ServoBank`], direct or through the emulated Dynamixel bus), the
//! IMU, the camera percepts (every second tick, when the player level runs), a
//! self-localization estimate (the true pose in the team's frame plus seeded noise; the vision and
//! localization work replaces it), the GameController's newest packet, and the teammates' newest
//! [`TeamMessage`]s from the simulated WLAN. Out: servo goals and stiffness to the servos; the
//! trunk's gait target, twist, kick and goalie motion to the world; a team message every 96 ms.

use nbh_behaviors::nimbro::nimbro::{Inputs, Outputs, Robot};
use nbh_behaviors::nimbro::{Dive, Game, GameInfo, KickLeg, Localization, Mate, Percept, ServoState};
use nbh_runtime::builtins::wrap_angle;
use nbh_runtime::program::Program;
use nbh_runtime::trace::{TraceRecorder, TraceSchema};
use nbh_runtime::{Pose2, Vec2};
use nbh_sim::rng::Rng;
use nbh_sim::{Kick, RobotCommand, Team};

use super::{Brain, BrainSetup, Hardware, ServoBank, TeamMessage, packet_state};

const JOINTS: usize = 20;
/// Teammates a robot keeps messages of (the program's `mates` port).
const MATES: usize = 4;
/// A team message every this many ticks (96 ms, about 10 Hz as HL teams send).
const MESSAGE_TICKS: u64 = 8;
/// Self-localization noise: position σ (m) and heading σ (rad) per estimate.
const LOC_SIGMA: (f64, f64) = (0.08, 0.04);

pub struct NimbroBrain {
    program: Box<Robot>,
    inputs: Box<Inputs>,
    outputs: Box<Outputs>,
    servos: ServoBank,
    loc_noise: Rng,
    /// Newest message of each teammate by player number − 1, with its sending tick.
    mates: [Option<(u64, TeamMessage)>; 11],
    number: u8,
    team: Team,
    /// Bus cycles that failed (emulated bus only).
    bus_failures: u64,
}

impl NimbroBrain {
    pub fn new(setup: &BrainSetup) -> Result<NimbroBrain, String> {
        Ok(NimbroBrain {
            program: Box::default(),
            inputs: Box::default(),
            outputs: Box::default(),
            servos: ServoBank::new(setup.bus, JOINTS, setup.dt)?,
            loc_noise: Rng::stream(setup.seed, 1000 + setup.robot as u64),
            mates: [None; 11],
            number: 0,
            team: Team::Home,
            bus_failures: 0,
        })
    }
}

fn percept(p: nbh_sim::Percept) -> Percept {
    Percept { pos: p.pos, conf: p.conf }
}

impl Brain for NimbroBrain {
    fn think(&mut self, hw: &mut Hardware<'_>, robot: usize, trace: Option<&mut TraceRecorder>) -> RobotCommand {
        let Some(state) = hw.world.robot(robot) else { return RobotCommand::default() };
        self.number = state.number;
        self.team = state.team;
        let tick = hw.world.tick();
        let dt = hw.world.config().dt;
        let inputs = &mut *self.inputs;

        // Servos: the goals of the last tick went out, the states come back.
        match self.servos.exchange(&self.outputs.goal, &self.outputs.stiffness) {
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
        let imu = hw.world.imu(robot);
        inputs.imu.accel = imu.accel;
        inputs.imu.gyro = imu.gyro;

        // Cameras at the player level's rate (the layer reads them every second tick).
        if self.program.tick().is_multiple_of(2) {
            let seen = hw.vision.frame(hw.world, robot);
            inputs.ball = percept(seen.ball);
            inputs.ball_velocity = seen.ball_velocity;
            inputs.own_goal = percept(seen.own_goal);
            inputs.opponent_goal = percept(seen.opponent_goal);
            for (slot, p) in inputs.posts.iter_mut().zip(seen.goalposts) {
                *slot = percept(p);
            }
            inputs.obstacle = percept(seen.obstacle);
            let sign = hw.world.attack_sign(self.team);
            let p = state.pose;
            let (sx, st) = LOC_SIGMA;
            let up = state.activity.upright();
            inputs.localization = Localization {
                pose: Pose2::new(
                    sign * p.x + self.loc_noise.gauss(sx),
                    sign * p.y + self.loc_noise.gauss(sx),
                    wrap_angle(
                        p.theta + if sign < 0.0 { std::f64::consts::PI } else { 0.0 } + self.loc_noise.gauss(st),
                    ),
                ),
                conf: if up { 0.8 } else { 0.3 },
            };
        }

        // The GameController's newest packet.
        let packet = hw.packet;
        let team_number = hw.world.config().game.team_numbers[self.team.index()];
        inputs.game = GameInfo {
            state: program_game!(packet_state(packet), Game),
            our_kickoff: packet.is_some_and(|p| p.kicking_team == team_number),
            penalized: packet.is_some_and(|p| {
                p.teams
                    .iter()
                    .find(|t| t.team_number == team_number)
                    .and_then(|t| t.players.get(usize::from(self.number.saturating_sub(1))))
                    .is_some_and(|r| r.penalty != 0)
            }),
            players: packet.map_or(1, |p| i64::from(p.players_per_team)),
        };
        inputs.player_number = i64::from(self.number);

        // Teammates: keep each one's newest valid message.
        while let Some(message) = hw.network.receive(robot, tick) {
            if let Ok(m) = TeamMessage::decode(&message.bytes) {
                let slot = usize::from(m.player - 1);
                if self.mates[slot].is_none_or(|(sent, _)| sent <= message.sent) {
                    self.mates[slot] = Some((message.sent, m));
                }
            }
        }
        let mut k = 0;
        for (slot, mate) in self.mates.iter().enumerate() {
            if k == MATES {
                break;
            }
            let Some((sent, m)) = mate else { continue };
            if slot + 1 == usize::from(self.number) {
                continue;
            }
            inputs.mates[k] = Mate {
                valid: true,
                ball: Vec2::new(f64::from(m.ball[0]), f64::from(m.ball[1])),
                ball_conf: f64::from(m.ball_conf),
                age: (tick.saturating_sub(*sent)) as f64 * dt,
                pose: Pose2::new(f64::from(m.pose[0]), f64::from(m.pose[1]), f64::from(m.pose[2])),
                time_to_ball: f64::from(m.time_to_ball),
                striker: m.role == 0,
                keeper: m.role == 2,
                fallen: m.fallen,
            };
            k += 1;
        }

        self.program.step(&self.inputs, &mut self.outputs, trace);
        let out = &*self.outputs;

        if tick % MESSAGE_TICKS == robot as u64 % MESSAGE_TICKS {
            let l = self.inputs.localization;
            let message = TeamMessage {
                player: self.number,
                role: if self.number == 1 {
                    2
                } else if out.striker {
                    0
                } else {
                    1
                },
                fallen: !state.activity.upright(),
                pose: [l.pose.x as f32, l.pose.y as f32, l.pose.theta as f32],
                pose_conf: l.conf as f32,
                ball: [out.team_ball.x as f32, out.team_ball.y as f32],
                ball_conf: out.team_ball_conf as f32,
                time_to_ball: out.time_to_ball.min(999.0) as f32,
            };
            // A refused send (queue full) is counted by the network; the next one follows.
            let _ = hw.network.send(robot, tick, &message.encode());
        }

        let leg = kick_side!(out.kick, KickLeg);
        RobotCommand {
            walk: out.walk,
            kick: leg.map(|leg| Kick { leg, strength: out.kick_strength, yaw: out.kick_yaw }),
            dive: goalie_dive!(out.dive, Dive),
            gaze: out.gaze,
        }
    }

    fn schema(&self) -> &'static TraceSchema {
        <Robot as Program>::SCHEMA
    }

    fn bus_failures(&self) -> u64 {
        self.bus_failures
    }

    fn role(&self) -> &'static str {
        if self.outputs.striker {
            "striker"
        } else if self.number == 1 {
            "goalie"
        } else {
            "defender"
        }
    }
}
