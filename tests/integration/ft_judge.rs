//! Imagined transitions are judged by the task kernel's own code (`ft::judge::Judge`): for
//! transitions the simulator made, the imagination env's reward, termination and observation
//! rows of the reached state equal the env's own, from the world-model rows alone (on the host
//! path and on burn's flex and wgpu tensors); the lag option scores the link terms at the start
//! state and nothing else; and a task whose reward needs the simulator's torques is refused.

use burn::tensor::{Device, Tensor, TensorData};
use lift::envs::{TaskConfig, VecEnv};
use lift::ft::judge::{Judge, JudgedRows, LINK_TERMS, STEP_OUTPUT_TERMS};

use crate::support::Rng;

const N: usize = 48;

/// Transitions the simulator made: (start wm rows, actions, reached wm rows, the env's own
/// reached actor / privileged rows, rewards, terminations), `steps` control steps of random
/// actions from `seed`'s reset.
struct Made {
    state: Vec<f32>,
    action: Vec<f32>,
    next: Vec<f32>,
    want: JudgedRows,
}

fn made(ctx: &lift::gpu::GpuContext, config: &TaskConfig, steps: usize, seed: u32) -> Vec<Made> {
    let mut env = VecEnv::new(ctx, config.clone(), N).unwrap();
    env.reset(ctx, seed).unwrap();
    let nu = env.nu();
    let mut rng = Rng::new(seed as u64);
    let mut out = Vec::new();
    for _ in 0..steps {
        let before = env.read(ctx).unwrap();
        // Actions wide enough to make some envs fall (strict termination) within the steps.
        let action: Vec<f32> = (0..N * nu).map(|_| rng.uniform(-1.2, 1.2) as f32).collect();
        env.write_actions(ctx, &action).unwrap();
        env.step(ctx, 1);
        let after = env.read(ctx).unwrap();
        let cat = |f: &dyn Fn(&lift::envs::EnvStep) -> Vec<f32>, rows: &[lift::envs::EnvStep]| {
            rows.iter().flat_map(f).collect::<Vec<f32>>()
        };
        out.push(Made {
            state: cat(&|e| e.wm_state.clone(), &before),
            action,
            next: cat(&|e| e.next_wm_state.clone(), &after),
            want: JudgedRows {
                obs: cat(&|e| e.next_obs.clone(), &after),
                privileged: cat(&|e| e.next_privileged.clone(), &after),
                wm: cat(&|e| e.next_wm_state.clone(), &after),
                reward: after.iter().map(|e| e.reward).collect(),
                terminated: after.iter().map(|e| e.terminated as u8 as f32).collect(),
                terms: cat(&|e| e.terms.clone(), &after),
            },
        });
    }
    out
}

fn max_abs(a: &[f32], b: &[f32]) -> f32 {
    assert_eq!(a.len(), b.len());
    a.iter().zip(b).map(|(x, y)| (x - y).abs()).fold(0.0, f32::max)
}

fn judge_for(ctx: &lift::gpu::GpuContext, config: &TaskConfig) -> Judge {
    let step = crate::support::row_step(config);
    Judge::new(ctx, config.clone(), VecEnv::default_sim(config), &step, N).unwrap()
}

fn check(got: &JudgedRows, want: &JudgedRows, what: &str) {
    // The rows go through the normalized f32 world-model row and back (decode, re-encode).
    let e_obs = max_abs(&got.obs, &want.obs);
    let e_priv = max_abs(&got.privileged, &want.privileged);
    let e_rew = max_abs(&got.reward, &want.reward);
    assert!(e_obs < 2e-5, "{what}: actor rows differ by {e_obs}");
    assert!(e_priv < 2e-5, "{what}: privileged rows differ by {e_priv}");
    assert!(e_rew < 1e-5, "{what}: rewards differ by {e_rew}");
    assert_eq!(got.terminated, want.terminated, "{what}: terminations");
}

#[test]
fn imagined_transitions_get_the_task_kernels_reward_termination_and_rows() {
    let Some(ctx) = crate::gpu!() else { return };
    let config = TaskConfig::preset("t1-lowdim-sim-finetune").unwrap();
    let mut judge = judge_for(ctx, &config);
    let (mut terminated, mut rewarded) = (0.0, 0.0);
    for (t, m) in made(ctx, &config, 12, 7).iter().enumerate() {
        let got = judge.judge_rows(ctx, &m.state, &m.action, &m.next).unwrap();
        check(&got, &m.want, &format!("step {t}"));
        let e_wm = max_abs(&got.wm, &m.want.wm);
        assert!(e_wm < 2e-5, "step {t}: world-model rows differ by {e_wm}");
        // Every term but those of the simulator's step outputs (torques, accelerations: an
        // imagined transition has none; their scales are 0 here).
        let names = config.terms();
        for (k, name) in names.iter().enumerate().filter(|(_, n)| !STEP_OUTPUT_TERMS.contains(n)) {
            let col = |x: &[f32]| x.iter().skip(k).step_by(names.len()).copied().collect::<Vec<f32>>();
            let e = max_abs(&col(&got.terms), &col(&m.want.terms));
            assert!(
                e < 1e-4 * (1.0 + col(&m.want.terms).iter().fold(0.0f32, |a, x| a.max(x.abs()))),
                "step {t}: term {name} differs by {e}"
            );
        }
        terminated += m.want.terminated.iter().sum::<f32>();
        rewarded += m.want.reward.iter().sum::<f32>();
    }
    // The check covered both kinds of transition and non-trivial rewards.
    assert!(terminated > 0.0, "no transition terminated: the check saw no fall");
    assert!(rewarded > 0.0);
}

#[test]
fn the_judge_takes_flex_and_wgpu_tensors() {
    let Some(ctx) = crate::gpu!() else { return };
    let config = TaskConfig::preset("t1-lowdim-sim-finetune").unwrap();
    let mut judge = judge_for(ctx, &config);
    let m = &made(ctx, &config, 3, 11)[2];
    let nu = m.action.len() / N;
    let dim = m.state.len() / N;
    for dev in [Device::flex(), ctx.burn_device().unwrap()] {
        let t = |v: &[f32], w: usize| Tensor::<2>::from_data(TensorData::new(v.to_vec(), [N, w]), &dev);
        let j = judge.judge(ctx, &t(&m.state, dim), &t(&m.action, nu), &t(&m.next, dim)).unwrap();
        let v = |x: Tensor<2>| x.into_data().convert::<f32>().try_to_vec::<f32>().unwrap();
        let got = JudgedRows {
            obs: v(j.obs),
            privileged: v(j.privileged),
            wm: m.want.wm.clone(),
            reward: v(j.reward),
            terminated: v(j.terminated),
            terms: m.want.terms.clone(),
        };
        check(&got, &m.want, &format!("{dev:?}"));
    }
}

#[test]
fn a_reward_that_needs_the_simulators_torques_is_refused() {
    let Some(ctx) = crate::gpu!() else { return };
    let mut config = TaskConfig::preset("t1-lowdim-sim-finetune").unwrap();
    config.scales.insert("torques".into(), -1e-5);
    let step = crate::support::row_step(&config);
    let sim = VecEnv::default_sim(&config);
    let err = Judge::new(ctx, config, sim, &step, 4).err().expect("refused").to_string();
    assert!(err.contains("torques") && err.contains("t1-lowdim-sim-finetune"), "{err}");
}

/// The released code's lag (`with_lagged_link_terms`): the reward takes the link terms from the
/// start state's kinematics and the rest from the reached state's; the rows, the termination
/// and the logged terms stay the reached state's; a transition that does not move is scored as
/// without the lag; the tensor paths agree with the host rows.
#[test]
fn the_lag_option_scores_the_link_terms_at_the_start_state() {
    let Some(ctx) = crate::gpu!() else { return };
    let config = TaskConfig::preset("t1-lowdim-sim-finetune").unwrap();
    let mut plain = judge_for(ctx, &config);
    let mut lagged = judge_for(ctx, &config).with_lagged_link_terms(true).unwrap();
    let m = &made(ctx, &config, 4, 5)[3];
    let got = lagged.judge_rows(ctx, &m.state, &m.action, &m.next).unwrap();
    let at_end = plain.judge_rows(ctx, &m.state, &m.action, &m.next).unwrap();
    let at_start = plain.judge_rows(ctx, &m.state, &m.action, &m.state).unwrap();
    assert_eq!((&got.obs, &got.privileged, &got.wm), (&at_end.obs, &at_end.privileged, &at_end.wm));
    assert_eq!((&got.terminated, &got.terms), (&at_end.terminated, &at_end.terms));
    let names = config.terms();
    let scales = config.scale_vector().unwrap();
    let dt = VecEnv::default_sim(&config).ctrl_dt() as f32;
    let nt = names.len();
    let mut moved = 0;
    for i in 0..N {
        let row = |t: &[f32], k: usize| t[i * nt + k];
        let total: f32 = (0..nt)
            .map(|k| {
                let from = if LINK_TERMS.contains(&names[k]) { &at_start.terms } else { &at_end.terms };
                scales[k] * row(from, k)
            })
            .sum();
        let want = (total * dt).clamp(0.0, 1e4);
        assert!(
            (got.reward[i] - want).abs() < 1e-6,
            "row {i}: lagged reward {} against {want}",
            got.reward[i]
        );
        moved += ((got.reward[i] - at_end.reward[i]).abs() > 1e-6) as usize;
    }
    assert!(moved > 0, "the lag changed no reward: the check saw no moving feet");
    let still = lagged.judge_rows(ctx, &m.state, &m.action, &m.state).unwrap();
    let e = max_abs(&still.reward, &at_start.reward);
    assert!(e < 1e-6, "a transition that does not move: lagged and plain rewards differ by {e}");
    let nu = m.action.len() / N;
    let dim = m.state.len() / N;
    for dev in [Device::flex(), ctx.burn_device().unwrap()] {
        let t = |v: &[f32], w: usize| Tensor::<2>::from_data(TensorData::new(v.to_vec(), [N, w]), &dev);
        let j = lagged.judge(ctx, &t(&m.state, dim), &t(&m.action, nu), &t(&m.next, dim)).unwrap();
        let r = j.reward.into_data().convert::<f32>().try_to_vec::<f32>().unwrap();
        let e = max_abs(&r, &got.reward);
        assert!(e < 1e-6, "{dev:?}: lagged rewards differ from the host rows' by {e}");
    }
}

/// The shipped walking policy in the sim-to-sim target at 1.0 m/s: its learner, a collector of
/// one target env (seed 3) with probes every `probe_every` steps (0: none), and the target's
/// imagination.
fn walking_in_the_target(
    ctx: &lift::gpu::GpuContext,
    probe_every: usize,
) -> (
    lift::rl::Learner,
    lift::ft::collect::EnvCollector<Box<dyn lift::envs::BatchEnv>>,
    lift::ft::humanoid::HumanoidImagine,
) {
    use lift::ft::target::Target;
    let target = Target::load("t1-sim-to-sim").unwrap().with_speed(Some(1.0)).unwrap();
    let Target::Humanoid(t) = &target else { panic!("a humanoid target") };
    let env = target.envs(ctx, 1, false).unwrap();
    let policy = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("assets/policies/t1-lowdim-sim-finetune-cpu-walk-mirror-s0");
    let (learner, _) =
        lift::ft::run::start_learner(lift::ft::config::Method::Lift, &policy, env.dims(), &Device::flex())
            .unwrap();
    let collector = lift::ft::collect::EnvCollector::new(ctx, env, 3).unwrap().with_probes(probe_every);
    let src = TaskConfig::preset(&t.base_task).unwrap();
    let step = crate::support::row_step(&src);
    (learner, collector, lift::ft::humanoid::HumanoidImagine::new(t, std::sync::Arc::new(step)).unwrap())
}

/// `ft::drift` sets the world model's closed loop beside the target's recorded one. With a
/// model that predicts exactly what the target did (a table of the recorded transitions), the
/// policy's imagined observations (the judge's rows of the recorded states) give it back the
/// recorded actions and every step matches: no drift at any horizon. With a model that predicts
/// no motion, the model's forward speed stays that of the start states, whatever the target did.
/// The shipped walking policy, deterministic, 60 steps in the sim-to-sim target at 1.0 m/s.
#[test]
fn the_closed_loop_drift_is_zero_for_an_exact_model_and_sees_a_frozen_one() {
    use lift::ft::buffer::EnvBuffer;
    use lift::ft::collect::Collector;
    use lift::ft::drift::{DRIFT_HORIZONS, drift, spread, windows};
    use lift::ft::rollout::Imagine;
    let Some(ctx) = crate::gpu!() else { return };
    let dev = Device::flex();
    let (learner, mut collector, mut imagine) = walking_in_the_target(ctx, 0);
    let mut buffer = EnvBuffer::new(collector.dims(), 1000);
    for r in collector.collect(ctx, &learner, 60, false).unwrap() {
        assert!(buffer.push(r));
    }
    let rows: Vec<_> = buffer.rows().cloned().collect();
    let wm = buffer.dims.wm;
    let starts = spread(&windows(&buffer, 60, 20), 8);
    assert_eq!(starts.len(), 8);
    let speed = |k: usize, of: &dyn Fn(&lift::ft::buffer::RealRow) -> &Vec<f32>| {
        imagine.forward_speed(of(&rows[k])).unwrap()[0]
    };
    let mean = |x: Vec<f64>| x.iter().sum::<f64>() / x.len() as f64;
    let start_speed = mean(starts.iter().map(|&i| speed(i, &|r| &r.privileged)).collect());
    let target_speed: Vec<f64> = DRIFT_HORIZONS
        .iter()
        .map(|&h| mean(starts.iter().map(|&i| speed(i + h - 1, &|r| &r.next_privileged)).collect()))
        .collect();
    let target_return: Vec<f64> = DRIFT_HORIZONS
        .iter()
        .map(|&h| mean(starts.iter().map(|&i| (i..i + h).map(|j| rows[j].reward as f64).sum()).collect()))
        .collect();
    assert!(target_speed.iter().all(|&v| v > 0.2), "the policy walks: {target_speed:?}");
    // The recorded transitions as the task's code scores them from their world-model rows:
    // what the exact model's steps earn. It is the recorded reward but where a foot is within
    // rounding of the ground (the contact is a threshold on the decoded f32 row).
    let (s0, a0, n0) = buffer.wm_transitions(&(0..rows.len()).collect::<Vec<_>>(), &dev);
    let judged: Vec<f32> =
        imagine.judge(ctx, &s0, &a0, &n0).unwrap().reward.into_data().try_to_vec::<f32>().unwrap();
    let judged_return: Vec<f64> = DRIFT_HORIZONS
        .iter()
        .map(|&h| mean(starts.iter().map(|&i| (i..i + h).map(|j| judged[j] as f64).sum()).collect()))
        .collect();
    let lookup = |s: Tensor<2>, next: bool| -> Result<Tensor<2>, lift::ft::FtError> {
        let s: Vec<f32> = s.into_data().try_to_vec::<f32>().unwrap();
        let out: Vec<f32> = s
            .chunks(wm)
            .flat_map(|x| {
                let r = rows.iter().find(|r| r.wm == x).expect("a recorded state");
                if next { r.next_wm.clone() } else { r.wm.clone() }
            })
            .collect();
        Ok(Tensor::from_data(TensorData::new(out, [s.len() / wm, wm]), &dev))
    };
    let exact = drift(ctx, &mut |s, _| lookup(s, true), &learner, &mut imagine, &buffer, 60, 8, 20)
        .unwrap()
        .expect("windows of 20 steps");
    assert_eq!((exact.starts, exact.windows), (8, 8));
    assert_eq!(exact.at.iter().map(|a| a.h).collect::<Vec<_>>(), DRIFT_HORIZONS.to_vec());
    for (k, a) in exact.at.iter().enumerate() {
        assert!((a.target_speed - target_speed[k]).abs() < 1e-9, "h {}: {a:?}", a.h);
        assert!((a.target_return - target_return[k]).abs() < 1e-6, "h {}: {a:?}", a.h);
        assert!(a.speed_rmse < 1e-4 && (a.model_speed - a.target_speed).abs() < 1e-4, "h {}: {a:?}", a.h);
        assert!(
            (a.model_return - judged_return[k]).abs() < 1e-5 * (1.0 + a.target_return.abs()),
            "h {}: {a:?}",
            a.h
        );
        assert!(a.action_rmse < 1e-4, "h {}: the imagined observations gave other actions: {a:?}", a.h);
        assert_eq!(a.model_terminated, 0.0);
    }
    let frozen = drift(ctx, &mut |s, _| lookup(s, false), &learner, &mut imagine, &buffer, 60, 8, 20)
        .unwrap()
        .expect("windows of 20 steps");
    for a in &frozen.at {
        assert!(
            (a.model_speed - start_speed).abs() < 1e-4,
            "h {}: {} against {start_speed}",
            a.h,
            a.model_speed
        );
    }
}

/// Probing the target with sampled actions (`EnvCollector::with_probes`) leaves collection as it
/// was: the env is put back exactly, so the rows are those of a collector without probes, and
/// each probe's deterministic half is the row collected there. `ft::drift::action_response`
/// then finds no error for a model that is a table of what the target did (both actions; the
/// model follows the target's response to the sampling with slope 1) and a slope of 0 for one
/// that ignores the action.
#[test]
fn probes_leave_collection_unchanged_and_measure_the_models_answer_to_sampled_actions() {
    use lift::ft::collect::Collector;
    use lift::ft::drift::action_response;
    let Some(ctx) = crate::gpu!() else { return };
    let dev = Device::flex();
    let (learner, mut plain, _) = walking_in_the_target(ctx, 0);
    let (_, mut probing, mut imagine) = walking_in_the_target(ctx, 3);
    let want = plain.collect(ctx, &learner, 30, false).unwrap();
    let got = probing.collect(ctx, &learner, 30, false).unwrap();
    assert!(want == got, "probing changed the collected rows");
    let probes = probing.take_probes();
    assert_eq!(probes.len(), 10);
    assert!(probing.take_probes().is_empty(), "taken once");
    for (k, p) in probes.iter().enumerate() {
        let (r, d) = (&want[3 * k], &p.deterministic);
        assert!(
            p.wm == r.wm && d.action == r.action && d.next_wm == r.next_wm && d.reward == r.reward,
            "probe {k}"
        );
        assert!(p.sampled.action != d.action, "probe {k}: the sample is the deterministic action");
    }
    let wm = probes[0].wm.len();
    let host = |x: Tensor<2>| x.into_data().try_to_vec::<f32>().unwrap();
    // A table of the target's answers, keyed by (state, action); `blind` answers every action
    // as the deterministic one.
    let table = |blind: bool| {
        let probes = probes.clone();
        let dev = dev.clone();
        move |s: Tensor<2>, a: Tensor<2>| -> Result<Tensor<2>, lift::ft::FtError> {
            let (s, a) = (host(s), host(a));
            let na = a.len() / (s.len() / wm);
            let out: Vec<f32> = s
                .chunks(wm)
                .zip(a.chunks(na))
                .flat_map(|(x, u)| {
                    let p = probes.iter().find(|p| p.wm == x).expect("a probed state");
                    if !blind && p.sampled.action == u {
                        p.sampled.next_wm.clone()
                    } else {
                        p.deterministic.next_wm.clone()
                    }
                })
                .collect();
            Ok(Tensor::from_data(TensorData::new(out, [s.len() / wm, wm]), &dev))
        }
    };
    let exact = action_response(ctx, &mut table(false), &mut imagine, &probes, 8, &dev).unwrap().unwrap();
    assert_eq!(exact.probes, 10);
    assert!(exact.speed_rmse < 1e-4 && exact.sampled_speed_rmse < 1e-4, "{exact:?}");
    assert!(exact.speed_response_rms > 1e-3, "the sampling moved the target: {exact:?}");
    assert!(
        (exact.speed_response_slope - 1.0).abs() < 1e-3 && exact.speed_response_error_rms < 1e-4,
        "{exact:?}"
    );
    assert!((exact.sampled_reward - exact.model_sampled_reward).abs() < 0.01, "{exact:?}");
    let vx = exact.term_response["tracking_lin_vel_x"];
    assert!(vx[0] > 0.0 && vx[1] < 1e-3 && (vx[2] - 1.0).abs() < 1e-2, "{vx:?}");
    let blind = action_response(ctx, &mut table(true), &mut imagine, &probes, 8, &dev).unwrap().unwrap();
    assert!(blind.speed_rmse < 1e-4, "{blind:?}");
    assert!(blind.speed_response_slope.abs() < 1e-9, "{blind:?}");
    assert!((blind.speed_response_error_rms - blind.speed_response_rms).abs() < 1e-9, "{blind:?}");
    // A term of the reached state alone does not move (action_rate, of the action, does).
    assert!(blind.term_response["tracking_lin_vel_x"][2].abs() < 1e-9, "{blind:?}");
}
