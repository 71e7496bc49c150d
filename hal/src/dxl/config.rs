//! Bus configuration (serde): the wire (protocol, baud, return delay, status return level),
//! the cycle (period, read policy, deadlines, retries, health thresholds) and the logical
//! joints with their servos (IDs, master–slave pairs, reversed mounting, offsets), and the
//! attitude sensor board if the bus has one ([`super::imu`]).
//!
//! Guarantees: [`BusConfig::validate`] accepts only configurations the bus master can run,
//! and [`BusConfig::from_toml`] reports the file, the problem and the fix.

use std::collections::BTreeSet;

use serde::{Deserialize, Serialize};

use super::control_table::Model;
use super::imu::{IMU_DEFAULT_ID, IMU_MAX_ID};
use super::layout::Layout;
use super::packet::Protocol;
use super::units::ComplianceMapping;

/// Which servos have their state read back each cycle.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ReadPolicy {
    /// Every servo every cycle.
    All,
    /// `per_cycle` servos per cycle, round robin, for buses where reading all of them does
    /// not fit the period (e.g. RX-64 through a USB adapter).
    Rotating { per_cycle: usize },
}

/// One servo of a joint, as mounted.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct ServoMount {
    pub id: u8,
    pub model: Model,
    /// Mounted mirrored: positive joint angles turn this servo clockwise.
    #[serde(default)]
    pub reversed: bool,
    /// Servo angle (rad from the servo's centre) at joint angle 0.
    #[serde(default)]
    pub offset: f64,
}

/// A logical joint: one servo, or a master–slave pair driving the same joint (first = master).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct JointConfig {
    pub name: String,
    pub servos: Vec<ServoMount>,
}

fn default_period_us() -> u32 {
    12_000
}
fn default_srl() -> u8 {
    1
}
fn default_margin_us() -> u32 {
    1_000
}
fn default_retries() -> u8 {
    1
}
fn default_lost_after() -> u32 {
    5
}
fn default_retry_lost_every() -> u32 {
    25
}
fn default_resync_idle_us() -> u32 {
    110_000
}
fn default_true() -> bool {
    true
}
fn default_policy() -> ReadPolicy {
    ReadPolicy::All
}
fn default_imu_stale_after() -> u32 {
    5
}

/// Everything the bus master needs.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct BusConfig {
    pub protocol: Protocol,
    pub baud: u32,
    /// Return Delay Time written at start-up (2 µs units; 0 for the loop).
    #[serde(default)]
    pub return_delay: u8,
    /// Status Return Level written at start-up: 1 = only reads answered (no WRITE replies,
    /// the loop's setting), 2 = everything answered.
    #[serde(default = "default_srl")]
    pub status_return_level: u8,
    /// Cycle period in µs (12 000 on the paper's robots).
    #[serde(default = "default_period_us")]
    pub period_us: u32,
    #[serde(default = "default_policy")]
    pub read_policy: ReadPolicy,
    /// Slack added to each reply deadline beyond wire time and return delay (adapter latency).
    #[serde(default = "default_margin_us")]
    pub reply_margin_us: u32,
    /// Extra attempts for a failed read within the same cycle.
    #[serde(default = "default_retries")]
    pub retries: u8,
    /// Consecutive cycles without a good reply before a servo is marked lost.
    #[serde(default = "default_lost_after")]
    pub lost_after: u32,
    /// A lost servo is tried again every this many cycles (the others go on meanwhile).
    #[serde(default = "default_retry_lost_every")]
    pub retry_lost_every: u32,
    /// Switch torque on at start-up.
    #[serde(default = "default_true")]
    pub enable_torque: bool,
    /// Fail start-up if a configured servo does not answer (otherwise it starts as lost).
    #[serde(default)]
    pub require_all: bool,
    /// Idle time before the last start-up attempt of a servo that did not answer: longer
    /// than the servos' packet timeout (100 ms on Protocol 1.0), so a packet whose length
    /// byte was corrupted no longer swallows what follows.
    #[serde(default = "default_resync_idle_us")]
    pub resync_idle_us: u32,
    #[serde(default)]
    pub compliance: ComplianceMapping,
    pub joints: Vec<JointConfig>,
    /// ID of the attitude sensor board on this bus (0–252, not a servo's); `None` = no board.
    #[serde(default)]
    pub imu_id: Option<u8>,
    /// Cycles the board's sample counter may stay unchanged (while the board answers) before
    /// its samples count as stale, a fault. It must span more than the board's sample period:
    /// ours samples every 2 ms, so at 12 ms cycles 1 would do; 5 leaves room for a slower board.
    #[serde(default = "default_imu_stale_after")]
    pub imu_stale_after: u32,
}

impl BusConfig {
    /// One single-servo joint per ID in `ids`, named `j<ID>`, with the defaults above.
    pub fn uniform(protocol: Protocol, baud: u32, model: Model, ids: impl IntoIterator<Item = u8>) -> BusConfig {
        BusConfig {
            protocol,
            baud,
            return_delay: 0,
            status_return_level: default_srl(),
            period_us: default_period_us(),
            read_policy: ReadPolicy::All,
            reply_margin_us: default_margin_us(),
            retries: default_retries(),
            lost_after: default_lost_after(),
            retry_lost_every: default_retry_lost_every(),
            enable_torque: true,
            require_all: false,
            resync_idle_us: default_resync_idle_us(),
            compliance: ComplianceMapping::default(),
            joints: ids
                .into_iter()
                .map(|id| JointConfig {
                    name: format!("j{id}"),
                    servos: vec![ServoMount { id, model, reversed: false, offset: 0.0 }],
                })
                .collect(),
            imu_id: None,
            imu_stale_after: default_imu_stale_after(),
        }
    }

    /// Parses and validates a TOML file's text; `origin` names the file in messages.
    pub fn from_toml(text: &str, origin: &str) -> Result<BusConfig, String> {
        let config: BusConfig = toml::from_str(text).map_err(|e| format!("{origin}: {e}"))?;
        config.validate().map_err(|e| format!("{origin}: {e}"))?;
        Ok(config)
    }

    /// Checks that the bus master can run this configuration.
    pub fn validate(&self) -> Result<(), String> {
        if self.joints.is_empty() {
            return Err("no joints configured: add at least one [[joints]] entry".into());
        }
        if !(1..=2).contains(&self.status_return_level) {
            return Err(format!(
                "status_return_level = {} cannot work: the cycle reads servos, so use 1 (reads only) or 2",
                self.status_return_level
            ));
        }
        if self.period_us == 0 || self.baud == 0 {
            return Err("period_us and baud must be positive".into());
        }
        if self.lost_after == 0 || self.retry_lost_every == 0 {
            return Err("lost_after and retry_lost_every must be at least 1".into());
        }
        if let ReadPolicy::Rotating { per_cycle: 0 } = self.read_policy {
            return Err("read_policy rotating needs per_cycle ≥ 1".into());
        }
        let mut ids = BTreeSet::new();
        let mut names = BTreeSet::new();
        for joint in &self.joints {
            if !names.insert(joint.name.as_str()) {
                return Err(format!("joint `{}` is defined twice", joint.name));
            }
            if !(1..=2).contains(&joint.servos.len()) {
                return Err(format!(
                    "joint `{}` has {} servos: a joint has one servo or a master–slave pair",
                    joint.name,
                    joint.servos.len()
                ));
            }
            for s in &joint.servos {
                if s.model.protocol() != self.protocol {
                    return Err(format!(
                        "joint `{}`: servo {} is an {}, which speaks Protocol {}, but the bus is Protocol {}",
                        joint.name,
                        s.id,
                        s.model,
                        s.model.protocol(),
                        self.protocol
                    ));
                }
                if s.id > self.protocol.max_servo_id() {
                    return Err(format!(
                        "joint `{}`: servo ID {} is above {}",
                        joint.name,
                        s.id,
                        self.protocol.max_servo_id()
                    ));
                }
                if !ids.insert(s.id) {
                    return Err(format!("servo ID {} is used twice (joint `{}`)", s.id, joint.name));
                }
                if !s.offset.is_finite() {
                    return Err(format!("joint `{}`: servo {} has a non-finite offset", joint.name, s.id));
                }
            }
        }
        if let Some(imu) = self.imu_id {
            if imu > IMU_MAX_ID {
                return Err(format!(
                    "imu_id = {imu}: the attitude sensor board's ID is 0 to {IMU_MAX_ID} (253 and up are reserved)"
                ));
            }
            if let Some(joint) = self.joints.iter().find(|j| j.servos.iter().any(|s| s.id == imu)) {
                return Err(format!(
                    "imu_id = {imu} is also a servo of joint `{}`: every device on the bus needs its own ID; give \
                     the sensor board a free one (e.g. {IMU_DEFAULT_ID})",
                    joint.name
                ));
            }
            if self.imu_stale_after == 0 {
                return Err("imu_stale_after must be at least 1 cycle".into());
            }
        }
        if self.protocol == Protocol::V1 {
            // One SYNC_WRITE per register layout must fit Protocol 1.0's LEN byte.
            let mut per_layout = std::collections::BTreeMap::new();
            for s in self.joints.iter().flat_map(|j| &j.servos) {
                let layout = Layout::of(s.model);
                *per_layout.entry((layout.write_addr, layout.write_len)).or_insert(0usize) += 1;
            }
            for ((addr, len), n) in per_layout {
                let packet_len = n * (usize::from(len) + 1) + 4;
                if packet_len > 255 {
                    return Err(format!(
                        "{n} servos sharing the {len}-byte block at address {addr} make a SYNC_WRITE of LEN \
                         {packet_len}, above Protocol 1.0's 255: split them over two buses"
                    ));
                }
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_a_toml_file_with_a_master_slave_pair() {
        let text = r#"
            protocol = "1"
            baud = 1000000
            read_policy = { rotating = { per_cycle = 5 } }
            [[joints]]
            name = "left_knee"
            servos = [ { id = 4, model = "rx64" }, { id = 5, model = "rx64", reversed = true, offset = 0.1 } ]
        "#;
        let config = BusConfig::from_toml(text, "robot.toml").expect("valid");
        assert!(config.joints[0].servos[1].reversed);
        assert_eq!(config.read_policy, ReadPolicy::Rotating { per_cycle: 5 });
        assert_eq!(config.period_us, 12_000);
    }

    #[test]
    fn rejects_duplicate_ids_and_protocol_mismatch() {
        let mut config = BusConfig::uniform(Protocol::V1, 1_000_000, Model::Rx64, [1, 2]);
        config.joints[1].servos[0].id = 1;
        assert!(config.validate().is_err_and(|e| e.contains("used twice")));
        let config = BusConfig::uniform(Protocol::V2, 1_000_000, Model::Rx64, [1]);
        assert!(config.validate().is_err_and(|e| e.contains("Protocol 1.0")));
        let config = BusConfig::uniform(Protocol::V1, 1_000_000, Model::Rx64, 1..=40);
        assert!(config.validate().is_err_and(|e| e.contains("255")));
        assert!(BusConfig::uniform(Protocol::V1, 1_000_000, Model::Rx64, 1..=33).validate().is_ok());
        let err = BusConfig::from_toml("protocol = 3", "x.toml").expect_err("bad");
        assert!(err.starts_with("x.toml"));
    }

    #[test]
    fn the_sensor_board_needs_an_id_of_its_own_within_bounds() {
        let mut config = BusConfig::uniform(Protocol::V1, 1_000_000, Model::Rx64, [1, 2]);
        assert_eq!(config.imu_id, None);
        config.imu_id = Some(2);
        assert!(config.validate().is_err_and(|e| e.contains("imu_id = 2 is also a servo of joint `j2`")));
        config.imu_id = Some(253);
        assert!(config.validate().is_err_and(|e| e.contains("0 to 252")));
        config.imu_id = Some(200);
        assert!(config.validate().is_ok());
        config.imu_stale_after = 0;
        assert!(config.validate().is_err_and(|e| e.contains("imu_stale_after")));
        let text = "protocol = \"2\"\nbaud = 1000000\nimu_id = 200\n[[joints]]\nname = \"a\"\nservos = [ { id = 1, model = \"xm430\" } ]\n";
        let parsed = BusConfig::from_toml(text, "bus.toml").expect("valid");
        assert_eq!((parsed.imu_id, parsed.imu_stale_after), (Some(200), 5));
    }
}
