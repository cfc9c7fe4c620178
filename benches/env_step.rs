//! The learning environments' closed loop, as `quadnav.vector.QuadnavVectorEnv` steps each of
//! its environments (without the observation and the Python call): the agent's acceleration
//! through the attitude layer, seeded random actions of up to 5 m/s² per axis, the exact η_min
//! only where a contact may be (`FlightOptions::contacts_only`), a new episode after each
//! contact or end. `env_step/<scene>`: 1 000 control steps (elements = control steps, so the
//! throughput is environment steps per second of one thread).
//!
//! ```text
//! cargo bench --bench env_step
//! ```

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use quadnav::control::AccelerationCommand;
use quadnav::experiment::{prepare, Prepared};
use quadnav::math::Vec3;
use quadnav::scene;
use quadnav::sim::{FixedReference, FlightOptions, Stepper};
use std::hint::black_box;

/// Control steps per iteration.
const STEPS: usize = 1_000;

/// The loop of one environment: its stepper, its agent and the action generator's state.
struct Env<'a> {
    p: &'a Prepared,
    cmd: AccelerationCommand,
    stepper: Stepper,
    x: u64,
}

impl<'a> Env<'a> {
    fn new(p: &'a Prepared) -> Self {
        let mission = p.mission();
        let cmd = AccelerationCommand::new(&p.scene.control, &p.scene.vehicle);
        let source = FixedReference(&p.reference);
        let stepper = Stepper::new(&mission, &cmd, &FlightOptions::contacts_only(), &source);
        Env {
            p,
            cmd,
            stepper,
            x: 1,
        }
    }

    /// A uniform draw in [−1, 1) (xorshift64).
    fn uniform(&mut self) -> f64 {
        self.x ^= self.x << 13;
        self.x ^= self.x >> 7;
        self.x ^= self.x << 17;
        (self.x >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    }

    /// `n` control steps with random actions.
    fn steps(&mut self, n: usize) {
        let mission = self.p.mission();
        let mut source = FixedReference(&self.p.reference);
        for _ in 0..n {
            let a = Vec3::new(self.uniform(), self.uniform(), self.uniform());
            self.cmd.acceleration = 5.0 * a;
            if !self.stepper.step(&mission, &mut self.cmd, &mut source)
                || self.stepper.body().distance <= 0.0
            {
                self.stepper = Stepper::new(
                    &mission,
                    &self.cmd,
                    &FlightOptions::contacts_only(),
                    &source,
                );
            }
            black_box(self.stepper.state());
        }
    }
}

fn env_step(c: &mut Criterion) {
    let mut group = c.benchmark_group("env_step");
    group.sample_size(20);
    group.throughput(Throughput::Elements(STEPS as u64));
    for (name, _) in scene::BUILTIN {
        let p = prepare(scene::load(name, &[]).expect("built-in")).expect("plans");
        let mut env = Env::new(&p);
        group.bench_function(name.to_string(), |b| b.iter(|| env.steps(STEPS)));
    }
    group.finish();
}

criterion_group!(benches, env_step);
criterion_main!(benches);
