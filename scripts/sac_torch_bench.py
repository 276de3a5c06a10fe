#!/usr/bin/env python3
"""The SAC update of `lift bench sac` written in PyTorch, for a same-machine comparison.

Same work per update as lift's `Sac::update` (src/rl/sac.rs): actor and twin-critic MLPs with
SiLU hidden layers, a tanh-squashed Gaussian with log-std clamped to [-5, 2], the soft Bellman
target from the minimum of the target twins, AdamW steps on the critics, the actor and log α,
then the Polyak target update; the losses are read back every update, as lift's training loop
does. AdamW uses burn's defaults (weight decay 1e-4, eps 1e-5; none on log α). f32, a fixed
random batch. Not a dependency of lift: `pip install torch`, then

    python3 scripts/sac_torch_bench.py --batch 1024 --nets paper --threads 2

prints one JSON object (seconds and updates per second).
"""

import argparse
import json
import math
import time

import torch
from torch import nn
import torch.nn.functional as F

# Sizes of lift's tasks (observation, privileged, action), as `lift env list` reports them.
TASKS = {
    "t1-lowdim-joystick": (47, 109, 12),
    "t1-lowdim-sim-finetune": (47, 55, 12),
    "t1-joystick": (85, 180, 23),
    "g1-joystick": (103, 216, 29),
}


def mlp(sizes):
    layers = []
    for i, (a, b) in enumerate(zip(sizes[:-1], sizes[1:])):
        layers.append(nn.Linear(a, b))
        if i < len(sizes) - 2:
            layers.append(nn.SiLU())
    return nn.Sequential(*layers)


class Twin(nn.Module):
    def __init__(self, inputs, hidden):
        super().__init__()
        self.q1 = mlp([inputs, *hidden, 1])
        self.q2 = mlp([inputs, *hidden, 1])

    def forward(self, p, a):
        x = torch.cat([p, a], dim=1)
        return self.q1(x), self.q2(x)


def sample(actor, obs, act_dim):
    out = actor(obs)
    mean, log_std = out[:, :act_dim], out[:, act_dim:].clamp(-5.0, 2.0)
    eps = torch.randn_like(mean)
    u = mean + log_std.exp() * eps
    gauss = -0.5 * eps * eps - log_std - 0.5 * math.log(2.0 * math.pi)
    log_det = 2.0 * (F.softplus(-2.0 * u) + u - math.log(2.0))
    return torch.tanh(u), (gauss + log_det).sum(dim=1, keepdim=True)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--batch", type=int, default=1024)
    ap.add_argument("--nets", default="paper")
    ap.add_argument("--task", default="t1-lowdim-joystick", choices=sorted(TASKS))
    ap.add_argument("--updates", type=int, default=20)
    ap.add_argument("--warmup", type=int, default=3)
    ap.add_argument("--threads", type=int, default=0, help="torch threads (0: torch's default)")
    args = ap.parse_args()
    if args.threads > 0:
        torch.set_num_threads(args.threads)
    if args.nets == "paper":
        actor_h, critic_h = [512, 256, 128], [1024, 512, 256]
    else:
        actor_h = critic_h = [int(x) for x in args.nets.split(",")]
    o, p, a = TASKS[args.task]
    b = args.batch
    # The T1LowDimJoystick preset's rates and constants (lift's rl::presets).
    gamma, tau, lr_actor, lr_critic, lr_alpha, coef = 0.987, 0.024, 1.03e-4, 1.00e-4, 9.97e-3, 0.5
    torch.manual_seed(0)
    actor = mlp([o, *actor_h, 2 * a])
    critic = Twin(p + a, critic_h)
    target = Twin(p + a, critic_h)
    target.load_state_dict(critic.state_dict())
    for q in target.parameters():
        q.requires_grad_(False)
    log_alpha = torch.tensor([-3.35], requires_grad=True)
    opt_actor = torch.optim.AdamW(actor.parameters(), lr=lr_actor, weight_decay=1e-4, eps=1e-5)
    opt_critic = torch.optim.AdamW(critic.parameters(), lr=lr_critic, weight_decay=1e-4, eps=1e-5)
    opt_alpha = torch.optim.AdamW([log_alpha], lr=lr_alpha, weight_decay=0.0, eps=1e-5)
    u = lambda cols, lo, hi: torch.rand(b, cols) * (hi - lo) + lo
    batch = dict(
        obs=u(o, -1, 1), priv=u(p, -1, 1), act=u(a, -1, 1), rew=u(1, 0, 0.1),
        next_obs=u(o, -1, 1), next_priv=u(p, -1, 1), term=(u(1, 0, 1) > 0.98).float(),
    )
    target_entropy = -coef * a

    def update():
        alpha = log_alpha.exp().detach()
        with torch.no_grad():
            a2, logp2 = sample(actor, batch["next_obs"], a)
            t1, t2 = target(batch["next_priv"], a2)
            y = batch["rew"] + gamma * (1.0 - batch["term"]) * (torch.min(t1, t2) - alpha * logp2)
        q1, q2 = critic(batch["priv"], batch["act"])
        critic_loss = ((q1 - y) ** 2).mean() + ((q2 - y) ** 2).mean()
        opt_critic.zero_grad(set_to_none=True)
        critic_loss.backward()
        opt_critic.step()
        a1, logp = sample(actor, batch["obs"], a)
        q1, q2 = critic(batch["priv"], a1)
        actor_loss = (alpha * logp - torch.min(q1, q2)).mean()
        opt_actor.zero_grad(set_to_none=True)
        actor_loss.backward()
        opt_actor.step()
        alpha_loss = -(log_alpha * (logp.detach() + target_entropy).mean()).sum()
        opt_alpha.zero_grad(set_to_none=True)
        alpha_loss.backward()
        opt_alpha.step()
        with torch.no_grad():
            for tp, cp in zip(target.parameters(), critic.parameters()):
                tp.mul_(1.0 - tau).add_(cp, alpha=tau)
        # Read back, as lift's loop reads its losses.
        return critic_loss.item(), actor_loss.item(), alpha_loss.item()

    for _ in range(args.warmup):
        update()
    t0 = time.perf_counter()
    for _ in range(args.updates):
        update()
    secs = (time.perf_counter() - t0) / args.updates
    print(json.dumps({
        "bench": "sac_update_torch", "torch": torch.__version__, "threads": torch.get_num_threads(),
        "task": args.task, "dims": {"obs": o, "privileged": p, "action": a},
        "actor_hidden": actor_h, "critic_hidden": critic_h, "batch": b, "updates": args.updates,
        "seconds_per_update": secs, "updates_per_second": 1.0 / secs,
    }))


if __name__ == "__main__":
    main()
