//! Cost of the per-step primitives generated code calls: `cargo bench -p nbh-runtime --bench
//! primitives`. Prints criterion's median of each at the end.

use std::hint::black_box;

use criterion::Criterion;
use nbh_runtime::Vec3;
use nbh_runtime::aggregate::{Any, Max, Mean};
use nbh_runtime::arbitration::{Blend, Discrete, clamp_activation, inhibit};
use nbh_runtime::guard::{FaultCounter, guard_finite};
use nbh_runtime::prev::PrevRing;
use nbh_runtime::timers::{ActiveTimer, Hysteresis};

fn arbitration(c: &mut Criterion) {
    let mut g = c.benchmark_group("arbitration");
    g.bench_function("clamp_activation", |b| b.iter(|| clamp_activation(black_box(1.3))));
    g.bench_function("inhibit_3", |b| b.iter(|| inhibit(black_box(0.9), black_box(&[0.2, 0.5, 0.1]))));
    g.bench_function("blend_vec3_3_writers", |b| {
        let prev = Vec3::new(0.1, 0.0, 0.2);
        b.iter(|| {
            let p = black_box(prev);
            p + Vec3::blend_term(p, 0.4, black_box(0.7), Vec3::new(0.2, 0.0, 0.0))
                + Vec3::blend_term(p, 0.6, black_box(0.2), Vec3::new(0.0, 0.1, 0.5))
                + Vec3::blend_term(p, 1.0, black_box(0.1), Vec3::zeros())
        })
    });
    g.bench_function("discrete_4_offers", |b| {
        b.iter(|| {
            let mut d = Discrete::new();
            d.offer(black_box(0.3), 1_u8);
            d.offer(black_box(0.8), 2);
            d.offer(black_box(0.8), 3);
            d.offer(black_box(0.1), 4);
            d.resolve_default(0)
        })
    });
    g.finish();
}

fn state(c: &mut Criterion) {
    let mut g = c.benchmark_group("state");
    g.bench_function("mean_vec3_push2_take", |b| {
        let mut m = Mean::<Vec3>::new(Vec3::zeros());
        b.iter(|| {
            m.push(black_box(Vec3::new(1.0, 2.0, 3.0)));
            m.push(black_box(Vec3::new(1.0, 0.0, 3.0)));
            m.take()
        })
    });
    g.bench_function("max_any_push2_take", |b| {
        let (mut m, mut a) = (Max::<f64>::new(0.0), Any::new(false));
        b.iter(|| {
            m.push(black_box(0.4));
            m.push(black_box(0.7));
            a.push(black_box(false));
            a.push(black_box(true));
            (m.take(), a.take())
        })
    });
    g.bench_function("active_timer_hysteresis", |b| {
        let (mut t, mut h) = (ActiveTimer::new(), Hysteresis::new());
        b.iter(|| t.update(black_box(0.6), 0.024) + h.update(black_box(0.5), 0.3, 0.7) as u8 as f64)
    });
    g.bench_function("prev_ring_k4_get_push", |b| {
        let mut r = PrevRing::<Vec3, 4>::new(Vec3::zeros());
        b.iter(|| {
            let v = r.get(black_box(4));
            r.push(black_box(v + Vec3::new(1.0, 0.0, 0.0)));
            v
        })
    });
    g.bench_function("guard_finite_vec3", |b| {
        let mut f = FaultCounter::new();
        b.iter(|| guard_finite(Vec3::zeros(), black_box(Vec3::new(0.1, f64::NAN, 0.0)), &mut f))
    });
    g.finish();
}

mod common;

fn main() {
    let mut c = Criterion::default().configure_from_args();
    arbitration(&mut c);
    state(&mut c);
    c.final_summary();
    common::print_medians(&[
        "arbitration/clamp_activation",
        "arbitration/inhibit_3",
        "arbitration/blend_vec3_3_writers",
        "arbitration/discrete_4_offers",
        "state/mean_vec3_push2_take",
        "state/max_any_push2_take",
        "state/active_timer_hysteresis",
        "state/prev_ring_k4_get_push",
        "state/guard_finite_vec3",
    ]);
}
