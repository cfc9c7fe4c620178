//! Rigid-body dynamics and the RK4 integrator against closed-form physics.

use quadnav::math::{Mat3, Quat, Vec3, GRAVITY};
use quadnav::vehicle::{rk4_step, Input, State, VehicleParams};

fn fly(p: &VehicleParams, s0: State, u: Input, f_e: Vec3, dt: f64, t: f64) -> State {
    let n = (t / dt).round() as usize;
    let mut s = s0;
    for _ in 0..n {
        s = rk4_step(p, &s, &u, f_e, Vec3::ZERO, dt);
    }
    s
}

#[test]
fn hover_is_an_equilibrium() {
    // GIVEN a level vehicle at rest with thrust m g and no torque
    let p = VehicleParams::default();
    let s0 = State::at_rest(Vec3::new(1.0, 2.0, 3.0), 0.7);
    let u = Input {
        thrust: p.mass * GRAVITY,
        torque: Vec3::ZERO,
    };
    // WHEN it is integrated for 20 s at 1 kHz
    let s = fly(&p, s0, u, Vec3::ZERO, 1e-3, 20.0);
    // THEN it has not moved
    assert!(
        (s.position - s0.position).length() < 1e-9,
        "{:?}",
        s.position
    );
    assert!(s.velocity.length() < 1e-9);
    assert!(s.omega.length() < 1e-12);
    assert!(s.attitude.angle_between(s0.attitude) < 1e-12);
}

#[test]
fn free_fall_matches_half_g_t_squared() {
    // GIVEN zero thrust from rest at 100 m
    let p = VehicleParams::default();
    let s0 = State::at_rest(Vec3::new(0.0, 0.0, 100.0), 0.0);
    let s = fly(&p, s0, Input::default(), Vec3::ZERO, 1e-3, 2.0);
    // THEN z = z0 − g t²/2 and ż = −g t (RK4 is exact on a quadratic)
    let expected = 100.0 - 0.5 * GRAVITY * 4.0;
    assert!((s.position.z - expected).abs() < 1e-9, "{}", s.position.z);
    assert!((s.velocity.z + GRAVITY * 2.0).abs() < 1e-9);
    assert!(s.position.x.abs() < 1e-12 && s.position.y.abs() < 1e-12);
}

#[test]
fn a_constant_external_force_accelerates_the_hovering_vehicle_by_f_over_m() {
    let p = VehicleParams::default();
    let s0 = State::at_rest(Vec3::ZERO, 0.0);
    let u = Input {
        thrust: p.mass * GRAVITY,
        torque: Vec3::ZERO,
    };
    let f = Vec3::new(1.0, -0.5, 0.0);
    let s = fly(&p, s0, u, f, 1e-3, 1.0);
    let expected = f / p.mass * 0.5;
    assert!((s.position - expected).length() < 1e-9);
}

fn tumbling(dt: f64) -> State {
    // A coupled motion: tilted thrust while the body spins about all axes.
    let p = VehicleParams::default();
    let mut s0 = State::at_rest(Vec3::ZERO, 0.0);
    s0.attitude = quadnav::math::quat_from_rpy(0.3, -0.2, 0.1);
    s0.omega = Vec3::new(2.0, -1.0, 3.0);
    let u = Input {
        thrust: 6.0,
        torque: Vec3::new(1e-3, -2e-3, 5e-4),
    };
    fly(&p, s0, u, Vec3::ZERO, dt, 1.0)
}

fn state_error(a: &State, b: &State) -> f64 {
    (a.position - b.position).length()
        + (a.velocity - b.velocity).length()
        + (a.omega - b.omega).length()
        + a.attitude.angle_between(b.attitude)
}

#[test]
fn rk4_error_falls_about_sixteenfold_when_the_step_halves() {
    // GIVEN a reference solution with a very small step
    let truth = tumbling(1e-3 / 16.0);
    // WHEN the same motion is integrated with dt and dt/2
    let e1 = state_error(&tumbling(1e-2), &truth);
    let e2 = state_error(&tumbling(5e-3), &truth);
    // THEN the error ratio is that of a fourth-order method
    let ratio = e1 / e2;
    assert!(e1 > 1e-12, "error too small to measure: {e1}");
    assert!(
        (12.0..20.0).contains(&ratio),
        "ratio {ratio} (e1 {e1}, e2 {e2})"
    );
}

#[test]
fn torque_free_spin_conserves_angular_momentum_and_energy() {
    let p = VehicleParams::default();
    let mut s = State::at_rest(Vec3::ZERO, 0.0);
    s.omega = Vec3::new(4.0, 0.5, 2.0);
    let momentum = |s: &State| Mat3::from_quat(s.attitude) * (p.inertia * s.omega);
    let energy = |s: &State| 0.5 * s.omega.dot(p.inertia * s.omega);
    let (l0, e0) = (momentum(&s), energy(&s));
    let u = Input {
        thrust: 0.0,
        torque: Vec3::ZERO,
    };
    for _ in 0..5000 {
        s = rk4_step(&p, &s, &u, Vec3::ZERO, Vec3::ZERO, 1e-3);
    }
    assert!((momentum(&s) - l0).length() / l0.length() < 1e-8);
    assert!((energy(&s) - e0).abs() / e0 < 1e-8);
    assert!((s.attitude.length() - 1.0).abs() < 1e-12);
    let _ = Quat::IDENTITY;
}
