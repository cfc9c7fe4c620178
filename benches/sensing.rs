//! What seeing costs: the office flown by `vrf+cbf` through the oracle, a 64 × 48 depth camera
//! at 30 Hz and a 16 × 360 LiDAR at 10 Hz (`sensing/office/<model>`, summary-only flights as
//! campaigns fly them), and ray casting on the office's primitives and on the office as one
//! triangle mesh (`raycast/office/<primitives|mesh>`, elements = rays: a 64 × 48 camera from
//! 200 seeded poses). The comparison with Open3D is `bench/open3d/compare.sh`.

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use quadnav::control::ControllerSpec;
use quadnav::experiment::prepare;
use quadnav::math::Vec3;
use quadnav::perception::{DepthConfig, RayPattern};
use quadnav::world::mesh::{triangulate, Mesh, MeshSource, TriMesh};
use quadnav::world::{Motion, Obstacle, Primitive, RayScene, World};
use rand::{RngExt, SeedableRng};
use std::hint::black_box;
use std::sync::Arc;

fn flights(c: &mut Criterion) {
    let spec: ControllerSpec = "vrf+cbf".parse().expect("a controller");
    let mut group = c.benchmark_group("sensing/office");
    group.sample_size(10);
    for (model, sets) in [
        ("oracle", vec!["sensing.model=oracle"]),
        ("depth_64x48_30hz", vec!["sensing.model=depth"]),
        ("lidar_16x360_10hz", vec!["sensing.model=lidar"]),
    ] {
        let p = prepare(quadnav::scene::load("office", sets).expect("office")).expect("plans");
        group.bench_function(model, |b| b.iter(|| black_box(p.fly_summary(spec))));
    }
    group.finish();
}

fn raycast(c: &mut Criterion) {
    let world = quadnav::scene::load("office", []).expect("office").world;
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
    let shape = TriMesh::new(&v, &t, 1_000_000).expect("a mesh");
    let mesh_world = World::new(vec![Obstacle::new(
        "office",
        vec![Primitive::Mesh(Arc::new(Mesh {
            source: MeshSource::Inline,
            shape,
        }))],
        true,
        Motion::Static,
    )]);
    let pattern = RayPattern::depth(&DepthConfig::default());
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
    let mut rays = Vec::new();
    for _ in 0..200 {
        let p = Vec3::new(
            rng.random_range(0.3..9.7),
            rng.random_range(0.3..7.7),
            rng.random_range(0.5..2.0),
        );
        let r = quadnav::math::Mat3::from_rotation_z(
            rng.random_range(-std::f64::consts::PI..std::f64::consts::PI),
        );
        rays.extend(pattern.dirs.iter().map(|d| (p, r * *d)));
    }
    let mut group = c.benchmark_group("raycast/office");
    group.throughput(Throughput::Elements(rays.len() as u64));
    for (name, w) in [("primitives", &world), ("mesh", &mesh_world)] {
        let scene = RayScene::new(w).without_ground();
        group.bench_function(name, |b| {
            b.iter(|| {
                rays.iter()
                    .filter(|(o, d)| scene.cast(w, *o, *d, 1e3, 0.0).is_some())
                    .count()
            })
        });
    }
    group.finish();
}

criterion_group!(benches, flights, raycast);
criterion_main!(benches);
