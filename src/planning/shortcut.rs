//! Deterministic shortcut simplification of a planned path.
//!
//! Greedy: from the current vertex, jump to the farthest later vertex whose straight segment
//! is valid ([`segment_valid`](super::segment_valid), the same check RRT-Connect uses), and
//! repeat from there; the whole pass is repeated until it removes nothing. [`shortcut`] then
//! densifies the path and repeats the greedy pass on the dense points (like OMPL's
//! `shortcutPath` on interpolated states), which pulls the path taut around the inflated
//! obstacles: its corners end up at the margin from the obstacle edges they wrap around, the
//! way the simplified OMPL paths of the thesis do. No random numbers are drawn, so the result
//! depends only on the input path and the world.

use super::validity::segment_check_known;
use super::{Bounds, ClearanceQuery};
use crate::math::Vec3;
use std::cell::Cell;

/// Length (m) of the polyline through `path` (0 for fewer than two points).
pub fn path_length(path: &[Vec3]) -> f64 {
    path.windows(2).map(|w| w[0].distance(w[1])).sum()
}

/// Taut shortcut of `path` (m): a path with the same first and last point whose every segment
/// either passes [`segment_valid`](super::segment_valid) with `margin` (m) and `resolution` (m)
/// or was already a segment of `path`, never longer than `path`.
///
/// First the greedy vertex shortcut: from each kept vertex the farthest later vertex reachable
/// by a valid straight segment is kept next (falling back to the next vertex when none is, so an
/// invalid input edge is kept rather than made worse), repeated until nothing changes; then
/// rounds of densify, elastic-band relaxation and shortcut pull it taut. Paths of fewer than
/// three points are returned unchanged.
pub fn shortcut<C: ClearanceQuery + ?Sized>(
    world: &C,
    bounds: &Bounds,
    path: &[Vec3],
    margin: f64,
    resolution: f64,
) -> Vec<Vec3> {
    let ck = Checker {
        world,
        bounds,
        margin,
        resolution,
    };
    let nodes: Vec<Node> = path.iter().map(|&p| Node::new(p)).collect();
    let mut current = vertex_shortcut(&ck, &nodes);
    // Taut pulling: densify (points 10 resolutions apart, at least 15 cm), let every point slide
    // towards the midpoint of its neighbours as far as the segments stay valid (an elastic band,
    // at most 20 sweeps, points closer than 1 mm to their neighbours' midpoint stay), shortcut
    // again; until a round gains less than 1 mm. The first round's shortcut is the exhaustive
    // greedy one (it fixes which side of each obstacle the path takes); later rounds only move
    // corners a little and use the O(log n) search of [`dense_shortcut`]. Measured against
    // exhaustive shortcuts every round with 40 sweeps on 10 cm spacing (office, outdoor, forest,
    // narrow passage; 50 seeds each): every path within 0.17 % of that length, medians within
    // 0.07 %, 2-10x less time. Sub-millimetre moves and gains buy < 0.01 %: against 0.5 mm moves
    // and 0.1 mm gains (seeds 301-600, four scenes) medians within 0.01 %, mean lengths within
    // 0.05 %, 19-32 % fewer clearance queries. (Halving the first round's sweeps saves another
    // 8-16 % but flips more paths to the other side of an obstacle.)
    let spacing = (10.0 * resolution).max(0.15);
    for round in 0..40 {
        let (mut dense, corner) = densify_marked(&current, spacing);
        relax(&ck, &mut dense, 20);
        let next = drop_collinear(&if round == 0 {
            vertex_shortcut(&ck, &dense)
        } else {
            dense_shortcut(&ck, &dense, &corner)
        });
        let (l_next, l_cur) = (nodes_length(&next), nodes_length(&current));
        let improved = l_next < l_cur - 1e-3;
        if l_next < l_cur {
            current = next;
        }
        if !improved {
            break;
        }
    }
    current.iter().map(|n| n.p).collect()
}

/// A path point (m) and its clearance (m), queried once on first use (NaN until then).
#[derive(Clone, Debug)]
struct Node {
    p: Vec3,
    c: Cell<f64>,
    /// A lower bound (m) on the clearance while `c` is not known (-inf when there is none).
    lb: f64,
}

impl Node {
    fn new(p: Vec3) -> Self {
        Node {
            p,
            c: Cell::new(f64::NAN),
            lb: f64::NEG_INFINITY,
        }
    }

    /// The clearance (m) if known, else the lower bound `lb`.
    fn clearance_bound(&self) -> f64 {
        let c = self.c.get();
        if c.is_nan() {
            self.lb
        } else {
            c
        }
    }
}

/// The world and check settings shared by every step of one [`shortcut`].
struct Checker<'a, C: ?Sized> {
    world: &'a C,
    bounds: &'a Bounds,
    margin: f64,
    resolution: f64,
}

impl<C: ClearanceQuery + ?Sized> Checker<'_, C> {
    /// Clearance (m) of `n`, from its cache or queried (and cached) now.
    fn clearance(&self, n: &Node) -> f64 {
        let c = n.c.get();
        if !c.is_nan() {
            return c;
        }
        let c = self.world.clearance(n.p);
        n.c.set(c);
        c
    }

    /// [`segment_valid`](super::segment_valid) from `a` to `b`, using and filling their cached
    /// clearances.
    fn valid(&self, a: &Node, b: &Node) -> bool {
        self.check(a, b).is_none()
    }

    /// [`segment_check_known`] from `a` to `b`, using and filling their cached clearances: `None`
    /// when valid, else where (m from `a`) the check stopped.
    fn check(&self, a: &Node, b: &Node) -> Option<f64> {
        if !(self.bounds.contains(a.p) && self.bounds.contains(b.p)) {
            return Some(0.0);
        }
        segment_check_known(
            self.world,
            self.bounds,
            a.p,
            self.clearance(a),
            b.p,
            || self.clearance(b),
            b.clearance_bound(),
            self.margin,
            self.resolution,
        )
    }

    /// Whether the segments `a → q → b` lie, with their end points, inside the ball around `q`
    /// that its clearance bound ([`Node::clearance_bound`]) leaves free of the margin: then both
    /// are valid without a query. The sphere tracing accepts both for the exact clearances then
    /// too (every check point lies in that ball, its free ball overlaps the next), so this
    /// changes no answer of [`Checker::valid`], it only skips the queries far from obstacles.
    fn inside_free_ball(&self, a: &Node, q: &Node, b: &Node) -> bool {
        // Slack for rounding in the distances.
        let free = q.clearance_bound() - self.margin - 1e-9;
        self.bounds.contains(a.p)
            && self.bounds.contains(q.p)
            && self.bounds.contains(b.p)
            && self.margin.is_finite()
            && self.resolution.is_finite()
            && self.resolution > 0.0
            && free >= q.p.distance(a.p)
            && free >= q.p.distance(b.p)
    }

    /// [`Checker::valid`] for one of a fan of segments from `a`, with the same answer: first the
    /// point `probe` (m from `a`) where the check of an earlier segment of the fan stopped is
    /// tried. A clearance below the margin there proves the segment invalid for one query: the
    /// sphere tracing could never accept it, since its free balls hold only points with
    /// clearance >= margin (1-Lipschitz clearance, [`ClearanceQuery`]). Otherwise the full check
    /// runs, and `probe` moves to where it stopped if it did. The scans of the greedy shortcut
    /// test one vertex against many across the same obstacle, and most of those tests fail.
    fn valid_probed(&self, a: &Node, b: &Node, probe: &Cell<Option<f64>>) -> bool {
        if let Some(s) = probe.get() {
            let d = b.p - a.p;
            let len = d.length();
            if s > 0.0 && s < len && self.bounds.contains(a.p) && self.bounds.contains(b.p) {
                // Also false for NaN: no proof, run the check.
                if self.world.clearance(a.p + d * (s / len)) < self.margin {
                    return false;
                }
            }
        }
        match self.check(a, b) {
            None => true,
            Some(s) => {
                probe.set(Some(s));
                false
            }
        }
    }
}

/// Length (m) of the polyline through the nodes.
fn nodes_length(path: &[Node]) -> f64 {
    path.windows(2).map(|w| w[0].p.distance(w[1].p)).sum()
}

/// `sweeps` passes of elastic-band relaxation: each interior point at least 1 mm off the
/// midpoint of its neighbours moves towards it by the largest of 1, 1/2, 1/4 of the way that
/// keeps both of its segments valid. Every accepted move keeps the path valid and does not
/// lengthen it.
fn relax<C: ClearanceQuery + ?Sized>(ck: &Checker<'_, C>, p: &mut [Node], sweeps: usize) {
    let n = p.len();
    // A point whose neighbourhood did not change since its last try would fail again: only
    // points next to a moved point are retried.
    let mut dirty = vec![true; n];
    let mut next_dirty = vec![false; n];
    for _ in 0..sweeps {
        let mut moved = 0.0;
        next_dirty.fill(false);
        for i in 1..n.saturating_sub(1) {
            if !(dirty[i - 1] || dirty[i] || dirty[i + 1]) {
                continue;
            }
            let d = (p[i - 1].p + p[i + 1].p) * 0.5 - p[i].p;
            if d.length() < 1e-3 {
                continue;
            }
            for frac in [1.0, 0.5, 0.25] {
                // Clearance is 1-Lipschitz, so the move by |d| frac leaves q at least this clear.
                let q = Node {
                    lb: p[i].clearance_bound() - (d * frac).length(),
                    ..Node::new(p[i].p + d * frac)
                };
                if ck.inside_free_ball(&p[i - 1], &q, &p[i + 1])
                    || (ck.valid(&p[i - 1], &q) && ck.valid(&q, &p[i + 1]))
                {
                    p[i] = q;
                    moved += d.length() * frac;
                    next_dirty[i] = true;
                    break;
                }
            }
        }
        std::mem::swap(&mut dirty, &mut next_dirty);
        if moved < 5e-4 {
            break;
        }
    }
}

/// Greedy vertex shortcut repeated until it removes nothing.
fn vertex_shortcut<C: ClearanceQuery + ?Sized>(ck: &Checker<'_, C>, path: &[Node]) -> Vec<Node> {
    let mut current = path.to_vec();
    loop {
        let next = shortcut_pass(ck, &current);
        if next.len() == current.len() {
            return current;
        }
        current = next;
    }
}

/// Greedy shortcut of a densified, relaxed path in one fast pass.
///
/// From the current vertex `i` the farthest valid vertex is searched by galloping (i + 2, i + 3,
/// i + 5, i + 9, …) until a segment fails and bisecting between the last valid and the first
/// invalid vertex: O(log n) segment checks per kept vertex instead of the O(n) of a scan from
/// the end. The gallop starts from the first vertex marked in `corner` after i + 1 when that
/// one is visible (c, c + 1, c + 3, …), and the bisection runs below it when it is not: on an
/// interval of visible vertices both find the same end, with fewer long segments checked
/// (seeds 301-600, four scenes: 16-30 % fewer queries in this function, every path within
/// 0.03 % of the gallop from i + 2). Visibility along a dense relaxed path is nearly always an interval (the vertices up
/// to the next corner), and where it is not the gallop could stop short: so the vertices marked
/// in `corner` (the previous round's corners) beyond the one found are tried as well, farthest
/// first, and the farthest valid one wins. (A further exhaustive pass over the kept vertices
/// moved the median lengths by < 0.01 % once the corners are tried, at about a third of this
/// function's queries, so there is none.)
fn dense_shortcut<C: ClearanceQuery + ?Sized>(
    ck: &Checker<'_, C>,
    path: &[Node],
    corner: &[bool],
) -> Vec<Node> {
    let n = path.len();
    if n < 3 {
        return path.to_vec();
    }
    let valid = |i: usize, j: usize| ck.valid(&path[i], &path[j]);
    let corners: Vec<usize> = (0..n).filter(|&j| corner[j] || j == n - 1).collect();
    let mut out = Vec::with_capacity(n);
    out.push(path[0].clone());
    let mut i = 0;
    while i < n - 1 {
        // Invariant: i + good is valid (or the next vertex); i + bad is invalid or past the end.
        // The gallop starts at the previous round's next corner: corners move little between
        // rounds, so the end of the visible run is usually just past it (or just before it).
        let (mut good, mut step) = (1, 1);
        let mut bad = match corners.iter().copied().find(|&c| c > i + 1) {
            Some(c) if !valid(i, c) => c - i,
            start => {
                if let Some(c) = start {
                    good = c - i;
                }
                loop {
                    let j = i + good + step;
                    if j >= n {
                        break n - i;
                    }
                    if valid(i, j) {
                        good += step;
                        step *= 2;
                    } else {
                        break good + step;
                    }
                }
            }
        };
        while bad - good > 1 {
            let mid = (good + bad) / 2;
            if valid(i, i + mid) {
                good = mid;
            } else {
                bad = mid;
            }
        }
        let mut j = i + good;
        let probe = Cell::new(None);
        if let Some(&far) = corners
            .iter()
            .rev()
            .take_while(|&&c| c > j)
            .find(|&&c| ck.valid_probed(&path[i], &path[c], &probe))
        {
            j = far;
        }
        i = j;
        out.push(path[i].clone());
    }
    out
}

/// The path with extra points at most `spacing` (m) apart, and which of its points are the
/// vertices of `path`.
fn densify_marked(path: &[Node], spacing: f64) -> (Vec<Node>, Vec<bool>) {
    let mut out = Vec::with_capacity(path.len() * 4);
    let mut corner = Vec::with_capacity(path.len() * 4);
    for w in path.windows(2) {
        let n = ((w[0].p.distance(w[1].p) / spacing).ceil() as usize).max(1);
        out.push(w[0].clone());
        corner.push(true);
        for k in 1..n {
            out.push(Node::new(w[0].p.lerp(w[1].p, k as f64 / n as f64)));
            corner.push(false);
        }
    }
    if let Some(last) = path.last() {
        out.push(last.clone());
        corner.push(true);
    }
    (out, corner)
}

/// Removes interior points where the path goes straight on (within 1e-9 rad-ish).
fn drop_collinear(path: &[Node]) -> Vec<Node> {
    let mut out: Vec<Node> = Vec::with_capacity(path.len());
    for node in path {
        if out.len() >= 2 {
            let a = out[out.len() - 2].p;
            let b = out[out.len() - 1].p;
            let (u, v) = (b - a, node.p - b);
            if u.cross(v).length() <= 1e-9 * u.length() * v.length() && u.dot(v) > 0.0 {
                out.pop();
            }
        }
        out.push(node.clone());
    }
    out
}

/// One greedy farthest-valid-vertex pass.
fn shortcut_pass<C: ClearanceQuery + ?Sized>(ck: &Checker<'_, C>, path: &[Node]) -> Vec<Node> {
    let n = path.len();
    if n < 3 {
        return path.to_vec();
    }
    let mut out = Vec::with_capacity(n);
    out.push(path[0].clone());
    let mut i = 0;
    while i < n - 1 {
        let probe = Cell::new(None);
        let j = (i + 2..n)
            .rev()
            .find(|&j| ck.valid_probed(&path[i], &path[j], &probe))
            .unwrap_or(i + 1);
        out.push(path[j].clone());
        i = j;
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A wall at y = 5 m (0.2 m thick) with a 0.8 m square window centred at x = 5, z = 1.5,
    /// as exact signed distances to boxes; counts its queries.
    struct Window {
        queries: Cell<usize>,
    }

    fn box_distance(p: Vec3, lo: Vec3, hi: Vec3) -> f64 {
        let (c, h) = ((lo + hi) * 0.5, (hi - lo) * 0.5);
        let q = (p - c).abs() - h;
        q.max(Vec3::ZERO).length() + q.max_element().min(0.0)
    }

    impl ClearanceQuery for Window {
        fn clearance(&self, p: Vec3) -> f64 {
            self.queries.set(self.queries.get() + 1);
            [
                (Vec3::new(0.0, 4.9, 0.0), Vec3::new(4.6, 5.1, 3.0)),
                (Vec3::new(5.4, 4.9, 0.0), Vec3::new(10.0, 5.1, 3.0)),
                (Vec3::new(4.6, 4.9, 0.0), Vec3::new(5.4, 5.1, 1.1)),
                (Vec3::new(4.6, 4.9, 1.9), Vec3::new(5.4, 5.1, 3.0)),
            ]
            .iter()
            .map(|&(lo, hi)| box_distance(p, lo, hi))
            .fold(f64::INFINITY, f64::min)
        }
    }

    fn checker<'a>(world: &'a Window, bounds: &'a Bounds) -> Checker<'a, Window> {
        Checker {
            world,
            bounds,
            margin: 0.25,
            resolution: 0.01,
        }
    }

    fn bounds() -> Bounds {
        Bounds::new(Vec3::ZERO, Vec3::new(10.0, 10.0, 3.0)).unwrap()
    }

    #[test]
    fn given_fans_of_segments_through_a_window_then_the_probe_changes_no_answer_and_saves_queries()
    {
        // GIVEN a wall with a window and fans of segments from points before it to a grid of
        // points behind it (some through the window, most into the wall)
        let world = Window {
            queries: Cell::new(0),
        };
        let b = bounds();
        let ck = checker(&world, &b);
        let (mut plain_queries, mut probed_queries) = (0, 0);
        let mut valid_count = 0;
        let mut total = 0;
        for a in [
            Vec3::new(5.0, 3.0, 1.5),
            Vec3::new(3.0, 2.0, 1.0),
            Vec3::new(5.1, 4.5, 1.6),
        ] {
            let targets: Vec<Vec3> = (0..40)
                .flat_map(|i| {
                    (0..5).map(move |k| Vec3::new(2.0 + 0.15 * i as f64, 7.0, 0.9 + 0.3 * k as f64))
                })
                .collect();
            // WHEN each fan is checked plainly and with a probe carried along the fan
            let start = Node::new(a);
            let plain: Vec<bool> = targets
                .iter()
                .map(|&t| {
                    let q0 = world.queries.get();
                    let ok = ck.valid(&Node::new(a), &Node::new(t));
                    plain_queries += world.queries.get() - q0;
                    ok
                })
                .collect();
            let probe = Cell::new(None);
            let probed: Vec<bool> = targets
                .iter()
                .map(|&t| {
                    let q0 = world.queries.get();
                    let ok = ck.valid_probed(&start, &Node::new(t), &probe);
                    probed_queries += world.queries.get() - q0;
                    ok
                })
                .collect();
            // THEN every answer is the same
            assert_eq!(plain, probed, "fan from {a}");
            valid_count += plain.iter().filter(|&&v| v).count();
            total += plain.len();
        }
        // ... the fans are not trivial, and the probes needed fewer queries
        assert!(
            valid_count > 0 && valid_count < total,
            "{valid_count} of {total}"
        );
        assert!(
            probed_queries < plain_queries,
            "{probed_queries} >= {plain_queries}"
        );
    }

    #[test]
    fn given_moves_inside_a_free_ball_then_the_sphere_tracing_accepts_both_segments() {
        // GIVEN points before the wall, each with its exact clearance, moved by δ with the bound
        // clearance - δ, between neighbours 0.15 or 0.4 m away along the axes (towards the wall
        // too)
        let world = Window {
            queries: Cell::new(0),
        };
        let b = bounds();
        let ck = checker(&world, &b);
        let axes = [Vec3::X, -Vec3::X, Vec3::Y, -Vec3::Y, Vec3::Z, -Vec3::Z];
        let (mut accepted, mut tried) = (0, 0);
        for i in 0..20 {
            for k in 0..10 {
                let p = Node::new(Vec3::new(3.8 + 0.08 * i as f64, 3.7 + 0.07 * k as f64, 1.4));
                let c = ck.clearance(&p);
                // Towards the wall, and along it: the bound is tight, then loose.
                let d = Vec3::new(0.02 * (i % 2) as f64, 0.03, 0.0) * (1.0 + (i % 4) as f64);
                let q = Node {
                    lb: c - d.length(),
                    ..Node::new(p.p + d)
                };
                for (u, w) in axes.iter().zip(axes.iter().rev()) {
                    for r in [0.15, 0.4] {
                        let a = Node::new(q.p + *u * r);
                        let e = Node::new(q.p + (*w + Vec3::Y) * (0.7 * r));
                        tried += 1;
                        // WHEN the free-ball test accepts the move
                        if ck.inside_free_ball(&a, &q, &e) {
                            accepted += 1;
                            // THEN the full check with exact clearances accepts both segments
                            assert!(ck.valid(&a, &Node::new(q.p)), "{} -> {}", a.p, q.p);
                            assert!(ck.valid(&Node::new(q.p), &e), "{} -> {}", q.p, e.p);
                        }
                    }
                }
            }
        }
        // ... and it did accept some moves and declined others
        assert!(accepted > 0 && accepted < tried, "{accepted} of {tried}");
    }
}
