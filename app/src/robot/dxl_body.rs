//! The body of a real robot: Dynamixel servos on a serial port through the bus master
//! (`nbh_hal::dxl`, docs/dxl.md), paced by the wall clock (docs/robot.md §5).
//!
//! Each tick, at its absolute deadline ([`Pacer`]): one bus cycle sends the goals and compliance
//! of the tick before and reads every servo back (as the simulator's emulated bus does), then the
//! program runs on the states read. A program that drives its servos (writes `goal`) sends its
//! goals; one that commands only `walk` (and `gaze`) gets the hal's gait engine, stepped on those
//! outputs, as the simulator gives it one ([`WalkGait`]). Either way the gait engine's odometry of
//! the `walk` command is the localization's odometry. A robot with the attitude sensor board on its
//! bus (`hardware.imu_id`) reads it in the same cycle, and the program's `imu` port gets its newest
//! sample in the interface's units (accelerations in g, rates in rad/s, the hal's trunk axes, as
//! the simulator fills it). A cycle that fails keeps the last states (counted). On
//! Ctrl-C/SIGTERM the loop ends at the next tick and every servo is relaxed (torque off: a
//! WRITE of Torque Enable = 0 to each servo and once to the broadcast id) before the process
//! exits; at exit the jitter report, the overruns, the failed cycles and the sensor board's reads
//! and failures are printed.
//!
//! Guarantees: the bus is opened only after the config and the program were checked; no
//! allocation per tick (the goal and state buffers are made once); the servos are relaxed on
//! every way out of the loop that the process survives (stop, program or bus failure).

use nbh_hal::body::GaitEngine;
use nbh_hal::body::attitude::AttitudeEstimator;
use nbh_hal::body::odometry::compose;
use nbh_hal::dxl::{BROADCAST_ID, BusConfig, BusMaster, Client, ImuState, JointGoal, JointState, Reg, SerialTransport};
use nbh_runtime::Pose2;
use nbh_runtime::clock::{Pacer, RtOptions, SystemClock, enable_realtime};
use nbh_runtime::ports::{PortDirection, find};
use nbh_runtime::robot::{Imu, Outputs, SERVOS, ServoState};

use super::brain::{BodyFrame, RobotBrain};
use super::camera::Camera;
use super::config::{DynamixelBus, RobotConfig};
use super::trace::RobotTrace;
use super::{report_heard, signal};
use nbh_vision::camera::Attitude;

/// The gait engine a real body runs on the program's `walk` and `gaze` outputs: its joints are
/// the servo goals of a program that does not write `goal` itself (in the interface's servo
/// order, the hal's canonical joint order without the trunk's roll), and its odometry is what
/// the localization predicts with.
struct WalkGait {
    engine: GaitEngine,
    /// The odometry summed since the start.
    odometry: Pose2,
    /// The program writes `goal`: its goals go to the servos, not the gait's.
    program_drives: bool,
    /// The program writes `walk`: without it there is nothing to step (no goals, no odometry).
    walks: bool,
    /// The distance walked (m) and the turn (rad) the odometry summed, for the exit report.
    walked: f64,
    turned: f64,
}

impl WalkGait {
    fn new(program: &nbh_runtime::robot::RobotProgram, dt: f64) -> WalkGait {
        let writes = |port| find(program.ports(), port, PortDirection::Out).is_some_and(|p| p.used());
        let (program_drives, walks) = (writes("goal"), writes("walk"));
        WalkGait {
            engine: GaitEngine::new(dt),
            odometry: Pose2::default(),
            program_drives,
            walks,
            walked: 0.0,
            turned: 0.0,
        }
    }

    /// One gait step on `out`'s walk command; the servo goals of a program that commands only
    /// `walk` into `goals`, else `out`'s own (non-finite ones keep the last goal).
    fn step(&mut self, out: &Outputs, goals: &mut [JointGoal]) {
        let finite = |x: f64, or: f64| if x.is_finite() { x } else { or };
        let step = self.walks.then(|| self.engine.step(out.walk, out.gaze, nbh_runtime::Vec2::zeros()));
        if let Some(step) = &step {
            self.odometry = compose(self.odometry, step.odometry);
            self.walked += step.odometry.x.hypot(step.odometry.y);
            self.turned += step.odometry.theta.abs();
        }
        if self.program_drives {
            for (i, goal) in goals.iter_mut().enumerate() {
                goal.position = finite(out.goal[i], goal.position);
                goal.compliance = 1.0 - finite(out.stiffness[i], 0.0).clamp(0.0, 1.0);
            }
        } else if let Some(step) = step {
            let joints = step.joints.to_vector();
            for (goal, angle) in goals.iter_mut().zip(joints.0) {
                goal.position = finite(angle, goal.position);
                goal.compliance = 0.0;
            }
        }
    }
}

pub fn run(config: &RobotConfig, mut brain: RobotBrain, trace: &mut Option<RobotTrace>) -> Result<(), String> {
    let name = format!("robot {}#{}", config.team, config.player);
    let bus_config = config.dynamixel().ok_or("not a Dynamixel body")?;
    let mut camera = Camera::open(&config.camera)?;
    let period_us = brain.program().schema().base_period_us;
    let mut bus = open(&bus_config, period_us)?;
    println!(
        "{name}: `{}` on the Dynamixel bus {} ({} × {}, Protocol {}, {} baud), {} µs ticks",
        config.program,
        bus_config.port.display(),
        bus_config.ids.len(),
        bus_config.model,
        if bus_config.protocol == nbh_hal::dxl::Protocol::V2 { 2 } else { 1 },
        bus_config.baud,
        period_us
    );
    let mut gait = WalkGait::new(brain.program(), period_us as f64 / 1e6);
    if !gait.program_drives {
        println!("{name}: the program commands only `walk`: the hal's gait engine drives the servos");
    }
    let missing = bus.missing_at_start();
    if !missing.is_empty() {
        println!("{name}: servos {missing:?} did not answer at start; they keep their last states");
    }
    if let Some(id) = bus_config.imu_id {
        match bus.imu_startup_problem() {
            Some(problem) => println!(
                "{name}: the attitude sensor board (id {id}) did not answer at start ({problem}); the `imu` port \
                 stays zero until it does"
            ),
            None => println!("{name}: the attitude sensor board (id {id}) answers; the `imu` port reads it"),
        }
    }
    // SCHED_FIFO and mlockall when permitted; a refusal is printed, not fatal.
    for warning in enable_realtime(&RtOptions::default()).warnings {
        eprintln!("{warning}");
    }
    let mut pacer = Pacer::new(SystemClock, period_us * 1000);
    let mut goals = vec![JointGoal { position: 0.0, compliance: 1.0 }; SERVOS];
    let mut states: Vec<JointState> = Vec::with_capacity(SERVOS);
    let mut frame = BodyFrame {
        upright: true,
        on_field: None,
        servos: Some([ServoState::default(); SERVOS]),
        ..BodyFrame::default()
    };
    let (mut ticks, mut failed) = (0u64, 0u64);
    let mut attitude = AttitudeEstimator::new(period_us as f64 * 1e-6);
    let mut view = Attitude { roll: 0.0, pitch: 0.0 };
    while !signal::stopping() {
        pacer.wait();
        match bus.cycle(&goals) {
            Ok(_) => {
                bus.joint_states_into(&mut states);
                let servos = frame.servos.get_or_insert([ServoState::default(); SERVOS]);
                for (slot, s) in servos.iter_mut().zip(&states) {
                    // A servo never read keeps its zero state.
                    if s.age_cycles != u32::MAX {
                        *slot = ServoState {
                            position: s.position,
                            speed: s.velocity,
                            load: s.load,
                            temperature: s.temperature,
                            voltage: s.voltage,
                        };
                    }
                }
                // The newest sample (a board that failed this cycle keeps its last one).
                if let Some(reading) = bus.imu().and_then(|imu| imu.reading) {
                    let (accel, gyro) = (reading.accel_g(), reading.gyro);
                    frame.imu = Some(Imu {
                        accel: nbh_runtime::Vec2::new(accel[0], accel[1]),
                        gyro: nbh_runtime::Vec2::new(gyro[0], gyro[1]),
                    });
                }
            }
            // The program sees the last states age; counted for the report.
            Err(_) => failed += 1,
        }
        frame.tick = ticks;
        // The camera's tilt is the trunk's (the estimate from the sensor board, level without
        // one) and its twist the gaze the program last commanded.
        if let Some(imu) = frame.imu {
            let tilt = attitude.step(imu.accel, imu.gyro);
            view = Attitude { roll: tilt.roll, pitch: tilt.pitch };
        }
        frame.percepts = camera.percepts(ticks, period_us, brain.defends_negative_x(), view, brain.outputs().gaze);
        brain.tick(&frame, trace.as_mut().map(RobotTrace::recorder));
        gait.step(brain.outputs(), &mut goals);
        // The localization of the next tick predicts with this step's odometry.
        frame.odometry = gait.odometry;
        ticks += 1;
        pacer.done();
    }
    let imu = bus.imu().map(|imu| imu_report(&imu, bus.cycles()));
    let relaxed = relax(bus, &bus_config);
    println!("{name}: stopped by {} after {ticks} ticks; {}", signal::name(), relaxed);
    println!("{name}: {}; {failed} bus cycles failed, {} camera frames unusable", pacer.report(), camera.bad_frames);
    println!("{name}: the gait's odometry summed {:.2} m and {:.2} rad", gait.walked, gait.turned);
    if let Some(imu) = imu {
        println!("{name}: {imu}");
    }
    report_heard(&name, &brain);
    Ok(())
}

/// The exit summary of the sensor board after `cycles` bus cycles.
fn imu_report(imu: &ImuState, cycles: u64) -> String {
    let (h, b) = (imu.health, imu.health.bus);
    let age = match imu.age_cycles {
        u32::MAX => "no sample ever".to_string(),
        n => format!("the newest sample {n} cycles old"),
    };
    format!(
        "attitude sensor board {}: {} good reads in {cycles} cycles ({} new samples), {} failed ({} timeouts, {} \
         checksum errors, {} bad replies), lost {} times, {} sensor faults, {} saturated samples, stale {} times; {age}",
        imu.id,
        b.reads_ok,
        h.new_samples,
        b.timeouts + b.checksum_errors + b.bad_replies,
        b.timeouts,
        b.checksum_errors,
        b.bad_replies,
        b.lost_events,
        h.sensor_faults,
        h.saturated_samples,
        h.stale_events,
    )
}

/// Opens the port and starts the bus master (finds, checks and configures every servo and the
/// sensor board; torque on).
fn open(bus: &DynamixelBus, period_us: u64) -> Result<BusMaster<SerialTransport>, String> {
    let port = bus.port.to_str().ok_or_else(|| format!("the port `{}` is not UTF-8", bus.port.display()))?;
    let transport = SerialTransport::open(port, bus.baud).map_err(|e| format!("`hardware.port` = \"{port}\": {e}"))?;
    let mut config = BusConfig::uniform(bus.protocol, bus.baud, bus.model, bus.ids.iter().copied());
    config.imu_id = bus.imu_id;
    config.period_us = u32::try_from(period_us).map_err(|_| format!("a base period of {period_us} µs"))?;
    BusMaster::start(transport, config).map_err(|e| format!("the servo bus on {port}: {e}"))
}

/// Torque off on every servo: one unanswered WRITE per servo (the configured Status Return
/// Level answers no WRITE), then one to the broadcast id for any the first missed.
fn relax(bus: BusMaster<SerialTransport>, config: &DynamixelBus) -> String {
    let Some(torque) = config.model.register(Reg::TorqueEnable) else {
        return format!("{} has no Torque Enable register: servos NOT relaxed", config.model);
    };
    let mut client = Client::new(bus.into_transport(), config.protocol);
    let mut failed = 0;
    for &id in &config.ids {
        if client.write(id, torque.addr, &[0], false).is_err() {
            failed += 1;
        }
    }
    let broadcast = client.write(BROADCAST_ID, torque.addr, &[0], false).is_ok();
    match (failed, broadcast) {
        (0, _) => format!("{} servos relaxed (torque off)", config.ids.len()),
        (n, true) => format!("{n} torque-off writes failed, the broadcast one went out"),
        (n, false) => format!("servos NOT relaxed: {n} torque-off writes and the broadcast failed"),
    }
}
