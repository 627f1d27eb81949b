"""PyTorch reference of pathfollow's DDPG training step (docs/training.md).

Usage: /usr/bin/python3 ddpg_step_ref.py IN OUT

IN (see tensor_io.py) holds "config" = [gamma, tau, actor_lr, critic_lr,
critic_weight_decay, batch_norm, obs_dim, actor_hidden, actor_head_hidden,
critic_hidden, steps], the initial state "init/<net>/<tensor>" for net in
actor, actor_target, critic, critic_target (state_dict names), and the
batches "batch<k>/{obs,action,reward,next_obs,done}" ([n, dim] each).

The networks are built from torch.nn modules in float64, the step is done
with autograd and torch.optim.Adam, and both targets are Polyak-averaged,
parameters and BatchNorm running statistics alike. After each step k, OUT
gets "step<k>/<net>/<tensor>", "step<k>/<actor|critic>_adam/<exp_avg|
exp_avg_sq>/<tensor>" and "step<k>/{critic_loss,actor_loss,mean_q}".
"""
import sys

import torch
import torch.nn as nn
import torch.nn.functional as F

from tensor_io import read_tensors, write_tensors

torch.set_default_dtype(torch.float64)


class Head(nn.Module):
    def __init__(self, hidden, head_hidden, batch_norm):
        super().__init__()
        self.fc = nn.Linear(hidden, head_hidden)
        self.bn = nn.BatchNorm1d(head_hidden) if batch_norm else None
        self.out = nn.Linear(head_hidden, 1)

    def forward(self, x):
        x = F.relu(self.fc(x))
        if self.bn is not None:
            x = self.bn(x)
        return torch.tanh(self.out(x))


class Actor(nn.Module):
    """The two-layer trunk and the steer / accel heads; `head` is the heads'
    module (sac_step_ref.GaussianActor passes its Gaussian head)."""

    def __init__(self, obs_dim, hidden, head_hidden, batch_norm, head=Head):
        super().__init__()
        self.fc1 = nn.Linear(obs_dim, hidden)
        self.bn1 = nn.BatchNorm1d(hidden) if batch_norm else None
        self.fc2 = nn.Linear(hidden, hidden)
        self.bn2 = nn.BatchNorm1d(hidden) if batch_norm else None
        self.steer = head(hidden, head_hidden, batch_norm)
        self.accel = head(hidden, head_hidden, batch_norm)

    def trunk(self, obs):
        x = F.relu(self.fc1(obs))
        if self.bn1 is not None:
            x = self.bn1(x)
        x = F.relu(self.fc2(x))
        if self.bn2 is not None:
            x = self.bn2(x)
        return x

    def forward(self, obs):
        x = self.trunk(obs)
        return torch.cat([self.steer(x), self.accel(x)], dim=1)


class Critic(nn.Module):
    def __init__(self, obs_dim, action_dim, hidden):
        super().__init__()
        self.fc1 = nn.Linear(obs_dim + action_dim, hidden)
        self.fc2 = nn.Linear(hidden, hidden)
        self.fc3 = nn.Linear(hidden, hidden)
        self.out = nn.Linear(hidden, 1)

    def forward(self, obs, action):
        x = torch.cat([obs, action], dim=1)
        x = F.relu(self.fc1(x))
        x = F.relu(self.fc2(x))
        x = F.relu(self.fc3(x))
        return self.out(x)


def load(net, tensors, prefix):
    state = net.state_dict()
    for name in state:
        if name.endswith("num_batches_tracked"):
            continue
        state[name] = torch.tensor(tensors[prefix + name])
    net.load_state_dict(state)


def polyak(target, source, tau):
    with torch.no_grad():
        for pt, p in zip(target.parameters(), source.parameters()):
            pt.copy_((1 - tau) * pt + tau * p)
        for (name, bt), (_, b) in zip(target.named_buffers(), source.named_buffers()):
            if name.endswith("running_mean") or name.endswith("running_var"):
                bt.copy_((1 - tau) * bt + tau * b)


def main(in_path, out_path):
    t = read_tensors(in_path)
    (gamma, tau, actor_lr, critic_lr, critic_wd, batch_norm, obs_dim, actor_hidden, actor_head_hidden,
     critic_hidden, steps) = t["config"].tolist()
    bn = bool(batch_norm)
    obs_dim, steps = int(obs_dim), int(steps)
    actor = Actor(obs_dim, int(actor_hidden), int(actor_head_hidden), bn)
    actor_t = Actor(obs_dim, int(actor_hidden), int(actor_head_hidden), bn)
    critic = Critic(obs_dim, 2, int(critic_hidden))
    critic_t = Critic(obs_dim, 2, int(critic_hidden))
    for net, prefix in [(actor, "init/actor/"), (actor_t, "init/actor_target/"), (critic, "init/critic/"),
                        (critic_t, "init/critic_target/")]:
        load(net, t, prefix)
    actor_opt = torch.optim.Adam(actor.parameters(), lr=actor_lr)
    critic_opt = torch.optim.Adam(critic.parameters(), lr=critic_lr, weight_decay=critic_wd)

    out = {}
    for k in range(steps):
        b = {f: torch.tensor(t["batch%d/%s" % (k, f)]) for f in ["obs", "action", "reward", "next_obs", "done"]}
        # Critic target with the target networks (target actor in eval mode).
        actor_t.eval()
        critic_t.eval()
        with torch.no_grad():
            y = b["reward"] + gamma * (1 - b["done"]) * critic_t(b["next_obs"], actor_t(b["next_obs"]))
        # Critic step.
        q = critic(b["obs"], b["action"])
        critic_loss = F.mse_loss(q, y)
        critic_opt.zero_grad()
        critic_loss.backward()
        critic_opt.step()
        # Actor step (train mode: batch statistics, running statistics updated).
        actor.train()
        actor_loss = -critic(b["obs"], actor(b["obs"])).mean()
        actor_opt.zero_grad()
        actor_loss.backward()
        actor_opt.step()
        # Targets.
        polyak(actor_t, actor, tau)
        polyak(critic_t, critic, tau)

        p = "step%d/" % k
        out[p + "critic_loss"] = critic_loss.item()
        out[p + "actor_loss"] = actor_loss.item()
        out[p + "mean_q"] = q.mean().item()
        for net, name in [(actor, "actor"), (actor_t, "actor_target"), (critic, "critic"),
                          (critic_t, "critic_target")]:
            for tname, value in net.state_dict().items():
                if not tname.endswith("num_batches_tracked"):
                    out[p + name + "/" + tname] = value.detach().numpy().copy()
        for net, opt, name in [(actor, actor_opt, "actor_adam"), (critic, critic_opt, "critic_adam")]:
            for tname, param in net.named_parameters():
                state = opt.state[param]
                out[p + name + "/exp_avg/" + tname] = state["exp_avg"].numpy().copy()
                out[p + name + "/exp_avg_sq/" + tname] = state["exp_avg_sq"].numpy().copy()
    write_tensors(out_path, out)


if __name__ == "__main__":
    if len(sys.argv) != 3:
        sys.exit("usage: ddpg_step_ref.py IN OUT")
    main(sys.argv[1], sys.argv[2])
