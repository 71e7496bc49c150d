use nbh_app::game::{BusMode, TeamName};
use nbh_app::teams::{BrainSetup, Hardware};
use nbh_runtime::trace::TraceTable;
use nbh_sim::{Activity, GameState, Packet, RobotCommand, SimConfig, SimNetwork, World};
fn main() {
  for seed in 1..30u64 {
    let config = SimConfig::kid_size();
    let mut world = World::new(&config, seed, 2, 1).unwrap();
    let mark = world.field().penalty_marks[1];
    world.set_game_state(GameState::Playing);
    world.remove_robot(0);
    world.place_ball(mark, nbh_runtime::Vec2::zeros());
    world.place_robot(1, nbh_runtime::Pose2::new(mark.x - 1.0, mark.y, 0.0));
    world.place_robot(2, nbh_runtime::Pose2::new(4.4, 0.0, std::f64::consts::PI));
    let teams = [TeamName::Nimbro, TeamName::Nimbro, TeamName::Osaka];
    let mut brains: Vec<_> = (0..3).map(|i| teams[i].brain(&BrainSetup { robot: i, seed, bus: BusMode::Direct, dt: 0.012 }).unwrap()).collect();
    let mut net = SimNetwork::new(&config.network, config.dt, 3, 2, 1);
    let mut cmds = [RobotCommand::default(); 3];
    let mut rec = nbh_runtime::trace::TraceRecorder::new(brains[1].schema(), 4000).unwrap();
    let mut prevk = false;
    for t in 0..3000 {
        let packet = Packet::decode(&world.gc_packet().encode()).ok();
        let mut hw = Hardware { world: &mut world, packet: packet.as_ref(), network: &mut net };
        for i in 0..3 { cmds[i] = brains[i].think(&mut hw, i, if i == 1 { Some(&mut rec) } else { None }); }
        if seed == 1 && (cmds[1].kick.is_some() != prevk) { println!("{t}: cmd kick {:?} walking {:?}", cmds[1].kick.is_some(), world.gait_output(1).map(|g| g.walking)); prevk = cmds[1].kick.is_some(); }
        let ev = world.step(&cmds);
        for e in ev.iter() { if let nbh_sim::Event::Kick{..} = e { let r = world.robot(1).unwrap(); if let Activity::Kicking { kick, .. } = r.activity { let b = world.ball(); let actual = b.vel.y.atan2(b.vel.x); let intended = r.pose.theta + kick.yaw; let foot = if kick.leg == nbh_hal::body::Side::Left { 0.055 } else { -0.055 }; let rel = nbh_runtime::builtins::rotate(b.pos - r.pose.position(), -r.pose.theta); { let rec = &rec; let l = (0..rec.layer_count()).find(|&l| rec.layer_path(l).ends_with("soccer")).unwrap(); let n = rec.row_count(l); let (_, row) = rec.row_at(l, n - 1); let mut line = String::new(); for c in 0..rec.column_count(l) { let (name, _) = rec.column(l, c); if name.starts_with("dbg") { line += &format!("{name}={:.3} ", row[c]); } } println!("   {line}"); }
 println!("KICK seed {seed} intended {intended:.2} actual {actual:.2} err {:.2} offset {:.3} reach_y_at_goal {:.2}", actual - intended, rel.y - foot, b.pos.y + (4.5 - b.pos.x) * actual.tan()); } }
            if matches!(e, nbh_sim::Event::KickMissed{..} | nbh_sim::Event::Blocked{..} | nbh_sim::Event::Goal{..}) { let r = world.robot(1).unwrap(); println!("{t}: {e:?} ball ({:.2},{:.2}) v ({:.2},{:.2}) robot ({:.2},{:.2},{:.2}) act {:?} keeper {:?}", world.ball().pos.x, world.ball().pos.y, world.ball().vel.x, world.ball().vel.y, r.pose.x, r.pose.y, r.pose.theta, r.activity, world.robot(2).unwrap().pose); } }
        if false {
            let r = world.robot(1).unwrap();
            let l = (0..rec.layer_count()).find(|&l| rec.layer_path(l).ends_with("soccer")).unwrap();
            let want = ["dbg_aim","dbg_face","dbg_spotx","dbg_spoty","dbg_tx","dbg_ty","dbg_free","KickBall","PositionBehindBall","Dribble","KickBall","AvoidObstacle","PositionBehindBall","WalkToBall","SearchBall","Goalkeeping","Wait","GetUp"];
            let n = rec.row_count(l);
            let (_, row) = rec.row_at(l, n - 1);
            let mut line = String::new();
            if t == 0 { for c in 0..rec.column_count(l) { print!("{} ", rec.column(l, c).0); } println!(); }
            for c in 0..rec.column_count(l) { let (name, _) = rec.column(l, c); if want.iter().any(|w| name == *w) { line += &format!("{name}={:.2} ", row[c]); } }
            println!("   {line}");
            println!("{t} pose ({:.2},{:.2},{:.2}) {:?} ball ({:.2},{:.2}) cmd {:?} role {}", r.pose.x, r.pose.y, r.pose.theta, r.activity, world.ball().pos.x, world.ball().pos.y, cmds[1], brains[1].role());
        }
    }
}
}
