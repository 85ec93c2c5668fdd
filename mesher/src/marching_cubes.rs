//! Marching cubes (Lorensen & Cline 1987, SIGGRAPH '87, doi 10.1145/37402.37422) with its
//! case table generated, not typed in, by a rule that makes the surface watertight.
//!
//! Corner `c` of a cell sits at `(c & 1, (c >> 1) & 1, (c >> 2) & 1)`; edge `e` runs along
//! axis `e / 4` from corner [`EDGE_CORNER`]`[e]`:
//!
//! ```text
//!         6 ---------- 7        z
//!        /|           /|        |  y
//!       4 ---------- 5 |        | /
//!       | |          | |        |/
//!       | 2 ---------|-3        +------ x
//!       |/           |/
//!       0 ---------- 1          edges 0-3: along x from corners 0, 2, 4, 6
//!                               edges 4-7: along y from corners 0, 1, 4, 5
//!                               edges 8-11: along z from corners 0, 1, 2, 3
//! ```
//!
//! The table: on each of the six faces, walking its corners counter-clockwise seen from
//! outside the cell, every run of inside corners (value >= iso) is cut off by one segment,
//! from the edge where the walk enters the inside to the edge where it leaves. Each face
//! decides its ambiguous case (two diagonal inside corners) by itself, the same way from
//! both cells that share it, so neighbouring cells' polygons meet edge to edge and the
//! mesh is closed. The segments of a cell chain into loops (each crossed edge starts one
//! segment and ends one), and each loop is split into a fan of triangles, wound so that
//! their normals point from inside to outside.

use std::sync::OnceLock;

/// The corner an edge starts from (it ends at that corner plus one step along its axis).
pub const EDGE_CORNER: [u8; 12] = [0, 2, 4, 6, 0, 1, 4, 5, 0, 1, 2, 3];

/// Edge along `axis` starting at `corner` (whose `axis` bit is 0).
fn edge_of(corner: u8, axis: u8) -> u8 {
    (0..4).map(|k| 4 * axis + k).find(|&e| EDGE_CORNER[e as usize] == corner).unwrap_or(0)
}

/// The edge between two corners that differ in exactly one bit.
fn edge_between(a: u8, b: u8) -> u8 {
    let axis = (a ^ b).trailing_zeros() as u8;
    edge_of(a.min(b), axis)
}

/// The triangles of case `case` (bit `c` set when corner `c` is inside), as triples of
/// edge numbers.
pub fn case_triangles(case: u8) -> &'static [[u8; 3]] {
    static TABLE: OnceLock<Vec<Vec<[u8; 3]>>> = OnceLock::new();
    &TABLE.get_or_init(|| (0..=255u8).map(build_case).collect())[case as usize]
}

fn build_case(case: u8) -> Vec<[u8; 3]> {
    let inside = |c: u8| case >> c & 1 == 1;
    // next[e] = the edge where the segment that starts at edge e ends.
    let mut next = [u8::MAX; 12];
    for axis in 0..3u8 {
        let (u, v) = ((axis + 1) % 3, (axis + 2) % 3);
        for side in 0..2u8 {
            // Counter-clockwise seen from +axis; reversed for the face facing -axis.
            let mut ring: Vec<u8> = [(0, 0), (1, 0), (1, 1), (0, 1)]
                .iter()
                .map(|&(a, b)| side << axis | a << u | b << v)
                .collect();
            if side == 0 {
                ring.reverse();
            }
            for k in 0..4 {
                let (c0, c1) = (ring[k], ring[(k + 1) % 4]);
                if !inside(c0) && inside(c1) {
                    // Entering a run of inside corners: find where it is left.
                    let mut m = (k + 1) % 4;
                    while inside(ring[(m + 1) % 4]) {
                        m = (m + 1) % 4;
                    }
                    let exit = edge_between(ring[m], ring[(m + 1) % 4]);
                    next[edge_between(c0, c1) as usize] = exit;
                }
            }
        }
    }
    let mut tris = Vec::new();
    let mut seen = [false; 12];
    for start in 0..12u8 {
        if next[start as usize] == u8::MAX || seen[start as usize] {
            continue;
        }
        let mut ring = vec![start];
        seen[start as usize] = true;
        let mut e = next[start as usize];
        while e != start {
            seen[e as usize] = true;
            ring.push(e);
            e = next[e as usize];
        }
        for k in 1..ring.len() - 1 {
            tris.push([ring[0], ring[k], ring[k + 1]]);
        }
    }
    tris
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn empty_and_full_cells_have_no_triangles() {
        assert!(case_triangles(0).is_empty());
        assert!(case_triangles(255).is_empty());
    }

    /// One inside corner: one triangle through its three edges.
    #[test]
    fn single_corner_is_one_triangle() {
        for c in 0..8u8 {
            let t = case_triangles(1 << c);
            assert_eq!(t.len(), 1, "corner {c}");
            let mut edges = t[0].to_vec();
            edges.sort();
            let mut want: Vec<u8> = (0..3).map(|axis| {
                let base = c & !(1 << axis);
                edge_of(base, axis)
            }).collect();
            want.sort();
            assert_eq!(edges, want);
        }
    }

    /// Every case's triangles close up into loops: each edge of the polygon boundary of a
    /// cell lies on a cube face, and every crossed edge is used. A case and its complement
    /// cross the same edges.
    #[test]
    fn every_crossed_edge_is_used_and_complements_match() {
        for case in 0..=255u8 {
            let crossed: Vec<u8> = (0..12u8)
                .filter(|&e| {
                    let a = EDGE_CORNER[e as usize];
                    let b = a | 1 << (e / 4);
                    (case >> a & 1) != (case >> b & 1)
                })
                .collect();
            let mut used: Vec<u8> = case_triangles(case).iter().flatten().copied().collect();
            used.sort();
            used.dedup();
            assert_eq!(used, crossed, "case {case}");
            let mut comp: Vec<u8> = case_triangles(!case).iter().flatten().copied().collect();
            comp.sort();
            comp.dedup();
            assert_eq!(comp, crossed, "complement of case {case}");
        }
    }
}
