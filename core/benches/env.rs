//! Environment step cost: `cargo bench -p gairl-core --bench env`.

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use gairl_core::env::{Acrobot, Action, Env, EnvId, Environment, Trig};
use std::hint::black_box;

fn bench_env(c: &mut Criterion) {
    let mut g = c.benchmark_group("env step");
    const STEPS: u64 = 10_000;
    g.throughput(Throughput::Elements(STEPS));
    for id in [EnvId::CartPoleV1, EnvId::MountainCarV0] {
        g.bench_function(id.name(), |b| {
            let mut env = Env::new(id);
            let mut obs = [0.0f32; 4];
            let obs = &mut obs[..id.obs_dim()];
            let mut seed = 0u64;
            b.iter(|| {
                let mut done = true;
                for t in 0..STEPS {
                    if done {
                        seed += 1;
                        env.reset_seeded(seed);
                    }
                    // A cheap balancing rule keeps CartPole episodes long.
                    let s = env.state();
                    let action = match id {
                        EnvId::MountainCarV0 => ((t / 30) % 3) as usize,
                        _ => usize::from(s[2] + 0.5 * s[3] > 0.0),
                    };
                    done = env
                        .step(Action::Discrete(black_box(action)), obs)
                        .map(|r| r.done())
                        .unwrap_or(true);
                }
                black_box(obs[0])
            })
        });
    }
    // Acrobot-v1 (not an EnvId) through the same trait: four RK4 stages per step.
    g.bench_function("acrobot-v1", |b| {
        let mut env = Acrobot::v1(Trig::LIBM);
        let mut obs = [0.0f32; 6];
        let mut seed = 0u64;
        b.iter(|| {
            let mut done = true;
            for _ in 0..STEPS {
                if done {
                    seed += 1;
                    env.reset_seeded(seed);
                }
                // Torque along the second joint's velocity reaches the goal.
                let action = if env.state()[3] > 0.0 { 2 } else { 0 };
                done = env
                    .step(Action::Discrete(black_box(action)), &mut obs)
                    .map(|r| r.done())
                    .unwrap_or(true);
            }
            black_box(obs[0])
        })
    });
    g.finish();
}

criterion_group!(benches, bench_env);
criterion_main!(benches);
