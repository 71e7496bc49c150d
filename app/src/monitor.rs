//! The live monitor of a match (`nbh match --monitor ADDR`): the runtime's
//! [`Monitor`](nbh_runtime::monitor::Monitor) with the tables a match records and the inhibition
//! graphs of the teams that play.

use std::net::SocketAddr;

use nbh_runtime::monitor::{Monitor, MonitorSink};

use crate::game::TeamName;

/// The inhibition structure of a shipped team (JSON, `nbh_behaviors::GRAPHS`).
pub fn team_graph(team: TeamName) -> Option<&'static str> {
    nbh_behaviors::GRAPHS.iter().find(|(name, _)| *name == team.name()).map(|(_, graph)| *graph)
}

/// A monitor for a match of `players` per side: its tables are the world's (no behaviors), then
/// the home team's robots, then the away team's, in the order `game::play` records them.
pub fn match_monitor(
    addr: SocketAddr,
    home: TeamName,
    away: TeamName,
    players: usize,
) -> Result<(Monitor, MonitorSink), String> {
    let mut graphs = vec![None];
    graphs.extend(std::iter::repeat_n(team_graph(home), players));
    graphs.extend(std::iter::repeat_n(team_graph(away), players));
    Monitor::start(addr, graphs)
}
