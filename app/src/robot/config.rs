//! The robot config (`nbh robot --config ROBOT.toml`, reference in docs/robot.md §2): who the
//! robot is (team, player, program, team key), its network (GameController and team-message
//! sockets), its hardware (the sim server, or Dynamixel servos on a serial port) and camera, the
//! live monitor and the trace files.
//!
//! Guarantees: [`RobotConfig::load`] reads the whole file, rejects unknown keys (serde,
//! `deny_unknown_fields`) and checks every value against its documented bounds, reporting every
//! problem with its key and range at once; nothing is opened (no socket, serial port or camera) by
//! loading, so a config with errors never touches the bus.

use std::collections::BTreeSet;
use std::net::SocketAddr;
use std::path::{Path, PathBuf};

use nbh_hal::dxl::imu::IMU_DEFAULT_ID;
use nbh_hal::dxl::{Model, Protocol};
use nbh_net::team::{MAX_PLAYER, MIN_SECRET, team_port};
use nbh_runtime::robot::SERVOS;
use serde::Deserialize;

/// The longest team secret, bytes (64: an HMAC-SHA256 block; longer keys are hashed anyway).
pub const MAX_SECRET: usize = 64;
/// Team-message destinations at most.
pub const MAX_PEERS: usize = 20;
/// Baud rates a Dynamixel bus may run at.
pub const BAUD_RANGE: std::ops::RangeInclusive<u32> = 9_600..=4_500_000;
/// The largest servo id (253 and up are reserved: 254 is broadcast).
pub const MAX_SERVO_ID: u8 = 252;

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RobotConfig {
    /// The GameController team number, 0 to 255.
    pub team: u8,
    /// The player number, 1 to 20.
    pub player: u8,
    /// A compiled team's name (`nimbro`), or a path of `.nbh` files for the interpreter.
    pub program: String,
    /// The team secret in hex, 16 to 64 bytes (32 to 128 hex digits), the same on every robot of
    /// the team.
    pub team_key: String,
    #[serde(default)]
    pub gamecontroller: GameControllerConfig,
    #[serde(default)]
    pub team_network: TeamNetworkConfig,
    pub hardware: HardwareConfig,
    #[serde(default)]
    pub camera: CameraConfig,
    /// Serve the live monitor here (a loopback address), if given.
    pub monitor: Option<SocketAddr>,
    #[serde(default)]
    pub trace: TraceConfig,
}

/// The trace files the robot writes of its program (docs/robot.md §7).
#[derive(Clone, Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TraceConfig {
    /// The program's trace as MCAP (Foxglove, PlotJuggler), written while the robot runs.
    pub mcap: Option<PathBuf>,
    /// The same rows as CSV.
    pub csv: Option<PathBuf>,
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GameControllerConfig {
    /// Where the GameController's control messages arrive (port 0: any free port).
    #[serde(default = "default_gc_listen")]
    pub listen: SocketAddr,
    /// Where the robot's status messages go (default: the sender of the newest control message,
    /// on port 3939, as the GameController expects).
    #[serde(default)]
    pub status_to: Option<SocketAddr>,
    /// Milliseconds between two status messages, 500 to 2000 (the GameController takes 0.5 to
    /// 2 Hz).
    #[serde(default = "default_status_period_ms")]
    pub status_period_ms: u64,
}

/// The bounds of `gamecontroller.status_period_ms`.
pub const STATUS_PERIOD_MS: std::ops::RangeInclusive<u64> = 500..=2000;

fn default_status_period_ms() -> u64 {
    500
}

fn default_gc_listen() -> SocketAddr {
    SocketAddr::from(([0, 0, 0, 0], nbh_net::gamecontroller::GAMECONTROLLER_DATA_PORT))
}

impl Default for GameControllerConfig {
    fn default() -> Self {
        GameControllerConfig {
            listen: default_gc_listen(),
            status_to: None,
            status_period_ms: default_status_period_ms(),
        }
    }
}

#[derive(Clone, Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TeamNetworkConfig {
    /// Where teammates' messages arrive (default `0.0.0.0:10000 + team`).
    pub listen: Option<SocketAddr>,
    /// Where this robot's messages go, 1 to 20 addresses (default the broadcast
    /// `255.255.255.255:10000 + team`; on one host, each teammate's `listen`).
    pub send_to: Option<Vec<SocketAddr>>,
}

#[derive(Clone, Debug, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub enum HardwareConfig {
    /// The body is simulated by `nbh sim-server` at `address` (TCP).
    SimServer { address: SocketAddr },
    /// Dynamixel servos on a serial port.
    Dynamixel {
        /// The serial device (`/dev/ttyUSB0`).
        port: PathBuf,
        /// 9600 to 4500000.
        #[serde(default = "default_baud")]
        baud: u32,
        /// 1 or 2.
        #[serde(default = "default_protocol")]
        protocol: u8,
        /// The servo model of every servo (`dx117`, `rx64`, `mx28`, `mx64`, `mx106`, `xm430`).
        #[serde(default = "default_model")]
        model: Model,
        /// The ids of the interface's 20 servos in its order, each 0 to 252, all different.
        servo_ids: Vec<u8>,
        /// The id of the attitude sensor board on the bus (the trunk's IMU), 0 to 252 and not a
        /// servo's; absent: no board (the `imu` port stays zero). Read as a wider integer so
        /// that a value beyond a byte gets the bounds message, not serde's.
        #[serde(default)]
        imu_id: Option<u16>,
    },
}

fn default_baud() -> u32 {
    1_000_000
}
fn default_protocol() -> u8 {
    1
}
fn default_model() -> Model {
    Model::Dx117
}

#[derive(Clone, Debug, Default, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub enum CameraConfig {
    /// No camera (with `sim-server` hardware the server's percepts are the camera).
    #[default]
    None,
    /// Frames read in name order from a directory of `.png` and raw `.yuv` (YUYV 4:2:2) files of
    /// 752 × 480 (the camera model's), at `fps`, over and over.
    Files {
        directory: PathBuf,
        /// Frames per second, 1 to 60.
        #[serde(default = "default_fps")]
        fps: u32,
    },
    /// A V4L2 capture device giving YUYV 752 × 480 (built with the `v4l2` cargo feature).
    V4l2 { device: PathBuf },
}

fn default_fps() -> u32 {
    30
}

impl TraceConfig {
    /// Empty paths, and one file asked for twice.
    pub fn problems(&self) -> Vec<String> {
        let mut p = Vec::new();
        for (key, path) in [("trace.mcap", &self.mcap), ("trace.csv", &self.csv)] {
            if path.as_ref().is_some_and(|f| f.as_os_str().is_empty()) {
                p.push(format!("`{key}` is empty: give the file to write, or leave the key out"));
            }
        }
        if let (Some(a), Some(b)) = (&self.mcap, &self.csv)
            && a == b
        {
            p.push(format!("`trace.mcap` and `trace.csv` are both \"{}\": give each its own file", a.display()));
        }
        p
    }
}

/// The Dynamixel bus a config asks for, checked.
#[derive(Clone, Debug, PartialEq)]
pub struct DynamixelBus {
    pub port: PathBuf,
    pub baud: u32,
    pub protocol: Protocol,
    pub model: Model,
    pub ids: Vec<u8>,
    /// The attitude sensor board's id, if the robot has one.
    pub imu_id: Option<u8>,
}

impl RobotConfig {
    /// Reads and checks `path` (see the module's guarantees).
    pub fn load(path: &Path) -> Result<RobotConfig, String> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| format!("{}: cannot read the robot config: {e}", path.display()))?;
        Self::parse(&text).map_err(|e| format!("{}: {e}", path.display()))
    }

    /// Parses and checks a config's text.
    pub fn parse(text: &str) -> Result<RobotConfig, String> {
        let config: RobotConfig = toml::from_str(text).map_err(|e| e.to_string().trim_end().to_string())?;
        let problems = config.problems();
        if problems.is_empty() {
            Ok(config)
        } else {
            Err(format!("{} problem(s):\n  {}", problems.len(), problems.join("\n  ")))
        }
    }

    /// Every value out of its bounds, each naming its key, its value and its range.
    fn problems(&self) -> Vec<String> {
        let mut p = Vec::new();
        if !(1..=MAX_PLAYER).contains(&self.player) {
            p.push(format!("`player` = {}: must be 1 to {MAX_PLAYER}", self.player));
        }
        if self.program.trim().is_empty() {
            p.push("`program` is empty: give a team's name (e.g. \"nimbro\") or a path of .nbh files".into());
        }
        if let Err(e) = self.secret() {
            p.push(e);
        }
        let status = self.gamecontroller.status_period_ms;
        if !STATUS_PERIOD_MS.contains(&status) {
            p.push(format!(
                "`gamecontroller.status_period_ms` = {status}: must be {} to {}",
                STATUS_PERIOD_MS.start(),
                STATUS_PERIOD_MS.end()
            ));
        }
        if let Some(peers) = &self.team_network.send_to
            && !(1..=MAX_PEERS).contains(&peers.len())
        {
            p.push(format!("`team_network.send_to` has {} addresses: give 1 to {MAX_PEERS}", peers.len()));
        }
        if let Some(m) = self.monitor
            && !m.ip().is_loopback()
        {
            p.push(format!("`monitor` = \"{m}\": the monitor serves loopback only (127.0.0.1 or ::1)"));
        }
        p.extend(self.trace.problems());
        if let HardwareConfig::Dynamixel { baud, protocol, servo_ids, imu_id, .. } = &self.hardware {
            if !BAUD_RANGE.contains(baud) {
                p.push(format!("`hardware.baud` = {baud}: must be {} to {}", BAUD_RANGE.start(), BAUD_RANGE.end()));
            }
            if !(1..=2).contains(protocol) {
                p.push(format!("`hardware.protocol` = {protocol}: must be 1 or 2"));
            }
            if servo_ids.len() != SERVOS {
                p.push(format!(
                    "`hardware.servo_ids` has {} ids: give the {SERVOS} servos of the interface in its order",
                    servo_ids.len()
                ));
            }
            if let Some(bad) = servo_ids.iter().find(|&&id| id > MAX_SERVO_ID) {
                p.push(format!("`hardware.servo_ids` contains {bad}: ids are 0 to {MAX_SERVO_ID}"));
            }
            let unique: BTreeSet<u8> = servo_ids.iter().copied().collect();
            if unique.len() != servo_ids.len() {
                p.push("`hardware.servo_ids` lists an id twice: each servo has its own id".into());
            }
            if let Some(imu) = *imu_id {
                if imu > u16::from(MAX_SERVO_ID) {
                    p.push(format!("`hardware.imu_id` = {imu}: ids are 0 to {MAX_SERVO_ID}"));
                }
                if let Some(k) = servo_ids.iter().position(|&id| u16::from(id) == imu) {
                    p.push(format!(
                        "`hardware.imu_id` = {imu} is also in `hardware.servo_ids` (servo {k} of the interface): the \
                         sensor board needs an id of its own on the bus; give it a free one (e.g. {IMU_DEFAULT_ID}), or \
                         remove `imu_id` if the robot has no board"
                    ));
                }
            }
        }
        if matches!(self.hardware, HardwareConfig::SimServer { .. }) && !matches!(self.camera, CameraConfig::None) {
            p.push("`camera` with `hardware.kind = \"sim-server\"`: the sim server's percepts are the camera; set `camera.kind = \"none\"`".into());
        }
        match &self.camera {
            CameraConfig::None => {}
            CameraConfig::Files { directory, fps } => {
                if !(1..=60).contains(fps) {
                    p.push(format!("`camera.fps` = {fps}: must be 1 to 60"));
                }
                if !directory.is_dir() {
                    p.push(format!("`camera.directory` = \"{}\" is not a directory", directory.display()));
                }
            }
            CameraConfig::V4l2 { .. } => {
                if !cfg!(feature = "v4l2") {
                    p.push(
                        "`camera.kind` = \"v4l2\": this nbh was built without V4L2 (build it with \
                         `cargo build --features v4l2`)"
                            .into(),
                    );
                }
            }
        }
        p
    }

    /// The team secret's bytes.
    pub fn secret(&self) -> Result<Vec<u8>, String> {
        let hex = self.team_key.trim();
        let range = format!("{} to {} hex digits ({MIN_SECRET} to {MAX_SECRET} bytes)", 2 * MIN_SECRET, 2 * MAX_SECRET);
        if !hex.len().is_multiple_of(2) || !(2 * MIN_SECRET..=2 * MAX_SECRET).contains(&hex.len()) {
            return Err(format!("`team_key` has {} hex digits: give {range}", hex.len()));
        }
        (0..hex.len())
            .step_by(2)
            .map(|i| u8::from_str_radix(&hex[i..i + 2], 16))
            .collect::<Result<Vec<u8>, _>>()
            .map_err(|_| format!("`team_key` is not hex: give {range}, 0-9 and a-f"))
    }

    /// Where teammates' messages arrive.
    pub fn team_listen(&self) -> SocketAddr {
        self.team_network.listen.unwrap_or_else(|| SocketAddr::from(([0, 0, 0, 0], team_port(self.team))))
    }

    /// Where this robot's messages go.
    pub fn team_send_to(&self) -> Vec<SocketAddr> {
        self.team_network
            .send_to
            .clone()
            .unwrap_or_else(|| vec![SocketAddr::from(([255, 255, 255, 255], team_port(self.team)))])
    }

    /// The Dynamixel bus, if the hardware is one.
    pub fn dynamixel(&self) -> Option<DynamixelBus> {
        match &self.hardware {
            HardwareConfig::Dynamixel { port, baud, protocol, model, servo_ids, imu_id } => Some(DynamixelBus {
                port: port.clone(),
                baud: *baud,
                protocol: if *protocol == 2 { Protocol::V2 } else { Protocol::V1 },
                model: *model,
                ids: servo_ids.clone(),
                // Checked by `problems`: 0 to 252.
                imu_id: imu_id.and_then(|id| u8::try_from(id).ok()),
            }),
            HardwareConfig::SimServer { .. } => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const KEY: &str = "00112233445566778899aabbccddeeff";

    fn sim(extra: &str) -> String {
        format!(
            "team = 3\nplayer = 2\nprogram = \"nimbro\"\nteam_key = \"{KEY}\"\n{extra}\n\
             [hardware]\nkind = \"sim-server\"\naddress = \"127.0.0.1:4000\"\n"
        )
    }

    #[test]
    fn trace_files_are_taken_and_checked() {
        let c = RobotConfig::parse(&sim("[trace]\nmcap = \"r.mcap\"\ncsv = \"r.csv\"")).expect("config");
        assert_eq!(c.trace.mcap.as_deref(), Some(Path::new("r.mcap")));
        assert_eq!(c.trace.csv.as_deref(), Some(Path::new("r.csv")));
        assert!(RobotConfig::parse(&sim("")).expect("config").trace.mcap.is_none());
        let e = RobotConfig::parse(&sim("[trace]\nmcap = \"same\"\ncsv = \"same\"")).unwrap_err();
        assert!(e.contains("`trace.mcap` and `trace.csv` are both \"same\""), "{e}");
        let e = RobotConfig::parse(&sim("[trace]\ncsv = \"\"")).unwrap_err();
        assert!(e.contains("`trace.csv` is empty"), "{e}");
        let e = RobotConfig::parse(&sim("[trace]\nplot = \"x.svg\"")).unwrap_err();
        assert!(e.contains("unknown field `plot`"), "{e}");
    }

    #[test]
    fn a_sim_server_config_takes_the_defaults() {
        let c = RobotConfig::parse(&sim("")).expect("config");
        assert_eq!((c.team, c.player), (3, 2));
        assert_eq!(c.secret().unwrap().len(), 16);
        assert_eq!(c.team_listen(), "0.0.0.0:10003".parse().unwrap());
        assert_eq!(c.team_send_to(), vec!["255.255.255.255:10003".parse().unwrap()]);
        assert_eq!(c.gamecontroller.listen, "0.0.0.0:3838".parse().unwrap());
        assert_eq!((c.gamecontroller.status_to, c.gamecontroller.status_period_ms), (None, 500));
        assert!(matches!(c.camera, CameraConfig::None));
        assert!(c.dynamixel().is_none());
    }

    #[test]
    fn every_problem_is_named_with_its_key_and_range() {
        let text = "team = 3\nplayer = 21\nprogram = \"nimbro\"\nteam_key = \"abc\"\nmonitor = \"10.0.0.1:80\"\n\
             [gamecontroller]\nstatus_period_ms = 100\n\
             [team_network]\nsend_to = []\n\
             [hardware]\nkind = \"dynamixel\"\nport = \"/dev/null\"\nbaud = 300\nprotocol = 3\nservo_ids = [1, 1, 253]\n";
        let e = RobotConfig::parse(text).unwrap_err();
        for part in [
            "10 problem(s)",
            "`player` = 21: must be 1 to 20",
            "`gamecontroller.status_period_ms` = 100: must be 500 to 2000",
            "`team_key` has 3 hex digits: give 32 to 128 hex digits",
            "`team_network.send_to` has 0 addresses: give 1 to 20",
            "`monitor` = \"10.0.0.1:80\": the monitor serves loopback only",
            "`hardware.baud` = 300: must be 9600 to 4500000",
            "`hardware.protocol` = 3: must be 1 or 2",
            "`hardware.servo_ids` has 3 ids",
            "`hardware.servo_ids` contains 253",
        ] {
            assert!(e.contains(part), "missing `{part}` in:\n{e}");
        }
        assert!(e.contains("`hardware.servo_ids` lists an id twice"), "{e}");
    }

    fn dynamixel(extra: &str) -> String {
        let ids = (1..=20).map(|i| i.to_string()).collect::<Vec<_>>().join(", ");
        format!(
            "team = 3\nplayer = 2\nprogram = \"nimbro\"\nteam_key = \"{KEY}\"\n\
             [hardware]\nkind = \"dynamixel\"\nport = \"/dev/null\"\nservo_ids = [{ids}]\n{extra}"
        )
    }

    #[test]
    fn the_sensor_board_is_optional_and_needs_an_id_of_its_own() {
        let bus = RobotConfig::parse(&dynamixel("")).expect("config").dynamixel().expect("dynamixel");
        assert_eq!(bus.imu_id, None);
        let bus = RobotConfig::parse(&dynamixel("imu_id = 200\n")).expect("config").dynamixel().expect("dynamixel");
        assert_eq!(bus.imu_id, Some(200));
        let e = RobotConfig::parse(&dynamixel("imu_id = 7\n")).unwrap_err();
        assert!(e.contains("1 problem(s)"), "{e}");
        assert!(
            e.contains("`hardware.imu_id` = 7 is also in `hardware.servo_ids` (servo 6 of the interface)")
                && e.contains("give it a free one (e.g. 200)"),
            "{e}"
        );
        let e = RobotConfig::parse(&dynamixel("imu_id = 253\n")).unwrap_err();
        assert!(e.contains("`hardware.imu_id` = 253: ids are 0 to 252"), "{e}");
        let e = RobotConfig::parse(&dynamixel("imu_id = 300\n")).unwrap_err();
        assert!(e.contains("`hardware.imu_id` = 300: ids are 0 to 252"), "{e}");
    }

    #[test]
    fn unknown_keys_and_kinds_are_refused_by_name() {
        let e = RobotConfig::parse(&sim("colour = \"red\"")).unwrap_err();
        assert!(e.contains("unknown field `colour`"), "{e}");
        let e = RobotConfig::parse(&sim("").replace("sim-server", "teleport")).unwrap_err();
        assert!(e.contains("unknown variant `teleport`"), "{e}");
        let e = RobotConfig::parse(&sim("team_key2 = 1")).unwrap_err();
        assert!(e.contains("team_key2"), "{e}");
        let e = RobotConfig::parse(&sim("").replace(KEY, &"zz".repeat(16))).unwrap_err();
        assert!(e.contains("`team_key` is not hex"), "{e}");
    }

    #[test]
    fn a_camera_directory_must_exist_and_the_rate_is_bounded() {
        let e = RobotConfig::parse(&format!(
            "{}[camera]\nkind = \"files\"\ndirectory = \"/no/such/dir\"\nfps = 0\n",
            sim("")
        ))
        .unwrap_err();
        assert!(e.contains("`camera.fps` = 0: must be 1 to 60"), "{e}");
        assert!(e.contains("`camera.directory` = \"/no/such/dir\" is not a directory"), "{e}");
        // The sim server's percepts are that robot's camera.
        assert!(e.contains("the sim server's percepts are the camera"), "{e}");
        let v4l2 = RobotConfig::parse(&format!("{}[camera]\nkind = \"v4l2\"\ndevice = \"/dev/video0\"\n", sim("")));
        assert_eq!(v4l2.unwrap_err().contains("built without V4L2"), !cfg!(feature = "v4l2"));
    }
}
