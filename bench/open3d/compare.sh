#!/usr/bin/env bash
# Ray casting, quadnav against Open3D's RaycastingScene (Embree), on the same triangles and the
# same rays: the office triangulated (one mesh) and a 64 x 48 depth camera (87 x 58 deg) from
# 2 000 seeded poses, 6 144 000 rays; quadnav also on the office's primitives. Not run in CI.
# Needs Python 3 with `pip install open3d` (0.20; its wheel needs libusb-1.0-0).
set -euo pipefail
cd "$(dirname "$0")/../.."
out=${1:-target/raycast-bench}
cargo run --release --quiet --example raycast_bench -- "$out"
for threads in 1 2; do
  python3 bench/open3d/raycast_same_rays.py "$out" "$threads"
done
