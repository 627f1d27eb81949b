"""PyTorch reference of pathfollow's SAC training step (docs/algorithms.md).

Usage: /usr/bin/python3 sac_step_ref.py IN OUT

IN (see tensor_io.py) holds "config" = [gamma, tau, actor_lr, critic_lr,
critic_weight_decay, batch_norm, obs_dim, actor_hidden, actor_head_hidden,
critic_hidden, steps, autotune, target_entropy, log_std_min, log_std_max],
the initial state "init/<net>/<tensor>" for net in actor, critic1,
critic1_target, critic2, critic2_target and "init/log_alpha", and per step k
the batch "batch<k>/{obs,action,reward,next_obs,done}" and the standard-
normal noise of the next action "batch<k>/eps_next" and of the actor's
sample "batch<k>/eps" ([n, 2] each).

Written from the SAC papers (Haarnoja et al. 2018, automatic temperature)
with torch.nn modules in float64, autograd, torch.distributions.Normal and
torch.optim.Adam. OUT gets, after each step k, "step<k>/<net>/<tensor>",
"step<k>/log_alpha", the Adam moments "step<k>/<actor|critic1|critic2|alpha>
_adam/<exp_avg|exp_avg_sq>/<tensor>" and "step<k>/{critic_loss,actor_loss,
mean_q}".
"""
import math
import sys

import torch
import torch.nn as nn
import torch.nn.functional as F
from torch.distributions import Normal

from ddpg_step_ref import Actor, Critic, load, polyak
from td3_step_ref import adam_state
from tensor_io import read_tensors, write_tensors

torch.set_default_dtype(torch.float64)


class GaussianHead(nn.Module):
    def __init__(self, hidden, head_hidden, batch_norm):
        super().__init__()
        self.fc = nn.Linear(hidden, head_hidden)
        self.bn = nn.BatchNorm1d(head_hidden) if batch_norm else None
        self.out = nn.Linear(head_hidden, 1)
        self.log_std = nn.Linear(head_hidden, 1)

    def forward(self, x):
        x = F.relu(self.fc(x))
        if self.bn is not None:
            x = self.bn(x)
        return self.out(x), self.log_std(x)


class GaussianActor(Actor):
    """DDPG's actor (the same trunk and tensor names) with Gaussian heads."""

    def __init__(self, obs_dim, hidden, head_hidden, batch_norm):
        super().__init__(obs_dim, hidden, head_hidden, batch_norm, head=GaussianHead)

    def forward(self, obs):
        x = self.trunk(obs)
        (m_s, l_s), (m_a, l_a) = self.steer(x), self.accel(x)
        return torch.cat([m_s, m_a], dim=1), torch.cat([l_s, l_a], dim=1)


def sample(actor, obs, eps, log_std_min, log_std_max):
    mean, raw = actor(obs)
    log_std = log_std_min + 0.5 * (log_std_max - log_std_min) * (torch.tanh(raw) + 1)
    std = log_std.exp()
    normal = Normal(mean, std)
    u = mean + std * eps  # rsample with the given noise
    a = torch.tanh(u)
    log_prob = (normal.log_prob(u) - torch.log(1 - a.pow(2) + 1e-6)).sum(1, keepdim=True)
    return a, log_prob


def main(in_path, out_path):
    t = read_tensors(in_path)
    (gamma, tau, actor_lr, critic_lr, critic_wd, batch_norm, obs_dim, actor_hidden, actor_head_hidden,
     critic_hidden, steps, autotune, target_entropy, log_std_min, log_std_max) = t["config"].tolist()
    bn = bool(batch_norm)
    obs_dim, steps = int(obs_dim), int(steps)
    actor = GaussianActor(obs_dim, int(actor_hidden), int(actor_head_hidden), bn)
    nets = {"actor": actor}
    for name in ["critic1", "critic1_target", "critic2", "critic2_target"]:
        nets[name] = Critic(obs_dim, 2, int(critic_hidden))
    for name, net in nets.items():
        load(net, t, "init/" + name + "/")
    q1, q1_t, q2, q2_t = nets["critic1"], nets["critic1_target"], nets["critic2"], nets["critic2_target"]
    log_alpha = torch.tensor(t["init/log_alpha"]).reshape(1).clone().requires_grad_(True)
    actor_opt = torch.optim.Adam(actor.parameters(), lr=actor_lr)
    q1_opt = torch.optim.Adam(q1.parameters(), lr=critic_lr, weight_decay=critic_wd)
    q2_opt = torch.optim.Adam(q2.parameters(), lr=critic_lr, weight_decay=critic_wd)
    alpha_opt = torch.optim.Adam([log_alpha], lr=critic_lr)

    out = {}
    for k in range(steps):
        b = {f: torch.tensor(t["batch%d/%s" % (k, f)])
             for f in ["obs", "action", "reward", "next_obs", "done", "eps_next", "eps"]}
        alpha = log_alpha.exp().item()
        actor.eval()
        with torch.no_grad():
            a_next, logp_next = sample(actor, b["next_obs"], b["eps_next"], log_std_min, log_std_max)
            q_next = torch.min(q1_t(b["next_obs"], a_next), q2_t(b["next_obs"], a_next))
            y = b["reward"] + gamma * (1 - b["done"]) * (q_next - alpha * logp_next)
        losses = []
        for q, opt in [(q1, q1_opt), (q2, q2_opt)]:
            value = q(b["obs"], b["action"])
            loss = F.mse_loss(value, y)
            opt.zero_grad()
            loss.backward()
            opt.step()
            losses.append(loss.item())
            if q is q1:
                mean_q = value.mean().item()
        actor.train()
        a, logp = sample(actor, b["obs"], b["eps"], log_std_min, log_std_max)
        actor_loss = (alpha * logp - torch.min(q1(b["obs"], a), q2(b["obs"], a))).mean()
        actor_opt.zero_grad()
        actor_loss.backward()
        actor_opt.step()
        if autotune:
            alpha_loss = -(log_alpha * (logp.detach() + target_entropy)).mean()
            alpha_opt.zero_grad()
            alpha_loss.backward()
            alpha_opt.step()
        polyak(q1_t, q1, tau)
        polyak(q2_t, q2, tau)

        p = "step%d/" % k
        out[p + "critic_loss"] = losses[0] + losses[1]
        out[p + "actor_loss"] = actor_loss.item()
        out[p + "mean_q"] = mean_q
        out[p + "log_alpha"] = log_alpha.detach().numpy().copy()
        for name, net in nets.items():
            for tname, value in net.state_dict().items():
                if not tname.endswith("num_batches_tracked"):
                    out[p + name + "/" + tname] = value.detach().numpy().copy()
        adam_state(out, p + "actor_adam", actor, actor_opt)
        adam_state(out, p + "critic1_adam", q1, q1_opt)
        adam_state(out, p + "critic2_adam", q2, q2_opt)
        state = alpha_opt.state.get(log_alpha)
        zero = torch.zeros(1)
        out[p + "alpha_adam/exp_avg/log_alpha"] = (state["exp_avg"] if state else zero).detach().numpy().copy()
        out[p + "alpha_adam/exp_avg_sq/log_alpha"] = (state["exp_avg_sq"] if state else zero).detach().numpy().copy()
    write_tensors(out_path, out)


if __name__ == "__main__":
    if len(sys.argv) != 3:
        sys.exit("usage: sac_step_ref.py IN OUT")
    main(sys.argv[1], sys.argv[2])
