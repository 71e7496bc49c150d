//! Bus master against the emulator at logical time: start-up, convergence, joint mapping,
//! read policies, master–slave pairs, health.

use nbh_hal::dxl::emulator::{ChainConfig, EmulatedLink, ServoSpec};
use nbh_hal::dxl::{
    BusConfig, BusMaster, JointConfig, JointGoal, Model, Protocol, ReadPolicy, Reg, ServoMount, Transport,
};

fn link(protocol: Protocol, model: Model, n: u8) -> EmulatedLink {
    EmulatedLink::new(&ChainConfig::uniform(protocol, model, n, 1_000_000)).expect("chain")
}

fn run_to_goal(protocol: Protocol, model: Model) {
    let n = 6;
    let config = BusConfig::uniform(protocol, 1_000_000, model, 1..=n);
    let mut bus = BusMaster::start(link(protocol, model, n), config).expect("start");
    assert!(bus.missing_at_start().is_empty());
    let goals: Vec<JointGoal> =
        (0..n).map(|i| JointGoal { position: 0.1 * f64::from(i) - 0.2, compliance: 0.2 }).collect();
    for _ in 0..100 {
        let start = bus.transport().now();
        let report = bus.cycle(&goals).expect("cycle");
        assert_eq!(report.read_failures, 0);
        bus.wait_for_period(start);
    }
    let states = bus.joint_states();
    for (goal, state) in goals.iter().zip(&states) {
        assert!(
            (goal.position - state.position).abs() < 0.02,
            "{model}: goal {} state {}",
            goal.position,
            state.position
        );
        assert_eq!(state.age_cycles, 0);
        assert!(state.voltage > 10.0 && state.temperature >= 29.0, "{state:?}");
    }
    // Start-up configured the loop settings.
    let chain = bus.transport().chain();
    for servo in chain.servos() {
        assert_eq!(servo.get(Reg::ReturnDelayTime), 0);
        assert_eq!(servo.get(Reg::StatusReturnLevel), 1);
        assert_eq!(servo.get(Reg::TorqueEnable), 1);
    }
}

#[test]
fn rx64_chain_reaches_its_goals() {
    run_to_goal(Protocol::V1, Model::Rx64);
}

#[test]
fn mx64_chain_reaches_its_goals_with_bulk_read() {
    run_to_goal(Protocol::V1, Model::Mx64);
}

#[test]
fn xm430_chain_reaches_its_goals_with_sync_read() {
    run_to_goal(Protocol::V2, Model::Xm430);
}

#[test]
fn master_slave_pair_with_reversed_slave_moves_both_servos_the_right_way() {
    let protocol = Protocol::V1;
    let mut config = BusConfig::uniform(protocol, 1_000_000, Model::Rx64, [1]);
    config.joints = vec![JointConfig {
        name: "knee".into(),
        servos: vec![
            ServoMount { id: 1, model: Model::Rx64, reversed: false, offset: 0.0 },
            ServoMount { id: 2, model: Model::Rx64, reversed: true, offset: 0.05 },
        ],
    }];
    let mut bus = BusMaster::start(link(protocol, Model::Rx64, 2), config).expect("start");
    let goal = [JointGoal { position: 0.4, compliance: 0.0 }];
    for _ in 0..100 {
        let start = bus.transport().now();
        bus.cycle(&goal).expect("cycle");
        bus.wait_for_period(start);
    }
    let servos = bus.transport().chain().servos();
    assert!((servos[0].position_rad() - 0.4).abs() < 0.01);
    assert!((servos[1].position_rad() - (-0.4 + 0.05)).abs() < 0.01, "{}", servos[1].position_rad());
    let state = bus.joint_states()[0];
    assert!((state.position - 0.4).abs() < 0.01);
}

#[test]
fn rotating_policy_reads_a_subset_and_covers_everyone() {
    let n = 10;
    let mut config = BusConfig::uniform(Protocol::V1, 1_000_000, Model::Rx64, 1..=n);
    config.read_policy = ReadPolicy::Rotating { per_cycle: 4 };
    let mut bus = BusMaster::start(link(Protocol::V1, Model::Rx64, n), config).expect("start");
    let goals = vec![JointGoal { position: 0.0, compliance: 0.5 }; usize::from(n)];
    for _ in 0..3 {
        let report = bus.cycle(&goals).expect("cycle");
        assert_eq!(report.servos_read, 4);
    }
    let states = bus.joint_states();
    assert!(states.iter().all(|s| s.age_cycles <= 2), "{states:?}");
}

#[test]
fn wrong_model_is_a_clear_start_up_error() {
    let config = BusConfig::uniform(Protocol::V1, 1_000_000, Model::Dx117, [1]);
    let err = BusMaster::start(link(Protocol::V1, Model::Rx64, 1), config).err().map(|e| e.to_string());
    assert!(err.is_some_and(|e| e.contains("RX-64") && e.contains("DX-117")));
}

#[test]
fn mixed_chain_of_rx_and_mx_servos() {
    let chain = ChainConfig {
        servos: vec![
            ServoSpec { id: 1, model: Model::Rx64 },
            ServoSpec { id: 2, model: Model::Mx28 },
            ServoSpec { id: 3, model: Model::Mx106 },
            ServoSpec { id: 4, model: Model::Dx117 },
        ],
        ..ChainConfig::uniform(Protocol::V1, Model::Rx64, 1, 1_000_000)
    };
    let mut config = BusConfig::uniform(Protocol::V1, 1_000_000, Model::Rx64, [1, 2, 3, 4]);
    for (joint, spec) in config.joints.iter_mut().zip(&chain.servos) {
        joint.servos[0].model = spec.model;
    }
    let mut bus = BusMaster::start(EmulatedLink::new(&chain).expect("chain"), config).expect("start");
    let goals = vec![JointGoal { position: -0.3, compliance: 0.1 }; 4];
    for _ in 0..80 {
        let start = bus.transport().now();
        assert_eq!(bus.cycle(&goals).expect("cycle").read_failures, 0);
        bus.wait_for_period(start);
    }
    for s in bus.joint_states() {
        assert!((s.position + 0.3).abs() < 0.02, "{s:?}");
    }
}
