//! Non-finite values never reach a physical actuator: the previous value is held and the fault
//! is counted (semantics §5), through a whole program on the virtual clock.

use nbh_runtime::clock::VirtualClock;
use nbh_runtime::demo::{DemoPlant, DemoProgram};
use nbh_runtime::program::Program;

#[test]
fn nan_sensor_is_held_back_from_the_gait_and_counted() {
    let mut program = DemoProgram::new();
    let mut plant = DemoPlant::new();
    let mut driver = VirtualClock::new();
    // 1.6 s in: the robot is walking to the ball.
    driver.run(&mut program, &mut plant, 134, None);
    let before = *driver.outputs();
    assert!(before.walk.x > 0.05, "walking before the fault: {:?}", before.walk);
    assert_eq!(program.faults(), 0);

    // From now on the distance reading is NaN: the soccer layer's gait becomes NaN, and the
    // skills layer's physical walk velocity must hold its last finite value.
    plant.nan_ticks = 134..u64::MAX;
    let report = driver.run(&mut program, &mut plant, 20, None);
    assert_eq!(driver.outputs().walk, before.walk, "held, not NaN");
    assert!(driver.outputs().walk.iter().all(|c| c.is_finite()));
    // Tick 134 is a soccer tick: from then on every skills step (each tick) holds one fault.
    assert_eq!(report.faults, 20);
    assert_eq!(program.faults(), 20);
}

#[test]
fn clean_run_counts_no_faults_and_kicks() {
    let mut program = DemoProgram::new();
    let mut plant = DemoPlant::new();
    let report = VirtualClock::new().run(&mut program, &mut plant, 2_000, None);
    assert_eq!(report, nbh_runtime::clock::RunReport { ticks: 2_000, faults: 0 });
    assert_eq!(program.tick(), 2_000);
    assert!(plant.kicks >= 1, "the scripted world ends in a kick");
}
