//! The `osaka` team's adapter: percepts, the game state and the player number in; gait target,
//! kick (always at full strength: it kicks hard) and goalie dives out.

use nbh_behaviors::osaka::osaka::{Inputs, Outputs, Robot};
use nbh_behaviors::osaka::{Dive, Game, KickLeg, Percept};
use nbh_runtime::program::Program;
use nbh_runtime::trace::{TraceRecorder, TraceSchema};
use nbh_sim::{Kick, RobotCommand};

use super::{Brain, Hardware};

#[derive(Default)]
pub struct OsakaBrain {
    program: Box<Robot>,
    /// The camera frame the soccer layer reads (taken every second tick, when the layer runs).
    seen: nbh_sim::Percepts,
    goalie: bool,
}

impl Brain for OsakaBrain {
    fn think(&mut self, hw: &mut Hardware<'_>, robot: usize, trace: Option<&mut TraceRecorder>) -> RobotCommand {
        let number = hw.world.robot(robot).map_or(0, |r| r.number);
        self.goalie = number == 1;
        if self.program.tick().is_multiple_of(2) {
            self.seen = hw.vision.frame(hw.world, robot);
        }
        let seen = self.seen;
        let game = program_game!(hw.world.game().state(), Game);
        let inputs = Inputs {
            ball: Percept { pos: seen.ball.pos, conf: seen.ball.conf },
            ball_velocity: seen.ball_velocity,
            own_goal: Percept { pos: seen.own_goal.pos, conf: seen.own_goal.conf },
            opponent_goal: Percept { pos: seen.opponent_goal.pos, conf: seen.opponent_goal.conf },
            game,
            player_number: i64::from(number),
        };
        let mut out = Outputs::default();
        self.program.step(&inputs, &mut out, trace);
        let leg = kick_side!(out.kick, KickLeg);
        RobotCommand {
            walk: out.walk,
            kick: leg.map(|leg| Kick { leg, strength: 1.0, yaw: out.kick_yaw }),
            dive: goalie_dive!(out.dive, Dive),
            gaze: 0.0,
        }
    }

    fn schema(&self) -> &'static TraceSchema {
        <Robot as Program>::SCHEMA
    }

    fn role(&self) -> &'static str {
        if self.goalie { "goalie" } else { "striker" }
    }
}
