//! Rays per second of quadnav's ray casting on the office, the yardstick of
//! `bench/open3d/compare.sh`: a 64 × 48 depth camera (87° × 58°) from 2 000 seeded poses inside
//! the office (6 144 000 rays), cast on the office's primitives (analytic) and on the office
//! triangulated (boxes exactly, cylinders 32-sided, spheres 24 × 12: one mesh), on 1 and 2
//! threads, best of 5: each pose's 3 072 rays cast as one bundle (`RayScene::cast_bundle`), and
//! each ray alone (`RayScene::cast`, "ray by ray").
//!
//! `cargo run --release --example raycast_bench -- [OUT_DIR]` also writes `OUT_DIR/office.obj`
//! and `OUT_DIR/rays.f32` (origin and direction per ray, little-endian f32) for Open3D.
//!
//! `raycast_bench --once prim|mesh|prim1|mesh1 POSES [THREADS]` casts the rays of the first
//! `POSES` poses once (on one thread unless `THREADS` is given; `prim1`, `mesh1` ray by ray)
//! and prints the hit count and the sum of the ranges (m), the same either way: the run to count
//! instructions per ray with `valgrind --tool=callgrind` (the difference of two pose counts
//! divided by the difference of their rays removes the setup), or CPU time per ray with
//! `perf stat` on 1 and 2 threads.

use quadnav::math::Vec3;
use quadnav::perception::{DepthConfig, RayPattern};
use quadnav::world::mesh::{triangulate, Mesh, MeshSource, TriMesh};
use quadnav::world::{Motion, Obstacle, Primitive, RayHit, RayScene, World};
use rand::{RngExt, SeedableRng};
use rayon::prelude::*;
use std::sync::Arc;

fn rays(poses: usize) -> Vec<(Vec3, Vec3)> {
    let pattern = RayPattern::depth(&DepthConfig::default());
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
    let mut out = Vec::with_capacity(poses * pattern.dirs.len());
    for _ in 0..poses {
        let p = Vec3::new(
            rng.random_range(0.3..9.7),
            rng.random_range(0.3..7.7),
            rng.random_range(0.5..2.0),
        );
        let yaw: f64 = rng.random_range(-std::f64::consts::PI..std::f64::consts::PI);
        let r = quadnav::math::Mat3::from_rotation_z(yaw);
        for d in &pattern.dirs {
            out.push((p, r * *d));
        }
    }
    out
}

/// Rays per second and the hit fraction, best of 5: each pose's rays as one bundle
/// (`RayScene::cast_bundle`) or, with `one_by_one`, each ray alone (`RayScene::cast`).
fn rate(
    world: &World,
    scene: &RayScene,
    rays: &[(Vec3, Vec3)],
    threads: usize,
    one_by_one: bool,
) -> (f64, f64) {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    let mut best = f64::INFINITY;
    let mut hits = 0;
    for _ in 0..5 {
        let t = std::time::Instant::now();
        hits = pool.install(|| {
            if one_by_one {
                rays.par_chunks(4096)
                    .map(|c| {
                        c.iter()
                            .filter(|(o, d)| scene.cast(world, *o, *d, 1e3, 0.0).is_some())
                            .count()
                    })
                    .sum::<usize>()
            } else {
                rays.par_chunks(POSE_RAYS)
                    .map_init(
                        || (Vec::new(), vec![None; POSE_RAYS]),
                        |(dirs, out), c| {
                            dirs.clear();
                            dirs.extend(c.iter().map(|r| r.1));
                            let out = &mut out[..c.len()];
                            scene.cast_bundle(world, c[0].0, dirs, 1e3, 0.0, out);
                            out.iter().filter(|h| h.is_some()).count()
                        },
                    )
                    .sum::<usize>()
            }
        });
        best = best.min(t.elapsed().as_secs_f64());
    }
    (rays.len() as f64 / best, hits as f64 / rays.len() as f64)
}

/// Rays of one pose (the camera's 64 × 48), consecutive in `rays`, from one origin.
const POSE_RAYS: usize = 64 * 48;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let once = args.first().is_some_and(|a| a == "--once");
    let out = if once { None } else { args.first().cloned() };
    let office = quadnav::scene::load("office", [])?;
    let world = office.world.clone();
    // The office triangulated into one mesh.
    let (mut v, mut t) = (Vec::new(), Vec::new());
    for ob in &world.obstacles {
        for p in ob.parts() {
            let seg = if matches!(p, Primitive::Sphere { .. }) {
                24
            } else {
                32
            };
            let (pv, pt) = triangulate(p, seg);
            let base = v.len() as u32;
            v.extend(pv);
            t.extend(pt.into_iter().map(|k| k.map(|i| i + base)));
        }
    }
    let tri = TriMesh::new(&v, &t, 1_000_000)?;
    let n_tri = tri.triangle_count();
    let mesh_world = World::new(vec![Obstacle::new(
        "office",
        vec![Primitive::Mesh(Arc::new(Mesh {
            source: MeshSource::Inline,
            shape: tri,
        }))],
        true,
        Motion::Static,
    )]);
    if once {
        let kind = args.get(1).map_or("mesh", String::as_str);
        let poses: usize = args.get(2).map_or(Ok(100), |p| p.parse())?;
        let rays = rays(poses);
        let (w, scene) = if kind.starts_with("prim") {
            (&world, RayScene::new(&world).without_ground())
        } else {
            (&mesh_world, RayScene::new(&mesh_world).without_ground())
        };
        let threads: usize = args.get(3).map_or(Ok(1), |p| p.parse())?;
        // Each pose's rays as one bundle, or (`prim1`, `mesh1`) each ray alone: the same hits.
        let one_by_one = kind.ends_with('1');
        let cast = |c: &[(Vec3, Vec3)], out: &mut [Option<RayHit>]| {
            if one_by_one {
                for (r, h) in c.iter().zip(out.iter_mut()) {
                    *h = scene.cast(w, r.0, r.1, 1e3, 0.0);
                }
            } else {
                let dirs: Vec<Vec3> = c.iter().map(|r| r.1).collect();
                scene.cast_bundle(w, c[0].0, &dirs, 1e3, 0.0, out);
            }
        };
        let mut hits = vec![None; rays.len()];
        if threads == 1 {
            for (c, out) in rays.chunks(POSE_RAYS).zip(hits.chunks_mut(POSE_RAYS)) {
                cast(c, out);
            }
        } else {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()?;
            pool.install(|| {
                rays.par_chunks(POSE_RAYS)
                    .zip(hits.par_chunks_mut(POSE_RAYS))
                    .for_each(|(c, out)| cast(c, out))
            });
        }
        // Summed chunk by chunk in order: the same sum whatever the thread count.
        let (hits, sum) = hits
            .chunks(4096)
            .map(|c| {
                c.iter()
                    .flatten()
                    .fold((0usize, 0.0f64), |(n, s), h| (n + 1, s + h.t))
            })
            .fold((0, 0.0), |(n, s), (m, t)| (n + m, s + t));
        println!(
            "{kind}: {} rays, {hits} hits, range sum {sum:.17e} m",
            rays.len()
        );
        return Ok(());
    }
    let rays = rays(2000);
    if let Some(dir) = out {
        let dir = std::path::Path::new(&dir);
        std::fs::create_dir_all(dir)?;
        let obj =
            quadnav::world::mesh::write_obj("the office triangulated", &[("office".into(), v, t)]);
        std::fs::write(dir.join("office.obj"), obj)?;
        let mut bytes = Vec::with_capacity(rays.len() * 24);
        for (o, d) in &rays {
            for x in [o.x, o.y, o.z, d.x, d.y, d.z] {
                bytes.extend_from_slice(&(x as f32).to_le_bytes());
            }
        }
        std::fs::write(dir.join("rays.f32"), bytes)?;
    }
    // No ground: Open3D's scene has none either.
    let prim = RayScene::new(&world).without_ground();
    let mesh = RayScene::new(&mesh_world).without_ground();
    println!(
        "{} rays (64x48 camera, 2000 poses); office: {} primitives, {n_tri} triangles",
        rays.len(),
        world
            .obstacles
            .iter()
            .map(|o| o.parts().len())
            .sum::<usize>()
    );
    for threads in [1, 2] {
        for (what, w, scene) in [
            ("primitives", &world, &prim),
            ("mesh,      ", &mesh_world, &mesh),
        ] {
            for one_by_one in [false, true] {
                let (r, h) = rate(w, scene, &rays, threads, one_by_one);
                println!(
                    "quadnav {what} {threads} thread(s){}: {:.2} M rays/s, hit fraction {h:.2}",
                    if one_by_one { ", ray by ray" } else { "" },
                    r / 1e6
                );
            }
        }
    }
    Ok(())
}
