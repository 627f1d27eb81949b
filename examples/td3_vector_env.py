#!/usr/bin/env python3
"""TD3 (Fujimoto et al. 2018) in PyTorch on pathfollow.VectorEnv, in one file
in the style of CleanRL, then measured with pathfollow.evaluate against the
classical controllers on the test tracks.

    PYTHONPATH=build/python python3 examples/td3_vector_env.py [--total-steps 200000] [--updates 1] \
        [--save runs/td3.safetensors]

With --save the actor becomes a policy file (pathfollow.save_policy) that the
C++ commands drive: `pathfollow eval --policy runs/td3.safetensors`,
`compare`, `render`, `report`, `--shield`.

A sketch to start from, not a tuned agent: the shipped DDPG (docs/training.md)
is trained by the C++ trainer for 1.5 million steps. The default budget is
about 11 000 gradient steps; docs/python.md records what one costs here.
"""

import argparse
import time

import numpy as np
import torch
import torch.nn as nn
import torch.nn.functional as F

import pathfollow

# The fixed input scaling a policy file records and applies before its
# network (docs/environment.md, "Observation"): positions x 0.1, speed errors
# x 0.2, v x 0.05, delta / max_steer, for the default config.
OBS_SCALE = pathfollow.obs_scaling()


def parse_args(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--num-envs", type=int, default=16)
    p.add_argument("--total-steps", type=int, default=200_000, help="environment steps over all envs")
    p.add_argument("--learning-starts", type=int, default=20_000, help="uniform random actions before this")
    p.add_argument("--buffer-size", type=int, default=1_000_000)
    p.add_argument("--batch-size", type=int, default=256)
    p.add_argument("--gamma", type=float, default=0.99)
    p.add_argument("--tau", type=float, default=0.005)
    p.add_argument("--lr", type=float, default=3e-4)
    p.add_argument("--exploration-noise", type=float, default=0.1)
    p.add_argument("--policy-noise", type=float, default=0.2)
    p.add_argument("--noise-clip", type=float, default=0.5)
    p.add_argument("--policy-frequency", type=int, default=2)
    p.add_argument("--updates", type=int, default=1, help="gradient steps per vector step (of num_envs env steps)")
    p.add_argument("--eval-tracks", type=int, default=10)
    p.add_argument("--save", default="", help="save the actor here as a policy file (.safetensors) that "
                                               "`pathfollow eval --policy` and the other commands drive")
    return p.parse_args(argv)


class Head(nn.Module):
    def __init__(self, hidden, head_hidden):
        super().__init__()
        self.fc, self.out = nn.Linear(hidden, head_hidden), nn.Linear(head_hidden, 1)

    def forward(self, x):
        return torch.tanh(self.out(F.relu(self.fc(x))))


class Actor(nn.Module):
    """The policy file's actor layout without BatchNorm (docs/python.md,
    "Saving a policy"): fc1, fc2, then a steer and an accel head, on the
    observation scaled as a policy file scales it. pathfollow.save_policy
    writes its state_dict as a policy file (the scale is not part of it)."""

    def __init__(self, obs_size, hidden=256, head_hidden=128):
        super().__init__()
        self.register_buffer("scale", torch.ones(obs_size), persistent=False)
        self.scale[: len(OBS_SCALE)] = torch.from_numpy(OBS_SCALE)
        self.fc1, self.fc2 = nn.Linear(obs_size, hidden), nn.Linear(hidden, hidden)
        self.steer, self.accel = Head(hidden, head_hidden), Head(hidden, head_hidden)

    def forward(self, obs):
        x = F.relu(self.fc2(F.relu(self.fc1(obs * self.scale))))
        return torch.cat([self.steer(x), self.accel(x)], dim=1)


class QNetwork(nn.Module):
    def __init__(self, obs_size):
        super().__init__()
        self.register_buffer("scale", torch.ones(obs_size))
        self.scale[: len(OBS_SCALE)] = torch.from_numpy(OBS_SCALE)
        self.fc1, self.fc2, self.out = nn.Linear(obs_size + 2, 256), nn.Linear(256, 256), nn.Linear(256, 1)

    def forward(self, obs, action):
        x = F.relu(self.fc1(torch.cat([obs * self.scale, action], 1)))
        return self.out(F.relu(self.fc2(x)))


class ReplayBuffer:
    def __init__(self, size, obs_size):
        self.obs = np.zeros((size, obs_size), np.float32)
        self.next_obs = np.zeros((size, obs_size), np.float32)
        self.actions = np.zeros((size, 2), np.float32)
        self.rewards = np.zeros(size, np.float32)
        self.terminated = np.zeros(size, np.float32)
        self.size, self.pos, self.full = size, 0, False

    def add(self, obs, next_obs, actions, rewards, terminated):
        idx = (self.pos + np.arange(len(obs))) % self.size
        self.obs[idx], self.next_obs[idx], self.actions[idx] = obs, next_obs, actions
        self.rewards[idx], self.terminated[idx] = rewards, terminated
        self.full = self.full or self.pos + len(obs) >= self.size
        self.pos = (self.pos + len(obs)) % self.size

    def sample(self, rng, n):
        idx = rng.integers(0, self.size if self.full else self.pos, size=n)
        t = lambda a: torch.from_numpy(a[idx])
        return t(self.obs), t(self.next_obs), t(self.actions), t(self.rewards), t(self.terminated)


def train(args):
    torch.manual_seed(args.seed)
    torch.set_num_threads(1)
    rng = np.random.default_rng(args.seed)
    envs = pathfollow.VectorEnv(args.num_envs)
    n_obs = envs.single_observation_space.shape[0]
    actor, actor_target = Actor(n_obs), Actor(n_obs)
    qf1, qf2, qf1_target, qf2_target = QNetwork(n_obs), QNetwork(n_obs), QNetwork(n_obs), QNetwork(n_obs)
    actor_target.load_state_dict(actor.state_dict())
    qf1_target.load_state_dict(qf1.state_dict())
    qf2_target.load_state_dict(qf2.state_dict())
    q_optimizer = torch.optim.Adam(list(qf1.parameters()) + list(qf2.parameters()), lr=args.lr)
    actor_optimizer = torch.optim.Adam(actor.parameters(), lr=args.lr)
    rb = ReplayBuffer(min(args.buffer_size, args.total_steps), n_obs)

    obs, _ = envs.reset(seed=args.seed)
    autoreset = np.zeros(args.num_envs, dtype=bool)  # next-step autoreset: these envs reset in this step
    episode_return = np.zeros(args.num_envs)
    returns, start = [], time.time()
    iterations = args.total_steps // args.num_envs
    for it in range(iterations):
        global_step = it * args.num_envs
        if global_step < args.learning_starts:
            actions = rng.uniform(-1, 1, size=(args.num_envs, 2)).astype(np.float32)
        else:
            with torch.no_grad():
                actions = actor(torch.from_numpy(obs)).numpy()
            actions = np.clip(actions + rng.normal(0, args.exploration_noise, actions.shape), -1, 1).astype(np.float32)
        next_obs, rewards, terminations, truncations, _ = envs.step(actions)
        # A reset step is no transition: its action was ignored.
        keep = ~autoreset
        rb.add(obs[keep], next_obs[keep], actions[keep], rewards[keep], terminations[keep])
        episode_return[keep] += rewards[keep]
        done = terminations | truncations
        returns.extend(episode_return[done].tolist())
        episode_return[done] = 0.0
        autoreset = done
        obs = next_obs

        for update in range(args.updates if global_step >= args.learning_starts else 0):
            b_obs, b_next, b_act, b_rew, b_term = rb.sample(rng, args.batch_size)
            with torch.no_grad():
                noise = (torch.randn_like(b_act) * args.policy_noise).clamp(-args.noise_clip, args.noise_clip)
                next_act = (actor_target(b_next) + noise).clamp(-1, 1)
                q_next = torch.min(qf1_target(b_next, next_act), qf2_target(b_next, next_act)).view(-1)
                target = b_rew + (1 - b_term) * args.gamma * q_next
            q_loss = F.mse_loss(qf1(b_obs, b_act).view(-1), target) + F.mse_loss(qf2(b_obs, b_act).view(-1), target)
            q_optimizer.zero_grad()
            q_loss.backward()
            q_optimizer.step()
            if (it * args.updates + update) % args.policy_frequency == 0:
                actor_loss = -qf1(b_obs, actor(b_obs)).mean()
                actor_optimizer.zero_grad()
                actor_loss.backward()
                actor_optimizer.step()
                for net, target_net in ((actor, actor_target), (qf1, qf1_target), (qf2, qf2_target)):
                    for p, tp in zip(net.parameters(), target_net.parameters()):
                        tp.data.mul_(1 - args.tau).add_(args.tau * p.data)
        if (it + 1) % max(1, iterations // 10) == 0 and returns:
            print(f"step {global_step + args.num_envs:>8}  episodes {len(returns):>5}  "
                  f"mean return (last 50) {np.mean(returns[-50:]):8.2f}  {time.time() - start:6.1f} s", flush=True)
    return actor


class TorchPolicy:
    """The actor as the callable pathfollow.evaluate drives."""

    name = "td3 (python)"

    def __init__(self, actor):
        self.actor = actor.eval()

    def __call__(self, obs):
        with torch.no_grad():
            return self.actor(torch.from_numpy(obs).unsqueeze(0))[0].double().numpy()


def compare(actor, tracks):
    rows = []
    for controller in [TorchPolicy(actor), *pathfollow.controller_names()]:
        r = pathfollow.evaluate(controller, tracks=tracks, keep_log=False)
        a = r.average
        rows.append(f"| {r.controller} | {r.completed}/{len(r.tracks)} | {a['avg_cte']:.3f} | {a['max_cte']:.3f} | "
                    f"{a['avg_abs_dv']:.3f} | {a['completion_pct']:.1f} |")
    print("| Controller | Completed | Avg cte [m] | Max cte [m] | Avg |dv| [m/s] | % of path |")
    print("|:---|---:|---:|---:|---:|---:|")
    print("\n".join(rows))
    return rows


def main(argv=None):
    args = parse_args(argv)
    actor = train(args)
    if args.save:
        pathfollow.save_policy(args.save, actor)  # the default config, as VectorEnv's
        print(f"saved {args.save}: build/pathfollow eval --policy {args.save}")
    return compare(actor, args.eval_tracks)


if __name__ == "__main__":
    main()
