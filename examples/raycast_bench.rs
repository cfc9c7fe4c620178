//! Rays per second of quadnav's ray casting on the office, the yardstick of
//! `bench/open3d/compare.sh`: a 64 × 48 depth camera (87° × 58°) from 2 000 seeded poses inside
//! the office (6 144 000 rays), cast on the office's primitives (analytic) and on the office
//! triangulated (boxes exactly, cylinders 32-sided, spheres 24 × 12: one mesh), on 1 and 2
//! threads, best of 5.
//!
//! `cargo run --release --example raycast_bench -- [OUT_DIR]` also writes `OUT_DIR/office.obj`
//! and `OUT_DIR/rays.f32` (origin and direction per ray, little-endian f32) for Open3D.
//!
//! `raycast_bench --once prim|mesh POSES [THREADS]` casts the rays of the first `POSES` poses
//! once (on one thread unless `THREADS` is given) and prints the hit count and the sum of the
//! ranges (m): the run to count instructions per ray with `valgrind --tool=callgrind` (the
//! difference of two pose counts divided by the difference of their rays removes the setup),
//! or CPU time per ray with `perf stat` on 1 and 2 threads.

use quadnav::math::Vec3;
use quadnav::perception::{DepthConfig, RayPattern};
use quadnav::world::mesh::{triangulate, Mesh, MeshSource, TriMesh};
use quadnav::world::{Motion, Obstacle, Primitive, RayScene, World};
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

fn rate(world: &World, scene: &RayScene, rays: &[(Vec3, Vec3)], threads: usize) -> (f64, f64) {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    let mut best = f64::INFINITY;
    let mut hits = 0;
    for _ in 0..5 {
        let t = std::time::Instant::now();
        hits = pool.install(|| {
            rays.par_chunks(4096)
                .map(|c| {
                    c.iter()
                        .filter(|(o, d)| scene.cast(world, *o, *d, 1e3, 0.0).is_some())
                        .count()
                })
                .sum::<usize>()
        });
        best = best.min(t.elapsed().as_secs_f64());
    }
    (rays.len() as f64 / best, hits as f64 / rays.len() as f64)
}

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
        let (w, scene) = if kind == "prim" {
            (&world, RayScene::new(&world).without_ground())
        } else {
            (&mesh_world, RayScene::new(&mesh_world).without_ground())
        };
        let threads: usize = args.get(3).map_or(Ok(1), |p| p.parse())?;
        let cast = |c: &[(Vec3, Vec3)]| {
            c.iter()
                .filter_map(|(o, d)| scene.cast(w, *o, *d, 1e3, 0.0))
                .fold((0usize, 0.0f64), |(n, s), h| (n + 1, s + h.t))
        };
        // Summed chunk by chunk in order: the same sum whatever the thread count.
        let parts: Vec<(usize, f64)> = if threads == 1 {
            rays.chunks(4096).map(cast).collect()
        } else {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()?;
            pool.install(|| rays.par_chunks(4096).map(cast).collect())
        };
        let (hits, sum) = parts
            .iter()
            .fold((0, 0.0), |(n, s), &(m, t)| (n + m, s + t));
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
        let (r, h) = rate(&world, &prim, &rays, threads);
        println!(
            "quadnav primitives, {threads} thread(s): {:.2} M rays/s, hit fraction {h:.2}",
            r / 1e6
        );
        let (r, h) = rate(&mesh_world, &mesh, &rays, threads);
        println!(
            "quadnav mesh,       {threads} thread(s): {:.2} M rays/s, hit fraction {h:.2}",
            r / 1e6
        );
    }
    Ok(())
}
