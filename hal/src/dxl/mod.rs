//! Dynamixel bus (issue 4): codecs for Protocol 1.0 and 2.0, typed control tables and unit
//! conversions, the bus master over a [`Transport`], and a servo-chain emulator with fault
//! injection that can be stepped at logical time or served on a pty in real time.
//!
//! Layers, bottom up:
//! - [`crc`], [`stuffing`], [`packet`], [`protocol1`], [`protocol2`], [`decoder`]: bytes ↔ packets.
//! - [`control_table`], [`units`]: what the registers of each model mean; [`imu`]: the attitude
//!   sensor board's table and units.
//! - [`transport`], [`memory_port`]: the byte pipe (serial port, in-memory pair, emulated link).
//! - [`client`]: single transactions with deadlines (CLI, start-up).
//! - [`config`], [`health`], [`layout`], [`bus`], [`readback`], [`startup`]: the 12 ms cycle
//!   for logical joints; [`imu_read`]: the sensor board in that cycle.
//! - [`emulator`]: servos (and a sensor board) that behave like real ones.
//! - [`cli`]: helpers for `nbh dxl` (scan, single-register access, fault specs).

pub mod bus;
pub mod cli;
pub mod client;
pub mod config;
pub mod control_table;
pub mod crc;
pub mod decoder;
pub mod emulator;
pub mod health;
pub mod imu;
pub mod imu_read;
pub mod layout;
pub mod memory_port;
pub mod packet;
pub mod protocol1;
pub mod protocol2;
pub mod readback;
pub mod startup;
pub mod stuffing;
pub mod transport;
pub mod units;

pub use bus::{BusError, BusMaster, CycleReport, JointGoal, JointState};
pub use client::{Client, ClientError, PingInfo};
pub use config::{BusConfig, JointConfig, ReadPolicy, ServoMount};
pub use control_table::{Model, Reg, RegisterSpec};
pub use decoder::{DecodeEvent, Decoder, DecoderStats};
pub use health::{HardwareFlags, ServoHealth};
pub use imu::{ImuReading, ImuSample, Saturation};
pub use imu_read::{ImuHealth, ImuState};
pub use packet::{BROADCAST_ID, Frame, Instruction, PacketError, Protocol, Status, StatusError};
pub use transport::{SerialTransport, Transport, TransportError, memory_pair};
