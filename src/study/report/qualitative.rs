//! The qualitative section: the 15-trajectory, 3-joint networks.

use std::fmt::Write;

use super::{display_name, num, pct};
use crate::study::StudyReport;

pub(super) fn qualitative(s: &mut String, rep: &StudyReport) {
    if rep.qualitative.is_empty() {
        return;
    }
    let _ = writeln!(s, "## Qualitative experiment: 15 trajectories, 3 joints\n");
    let _ = writeln!(s, "As the paper's section \"Qualitative Analysis\": 15 random training trajectories, only q0, q1, q2 (the shoulder joints and the elbow). GNG (test 9.4 constants) trained on the sparse samples and on the samples interpolated 4 times (16×), 70,000 steps each (the paper's figure is named `steps70000`); then the six compared models on the dense data (their paper presets, 70,000 steps; MSOM and γ-SOM on 30×30 maps, since 15 trajectories have fewer distinct samples than 100×100 neurons). Neurons red, edges grey, samples blue. QE, same BMU, adjacent and far are measured on the sparse samples (H1, H2). **One seed**: one draw of the 15 trajectories (the query seed) and one training seed per network, on the first data set of each style; these tables carry no interval, and the verdicts above do not use them.\n");
    for q in &rep.qualitative {
        let _ = writeln!(
            s,
            "### Data `{}` (trajectories {:?}; {} sparse, {} dense samples)\n",
            q.data, q.trajectories, q.samples[0], q.samples[1]
        );
        let _ = writeln!(
            s,
            "| model | input | runs | #N | edges | comp. | QE | same BMU | adjacent | far |"
        );
        let _ = writeln!(s, "|---|---|---|---|---|---|---|---|---|---|");
        for r in &q.rows {
            let _ = writeln!(
                s,
                "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |",
                display_name(r.model),
                r.input,
                r.runs,
                r.neurons,
                r.edges,
                r.components,
                num(Some(r.qe), 4),
                pct(r.same),
                pct(r.adjacent),
                pct(r.far)
            );
        }
        let _ = writeln!(
            s,
            "\n![GNG sparse vs dense, data {}]({})\n\n![The six models, dense data {}]({})\n",
            q.data, q.h1_png, q.data, q.models_png
        );
    }
}
