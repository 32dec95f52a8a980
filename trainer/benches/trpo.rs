//! TRPO update and rollout costs: `cargo bench -p gairl-trainer --bench trpo`.
//!
//! * One TRPO update (10 CG iterations plus the final `x^T F x`: 11 Fisher-vector products,
//!   the surrogate gradient and the line search) on a 4000-step CartPole batch with the
//!   paper's 4-100-100-2 policy, on 1 and 2 threads.
//! * Rollout throughput: collecting 4000-step CartPole batches with `rollout::collect` on 1
//!   and 2 threads (criterion reports steps per second).
//! * The fixed-order products behind the update at its sizes (one chunk of 256 samples, 100
//!   hidden units): `C += A B` and `C += A^T B` in f64 with f32 activations as `A`, and the
//!   f32 product of the batched forward pass.

use criterion::{BatchSize as CBatch, Criterion, Throughput, criterion_group, criterion_main};
use gairl_core::env::EnvId;
use gairl_core::policy::PolicyShape;
use gairl_trainer::data::rollout::{self, Actor, BatchSize, Path};
use gairl_trainer::grad::{init, linalg};
use gairl_trainer::par;
use gairl_trainer::rl::baseline::{discounted_returns, normalise};
use gairl_trainer::rl::trpo::{self, PolicyBatch, TrpoConfig};
use gairl_trainer::rng::{Purpose, Streams};
use std::hint::black_box;

const STEPS: usize = 4000;

fn setup() -> (PolicyShape, Vec<f32>, Streams) {
    let shape = PolicyShape::paper(4, 2);
    let streams = Streams::new(1);
    let params = init::init_policy(&shape, &mut streams.get(Purpose::Init, 0, 0));
    (shape, params, streams)
}

fn collect(shape: &PolicyShape, params: &[f32], streams: &Streams, iteration: u64) -> Vec<Path> {
    let actor = Actor::Policy {
        shape,
        params,
        greedy: false,
    };
    rollout::collect(
        EnvId::CartPoleV0,
        actor,
        streams,
        Purpose::Rollout,
        iteration,
        BatchSize::MinSteps(STEPS),
    )
}

/// A batch with normalised discounted returns as advantages (what the expert feeds TRPO,
/// minus the baseline).
fn policy_batch(paths: &[Path], obs_dim: usize) -> PolicyBatch {
    let mut batch = PolicyBatch::default();
    for p in paths {
        batch.obs.extend_from_slice(&p.obs[..p.len() * obs_dim]);
        batch.actions.extend_from_slice(&p.actions);
        batch
            .advantages
            .extend(discounted_returns(&p.rewards, 0.99, 0.0));
    }
    normalise(&mut batch.advantages);
    batch
}

fn bench_trpo(c: &mut Criterion) {
    let (shape, params, streams) = setup();
    let paths = collect(&shape, &params, &streams, 0);
    let batch = policy_batch(&paths, shape.obs_dim);
    let cfg = TrpoConfig::default();
    let mut group = c.benchmark_group("trpo");
    group.sample_size(20);
    for threads in [1, 2] {
        group.bench_function(
            format!("update 4000 CartPole steps, 4-100-100-2, {threads} thread(s)"),
            |b| {
                b.iter_batched_ref(
                    || params.clone(),
                    |p| par::with_threads(threads, || trpo::update(&shape, p, &batch, &cfg)),
                    CBatch::SmallInput,
                )
            },
        );
    }
    group.finish();

    let mut group = c.benchmark_group("rollout");
    group.sample_size(20);
    // Steps in one batch are fixed by the seed and iteration, so the throughput is exact.
    let steps: usize = paths.iter().map(Path::len).sum();
    group.throughput(Throughput::Elements(steps as u64));
    for threads in [1, 2] {
        group.bench_function(
            format!("collect 4000 CartPole steps, {threads} thread(s)"),
            |b| {
                b.iter(|| {
                    par::with_threads(threads, || {
                        black_box(collect(&shape, &params, &streams, 0).len())
                    })
                })
            },
        );
    }
    group.finish();
}

fn bench_linalg(c: &mut Criterion) {
    let (s, h) = (par::CHUNK, 100);
    let a32: Vec<f32> = (0..s * h).map(|i| libm::sinf(i as f32 * 0.37)).collect();
    let b64: Vec<f64> = (0..h * h).map(|i| libm::cos(i as f64 * 0.11)).collect();
    let e64: Vec<f64> = (0..s * h).map(|i| libm::sin(i as f64 * 0.23)).collect();
    let b32: Vec<f32> = b64.iter().map(|&v| v as f32).collect();
    let mut group = c.benchmark_group("linalg");
    group.throughput(Throughput::Elements((s * h * h) as u64));
    let mut c64 = vec![0.0f64; s * h];
    group.bench_function("f64 C += A B, 256x100 . 100x100 (A f32)", |b| {
        b.iter(|| linalg::gemm_nn(s, h, h, black_box(&a32), h, &b64, h, &mut c64, h))
    });
    let mut g64 = vec![0.0f64; h * h];
    group.bench_function("f64 C += A^T B, 100x256 . 256x100 (A f32)", |b| {
        b.iter(|| linalg::gemm_tn(h, h, s, black_box(&a32), h, &e64, h, &mut g64, h))
    });
    let mut c32 = vec![0.0f32; s * h];
    group.bench_function("f32 C += A B, 256x100 . 100x100", |b| {
        b.iter(|| linalg::gemm_nn(s, h, h, black_box(&a32), h, &b32, h, &mut c32, h))
    });
    group.finish();
}

criterion_group!(benches, bench_trpo, bench_linalg);
criterion_main!(benches);
