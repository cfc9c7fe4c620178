#!/bin/sh
# quadnav's RRT-Connect and taut shortcut against OMPL 1.5's RRTConnect and simplifyMax on the
# same three scenes with the same settings (range 0.5 m, margin 0.25 m, 1 cm checks).
#
#   bench/vs_ompl.sh            # 8 interleaved rounds of 200 seeds per scene
#   ROUNDS=3 TRIALS=50 bench/vs_ompl.sh
#
# Needs OMPL (Debian: apt-get install libompl-dev libeigen3-dev nlohmann-json3-dev g++) and
# python3. Not part of CI. Each round runs every scene on both sides back to back, alternating
# which side goes first; the figures are medians over trials, then medians over rounds, and the
# ratio is quadnav / OMPL (below 1 = quadnav faster or shorter). Raw files: target/vs_ompl/.
set -e
cd "$(dirname "$0")/.."
ROUNDS=${ROUNDS:-8}
TRIALS=${TRIALS:-200}
SCENES=${SCENES:-"office outdoor forest"}
out=target/vs_ompl
mkdir -p "$out"
if [ ! -x "$out/rrtc_bench" ] || [ bench/ompl/rrtc_bench.cpp -nt "$out/rrtc_bench" ]; then
  g++ -O2 -DNDEBUG -std=c++17 -Wall -Wextra -Wno-unused-parameter \
    -I/usr/include/ompl-1.5 -I/usr/include/eigen3 \
    bench/ompl/rrtc_bench.cpp -o "$out/rrtc_bench" -lompl -lpthread
fi
cargo build --release --quiet --example plan_bench
qn=target/release/examples/plan_bench
rm -f "$out"/round_*.txt
echo "# $(date -u +%FT%TZ) rounds=$ROUNDS trials=$TRIALS load=$(cut -d' ' -f1-3 /proc/loadavg) cores=$(nproc)"
r=1
while [ "$r" -le "$ROUNDS" ]; do
  for s in $SCENES; do
    o="$out/round_${r}_${s}_ompl.txt"
    q="$out/round_${r}_${s}_quadnav.txt"
    if [ $((r % 2)) -eq 1 ]; then
      "$out/rrtc_bench" "bench/ompl/scenes/$s.json" --trials "$TRIALS" --time 5 --simplify --quiet > "$o"
      "$qn" "bench/ompl/scenes/$s.toml" --trials "$TRIALS" --quiet > "$q"
    else
      "$qn" "bench/ompl/scenes/$s.toml" --trials "$TRIALS" --quiet > "$q"
      "$out/rrtc_bench" "bench/ompl/scenes/$s.json" --trials "$TRIALS" --time 5 --simplify --quiet > "$o"
    fi
  done
  echo "# round $r/$ROUNDS done" >&2
  r=$((r + 1))
done
python3 - "$out" "$ROUNDS" $SCENES <<'PY'
import re, statistics, sys
out, rounds, scenes = sys.argv[1], int(sys.argv[2]), sys.argv[3:]
KEYS = {
    "raw_t": r"time_success_s median=([0-9.eE+-]+|nan)",
    "raw_l": r"SUMMARY length_m median=([0-9.eE+-]+|nan)",
    "cut_l": r"simplified length_m median=([0-9.eE+-]+|nan)",
    "cut_t": r"simplify_time_s median=([0-9.eE+-]+|nan)",
    "rate": r"rate=([0-9.]+)",
}
def read(path):
    text = open(path).read()
    return {k: float(re.search(p, text).group(1)) for k, p in KEYS.items()}
print("| scene | side | success | RRT-Connect median | raw length | shortcut median | shortcut length |")
print("|---|---|---|---|---|---|---|")
ratios = []
for s in scenes:
    med = {}
    for side in ("ompl", "quadnav"):
        rows = [read(f"{out}/round_{r}_{s}_{side}.txt") for r in range(1, rounds + 1)]
        med[side] = {k: statistics.median(row[k] for row in rows) for k in KEYS}
        m = med[side]
        name = "OMPL RRTConnect + simplifyMax" if side == "ompl" else "quadnav rrt_connect + shortcut"
        print(f"| {s} | {name} | {m['rate']*100:.0f} % | {m['raw_t']*1e3:.3f} ms | {m['raw_l']:.2f} m "
              f"| {m['cut_t']*1e3:.2f} ms | {m['cut_l']:.2f} m |")
    o, q = med["ompl"], med["quadnav"]
    ratios.append((s, q["raw_t"] / o["raw_t"], q["cut_t"] / o["cut_t"], q["cut_l"] / o["cut_l"]))
print()
print("| scene | RRT-Connect time quadnav/OMPL | shortcut time quadnav/OMPL | shortcut length quadnav/OMPL |")
print("|---|---|---|---|")
for s, rt, ct, cl in ratios:
    print(f"| {s} | {rt:.2f}x | {ct:.2f}x | {cl:.3f}x |")
PY
