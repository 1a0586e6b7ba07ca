//! The hub-label and landmark sections as read from a file: borrowed views
//! over the mapped arrays and the lookups that read only them (a label's
//! entries, the best common hub, the landmark bound). Building the labels and
//! searching with them (path unpacking, A*) is `crate::plan::labels`.

use super::format::LabelEntry;

/// Hop labels of every node: `entries[offsets[v]..offsets[v+1]]` sorted by hub rank.
#[derive(Debug, Clone, Copy)]
pub struct Labels<'a> {
    /// `n + 1` offsets.
    pub offsets: &'a [u32],
    /// All entries.
    pub entries: &'a [LabelEntry],
    /// Rank → node.
    pub order: &'a [u32],
    /// Per entry `[parent's entry for the same hub, parent]` (the
    /// `label-hop-walk` section, validated at open; empty: the file has none).
    pub walk: &'a [[u32; 2]],
}

/// Landmark distance rows for A* in the length metric: `dist[v * count + l]`
/// = length distance from landmark `l` to `v` (`f32::INFINITY`: unreachable).
#[derive(Debug, Clone, Copy)]
pub struct Landmarks<'a> {
    /// Landmarks per row.
    pub count: usize,
    /// `n × count`.
    pub dist: &'a [f32],
}

impl Landmarks<'_> {
    /// Lower bound of `d(v, t)`; `None` if the rows prove `t` unreachable from `v`.
    #[inline]
    pub fn bound(&self, v: u32, t: u32) -> Option<f32> {
        let (a, b) = (v as usize * self.count, t as usize * self.count);
        let mut h = 0.0f32;
        for l in 0..self.count {
            let (dv, dt) = (self.dist[a + l], self.dist[b + l]);
            if dv.is_finite() != dt.is_finite() {
                return None;
            }
            if dv.is_finite() {
                h = h.max((dt - dv).abs());
            }
        }
        Some(h)
    }
}

impl<'a> Labels<'a> {
    /// Label of `v`.
    #[inline]
    pub fn of(&self, v: u32) -> &'a [LabelEntry] {
        &self.entries[self.offsets[v as usize] as usize..self.offsets[v as usize + 1] as usize]
    }

    /// `(d(s, t), hub rank)` through the best common hub; `None` if not connected.
    #[inline]
    pub fn query(&self, s: u32, t: u32) -> Option<(u32, u32)> {
        self.meet(s, t)
            .map(|(es, et)| (es.dist as u32 + et.dist as u32, es.hub))
    }

    /// The entries of `s` and of `t` for their best common hub (the one of
    /// [`Self::query`]); `None` if not connected.
    #[inline]
    pub fn meet(&self, s: u32, t: u32) -> Option<(&'a LabelEntry, &'a LabelEntry)> {
        self.meet_at(s, t)
            .map(|(i, j)| (&self.entries[i], &self.entries[j]))
    }

    /// Like [`Self::meet`], as indices into `entries`.
    #[inline]
    pub fn meet_at(&self, s: u32, t: u32) -> Option<(usize, usize)> {
        let (a, b) = (self.of(s), self.of(t));
        let (mut i, mut j) = (0, 0);
        let mut best: Option<(u32, usize, usize)> = None;
        while i < a.len() && j < b.len() {
            let (ha, hb) = (a[i].hub, b[j].hub);
            if ha == hb {
                let d = a[i].dist as u32 + b[j].dist as u32;
                if best.is_none_or(|(bd, _, _)| d < bd) {
                    best = Some((d, i, j));
                }
                i += 1;
                j += 1;
            } else if ha < hb {
                i += 1;
            } else {
                j += 1;
            }
        }
        let (s0, t0) = (self.offsets[s as usize], self.offsets[t as usize]);
        best.map(|(_, i, j)| (s0 as usize + i, t0 as usize + j))
    }

    /// The entry of hub rank `hub` in `v`'s label. A scan from the front: the
    /// hub of a query is an important node, near the front of every label, and
    /// a scan reads the label's cache lines in order (a binary search was a
    /// quarter of a request on the demo graph, one dependent miss per probe).
    #[inline]
    pub fn entry(&self, v: u32, hub: u32) -> Option<&'a LabelEntry> {
        self.of(v)
            .iter()
            .find(|e| e.hub >= hub)
            .filter(|e| e.hub == hub)
    }
}
