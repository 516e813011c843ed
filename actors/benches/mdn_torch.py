#!/usr/bin/env python3
"""The MDN of `actors/src/forward_model` in PyTorch, for the side-by-side table of
`actors/benches/mdn.rs`: the same network (7 -> 20 tanh -> 16 outputs: 4 mixing logits, 4 x 2
kernel-major means, 4 log sigmas of isotropic 2-D Gaussians), the same input standardisation,
the same NLL (log-softmax mixing weights, log-sum-exp over kernels), Adam with the same
hyper-parameters, minibatches of the same size (at the default batch of the whole set, the same
minibatch; only the order of the samples in it differs) and the same "keep the best epoch"
rule, started from the same initial weights on the same data. One thread.

Usage: mdn_torch.py INPUT.json   (written by the Rust bench; see `main` for its fields).
Prints one JSON object on stdout:
  torch, numpy, threads: versions and intra-op threads;
  standardisation_max_diff: largest |ours - Rust's| over the input mean and scale;
  f64, f32: per dtype, train_s (seconds per training, each run), final_nll, last_nll (NLL of
    the last epoch's parameters), nll_per_epoch (the mean NLL of each epoch, before its
    step, as `TrainReport::nll_per_epoch`);
  g_ns, jacrev_ns: ns per call of g(mu) (no grad) and of torch.func.jacrev(g)(mu), each call
    timed on its own after a warm-up;
  jacobians, kernels, means: jacrev's dg/dmu (2 x 7), i* and g(mu) at each of `jac_points`.
"""
import json
import math
import sys
import time

import numpy as np
import torch

INPUTS, HIDDEN, KERNELS, OUTPUTS = 7, 20, 4, 2
LN_2PI = math.log(2.0 * math.pi)


def standardisation(x, min_std):
    """Mean and population standard deviation per joint; 1 for a joint that did not move."""
    mean = x.mean(0)
    std = ((x - mean) ** 2).mean(0).sqrt()
    scale = torch.where((std >= min_std) & (std > 0), std, torch.ones_like(std))
    return mean, scale


def network(weights, dtype):
    net = torch.nn.Sequential(
        torch.nn.Linear(INPUTS, HIDDEN), torch.nn.Tanh(), torch.nn.Linear(HIDDEN, 4 * KERNELS)
    ).to(dtype)
    with torch.no_grad():
        net[0].weight.copy_(torch.tensor(weights["w_hidden"], dtype=dtype))
        net[0].bias.copy_(torch.tensor(weights["b_hidden"], dtype=dtype))
        net[2].weight.copy_(torch.tensor(weights["w_out"], dtype=dtype))
        net[2].bias.copy_(torch.tensor(weights["b_out"], dtype=dtype))
    return net


def nll(o, y):
    """Per-sample -ln sum_i pi_i N(y; mean_i, sigma_i^2 I)."""
    log_pi = torch.log_softmax(o[:, :KERNELS], dim=1)
    means = o[:, KERNELS : KERNELS * (1 + OUTPUTS)].reshape(-1, KERNELS, OUTPUTS)
    log_sigma = o[:, KERNELS * (1 + OUTPUTS) :]
    r2 = ((y[:, None, :] - means) ** 2).sum(-1) * torch.exp(-2.0 * log_sigma)
    joint = log_pi - 0.5 * OUTPUTS * LN_2PI - OUTPUTS * log_sigma - 0.5 * r2
    return -torch.logsumexp(joint, dim=1)


def train(data, dtype, seed):
    """One training as `forward_model::fit` does it; returns (final NLL, last NLL, per epoch)."""
    cfg = data["config"]
    x = torch.tensor(data["inputs"], dtype=dtype)
    y = torch.tensor(data["targets"], dtype=dtype)
    mean, scale = standardisation(x, cfg["min_input_std"])
    z = (x - mean) / scale
    net = network(data["initial"], dtype)
    params = list(net.parameters())
    opt = torch.optim.Adam(
        params, lr=cfg["lr"], betas=(cfg["beta1"], cfg["beta2"]), eps=cfg["eps"]
    )
    gen = torch.Generator().manual_seed(seed)
    n = x.shape[0]
    per_epoch = []
    best, best_params = math.inf, None
    for _ in range(cfg["epochs"]):
        order = torch.randperm(n, generator=gen)
        before = [p.detach().clone() for p in params] if cfg["keep_best"] else None
        total = 0.0
        for batch in order.split(cfg["batch_size"]):
            opt.zero_grad(set_to_none=True)
            losses = nll(net(z[batch]), y[batch])
            losses.mean().backward()
            opt.step()
            total += losses.detach().sum().item()
        mean_nll = total / n
        if not math.isfinite(mean_nll):
            raise RuntimeError("training diverged")
        per_epoch.append(mean_nll)
        if before is not None and mean_nll < best:
            best, best_params = mean_nll, before
    with torch.no_grad():
        last = nll(net(z), y).mean().item()
        final = last
        if best_params is not None:
            for p, b in zip(params, best_params):
                p.copy_(b)
            b_nll = nll(net(z), y).mean().item()
            if b_nll < final or not math.isfinite(final):
                final = b_nll
    return final, last, per_epoch


def timed_trainings(data, dtype, runs):
    train(data, dtype, 0)  # warm-up
    times, result = [], None
    for r in range(runs):
        t0 = time.perf_counter()
        result = train(data, dtype, r)
        times.append(time.perf_counter() - t0)
    final, last, per_epoch = result
    return {"train_s": times, "final_nll": final, "last_nll": last, "nll_per_epoch": per_epoch}


def per_call_ns(f, args, warmup, calls):
    for i in range(warmup):
        f(args[i % len(args)])
    out = []
    for i in range(calls):
        a = args[i % len(args)]
        t0 = time.perf_counter_ns()
        f(a)
        out.append(time.perf_counter_ns() - t0)
    return out


def jacobians(data):
    dtype = torch.float64
    w = data["trained"]
    net = network(w, dtype)
    for p in net.parameters():
        p.requires_grad_(False)
    mean = torch.tensor(w["input_mean"], dtype=dtype)
    scale = torch.tensor(w["input_scale"], dtype=dtype)

    def outputs(mu):
        return net((mu - mean) / scale)

    def g(mu):
        o = outputs(mu)
        k = torch.argmax(o[:KERNELS])
        return o[KERNELS : KERNELS * (1 + OUTPUTS)].reshape(KERNELS, OUTPUTS)[k]

    jac = torch.func.jacrev(g)
    points = [torch.tensor(p, dtype=dtype) for p in data["jac_points"]]
    mus = [torch.tensor(p, dtype=dtype) for p in data["inputs"]]
    with torch.no_grad():
        g_ns = per_call_ns(g, mus, data["jac_warmup"], data["jac_calls"])
    jac_ns = per_call_ns(jac, mus, data["jac_warmup"], data["jac_calls"])
    with torch.no_grad():
        kernels = [int(torch.argmax(outputs(p)[:KERNELS])) for p in points]
        means = [g(p).tolist() for p in points]
    return {
        "g_ns": g_ns,
        "jacrev_ns": jac_ns,
        "jacobians": [jac(p).tolist() for p in points],
        "kernels": kernels,
        "means": means,
    }


def main():
    with open(sys.argv[1]) as f:
        data = json.load(f)
    torch.set_num_threads(1)
    torch.set_num_interop_threads(1)
    x = torch.tensor(data["inputs"], dtype=torch.float64)
    mean, scale = standardisation(x, data["config"]["min_input_std"])
    ours = torch.tensor(
        data["initial"]["input_mean"] + data["initial"]["input_scale"], dtype=torch.float64
    )
    std_diff = (torch.cat([mean, scale]) - ours).abs().max().item()
    f64 = timed_trainings(data, torch.float64, data["runs"])
    f32 = timed_trainings(data, torch.float32, data["runs"])
    out = {
        "torch": torch.__version__,
        "numpy": np.__version__,
        "threads": torch.get_num_threads(),
        "standardisation_max_diff": std_diff,
        "f64": f64,
        "f32": f32,
    }
    out.update(jacobians(data))
    json.dump(out, sys.stdout)


if __name__ == "__main__":
    main()
