//! A scene built in code: a hall with two pillars and a ball crossing the path, validated by
//! the same checks as a scene file, planned, flown by two controllers, and written as TOML.
//!
//! `cargo run --release --example scene_in_code`

use quadnav::prelude::*;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let bounds = Bounds::new(Vec3::ZERO, Vec3::new(12.0, 6.0, 3.0))?;
    let start = Vec3::new(1.0, 3.0, 0.02); // resting on the floor
    let goal = Vec3::new(11.0, 3.0, 1.2);
    let ball = Obstacle::sphere("ball", Vec3::ZERO, 0.3)?
        .moving(Motion::crossing(
            4.0,                       // on the reference point r_r(4 s) at 4 s …
            Vec3::new(0.0, -1.0, 0.0), // … crossing it at 1 m/s
            1.0,
            8.0,
            Vec3::new(0.3, 0.0, 0.0),
        )?)?
        .unknown(); // only sensed online
    let mut control = ControlConfig::default();
    control.vrf.k_m = 3.0; // react strongly to approaching obstacles (eq. 6.1)
    let scene = Scene::builder(bounds, start, goal, 10.0)
        .control(control)
        .name("hall")
        .description("two pillars and a ball crossing the path")
        .controllers([ControllerKind::Se3, ControllerKind::Vrf])
        .seed(2)
        .obstacle(Obstacle::cylinder(
            "pillar-1",
            Vec3::new(4.0, 2.5, 1.5),
            0.4,
            3.0,
        )?)
        .obstacle(Obstacle::cylinder(
            "pillar-2",
            Vec3::new(8.0, 3.5, 1.5),
            0.4,
            3.0,
        )?)
        .obstacle(ball)
        .build()?; // Scene::validate: the same field-named checks as a file

    let prepared = prepare(scene)?; // RRT-Connect, constant-speed timing law, crossing anchored
    for &kind in &prepared.scene.controllers {
        let s = prepared.fly(kind).summary;
        println!(
            "{:>4}: {:<24} contacts {} {:?}  min η_min {:.3} m  RMS error {:.3} m",
            s.controller,
            s.outcome.name(),
            s.contacts,
            s.contact_obstacles,
            s.min_eta_min_m,
            s.rms_tracking_error_m
        );
    }
    // The scene writes itself as TOML that loads back into an equal scene.
    let text = prepared.scene.to_toml()?;
    let again = scene::parse(&text, "hall.toml", [])?;
    assert_eq!(again.world, prepared.scene.world.clone().without_anchors());
    println!("scene.toml: {} lines", text.lines().count());
    Ok(())
}

/// Crossing anchors are resolved by `prepare` and not written to TOML.
trait WithoutAnchors {
    fn without_anchors(self) -> Self;
}

impl WithoutAnchors for World {
    fn without_anchors(mut self) -> Self {
        for ob in &mut self.obstacles {
            if let Motion::Crossing { anchor, .. } = &mut ob.motion {
                *anchor = Vec3::ZERO;
            }
        }
        self
    }
}
