"""PyTorch reference of pathfollow's TD3 training step (docs/algorithms.md).

Usage: /usr/bin/python3 td3_step_ref.py IN OUT

IN (see tensor_io.py) holds "config" = [gamma, tau, actor_lr, critic_lr,
critic_weight_decay, batch_norm, obs_dim, actor_hidden, actor_head_hidden,
critic_hidden, steps, policy_noise, noise_clip, policy_delay], the initial
state "init/<net>/<tensor>" for net in actor, actor_target, critic1,
critic1_target, critic2, critic2_target, and per step k the batch
"batch<k>/{obs,action,reward,next_obs,done}" and the standard-normal
smoothing noise "batch<k>/z" ([n, 2]).

Written from the TD3 paper (Fujimoto et al. 2018) with torch.nn modules in
float64, autograd and torch.optim.Adam: twin critics and clipped double-Q
target, target policy smoothing, delayed actor and target updates (on every
policy_delay-th step, counting from 1). OUT gets, after each step k,
"step<k>/<net>/<tensor>", "step<k>/<actor|critic1|critic2>_adam/<exp_avg|
exp_avg_sq>/<tensor>" and "step<k>/{critic_loss,actor_loss,mean_q}".
"""
import sys

import torch
import torch.nn.functional as F

from ddpg_step_ref import Actor, Critic, load, polyak
from tensor_io import read_tensors, write_tensors

torch.set_default_dtype(torch.float64)


def adam_state(out, prefix, net, opt):
    for tname, param in net.named_parameters():
        state = opt.state.get(param)
        zero = torch.zeros_like(param)
        out[prefix + "/exp_avg/" + tname] = (state["exp_avg"] if state else zero).detach().numpy().copy()
        out[prefix + "/exp_avg_sq/" + tname] = (state["exp_avg_sq"] if state else zero).detach().numpy().copy()


def main(in_path, out_path):
    t = read_tensors(in_path)
    (gamma, tau, actor_lr, critic_lr, critic_wd, batch_norm, obs_dim, actor_hidden, actor_head_hidden,
     critic_hidden, steps, policy_noise, noise_clip, policy_delay) = t["config"].tolist()
    bn = bool(batch_norm)
    obs_dim, steps, policy_delay = int(obs_dim), int(steps), int(policy_delay)
    nets = {}
    for name in ["actor", "actor_target"]:
        nets[name] = Actor(obs_dim, int(actor_hidden), int(actor_head_hidden), bn)
    for name in ["critic1", "critic1_target", "critic2", "critic2_target"]:
        nets[name] = Critic(obs_dim, 2, int(critic_hidden))
    for name, net in nets.items():
        load(net, t, "init/" + name + "/")
    actor, actor_t = nets["actor"], nets["actor_target"]
    q1, q1_t, q2, q2_t = nets["critic1"], nets["critic1_target"], nets["critic2"], nets["critic2_target"]
    actor_opt = torch.optim.Adam(actor.parameters(), lr=actor_lr)
    q1_opt = torch.optim.Adam(q1.parameters(), lr=critic_lr, weight_decay=critic_wd)
    q2_opt = torch.optim.Adam(q2.parameters(), lr=critic_lr, weight_decay=critic_wd)

    out = {}
    actor_loss_value = 0.0
    for k in range(steps):
        b = {f: torch.tensor(t["batch%d/%s" % (k, f)]) for f in ["obs", "action", "reward", "next_obs", "done", "z"]}
        actor_t.eval()
        with torch.no_grad():
            smoothing = (policy_noise * b["z"]).clamp(-noise_clip, noise_clip)
            a_next = (actor_t(b["next_obs"]) + smoothing).clamp(-1.0, 1.0)
            q_next = torch.min(q1_t(b["next_obs"], a_next), q2_t(b["next_obs"], a_next))
            y = b["reward"] + gamma * (1 - b["done"]) * q_next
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
        if (k + 1) % policy_delay == 0:
            actor.train()
            actor_loss = -q1(b["obs"], actor(b["obs"])).mean()
            actor_opt.zero_grad()
            actor_loss.backward()
            actor_opt.step()
            actor_loss_value = actor_loss.item()
            polyak(actor_t, actor, tau)
            polyak(q1_t, q1, tau)
            polyak(q2_t, q2, tau)

        p = "step%d/" % k
        out[p + "critic_loss"] = losses[0] + losses[1]
        out[p + "actor_loss"] = actor_loss_value
        out[p + "mean_q"] = mean_q
        for name, net in nets.items():
            for tname, value in net.state_dict().items():
                if not tname.endswith("num_batches_tracked"):
                    out[p + name + "/" + tname] = value.detach().numpy().copy()
        adam_state(out, p + "actor_adam", actor, actor_opt)
        adam_state(out, p + "critic1_adam", q1, q1_opt)
        adam_state(out, p + "critic2_adam", q2, q2_opt)
    write_tensors(out_path, out)


if __name__ == "__main__":
    if len(sys.argv) != 3:
        sys.exit("usage: td3_step_ref.py IN OUT")
    main(sys.argv[1], sys.argv[2])
