//! RRT-Connect (with the taut shortcut) on each built-in scene. Each iteration plans with the
//! next seed of a fixed cycle 1..=20, so the figure is a seeded average over seeds.

use criterion::{criterion_group, criterion_main, Criterion};
use quadnav::planning::rrt_connect;
use quadnav::scene;
use std::hint::black_box;

fn planning(c: &mut Criterion) {
    let mut group = c.benchmark_group("rrt_connect");
    group.sample_size(30);
    for (name, _) in scene::BUILTIN {
        let s = scene::load(name, &[]).expect("built-in");
        let known = s.world.known();
        let mut seed = 0u64;
        group.bench_function(name, |b| {
            b.iter(|| {
                seed = seed % 20 + 1;
                let mut cfg = s.planner.clone();
                cfg.seed = seed;
                black_box(rrt_connect(&known, &s.bounds, s.start, s.goal, &cfg).expect("plans"))
            })
        });
        let mut raw = s.planner.clone();
        raw.shortcut = false;
        let mut seed = 0u64;
        group.bench_function(format!("{name}-no-shortcut"), |b| {
            b.iter(|| {
                seed = seed % 20 + 1;
                raw.seed = seed;
                black_box(rrt_connect(&known, &s.bounds, s.start, s.goal, &raw).expect("plans"))
            })
        });
    }
    group.finish();
}

criterion_group!(benches, planning);
criterion_main!(benches);
