//! Forward-pass and environment-step costs: `cargo bench -p gairl-core --bench forward`.

use criterion::{Criterion, criterion_group, criterion_main};
use gairl_core::discriminator::DiscShape;
use gairl_core::math;
use gairl_core::params::LeBytes;
use gairl_core::policy::PolicyShape;
use gairl_core::reward::{Combine, RewardForm, RewardShape};
use std::hint::black_box;

fn weights(n: usize) -> Vec<f32> {
    (0..n).map(|i| libm::sinf(i as f32 * 0.731) * 0.1).collect()
}

fn bench_forward(c: &mut Criterion) {
    let policy = PolicyShape::paper(4, 2);
    let p = weights(policy.param_count());
    let mut scratch = vec![0.0; policy.scratch_len()];
    let obs = [0.01f32, -0.2, 0.03, 0.4];
    c.bench_function("policy forward 4-100-100-2 (f32 slice)", |b| {
        b.iter(|| {
            let probs = policy
                .forward(&p[..], black_box(&obs), &mut scratch)
                .unwrap();
            black_box(probs[0])
        })
    });
    let bytes: Vec<u8> = p.iter().flat_map(|v| v.to_le_bytes()).collect();
    let le = LeBytes::new(&bytes).unwrap();
    c.bench_function(
        "policy forward 4-100-100-2 (LE bytes, as from flash)",
        |b| {
            b.iter(|| {
                let probs = policy.forward(&le, black_box(&obs), &mut scratch).unwrap();
                black_box(probs[0])
            })
        },
    );

    let disc = DiscShape::paper(4, 4);
    let dp = weights(disc.param_count());
    let mut ds = vec![0.0; disc.scratch_len()];
    let window: Vec<f32> = (0..16).map(|i| i as f32 * 0.01).collect();
    c.bench_function("discriminator forward n=4 obs=4", |b| {
        b.iter(|| black_box(disc.forward(&dp[..], black_box(&window), &mut ds).unwrap()[0]))
    });

    let options = RewardShape {
        disc,
        options: 4,
        combine: Combine::Mixture,
        form: RewardForm::D,
    };
    let op = weights(options.param_count());
    let mut os = vec![0.0; options.scratch_len()];
    c.bench_function("reward options forward n=4, 4 options + gate", |b| {
        b.iter(|| {
            black_box(
                options
                    .forward(&op[..], black_box(&window), &mut os)
                    .unwrap(),
            )
        })
    });

    let xs: Vec<f32> = (0..200).map(|i| (i as f32 - 100.0) * 0.03).collect();
    let mut ys = vec![0.0f32; 200];
    c.bench_function("200 x gairl tanh", |b| {
        b.iter(|| {
            for (y, x) in ys.iter_mut().zip(black_box(&xs)) {
                *y = math::tanh(*x);
            }
            black_box(ys[7])
        })
    });
    c.bench_function("200 x libm::tanhf", |b| {
        b.iter(|| {
            for (y, x) in ys.iter_mut().zip(black_box(&xs)) {
                *y = libm::tanhf(*x);
            }
            black_box(ys[7])
        })
    });
}

criterion_group!(benches, bench_forward);
criterion_main!(benches);
