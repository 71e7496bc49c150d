//! Seeded random inputs for the robot interface, shared by the interpreter's tests.

#![allow(dead_code)]

use std::path::PathBuf;

use nbh_runtime::robot::{Dive, Game, Inputs, KickLeg, Mate, Outputs, Percept, Role, ServoState};
use nbh_runtime::{Pose2, Vec2};

/// splitmix64: a small, fixed, seedable generator (the tests need no statistics, only variety).
pub struct Rng(pub u64);

impl Rng {
    pub fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }

    /// Uniform in `[lo, hi)`.
    pub fn real(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * ((self.next() >> 11) as f64 / (1u64 << 53) as f64)
    }

    pub fn below(&mut self, n: u64) -> u64 {
        self.next() % n
    }

    /// True with probability `p`.
    pub fn chance(&mut self, p: f64) -> bool {
        self.real(0.0, 1.0) < p
    }
}

fn percept(rng: &mut Rng, range: f64) -> Percept {
    Percept { pos: Vec2::new(rng.real(-range, range), rng.real(-range, range)), conf: rng.real(0.0, 1.0) }
}

/// Changes some fields of `inputs` (each with a small probability, so that situations last long
/// enough for the behaviors to act on them): every port of the interface, over ranges that reach
/// the programs' thresholds (hot servos, falls, balls at the feet, shots at the goal).
pub fn vary(rng: &mut Rng, inputs: &mut Inputs) {
    for s in &mut inputs.servo {
        if rng.chance(0.2) {
            *s = ServoState {
                position: rng.real(-1.5, 1.5),
                speed: rng.real(-3.0, 3.0),
                load: rng.real(-1.0, 1.0),
                temperature: rng.real(30.0, 85.0),
                voltage: rng.real(10.0, 13.0),
            };
        }
    }
    if rng.chance(0.3) {
        let big = rng.chance(0.05);
        let a = if big { 1.5 } else { 0.1 };
        inputs.imu.accel = Vec2::new(rng.real(-a, a), rng.real(-a, a));
        inputs.imu.gyro = Vec2::new(rng.real(-a, a), rng.real(-a, a));
    }
    if rng.chance(0.2) {
        inputs.ball = if rng.chance(0.3) {
            Percept { pos: Vec2::new(rng.real(0.05, 0.35), rng.real(-0.1, 0.1)), conf: rng.real(0.3, 1.0) }
        } else {
            percept(rng, 4.0)
        };
    }
    if rng.chance(0.1) {
        inputs.ball_velocity = Vec2::new(rng.real(-2.0, 1.0), rng.real(-1.0, 1.0));
    }
    if rng.chance(0.1) {
        inputs.own_goal = percept(rng, 5.0);
        inputs.opponent_goal = percept(rng, 5.0);
    }
    for p in &mut inputs.posts {
        if rng.chance(0.05) {
            *p = percept(rng, 5.0);
        }
    }
    if rng.chance(0.1) {
        inputs.obstacle = percept(rng, 2.0);
    }
    if rng.chance(0.2) {
        inputs.localization.pose = Pose2::new(rng.real(-4.5, 4.5), rng.real(-3.0, 3.0), rng.real(-3.2, 3.2));
        inputs.localization.conf = rng.real(0.0, 1.0);
    }
    if rng.chance(0.01) {
        let states =
            [Game::Initial, Game::Ready, Game::Set, Game::Playing, Game::Playing, Game::Playing, Game::Finished];
        inputs.game.state = states[rng.below(states.len() as u64) as usize];
        inputs.game.our_kickoff = rng.chance(0.5);
        inputs.game.penalized = rng.chance(0.1);
        inputs.game.players = 1 + rng.below(5) as i64;
        inputs.game.left_side = rng.chance(0.5);
    }
    if rng.chance(0.01) {
        inputs.player_number = 1 + rng.below(5) as i64;
    }
    for m in &mut inputs.mates {
        if rng.chance(0.05) {
            let roles = [Role::Striker, Role::Defender, Role::Goalie];
            *m = Mate {
                valid: rng.chance(0.7),
                number: 1 + rng.below(5) as i64,
                role: roles[rng.below(3) as usize],
                fallen: rng.chance(0.1),
                ball: Vec2::new(rng.real(-4.5, 4.5), rng.real(-3.0, 3.0)),
                ball_conf: rng.real(0.0, 1.0),
                time_to_ball: rng.real(0.0, 30.0),
                pose: Pose2::new(rng.real(-4.5, 4.5), rng.real(-3.0, 3.0), rng.real(-3.2, 3.2)),
                age: rng.real(0.0, 3.0),
                claim: rng.chance(0.3),
                utility: rng.real(-10.0, 10.0),
            };
        }
    }
    // Keep the enums referenced so a new variant shows up here.
    let _ = (KickLeg::None, Dive::None);
}

/// A situation that lasts: what random fields alone rarely give.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Episode {
    Random,
    /// The robot lies on its front or back (the IMU reads gravity along x).
    Lying(f64),
    /// The game is on and the ball lies at a foot, the opponent goal straight ahead.
    BallAtFoot(f64),
    /// The game is on and no ball is seen (a search: a ball seen now and then at random counts
    /// as seen for a while).
    BallLost,
}

/// Seeded inputs over time: random changes, with episodes of falls, balls at the feet and lost
/// balls.
pub struct Stimulus {
    pub rng: Rng,
    episode: Episode,
    left: u32,
    turn: u32,
}

impl Stimulus {
    pub fn new(seed: u64) -> Stimulus {
        Stimulus { rng: Rng(seed), episode: Episode::Random, left: 0, turn: 0 }
    }

    /// The inputs of the next tick.
    pub fn next(&mut self, inputs: &mut Inputs) {
        let rng = &mut self.rng;
        vary(rng, inputs);
        if self.left == 0 {
            // Every kind in turn, a random one between them: each comes in the first 6 × 600
            // ticks whatever the seed.
            self.turn += 1;
            self.episode = match self.turn % 6 {
                1 => Episode::Lying(if rng.chance(0.5) { 0.98 } else { -0.98 }),
                3 => Episode::BallAtFoot(if rng.chance(0.5) { 0.055 } else { -0.055 }),
                5 => Episode::BallLost,
                _ => Episode::Random,
            };
            self.left = 200 + rng.below(400) as u32;
        }
        self.left -= 1;
        match self.episode {
            Episode::Random => {}
            Episode::Lying(g) => {
                inputs.imu.accel = Vec2::new(g, 0.0);
                inputs.imu.gyro = Vec2::new(0.0, 0.0);
            }
            Episode::BallLost => {
                inputs.game.state = Game::Playing;
                inputs.game.penalized = false;
                inputs.imu.accel = Vec2::new(0.0, 0.0);
                inputs.imu.gyro = Vec2::new(0.0, 0.0);
                inputs.ball.conf = 0.0;
            }
            Episode::BallAtFoot(y) => {
                inputs.game.state = Game::Playing;
                inputs.game.penalized = false;
                inputs.imu.accel = Vec2::new(0.0, 0.0);
                inputs.imu.gyro = Vec2::new(0.0, 0.0);
                inputs.ball = Percept { pos: Vec2::new(0.18, y + rng.real(-0.005, 0.005)), conf: 0.9 };
                inputs.ball_velocity = Vec2::new(0.0, 0.0);
                inputs.opponent_goal = Percept { pos: Vec2::new(3.0, 0.0), conf: 0.9 };
                inputs.localization.pose = Pose2::new(1.5, 0.0, 0.0);
                inputs.localization.conf = 0.9;
                for s in &mut inputs.servo {
                    s.temperature = 40.0;
                }
            }
        }
    }
}

/// The words of `outputs`, for bit-exact comparisons.
pub fn output_words(outputs: &Outputs) -> Vec<u64> {
    use nbh_interp::reflect::Reflect;
    let mut w = vec![0; Outputs::WIDTH];
    outputs.put(&mut w);
    w
}

/// `behaviors/programs/<name>`.
pub fn program_dir(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../behaviors/programs").join(name)
}
