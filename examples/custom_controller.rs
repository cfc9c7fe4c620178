//! Your own controller in the loop: a PID position law on the vehicle's mass, with quadnav's
//! attitude layer, flown through the `Controller` trait on the office scene next to the
//! built-in impedance controller with virtual repulsive forces.
//!
//! `cargo run --release --example custom_controller`

use quadnav::control::attitude::command_from_force;
use quadnav::math::GRAVITY;
use quadnav::prelude::*;

/// `f_d = m (k_p e + k_d ė + k_i ∫e dt + g e₃)`, then quadnav's attitude PD (eq. 3.6).
struct Pid {
    config: ControlConfig,
    kp: f64,
    kd: f64,
    ki: f64,
    integral: Vec3,
}

impl Controller for Pid {
    fn name(&self) -> &'static str {
        "pid"
    }

    fn update(&mut self, input: &ControlInput<'_>) -> Result<Command, ControlError> {
        check_input(input)?; // refuse non-finite inputs instead of commanding on them
        let r = input.reference;
        let e = r.position - input.state.position;
        let e_dot = r.velocity - input.state.velocity;
        self.integral += e * input.dt; // dt: the control period (s)
        let m = input.vehicle.mass; // the scene's vehicle
        let f_d = m * (self.kp * e + self.kd * e_dot + self.ki * self.integral + GRAVITY * Vec3::Z);
        command_from_force(f_d, Vec3::ZERO, input.state, r.yaw, &self.config)
    }
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let prepared = prepare(scene::load("office", ["planner.seed=3"])?)?;
    let mut pid = Pid {
        config: prepared.scene.control.clone(),
        kp: 6.25,
        kd: 5.0,
        ki: 0.5,
        integral: Vec3::ZERO,
    };
    let mine = prepared.fly_with(&mut pid);
    let vrf = prepared.fly(ControllerKind::Vrf);
    for f in [&mine, &vrf] {
        let s = &f.summary;
        println!(
            "{}/{:>3}: {:<24} contacts {}  RMS error {:.3} m  {} log rows",
            s.scene,
            s.controller,
            s.outcome.name(),
            s.contacts,
            s.rms_tracking_error_m,
            f.log.len()
        );
    }
    assert_eq!(mine.summary.scene, "office");
    Ok(())
}
