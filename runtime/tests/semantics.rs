//! One program's worth of semantics, computed by hand: two layers at a 1:2 rate, aggregates over
//! the lower layer, inhibition chains, blending with several writers and gains, discrete
//! arbitration with ties, timers and `prev`, called in the order generated code calls them.

use nbh_runtime::aggregate::{Max, Mean};
use nbh_runtime::arbitration::{Blend, Discrete, clamp_activation, inhibit};
use nbh_runtime::clock::Tick;
use nbh_runtime::prev::PrevRing;
use nbh_runtime::timers::{ActiveTimer, SinceTimer};

const EPS: f64 = 1e-12;

#[test]
fn two_layers_over_five_ticks() {
    // Lower layer: a sensor x per tick. Upper layer (period 2): mean(x), max(x).
    let xs = [0.2, 0.6, 1.0, 0.4, 0.0];
    let mut mean = Mean::<f64>::new(0.0);
    let mut max = Max::<f64>::new(0.0);
    let mut prev_mean = PrevRing::<f64, 2>::new(-1.0);
    let mut gait = 0.0_f64;
    let mut kick_timer = ActiveTimer::new();
    let mut high = SinceTimer::new();
    let mut seen = Vec::new();
    for (n, &x) in xs.iter().enumerate() {
        let tick = Tick::new(n as u64, 12_000);
        // sense, bottom-up: the lower layer samples, feeding the aggregates
        mean.push(x);
        max.push(x);
        if !tick.is_due(2) {
            continue;
        }
        let m = mean.take();
        let mx = max.take();
        // behaviors (priority Kick > Walk > Search, expanded): desired activations from sensors
        let kick_d = clamp_activation(2.0 * m - 1.0);
        let walk_d = clamp_activation(m * 1.25);
        let search_d = clamp_activation(1.0 - m);
        let kick = inhibit(kick_d, &[]);
        let walk = inhibit(walk_d, &[kick_d]);
        let search = inhibit(search_d, &[kick_d, walk_d]);
        // continuous actuator gait: Walk (τ 0.5, g 1.0) and Search (τ 1.0, g -1.0) both write
        let prev = gait;
        gait = prev + f64::blend_term(prev, 0.5, walk, 1.0) + f64::blend_term(prev, 1.0, search, -1.0);
        // discrete actuator: Kick and Walk offer the same α on a tie, Kick is declared first
        let mut d = Discrete::new();
        d.offer(kick, "kick");
        d.offer(walk, "walk");
        let action = d.resolve_default("none");
        let t_kick = kick_timer.update(kick, 0.024);
        let t_high = high.update(mx > 0.5, 0.024);
        let m2 = prev_mean.get(2);
        prev_mean.push(m);
        seen.push((n, m, mx, kick, walk, search, gait, action, t_kick, t_high, m2));
    }
    // tick 0: x = {0.2}: m 0.2, max 0.2; â = (kick 0, walk 0.25, search 0.8)
    //   walk = 0.25, search = min(0.8 - 0, max(0, 0.8 - 0.25)) = 0.55
    //   gait = 0 + 0.5·0.25·(1 - 0) + 1·0.55·(-1 - 0) = 0.125 - 0.55 = -0.425
    //   discrete: best α 0.25 < 0.5 → "none"
    // tick 2: x = {0.6, 1.0}: m 0.8, max 1.0; â = (0.6, 1.0, 0.2)
    //   kick 0.6, walk = 1.0 - 0.6 = 0.4, search = min(0, 0) = 0
    //   gait = -0.425 + 0.5·0.4·(1 + 0.425) = -0.425 + 0.285 = -0.14
    //   discrete: kick 0.6 ≥ 0.5 → "kick"; kick timer starts (0 s); max > 0.5 starts (0 s)
    // tick 4: x = {0.4, 0.0}: m 0.2, max 0.4; as tick 0 but gait from -0.14:
    //   gait = -0.14 + 0.5·0.25·1.14 + 0.55·(-1 + 0.14) = -0.14 + 0.1425 - 0.473 = -0.4705
    //   kick inactive → timer 0; condition false → 0; prev(mean, 2) = 0.2 (tick 0)
    let expect = [
        (0, 0.2, 0.2, 0.0, 0.25, 0.55, -0.425, "none", 0.0, 0.0, -1.0),
        (2, 0.8, 1.0, 0.6, 0.4, 0.0, -0.14, "kick", 0.0, 0.0, -1.0),
        (4, 0.2, 0.4, 0.0, 0.25, 0.55, -0.4705, "none", 0.0, 0.0, 0.2),
    ];
    assert_eq!(seen.len(), expect.len());
    for (got, want) in seen.iter().zip(expect) {
        assert_eq!((got.0, got.7), (want.0, want.7));
        let g = [got.1, got.2, got.3, got.4, got.5, got.6, got.8, got.9, got.10];
        let w = [want.1, want.2, want.3, want.4, want.5, want.6, want.8, want.9, want.10];
        for (a, b) in g.iter().zip(w) {
            assert!((a - b).abs() < EPS, "tick {}: {g:?} vs {w:?}", got.0);
        }
    }
}

#[test]
fn timers_count_layer_steps_while_active() {
    let mut t = ActiveTimer::new();
    let alphas = [0.0, 0.3, 0.9, 1.0, 0.0, 0.5];
    let got: Vec<f64> = alphas.iter().map(|&a| t.update(a, 0.048)).collect();
    assert_eq!(got, [0.0, 0.0, 0.048, 2.0 * 0.048, 0.0, 0.0]);
}
