//! The paper's numbers (Steffen et al., `../shared/brief/paper.tex`), as printed, so the
//! study can put ours beside them. Cited by table caption and row; nothing is derived.

use serde::Serialize;

use crate::sonn::ModelKind;

/// One row of one of the paper's result tables.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PaperRow {
    /// Which table (its caption's first words and its LaTeX label).
    pub table: &'static str,
    /// The row label as printed (test number or model type).
    pub row: &'static str,
    /// `#N`: neurons of the trained network.
    pub neurons: u32,
    /// `QE`.
    pub qe: f64,
    /// `# Con.`: connections before the reduction.
    pub edges: u32,
    /// `CM` before the reduction.
    pub cm: f64,
    /// `# Red.`: connections after the reduction (`None`: "--", SOMs were not reduced).
    pub edges_reduced: Option<u32>,
    /// `CM` after the reduction.
    pub cm_reduced: Option<f64>,
}

const GNG_TABLE: &str = "Parameter study for GNG (tab:parametest_GNG)";
const CMP_TABLE: &str = "SONN comparison (tab:sonn_comparison_gng)";

const fn gng(
    row: &'static str,
    neurons: u32,
    qe: f64,
    edges: u32,
    cm: f64,
    red: u32,
    cm_red: f64,
) -> PaperRow {
    PaperRow {
        table: GNG_TABLE,
        row,
        neurons,
        qe,
        edges,
        cm,
        edges_reduced: Some(red),
        cm_reduced: Some(cm_red),
    }
}

/// "Parameter study for GNG", rows 1.1, 1.4, 1.6, 9.1, 9.2, 9.3, 9.4.
pub const GNG_PARAMS: [PaperRow; 7] = [
    gng("1.1", 2540, 0.0852, 7475, 10.18, 6262, 12.80),
    gng("1.4", 2540, 0.0855, 7515, 9.60, 6343, 12.67),
    gng("1.6", 2540, 0.103, 13967, 7.40, 10194, 10.29),
    gng("9.1", 9965, 0.0571, 60990, 9.42, 55210, 10.75),
    gng("9.2", 10149, 0.053, 43902, 10.13, 39661, 11.55),
    gng("9.3", 9964, 0.0439, 25479, 14.40, 24649, 15.09),
    gng("9.4", 10149, 0.0436, 24303, 13.90, 23310, 15.39),
];

const fn cmp(
    row: &'static str,
    neurons: u32,
    qe: f64,
    edges: u32,
    cm: f64,
    red: Option<u32>,
    cm_red: Option<f64>,
) -> PaperRow {
    PaperRow {
        table: CMP_TABLE,
        row,
        neurons,
        qe,
        edges,
        cm,
        edges_reduced: red,
        cm_reduced: cm_red,
    }
}

/// "SONN comparison": the six models it lists (SOM, NG and MNG are not in it).
pub const SONN_COMPARISON: [(ModelKind, PaperRow); 6] = [
    (
        ModelKind::Gng,
        cmp("GNG", 10149, 0.0436, 24303, 13.9, Some(23310), Some(15.38)),
    ),
    (
        ModelKind::Mgng,
        cmp("MGNG", 10149, 0.0623, 54571, 7.25, Some(46608), Some(9.88)),
    ),
    (
        ModelKind::GammaGng,
        cmp(
            "γ-GNG",
            10149,
            0.0458,
            29006,
            12.34,
            Some(27902),
            Some(13.75),
        ),
    ),
    (
        ModelKind::Sgng,
        cmp("SGNG", 8968, 0.0501, 24589, 8.973, Some(22884), Some(12.29)),
    ),
    (
        ModelKind::Msom,
        cmp("MSOM", 10000, 0.1149, 19800, 61.006, None, None),
    ),
    (
        ModelKind::GammaSom,
        cmp("γ-SOM", 10000, 0.0575, 19800, 61.737, None, None),
    ),
];

/// The paper's row of the GNG parameter study for test `id` ("1.1", ..., "9.4").
pub fn gng_param_row(id: &str) -> Option<PaperRow> {
    GNG_PARAMS.iter().copied().find(|r| r.row == id)
}

/// The paper's row of the SONN comparison for `kind` (`None` for SOM, NG, MNG).
pub fn comparison_row(kind: ModelKind) -> Option<PaperRow> {
    SONN_COMPARISON
        .iter()
        .find(|(k, _)| *k == kind)
        .map(|(_, r)| *r)
}
