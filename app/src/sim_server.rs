//! `nbh sim-server`: the simulator's world as the bodies of `nbh robot` processes
//! (docs/robot.md §3). Robots connect over TCP on loopback and speak the protocol of
//! [`crate::sim_link`]; the server steps the world once per base period and acts as the
//! GameController, sending the world's control message over real UDP to the port each robot
//! announced in its HELLO (every `game.broadcast_period`, as in a match); team messages go from
//! robot to robot over UDP and never through the server.
//!
//! Each tick: the GameController's message when due, then a SENSE to every connected robot (the
//! IMU and camera drawn only when the robot wants them, robots in world order, IMU before
//! camera), then the robots' COMMANDs are collected, the world steps, and its events are printed.
//! Lock-step (the default) waits for every connected robot's command for at most `--wait-ms`;
//! `--realtime` waits until the tick's wall-clock deadline and paces the world on it. A robot
//! whose command does not come in time stands still for that tick (the server says so once per
//! stall) and, until it answers in time again, is waited for at most 20 ms a tick; one that
//! disconnects stands from then on and may connect again (a restarted process).
//! Before the kick-off the server waits up to `--join-seconds` for every robot to connect.
//!
//! Guarantees: binds loopback only; never waits on a robot longer than its bound; at most
//! `2 × players + 4` connections at a time (more are refused); each connection has one reader
//! thread and one frame of buffer ([`FrameReader`]); bad frames close that connection only; for
//! the same commands the world is the same (seeded, logical time; the wall clock only decides
//! when waiting ends). Exits 0 at the end of the game, after an END to every robot and the
//! result on standard output; 2 on bad arguments or a socket it cannot open.

use std::io::Write;
use std::net::{SocketAddr, TcpListener, TcpStream};
use std::process::ExitCode;
use std::sync::Arc;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::mpsc::{RecvTimeoutError, SyncSender, sync_channel};
use std::time::{Duration, Instant};

use clap::Args;
use nbh_net::udp::Endpoint;
use nbh_runtime::robot::SERVOS;
use nbh_sim::{Event, GameState, RobotCommand, SimConfig, World};

use crate::sim_link::{
    Command, FrameReader, Message, Polled, Sense, Servo, VERSION, WANT_CAMERA, WANT_IMU, WANT_SERVOS,
};
use nbh_app::teams::{BusMode, ServoBank};

#[derive(Args, Debug)]
pub struct SimServerArgs {
    /// Robots per team (1 to 11).
    #[arg(long, default_value_t = 2)]
    pub players: usize,
    /// Pace the world on the wall clock (one base period per tick) instead of lock-step.
    #[arg(long)]
    pub realtime: bool,
    /// Where robots connect (TCP, a loopback address; port 0: any free port, printed at start).
    #[arg(long, default_value_t = SocketAddr::from(([127, 0, 0, 1], 0)))]
    pub listen: SocketAddr,
    /// The world's seed.
    #[arg(long, default_value_t = 1, value_parser = nbh_app::cli::parse_seed)]
    pub seed: u64,
    /// Minutes per half (default: the simulator's 10).
    #[arg(long)]
    pub half_minutes: Option<f64>,
    /// Halves to play: 2 (a game) or 1 (the game ends at half time).
    #[arg(long, default_value_t = 2)]
    pub halves: u8,
    /// Lock-step: the longest wait for a robot's command, ms (1 to 60000).
    #[arg(long, default_value_t = 5000)]
    pub wait_ms: u64,
    /// How long to wait for every robot to connect before the game starts, s (0 to 600).
    #[arg(long, default_value_t = 30)]
    pub join_seconds: u64,
    /// The two team numbers, home first (default: the simulator's 1,2).
    #[arg(long, value_parser = crate::gamecontroller::parse_teams)]
    pub teams: Option<[u8; 2]>,
}

/// What a reader thread or the acceptor tells the server loop.
#[allow(clippy::large_enum_variant)] // a message moves through the channel unboxed: no allocation
enum Incoming {
    Opened(u64, TcpStream),
    Message(u64, Message),
    Closed(u64, String),
}

/// One robot of the world and the connection that plays it.
struct Seat {
    name: String,
    team_number: u8,
    number: u8,
    conn: Option<u64>,
    gc: Option<SocketAddr>,
    wants: u8,
    command: Option<Command>,
    goals: [f64; SERVOS],
    stiffness: [f64; SERVOS],
    servos: ServoBank,
    stalled: bool,
    stalled_ticks: u64,
    commands: u64,
    /// Ticks of set, after the robots were told of it, on which this robot asked to move.
    moves_in_set: u64,
}

/// A connection and the seat it plays, once it said hello.
struct Conn {
    stream: TcpStream,
    seat: Option<usize>,
}

/// How long a robot that stalled is waited for, until it answers in time again.
const STALLED_WAIT: Duration = Duration::from_millis(20);

/// Ticks after the first set broadcast a robot gets to stop (the packet's way over UDP, the
/// program's 24 ms game level and its blend to a standstill).
const SET_GRACE_TICKS: u64 = 6;

fn out(line: impl std::fmt::Display) {
    let mut o = std::io::stdout().lock();
    let _ = writeln!(o, "{line}");
    let _ = o.flush();
}

fn check(args: &SimServerArgs) -> Result<(), String> {
    if !(1..=nbh_sim::world::MAX_ROBOTS).contains(&args.players) {
        return Err(format!("--players must be 1 to {}, not {}", nbh_sim::world::MAX_ROBOTS, args.players));
    }
    if !args.listen.ip().is_loopback() {
        return Err(format!("--listen {}: the sim server serves loopback only (127.0.0.1 or ::1)", args.listen));
    }
    if !(1..=2).contains(&args.halves) {
        return Err(format!("--halves must be 1 or 2, not {}", args.halves));
    }
    if !(1..=60_000).contains(&args.wait_ms) {
        return Err(format!("--wait-ms must be 1 to 60000, not {}", args.wait_ms));
    }
    if args.join_seconds > 600 {
        return Err(format!("--join-seconds must be 0 to 600, not {}", args.join_seconds));
    }
    Ok(())
}

pub fn run(args: SimServerArgs) -> ExitCode {
    match serve(&args) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(2)
        }
    }
}

fn serve(args: &SimServerArgs) -> Result<(), String> {
    check(args)?;
    let mut config = SimConfig::kid_size();
    if let Some(m) = args.half_minutes {
        if !(m.is_finite() && m > 0.0 && m <= 60.0) {
            return Err(format!("--half-minutes must be above 0 and at most 60, not {m}"));
        }
        config.game.half_duration = m * 60.0;
    }
    if let Some(teams) = args.teams {
        config.game.team_numbers = teams;
    }
    let n = args.players;
    let mut world = World::new(&config, args.seed, n, n).map_err(|e| e.to_string())?;
    let listener = TcpListener::bind(args.listen).map_err(|e| format!("cannot listen on {}: {e}", args.listen))?;
    let addr = listener.local_addr().map_err(|e| e.to_string())?;
    let gc =
        Endpoint::bind(SocketAddr::from(([127, 0, 0, 1], 0))).map_err(|e| format!("GameController socket: {e}"))?;
    let (events, incoming) = sync_channel(1024);
    let live = Arc::new(AtomicUsize::new(0));
    let limit = 2 * n + 4;
    {
        let (events, live) = (events.clone(), Arc::clone(&live));
        // Ends with the process.
        std::thread::spawn(move || accept(listener, events, live, limit));
    }
    drop(events);
    let numbers = config.game.team_numbers;
    out(format_args!(
        "sim-server: listening on {addr}, {n} v {n}, teams {} and {}, {}, seed {}",
        numbers[0],
        numbers[1],
        if args.realtime { "realtime" } else { "lock-step" },
        args.seed
    ));
    let mut seats = Vec::with_capacity(2 * n);
    for i in 0..2 * n {
        let state = world.robot(i).ok_or("a robot of the world is missing")?;
        seats.push(Seat {
            name: format!("{}{}", if i < n { "home" } else { "away" }, i % n + 1),
            team_number: numbers[state.team.index()],
            number: state.number,
            conn: None,
            gc: None,
            wants: 0,
            command: None,
            goals: [0.0; SERVOS],
            stiffness: [0.0; SERVOS],
            servos: ServoBank::new(BusMode::Direct, SERVOS, config.dt)?,
            stalled: false,
            stalled_ticks: 0,
            commands: 0,
            moves_in_set: 0,
        });
    }
    let mut server = Server {
        seats,
        conns: std::collections::BTreeMap::new(),
        base_period_us: config.dt * 1e6,
        n,
        scratch: Vec::with_capacity(crate::sim_link::MAX_FRAME + 4),
    };

    // Join: until every robot is there, or the time is up.
    let join_until = Instant::now() + Duration::from_secs(args.join_seconds);
    while server.seats.iter().any(|s| s.conn.is_none()) {
        let left = join_until.saturating_duration_since(Instant::now());
        if left.is_zero() {
            let missing: Vec<&str> =
                server.seats.iter().filter(|s| s.conn.is_none()).map(|s| s.name.as_str()).collect();
            out(format_args!("sim-server: starting without {} (they stand until they connect)", missing.join(", ")));
            break;
        }
        match incoming.recv_timeout(left) {
            Ok(event) => server.handle(event, world.tick()),
            Err(_) => continue,
        }
    }
    out(format_args!("sim-server: kick-off with {} of {} robots", server.connected(), 2 * n));

    let wait = Duration::from_millis(args.wait_ms);
    let started = Instant::now();
    let mut commands = vec![RobotCommand::default(); 2 * n];
    let mut packet_sent = false;
    let mut set_told: Option<u64> = None;
    let ticks_limit =
        ((config.game.half_duration * 2.0 + config.game.half_time_break) / config.dt * 4.0) as u64 + 100_000;
    loop {
        let tick = world.tick();
        if tick > ticks_limit {
            return Err(format!("the game did not end within {ticks_limit} ticks"));
        }
        if world.gc_broadcast_due() || !packet_sent {
            let packet = world.gc_packet();
            if packet.state == GameState::Set {
                set_told.get_or_insert(tick);
            } else {
                set_told = None;
            }
            let bytes = packet.encode();
            for seat in server.seats.iter().filter(|s| s.conn.is_some()) {
                if let Some(to) = seat.gc {
                    // A lost datagram is what UDP does; the next broadcast follows.
                    let _ = gc.send_to(&bytes, to);
                }
            }
            packet_sent = true;
        }
        for i in 0..server.seats.len() {
            server.sense(&mut world, i, tick);
        }
        let deadline = if args.realtime {
            started + Duration::from_secs_f64((tick + 1) as f64 * config.dt)
        } else {
            Instant::now() + wait
        };
        // A robot that stalled is waited for only briefly until it answers in time again, so a
        // hung robot costs the others little.
        let short = deadline.min(Instant::now() + STALLED_WAIT);
        loop {
            while let Ok(event) = incoming.try_recv() {
                server.handle(event, tick);
            }
            let until = if server.waiting(false) {
                deadline
            } else if server.waiting(true) {
                short
            } else {
                break;
            };
            let left = until.saturating_duration_since(Instant::now());
            if left.is_zero() {
                break;
            }
            match incoming.recv_timeout(left) {
                Ok(event) => server.handle(event, tick),
                Err(RecvTimeoutError::Timeout) => break,
                Err(RecvTimeoutError::Disconnected) => break,
            }
        }
        let in_set = world.game().state() == GameState::Set;
        let told = set_told.is_some_and(|t| tick >= t + SET_GRACE_TICKS);
        for (i, seat) in server.seats.iter_mut().enumerate() {
            commands[i] = match seat.command.take() {
                Some(c) => {
                    if seat.stalled {
                        out(format_args!("sim-server: {} answers again at tick {tick}", seat.name));
                        seat.stalled = false;
                    }
                    c.command
                }
                None => {
                    if seat.conn.is_some() {
                        seat.stalled_ticks += 1;
                        if !seat.stalled {
                            out(format_args!(
                                "sim-server: {} stalled at tick {tick} ({:.2} s): no command in time, it stands",
                                seat.name,
                                world.time()
                            ));
                            seat.stalled = true;
                        }
                    }
                    RobotCommand::default()
                }
            };
            let c = &commands[i];
            if in_set && told && (c.walk.norm() > 1e-3 || c.kick.is_some() || c.dive.is_some()) {
                seat.moves_in_set += 1;
            }
        }
        if args.realtime {
            std::thread::sleep(deadline.saturating_duration_since(Instant::now()));
        }
        let mut end = false;
        for event in world.step(&commands).iter() {
            match event {
                Event::Goal { team } => {
                    let s = world.score();
                    out(format_args!("[{:7.2} s] goal: {:?} ({}:{})", world.time(), team, s[0], s[1]));
                }
                Event::State(t) => {
                    out(format_args!("[{:7.2} s] {} -> {}", world.time(), t.from.label(), t.to.label()));
                    if t.to == GameState::Finished && world.game().first_half() && args.halves == 1 {
                        end = true;
                    }
                }
                _ => {}
            }
        }
        if end || world.game().over() {
            break;
        }
    }
    server.finish(&world);
    Ok(())
}

struct Server {
    seats: Vec<Seat>,
    conns: std::collections::BTreeMap<u64, Conn>,
    base_period_us: f64,
    n: usize,
    /// The frame being sent (kept: no allocation per message).
    scratch: Vec<u8>,
}

impl Server {
    fn connected(&self) -> usize {
        self.seats.iter().filter(|s| s.conn.is_some()).count()
    }

    /// Some connected robot that is (`stalled`) or is not stalled has not sent its command of
    /// this tick yet.
    fn waiting(&self, stalled: bool) -> bool {
        self.seats.iter().any(|s| s.conn.is_some() && s.command.is_none() && s.stalled == stalled)
    }

    fn send(&mut self, id: u64, message: &Message) -> bool {
        let Some(conn) = self.conns.get_mut(&id) else { return false };
        message.encode_into(&mut self.scratch);
        conn.stream.write_all(&self.scratch).is_ok()
    }

    fn drop_conn(&mut self, id: u64, why: &str, tick: u64) {
        let Some(conn) = self.conns.remove(&id) else { return };
        let _ = conn.stream.shutdown(std::net::Shutdown::Both);
        if let Some(i) = conn.seat {
            let seat = &mut self.seats[i];
            seat.conn = None;
            seat.command = None;
            seat.stalled = false;
            out(format_args!("sim-server: {} disconnected at tick {tick} ({why}): it stands from now on", seat.name));
        }
    }

    fn handle(&mut self, event: Incoming, tick: u64) {
        match event {
            Incoming::Opened(id, stream) => {
                self.conns.insert(id, Conn { stream, seat: None });
            }
            Incoming::Closed(id, why) => self.drop_conn(id, &why, tick),
            Incoming::Message(id, message) => {
                let seat = self.conns.get(&id).and_then(|c| c.seat);
                match (seat, message) {
                    (None, Message::Hello { version, team, player, gc_port, wants }) => {
                        self.hello(id, version, team, player, gc_port, wants)
                    }
                    (Some(i), Message::Command(c)) => {
                        let seat = &mut self.seats[i];
                        // A late answer to an earlier tick is dropped; the robot catches up.
                        if c.tick == tick {
                            seat.commands += 1;
                            seat.wants = c.wants;
                            seat.goals = c.goals;
                            seat.stiffness = c.stiffness;
                            seat.command = Some(c);
                        }
                    }
                    (_, other) => {
                        let what = format!("unexpected message {:?}", std::mem::discriminant(&other));
                        self.drop_conn(id, &what, tick);
                    }
                }
            }
        }
    }

    fn hello(&mut self, id: u64, version: u16, team: u8, player: u8, gc_port: u16, wants: u8) {
        let seat = self.seats.iter().position(|s| s.team_number == team && s.number == player);
        let refusal = if version != VERSION {
            Some(format!("protocol version {version}; this server speaks {VERSION}"))
        } else {
            match seat {
                None => Some(format!(
                    "no player {player} in team {team}: the teams are {} and {}, players 1 to {}",
                    self.seats[0].team_number, self.seats[self.n].team_number, self.n
                )),
                Some(i) if self.seats[i].conn.is_some() => Some(format!("{} is already connected", self.seats[i].name)),
                Some(_) => None,
            }
        };
        if let Some(reason) = refusal {
            out(format_args!("sim-server: refused a robot: {reason}"));
            self.send(id, &Message::Refused { reason });
            if let Some(conn) = self.conns.remove(&id) {
                let _ = conn.stream.shutdown(std::net::Shutdown::Both);
            }
            return;
        }
        let i = seat.unwrap_or_default();
        let peer = self.conns.get(&id).and_then(|c| c.stream.peer_addr().ok());
        let welcome = Message::Welcome {
            version: VERSION,
            robot: i as u8,
            players: self.n as u8,
            base_period_us: self.base_period_us.round() as u32,
        };
        if !self.send(id, &welcome) {
            self.drop_conn(id, "the welcome could not be sent", 0);
            return;
        }
        if let Some(conn) = self.conns.get_mut(&id) {
            conn.seat = Some(i);
        }
        let seat = &mut self.seats[i];
        seat.conn = Some(id);
        seat.wants = wants;
        seat.gc = (gc_port != 0).then(|| SocketAddr::from(([127, 0, 0, 1], gc_port)));
        out(format_args!(
            "sim-server: {} joined (team {team} player {player}, GameController port {gc_port}) from {}",
            seat.name,
            peer.map_or_else(|| "?".into(), |p| p.to_string())
        ));
    }

    /// Sends robot `i` its sensors of tick `tick`, if it is connected.
    fn sense(&mut self, world: &mut World, i: usize, tick: u64) {
        let seat = &mut self.seats[i];
        let Some(id) = seat.conn else { return };
        let Some(state) = world.robot(i) else { return };
        let imu = (seat.wants & WANT_IMU != 0).then(|| world.imu(i));
        let percepts = (seat.wants & WANT_CAMERA != 0).then(|| world.percepts(i));
        let servos = if seat.wants & WANT_SERVOS != 0 {
            // The goals of the last tick go out, the states come back (as `interface.rs`).
            seat.servos.exchange(&seat.goals, &seat.stiffness).ok().map(|r| {
                let mut out = [Servo::default(); SERVOS];
                for (o, r) in out.iter_mut().zip(r) {
                    *o = Servo {
                        position: r.position,
                        speed: r.speed,
                        load: r.load,
                        temperature: r.temperature,
                        voltage: r.voltage,
                    };
                }
                out
            })
        } else {
            None
        };
        let sense = Sense {
            tick,
            imu,
            percepts,
            servos,
            odometry: world.odometry(i).unwrap_or_default(),
            upright: state.activity.upright(),
            on_field: state.activity.on_field(),
        };
        if !self.send(id, &Message::Sense(sense)) {
            self.drop_conn(id, "it does not take its sensors", tick);
        }
    }

    fn finish(&mut self, world: &World) {
        let s = world.score();
        let ids: Vec<u64> = self.conns.keys().copied().collect();
        for id in ids {
            self.send(id, &Message::End { score: s, ticks: world.tick() });
        }
        out(format_args!(
            "result: home {} : {} away after {} ticks ({:.1} s of game time)",
            s[0],
            s[1],
            world.tick(),
            world.time()
        ));
        for (i, seat) in self.seats.iter().enumerate() {
            let illegal = world.robot(i).map_or(0, |r| r.illegal_motion_ticks);
            out(format_args!(
                "robot {}: {} commands, {} ticks stalled, {} ticks asking to move in set after being told \
                 ({} in set in all), {}",
                seat.name,
                seat.commands,
                seat.stalled_ticks,
                seat.moves_in_set,
                illegal,
                if seat.conn.is_some() { "connected at the end" } else { "not connected at the end" }
            ));
        }
    }
}

/// Accepts connections until the process ends: each gets a reader thread; more than `limit` at
/// a time are refused.
fn accept(listener: TcpListener, events: SyncSender<Incoming>, live: Arc<AtomicUsize>, limit: usize) {
    let mut next = 0u64;
    for stream in listener.incoming() {
        let Ok(mut stream) = stream else { continue };
        if live.load(Ordering::SeqCst) >= limit {
            let reason = format!("the server takes {limit} connections at most");
            let _ = stream.write_all(&Message::Refused { reason }.encode());
            continue;
        }
        let _ = stream.set_nodelay(true);
        // A robot that does not take its frames cannot stall the world for long.
        let _ = stream.set_write_timeout(Some(Duration::from_secs(2)));
        let Ok(reader) = stream.try_clone() else { continue };
        next += 1;
        live.fetch_add(1, Ordering::SeqCst);
        if events.send(Incoming::Opened(next, stream)).is_err() {
            return;
        }
        let (events, live, id) = (events.clone(), Arc::clone(&live), next);
        std::thread::spawn(move || {
            read_frames(reader, id, &events);
            live.fetch_sub(1, Ordering::SeqCst);
        });
    }
}

fn read_frames(mut stream: TcpStream, id: u64, events: &SyncSender<Incoming>) {
    let mut frames = FrameReader::default();
    loop {
        let why = match frames.poll(&mut stream) {
            Ok(Polled::Message(m)) => {
                if events.send(Incoming::Message(id, m)).is_err() {
                    return;
                }
                continue;
            }
            Ok(Polled::Pending) => continue,
            Ok(Polled::Closed) => "connection closed".to_string(),
            Err(crate::sim_link::ReadError::Io(e)) => format!("connection lost: {e}"),
            Err(crate::sim_link::ReadError::Link(e)) => format!("bad frame: {e}"),
        };
        let _ = events.send(Incoming::Closed(id, why));
        return;
    }
}
