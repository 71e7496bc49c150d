//! The sim-server protocol: how an `nbh robot` process talks to its simulated body in
//! `nbh sim-server` (docs/robot.md §3). A small versioned binary protocol over TCP on loopback.
//!
//! Framing: every message is a frame `u32 length (little-endian) ‖ body`, the body 1 to
//! [`MAX_FRAME`] bytes; its first byte is the kind. Numbers are little-endian; reals are f64.
//!
//! ```text
//! robot → server  HELLO    1  "NBSS" u16 version u8 team u8 player u16 gc_port u8 wants
//! server → robot  WELCOME  2  u16 version u8 robot u8 players u32 base_period_us
//! server → robot  REFUSED  3  u8 length, UTF-8 reason (at most 200 bytes)
//! server → robot  SENSE    4  u64 tick u8 flags, f64×3 odometry, f64×4 imu, f64×5×20 servos,
//!                             f64×53 percepts
//! robot → server  COMMAND  5  u64 tick f64×3 walk f64 gaze u8 kick f64 strength f64 yaw u8 dive
//!                             u8 wants f64×20 goals f64×20 stiffness
//! server → robot  END      6  u8 home score u8 away score u64 ticks
//! ```
//!
//! `wants` (bits: 1 IMU, 2 camera, 4 servos) says what the robot's program reads at the next tick,
//! so the server draws the world's noisy sensors only when they are read, in the simulator's
//! order (IMU, then camera), as the in-process adapter does. SENSE `flags`: bit 0 IMU present,
//! bit 1 percepts present, bit 2 servos present, bit 3 upright, bit 4 on the field.
//!
//! Guarantees: [`FrameReader`] never buffers more than one frame of [`MAX_FRAME`] bytes and
//! rejects a larger length before reading it; [`Message::decode`] never panics, reads no byte out
//! of bounds, rejects trailing bytes, unknown kinds and codes and non-finite reals, and names what
//! it rejects; `decode(encode(m)) == m`.

use std::fmt;
use std::io::{self, Read};

use nbh_hal::body::Side;
use nbh_runtime::robot::SERVOS;
use nbh_runtime::{Pose2, Vec2, Vec3};
use nbh_sim::{Dive, ImuReading, Kick, Percept, Percepts, RobotCommand};

/// The protocol version this codec speaks.
pub const VERSION: u16 = 1;
/// The largest frame body, bytes (a SENSE is 1,290).
pub const MAX_FRAME: usize = 2048;
/// The longest reason a REFUSED carries, bytes.
pub const MAX_REASON: usize = 200;
const MAGIC: [u8; 4] = *b"NBSS";

/// `wants` bits.
pub const WANT_IMU: u8 = 1;
pub const WANT_CAMERA: u8 = 2;
pub const WANT_SERVOS: u8 = 4;

/// One servo's state as the server's bus reports it.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Servo {
    pub position: f64,
    pub speed: f64,
    pub load: f64,
    pub temperature: f64,
    pub voltage: f64,
}

/// One tick's sensors of one robot.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Sense {
    pub tick: u64,
    pub imu: Option<ImuReading>,
    pub percepts: Option<Percepts>,
    pub servos: Option<[Servo; SERVOS]>,
    /// The gait engine's odometry read-out.
    pub odometry: Pose2,
    pub upright: bool,
    pub on_field: bool,
}

/// One tick's command of one robot, and the servo goals it sends.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Command {
    /// The tick of the SENSE this answers.
    pub tick: u64,
    pub command: RobotCommand,
    /// What the program reads at the next tick (`WANT_*` bits).
    pub wants: u8,
    pub goals: [f64; SERVOS],
    pub stiffness: [f64; SERVOS],
}

/// A message of the protocol. Kept unboxed (a SENSE is 1.3 KB on the stack) so that the
/// per-tick messages are decoded without allocating.
#[derive(Clone, Debug, PartialEq)]
#[allow(clippy::large_enum_variant)]
pub enum Message {
    Hello { version: u16, team: u8, player: u8, gc_port: u16, wants: u8 },
    Welcome { version: u16, robot: u8, players: u8, base_period_us: u32 },
    Refused { reason: String },
    Sense(Sense),
    Command(Command),
    End { score: [u8; 2], ticks: u64 },
}

/// Why bytes are not a message.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum LinkError {
    /// A frame longer than [`MAX_FRAME`] (or empty) was announced.
    FrameSize(usize),
    /// The body ended before the field at this offset.
    Short {
        kind: u8,
        at: usize,
    },
    /// Bytes after the message's last field.
    Trailing {
        kind: u8,
        extra: usize,
    },
    UnknownKind(u8),
    BadMagic,
    /// A field with a value outside its codes (`what`).
    BadCode {
        what: &'static str,
        code: u8,
    },
    NonFinite {
        kind: u8,
        at: usize,
    },
    BadReason,
}

impl fmt::Display for LinkError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            LinkError::FrameSize(n) => write!(f, "a frame of {n} bytes (1 to {MAX_FRAME} allowed)"),
            LinkError::Short { kind, at } => write!(f, "message kind {kind} ends early, at byte {at}"),
            LinkError::Trailing { kind, extra } => write!(f, "message kind {kind} has {extra} bytes too many"),
            LinkError::UnknownKind(k) => write!(f, "unknown message kind {k}"),
            LinkError::BadMagic => write!(f, "not an nbh sim-server hello (magic `NBSS` missing)"),
            LinkError::BadCode { what, code } => write!(f, "{what} code {code} is not defined"),
            LinkError::NonFinite { kind, at } => write!(f, "message kind {kind}: a non-finite real at byte {at}"),
            LinkError::BadReason => write!(f, "a refusal's reason is not UTF-8 of at most {MAX_REASON} bytes"),
        }
    }
}

impl std::error::Error for LinkError {}

const HELLO: u8 = 1;
const WELCOME: u8 = 2;
const REFUSED: u8 = 3;
const SENSE: u8 = 4;
const COMMAND: u8 = 5;
const END: u8 = 6;

/// A bounds-checked little-endian reader over one body.
struct Cursor<'a> {
    bytes: &'a [u8],
    at: usize,
    kind: u8,
}

impl<'a> Cursor<'a> {
    fn take<const N: usize>(&mut self) -> Result<[u8; N], LinkError> {
        let end = self.at.checked_add(N).filter(|&e| e <= self.bytes.len());
        let end = end.ok_or(LinkError::Short { kind: self.kind, at: self.at })?;
        let mut out = [0; N];
        out.copy_from_slice(&self.bytes[self.at..end]);
        self.at = end;
        Ok(out)
    }
    fn u8(&mut self) -> Result<u8, LinkError> {
        Ok(self.take::<1>()?[0])
    }
    fn u16(&mut self) -> Result<u16, LinkError> {
        Ok(u16::from_le_bytes(self.take()?))
    }
    fn u32(&mut self) -> Result<u32, LinkError> {
        Ok(u32::from_le_bytes(self.take()?))
    }
    fn u64(&mut self) -> Result<u64, LinkError> {
        Ok(u64::from_le_bytes(self.take()?))
    }
    fn f64(&mut self) -> Result<f64, LinkError> {
        let at = self.at;
        let x = f64::from_le_bytes(self.take()?);
        if x.is_finite() { Ok(x) } else { Err(LinkError::NonFinite { kind: self.kind, at }) }
    }
    fn vec2(&mut self) -> Result<Vec2, LinkError> {
        Ok(Vec2::new(self.f64()?, self.f64()?))
    }
    fn percept(&mut self) -> Result<Percept, LinkError> {
        Ok(Percept { pos: self.vec2()?, conf: self.f64()? })
    }
    fn finish(self) -> Result<(), LinkError> {
        let extra = self.bytes.len() - self.at;
        if extra == 0 { Ok(()) } else { Err(LinkError::Trailing { kind: self.kind, extra }) }
    }
}

fn put_f64(out: &mut Vec<u8>, x: f64) {
    out.extend_from_slice(&x.to_le_bytes());
}

fn put_percept(out: &mut Vec<u8>, p: &Percept) {
    for x in [p.pos.x, p.pos.y, p.conf] {
        put_f64(out, x);
    }
}

/// The percepts in wire order (53 reals).
fn percepts_out(out: &mut Vec<u8>, p: &Percepts) {
    put_percept(out, &p.ball);
    put_f64(out, p.ball_velocity.x);
    put_f64(out, p.ball_velocity.y);
    put_percept(out, &p.own_goal);
    put_percept(out, &p.opponent_goal);
    p.goalposts.iter().for_each(|q| put_percept(out, q));
    put_percept(out, &p.obstacle);
    p.markers.iter().for_each(|q| put_percept(out, q));
    p.corner_poles.iter().for_each(|q| put_percept(out, q));
    p.landmark_poles.iter().for_each(|q| put_percept(out, q));
}

fn percepts_in(c: &mut Cursor<'_>) -> Result<Percepts, LinkError> {
    let mut p = Percepts { ball: c.percept()?, ball_velocity: c.vec2()?, ..Percepts::default() };
    p.own_goal = c.percept()?;
    p.opponent_goal = c.percept()?;
    for q in &mut p.goalposts {
        *q = c.percept()?;
    }
    p.obstacle = c.percept()?;
    for q in p.markers.iter_mut().chain(&mut p.corner_poles).chain(&mut p.landmark_poles) {
        *q = c.percept()?;
    }
    Ok(p)
}

impl Message {
    /// The frame of this message (length prefix included).
    pub fn encode(&self) -> Vec<u8> {
        let mut out = Vec::with_capacity(64);
        self.encode_into(&mut out);
        out
    }

    /// Writes the frame of this message into `out` (cleared first): with a buffer kept across
    /// ticks, no allocation.
    pub fn encode_into(&self, out: &mut Vec<u8>) {
        out.clear();
        out.extend_from_slice(&[0; 4]);
        match self {
            Message::Hello { version, team, player, gc_port, wants } => {
                out.push(HELLO);
                out.extend_from_slice(&MAGIC);
                out.extend_from_slice(&version.to_le_bytes());
                out.extend_from_slice(&[*team, *player]);
                out.extend_from_slice(&gc_port.to_le_bytes());
                out.push(*wants);
            }
            Message::Welcome { version, robot, players, base_period_us } => {
                out.push(WELCOME);
                out.extend_from_slice(&version.to_le_bytes());
                out.extend_from_slice(&[*robot, *players]);
                out.extend_from_slice(&base_period_us.to_le_bytes());
            }
            Message::Refused { reason } => {
                // Cut at a character boundary so the reason stays UTF-8 and within the cap.
                let mut end = reason.len().min(MAX_REASON);
                while !reason.is_char_boundary(end) {
                    end -= 1;
                }
                out.push(REFUSED);
                out.push(end as u8);
                out.extend_from_slice(&reason.as_bytes()[..end]);
            }
            Message::Sense(s) => {
                out.push(SENSE);
                out.extend_from_slice(&s.tick.to_le_bytes());
                let flags = u8::from(s.imu.is_some())
                    | u8::from(s.percepts.is_some()) << 1
                    | u8::from(s.servos.is_some()) << 2
                    | u8::from(s.upright) << 3
                    | u8::from(s.on_field) << 4;
                out.push(flags);
                for x in [s.odometry.x, s.odometry.y, s.odometry.theta] {
                    put_f64(out, x);
                }
                let imu = s.imu.unwrap_or_default();
                for x in [imu.accel.x, imu.accel.y, imu.gyro.x, imu.gyro.y] {
                    put_f64(out, x);
                }
                for servo in &s.servos.unwrap_or([Servo::default(); SERVOS]) {
                    for x in [servo.position, servo.speed, servo.load, servo.temperature, servo.voltage] {
                        put_f64(out, x);
                    }
                }
                percepts_out(out, &s.percepts.unwrap_or_default());
            }
            Message::Command(c) => {
                out.push(COMMAND);
                out.extend_from_slice(&c.tick.to_le_bytes());
                let k = &c.command;
                for x in [k.walk.x, k.walk.y, k.walk.z, k.gaze] {
                    put_f64(out, x);
                }
                let (leg, strength, yaw) = match k.kick {
                    None => (0, 0.0, 0.0),
                    Some(Kick { leg: Side::Left, strength, yaw }) => (1, strength, yaw),
                    Some(Kick { leg: Side::Right, strength, yaw }) => (2, strength, yaw),
                };
                out.push(leg);
                put_f64(out, strength);
                put_f64(out, yaw);
                out.push(match k.dive {
                    None => 0,
                    Some(Dive::Left) => 1,
                    Some(Dive::Right) => 2,
                    Some(Dive::Bend) => 3,
                });
                out.push(c.wants);
                for &x in c.goals.iter().chain(&c.stiffness) {
                    put_f64(out, x);
                }
            }
            Message::End { score, ticks } => {
                out.push(END);
                out.extend_from_slice(score);
                out.extend_from_slice(&ticks.to_le_bytes());
            }
        }
        let len = (out.len() - 4) as u32;
        out[..4].copy_from_slice(&len.to_le_bytes());
    }

    /// The message of one frame's body (without the length prefix).
    pub fn decode(body: &[u8]) -> Result<Message, LinkError> {
        if body.is_empty() || body.len() > MAX_FRAME {
            return Err(LinkError::FrameSize(body.len()));
        }
        let kind = body[0];
        let mut c = Cursor { bytes: body, at: 1, kind };
        let message = match kind {
            HELLO => {
                if c.take::<4>()? != MAGIC {
                    return Err(LinkError::BadMagic);
                }
                Message::Hello { version: c.u16()?, team: c.u8()?, player: c.u8()?, gc_port: c.u16()?, wants: c.u8()? }
            }
            WELCOME => {
                Message::Welcome { version: c.u16()?, robot: c.u8()?, players: c.u8()?, base_period_us: c.u32()? }
            }
            REFUSED => {
                let len = usize::from(c.u8()?);
                if len > MAX_REASON {
                    return Err(LinkError::BadReason);
                }
                let text = body.get(2..2 + len).ok_or(LinkError::Short { kind, at: 2 })?;
                c.at = 2 + len;
                let reason = std::str::from_utf8(text).map_err(|_| LinkError::BadReason)?;
                Message::Refused { reason: reason.to_string() }
            }
            SENSE => {
                let tick = c.u64()?;
                let flags = c.u8()?;
                if flags >> 5 != 0 {
                    return Err(LinkError::BadCode { what: "sense flags", code: flags });
                }
                let odometry = Pose2::new(c.f64()?, c.f64()?, c.f64()?);
                let imu = ImuReading { accel: c.vec2()?, gyro: c.vec2()? };
                let mut servos = [Servo::default(); SERVOS];
                for s in &mut servos {
                    *s = Servo {
                        position: c.f64()?,
                        speed: c.f64()?,
                        load: c.f64()?,
                        temperature: c.f64()?,
                        voltage: c.f64()?,
                    };
                }
                let percepts = percepts_in(&mut c)?;
                Message::Sense(Sense {
                    tick,
                    imu: (flags & 1 != 0).then_some(imu),
                    percepts: (flags & 2 != 0).then_some(percepts),
                    servos: (flags & 4 != 0).then_some(servos),
                    odometry,
                    upright: flags & 8 != 0,
                    on_field: flags & 16 != 0,
                })
            }
            COMMAND => {
                let tick = c.u64()?;
                let walk = Vec3::new(c.f64()?, c.f64()?, c.f64()?);
                let gaze = c.f64()?;
                let leg = c.u8()?;
                let (strength, yaw) = (c.f64()?, c.f64()?);
                let kick = match leg {
                    0 => None,
                    1 => Some(Kick { leg: Side::Left, strength, yaw }),
                    2 => Some(Kick { leg: Side::Right, strength, yaw }),
                    code => return Err(LinkError::BadCode { what: "kick", code }),
                };
                let dive = match c.u8()? {
                    0 => None,
                    1 => Some(Dive::Left),
                    2 => Some(Dive::Right),
                    3 => Some(Dive::Bend),
                    code => return Err(LinkError::BadCode { what: "dive", code }),
                };
                let wants = c.u8()?;
                let mut command =
                    Command { tick, command: RobotCommand { walk, kick, dive, gaze }, wants, ..Command::default() };
                for x in command.goals.iter_mut().chain(&mut command.stiffness) {
                    *x = c.f64()?;
                }
                Message::Command(command)
            }
            END => Message::End { score: [c.u8()?, c.u8()?], ticks: c.u64()? },
            other => return Err(LinkError::UnknownKind(other)),
        };
        c.finish()?;
        Ok(message)
    }
}

/// What [`FrameReader::poll`] found.
#[derive(Debug)]
#[allow(clippy::large_enum_variant)] // the message unboxed: no allocation per frame
pub enum Polled {
    /// A whole frame's message.
    Message(Message),
    /// Not yet a whole frame (a read timed out or would block).
    Pending,
    /// The peer closed the connection.
    Closed,
}

/// Reads frames from a stream, at most one frame buffered (see the module's guarantees).
pub struct FrameReader {
    buffer: Box<[u8; MAX_FRAME + 4]>,
    filled: usize,
}

impl Default for FrameReader {
    fn default() -> Self {
        FrameReader { buffer: Box::new([0; MAX_FRAME + 4]), filled: 0 }
    }
}

/// An error of [`FrameReader::poll`]: of the stream, or of the bytes.
#[derive(Debug)]
pub enum ReadError {
    Io(io::Error),
    Link(LinkError),
}

impl fmt::Display for ReadError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ReadError::Io(e) => e.fmt(f),
            ReadError::Link(e) => e.fmt(f),
        }
    }
}

impl FrameReader {
    /// Reads what `stream` has (a stream with a read timeout, or non-blocking) until one frame is
    /// whole; a timeout or would-block is [`Polled::Pending`] and keeps the partial frame.
    pub fn poll(&mut self, stream: &mut impl Read) -> Result<Polled, ReadError> {
        loop {
            if let Some(message) = self.whole()? {
                return Ok(Polled::Message(message));
            }
            let want = self.wanted();
            match stream.read(&mut self.buffer[self.filled..want]) {
                Ok(0) => return Ok(Polled::Closed),
                Ok(n) => self.filled += n,
                Err(e) if matches!(e.kind(), io::ErrorKind::WouldBlock | io::ErrorKind::TimedOut) => {
                    return Ok(Polled::Pending);
                }
                Err(e) if e.kind() == io::ErrorKind::Interrupted => return Ok(Polled::Pending),
                Err(e) => return Err(ReadError::Io(e)),
            }
        }
    }

    /// The bytes to have before looking again: the prefix, then the whole frame.
    fn wanted(&self) -> usize {
        if self.filled < 4 {
            return 4;
        }
        4 + self.length()
    }

    fn length(&self) -> usize {
        u32::from_le_bytes([self.buffer[0], self.buffer[1], self.buffer[2], self.buffer[3]]) as usize
    }

    /// The buffered frame's message once it is whole (and the buffer emptied).
    fn whole(&mut self) -> Result<Option<Message>, ReadError> {
        if self.filled < 4 {
            return Ok(None);
        }
        let len = self.length();
        if len == 0 || len > MAX_FRAME {
            return Err(ReadError::Link(LinkError::FrameSize(len)));
        }
        if self.filled < 4 + len {
            return Ok(None);
        }
        self.filled = 0;
        Message::decode(&self.buffer[4..4 + len]).map(Some).map_err(ReadError::Link)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sense() -> Sense {
        let mut p = Percepts { ball: Percept { pos: Vec2::new(1.5, -0.25), conf: 0.75 }, ..Percepts::default() };
        p.landmark_poles[1].conf = 0.5;
        let mut servos = [Servo::default(); SERVOS];
        servos[19].voltage = 12.0;
        Sense {
            tick: 77,
            imu: Some(ImuReading { accel: Vec2::new(0.1, 0.2), gyro: Vec2::new(-0.3, 0.4) }),
            percepts: Some(p),
            servos: Some(servos),
            odometry: Pose2::new(1.0, 2.0, 0.5),
            upright: true,
            on_field: false,
        }
    }

    fn command() -> Command {
        let mut c = Command { tick: 9, wants: WANT_IMU | WANT_CAMERA, ..Command::default() };
        c.command = RobotCommand {
            walk: Vec3::new(0.1, -0.2, 0.3),
            kick: Some(Kick { leg: Side::Right, strength: 0.5, yaw: -0.1 }),
            dive: Some(Dive::Bend),
            gaze: 0.2,
        };
        c.goals[3] = 0.4;
        c.stiffness[3] = 1.0;
        c
    }

    fn all() -> Vec<Message> {
        vec![
            Message::Hello { version: VERSION, team: 12, player: 3, gc_port: 40_000, wants: 7 },
            Message::Welcome { version: VERSION, robot: 5, players: 2, base_period_us: 12_000 },
            Message::Refused { reason: "player 3 is already connected".into() },
            Message::Sense(sense()),
            Message::Command(command()),
            Message::End { score: [2, 1], ticks: 123_456 },
        ]
    }

    #[test]
    fn every_message_round_trips_through_its_frame() {
        for m in all() {
            let frame = m.encode();
            let len = u32::from_le_bytes(frame[..4].try_into().unwrap()) as usize;
            assert_eq!(len, frame.len() - 4);
            assert!(len <= MAX_FRAME, "{len}");
            assert_eq!(Message::decode(&frame[4..]), Ok(m));
        }
        assert_eq!(Message::Sense(sense()).encode().len() - 4, 1 + 8 + 1 + 8 * (3 + 4 + 100 + 53));
    }

    #[test]
    fn bad_bodies_are_named() {
        let hello = Message::Hello { version: 1, team: 1, player: 1, gc_port: 1, wants: 0 }.encode();
        assert_eq!(Message::decode(&hello[4..hello.len() - 1]), Err(LinkError::Short { kind: 1, at: 11 }));
        let mut long = hello[4..].to_vec();
        long.push(0);
        assert_eq!(Message::decode(&long), Err(LinkError::Trailing { kind: 1, extra: 1 }));
        let mut magic = hello[4..].to_vec();
        magic[1] = b'X';
        assert_eq!(Message::decode(&magic), Err(LinkError::BadMagic));
        assert_eq!(Message::decode(&[99]), Err(LinkError::UnknownKind(99)));
        assert_eq!(Message::decode(&[]), Err(LinkError::FrameSize(0)));
        let mut c = Message::Command(command()).encode()[4..].to_vec();
        c[9..17].copy_from_slice(&f64::NAN.to_le_bytes());
        assert_eq!(Message::decode(&c), Err(LinkError::NonFinite { kind: 5, at: 9 }));
        let mut k = Message::Command(command()).encode()[4..].to_vec();
        k[41] = 7;
        assert_eq!(Message::decode(&k), Err(LinkError::BadCode { what: "kick", code: 7 }));
    }

    #[test]
    fn a_long_reason_is_cut_at_the_cap_and_a_character_boundary() {
        let reason = "é".repeat(150);
        let frame = Message::Refused { reason }.encode();
        let Ok(Message::Refused { reason }) = Message::decode(&frame[4..]) else { panic!("refused") };
        assert_eq!(reason.len(), MAX_REASON);
    }

    /// A tiny deterministic generator (xorshift) for the fuzz cases.
    fn xorshift(state: &mut u64) -> u64 {
        *state ^= *state << 13;
        *state ^= *state >> 7;
        *state ^= *state << 17;
        *state
    }

    #[test]
    fn arbitrary_and_mutated_bytes_never_panic() {
        let mut seed = 0x9e37_79b9_7f4a_7c15_u64;
        let frames: Vec<Vec<u8>> = all().iter().map(Message::encode).collect();
        for case in 0..20_000 {
            let r = xorshift(&mut seed);
            let body: Vec<u8> = if case % 2 == 0 {
                let len = (r % 1400) as usize;
                let mut b: Vec<u8> = (0..len).map(|_| xorshift(&mut seed) as u8).collect();
                if let Some(first) = b.first_mut() {
                    *first = (r >> 32) as u8 % 8;
                }
                b
            } else {
                let mut b = frames[(r % frames.len() as u64) as usize][4..].to_vec();
                for _ in 0..1 + (r >> 40) % 4 {
                    let at = (xorshift(&mut seed) % b.len() as u64) as usize;
                    b[at] = xorshift(&mut seed) as u8;
                }
                b.truncate(b.len() - ((r >> 20) % 3) as usize);
                b
            };
            let _ = Message::decode(&body);
            // The same bytes as a stream: the reader never panics and never buffers past a frame.
            let mut reader = FrameReader::default();
            let mut stream = &body[..];
            while let Ok(Polled::Message(_)) = reader.poll(&mut stream) {}
        }
    }

    #[test]
    fn the_reader_refuses_an_oversized_length_before_reading_it() {
        let mut bytes = ((MAX_FRAME + 1) as u32).to_le_bytes().to_vec();
        bytes.extend(std::iter::repeat_n(0, 10));
        let mut reader = FrameReader::default();
        let got = reader.poll(&mut &bytes[..]);
        assert!(matches!(got, Err(ReadError::Link(LinkError::FrameSize(2049)))), "{got:?}");
    }

    #[test]
    fn the_reader_assembles_frames_split_across_reads() {
        let mut bytes = Vec::new();
        for m in all() {
            bytes.extend(m.encode());
        }
        /// A stream that hands out three bytes per read, then would block.
        struct Trickle<'a>(&'a [u8], bool);
        impl Read for Trickle<'_> {
            fn read(&mut self, out: &mut [u8]) -> io::Result<usize> {
                self.1 = !self.1;
                if self.1 {
                    return Err(io::ErrorKind::WouldBlock.into());
                }
                let n = out.len().min(3).min(self.0.len());
                out[..n].copy_from_slice(&self.0[..n]);
                self.0 = &self.0[n..];
                Ok(n)
            }
        }
        let mut stream = Trickle(&bytes, false);
        let mut reader = FrameReader::default();
        let mut got = Vec::new();
        loop {
            match reader.poll(&mut stream).expect("poll") {
                Polled::Message(m) => got.push(m),
                Polled::Pending => continue,
                Polled::Closed => break,
            }
        }
        assert_eq!(got, all());
    }
}
