//! Full closed-loop flights: one per built-in scene and controller, on the scene's seeded
//! reference. Throughput in physics steps per second is reported through criterion's
//! `Throughput::Elements` (elements = RK4 steps of the flight).

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use quadnav::control::ControllerKind;
use quadnav::experiment::prepare;
use quadnav::scene;
use std::hint::black_box;

fn flights(c: &mut Criterion) {
    for (name, _) in scene::BUILTIN {
        let prepared = prepare(scene::load(name, &[]).expect("built-in")).expect("plans");
        let mut group = c.benchmark_group(format!("flight/{name}"));
        group.sample_size(20);
        for kind in ControllerKind::ALL {
            let steps = prepared.fly(kind).summary.physics_steps as u64;
            group.throughput(Throughput::Elements(steps));
            group.bench_function(kind.name(), |b| b.iter(|| black_box(prepared.fly(kind))));
        }
        group.finish();
    }
}

criterion_group!(benches, flights);
criterion_main!(benches);
