//! The validation pass of [`GraphFile`]: every check the accessors rely on,
//! run once when a file is opened. After it, every section is in bounds,
//! 64-byte aligned, sized for its element type and consistent with the others,
//! so the accessors can hand out plain slices.

use std::ops::Range;
use std::path::PathBuf;

use super::error::OpenError;
use super::format::{
    ArmInfo, Header, LabelEntry, MapInfo, SectionEntry, SectionKind, HEADER_LEN, SECTION_ALIGN,
    SECTION_ENTRY_LEN, SELF_SLOT,
};
use super::header::check_header;
use super::kdtree;
use super::map::{Grid, MAX_MAP_CELLS};
use super::open::{GraphFile, ReadOptions, Sections};

impl GraphFile {
    /// Validates a whole image (mapped or copied, page-aligned) and wraps it.
    pub(super) fn validate(
        map: memmap2::Mmap,
        path: Option<PathBuf>,
        opts: ReadOptions,
    ) -> Result<GraphFile, OpenError> {
        let bytes: &[u8] = &map;
        let file_len = bytes.len() as u64;
        if bytes.len() < HEADER_LEN {
            return Err(OpenError::Truncated {
                expected: HEADER_LEN as u64,
                actual: file_len,
            });
        }
        let h: Header = bytemuck::pod_read_unaligned(&bytes[..HEADER_LEN]);
        check_header(&h, file_len)?;
        let table_end = HEADER_LEN + h.section_count as usize * SECTION_ENTRY_LEN;
        if table_end > bytes.len() {
            return Err(OpenError::Truncated {
                expected: table_end as u64,
                actual: file_len,
            });
        }
        let computed = crc32fast::hash(&bytes[HEADER_LEN..]);
        if computed != h.payload_crc32 {
            return Err(OpenError::PayloadChecksum {
                stored: h.payload_crc32,
                computed,
            });
        }

        // Section table: bounds, alignment, no overlap, each known kind once.
        let table: Vec<SectionEntry> = bytes[HEADER_LEN..table_end]
            .chunks_exact(SECTION_ENTRY_LEN)
            .map(bytemuck::pod_read_unaligned)
            .collect();
        let name = |e: &SectionEntry| match SectionKind::from_code(e.kind) {
            Some(k) => k.name().to_string(),
            None => format!("#{}", e.kind),
        };
        let mut spans: Vec<(u64, u64, String)> = Vec::with_capacity(table.len());
        for e in &table {
            if e.offset % SECTION_ALIGN as u64 != 0 {
                return Err(OpenError::SectionMisaligned {
                    kind: name(e),
                    offset: e.offset,
                });
            }
            let end = e.offset.checked_add(e.len);
            if e.offset < table_end as u64 || end.is_none_or(|end| end > file_len) {
                return Err(OpenError::SectionOutOfBounds {
                    kind: name(e),
                    offset: e.offset,
                    len: e.len,
                    file_len,
                });
            }
            if e.len > 0 {
                spans.push((e.offset, e.offset + e.len, name(e)));
            }
        }
        spans.sort();
        for w in spans.windows(2) {
            if w[1].0 < w[0].1 {
                return Err(OpenError::SectionOverlap {
                    a: w[0].2.clone(),
                    b: w[1].2.clone(),
                });
            }
        }

        let (n, m, dof) = (h.n_neurons, h.n_edges, h.dof as u64);
        let mut found: [Option<Range<usize>>; SectionKind::ALL.len()] = Default::default();
        let mut unknown_sections = 0;
        for e in &table {
            let Some(kind) = SectionKind::from_code(e.kind) else {
                unknown_sections += 1; // a later version's optional data: skip it
                continue;
            };
            let slot = SectionKind::ALL
                .iter()
                .position(|&k| k == kind)
                .unwrap_or(0);
            if found[slot].is_some() {
                return Err(OpenError::SectionDuplicate(kind));
            }
            let expected = match kind {
                SectionKind::Weights | SectionKind::KdPoints => n * dof,
                SectionKind::CsrOffsets => n + 1,
                SectionKind::CsrNeighbors | SectionKind::CsrEdge => 2 * m,
                SectionKind::Edges | SectionKind::EdgeLength | SectionKind::EdgeSweep => m,
                SectionKind::ToolBall | SectionKind::KdPerm | SectionKind::KdSplit => n,
                SectionKind::MetaJson
                | SectionKind::EdgeArmBox
                | SectionKind::LabelHopEntries
                | SectionKind::LabelHopWalk
                | SectionKind::Landmarks
                | SectionKind::MapCellOffsets
                | SectionKind::MapCellEdges => e.count,
                SectionKind::ArmInfo | SectionKind::LabelInfo | SectionKind::MapInfo => 1,
                SectionKind::HubOrder => n,
                SectionKind::LabelHopOffsets => n + 1,
                SectionKind::EdgeArmFree => m,
            };
            let es = kind.elem_size();
            if e.elem_size != es || e.count != expected || e.len != expected * es as u64 {
                return Err(OpenError::SectionSize {
                    kind,
                    count: e.count,
                    elem_size: e.elem_size,
                    len: e.len,
                    expected,
                    expected_elem_size: es,
                });
            }
            found[slot] = Some(e.offset as usize..(e.offset + e.len) as usize);
        }
        let mut get = |k: SectionKind| -> Result<Range<usize>, OpenError> {
            let slot = SectionKind::ALL.iter().position(|&x| x == k).unwrap_or(0);
            found[slot].take().ok_or(OpenError::SectionMissing(k))
        };
        let sec = Sections {
            weights: get(SectionKind::Weights)?,
            offsets: get(SectionKind::CsrOffsets)?,
            neighbors: get(SectionKind::CsrNeighbors)?,
            csr_edge: get(SectionKind::CsrEdge)?,
            edges: get(SectionKind::Edges)?,
            edge_length: get(SectionKind::EdgeLength)?,
            edge_sweep: get(SectionKind::EdgeSweep)?,
            tool_ball: get(SectionKind::ToolBall)?,
            kd_perm: get(SectionKind::KdPerm)?,
            kd_split: get(SectionKind::KdSplit)?,
            kd_points: get(SectionKind::KdPoints)?,
            meta_json: get(SectionKind::MetaJson).ok(),
            arm_info: get(SectionKind::ArmInfo).ok(),
            edge_arm_box: get(SectionKind::EdgeArmBox).ok(),
            edge_arm_free: get(SectionKind::EdgeArmFree).ok(),
            label_info: get(SectionKind::LabelInfo).ok(),
            hub_order: get(SectionKind::HubOrder).ok(),
            label_offsets: get(SectionKind::LabelHopOffsets).ok(),
            label_entries: get(SectionKind::LabelHopEntries).ok(),
            landmarks: get(SectionKind::Landmarks).ok(),
            label_walk: get(SectionKind::LabelHopWalk).ok(),
            map_info: get(SectionKind::MapInfo).ok(),
            map_offsets: get(SectionKind::MapCellOffsets).ok(),
            map_edges: get(SectionKind::MapCellEdges).ok(),
        };

        let gf = GraphFile {
            header: h,
            sec,
            unknown_sections,
            path,
            dof: h.dof as usize,
            n: h.n_neurons as usize,
            map,
        };
        gf.check_contents()?;
        if let Some(d) = opts.expect_dof {
            if d != gf.dof {
                return Err(OpenError::DofMismatch {
                    file: gf.dof,
                    expected: d,
                });
            }
        }
        Ok(gf)
    }

    /// Content checks; sections are known to be in bounds, aligned and sized.
    fn check_contents(&self) -> Result<(), OpenError> {
        let n = self.n;
        let w = self.weights();
        if let Some(i) = w.iter().position(|v| !v.is_finite()) {
            return Err(OpenError::NonFinite {
                section: SectionKind::Weights,
                index: i / self.dof,
            });
        }
        let off = self.offsets();
        let nb = self.all_neighbors();
        if off[0] != 0 {
            return Err(OpenError::BadOffsets {
                neuron: 0,
                reason: "the first offset is not 0",
            });
        }
        if off[n] as usize != nb.len() {
            return Err(OpenError::BadOffsets {
                neuron: n,
                reason: "the last offset is not the neighbour count 2m",
            });
        }
        for i in 0..n {
            if off[i + 1] < off[i] {
                return Err(OpenError::BadOffsets {
                    neuron: i,
                    reason: "offsets decrease",
                });
            }
        }
        for i in 0..n {
            let list = &nb[off[i] as usize..off[i + 1] as usize];
            for (k, &j) in list.iter().enumerate() {
                if j as usize >= n {
                    return Err(OpenError::IndexOutOfRange {
                        what: "neighbour",
                        entry: off[i] as usize + k,
                        index: j as u64,
                        n,
                    });
                }
                if j as usize == i {
                    return Err(OpenError::SelfLoop { neuron: i });
                }
                if k > 0 && list[k - 1] >= j {
                    return Err(OpenError::NotAscending { neuron: i });
                }
            }
        }
        let edges = self.edges();
        for (e, &[a, b]) in edges.iter().enumerate() {
            if a as usize >= n || b as usize >= n {
                return Err(OpenError::IndexOutOfRange {
                    what: "edge",
                    entry: e,
                    index: a.max(b) as u64,
                    n,
                });
            }
            if a >= b {
                return Err(OpenError::EdgeMismatch {
                    what: "edge",
                    entry: e,
                    reason: "not stored as [min, max] with min < max",
                });
            }
            let key = |[a, b]: [u32; 2]| ((a as u64) << 32) | b as u64;
            if e > 0 && key(edges[e - 1]) >= key([a, b]) {
                return Err(OpenError::EdgeMismatch {
                    what: "edge",
                    entry: e,
                    reason: "edges not strictly ascending",
                });
            }
        }
        let ce = self.all_edge_ids();
        for i in 0..n {
            for k in off[i] as usize..off[i + 1] as usize {
                let (j, e) = (nb[k], ce[k] as usize);
                let key = ((i as u32).min(j) as u64) << 32 | (i as u32).max(j) as u64;
                if e >= edges.len() || (((edges[e][0] as u64) << 32) | edges[e][1] as u64) != key {
                    return Err(OpenError::EdgeMismatch {
                        what: "csr-edge entry",
                        entry: k,
                        reason: "does not name the edge between its two neurons",
                    });
                }
            }
        }
        // Each undirected edge is named by exactly two CSR entries: the CSR has 2m
        // entries, all valid and distinct per list, so each edge appears at both ends.
        // Finite / non-negative checks run over the flat f32 views (vectorisable).
        let lens = self.edge_lengths();
        if let Some(i) = lens.iter().position(|l| !l.is_finite()) {
            return Err(OpenError::NonFinite {
                section: SectionKind::EdgeLength,
                index: i,
            });
        }
        if let Some(i) = lens.iter().position(|&l| l < 0.0) {
            return Err(OpenError::Negative {
                section: SectionKind::EdgeLength,
                index: i,
            });
        }
        let sweeps: &[f32] = bytemuck::cast_slice(self.edge_sweeps());
        if let Some(i) = sweeps.iter().position(|v| !v.is_finite()) {
            return Err(OpenError::NonFinite {
                section: SectionKind::EdgeSweep,
                index: i / 8,
            });
        }
        if let Some(i) = self
            .edge_sweeps()
            .iter()
            .position(|s| s.radius < 0.0 || s.deviation < 0.0)
        {
            return Err(OpenError::Negative {
                section: SectionKind::EdgeSweep,
                index: i,
            });
        }
        let balls: &[f32] = bytemuck::cast_slice(self.tool_balls());
        if let Some(i) = balls.iter().position(|v| !v.is_finite()) {
            return Err(OpenError::NonFinite {
                section: SectionKind::ToolBall,
                index: i / 4,
            });
        }
        if let Some(i) = self.tool_balls().iter().position(|t| t.radius < 0.0) {
            return Err(OpenError::Negative {
                section: SectionKind::ToolBall,
                index: i,
            });
        }
        kdtree::validate(
            self.kd_perm(),
            self.kd_split(),
            self.kd_points(),
            w,
            self.dof,
        )?;
        if let Some(r) = &self.sec.meta_json {
            std::str::from_utf8(&self.map[r.clone()]).map_err(|_| OpenError::MetaNotUtf8)?;
        }
        self.check_arm_sections()?;
        self.check_map()?;
        self.check_labels()
    }

    /// Hub labels and landmarks: an info record, a permutation as hub order;
    /// label offsets rising to the entry count, entries with hubs strictly
    /// ascending per neuron, hub in range, parent slot within the degree;
    /// landmark rows `n × L`, each value ≥ 0 or +inf.
    fn check_labels(&self) -> Result<(), OpenError> {
        let s = &self.sec;
        let bad = |reason: &'static str| OpenError::Labels { reason };
        let any = s.label_info.is_some()
            || s.hub_order.is_some()
            || s.label_offsets.is_some()
            || s.label_entries.is_some()
            || s.landmarks.is_some();
        if !any {
            return Ok(());
        }
        let Some(info) = self.label_info() else {
            return Err(bad("label sections without label-info"));
        };
        let n = self.n;
        let hops = info.metrics & 1 == 1;
        match (hops, &s.hub_order, &s.label_offsets, &s.label_entries) {
            (false, None, None, None) => {}
            (true, Some(order), Some(o), Some(e)) => {
                let order: &[u32] = self.slice(order);
                let mut seen = vec![false; n];
                for &v in order {
                    if v as usize >= n || std::mem::replace(&mut seen[v as usize], true) {
                        return Err(bad("hub-order is not a permutation of the neurons"));
                    }
                }
                let off: &[u32] = self.slice(o);
                let ent: &[LabelEntry] = self.slice(e);
                if off[0] != 0 || off[n] as usize != ent.len() {
                    return Err(bad("label offsets do not span the entries"));
                }
                let nb = self.offsets();
                for v in 0..n {
                    let (a, b) = (off[v] as usize, off[v + 1] as usize);
                    if b < a || b > ent.len() {
                        return Err(bad("label offsets decrease"));
                    }
                    let deg = nb[v + 1] - nb[v];
                    let l = &ent[a..b];
                    let mut prev = None;
                    for x in l {
                        if x.hub as usize >= n
                            || (x.slot != SELF_SLOT && x.slot as u32 >= deg)
                            || prev.is_some_and(|p| p >= x.hub)
                        {
                            return Err(bad("a label entry is out of range or out of order"));
                        }
                        prev = Some(x.hub);
                    }
                }
                if let Some(w) = &s.label_walk {
                    self.check_walk(order, off, ent, self.slice(w))?;
                }
            }
            _ => return Err(bad("label-info and the hop-label sections disagree")),
        }
        if s.label_walk.is_some() && !hops {
            return Err(bad("label-hop-walk without hop labels"));
        }
        let lm = info.metrics & 2 == 2;
        match (lm, &s.landmarks) {
            (false, None) => {}
            (true, Some(r)) => {
                let d: &[f32] = self.slice(r);
                if info.landmarks == 0 || d.len() != n * info.landmarks as usize {
                    return Err(bad("landmarks does not hold one row per neuron"));
                }
                if d.iter().any(|x| x.is_nan() || *x < 0.0) {
                    return Err(bad("a landmark distance is negative or NaN"));
                }
            }
            _ => return Err(bad("label-info and the landmarks section disagree")),
        }
        Ok(())
    }

    /// The walk of the hop labels: one `[next entry, parent]` per entry. A
    /// hub's own entry (and only it) is at distance 0 and walks to itself;
    /// every other entry's parent is the neighbour its slot names and `next`
    /// is that neighbour's entry for the same hub, one hop closer. So a walk
    /// from any entry reaches the hub in exactly its distance in steps, along
    /// edges of the graph, and the planner reads it without checks.
    fn check_walk(
        &self,
        order: &[u32],
        off: &[u32],
        ent: &[LabelEntry],
        walk: &[[u32; 2]],
    ) -> Result<(), OpenError> {
        let bad = |reason: &'static str| OpenError::Labels { reason };
        if walk.len() != ent.len() {
            return Err(bad("label-hop-walk does not hold one step per label entry"));
        }
        let nb = self.all_neighbors();
        let nbo = self.offsets();
        for v in 0..self.n {
            for i in off[v] as usize..off[v + 1] as usize {
                let (x, [j, u]) = (ent[i], walk[i]);
                let own = order[x.hub as usize] as usize == v;
                if own != (x.slot == SELF_SLOT) || own != (x.dist == 0) {
                    return Err(bad("a label entry at distance 0 is not its hub's own"));
                }
                if own {
                    if (j as usize, u as usize) != (i, v) {
                        return Err(bad("a hub's own label entry does not walk to itself"));
                    }
                    continue;
                }
                let parent = nb[nbo[v] as usize + x.slot as usize];
                // `parent` is a neuron (CSR checked), so `u` is one once equal.
                let in_label = |u: u32| {
                    (off[u as usize] as usize..off[u as usize + 1] as usize).contains(&(j as usize))
                };
                if u != parent
                    || !in_label(u)
                    || ent[j as usize].hub != x.hub
                    || ent[j as usize].dist + 1 != x.dist
                {
                    return Err(bad(
                        "a label-hop-walk step is not the entry's parent one hop closer",
                    ));
                }
            }
        }
        Ok(())
    }

    /// The workspace-to-roadmap map comes with the whole-arm sections, as
    /// three sections together: a grid of finite origin, a positive cell
    /// size and at most [`MAX_MAP_CELLS`] cells; offsets from 0 rising to the
    /// entry count; per cell, edge ids strictly ascending and in range; and
    /// every edge listed in every cell its stored boxes meet (the map is
    /// conservative: a request's obstacles may block no edge it leaves out).
    fn check_map(&self) -> Result<(), OpenError> {
        let s = &self.sec;
        let bad = |reason: &'static str| OpenError::Map { reason };
        let (Some(i), Some(o), Some(e)) = (&s.map_info, &s.map_offsets, &s.map_edges) else {
            if s.map_info.is_some() || s.map_offsets.is_some() || s.map_edges.is_some() {
                return Err(bad(
                    "only some of map-info, map-cell-offsets, map-cell-edges are present",
                ));
            }
            return Ok(());
        };
        let Some(boxes) = self.edge_arm_boxes() else {
            return Err(bad("the map needs the whole-arm sections (edge-arm-box)"));
        };
        let info: &MapInfo = &self.slice::<MapInfo>(i)[0];
        let off: &[u32] = self.slice(o);
        let ids: &[u32] = self.slice(e);
        if !(info.origin.iter().all(|v| v.is_finite())
            && info.cell_m.is_finite()
            && info.cell_m > 0.0)
        {
            return Err(bad(
                "map-info has a non-finite origin or a cell size that is not positive",
            ));
        }
        let cells = info.dims.iter().map(|&d| d as u64).product::<u64>();
        if info.dims.contains(&0) || cells > MAX_MAP_CELLS || cells + 1 != off.len() as u64 {
            return Err(bad(
                "map-cell-offsets does not hold one offset per cell of map-info's grid, plus one",
            ));
        }
        if off[0] != 0
            || off.windows(2).any(|w| w[0] > w[1])
            || *off.last().expect("cells ≥ 1") as usize != ids.len()
            || info.n_entries as usize != ids.len()
        {
            return Err(bad(
                "map-cell-offsets do not rise from 0 to the entry count",
            ));
        }
        let m = self.n_edges() as u32;
        for w in off.windows(2) {
            let list = &ids[w[0] as usize..w[1] as usize];
            if list.iter().any(|&x| x >= m) || list.windows(2).any(|p| p[0] >= p[1]) {
                return Err(bad(
                    "a map cell lists an edge id out of range or not strictly ascending",
                ));
            }
        }
        // Edges in ascending order against each cell's ascending list: one
        // cursor per cell, so every list is walked once (a search per box
        // and cell took seconds on the demo graph).
        let grid = Grid::of(info);
        let c = (boxes.len() / self.n_edges().max(1)).max(1);
        let mut cursor: Vec<u32> = off[..off.len() - 1].to_vec();
        let mut missing = false;
        for (k, b) in boxes.iter().enumerate() {
            let edge = (k / c) as u32;
            grid.cells_of(b, |cell| {
                let (end, at) = (off[cell + 1], &mut cursor[cell]);
                while *at < end && ids[*at as usize] < edge {
                    *at += 1;
                }
                missing |= *at == end || ids[*at as usize] != edge;
            });
            if missing {
                return Err(bad(
                    "an edge is missing from a map cell its swept boxes meet",
                ));
            }
        }
        Ok(())
    }

    /// The whole-arm sections come together: info, one box per edge and
    /// capsule (finite, min ≤ max), a 0/1 flag per edge.
    fn check_arm_sections(&self) -> Result<(), OpenError> {
        let s = &self.sec;
        let bad = |reason: &'static str| OpenError::ArmSections { reason };
        let (Some(a), Some(b), Some(f)) = (&s.arm_info, &s.edge_arm_box, &s.edge_arm_free) else {
            if s.arm_info.is_some() || s.edge_arm_box.is_some() || s.edge_arm_free.is_some() {
                return Err(bad(
                    "only some of arm-info, edge-arm-box, edge-arm-free are present",
                ));
            }
            return Ok(());
        };
        // One record: its size was checked with the section table.
        let info: &ArmInfo = &self.slice::<ArmInfo>(a)[0];
        let m = self.n_edges();
        let c = info.n_capsules as usize;
        if c == 0 || c > 64 || (b.len() / 24) != m * c {
            return Err(bad(
                "edge-arm-box does not hold one box per edge and capsule",
            ));
        }
        let flat: &[f32] = self.slice(b);
        if flat.iter().any(|v| !v.is_finite()) {
            return Err(bad("edge-arm-box has a NaN or infinite value"));
        }
        if flat
            .chunks_exact(6)
            .any(|x| x[0] > x[3] || x[1] > x[4] || x[2] > x[5])
        {
            return Err(bad("edge-arm-box has a box with min > max"));
        }
        let flags: &[u8] = &self.map[f.clone()];
        if flags.iter().any(|&x| x > 1) {
            return Err(bad("edge-arm-free has a value other than 0 or 1"));
        }
        if flags.iter().filter(|&&x| x == 0).count() != info.n_blocked as usize {
            return Err(bad("arm-info n_blocked does not count the zero flags"));
        }
        if !(info.margin_m.is_finite() && info.margin_m >= 0.0) {
            return Err(bad("arm-info margin is negative or not finite"));
        }
        Ok(())
    }
}
