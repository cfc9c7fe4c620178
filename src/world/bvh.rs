//! A bounding volume hierarchy over axis-aligned boxes: the acceleration structure of the ray
//! casts ([`super::raycast`]) and of the triangle meshes' distance queries ([`super::mesh`]).
//!
//! A binary tree built by the surface area heuristic over binned centroids (Wald, "On fast
//! construction of SAH-based bounding volume hierarchies", IEEE RT 2007), leaves of at most
//! [`LEAF_MAX`] items. Node boxes are stored in `f32` (32-byte nodes, two per cache line),
//! rounded outwards and padded, so every box still contains its items exactly as given in
//! `f64`; the exact tests run on the items in `f64`.
//!
//! Ray casts run on a 4-wide copy of the tree (each binary node and up to two levels below it
//! collapsed into one node of four child boxes, stored axis by axis so the four slab tests are
//! one vector operation per plane): the same padded `f32` boxes, so the same items are admitted
//! and the nearest hit is the binary tree's to the bit.

use crate::math::Vec3;
use wide::f32x4;

/// Most items in a leaf.
pub const LEAF_MAX: usize = 4;

/// Bins of the SAH sweep per axis.
const BINS: usize = 12;

/// One node: its box and either its two children (`count == 0`; at `first`, `first + 1`) or
/// its items (`order[first..first + count]`).
#[derive(Clone, Copy, Debug, PartialEq)]
#[repr(C, align(32))]
struct Node {
    lo: [f32; 3],
    first: u32,
    hi: [f32; 3],
    count: u32,
}

/// One node of the 4-wide tree: the boxes of its four children, `lo` the low and `hi` the
/// high corners, axis by axis then child by child (m, `f32`, padded as the binary tree's);
/// `child[i]` is a node index, or [`LEAF`] with the position of one item in `Bvh::order`.
/// Unused slots have an empty box (low `+∞`, high `−∞`) that every ray misses.
#[derive(Clone, Copy, Debug, PartialEq)]
#[repr(C, align(64))]
struct Node4 {
    lo: [[f32; 4]; 3],
    hi: [[f32; 4]; 3],
    child: [u32; 4],
}

/// The flag of a leaf in [`Node4::child`].
const LEAF: u32 = 1 << 31;

/// The hierarchy over `n` items, each known by its index `0..n`.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Bvh {
    nodes: Vec<Node>,
    /// The 4-wide tree of the ray casts, root first.
    wide: Vec<Node4>,
    /// Item indices in leaf order.
    order: Vec<u32>,
}

/// Rounds `x` down to an `f32` not above it, less a padding of 1e-6 of its size plus 1e-6 m.
fn down(x: f64) -> f32 {
    let x = x - 1e-6 * (1.0 + x.abs());
    let f = x as f32;
    if f as f64 > x {
        f.next_down()
    } else {
        f
    }
}

/// Rounds `x` up to an `f32` not below it, plus a padding of 1e-6 of its size plus 1e-6 m.
fn up(x: f64) -> f32 {
    let x = x + 1e-6 * (1.0 + x.abs());
    let f = x as f32;
    if (f as f64) < x {
        f.next_up()
    } else {
        f
    }
}

/// Half the surface area of a box (m²), the SAH's cost weight.
fn half_area(lo: Vec3, hi: Vec3) -> f64 {
    let e = (hi - lo).max(Vec3::ZERO);
    e.x * e.y + e.y * e.z + e.z * e.x
}

impl Bvh {
    /// The hierarchy over items with the bounding boxes `boxes` (`(min, max)`, m), for ray
    /// casts ([`Bvh::cast`], on its 4-wide tree) and nearest-item queries ([`Bvh::best`]).
    /// Non-finite boxes are not allowed (the callers check their geometry first).
    pub fn build(boxes: &[(Vec3, Vec3)]) -> Bvh {
        let mut bvh = Self::build_nearest(boxes);
        if !bvh.nodes.is_empty() {
            bvh.wide = Self::widen(&bvh.nodes, &bvh.order, boxes);
        }
        bvh
    }

    /// As [`Bvh::build`] for nearest-item queries only ([`Bvh::best`]): without the 4-wide
    /// tree the ray casts need, which [`Bvh::cast`] must then not be asked for.
    pub fn build_nearest(boxes: &[(Vec3, Vec3)]) -> Bvh {
        let n = boxes.len();
        if n == 0 {
            return Bvh::default();
        }
        let centroids: Vec<Vec3> = boxes.iter().map(|(a, b)| (*a + *b) * 0.5).collect();
        let mut order: Vec<u32> = (0..n as u32).collect();
        let mut nodes = Vec::with_capacity(2 * n / LEAF_MAX + 2);
        nodes.push(Node {
            lo: [0.0; 3],
            first: 0,
            hi: [0.0; 3],
            count: 0,
        });
        // (node, start, end) ranges of `order` still to split.
        let mut todo = vec![(0usize, 0usize, n)];
        while let Some((node, start, end)) = todo.pop() {
            let (mut lo, mut hi) = (Vec3::splat(f64::INFINITY), Vec3::splat(f64::NEG_INFINITY));
            let (mut clo, mut chi) = (lo, hi);
            for &i in &order[start..end] {
                let (a, b) = boxes[i as usize];
                lo = lo.min(a);
                hi = hi.max(b);
                clo = clo.min(centroids[i as usize]);
                chi = chi.max(centroids[i as usize]);
            }
            nodes[node].lo = [down(lo.x), down(lo.y), down(lo.z)];
            nodes[node].hi = [up(hi.x), up(hi.y), up(hi.z)];
            let count = end - start;
            let split = if count <= LEAF_MAX {
                None
            } else {
                Self::sah_split(boxes, &centroids, &mut order[start..end], clo, chi, lo, hi)
            };
            match split {
                None => {
                    nodes[node].first = start as u32;
                    nodes[node].count = count as u32;
                }
                Some(mid) => {
                    let left = nodes.len();
                    for _ in 0..2 {
                        nodes.push(Node {
                            lo: [0.0; 3],
                            first: 0,
                            hi: [0.0; 3],
                            count: 0,
                        });
                    }
                    nodes[node].first = left as u32;
                    nodes[node].count = 0;
                    todo.push((left + 1, start + mid, end));
                    todo.push((left, start, start + mid));
                }
            }
        }
        Bvh {
            nodes,
            wide: Vec::new(),
            order,
        }
    }

    /// The 4-wide tree of a binary one: each node takes its children, then, while it has fewer
    /// than four, replaces the child of largest surface by that child's two children (an inner
    /// node) or by its items (a leaf whose items fit in the free slots). A leaf of several
    /// items left as a child becomes a node of its items (up to four groups of consecutive
    /// items), so that each item's own box is tested before its exact test.
    fn widen(nodes: &[Node], order: &[u32], boxes: &[(Vec3, Vec3)]) -> Vec<Node4> {
        #[derive(Clone, Copy)]
        enum Kid {
            /// A binary node.
            Node(usize),
            /// Items `order[first..first + count]`.
            Items(u32, u32),
        }
        let empty = Node4 {
            lo: [[f32::INFINITY; 4]; 3],
            hi: [[f32::NEG_INFINITY; 4]; 3],
            child: [0; 4],
        };
        let item_box = |first: u32, count: u32| {
            let (mut lo, mut hi) = (Vec3::splat(f64::INFINITY), Vec3::splat(f64::NEG_INFINITY));
            for &i in &order[first as usize..(first + count) as usize] {
                lo = lo.min(boxes[i as usize].0);
                hi = hi.max(boxes[i as usize].1);
            }
            (
                [down(lo.x), down(lo.y), down(lo.z)],
                [up(hi.x), up(hi.y), up(hi.z)],
            )
        };
        let bounds = |k: Kid| match k {
            Kid::Node(n) => (nodes[n].lo, nodes[n].hi),
            Kid::Items(first, count) => item_box(first, count),
        };
        let area = |k: Kid| {
            let (lo, hi) = bounds(k);
            let e = [0, 1, 2].map(|a| f64::from(hi[a]) - f64::from(lo[a]));
            e[0] * e[1] + e[1] * e[2] + e[2] * e[0]
        };
        // The children a kid opens into, if it fits in `free` more slots.
        let open = |k: Kid, free: usize| -> Option<Vec<Kid>> {
            match k {
                Kid::Node(n) if nodes[n].count == 0 => {
                    let f = nodes[n].first as usize;
                    Some(vec![Kid::Node(f), Kid::Node(f + 1)])
                }
                Kid::Node(n) if nodes[n].count > 1 && nodes[n].count as usize <= free + 1 => {
                    let (f, c) = (nodes[n].first, nodes[n].count);
                    Some((f..f + c).map(|i| Kid::Items(i, 1)).collect())
                }
                _ => None,
            }
        };
        let mut wide = vec![empty];
        // (kids of a 4-wide node, the node): still to lay out.
        let root = if nodes[0].count == 0 {
            let f = nodes[0].first as usize;
            vec![Kid::Node(f), Kid::Node(f + 1)]
        } else {
            vec![Kid::Node(0)]
        };
        let mut todo = vec![(root, 0usize)];
        while let Some((mut kids, w)) = todo.pop() {
            while kids.len() < 4 {
                let free = 4 - kids.len();
                let Some((k, more)) = (0..kids.len())
                    .filter_map(|k| open(kids[k], free).map(|m| (k, m)))
                    .max_by(|x, y| area(kids[x.0]).total_cmp(&area(kids[y.0])))
                else {
                    break;
                };
                kids.splice(k..k + 1, more);
            }
            for (slot, &k) in kids.iter().enumerate() {
                let (lo, hi) = bounds(k);
                for axis in 0..3 {
                    wide[w].lo[axis][slot] = lo[axis];
                    wide[w].hi[axis][slot] = hi[axis];
                }
                let (first, count) = match k {
                    Kid::Node(n) if nodes[n].count == 0 => {
                        let f = nodes[n].first as usize;
                        wide.push(empty);
                        todo.push((vec![Kid::Node(f), Kid::Node(f + 1)], wide.len() - 1));
                        wide[w].child[slot] = (wide.len() - 1) as u32;
                        continue;
                    }
                    Kid::Node(n) => (nodes[n].first, nodes[n].count),
                    Kid::Items(first, count) => (first, count),
                };
                if count > 1 {
                    // Up to four groups of consecutive items.
                    let g = count.div_ceil(4);
                    let groups = (0..count.div_ceil(g))
                        .map(|j| Kid::Items(first + j * g, g.min(count - j * g)))
                        .collect();
                    wide.push(empty);
                    todo.push((groups, wide.len() - 1));
                    wide[w].child[slot] = (wide.len() - 1) as u32;
                } else {
                    wide[w].child[slot] = LEAF | first;
                }
            }
        }
        wide
    }

    /// Partitions `items` by the cheapest SAH plane over the binned centroids; returns the size
    /// of the first part, or `None` when a leaf is cheaper (at most a few items more than
    /// [`LEAF_MAX`] only) or the centroids coincide (then the middle, for big ranges).
    fn sah_split(
        boxes: &[(Vec3, Vec3)],
        centroids: &[Vec3],
        items: &mut [u32],
        clo: Vec3,
        chi: Vec3,
        lo: Vec3,
        hi: Vec3,
    ) -> Option<usize> {
        let n = items.len();
        let extent = chi - clo;
        let mut best: Option<(f64, usize, f64)> = None; // (cost, axis, plane)
        for axis in 0..3 {
            if extent[axis] <= 0.0 {
                continue;
            }
            let mut bins = [(
                0usize,
                Vec3::splat(f64::INFINITY),
                Vec3::splat(f64::NEG_INFINITY),
            ); BINS];
            let scale = BINS as f64 / extent[axis];
            let bin_of = |c: f64| (((c - clo[axis]) * scale) as usize).min(BINS - 1);
            for &i in items.iter() {
                let b = &mut bins[bin_of(centroids[i as usize][axis])];
                b.0 += 1;
                b.1 = b.1.min(boxes[i as usize].0);
                b.2 = b.2.max(boxes[i as usize].1);
            }
            // Sweep: cost of splitting after bin k.
            let mut right = [(0usize, 0.0f64); BINS];
            let (mut count, mut rlo, mut rhi) = (
                0,
                Vec3::splat(f64::INFINITY),
                Vec3::splat(f64::NEG_INFINITY),
            );
            for k in (1..BINS).rev() {
                count += bins[k].0;
                rlo = rlo.min(bins[k].1);
                rhi = rhi.max(bins[k].2);
                right[k] = (count, half_area(rlo, rhi));
            }
            let (mut count, mut llo, mut lhi) = (
                0,
                Vec3::splat(f64::INFINITY),
                Vec3::splat(f64::NEG_INFINITY),
            );
            for k in 0..BINS - 1 {
                count += bins[k].0;
                llo = llo.min(bins[k].1);
                lhi = lhi.max(bins[k].2);
                let (rc, ra) = right[k + 1];
                if count == 0 || rc == 0 {
                    continue;
                }
                let cost = count as f64 * half_area(llo, lhi) + rc as f64 * ra;
                if best.is_none_or(|b| cost < b.0) {
                    let plane = clo[axis] + (k + 1) as f64 / scale;
                    best = Some((cost, axis, plane));
                }
            }
        }
        let Some((cost, axis, plane)) = best else {
            // Every centroid at one point: split in the middle so leaves stay small.
            return (n > 2 * LEAF_MAX).then_some(n / 2);
        };
        // A leaf costs n intersections; a split about one traversal step plus its parts.
        let leaf_cost = n as f64 * half_area(lo, hi);
        if n <= 2 * LEAF_MAX && leaf_cost <= cost + half_area(lo, hi) {
            return None;
        }
        let mut mid = 0;
        for k in 0..n {
            if centroids[items[k] as usize][axis] < plane {
                items.swap(k, mid);
                mid += 1;
            }
        }
        if mid == 0 || mid == n {
            mid = n / 2;
        }
        Some(mid)
    }

    /// Number of items.
    pub fn len(&self) -> usize {
        self.order.len()
    }

    /// True without items.
    pub fn is_empty(&self) -> bool {
        self.order.is_empty()
    }

    /// The item indices in leaf order (items stored in this order are read sequentially by
    /// the traversals).
    pub fn order(&self) -> &[u32] {
        &self.order
    }

    /// Renumbers the items as their position in [`Bvh::order`]: after the caller has stored
    /// its items in that order, item `k` of a traversal is the caller's `k`-th stored item.
    pub fn use_leaf_order(&mut self) {
        for (k, o) in self.order.iter_mut().enumerate() {
            *o = k as u32;
        }
    }

    /// The nearest hit along the ray `origin + t dir` with `t` in `[0, t_max]` (m for a unit
    /// `dir`): `hit(item, t_best)` returns the item's hit `t` (below `t_best`) or `None`; the
    /// traversal visits nearer boxes first and skips boxes beyond the best hit so far.
    /// Returns the hit `t` and its item.
    ///
    /// Four child boxes are tested at once in `f32` against the padded boxes (the slab planes
    /// chosen by the signs of `dir`, a zero component's inverse taken as `±f32::MAX` so that
    /// no NaN arises); a box entered up to a relative 1e-6 plus 1e-6 m past the best hit is
    /// still visited, so no item the exact test would accept is skipped.
    #[inline]
    pub fn cast<F: FnMut(u32, f64) -> Option<f64>>(
        &self,
        origin: Vec3,
        dir: Vec3,
        t_max: f64,
        mut hit: F,
    ) -> Option<(f64, u32)> {
        if self.wide.is_empty() {
            debug_assert!(
                self.nodes.is_empty(),
                "a ray cast on Bvh::build_nearest's tree"
            );
            return None;
        }
        let o = [origin.x, origin.y, origin.z].map(|x| f32x4::splat(x as f32));
        let inv = [dir.x, dir.y, dir.z].map(|d| {
            let i = 1.0 / d as f32;
            if i.is_finite() {
                i
            } else {
                f32::MAX.copysign(i)
            }
        });
        // Per axis, whether the ray enters by the high plane (a negative direction).
        let neg = inv.map(|i| i < 0.0);
        let inv = inv.map(f32x4::splat);
        let mut best = t_max;
        let mut found = None;
        let slack = |best: f64| best * 1.000_001 + 1e-6;
        // Entries (node or LEAF | item position, entry t), the nearest on top.
        let mut stack = [(0u32, 0.0f32); 32];
        let mut spill: Vec<(u32, f32)> = Vec::new();
        let mut sp = 0usize;
        // The entry to visit next (the nearest child just entered), before the stack.
        let mut next = Some((0u32, 0.0f32));
        loop {
            let code = if let Some((code, _)) = next.take() {
                code
            } else {
                let (code, entry) = if sp > 0 {
                    sp -= 1;
                    stack[sp]
                } else if let Some(e) = spill.pop() {
                    e
                } else {
                    break;
                };
                if f64::from(entry) > slack(best) {
                    continue;
                }
                code
            };
            if code & LEAF != 0 {
                let item = self.order[(code & !LEAF) as usize];
                if let Some(t) = hit(item, best) {
                    if t < best {
                        best = t;
                        found = Some((t, item));
                    }
                }
                continue;
            }
            let node = &self.wide[code as usize];
            let (mut t0, mut t1) = (f32x4::ZERO, f32x4::splat(best as f32 * 1.000_001 + 1e-6));
            for k in 0..3 {
                let (lo, hi) = if neg[k] {
                    (&node.hi[k], &node.lo[k])
                } else {
                    (&node.lo[k], &node.hi[k])
                };
                // No NaN: the inverses are finite and nonzero, the bounds finite or ±∞.
                t0 = t0.fast_max((f32x4::from(*lo) - o[k]) * inv[k]);
                t1 = t1.fast_min((f32x4::from(*hi) - o[k]) * inv[k]);
            }
            let mut entered = t0.simd_le(t1).to_bitmask();
            let t0 = t0.to_array();
            if entered.count_ones() <= 1 {
                // None or one child entered (the most common case): no sorting.
                if entered != 0 {
                    let i = entered.trailing_zeros() as usize;
                    next = Some((node.child[i], t0[i]));
                }
                continue;
            }
            // The children entered, farthest first.
            let mut kids = [(0u32, 0.0f32); 4];
            let mut m = 0;
            while entered != 0 {
                let i = entered.trailing_zeros() as usize;
                entered &= entered - 1;
                let mut j = m;
                while j > 0 && kids[j - 1].1 < t0[i] {
                    kids[j] = kids[j - 1];
                    j -= 1;
                }
                kids[j] = (node.child[i], t0[i]);
                m += 1;
            }
            next = Some(kids[m - 1]);
            for &kid in &kids[..m - 1] {
                if sp < stack.len() {
                    stack[sp] = kid;
                    sp += 1;
                } else {
                    // Deeper than the inline stack: the excess goes below it, on the heap, in
                    // order (popped after the inline stack empties, so the order is kept).
                    spill.push(stack[0]);
                    stack.copy_within(1.., 0);
                    stack[sp - 1] = kid;
                }
            }
        }
        found
    }

    /// The items a ray from `origin` whose direction lies in the box `[dlo, dhi]` may meet at
    /// `t ≤ t_bound` (m, along a unit direction), each with its box: pushed onto `out`, in no
    /// particular order.
    ///
    /// The test is the slab test over an interval of directions ([`interval_entry`]) on the
    /// same padded boxes as [`Bvh::cast`]: every item [`Bvh::cast`] could report for one of
    /// those rays is among them.
    pub(crate) fn cull(&self, origin: Vec3, dirs: &DirBox, t_bound: f64, out: &mut Vec<Culled>) {
        if self.wide.is_empty() {
            debug_assert!(
                self.nodes.is_empty(),
                "a ray cull on Bvh::build_nearest's tree"
            );
            return;
        }
        let o = [origin.x, origin.y, origin.z];
        let mut stack = [0u32; 64];
        let mut spill: Vec<u32> = Vec::new();
        let mut sp = 1usize;
        loop {
            let index = if sp > 0 {
                sp -= 1;
                stack[sp]
            } else if let Some(i) = spill.pop() {
                i
            } else {
                break;
            };
            let node = &self.wide[index as usize];
            for i in 0..4 {
                if node.lo[0][i] > node.hi[0][i] {
                    // An unused slot.
                    continue;
                }
                let l = [0, 1, 2].map(|k| f64::from(node.lo[k][i]) - o[k]);
                let h = [0, 1, 2].map(|k| f64::from(node.hi[k][i]) - o[k]);
                if interval_entry(l, h, dirs, t_bound).is_none() {
                    continue;
                }
                let code = node.child[i];
                if code & LEAF != 0 {
                    out.push(Culled {
                        item: self.order[(code & !LEAF) as usize],
                        l,
                        h,
                    });
                } else if sp < stack.len() {
                    stack[sp] = code;
                    sp += 1;
                } else {
                    spill.push(code);
                }
            }
        }
    }

    /// [`Bvh::cast`] on the binary tree, as it was before the 4-wide tree: the reference the
    /// tests compare the 4-wide traversal with.
    #[cfg(test)]
    pub(crate) fn cast_binary<F: FnMut(u32, f64) -> Option<f64>>(
        &self,
        origin: Vec3,
        dir: Vec3,
        t_max: f64,
        mut hit: F,
    ) -> Option<(f64, u32)> {
        if self.nodes.is_empty() {
            return None;
        }
        let o = [origin.x as f32, origin.y as f32, origin.z as f32];
        let inv = [1.0 / dir.x as f32, 1.0 / dir.y as f32, 1.0 / dir.z as f32];
        // The f32 slab test's own rounding (origin, 1/dir, products: a few ulps of the
        // coordinates) is covered by the boxes' padding; a box entered up to `slack` past the
        // best hit is still visited.
        let mut best = t_max;
        let mut found = None;
        let slab = |n: &Node, best: f64| -> Option<f32> {
            let mut t0 = 0.0f32;
            let mut t1 = best as f32 * 1.000_001 + 1e-6;
            for k in 0..3 {
                let a = (n.lo[k] - o[k]) * inv[k];
                let b = (n.hi[k] - o[k]) * inv[k];
                t0 = t0.max(a.min(b));
                t1 = t1.min(a.max(b));
            }
            (t0 <= t1).then_some(t0)
        };
        let t_root = slab(&self.nodes[0], best)?;
        // Each entry carries the box's entry distance: a box popped after a nearer hit was
        // found beyond it is skipped without testing its children or items.
        let mut stack = [(0u32, 0.0f32); 64];
        stack[0] = (0, t_root);
        let mut sp = 1usize;
        while sp > 0 {
            sp -= 1;
            let (index, entry) = stack[sp];
            if f64::from(entry) > best * 1.000_001 + 1e-6 {
                continue;
            }
            let node = &self.nodes[index as usize];
            if node.count > 0 {
                let (a, b) = (node.first as usize, (node.first + node.count) as usize);
                for &item in &self.order[a..b] {
                    if let Some(t) = hit(item, best) {
                        if t < best {
                            best = t;
                            found = Some((t, item));
                        }
                    }
                }
                continue;
            }
            let (l, r) = (node.first, node.first + 1);
            let tl = slab(&self.nodes[l as usize], best);
            let tr = slab(&self.nodes[r as usize], best);
            match (tl, tr) {
                (Some(a), Some(b)) => {
                    // Far child first on the stack, so the near one is popped next.
                    let (near, far) = if a <= b {
                        ((l, a), (r, b))
                    } else {
                        ((r, b), (l, a))
                    };
                    if sp + 2 > stack.len() {
                        // Deeper than any tree of up to 2^60 items: cannot happen.
                        continue;
                    }
                    stack[sp] = far;
                    stack[sp + 1] = near;
                    sp += 2;
                }
                (Some(a), None) => {
                    stack[sp] = (l, a);
                    sp += 1;
                }
                (None, Some(b)) => {
                    stack[sp] = (r, b);
                    sp += 1;
                }
                (None, None) => {}
            }
        }
        found
    }

    /// The item of least value: `value(item, best)` gives an item's value (it may return
    /// anything at or above `best` when it can tell the item cannot beat it), and `bound(lo,
    /// hi)` a lower bound on the value of every item in a box (m). Boxes whose bound is at or
    /// above the best value so far (initially `beat`) are skipped, nearer boxes first.
    /// Returns the best value and its item, `None` when no item beat `beat`.
    #[inline]
    pub fn best<B, F>(&self, beat: f64, bound: B, mut value: F) -> Option<(f64, u32)>
    where
        B: Fn(Vec3, Vec3) -> f64,
        F: FnMut(u32, f64) -> f64,
    {
        if self.nodes.is_empty() {
            return None;
        }
        let bbox = |n: &Node| {
            bound(
                Vec3::new(n.lo[0] as f64, n.lo[1] as f64, n.lo[2] as f64),
                Vec3::new(n.hi[0] as f64, n.hi[1] as f64, n.hi[2] as f64),
            )
        };
        let mut best = beat;
        let mut found = None;
        let mut stack = [(0u32, 0.0f64); 64];
        let mut sp = 0usize;
        let root = bbox(&self.nodes[0]);
        if root < best {
            stack[0] = (0, root);
            sp = 1;
        }
        while sp > 0 {
            sp -= 1;
            let (idx, b) = stack[sp];
            if b >= best {
                continue;
            }
            let node = &self.nodes[idx as usize];
            if node.count > 0 {
                let (a, e) = (node.first as usize, (node.first + node.count) as usize);
                for &item in &self.order[a..e] {
                    let v = value(item, best);
                    if v < best {
                        best = v;
                        found = Some((v, item));
                    }
                }
                continue;
            }
            let (l, r) = (node.first, node.first + 1);
            let bl = bbox(&self.nodes[l as usize]);
            let br = bbox(&self.nodes[r as usize]);
            let (near, far) = if bl <= br {
                ((l, bl), (r, br))
            } else {
                ((r, br), (l, bl))
            };
            if sp + 2 > stack.len() {
                continue;
            }
            if far.1 < best {
                stack[sp] = far;
                sp += 1;
            }
            if near.1 < best {
                stack[sp] = near;
                sp += 1;
            }
        }
        found
    }
}

/// An item of [`Bvh::cull`]: the item and its padded box less the rays' origin (m).
#[derive(Clone, Copy, Debug)]
pub(crate) struct Culled {
    pub(crate) item: u32,
    pub(crate) l: [f64; 3],
    pub(crate) h: [f64; 3],
}

/// A box of ray directions `[lo, hi]` (each a unit vector's components) with the inverses
/// [`interval_entry`] multiplies by.
#[derive(Clone, Copy, Debug)]
pub(crate) struct DirBox {
    lo: [f64; 3],
    hi: [f64; 3],
    inv_lo: [f64; 3],
    inv_hi: [f64; 3],
}

impl DirBox {
    /// The box `[lo, hi]` of directions.
    pub(crate) fn new(lo: Vec3, hi: Vec3) -> DirBox {
        let (lo, hi) = ([lo.x, lo.y, lo.z], [hi.x, hi.y, hi.z]);
        DirBox {
            lo,
            hi,
            inv_lo: lo.map(|x| 1.0 / x),
            inv_hi: hi.map(|x| 1.0 / x),
        }
    }
}

/// The least `t` in `[0, t_bound]` (m) at which some ray from the origin with a direction in
/// `dirs` is in the box `[l, h]` (given less the origin, m), if any: for each axis, `t·lo ≤ h`
/// and `t·hi ≥ l`, exact for the box of directions and so conservative for any rays in it.
/// Products by the directions' inverses in place of quotients: an error of an ulp or two,
/// far inside the boxes' padding (a relative 1e-6 plus 1e-6 m).
#[inline]
pub(crate) fn interval_entry(l: [f64; 3], h: [f64; 3], dirs: &DirBox, t_bound: f64) -> Option<f64> {
    let (mut t0, mut t1) = (0.0f64, t_bound);
    for k in 0..3 {
        // Some direction of the box with t·d_k ≤ h: t·lo_k ≤ h.
        if dirs.lo[k] > 0.0 {
            t1 = t1.min(h[k] * dirs.inv_lo[k]);
        } else if dirs.lo[k] < 0.0 {
            t0 = t0.max(h[k] * dirs.inv_lo[k]);
        } else if h[k] < 0.0 {
            return None;
        }
        // And with t·d_k ≥ l: t·hi_k ≥ l.
        if dirs.hi[k] > 0.0 {
            t0 = t0.max(l[k] * dirs.inv_hi[k]);
        } else if dirs.hi[k] < 0.0 {
            t1 = t1.min(l[k] * dirs.inv_hi[k]);
        } else if l[k] > 0.0 {
            return None;
        }
    }
    (t0 <= t1).then_some(t0)
}

/// Distance (m) from `p` to the box `[lo, hi]` (0 inside).
#[inline]
pub fn box_point_distance(lo: Vec3, hi: Vec3, p: Vec3) -> f64 {
    (p - p.clamp(lo, hi)).length()
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng};

    fn random_boxes(n: usize, seed: u64) -> Vec<(Vec3, Vec3)> {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        (0..n)
            .map(|_| {
                let c = Vec3::new(
                    rng.random_range(-10.0..10.0),
                    rng.random_range(-10.0..10.0),
                    rng.random_range(0.0..5.0),
                );
                let h = Vec3::new(
                    rng.random_range(0.01..1.0),
                    rng.random_range(0.01..1.0),
                    rng.random_range(0.01..1.0),
                );
                (c - h, c + h)
            })
            .collect()
    }

    /// The slab test of a ray with a box in f64: entry t, if hit within [0, t_max].
    fn slab(lo: Vec3, hi: Vec3, o: Vec3, d: Vec3, t_max: f64) -> Option<f64> {
        let (mut t0, mut t1) = (0.0f64, t_max);
        for k in 0..3 {
            if d[k] == 0.0 {
                if o[k] < lo[k] || o[k] > hi[k] {
                    return None;
                }
                continue;
            }
            let (a, b) = ((lo[k] - o[k]) / d[k], (hi[k] - o[k]) / d[k]);
            t0 = t0.max(a.min(b));
            t1 = t1.min(a.max(b));
        }
        (t0 <= t1).then_some(t0)
    }

    #[test]
    fn given_random_boxes_then_the_cast_finds_the_nearest_box_as_a_full_scan_does() {
        // GIVEN 500 random boxes and their hierarchy
        let boxes = random_boxes(500, 3);
        let bvh = Bvh::build(&boxes);
        assert_eq!(bvh.len(), 500);
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(4);
        for _ in 0..3000 {
            // WHEN a random ray is cast (some along an axis)
            let o = Vec3::new(
                rng.random_range(-12.0..12.0),
                rng.random_range(-12.0..12.0),
                rng.random_range(-1.0..6.0),
            );
            let mut d = Vec3::new(
                rng.random_range(-1.0..1.0),
                rng.random_range(-1.0..1.0),
                rng.random_range(-1.0..1.0),
            );
            if rng.random_range(0.0..1.0) < 0.2 {
                d = Vec3::new(d.x, 0.0, 0.0);
            }
            let d = d.normalize_or(Vec3::X);
            let got = bvh.cast(o, d, 30.0, |i, best| {
                let (a, b) = boxes[i as usize];
                slab(a, b, o, d, best)
            });
            // THEN the hit is the nearest over all boxes
            let want = boxes
                .iter()
                .enumerate()
                .filter_map(|(i, (a, b))| slab(*a, *b, o, d, 30.0).map(|t| (t, i as u32)))
                .min_by(|a, b| a.0.total_cmp(&b.0));
            assert_eq!(got.map(|g| g.0), want.map(|w| w.0), "ray {o} {d}");
        }
    }

    #[test]
    fn given_random_boxes_then_the_wide_cast_gives_the_binary_casts_hit_to_the_bit() {
        // GIVEN hierarchies of 1 to 3 000 random boxes, and of boxes nested along a line (a
        // deep tree, past the inline stack)
        let mut sets: Vec<Vec<(Vec3, Vec3)>> = [1, 2, 3, 5, 17, 300, 3000]
            .iter()
            .map(|&n| random_boxes(n, n as u64))
            .collect();
        sets.push(
            (0..2000)
                .map(|i| {
                    let x = 1.5f64.powi(i % 60);
                    (Vec3::new(x, -0.1, -0.1), Vec3::new(x * 1.01, 0.1, 0.1))
                })
                .collect(),
        );
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(8);
        for boxes in &sets {
            let bvh = Bvh::build(boxes);
            for r in 0..4000 {
                // WHEN a random ray is cast (some along an axis, some from a box's corner)
                let mut o = Vec3::new(
                    rng.random_range(-12.0..12.0),
                    rng.random_range(-12.0..12.0),
                    rng.random_range(-1.0..6.0),
                );
                if r % 7 == 0 {
                    o = boxes[r % boxes.len()].0;
                }
                let mut d = Vec3::new(
                    rng.random_range(-1.0..1.0),
                    rng.random_range(-1.0..1.0),
                    rng.random_range(-1.0..1.0),
                );
                match r % 5 {
                    0 => d = Vec3::new(d.x, 0.0, 0.0),
                    1 => d = Vec3::new(0.0, d.y, -0.0),
                    _ => {}
                }
                let d = d.normalize_or(Vec3::X);
                let t_max = if r % 3 == 0 { f64::INFINITY } else { 30.0 };
                let exact = |i: u32, best: f64| {
                    let (a, b) = boxes[i as usize];
                    slab(a, b, o, d, best).filter(|&t| t < best)
                };
                let got = bvh.cast(o, d, t_max, exact);
                let want = bvh.cast_binary(o, d, t_max, exact);
                // THEN the hit is the same to the bit, on an item that is hit there (another
                // than the binary tree's only on a tie, as from inside overlapping boxes)
                let bits = |h: Option<(f64, u32)>| h.map(|h| h.0.to_bits());
                assert_eq!(bits(got), bits(want), "ray {o} {d}");
                if let Some((t, i)) = got {
                    assert_eq!(exact(i, f64::INFINITY), Some(t));
                }
            }
        }
    }

    #[test]
    fn given_random_boxes_then_the_nearest_box_to_a_point_is_found() {
        let boxes = random_boxes(300, 5);
        let bvh = Bvh::build(&boxes);
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(6);
        for _ in 0..2000 {
            let p = Vec3::new(
                rng.random_range(-15.0..15.0),
                rng.random_range(-15.0..15.0),
                rng.random_range(-3.0..8.0),
            );
            let got = bvh.best(
                f64::INFINITY,
                |lo, hi| box_point_distance(lo, hi, p),
                |i, _| {
                    let (a, b) = boxes[i as usize];
                    box_point_distance(a, b, p)
                },
            );
            let want = boxes
                .iter()
                .map(|(a, b)| box_point_distance(*a, *b, p))
                .fold(f64::INFINITY, f64::min);
            assert_eq!(got.unwrap().0, want);
        }
    }
}
