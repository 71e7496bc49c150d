//! The `chaser` team's adapter: percepts and the game state in; gait target and kick out (the
//! simulator runs the gait itself).

use nbh_behaviors::chaser::chaser::{Inputs, Outputs, Robot};
use nbh_behaviors::chaser::{Game, KickLeg, Percept};
use nbh_runtime::program::Program;
use nbh_runtime::trace::{TraceRecorder, TraceSchema};
use nbh_sim::{Kick, RobotCommand};

use super::{Brain, Hardware};

#[derive(Default)]
pub struct ChaserBrain {
    program: Box<Robot>,
    /// The camera frame the soccer layer reads (taken every second tick, when the layer runs).
    seen: nbh_sim::Percepts,
}

impl Brain for ChaserBrain {
    fn think(&mut self, hw: &mut Hardware<'_>, robot: usize, trace: Option<&mut TraceRecorder>) -> RobotCommand {
        if self.program.tick().is_multiple_of(2) {
            self.seen = hw.vision.frame(hw.world, robot);
        }
        let seen = self.seen;
        // chaser reads the referee's state directly (it was written before the packets were
        // fed to programs, and its tests rely on reacting in the very tick of a transition).
        let game = program_game!(hw.world.game().state(), Game);
        let inputs = Inputs {
            ball: Percept { pos: seen.ball.pos, conf: seen.ball.conf },
            opponent_goal: Percept { pos: seen.opponent_goal.pos, conf: seen.opponent_goal.conf },
            game,
        };
        let mut out = Outputs::default();
        self.program.step(&inputs, &mut out, trace);
        let leg = kick_side!(out.kick, KickLeg);
        RobotCommand {
            walk: out.walk,
            kick: leg.map(|leg| Kick { leg, strength: 1.0, yaw: out.kick_yaw }),
            dive: None,
            gaze: 0.0,
        }
    }

    fn schema(&self) -> &'static TraceSchema {
        <Robot as Program>::SCHEMA
    }

    fn role(&self) -> &'static str {
        "chaser"
    }
}
