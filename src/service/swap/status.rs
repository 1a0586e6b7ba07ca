//! The swap state as the fields `sonnplan status --json` adds: the wire
//! [`SwapState`] in units a reader wants (µs, a hex checksum, the refusal by
//! name), serialised by its `serde` derive.

use serde::Serialize;
use sonnplan_ipc::SwapState;

/// The swap state for JSON output.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SwapStatus {
    /// The served version.
    pub active_version: u64,
    /// The served file.
    pub active_path: String,
    /// Its payload CRC-32, 8 hex digits.
    pub active_checksum: String,
    /// The last refused graph (`null`: none).
    pub last_refusal: Option<LastRefusal>,
    /// Graphs swapped in.
    pub swaps: u64,
    /// Graphs refused.
    pub refusals: u64,
    /// Notices received.
    pub notices: u64,
    /// The version being loaded (0: none).
    pub loading_version: u64,
    /// The request loop's pause of the last swap (µs).
    pub last_swap_pause_us: f64,
    /// The longest such pause (µs).
    pub max_swap_pause_us: f64,
    /// Notice sent → swapped in, for the last swap (µs).
    pub last_publish_to_active_us: f64,
}

/// A refused graph in [`SwapStatus`].
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct LastRefusal {
    /// Its version.
    pub version: u64,
    /// The refusal code's name.
    pub code: String,
    /// What was wrong and what to do.
    pub reason: String,
}

impl From<&SwapState> for SwapStatus {
    fn from(s: &SwapState) -> Self {
        let us = |ns: u64| ns as f64 / 1e3;
        SwapStatus {
            active_version: s.active_version,
            active_path: s.active_path().into(),
            active_checksum: format!("{:08x}", s.active_checksum),
            last_refusal: (s.refusal_code != 0).then(|| LastRefusal {
                version: s.last_refusal_version,
                code: s.refusal().name().into(),
                reason: s.reason().into(),
            }),
            swaps: s.swaps,
            refusals: s.refusals,
            notices: s.notices,
            loading_version: s.loading_version,
            last_swap_pause_us: us(s.last_swap_pause_ns),
            max_swap_pause_us: us(s.max_swap_pause_ns),
            last_publish_to_active_us: us(s.last_publish_to_active_ns),
        }
    }
}
