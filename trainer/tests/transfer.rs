//! Issue 18: environment variants, `train-on-reward` through the library, and
//! `gairl experiment transfer --quick`.

use gairl_core::env::EnvId;
use gairl_runtime::ModelEnvSpec;
use gairl_trainer::api::{self, EnvSource, RewardTrainConfig, TrainConfig};
use gairl_trainer::experiment::{self, Name, Options, Scale, transfer};
use gairl_trainer::formats::model;
use gairl_trainer::variants;
use std::path::PathBuf;

fn tmp(name: &str) -> PathBuf {
    let p = std::env::temp_dir().join(format!("gairl-transfer-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&p);
    p
}

/// A tiny expert, its demonstrations and a GAIRL model on CartPole-v0.
fn tiny_gairl(dir: &std::path::Path) -> PathBuf {
    let env = EnvSource::from(EnvId::CartPoleV0);
    let expert = api::ExpertConfig {
        iterations: 2,
        batch_steps: 300,
        eval_episodes: 2,
        ..api::ExpertConfig::default()
    };
    api::train_expert(&dir.join("expert"), env, &expert).unwrap();
    let demos = api::record_demos(&dir.join("expert/policy.gairl"), env, 4, 0).unwrap();
    let c = TrainConfig {
        iterations: 2,
        batch_steps: 300,
        n_demos: 4,
        eval_episodes: 2,
        ..TrainConfig::default()
    };
    api::train_adversarial(&dir.join("gairl"), env, &c, &demos).unwrap();
    dir.join("gairl/model.gairl")
}

#[test]
fn train_on_reward_trains_in_a_variant_and_records_it() {
    let dir = tmp("api");
    let reward = tiny_gairl(&dir);
    let long_pole = variants::source(EnvId::CartPoleV0, "long-pole").unwrap();
    let c = RewardTrainConfig {
        iterations: 2,
        batch_steps: 300,
        eval_episodes: 3,
        ..RewardTrainConfig::default()
    };
    let s = api::train_on_reward(&dir.join("tor"), long_pole, &c, &reward).unwrap();
    assert_eq!(s.env, "cartpole-v0.long-pole");
    assert_eq!(s.reward_learned_on, "cartpole-v0");
    assert_eq!((s.iterations, s.eval.returns.len()), (2, 3));
    let spec = model::load(&dir.join("tor/model.gairl")).unwrap();
    assert_eq!(
        spec.env,
        ModelEnvSpec::User {
            name: "cartpole-v0.long-pole".into(),
            obs_dim: 4,
            n_actions: 2
        }
    );
    assert!(spec.reward.is_some());
    // The same run again gives the same bits (the frozen reward, the seeded streams).
    let again = api::train_on_reward(&dir.join("tor2"), long_pole, &c, &reward).unwrap();
    assert_eq!(again.eval.returns, s.eval.returns);
    // The trained policy acts in its variant; elsewhere only when asked for by name.
    let cartpole = EnvSource::from(EnvId::CartPoleV0);
    let tor = dir.join("tor/model.gairl");
    let e = api::evaluate(&tor, cartpole, 1, 0, false).unwrap_err();
    assert!(
        e.to_string()
            .contains("the model is for cartpole-v0.long-pole"),
        "{e}"
    );
    assert!(api::evaluate_transfer(&tor, cartpole, 2, 0, false).is_ok());
    let weak = variants::source(EnvId::MountainCarV0, "weak-engine").unwrap();
    let e = api::evaluate_transfer(&tor, weak, 1, 0, false).unwrap_err();
    assert!(
        e.to_string().contains("not mountaincar-v0.weak-engine"),
        "{e}"
    );
    // No reward in the file, or one of another task: one clear error, nothing written.
    let policy_only = dir.join("expert/policy.gairl");
    let e = api::train_on_reward(&dir.join("bad"), long_pole, &c, &policy_only).unwrap_err();
    assert!(e.to_string().contains("holds no reward"), "{e}");
    let e = api::train_on_reward(&dir.join("bad"), weak, &c, &reward).unwrap_err();
    assert!(e.to_string().contains("learned on cartpole-v0"), "{e}");
    assert!(!dir.join("bad").exists());
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn an_acrobot_expert_trains_in_its_heavy_link_variant_and_transfers_back() {
    let dir = tmp("acrobot");
    let heavy = variants::source(EnvId::AcrobotV1, "heavy-link2").unwrap();
    let expert = api::ExpertConfig {
        env: EnvId::AcrobotV1.into(),
        iterations: 2,
        batch_steps: 600,
        eval_episodes: 2,
        ..api::ExpertConfig::default()
    };
    api::train_expert(&dir.join("heavy"), heavy, &expert).unwrap();
    let policy = dir.join("heavy/policy.gairl");
    let spec = model::load(&policy).unwrap();
    assert_eq!(
        spec.env,
        ModelEnvSpec::User {
            name: "acrobot-v1.heavy-link2".into(),
            obs_dim: 6,
            n_actions: 3
        }
    );
    // Back on Acrobot-v1 itself only as the transfer test, and never on another task.
    let acrobot = EnvSource::from(EnvId::AcrobotV1);
    assert!(api::evaluate(&policy, acrobot, 1, 0, false).is_err());
    let back = api::evaluate_transfer(&policy, acrobot, 2, 0, false).unwrap();
    assert_eq!(back.returns.len(), 2);
    assert!(api::evaluate(&policy, heavy, 1, 0, false).is_ok());
    let cartpole = EnvSource::from(EnvId::CartPoleV0);
    assert!(api::evaluate_transfer(&policy, cartpole, 1, 0, false).is_err());
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn quick_transfer_experiment_writes_its_table_and_skips_when_done() {
    let out = tmp("exp");
    let opts = Options {
        out: out.clone(),
        scale: Scale::quick(2, 1),
        jobs: 0,
        plan_only: false,
        command: "test".into(),
        unit: experiment::Unit::Queue,
    };
    let r = experiment::run(Name::Transfer, &opts).unwrap();
    let variants = transfer::task_variants();
    // Both of Table 1's tasks, each with at least one variant.
    assert_eq!(transfer::TASKS, [EnvId::CartPoleV0, EnvId::MountainCarV0]);
    for task in transfer::TASKS {
        assert!(variants.iter().any(|(t, _)| *t == task), "{task:?}");
    }
    // 4 source runs per task and seed, then 5 trained runs per variant and seed.
    assert_eq!(r[0].total, 2 * 4 * 2);
    assert_eq!(r[0].ran, 2 * 4 * 2 + variants.len() * 2 * 5);
    let dir = out.join("transfer");
    let md = std::fs::read_to_string(dir.join("transfer.md")).unwrap();
    assert!(!md.contains("NaN"), "{md}");
    // One section per task, in order: its original-task row, then each of its variants.
    let mut at = 0;
    for task in transfer::TASKS {
        let t = task.name();
        let mut headings = vec![format!("## {t}\n"), format!("### {t} (original task)\n")];
        headings.extend(
            variants
                .iter()
                .filter(|(vt, _)| *vt == task)
                .map(|(_, v)| format!("### {t}.{v}\n")),
        );
        for h in headings {
            let k = md[at..].find(&h).unwrap_or_else(|| panic!("{h}: {md}"));
            at += k + h.len();
        }
    }
    for method in [
        "(a) TRPO, true reward, the policies' budget",
        "(a') TRPO, true reward, the expert recipe",
        "(b) GAIRL reward",
        "(b) OptionGan reward",
        "(c) MixGan policy",
        "(d) BC policy",
    ] {
        assert!(md.contains(method), "{method}: {md}");
    }
    let csv = std::fs::read_to_string(dir.join("transfer.csv")).unwrap();
    // Each original task: 4 methods; each variant: 2 + 3 + 3 + 1; 2 seeds each.
    assert_eq!(csv.lines().count(), 1 + (2 * 4 + variants.len() * 9) * 2);
    assert!(!csv.contains("NaN"));
    // Every row has the header's 6 fields (labels with commas are quoted).
    for line in csv.lines() {
        let unquoted: String = line.split('"').step_by(2).collect();
        assert_eq!(unquoted.matches(',').count(), 5, "{line}");
    }
    for (task, v) in &variants {
        let rows = format!("\n{}.{v},", task.name());
        assert_eq!(csv.matches(&rows).count(), 9 * 2, "{rows}: {csv}");
        let recipe = format!(
            "\n{}.{v},\"(a') TRPO, true reward, the expert recipe\",",
            task.name()
        );
        assert_eq!(csv.matches(&recipe).count(), 2, "{recipe}: {csv}");
    }
    let svg = std::fs::read_to_string(dir.join("transfer-curves.svg")).unwrap();
    assert!(svg.starts_with("<svg"));
    for (task, v) in &variants {
        assert!(svg.contains(&format!("{}.{v}", task.name())), "{v}");
    }
    // The trained policies are for their variant: (b)'s model, (a)'s and (a')'s policy
    // files.
    for file in [
        "cartpole-v0.heavy-cart/mixgan-reward-s1/model.gairl",
        "mountaincar-v0.weak-engine/gairl-reward-s2/model.gairl",
        "mountaincar-v0.weak-engine/trpo-s1/policy.gairl",
        "mountaincar-v0.weak-engine/expert-recipe-s2/policy.gairl",
        "cartpole-v0.long-pole/expert-recipe-s1/policy.gairl",
    ] {
        let spec = model::load(&dir.join(file)).unwrap();
        let env = file.split('/').next().unwrap();
        assert_eq!(spec.env.as_model_env().name(), env, "{file}");
    }
    // The MountainCar (a) and (b) runs keep the MountainCar source runs' budget.
    let c = std::fs::read_to_string(dir.join("mountaincar-v0.weak-engine/trpo-s1/config.toml"))
        .unwrap();
    let mc = &opts.scale.mountaincar;
    assert!(
        c.contains(&format!("batch_steps = {}", mc.batch_steps)),
        "{c}"
    );
    assert!(
        c.contains(&format!("iterations = {}", mc.iterations)),
        "{c}"
    );
    // The MountainCar ceiling trains with the expert recipe's energy shaping, CartPole's
    // with none (its config as before).
    assert!(c.contains("[shaping]") && c.contains("energy"), "{c}");
    let cp =
        std::fs::read_to_string(dir.join("cartpole-v0.long-pole/trpo-s1/config.toml")).unwrap();
    assert!(!cp.contains("shaping"), "{cp}");
    // (a') is each task's expert recipe at this scale (as the experts are scaled), with the
    // run's seed, the source runs' evaluation episodes and the recipe's shaping made explicit.
    for (task, v) in &variants {
        let run = format!("{}.{v}/expert-recipe-s2", task.name());
        let c = std::fs::read_to_string(dir.join(&run).join("config.toml")).unwrap();
        let recipe = &opts.scale.task(*task).expert;
        let t = opts.scale.task(*task);
        for line in [
            "seed = 2".to_string(),
            format!("iterations = {}", recipe.iterations),
            format!("batch_steps = {}", recipe.batch_steps),
            format!("eval_episodes = {}", t.eval_episodes),
            format!("entropy_coef = {:?}", recipe.policy.trpo.entropy_coef),
            "keep = \"best-batch\"".to_string(),
        ] {
            assert!(c.contains(&format!("\n{line}\n")), "{run}: {line}: {c}");
        }
        let shaped = *task == EnvId::MountainCarV0;
        assert_eq!(
            c.contains("[shaping]") && c.contains("energy"),
            shaped,
            "{c}"
        );
    }
    // The report states each run kind's budget in environment steps.
    let a = mc.iterations * mc.batch_steps as u64;
    let e = &mc.expert;
    let a2 = e.iterations * e.batch_steps as u64;
    for budget in [
        format!(
            "(a) and (b) {} iterations of {} steps = {a} steps",
            mc.iterations, mc.batch_steps
        ),
        format!(
            "(a') {} iterations of {} steps = {a2} steps",
            e.iterations, e.batch_steps
        ),
    ] {
        assert!(md.contains(&budget), "{budget}: {md}");
    }
    // Invoked again: nothing trains, the same table.
    let again = experiment::run(Name::Transfer, &opts).unwrap();
    assert_eq!(again[0].ran, 0);
    assert_eq!(
        std::fs::read_to_string(dir.join("transfer.md")).unwrap(),
        md
    );
    std::fs::remove_dir_all(&out).unwrap();
}

/// The plan is Table 1's runs of both tasks, then every variant's (a), (a') and (b) runs;
/// `--plan` lists both (default scale: 5 seeds).
#[test]
fn the_transfer_plan_lists_both_tasks_source_and_variant_runs() {
    let scale = Scale::default_scale(5, 1);
    let names = |n: Name| -> Vec<String> {
        experiment::plan::jobs(n, &scale)
            .into_iter()
            .map(|j| j.name)
            .collect()
    };
    let sources = names(Name::Transfer);
    assert_eq!(sources, names(Name::Table1));
    for task in ["cartpole", "mountaincar"] {
        assert_eq!(
            sources.iter().filter(|n| n.starts_with(task)).count(),
            4 * 5
        );
    }
    let all = transfer::Sources::of(Name::Transfer).unwrap();
    let runs = transfer::variant_runs(&scale, &all).unwrap();
    assert_eq!(runs.len(), transfer::task_variants().len() * 5 * 5);
    for (task, v) in transfer::task_variants() {
        for seed in 1..=5 {
            let run = format!("{}.{v}/expert-recipe-s{seed}", task.name());
            assert!(runs.contains(&(run.clone(), seed)), "{run}");
        }
    }
    let out = tmp("plan");
    let listed = std::process::Command::new(env!("CARGO_BIN_EXE_gairl"))
        .args(["experiment", "transfer", "--plan", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(listed.status.success(), "{listed:?}");
    let text = String::from_utf8(listed.stdout).unwrap();
    assert!(
        text.contains("experts for cartpole-v0-s1, mountaincar-v0-s1"),
        "{text}"
    );
    assert!(
        text.contains(&format!("then {} runs in the variants:", runs.len())),
        "{text}"
    );
    for run in sources.iter().chain(runs.iter().map(|(r, _)| r)) {
        assert!(text.contains(&format!("  {run} ")), "{run}: {text}");
    }
    for run in [
        "mountaincar-gairl-s5",
        "mountaincar-v0.weak-engine/trpo-s1",
        "mountaincar-v0.weak-engine/expert-recipe-s3",
        "cartpole-v0.heavy-cart/expert-recipe-s5",
        "mountaincar-v0.weak-engine/optiongan-reward-s5",
    ] {
        assert!(text.contains(&format!("  {run} ")), "{run}: {text}");
    }
    // BC has no run in a variant (its policy runs unchanged).
    assert!(!text.contains("/bc-"), "{text}");
    let _ = std::fs::remove_dir_all(&out);
}
