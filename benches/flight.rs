//! Full closed-loop flights: one per built-in scene and controller, on the scene's seeded
//! reference. Throughput in physics steps per second is reported through criterion's
//! `Throughput::Elements` (elements = RK4 steps of the flight; at the default 1 kHz physics
//! rate, thousands of steps per second are simulated seconds per wall second).
//!
//! `end_to_end/<scene>`: the se3 flight as `quadnav run` makes it — flight with its log, then
//! the CSV text of the log — and the summary-only flight campaigns fly; `csv/<scene>`: the CSV
//! text alone (elements = log rows).

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use quadnav::control::ControllerKind;
use quadnav::experiment::prepare;
use quadnav::output::log_csv;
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

fn end_to_end(c: &mut Criterion) {
    let kind = ControllerKind::Se3;
    for (name, _) in scene::BUILTIN {
        let prepared = prepare(scene::load(name, &[]).expect("built-in")).expect("plans");
        let flight = prepared.fly(kind);
        let steps = flight.summary.physics_steps as u64;
        let mut group = c.benchmark_group(format!("end_to_end/{name}"));
        group.sample_size(20);
        group.throughput(Throughput::Elements(steps));
        group.bench_function("se3+csv", |b| {
            b.iter(|| black_box(log_csv(&prepared.fly(kind).log)))
        });
        group.bench_function("se3-summary-only", |b| {
            b.iter(|| black_box(prepared.fly_summary(kind)))
        });
        group.finish();
        let mut group = c.benchmark_group(format!("csv/{name}"));
        group.sample_size(20);
        group.throughput(Throughput::Elements(flight.log.len() as u64));
        group.bench_function("log_csv", |b| b.iter(|| black_box(log_csv(&flight.log))));
        group.finish();
    }
}

/// The physics alone: 1 000 RK4 steps of 1 ms of eq. (3.1) with a constant input that keeps the
/// vehicle turning (elements = steps).
fn physics(c: &mut Criterion) {
    use quadnav::math::Vec3;
    use quadnav::vehicle::{rk4_step, Input, State, VehicleParams};
    let p = VehicleParams::default();
    let u = Input {
        thrust: p.hover_thrust() * 1.01,
        torque: Vec3::new(1e-4, -2e-4, 5e-5),
    };
    let mut group = c.benchmark_group("physics");
    group.throughput(Throughput::Elements(1000));
    group.bench_function("rk4_step", |b| {
        b.iter(|| {
            let mut s = State::at_rest(Vec3::new(0.0, 0.0, 1.0), 0.3);
            for _ in 0..1000 {
                s = rk4_step(&p, black_box(&s), &u, Vec3::ZERO, Vec3::ZERO, 1e-3);
            }
            s
        })
    });
    group.finish();
}

criterion_group!(benches, flights, end_to_end, physics);
criterion_main!(benches);
