//! Building an 8-wide BVH from obvhs's binary one: subtrees small enough become leaves, every
//! other node takes the children of its larger children while they fit in its slots.

use super::bvh8::{Bvh8, EMPTY, LEAF, Node, QUARTETS, WIDTH, leaf_range};
use obvhs::aabb::Aabb;
use obvhs::bvh2::Bvh2;

impl Bvh8 {
    /// Collapses a binary BVH with one primitive per leaf: every subtree of at most
    /// `leaf_size` primitives becomes a leaf (siblings sharing one where they fit and
    /// `merge_area` allows: see `Packet::MERGE_AREA`),
    /// made by `leaf` from the primitive indices; every other node takes the children of its
    /// larger children while they fit in `WIDTH` slots.
    pub(super) fn collapse(
        bvh2: &Bvh2,
        leaf_size: usize,
        merge_area: f32,
        mut leaf: impl FnMut(&[u32]) -> u32,
    ) -> Self {
        let nodes2 = &bvh2.nodes;
        if nodes2.is_empty() {
            return Self::empty();
        }
        let children = |i: usize| [nodes2[i].first_index as usize, nodes2[i].first_index as usize + 1];
        // Primitives under each node, from a preorder walked backwards.
        let mut preorder = Vec::with_capacity(nodes2.len());
        let mut todo = vec![0usize];
        while let Some(i) = todo.pop() {
            preorder.push(i);
            if !nodes2[i].is_leaf() {
                todo.extend(children(i));
            }
        }
        let mut count = vec![0u32; nodes2.len()];
        for &i in preorder.iter().rev() {
            count[i] =
                if nodes2[i].is_leaf() { nodes2[i].prim_count } else { children(i).iter().map(|&c| count[c]).sum() };
        }
        // A subtree may become one leaf only where each of its nodes passes the merge test
        // against its children: a few large triangles, a room's walls, would otherwise share
        // leaves as large as the room, which every ray then tests.
        let mut mergeable = vec![true; nodes2.len()];
        for &i in preorder.iter().rev() {
            if !nodes2[i].is_leaf() {
                let [a, b] = children(i);
                let sum = nodes2[a].aabb().half_area() + nodes2[b].aabb().half_area();
                mergeable[i] = mergeable[a] && mergeable[b] && nodes2[i].aabb().half_area() <= merge_area * sum;
            }
        }
        let small_enough = |k: usize| count[k] as usize <= leaf_size && mergeable[k];
        let mut gathered = Vec::with_capacity(leaf_size);
        let mut make_leaf = |group: &[usize], leaf: &mut dyn FnMut(&[u32]) -> u32| {
            gathered.clear();
            let mut todo = group.to_vec();
            todo.reverse();
            while let Some(j) = todo.pop() {
                let n = &nodes2[j];
                if n.is_leaf() {
                    let first = n.first_index as usize;
                    gathered.extend_from_slice(&bvh2.primitive_indices[first..first + n.prim_count as usize]);
                } else {
                    todo.extend(children(j).into_iter().rev());
                }
            }
            leaf(&gathered)
        };
        if small_enough(0) {
            return Bvh8 { nodes: Vec::new(), root: make_leaf(&[0], &mut leaf), stack_needed: 0, guard: None };
        }
        // Small subtrees side by side share a leaf (first fit, largest first) when the union's
        // area is at most `merge_area` times the sum of theirs.
        let pack = |small: &[usize]| {
            let mut sorted = small.to_vec();
            sorted.sort_by_key(|&k| std::cmp::Reverse(count[k]));
            let mut bins: Vec<(u32, Aabb, Vec<usize>)> = Vec::new();
            for k in sorted {
                let aabb = *nodes2[k].aabb();
                let fits = |(n, bin, _): &&mut (u32, Aabb, Vec<usize>)| {
                    (*n + count[k]) as usize <= leaf_size
                        && bin.union(&aabb).half_area() <= merge_area * (bin.half_area() + aabb.half_area())
                };
                match bins.iter_mut().find(|b| fits(b)) {
                    Some((n, bin, group)) => {
                        *n += count[k];
                        *bin = bin.union(&aabb);
                        group.push(k);
                    }
                    None => bins.push((count[k], aabb, vec![k])),
                }
            }
            bins.into_iter().map(|(_, _, group)| group).collect::<Vec<_>>()
        };
        let mut nodes = Vec::with_capacity(nodes2.len() / 3);
        let mut depth_max = 0;
        // (binary node, its wide node's parent and slot, depth)
        let mut todo = vec![(0usize, usize::MAX, 0usize, 1usize)];
        while let Some((i, parent, slot, depth)) = todo.pop() {
            let index = nodes.len();
            if parent != usize::MAX {
                let p: &mut Node = &mut nodes[parent];
                p.child[slot] = index as u32;
            }
            depth_max = depth_max.max(depth);
            // Open subtrees too big for a leaf, largest area first, while the children still
            // fit in the slots (skipping those whose opening would not).
            let (mut big, mut small): (Vec<usize>, Vec<usize>) =
                children(i).into_iter().partition(|&k| !small_enough(k));
            let mut leaves = pack(&small);
            let mut tried = Vec::new();
            loop {
                let candidate = (0..big.len())
                    .filter(|&a| !tried.contains(&big[a]))
                    .max_by(|&a, &b| nodes2[big[a]].aabb().half_area().total_cmp(&nodes2[big[b]].aabb().half_area()));
                let Some(at) = candidate else { break };
                let mut big2 = big.clone();
                let k = big2.swap_remove(at);
                let mut small2 = small.clone();
                for c in children(k) {
                    if small_enough(c) { small2.push(c) } else { big2.push(c) }
                }
                let leaves2 = pack(&small2);
                if big2.len() + leaves2.len() > WIDTH {
                    tried.push(k);
                    continue;
                }
                (big, small, leaves) = (big2, small2, leaves2);
            }
            let mut node = Node::empty();
            let groups = big.iter().map(std::slice::from_ref).chain(leaves.iter().map(Vec::as_slice));
            for (slot, group) in groups.enumerate() {
                for &k in group {
                    let aabb = nodes2[k].aabb();
                    for axis in 0..3 {
                        let lower = node.bound_mut(axis, slot);
                        *lower = lower.min(aabb.min[axis]);
                        let upper = node.bound_mut(axis + 3, slot);
                        *upper = upper.max(aabb.max[axis]);
                    }
                }
                if slot < big.len() {
                    todo.push((group[0], index, slot, depth + 1));
                } else {
                    node.child[slot] = make_leaf(group, &mut leaf);
                }
            }
            // Children still to build link themselves in when they are popped.
            nodes.push(node);
        }
        Bvh8 { nodes, root: 0, stack_needed: (WIDTH - 1) * depth_max + 1, guard: None }
    }

    /// The surface area heuristic's cost of a ray that enters the root's box, in tests of four
    /// lanes: one per four slots of a node and one per packet or shape of a leaf, each
    /// weighted by the odds that the ray enters its box (the box's area over the root's).
    pub(super) fn sah_cost(&self) -> f32 {
        if self.root == EMPTY {
            return 0.0;
        }
        if self.root & LEAF != 0 {
            return leaf_range(self.root).1 as f32;
        }
        let root = &self.nodes[self.root as usize];
        let root_box = root.slots().map(|slot| root.child_box(slot)).fold(Aabb::empty(), |a, b| a.union(&b));
        let root_area = root_box.half_area().max(f32::MIN_POSITIVE);
        let (mut cost, mut todo) = (0.0, vec![(self.root, 1.0f32)]);
        while let Some((i, odds)) = todo.pop() {
            cost += odds * QUARTETS as f32;
            let node = &self.nodes[i as usize];
            for slot in node.slots() {
                let odds = (node.child_box(slot).half_area() / root_area).min(1.0);
                match node.child[slot] {
                    code if code & LEAF != 0 => cost += odds * leaf_range(code).1 as f32,
                    child => todo.push((child, odds)),
                }
            }
        }
        cost
    }
}
