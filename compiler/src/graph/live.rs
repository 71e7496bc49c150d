//! The inhibition structure of every layer instance of one program, for live views of a running
//! robot (`nbh match --monitor`, the runtime's `monitor`): which behaviors a layer has and who
//! inhibits whom, keyed by the layer's trace path, so a view can put it next to the values it
//! receives.
//!
//! Guarantees: one entry per layer instance of the [`Ir`], in its order, with the path the trace
//! schema uses (`team/player/soccer`); behaviors in declaration order (the order of the layer's
//! `activation` columns); inhibition as written (groups and priority chains, indices into
//! `behaviors`), so the size is linear in the source even for long chains. A chain `A > B > C`
//! means every transitive pair, as in the program's semantics.

use serde::Serialize;

use crate::hir::Hir;
use crate::ir::{Ir, LayerInstId};

/// One layer instance.
#[derive(Clone, Debug, PartialEq, Eq, Serialize)]
pub struct LiveLayer {
    /// The trace path, `team/player/soccer`.
    pub path: String,
    /// Behavior names, in declaration order.
    pub behaviors: Vec<String>,
    /// `inhibit targets by inhibitors;`: every inhibitor inhibits every target.
    pub groups: Vec<LiveGroup>,
    /// `priority A > B > ...;`, highest first: each member inhibits every member after it.
    pub chains: Vec<Vec<u32>>,
}

/// One `inhibit … by …;` statement.
#[derive(Clone, Debug, PartialEq, Eq, Serialize)]
pub struct LiveGroup {
    pub inhibitors: Vec<u32>,
    pub targets: Vec<u32>,
}

/// The inhibition structure of every layer instance of `ir`.
pub fn live_layers(hir: &Hir, ir: &Ir) -> Vec<LiveLayer> {
    let ids = |list: &[crate::hir::BehaviorId]| list.iter().map(|b| b.index() as u32).collect::<Vec<u32>>();
    (0..ir.layers.len())
        .map(|i| {
            let def = ir.layer_def(hir, LayerInstId(i as u32));
            LiveLayer {
                path: ir.layers[i].path.clone(),
                behaviors: def.behaviors.iter().map(|b| b.name.clone()).collect(),
                groups: def
                    .inhibitions
                    .groups
                    .iter()
                    .map(|g| LiveGroup { inhibitors: ids(&g.inhibitors), targets: ids(&g.targets) })
                    .collect(),
                chains: def.inhibitions.chains.iter().map(|c| ids(c)).collect(),
            }
        })
        .collect()
}

/// [`live_layers`] as JSON (what `nbh_behaviors::GRAPHS` embeds and the monitor serves).
pub fn live_json(hir: &Hir, ir: &Ir) -> String {
    // Serializing plain strings and integers cannot fail.
    serde_json::to_string(&live_layers(hir, ir)).unwrap_or_else(|_| "[]".into())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lists_every_layer_instance_with_groups_and_chains_as_written() {
        let source = "
            agent Leg { layer joints period 12 ms {
                actuator a: real = 0.0 tau 0.1;
                behavior Stand { activation = 1; a <- 0.0; }
            } }
            agent Robot {
                part left: Leg;
                part right: Leg;
                layer play period 24 ms {
                    actuator walk: real = 0.0 tau 0.1;
                    behavior Wait { activation = 1; walk <- 0.0; }
                    behavior Kick { activation = 0.5; walk <- 1.0; }
                    behavior Walk { activation = 0.2; walk <- 2.0; }
                    behavior Look { activation = 0.1; walk <- 3.0; }
                    priority Wait > Kick > Walk;
                    inhibit Look by Kick, Walk;
                }
            }
            program Demo { period 12 ms; root robot: Robot; }
        ";
        let checked = crate::check_sources(&[("demo.nbh", source)]);
        assert!(!checked.has_errors(), "{:?}", checked.diagnostics);
        let ir = crate::lower::lower(&checked.hir, &checked.hir.programs[0]).unwrap();
        let layers = live_layers(&checked.hir, &ir);
        let paths: Vec<&str> = layers.iter().map(|l| l.path.as_str()).collect();
        assert_eq!(paths.len(), 3, "{paths:?}");
        let play = layers.iter().find(|l| l.path.ends_with("play")).expect("the play layer");
        assert_eq!(play.behaviors, ["Wait", "Kick", "Walk", "Look"]);
        assert_eq!(play.chains, [vec![0, 1, 2]]);
        assert_eq!(play.groups, [LiveGroup { inhibitors: vec![1, 2], targets: vec![3] }]);
        let leg = layers.iter().find(|l| l.path.ends_with("joints")).expect("a leg");
        assert_eq!((leg.behaviors.len(), leg.chains.len(), leg.groups.len()), (1, 0, 0));
        let json: serde_json::Value = serde_json::from_str(&live_json(&checked.hir, &ir)).unwrap();
        assert_eq!(json.as_array().map(Vec::len), Some(3));
    }
}
