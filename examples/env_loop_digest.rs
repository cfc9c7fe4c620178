//! A digest of the learning environments' closed loop (the loop `env_loop_speed` times): the
//! bits of every state, η_min, ground clearance and sensed obstacle of STEPS control steps of
//! random actions per scene and mode, so that a speed change can be checked to leave the loop
//! bit-identical (run it before and after; the digests must match).
//!
//! ```text
//! cargo run --release --example env_loop_digest -- [STEPS] [SCENE...]
//! ```

use quadnav::control::AccelerationCommand;
use quadnav::experiment::prepare;
use quadnav::math::Vec3;
use quadnav::scene;
use quadnav::sim::{FixedReference, FlightOptions, Stepper};

/// FNV-1a over 64-bit words.
struct Digest(u64);

impl Digest {
    fn word(&mut self, w: u64) {
        for b in w.to_le_bytes() {
            self.0 ^= b as u64;
            self.0 = self.0.wrapping_mul(0x100_0000_01b3);
        }
    }
    fn f(&mut self, x: f64) {
        self.word(x.to_bits());
    }
    fn v(&mut self, v: Vec3) {
        self.f(v.x);
        self.f(v.y);
        self.f(v.z);
    }
}

/// The digest of `steps` steps of `p` with `options` (xorshift actions, seed 1) and the
/// episodes started.
fn run(p: &quadnav::experiment::Prepared, options: &FlightOptions, steps: usize) -> (u64, usize) {
    let mission = p.mission();
    let mut cmd = AccelerationCommand::new(&p.scene.control, &p.scene.vehicle);
    let mut source = FixedReference(&p.reference);
    let mut stepper = Stepper::new(&mission, &cmd, options, &source);
    let mut x: u64 = 1;
    let mut uniform = || {
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        (x >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    };
    let mut d = Digest(0xcbf2_9ce4_8422_2325);
    let mut episodes = 1;
    for _ in 0..steps {
        cmd.acceleration = 5.0 * Vec3::new(uniform(), uniform(), uniform());
        let going = stepper.step(&mission, &mut cmd, &mut source);
        let s = stepper.state();
        d.v(s.position);
        d.v(s.velocity);
        d.v(s.omega);
        d.f(s.attitude.x);
        d.f(s.attitude.y);
        d.f(s.attitude.z);
        d.f(s.attitude.w);
        let body = stepper.body();
        d.f(body.distance);
        d.word(body.obstacle.map_or(u64::MAX, |o| o as u64));
        d.f(stepper.ground_clearance());
        for o in stepper.sensed() {
            d.word(o.index as u64);
            d.f(o.distance);
            d.v(o.gradient);
            d.v(o.velocity);
            d.v(o.displacement);
        }
        let c = stepper.contacts();
        d.word(c.contacts as u64);
        d.word(c.in_contact as u64);
        if !going || body.distance <= 0.0 {
            stepper = Stepper::new(&mission, &cmd, options, &source);
            episodes += 1;
        }
    }
    (d.0, episodes)
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let steps: usize = match args.next() {
        Some(a) => a
            .parse()
            .map_err(|_| format!("STEPS must be a count, got `{a}`"))?,
        None => 50_000,
    };
    let mut scenes: Vec<String> = args.collect();
    if scenes.is_empty() {
        scenes = scene::BUILTIN.iter().map(|(n, _)| n.to_string()).collect();
    }
    for name in &scenes {
        let p = prepare(scene::load(name, &[])?)?;
        for (mode, options) in [
            ("observed", FlightOptions::observed()),
            ("summary_only", FlightOptions::summary_only()),
            ("contacts_only", FlightOptions::contacts_only()),
        ] {
            let (digest, episodes) = run(&p, &options, steps);
            println!("{name} {mode}: {digest:016x} ({episodes} episodes)");
        }
    }
    Ok(())
}
