//! The paper's qualitative experiment (section "Qualitative Analysis"): 15 random training
//! trajectories, only the two shoulder joints and the elbow (q0, q1, q2), GNG trained on
//! the sparse data and on the data interpolated four times (16× the samples), and the six
//! compared models on the dense data; pictures like the paper's figures (neurons red,
//! edges grey, samples blue), numbers for hypotheses H1 and H2.

use std::path::Path;

use plotters::prelude::*;
use rand::seq::index::sample;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::report::display_name;
use super::StudyError;
use crate::data::Dataset;
use crate::graph::Graph;
use crate::metrics::{components, quantization_error, sequence_preservation};
use crate::plot::{chart3d, draw_err, register_fonts, Camera, PlotError, FONT};
use crate::sonn::checkpoint::AnyModel;
use crate::sonn::preset::Preset;
use crate::sonn::trainer::{interpolate, train, TrainOptions};
use crate::sonn::{Init, ModelKind};

/// Trajectories drawn.
pub const TRAJECTORIES: usize = 15;
/// Adaptation steps of every training (the paper's dense figure is named `steps70000`).
pub const STEPS: u64 = 70_000;
/// Side of the SOM maps here (100×100 needs 10,000 distinct samples; 15 dense
/// trajectories have fewer).
pub const SOM_SIDE: usize = 30;
/// Interpolation passes of the dense data (4 passes: 16× the samples, as the paper).
pub const DENSE_PASSES: u32 = 4;

/// One trained network of the experiment.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct QualRow {
    /// The model.
    pub model: ModelKind,
    /// `sparse` or `dense`.
    pub input: String,
    /// Runs over the training data (so that runs × samples ≈ [`STEPS`]).
    pub runs: u32,
    /// Neurons.
    pub neurons: usize,
    /// Edges.
    pub edges: usize,
    /// Connected components (graph splits).
    pub components: usize,
    /// QE on the sparse 3-joint samples.
    pub qe: f64,
    /// Consecutive sparse samples with the same nearest neuron.
    pub same: f64,
    /// ... with the same or an adjacent nearest neuron.
    pub adjacent: f64,
    /// ... more than 3 hops apart or disconnected.
    pub far: f64,
    #[serde(skip)]
    graph: Option<Graph>,
}

/// The experiment's results on one data set.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Qualitative {
    /// The data set the trajectories came from.
    pub data: String,
    /// Indices of the chosen trajectories.
    pub trajectories: Vec<usize>,
    /// Samples of the sparse and the dense 3-joint data.
    pub samples: [usize; 2],
    /// GNG sparse, GNG dense, then the six models on the dense data.
    pub rows: Vec<QualRow>,
    /// Picture of GNG sparse vs dense.
    pub h1_png: String,
    /// Picture of the six models.
    pub models_png: String,
}

/// Models of the paper's figure "SONN Comparison with 15 Trajectories", in its order.
pub const MODELS: [ModelKind; 6] = [
    ModelKind::Gng,
    ModelKind::Sgng,
    ModelKind::Mgng,
    ModelKind::GammaGng,
    ModelKind::Msom,
    ModelKind::GammaSom,
];

fn three_joints(data: &Dataset, picks: &[usize]) -> Dataset {
    let mut out = Dataset::new(3);
    for &t in picks {
        let flat: Vec<f64> = data
            .trajectory_points(t)
            .flat_map(|q| q[..3].to_vec())
            .collect();
        out.push_trajectory(&flat)
            .expect("a subset of valid trajectories is valid");
    }
    out
}

fn train_one(
    kind: ModelKind,
    input: &'static str,
    train_data: &Dataset,
    sparse: &Dataset,
    seed: u64,
) -> Result<QualRow, StudyError> {
    let preset = if kind == ModelKind::Gng {
        Preset::parse(
            include_str!("../../configs/presets/gng-9.4.toml"),
            "<built-in gng-9.4>",
        )
    } else {
        Preset::paper(kind)
    }
    .map_err(|source| StudyError::Preset {
        row: format!("qualitative/{kind}"),
        source,
    })?;
    let mut params = preset.params.clone();
    if matches!(kind, ModelKind::Msom | ModelKind::GammaSom) {
        // 15 trajectories have fewer distinct samples than a 100×100 map has neurons.
        params.insert("rows".into(), toml::Value::Integer(SOM_SIDE as i64));
        params.insert("cols".into(), toml::Value::Integer(SOM_SIDE as i64));
    }
    let runs = ((STEPS as f64 / train_data.n_samples() as f64).round() as u32).max(1);
    let init = Init {
        data: train_data,
        total_steps: runs as u64 * train_data.n_samples() as u64,
        seed,
    };
    let row = format!("qualitative/{kind}-{input}");
    let mut m = AnyModel::build(kind, &params, &init).map_err(|source| StudyError::Build {
        row: row.clone(),
        source,
    })?;
    train(
        m.model_mut(),
        train_data,
        runs,
        &TrainOptions {
            stop_at: None,
            progress: false,
        },
    )
    .map_err(|source| StudyError::Train { row, source })?;
    let g = m.model().graph();
    let seq = sequence_preservation(&g, sparse);
    Ok(QualRow {
        model: kind,
        input: input.to_string(),
        runs,
        neurons: g.n_neurons(),
        edges: g.n_edges(),
        components: components(&g.csr()).1,
        qe: quantization_error(&g, sparse),
        same: seq.same,
        adjacent: seq.adjacent,
        far: seq.far,
        graph: Some(g),
    })
}

/// Runs the experiment on `data` (named `name`), writes two pictures into `dir`.
pub fn run(
    name: &str,
    data: &Dataset,
    seed: u64,
    jobs: usize,
    dir: &Path,
) -> Result<Qualitative, StudyError> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut picks: Vec<usize> = sample(
        &mut rng,
        data.n_trajectories(),
        TRAJECTORIES.min(data.n_trajectories()),
    )
    .into_vec();
    picks.sort_unstable();
    let sparse = three_joints(data, &picks);
    let dense = interpolate(&sparse, DENSE_PASSES);
    let mut work: Vec<(ModelKind, &'static str)> = vec![(ModelKind::Gng, "sparse")];
    work.extend(MODELS.iter().map(|&k| (k, "dense")));
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(jobs.max(1))
        .build();
    let go = || {
        work.par_iter()
            .map(|&(k, input)| {
                let d = if input == "sparse" { &sparse } else { &dense };
                train_one(k, input, d, &sparse, 1)
            })
            .collect::<Result<Vec<_>, _>>()
    };
    let rows = match pool {
        Ok(p) => p.install(go)?,
        Err(_) => go()?,
    };
    let h1_png = format!("qualitative-{name}-gng.png");
    let models_png = format!("qualitative-{name}-models.png");
    let gng_dense = rows
        .iter()
        .position(|r| r.model == ModelKind::Gng && r.input == "dense")
        .expect("GNG dense is trained");
    draw(
        &dir.join(&h1_png),
        &[(&rows[0], &sparse), (&rows[gng_dense], &dense)],
        (1600, 800),
        (1, 2),
    )?;
    let panels: Vec<(&QualRow, &Dataset)> = rows[1..].iter().map(|r| (r, &dense)).collect();
    draw(&dir.join(&models_png), &panels, (1800, 1200), (2, 3))?;
    Ok(Qualitative {
        data: name.to_string(),
        trajectories: picks,
        samples: [sparse.n_samples(), dense.n_samples()],
        rows,
        h1_png,
        models_png,
    })
}

fn draw(
    path: &Path,
    panels: &[(&QualRow, &Dataset)],
    size: (u32, u32),
    grid: (usize, usize),
) -> Result<(), PlotError> {
    let name = path.display().to_string();
    let err = draw_err(&name);
    register_fonts();
    let root = BitMapBackend::new(path, size).into_drawing_area();
    root.fill(&WHITE).map_err(&err)?;
    let areas = root.split_evenly(grid);
    // One box for all panels, so they can be compared.
    let mut b = [(f64::INFINITY, f64::NEG_INFINITY); 3];
    for (r, d) in panels {
        let g = r.graph.as_ref().expect("graph kept for drawing");
        for q in d.flat().chunks_exact(3).chain(g.weights().chunks_exact(3)) {
            for k in 0..3 {
                b[k].0 = b[k].0.min(q[k]);
                b[k].1 = b[k].1.max(q[k]);
            }
        }
    }
    for r in &mut b {
        let pad = ((r.1 - r.0) * 0.03).max(1e-3);
        *r = (r.0 - pad, r.1 + pad);
    }
    for ((r, d), area) in panels.iter().zip(areas.iter()) {
        let g = r.graph.as_ref().expect("graph kept for drawing");
        let title = format!(
            "{} ({}): {} neurons, {} edges, {} comp.",
            display_name(r.model),
            r.input,
            r.neurons,
            r.edges,
            r.components
        );
        let camera = Camera {
            pitch: 0.35,
            yaw: 0.7,
            scale: 0.8,
        };
        let mut chart = chart3d(area, title, 20, 8, [b[0], b[2], b[1]], camera).map_err(&err)?;
        chart
            .configure_axes()
            .label_style((FONT, 11))
            .max_light_lines(3)
            .draw()
            .map_err(&err)?;
        // plotters' 3-D axes are (x, y = up, z = depth): q1 goes up.
        let at = |q: &[f64]| (q[0], q[2], q[1]);
        chart
            .draw_series(
                d.flat()
                    .chunks_exact(3)
                    .map(|q| Circle::new(at(q), 1, BLUE.mix(0.35).filled())),
            )
            .map_err(&err)?;
        let grey = RGBColor(60, 60, 60).mix(0.45);
        chart
            .draw_series(g.edges().iter().map(|&[u, v]| {
                PathElement::new(
                    vec![at(g.weight(u as usize)), at(g.weight(v as usize))],
                    grey,
                )
            }))
            .map_err(&err)?;
        chart
            .draw_series(
                g.weights()
                    .chunks_exact(3)
                    .map(|q| Circle::new(at(q), 2, RED.filled())),
            )
            .map_err(&err)?;
    }
    root.present().map_err(&err)?;
    Ok(())
}
