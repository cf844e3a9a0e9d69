//! Primitives tested four at a time: the `Packet` kinds (`Triangle4`, `Quad4`) and `Packed`,
//! one kind's packets under its own 8-wide BVH.

use super::build_bvh2;
use super::bvh8::{BoxRay, Bvh8, LEAF_MAX, Leaf, leaf_code, leaf_range};
use super::wide::NodeTest;
use crate::geometry::{self, Primitive};
use glam::{Vec2, Vec3};
use obvhs::bvh2::Bvh2;

/// A kind of primitive tested four at a time. `positions` are the shared vertex positions
/// that triangle packets index (quads keep their own data and ignore them).
pub(super) trait Packet: Sized {
    /// Primitives a leaf holds at most, in packets of four.
    const LEAF_SIZE: usize;
    /// Sibling leaves share a packet when the union of their boxes has at most this times the
    /// sum of their areas. 1 is the surface area heuristic's own criterion (a ray meets a box
    /// with odds in proportion to its area, and a packet costs the same for one lane as for
    /// four); more trades rays for fuller packets.
    const MERGE_AREA: f32;
    /// Whether one packet may hold primitives of different groups, each primitive then
    /// keeping its own (4 bytes each); otherwise a packet holds one group's and records it.
    const MIXES_GROUPS: bool;
    /// What one lane is packed from.
    type Lane: Copy;
    /// What the test needs of a ray beyond its origin and direction, made when the ray first
    /// reaches a leaf: most rays of a scene miss most of its kinds of primitive.
    type Prepared;
    fn pack(lanes: &[Self::Lane]) -> Self;
    fn unpack(&self, positions: &[Vec3], lane: usize) -> Primitive;
    fn prepare(ray: &geometry::TestRay) -> Self::Prepared;
    /// The nearest lane hit, its t and its surface coordinates (`Hit::uv`). Unused lanes
    /// repeat the last primitive, so they are never nearer than it and need no mask.
    fn intersect(
        &self,
        positions: &[Vec3],
        ray: &geometry::TestRay,
        prepared: &Self::Prepared,
        tmax: f32,
    ) -> Option<LaneHit>;
}

/// The nearest lane of a packet a ray hits: its t and its surface coordinates (`Hit::uv`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct LaneHit {
    pub(super) lane: usize,
    pub(super) t: f32,
    pub(super) uv: Vec2,
}

/// The nearest hit among a `Packed`'s primitives: where it is stored, and its surface
/// coordinates; the ray's t is the caller's.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct PacketHit {
    pub(super) packet: u32,
    pub(super) lane: u8,
    pub(super) uv: Vec2,
}

/// One kind of primitive in packets under its own 8-wide BVH.
pub(super) struct Packed<P> {
    pub(super) bvh: Bvh8,
    pub(super) packets: Vec<P>,
    /// The vertex positions triangle packets index; empty for quads.
    pub(super) positions: Vec<Vec3>,
    /// Per packet: its first primitive number (its lanes follow on) and its first lane's
    /// group, which is every lane's unless `P::MIXES_GROUPS`.
    pub(super) info: Vec<PacketInfo>,
    /// With `P::MIXES_GROUPS`, each primitive's group, by number from this set's first.
    pub(super) groups: Vec<u32>,
}

#[derive(Clone, Copy, Debug)]
pub(super) struct PacketInfo {
    pub(super) first: u32,
    pub(super) group: u32,
}

impl<P: Packet> Packed<P> {
    /// Packs this kind's primitives, `primitives[index[k]]` packed from `data[k]`, numbering
    /// them from `order.len()` on and appending their input indices to `order`. Unless
    /// `P::MIXES_GROUPS`, a packet holds one group's primitives only, so a leaf whose
    /// primitives span groups takes a packet each.
    ///
    /// A few primitives whose boxes overlap, as the Cornell box's walls do, cost less tested
    /// all at once than through a tree, whose every node a ray from inside enters: they go in
    /// one leaf when the surface area heuristic says so (`Bvh8::sah_cost`; the Cornell box's 16
    /// quads: 4.9 tests through the tree against 4 packets; 5.0 under 4-wide nodes, where one
    /// leaf took 7 % fewer instructions in a render).
    pub(super) fn build(
        primitives: &[Primitive],
        groups: &[u32],
        index: &[u32],
        data: &[P::Lane],
        positions: Vec<Vec3>,
        order: &mut Vec<u32>,
    ) -> Self {
        let kind: Vec<Primitive> = index.iter().map(|&i| primitives[i as usize]).collect();
        let group = |k: u32| groups[index[k as usize] as usize];
        let bvh2 = build_bvh2(&kind);
        let base = order.len() as u32;
        let (mut packed, mut numbered) = Self::pack(&bvh2, P::LEAF_SIZE, P::MERGE_AREA, &group, index, data, base);
        if (1..=4 * LEAF_MAX).contains(&kind.len()) {
            let mut by_group: Vec<u32> = (0..kind.len() as u32).map(group).collect();
            by_group.sort_unstable();
            let one_leaf: usize =
                by_group.chunk_by(|a, b| P::MIXES_GROUPS || a == b).map(|run| run.len().div_ceil(4)).sum();
            if one_leaf <= LEAF_MAX && (one_leaf as f32) < packed.bvh.sah_cost() {
                (packed, numbered) = Self::pack(&bvh2, kind.len(), f32::INFINITY, &group, index, data, base);
            }
        }
        order.extend(numbered);
        Packed { positions, ..packed }
    }

    /// `build`'s packing under the 8-wide collapse with `leaf_size` and `merge_area`: the
    /// packets, numbered from `base`, and their primitives' input indices in that order.
    fn pack(
        bvh2: &Bvh2,
        leaf_size: usize,
        merge_area: f32,
        group: &dyn Fn(u32) -> u32,
        index: &[u32],
        data: &[P::Lane],
        base: u32,
    ) -> (Self, Vec<u32>) {
        let (mut packets, mut info, mut order) = (Vec::new(), Vec::new(), Vec::new());
        let mut lane_groups = Vec::new();
        let mut leaf_prims = Vec::with_capacity(leaf_size);
        let bvh = Bvh8::collapse(bvh2, leaf_size, merge_area, |leaf| {
            leaf_prims.clear();
            leaf_prims.extend_from_slice(leaf);
            leaf_prims.sort_by_key(|&k| group(k));
            let start = packets.len();
            for run in
                leaf_prims.chunk_by(|&a, &b| P::MIXES_GROUPS || group(a) == group(b)).flat_map(|run| run.chunks(4))
            {
                info.push(PacketInfo { first: base + order.len() as u32, group: group(run[0]) });
                if P::MIXES_GROUPS {
                    lane_groups.extend(run.iter().map(|&k| group(k)));
                }
                order.extend(run.iter().map(|&k| index[k as usize]));
                let lanes: Vec<P::Lane> = run.iter().map(|&k| data[k as usize]).collect();
                packets.push(P::pack(&lanes));
            }
            leaf_code(start, packets.len() - start)
        });
        (Packed { bvh, packets, positions: Vec::new(), info, groups: lane_groups }, order)
    }

    /// The group of lane `lane` of packet `packet`.
    pub(super) fn group(&self, packet: u32, lane: u8) -> u32 {
        let info = self.info[packet as usize];
        if P::MIXES_GROUPS {
            self.groups[(info.first - self.info[0].first) as usize + lane as usize]
        } else {
            info.group
        }
    }

    /// The nearest hit closer than `t_best`, shortening `t_best`.
    #[inline(always)]
    pub(super) fn intersect(
        &self,
        wide: impl NodeTest,
        r: &BoxRay,
        ray: &geometry::TestRay,
        t_best: &mut f32,
    ) -> Option<PacketHit> {
        let mut leaf = Nearest { set: self, ray, prepared: None, best: None };
        self.bvh.traverse(wide, r, t_best, &mut leaf);
        leaf.best
    }

    #[inline(always)]
    pub(super) fn occluded(&self, wide: impl NodeTest, r: &BoxRay, ray: &geometry::TestRay, tmax: f32) -> bool {
        let mut leaf = Any { set: self, ray, prepared: None, hit: false };
        self.bvh.traverse(wide, r, &mut { tmax }, &mut leaf);
        leaf.hit
    }

    /// Primitive number `id`, which this set must hold.
    pub(super) fn primitive(&self, id: u32) -> Primitive {
        let packet = self.info.partition_point(|i| i.first <= id) - 1;
        self.packets[packet].unpack(&self.positions, (id - self.info[packet].first) as usize)
    }

    /// Each primitive's packet and lane, by number, up to number `end` (this set's last + 1).
    pub(super) fn lanes(&self, end: u32) -> impl Iterator<Item = (&P, usize)> + '_ {
        self.info.iter().enumerate().flat_map(move |(p, info)| {
            let next = self.info.get(p + 1).map_or(end, |i| i.first);
            (0..(next - info.first) as usize).map(move |lane| (&self.packets[p], lane))
        })
    }

    pub(super) fn primitives(&self, end: u32) -> impl Iterator<Item = Primitive> + '_ {
        self.lanes(end).map(|(packet, lane)| packet.unpack(&self.positions, lane))
    }

    pub(super) fn memory_bytes(&self) -> usize {
        self.bvh.memory_bytes()
            + std::mem::size_of_val(self.packets.as_slice())
            + std::mem::size_of_val(self.positions.as_slice())
            + std::mem::size_of_val(self.info.as_slice())
            + std::mem::size_of_val(self.groups.as_slice())
    }
}

/// A closest-hit traversal's leaf test: the nearest lane hit so far.
struct Nearest<'a, P: Packet> {
    set: &'a Packed<P>,
    ray: &'a geometry::TestRay,
    /// The ray's set-up for this kind's test, made at the first leaf (most rays of a scene
    /// never reach some of its BVHs).
    prepared: Option<P::Prepared>,
    best: Option<PacketHit>,
}

impl<P: Packet> Leaf for Nearest<'_, P> {
    #[inline(always)]
    fn visit(&mut self, code: u32, t_best: &mut f32) -> bool {
        let prepared = self.prepared.get_or_insert_with(|| P::prepare(self.ray));
        let (first, count) = leaf_range(code);
        for packet in first..first + count {
            if let Some(LaneHit { lane, t, uv }) =
                self.set.packets[packet].intersect(&self.set.positions, self.ray, prepared, *t_best)
            {
                *t_best = t;
                self.best = Some(PacketHit { packet: packet as u32, lane: lane as u8, uv });
            }
        }
        false
    }
}

/// A shadow ray's leaf test: whether any lane is hit.
struct Any<'a, P: Packet> {
    set: &'a Packed<P>,
    ray: &'a geometry::TestRay,
    prepared: Option<P::Prepared>,
    hit: bool,
}

impl<P: Packet> Leaf for Any<'_, P> {
    #[inline(always)]
    fn visit(&mut self, code: u32, t: &mut f32) -> bool {
        let prepared = self.prepared.get_or_insert_with(|| P::prepare(self.ray));
        let (first, count) = leaf_range(code);
        for packet in &self.set.packets[first..first + count] {
            if packet.intersect(&self.set.positions, self.ray, prepared, *t).is_some() {
                self.hit = true;
                return true;
            }
        }
        false
    }
}

/// The lane in `mask` with the smallest t; the first of equals.
#[inline(always)]
pub(super) fn nearest_lane(mut mask: u32, t: &[f32; 4]) -> Option<usize> {
    let mut best: Option<usize> = None;
    while mask != 0 {
        let i = mask.trailing_zeros() as usize;
        mask &= mask - 1;
        if best.is_none_or(|b| t[i] < t[b]) {
            best = Some(i);
        }
    }
    best
}
