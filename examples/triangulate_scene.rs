//! Writes a scene's obstacles (at rest) as one Wavefront OBJ, one object per obstacle: boxes
//! exactly, cylinders as 32-sided prisms, spheres as UV spheres of 24 meridians (the
//! triangulation of `bench/open3d/raycast.py`). With `--boxes-only`, only the obstacles made of
//! boxes. The built-in mesh `scenes/meshes/small_office.obj` is
//! `cargo run --release --example triangulate_scene -- office --boxes-only --known-only`.

use quadnav::world::mesh::{triangulate, write_obj};
use quadnav::world::Primitive;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let scene = args.first().map_or("office", |s| s.as_str());
    let boxes_only = args.iter().any(|a| a == "--boxes-only");
    let known_only = args.iter().any(|a| a == "--known-only");
    let s = quadnav::scene::load(scene, [])?;
    let mut objects = Vec::new();
    for ob in &s.world.obstacles {
        if (known_only && !ob.known)
            || (boxes_only
                && !ob
                    .parts()
                    .iter()
                    .all(|p| matches!(p, Primitive::Cuboid { .. })))
        {
            continue;
        }
        let (mut v, mut t) = (Vec::new(), Vec::new());
        for p in ob.parts() {
            let (pv, pt) = triangulate(
                p,
                32.min(if matches!(p, Primitive::Sphere { .. }) {
                    24
                } else {
                    32
                }),
            );
            let base = v.len() as u32;
            v.extend(pv);
            t.extend(pt.into_iter().map(|k| k.map(|i| i + base)));
        }
        objects.push((ob.name.clone(), v, t));
    }
    let n: usize = objects.iter().map(|o| o.2.len()).sum();
    let header = format!(
        "quadnav: the obstacles of scene `{}` at rest, triangulated ({n} triangles).\n\
         Written by `cargo run --release --example triangulate_scene -- {}`.",
        s.name,
        args.join(" ")
    );
    print!("{}", write_obj(&header, &objects));
    Ok(())
}
