//! One robot's program on its own body: the robot process's side of the one adapter. It fills
//! the robot interface's ports with the shared code of `nbh_app::teams::ports` (the schedule, the
//! GameController packet, the mates, the camera ports, the message, the command) and
//! `SelfLocalization::update_body`, from what the body measured ([`BodyFrame`]) and what arrived
//! over UDP: the GameController's control messages and the teammates' signed team messages. It
//! sends the team message and, every `status_period_ms`, a status message to the GameController.
//!
//! Time is the body's tick: a simulated body's ticks are the server's (all robots share them);
//! a real one's are the wall-clock driver's. Team messages carry `tick × base period` in ms.
//!
//! Guarantees: each port is filled only when its layer is due, as in the simulator; at most
//! [`GC_CAP`] control and [`TEAM_CAP`] team datagrams are read per tick (a flood costs bounded
//! work); bad datagrams are counted, never fatal; no allocation per tick.

use std::net::SocketAddr;

use nbh_app::teams::ports::{
    MESSAGE_TICKS, MateTable, Schedule, command, due, field_info, fill_camera, game_info, millis, role_of,
    status_message, team_message,
};
use nbh_app::teams::{BodyState, SelfLocalization};
use nbh_net::gamecontroller::{GAMECONTROLLER_RETURN_PORT, Packet};
use nbh_net::team::{MAX_PLAYER, TeamKey, initial_sequence};
use nbh_net::udp::Endpoint;
use nbh_runtime::Pose2;
use nbh_runtime::robot::{Imu, Inputs, Outputs, RobotProgram, Role, SERVOS, ServoState};
use nbh_runtime::trace::TraceRecorder;
use nbh_sim::{Percepts, RobotCommand};

use crate::sim_link::{WANT_CAMERA, WANT_IMU, WANT_SERVOS};

/// Control datagrams read per tick at most.
pub const GC_CAP: usize = 16;
/// Team datagrams read per tick at most (four teammates at 10 Hz send one every 25 ms).
pub const TEAM_CAP: usize = 64;
/// A teammate is reported silent once its newest message is this old, s.
pub const SILENT_SECONDS: f64 = 2.0;

/// What the body measured for one tick (`None`: not measured this tick).
#[derive(Clone, Copy, Debug, Default)]
pub struct BodyFrame {
    pub tick: u64,
    pub servos: Option<[ServoState; SERVOS]>,
    pub imu: Option<Imu>,
    pub percepts: Option<Percepts>,
    /// The gait's odometry read-out (zero on a body that has none).
    pub odometry: Pose2,
    pub upright: bool,
    /// `None`: the body does not know (the GameController's penalty decides).
    pub on_field: Option<bool>,
}

/// Counters of what the robot heard and said.
#[derive(Clone, Copy, Debug, Default)]
pub struct Heard {
    pub gc_packets: u64,
    pub gc_malformed: u64,
    pub messages_sent: u64,
    pub send_errors: u64,
    /// Status messages sent to the GameController, and sends that failed.
    pub status_sent: u64,
    pub status_errors: u64,
}

/// Where and how often the status messages go.
#[derive(Clone, Copy, Debug)]
struct StatusPlan {
    /// `None`: to the sender of the newest control message, on port 3939.
    to: Option<SocketAddr>,
    /// Base ticks between two messages (≥ 1).
    ticks: u64,
}

pub struct RobotBrain {
    program: RobotProgram,
    inputs: Box<Inputs>,
    outputs: Box<Outputs>,
    schedule: Schedule,
    localization: Option<SelfLocalization>,
    /// The field the robot plays on: the paper's (the robot config has no field key yet).
    field: nbh_sim::field::Field,
    mates: MateTable,
    key: TeamKey,
    team: u8,
    player: u8,
    dt: f64,
    sequence: u32,
    packet: Option<Packet>,
    /// Who sent the newest control message.
    gc_from: Option<SocketAddr>,
    status: StatusPlan,
    /// The tick the camera last saw the ball at, and where (robot frame).
    ball_seen: Option<(u64, nbh_runtime::Vec2)>,
    gc: Endpoint,
    net: Endpoint,
    peers: Vec<SocketAddr>,
    heard: Heard,
    role: Option<Role>,
    /// Per player number − 1: heard at all, and silent now.
    known: [bool; MAX_PLAYER as usize],
    silent: [bool; MAX_PLAYER as usize],
    name: String,
}

impl RobotBrain {
    /// `program` as player `player` of team `team` (GameController number), its team messages
    /// signed with `key`; UDP on `gc` and `net`, messages to `peers`.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        program: RobotProgram,
        team: u8,
        player: u8,
        key: TeamKey,
        gc: Endpoint,
        net: Endpoint,
        peers: Vec<SocketAddr>,
    ) -> RobotBrain {
        let schedule = Schedule::of(program.ports());
        let dt = program.schema().base_period_us as f64 / 1e6;
        RobotBrain {
            program,
            inputs: Box::default(),
            outputs: Box::default(),
            schedule,
            localization: None,
            field: nbh_sim::field::Field::new(&nbh_sim::SimConfig::kid_size().field),
            mates: MateTable::default(),
            key,
            team,
            player,
            dt,
            // Above every number sent before a restart (the receivers' replay windows).
            sequence: initial_sequence(std::time::SystemTime::now()),
            packet: None,
            gc_from: None,
            status: StatusPlan { to: None, ticks: (0.5 / dt).round().max(1.0) as u64 },
            ball_seen: None,
            gc,
            net,
            peers,
            heard: Heard::default(),
            role: None,
            known: [false; MAX_PLAYER as usize],
            silent: [false; MAX_PLAYER as usize],
            name: format!("robot {team}#{player}"),
        }
    }

    /// Sends the status messages to `to` (`None`: to the sender of the newest control message,
    /// on port 3939) every `period_ms` (the config checks its bounds).
    pub fn with_status(mut self, to: Option<SocketAddr>, period_ms: u64) -> RobotBrain {
        let ticks = (period_ms as f64 / 1000.0 / self.dt).round().max(1.0) as u64;
        self.status = StatusPlan { to, ticks };
        self
    }

    pub fn program(&self) -> &RobotProgram {
        &self.program
    }

    pub fn outputs(&self) -> &Outputs {
        &self.outputs
    }

    pub fn heard(&self) -> Heard {
        self.heard
    }

    pub fn mates(&self) -> &MateTable {
        &self.mates
    }

    /// What the program reads at its next tick (`WANT_*` bits).
    pub fn wants(&self) -> u8 {
        let (s, n) = (&self.schedule, self.program.tick());
        let mut wants = 0;
        if due(s.imu, n) {
            wants |= WANT_IMU;
        }
        if s.frame_due(n) {
            wants |= WANT_CAMERA;
        }
        if due(s.servo_cycle(), n) {
            wants |= WANT_SERVOS;
        }
        wants
    }

    /// Reads the network (bounded), fills the due ports from `frame`, runs one tick and sends the
    /// team message when due; the command for the body.
    pub fn tick(&mut self, frame: &BodyFrame, trace: Option<&mut TraceRecorder>) -> RobotCommand {
        let tick = frame.tick;
        self.receive(tick);
        self.sense(frame);
        self.program.step(&self.inputs, &mut self.outputs, trace);
        if self.schedule.tells && tick % MESSAGE_TICKS == u64::from(self.player) % MESSAGE_TICKS {
            self.tell(tick);
        }
        // Staggered by player, like the team messages, so a team's robots do not send at once.
        if tick % self.status.ticks == u64::from(self.player) % self.status.ticks {
            self.send_status(tick, frame);
        }
        self.report(tick);
        command(&self.outputs)
    }

    fn receive(&mut self, tick: u64) {
        let (packet, from, heard) = (&mut self.packet, &mut self.gc_from, &mut self.heard);
        self.gc.drain(GC_CAP, |bytes, sender| match Packet::decode(bytes) {
            Ok(p) => {
                *packet = Some(p);
                *from = Some(sender);
                heard.gc_packets += 1;
            }
            Err(_) => heard.gc_malformed += 1,
        });
        let key = &self.key;
        self.mates.open(self.team, self.player, || key.clone());
        let (mates, dt) = (&mut self.mates, self.dt);
        self.net.drain(TEAM_CAP, |bytes, _| mates.receive(tick, dt, bytes));
    }

    fn sense(&mut self, frame: &BodyFrame) {
        let s = self.schedule;
        let n = self.program.tick();
        let inputs = &mut *self.inputs;
        if let Some(servos) = frame.servos.filter(|_| due(s.servo_cycle(), n)) {
            inputs.servo = servos;
        }
        if let Some(imu) = frame.imu.filter(|_| due(s.imu, n)) {
            inputs.imu = imu;
        }
        let game = game_info(self.packet.as_ref(), self.team, self.player);
        if s.frame_due(n) {
            if s.localization.is_some() {
                let body = BodyState {
                    tick: frame.tick,
                    dt: self.dt,
                    odometry: frame.odometry,
                    defends_negative_x: game.left_side,
                    removed: !frame.on_field.unwrap_or(!game.penalized),
                    upright: frame.upright,
                };
                let field = &self.field;
                let localization = self.localization.get_or_insert_with(|| SelfLocalization::on_field(field));
                let estimate = localization.update_body(&body, frame.percepts.as_ref());
                if due(s.localization, n) {
                    inputs.localization = estimate;
                }
            }
            if let Some(seen) = &frame.percepts {
                fill_camera(&s, n, seen, inputs);
                if seen.ball.conf > 0.0 {
                    self.ball_seen = Some((frame.tick, seen.ball.pos));
                }
            }
        }
        if due(s.game, n) {
            inputs.game = game;
        }
        if due(s.player_number, n) {
            inputs.player_number = i64::from(self.player);
        }
        if due(s.field, n) {
            inputs.field = field_info(&self.field);
        }
        if due(s.mates, n) {
            self.mates.fill(self.player, frame.tick, self.dt, &mut inputs.mates);
        }
    }

    fn tell(&mut self, tick: u64) {
        let message = team_message(&self.outputs, self.team, self.player, self.sequence, millis(tick, self.dt));
        let bytes = message.encode(&self.key);
        for peer in &self.peers {
            match self.net.send_to(&bytes, *peer) {
                Ok(_) => self.heard.messages_sent += 1,
                // A refused send (a full buffer, nobody listening yet) is UDP's loss.
                Err(_) => self.heard.send_errors += 1,
            }
        }
        self.sequence = self.sequence.wrapping_add(1);
    }

    /// The status message to the GameController: what the program tells its team when it tells
    /// one (its pose and fallen flag), else the localization's pose and the body's uprightness;
    /// the ball as the camera last saw it. Sent to the configured address, or to the sender of
    /// the newest control message on port 3939; before any control message, to nobody.
    fn send_status(&mut self, tick: u64, frame: &BodyFrame) {
        let to = self.status.to.or_else(|| self.gc_from.map(|a| SocketAddr::new(a.ip(), GAMECONTROLLER_RETURN_PORT)));
        let Some(to) = to else { return };
        let (fallen, pose) = if self.schedule.tells {
            (self.outputs.tell_fallen, self.outputs.tell_pose)
        } else {
            (!frame.upright, self.inputs.localization.pose)
        };
        let ball = self.ball_seen.map(|(seen, at)| (at, tick.saturating_sub(seen) as f64 * self.dt));
        let status = status_message(self.team, self.player, fallen, pose, ball);
        match self.gc.send_to(&status.encode(), to) {
            Ok(_) => self.heard.status_sent += 1,
            Err(_) => self.heard.status_errors += 1,
        }
    }

    /// Says when the role changes and when a teammate is first heard, goes silent, or is heard
    /// again (what an operator watches for).
    fn report(&mut self, tick: u64) {
        let t = tick as f64 * self.dt;
        if self.role != Some(self.outputs.role) {
            self.role = Some(self.outputs.role);
            println!("{}: [{t:7.2} s] plays {}", self.name, self.outputs.role.label());
        }
        for number in 1..=MAX_PLAYER {
            let slot = usize::from(number - 1);
            let Some((sent, m)) = self.mates.newest(number) else { continue };
            if !self.known[slot] {
                self.known[slot] = true;
                println!("{}: [{t:7.2} s] hears mate {number} over UDP (plays {})", self.name, role_of(m.role).label());
            }
            let age = tick.saturating_sub(*sent) as f64 * self.dt;
            if age > SILENT_SECONDS && !self.silent[slot] {
                self.silent[slot] = true;
                println!("{}: [{t:7.2} s] mate {number} is silent: its newest message is {age:.1} s old", self.name);
            } else if age <= SILENT_SECONDS && self.silent[slot] {
                self.silent[slot] = false;
                println!("{}: [{t:7.2} s] hears mate {number} again", self.name);
            }
        }
    }
}

impl RobotBrain {
    /// The robot's team defends the −x goal, as the newest control message says.
    pub fn defends_negative_x(&self) -> bool {
        game_info(self.packet.as_ref(), self.team, self.player).left_side
    }

    /// The port the GameController socket is bound to.
    pub fn gc_port(&self) -> std::io::Result<u16> {
        self.gc.local_addr().map(|a| a.port())
    }
}
