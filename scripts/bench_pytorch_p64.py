"""The P64 benchmark workload in PyTorch, for comparison with BM_DdpgStep
(and, with --algorithm td3 / sac, the same workload's TD3 / SAC step, for
BM_Td3Step / BM_SacStep: the modules of tests/pytorch/td3_step_ref.py and
sac_step_ref.py, twin critics, TD3's actor every other step).

One DDPG training step (sample a batch of 64 from a full 100,000-transition
replay buffer, critic update, actor update, Polyak of both targets including
BatchNorm statistics) with the networks (docs/training.md) (BatchNorm on),
float32, one thread. The modules are those of tests/pytorch/ddpg_step_ref.py.

Run with the system Python (it has torch), preferably through
scripts/bench_p64_ratio.sh:
  env -u OPENBLAS_CORETYPE -u OPENBLAS_L2_SIZE /usr/bin/python3 scripts/bench_pytorch_p64.py [--seconds S]
Prints "pytorch_<p64|td3|sac>_cpu_ms_per_step <median CPU ms>" and, last,
"pytorch_<p64|td3|sac>_ms_per_step <median wall ms>".
"""
import argparse
import os
import sys
import time

import numpy as np
import torch
import torch.nn.functional as F

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "tests", "pytorch"))
from ddpg_step_ref import Actor, Critic, polyak  # noqa: E402
from sac_step_ref import GaussianActor, sample  # noqa: E402


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--seconds", type=float, default=3.0, help="measuring time per repeat")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--algorithm", choices=["ddpg", "td3", "sac"], default="ddpg")
    args = ap.parse_args()

    torch.set_num_threads(1)
    torch.set_default_dtype(torch.float32)
    torch.manual_seed(0)
    obs_dim, batch, capacity = 77, 64, 100_000
    gamma, tau = 0.99, 0.005
    actor, actor_t = Actor(obs_dim, 128, 128, True), Actor(obs_dim, 128, 128, True)
    critic, critic_t = Critic(obs_dim, 2, 128), Critic(obs_dim, 2, 128)
    actor_t.load_state_dict(actor.state_dict())
    critic_t.load_state_dict(critic.state_dict())
    actor_t.eval()
    critic_t.eval()
    actor_opt = torch.optim.Adam(actor.parameters(), lr=1e-4)
    critic_opt = torch.optim.Adam(critic.parameters(), lr=1e-3)

    rng = np.random.default_rng(1)
    buf_obs = torch.from_numpy(rng.uniform(-2, 2, (capacity, obs_dim)).astype(np.float32))
    buf_act = torch.from_numpy(rng.uniform(-1, 1, (capacity, 2)).astype(np.float32))
    buf_rew = torch.from_numpy(rng.uniform(-1, 1.5, (capacity, 1)).astype(np.float32))
    buf_next = torch.from_numpy(rng.uniform(-2, 2, (capacity, obs_dim)).astype(np.float32))
    buf_done = torch.from_numpy((rng.uniform(0, 1, (capacity, 1)) < 0.02).astype(np.float32))

    critic2, critic2_t = Critic(obs_dim, 2, 128), Critic(obs_dim, 2, 128)
    critic2_t.load_state_dict(critic2.state_dict())
    critic2_opt = torch.optim.Adam(critic2.parameters(), lr=1e-3)
    g_actor = GaussianActor(obs_dim, 128, 128, True)
    g_actor_opt = torch.optim.Adam(g_actor.parameters(), lr=1e-4)
    log_alpha = torch.zeros(1, requires_grad=True)
    alpha_opt = torch.optim.Adam([log_alpha], lr=1e-3)
    counter = [0]

    def batch_sample():
        idx = torch.randint(0, capacity, (batch,))
        return buf_obs[idx], buf_act[idx], buf_rew[idx], buf_next[idx], buf_done[idx]

    def critics_step(s, a, y):
        for q, opt in [(critic, critic_opt), (critic2, critic2_opt)]:
            loss = F.mse_loss(q(s, a), y)
            opt.zero_grad()
            loss.backward()
            opt.step()

    def td3_step():
        s, a, r, s2, d = batch_sample()
        with torch.no_grad():
            noise = (0.2 * torch.randn(batch, 2)).clamp(-0.5, 0.5)
            a2 = (actor_t(s2) + noise).clamp(-1, 1)
            y = r + gamma * (1 - d) * torch.min(critic_t(s2, a2), critic2_t(s2, a2))
        critics_step(s, a, y)
        counter[0] += 1
        if counter[0] % 2 == 0:
            actor.train()
            actor_loss = -critic(s, actor(s)).mean()
            actor_opt.zero_grad()
            actor_loss.backward()
            actor_opt.step()
            polyak(actor_t, actor, tau)
            polyak(critic_t, critic, tau)
            polyak(critic2_t, critic2, tau)

    def sac_step():
        s, a, r, s2, d = batch_sample()
        alpha = log_alpha.exp().item()
        g_actor.eval()
        with torch.no_grad():
            a2, logp2 = sample(g_actor, s2, torch.randn(batch, 2), -5.0, 2.0)
            y = r + gamma * (1 - d) * (torch.min(critic_t(s2, a2), critic2_t(s2, a2)) - alpha * logp2)
        critics_step(s, a, y)
        g_actor.train()
        a_pi, logp = sample(g_actor, s, torch.randn(batch, 2), -5.0, 2.0)
        actor_loss = (alpha * logp - torch.min(critic(s, a_pi), critic2(s, a_pi))).mean()
        g_actor_opt.zero_grad()
        actor_loss.backward()
        g_actor_opt.step()
        alpha_loss = -(log_alpha * (logp.detach() - 2.0)).mean()
        alpha_opt.zero_grad()
        alpha_loss.backward()
        alpha_opt.step()
        polyak(critic_t, critic, tau)
        polyak(critic2_t, critic2, tau)

    def ddpg_step():
        idx = torch.randint(0, capacity, (batch,))
        s, a, r, s2, d = buf_obs[idx], buf_act[idx], buf_rew[idx], buf_next[idx], buf_done[idx]
        with torch.no_grad():
            y = r + gamma * (1 - d) * critic_t(s2, actor_t(s2))
        critic_loss = F.mse_loss(critic(s, a), y)
        critic_opt.zero_grad()
        critic_loss.backward()
        critic_opt.step()
        actor.train()
        actor_loss = -critic(s, actor(s)).mean()
        actor_opt.zero_grad()
        actor_loss.backward()
        actor_opt.step()
        polyak(actor_t, actor, tau)
        polyak(critic_t, critic, tau)

    step = {"ddpg": ddpg_step, "td3": td3_step, "sac": sac_step}[args.algorithm]
    name = {"ddpg": "p64", "td3": "td3", "sac": "sac"}[args.algorithm]
    for _ in range(50):
        step()
    wall, cpu = [], []
    for _ in range(args.repeats):
        n, t0, c0 = 0, time.perf_counter(), time.process_time()
        while time.perf_counter() - t0 < args.seconds:
            step()
            n += 1
        wall.append((time.perf_counter() - t0) / n * 1e3)
        cpu.append((time.process_time() - c0) / n * 1e3)
        print("repeat: %.4f ms/step wall, %.4f ms/step cpu, over %d steps" % (wall[-1], cpu[-1], n))
    print("torch %s, threads %d" % (torch.__version__, torch.get_num_threads()))
    print("pytorch_%s_cpu_ms_per_step %.4f" % (name, float(np.median(cpu))))
    print("pytorch_%s_ms_per_step %.4f" % (name, float(np.median(wall))))


if __name__ == "__main__":
    main()
