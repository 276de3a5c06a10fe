//! Generalized advantage estimation (Schulman et al. 2016) over a batched rollout, the
//! advantages and value targets on-policy learners (PPO) train with. Rows are time-major
//! ([T][N]: step t of env e at `t * N + e`).
//!
//! Each step carries the critic's value at the state it acted in and at the state it reached,
//! the latter being the final state of an episode that ended there (the env's `next_obs`, not
//! the next episode's first): a step cut off by the time limit bootstraps from its own final
//! state, a terminated step from nothing, and neither lets the advantage of the next episode
//! flow back into it:
//!
//! δ_t = r_t + γ (1 − term_t) V(s'_t) − V(s_t),   A_t = δ_t + γ λ (1 − term_t)(1 − trunc_t) A_{t+1},
//!
//! with A after the last step 0, and value targets A_t + V(s_t).

/// Advantages and value targets, time-major like the inputs.
#[derive(Clone, Debug, PartialEq)]
pub struct Gae {
    pub advantages: Vec<f32>,
    pub returns: Vec<f32>,
}

/// One rollout's rows for `gae`, each [T][N].
pub struct Rollout<'a> {
    pub envs: usize,
    pub reward: &'a [f32],
    pub terminated: &'a [f32],
    pub truncated: &'a [f32],
    /// V(s_t): the critic at the state each step acted in.
    pub value: &'a [f32],
    /// V(s'_t): the critic at the state each step reached.
    pub value_next: &'a [f32],
}

/// GAE with discount `gamma` and trace decay `lambda` (accumulated in f64).
///
/// # Panics
/// If the rows' lengths differ or are not a multiple of `envs`.
pub fn gae(r: &Rollout<'_>, gamma: f64, lambda: f64) -> Gae {
    let n = r.envs.max(1);
    let len = r.reward.len();
    for (name, x) in [
        ("terminated", r.terminated),
        ("truncated", r.truncated),
        ("value", r.value),
        ("value_next", r.value_next),
    ] {
        assert_eq!(x.len(), len, "gae: `{name}` has {} rows, `reward` {len}", x.len());
    }
    assert_eq!(len % n, 0, "gae: {len} rows are not whole steps of {n} envs");
    let mut advantages = vec![0.0f32; len];
    let mut next = vec![0.0f64; n];
    for t in (0..len / n).rev() {
        for (e, carry) in next.iter_mut().enumerate() {
            let i = t * n + e;
            let alive = 1.0 - f64::from(r.terminated[i]);
            let cont = alive * (1.0 - f64::from(r.truncated[i]));
            let delta =
                f64::from(r.reward[i]) + gamma * alive * f64::from(r.value_next[i]) - f64::from(r.value[i]);
            *carry = delta + gamma * lambda * cont * *carry;
            advantages[i] = *carry as f32;
        }
    }
    let returns = advantages.iter().zip(r.value).map(|(a, v)| a + v).collect();
    Gae { advantages, returns }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: &[f32], b: &[f64]) {
        assert_eq!(a.len(), b.len());
        for (x, y) in a.iter().zip(b) {
            assert!((f64::from(*x) - y).abs() < 1e-5, "{a:?} against {b:?}");
        }
    }

    /// Two envs over three steps, by hand (γ 0.9, λ 0.8): env 0 terminates at its last step
    /// (its V(s') there must not count), env 1 is cut off by the time limit at step 1 (it
    /// bootstraps from its final state's value 5 and the next episode's advantage stays out).
    #[test]
    fn advantages_match_a_hand_computed_rollout() {
        // Time-major: [t0e0, t0e1, t1e0, t1e1, t2e0, t2e1].
        let reward = [1.0, 1.0, 0.0, 1.0, 2.0, 1.0];
        let terminated = [0.0, 0.0, 0.0, 0.0, 1.0, 0.0];
        let truncated = [0.0, 0.0, 0.0, 1.0, 0.0, 0.0];
        let value = [0.5, 1.0, 0.4, 2.0, 0.3, 3.0];
        let value_next = [0.4, 2.0, 0.3, 5.0, 9.0, 4.0];
        let r = Rollout {
            envs: 2,
            reward: &reward,
            terminated: &terminated,
            truncated: &truncated,
            value: &value,
            value_next: &value_next,
        };
        let g = gae(&r, 0.9, 0.8);
        // env 0: δ = 0.86, −0.13, 1.7; A2 = 1.7, A1 = −0.13 + 0.72·1.7, A0 = 0.86 + 0.72·A1.
        // env 1: δ = 1.8, 3.5, 1.6; A2 = 1.6, A1 = 3.5 (cut), A0 = 1.8 + 0.72·3.5.
        let (a1e0, a1e1) = (-0.13 + 0.72 * 1.7, 3.5);
        let want = [0.86 + 0.72 * a1e0, 1.8 + 0.72 * a1e1, a1e0, a1e1, 1.7, 1.6];
        close(&g.advantages, &want);
        let targets: Vec<f64> = want.iter().zip(value).map(|(a, v)| a + f64::from(v)).collect();
        close(&g.returns, &targets);
    }

    /// With λ = 1 the value targets are the discounted returns to the end of each episode,
    /// bootstrapped from the final state where the time limit cut it: independent of the
    /// values along the way.
    #[test]
    fn lambda_one_gives_discounted_returns() {
        let reward = [1.0, 0.0, 2.0, 0.5];
        let terminated = [0.0, 0.0, 1.0, 0.0];
        let truncated = [0.0; 4];
        let value = [7.0, -3.0, 11.0, 0.2];
        let value_next = [-3.0, 11.0, 100.0, 1.5];
        let r = Rollout {
            envs: 1,
            reward: &reward,
            terminated: &terminated,
            truncated: &truncated,
            value: &value,
            value_next: &value_next,
        };
        let g = gae(&r, 0.9, 1.0);
        // The episode of steps 0–2 terminates; step 3 starts another, bootstrapped from 1.5.
        let want = [1.0 + 0.9 * 0.0 + 0.81 * 2.0, 0.0 + 0.9 * 2.0, 2.0, 0.5 + 0.9 * 1.5];
        close(&g.returns, &want);
    }
}
