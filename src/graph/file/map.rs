//! The workspace-to-roadmap map (the dynamic-roadmap idea of Leven &
//! Hutchinson 2002): a grid of cubic cells over every stored swept box and,
//! per cell, the edges whose whole-arm swept boxes (`edge-arm-box`, any
//! capsule) meet it. Built from those boxes alone (so at export, after them),
//! checked at open ([`super::GraphFile`]), read in place by the request-time
//! checks: a request obstacle's bounding box covers a few cells, and the
//! union of their lists holds every edge the obstacle may block.
//!
//! Conservative by construction: a box and an obstacle that meet share a
//! point, and the point's cell is in the cell range of both (the same
//! monotone formula maps both to cells, [`Grid::range`]).

use super::format::{Aabb, MapInfo};

/// Cell edge length written by [`build`] (metres): about an obstacle's size,
/// so a 6 cm box covers up to 3 cells per axis, and a link's swept box over
/// an edge a few dozen.
pub const MAP_CELL_M: f32 = 0.05;
/// Most cells a file's grid may have (bounds the offsets section).
pub const MAX_MAP_CELLS: u64 = 1 << 22;

/// The grid of a [`MapInfo`].
#[derive(Debug, Clone, Copy)]
pub struct Grid {
    origin: [f64; 3],
    cell: f64,
    dims: [u32; 3],
}

impl Grid {
    /// The grid a map-info record describes.
    pub fn of(info: &MapInfo) -> Grid {
        Grid {
            origin: info.origin.map(|v| v as f64),
            cell: info.cell_m as f64,
            dims: info.dims,
        }
    }

    /// Cell index range `[lo, hi]` (inclusive) per axis of the box
    /// `[lo, hi]`, clamped to the grid; `None` if the box misses it.
    #[inline]
    pub fn range(&self, lo: [f64; 3], hi: [f64; 3]) -> Option<[[u32; 2]; 3]> {
        let mut r = [[0u32; 2]; 3];
        for k in 0..3 {
            let a = ((lo[k] - self.origin[k]) / self.cell).floor();
            let b = ((hi[k] - self.origin[k]) / self.cell).floor();
            let top = self.dims[k] as f64 - 1.0;
            // NaN (a non-finite box) misses the grid too.
            if a.is_nan() || b.is_nan() || a > top || b < 0.0 {
                return None;
            }
            r[k] = [a.max(0.0) as u32, b.min(top) as u32];
        }
        Some(r)
    }

    /// Calls `f` with the index of every cell the box `[lo, hi]` meets.
    #[inline]
    pub fn cells_in(&self, lo: [f64; 3], hi: [f64; 3], mut f: impl FnMut(usize)) {
        let Some([x, y, z]) = self.range(lo, hi) else {
            return;
        };
        let (dx, dy) = (self.dims[0] as usize, self.dims[1] as usize);
        for k in z[0]..=z[1] {
            for j in y[0]..=y[1] {
                let row = dx * (j as usize + dy * k as usize);
                for i in x[0]..=x[1] {
                    f(row + i as usize);
                }
            }
        }
    }

    /// [`Self::cells_in`] of a stored box.
    #[inline]
    pub fn cells_of(&self, b: &Aabb, f: impl FnMut(usize)) {
        let v = |k: usize| b[k] as f64;
        self.cells_in([v(0), v(1), v(2)], [v(3), v(4), v(5)], f)
    }
}

/// The map as read from a file.
#[derive(Debug, Clone, Copy)]
pub struct WorkspaceMap<'a> {
    /// The grid.
    pub grid: Grid,
    /// `cells + 1` offsets into `edges`.
    pub offsets: &'a [u32],
    /// Per cell, ascending edge ids.
    pub edges: &'a [u32],
}

impl WorkspaceMap<'_> {
    /// Calls `f` with every edge listed in a cell the box `[lo, hi]` meets
    /// (an edge in several of them, several times).
    #[inline]
    pub fn edges_near(&self, lo: [f64; 3], hi: [f64; 3], mut f: impl FnMut(u32)) {
        self.grid.cells_in(lo, hi, |c| {
            let (a, b) = (self.offsets[c] as usize, self.offsets[c + 1] as usize);
            self.edges[a..b].iter().for_each(|&e| f(e));
        });
    }
}

/// A map built in memory (export time).
#[derive(Debug, Clone, PartialEq)]
pub struct BuiltMap {
    /// The grid record.
    pub info: MapInfo,
    /// `cells + 1` offsets.
    pub offsets: Vec<u32>,
    /// Per cell, ascending edge ids.
    pub edges: Vec<u32>,
}

/// The map of `boxes` (`n_caps` per edge, edge-major as in `edge-arm-box`)
/// with cells of `cell_m` metres; `None` without boxes or when the grid would
/// exceed [`MAX_MAP_CELLS`] or 2³² entries.
pub fn build(boxes: &[Aabb], n_caps: usize, cell_m: f32) -> Option<BuiltMap> {
    if boxes.is_empty() || n_caps == 0 || cell_m.is_nan() || cell_m <= 0.0 {
        return None;
    }
    let (mut lo, mut hi) = ([f32::INFINITY; 3], [f32::NEG_INFINITY; 3]);
    for b in boxes {
        for k in 0..3 {
            lo[k] = lo[k].min(b[k]);
            hi[k] = hi[k].max(b[k + 3]);
        }
    }
    let c = cell_m as f64;
    let dims: [u32; 3] =
        std::array::from_fn(|k| (((hi[k] - lo[k]) as f64 / c).floor() as u32).saturating_add(1));
    if dims.iter().map(|&d| d as u64).product::<u64>() > MAX_MAP_CELLS {
        return None;
    }
    let mut info = MapInfo {
        origin: lo,
        cell_m,
        dims,
        n_entries: 0,
        reserved: [0; 8],
    };
    let grid = Grid::of(&info);
    let cells = dims.iter().map(|&d| d as usize).product::<usize>();
    // Two passes (count, fill) over the edges in order: lists come out ascending.
    let mut last = vec![u32::MAX; cells];
    let mut count = vec![0u32; cells + 1];
    let per_edge = |e: usize, f: &mut dyn FnMut(usize)| {
        for b in &boxes[e * n_caps..(e + 1) * n_caps] {
            grid.cells_of(b, &mut *f);
        }
    };
    let m = boxes.len() / n_caps;
    for e in 0..m {
        per_edge(e, &mut |cell| {
            if last[cell] != e as u32 {
                last[cell] = e as u32;
                count[cell + 1] += 1;
            }
        });
    }
    for i in 0..cells {
        count[i + 1] = count[i].checked_add(count[i + 1])?;
    }
    let offsets = count;
    let mut fill = offsets[..cells].to_vec();
    let mut edges = vec![0u32; offsets[cells] as usize];
    last.iter_mut().for_each(|l| *l = u32::MAX);
    for e in 0..m {
        per_edge(e, &mut |cell| {
            if last[cell] != e as u32 {
                last[cell] = e as u32;
                edges[fill[cell] as usize] = e as u32;
                fill[cell] += 1;
            }
        });
    }
    info.n_entries = edges.len() as u32;
    Some(BuiltMap {
        info,
        offsets,
        edges,
    })
}
