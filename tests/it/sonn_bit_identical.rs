//! Regression check: every model, trained with fixed seeds on the checked-in
//! trajectories (`tests/data/study-8traj.csv`, 8 trajectories, 391 samples), ends in
//! the same state, bit for bit, as the code did before `src/sonn` was restructured.
//!
//! The digests below were recorded from the code before the restructuring. They are a
//! regression check, not a correctness oracle: they say "nothing changed", not "this is
//! right". A digest changes only where the algorithm deliberately changed; the commit
//! that changes one says why (and docs/ records it).
//!
//! A digest is FNV-1a over the f64 bits of the weights, the contexts and the
//! errors/counters, the edges with their ages, the global context and α, the step
//! counter and the deletions.

use std::path::Path;

use sonnplan::data::{read_csv, Dataset};
use sonnplan::sonn::checkpoint::AnyModel;
use sonnplan::sonn::growing::ContextGng;
use sonnplan::sonn::trainer::{train, TrainOptions};
use sonnplan::sonn::{Init, ModelKind};

struct Fnv(u64);

impl Fnv {
    fn new() -> Self {
        Fnv(0xcbf2_9ce4_8422_2325)
    }
    fn u64(&mut self, v: u64) {
        for b in v.to_le_bytes() {
            self.0 ^= b as u64;
            self.0 = self.0.wrapping_mul(0x0000_0100_0000_01b3);
        }
    }
    fn f64s(&mut self, v: &[f64]) {
        self.u64(v.len() as u64);
        for x in v {
            self.u64(x.to_bits());
        }
    }
    fn edges(&mut self, e: &[(u32, u32, u32)]) {
        self.u64(e.len() as u64);
        for &(a, b, age) in e {
            self.u64(((a as u64) << 32) | b as u64);
            self.u64(age as u64);
        }
    }
}

fn data() -> Dataset {
    read_csv(Path::new("tests/data/study-8traj.csv"), None).expect("checked-in data")
}

/// Everything of the state that training changes.
fn digest(m: &AnyModel) -> u64 {
    let mut h = Fnv::new();
    let g = m.model().graph();
    h.f64s(g.weights());
    h.u64(g.edges().len() as u64);
    for e in g.edges() {
        h.u64(((e[0] as u64) << 32) | e[1] as u64);
    }
    h.u64(m.model().steps());
    h.u64(m.model().deleted_neurons());
    match m {
        AnyModel::Gng(g) => {
            h.f64s(g.errors());
            h.edges(&g.edges_with_ages());
        }
        AnyModel::Mgng(x) => context_gng(&mut h, x.core()),
        AnyModel::GammaGng(x) => context_gng(&mut h, x.core()),
        AnyModel::Sgng(s) => {
            h.f64s(s.errors());
            h.edges(&s.topological());
            h.edges(&s.temporal());
        }
        AnyModel::Som(_) | AnyModel::Ng(_) => {}
        AnyModel::Mng(x) => {
            for i in 0..x.core.n() {
                h.f64s(x.core.vector(1, i));
            }
            h.f64s(&x.ctx.global);
            h.f64s(&[x.ctx.alpha]);
        }
        AnyModel::Msom(x) => {
            let s = &x.0;
            for i in 0..s.core.n() {
                h.f64s(&s.core.contexts(i));
            }
            h.f64s(&s.ctx.global);
            h.f64s(&[s.ctx.alpha]);
        }
        AnyModel::GammaSom(x) => {
            let s = &x.0;
            for i in 0..s.core.n() {
                h.f64s(&s.core.contexts(i));
            }
            h.f64s(&s.ctx.global);
            h.f64s(&[s.ctx.alpha]);
        }
    }
    h.0
}

fn context_gng(h: &mut Fnv, c: &ContextGng) {
    let n = c.neurons();
    for i in 0..n.len() {
        h.f64s(&n.contexts(i));
    }
    h.f64s(&n.e);
    h.edges(&c.edges().pairs_with_ages());
    h.f64s(&c.context().global);
    h.f64s(&[c.alpha()]);
}

/// Trains `kind` with the `[params]` given as TOML for `runs` runs, seed 7.
fn run(kind: ModelKind, params: &str, runs: u32) -> u64 {
    let d = data();
    let table: toml::Table = toml::from_str(params).expect("test params are TOML");
    let init = Init {
        data: &d,
        total_steps: runs as u64 * d.n_samples() as u64,
        seed: 7,
    };
    let mut m = AnyModel::build(kind, &table, &init).expect("test params are valid");
    train(m.model_mut(), &d, runs, &TrainOptions::default()).expect("training runs");
    digest(&m)
}

/// `(name, kind, [params], runs, digest recorded before the restructuring)`.
const CASES: &[(&str, ModelKind, &str, u32, u64)] = &[
    (
        "som",
        ModelKind::Som,
        "rows = 6\ncols = 7",
        2,
        0xf7bd9d6ea5e93237,
    ),
    ("ng", ModelKind::Ng, "n_neurons = 50", 2, 0xe66fe0baf96e4071),
    (
        "ng-chl",
        ModelKind::Ng,
        "n_neurons = 50\nchl = true",
        2,
        0x087f5bae96a8ac43,
    ),
    (
        "mng",
        ModelKind::Mng,
        "n_neurons = 50\nchl = true",
        2,
        0xebcc640d7330772c,
    ),
    (
        "msom",
        ModelKind::Msom,
        "rows = 6\ncols = 7",
        2,
        0x4e4038f0fc5a086c,
    ),
    (
        "msom-entropy",
        ModelKind::Msom,
        "rows = 6\ncols = 7\nentropy_alpha = { window = 60 }",
        3,
        0x83a2742828ee6c48,
    ),
    (
        "gamma-som",
        ModelKind::GammaSom,
        "rows = 6\ncols = 7",
        2,
        0xc92a52041a46b601,
    ),
    (
        "gng",
        ModelKind::Gng,
        "max_edge_age = 30",
        3,
        0x5f84f6f188d21601,
    ),
    (
        "gng-neupy",
        ModelKind::Gng,
        "variant = \"neupy-compat\"\nmax_edge_age = 30",
        3,
        0xb7e5584b9bde77d3,
    ),
    (
        "gng-blocked",
        ModelKind::Gng,
        "blocked = 2\nblock_second = true\nnorm = \"euclid\"\nmax_edge_age = 30",
        3,
        0x1d125e919812f3fd,
    ),
    (
        "mgng",
        ModelKind::Mgng,
        "max_edge_age = 30",
        3,
        0xa9f409bd0d30c6d8,
    ),
    (
        "mgng-blocked-plain",
        ModelKind::Mgng,
        "blocked = 1\nmerged_distance = \"plain\"\nsecond = \"weight\"\nmax_edge_age = 30",
        3,
        0x1aa2eff48ee6794b,
    ),
    (
        "mgng-entropy",
        ModelKind::Mgng,
        "max_edge_age = 30\nentropy_alpha = { window = 60 }",
        3,
        // Changed on purpose: MGNG's entropy-α controller now leaves α at 0 in its first
        // window, like MNG's and MSOM's (docs/models-som.md, "Entropy α"). Recorded
        // before the restructuring: 0x532190b10f6b4a63.
        0x7d2526b95aa26283,
    ),
    (
        "gamma-gng",
        ModelKind::GammaGng,
        "max_edge_age = 30",
        3,
        0xd8efb51dc811b65d,
    ),
    (
        "gamma-gng-win-counter",
        ModelKind::GammaGng,
        "insertion = \"win-counter\"\ncontext_init = \"random\"\nmax_edge_age = 30",
        3,
        0xcfa9049d851bd756,
    ),
    (
        "sgng",
        ModelKind::Sgng,
        "max_edge_age = 30",
        3,
        0x95af428e271bff7a,
    ),
];

#[test]
fn trained_states_equal_the_recorded_digests() {
    let mut wrong = Vec::new();
    for &(name, kind, params, runs, want) in CASES {
        let got = run(kind, params, runs);
        println!("(\"{name}\", {got:#018x}),");
        if got != want {
            wrong.push(format!("{name}: {got:#018x}, recorded {want:#018x}"));
        }
    }
    assert!(wrong.is_empty(), "digests differ:\n{}", wrong.join("\n"));
}
