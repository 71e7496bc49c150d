//! The body of a robot simulated by `nbh sim-server`: the client side of [`crate::sim_link`].
//!
//! Guarantees: connecting retries for at most [`CONNECT_FOR`]; every wait for the server is
//! bounded ([`SILENCE`]; [`BEFORE_KICK_OFF`] until the first SENSE) and checks the stop flag at least every [`POLL`]; when several SENSE
//! frames are queued (the robot fell behind) only the newest is used and the others are
//! counted, so a robot that stalled catches up at once.

use std::io::Write;
use std::net::{SocketAddr, TcpStream};
use std::time::{Duration, Instant};

use nbh_runtime::robot::{Imu, Outputs, SERVOS, ServoState};
use nbh_sim::RobotCommand;

use super::brain::BodyFrame;
use super::signal;
use crate::sim_link::{Command, FrameReader, Message, Polled, Sense, VERSION};

/// How long a robot tries to reach the server.
pub const CONNECT_FOR: Duration = Duration::from_secs(10);
/// The longest the server may say nothing during the game before the robot gives up.
pub const SILENCE: Duration = Duration::from_secs(15);
/// The longest wait for the first SENSE: the server waits up to `--join-seconds` (at most
/// 600 s) for every robot before the kick-off.
pub const BEFORE_KICK_OFF: Duration = Duration::from_secs(620);
/// The read timeout: how often a waiting robot looks at the stop flag.
pub const POLL: Duration = Duration::from_millis(50);

pub struct SimBody {
    stream: TcpStream,
    frames: FrameReader,
    /// A SENSE has come (the game started).
    started: bool,
    /// The frame being sent (kept: no allocation per tick).
    scratch: Vec<u8>,
    /// SENSE frames dropped because a newer one was queued.
    pub skipped: u64,
}

/// What the server said next.
#[allow(clippy::large_enum_variant)] // on the stack each tick, not boxed: no allocation
pub enum Next {
    Frame(BodyFrame),
    End {
        score: [u8; 2],
        ticks: u64,
    },
    /// Ctrl-C or SIGTERM while waiting.
    Stopped,
}

/// What the server told a robot that joined.
pub struct Welcome {
    pub robot: u8,
    pub players: u8,
    pub base_period_us: u32,
}

impl SimBody {
    /// Connects to `address` as player `player` of team `team`, whose GameController socket
    /// listens on `gc_port` and whose program reads `wants` at its first tick.
    pub fn connect(
        address: SocketAddr,
        team: u8,
        player: u8,
        gc_port: u16,
        wants: u8,
    ) -> Result<(SimBody, Welcome), String> {
        let started = Instant::now();
        let stream = loop {
            match TcpStream::connect_timeout(&address, Duration::from_secs(1)) {
                Ok(s) => break s,
                Err(e) if started.elapsed() < CONNECT_FOR && !signal::stopping() => {
                    let _ = e;
                    std::thread::sleep(Duration::from_millis(100));
                }
                Err(e) => {
                    return Err(format!(
                        "cannot reach the sim server at {address}: {e} (is `nbh sim-server` running?)"
                    ));
                }
            }
        };
        stream.set_nodelay(true).map_err(|e| e.to_string())?;
        stream.set_read_timeout(Some(POLL)).map_err(|e| e.to_string())?;
        stream.set_write_timeout(Some(Duration::from_secs(2))).map_err(|e| e.to_string())?;
        let mut body =
            SimBody { stream, frames: FrameReader::default(), started: false, scratch: Vec::new(), skipped: 0 };
        body.send(&Message::Hello { version: VERSION, team, player, gc_port, wants })?;
        match body.wait()? {
            Some(Message::Welcome { version, robot, players, base_period_us }) if version == VERSION => {
                Ok((body, Welcome { robot, players, base_period_us }))
            }
            Some(Message::Welcome { version, .. }) => {
                Err(format!("the sim server speaks protocol {version}, this robot {VERSION}"))
            }
            Some(Message::Refused { reason }) => Err(format!("the sim server refused this robot: {reason}")),
            Some(other) => Err(format!("the sim server answered the hello with {other:?}")),
            None => Err("stopped while joining".into()),
        }
    }

    fn send(&mut self, message: &Message) -> Result<(), String> {
        message.encode_into(&mut self.scratch);
        self.stream.write_all(&self.scratch).map_err(|e| format!("the sim server connection failed: {e}"))
    }

    /// The next message (bounded by [`SILENCE`], or [`BEFORE_KICK_OFF`] before the first
    /// SENSE); `None` when a stop was asked for.
    fn wait(&mut self) -> Result<Option<Message>, String> {
        let since = Instant::now();
        let bound = if self.started { SILENCE } else { BEFORE_KICK_OFF };
        loop {
            if signal::stopping() {
                return Ok(None);
            }
            match self.frames.poll(&mut self.stream) {
                Ok(Polled::Message(m)) => return Ok(Some(m)),
                Ok(Polled::Closed) => return Err("the sim server closed the connection".into()),
                Ok(Polled::Pending) if since.elapsed() > bound => {
                    return Err(format!("the sim server said nothing for {} s", bound.as_secs()));
                }
                Ok(Polled::Pending) => {}
                Err(e) => return Err(format!("the sim server sent a bad frame: {e}")),
            }
        }
    }

    /// The next tick's sensors (the newest queued), or the end of the game.
    pub fn next(&mut self) -> Result<Next, String> {
        let Some(first) = self.wait()? else { return Ok(Next::Stopped) };
        let mut sense = match first {
            Message::Sense(s) => {
                self.started = true;
                s
            }
            Message::End { score, ticks } => return Ok(Next::End { score, ticks }),
            other => return Err(format!("the sim server sent {other:?} during the game")),
        };
        // Whatever else is already queued: a newer SENSE replaces this one.
        self.stream.set_nonblocking(true).map_err(|e| e.to_string())?;
        let newer = loop {
            match self.frames.poll(&mut self.stream) {
                Ok(Polled::Message(Message::Sense(s))) => {
                    self.skipped += 1;
                    sense = s;
                }
                Ok(Polled::Message(Message::End { score, ticks })) => break Some(Next::End { score, ticks }),
                Ok(Polled::Message(other)) => eprintln!("ignoring an unexpected {other:?} from the sim server"),
                Ok(Polled::Pending) | Ok(Polled::Closed) => break None,
                Err(e) => {
                    self.stream.set_nonblocking(false).map_err(|e| e.to_string())?;
                    return Err(format!("the sim server sent a bad frame: {e}"));
                }
            }
        };
        self.stream.set_nonblocking(false).map_err(|e| e.to_string())?;
        if let Some(end) = newer {
            return Ok(end);
        }
        Ok(Next::Frame(frame(&sense)))
    }

    /// The program's command of tick `tick` and what it reads next.
    pub fn command(&mut self, tick: u64, command: RobotCommand, outputs: &Outputs, wants: u8) -> Result<(), String> {
        let c = Command { tick, command, wants, goals: outputs.goal, stiffness: outputs.stiffness };
        self.send(&Message::Command(c))
    }
}

fn frame(s: &Sense) -> BodyFrame {
    let servos = s.servos.map(|servos| {
        let mut out = [ServoState::default(); SERVOS];
        for (o, s) in out.iter_mut().zip(servos) {
            *o = ServoState {
                position: s.position,
                speed: s.speed,
                load: s.load,
                temperature: s.temperature,
                voltage: s.voltage,
            };
        }
        out
    });
    BodyFrame {
        tick: s.tick,
        servos,
        imu: s.imu.map(|i| Imu { accel: i.accel, gyro: i.gyro }),
        percepts: s.percepts,
        odometry: s.odometry,
        upright: s.upright,
        on_field: Some(s.on_field),
    }
}
