#!/usr/bin/python3
"""The PyTorch peer of one radiance-field training step (bench/step_benchmark.sh runs it beside
build/bench/bench_step so that the ratio is measured in one run).

The same arithmetic as pcl_spnerf's default radiance step (pcl_spnerf/src/field/): a 16-level
hash grid (2 features, 2^19 entries, resolutions 16..1024, dense levels where (N+1)^3 <= 2^19,
instant-ngp's hash otherwise, trilinear, init U(-1e-4, 1e-4)), the density MLP 32-64-16 (ReLU,
sigma = trunc_exp(out_0)), degree-4 SH of the direction, the colour MLP 32-64-64-3 (ReLU,
sigmoid), volume rendering over a random background, MSE, backward, Adam (betas 0.9 / 0.99,
eps 1e-15, lr 1e-2, L2 1e-6 on the MLP weights) over all ~11.4 M parameters, zero_grad.
Samples are contiguous along each ray (step sqrt(3)/512) from a random start, like marched
samples; the sample count per ray comes from the C++ run (--samples-per-ray).

Needs Debian's python3-torch (apt-get install python3-torch); run with /usr/bin/python3.
"""
import argparse
import json
import math
import statistics
import sys
import time

import torch


class TruncExp(torch.autograd.Function):
    @staticmethod
    def forward(ctx, x):
        ctx.save_for_backward(x)
        return torch.exp(x)

    @staticmethod
    def backward(ctx, g):
        (x,) = ctx.saved_tensors
        return g * torch.exp(x.clamp(-15, 15))


class HashGrid(torch.nn.Module):
    def __init__(self, levels=16, feats=2, log2_t=19, n_min=16, n_max=1024, seed=1337):
        super().__init__()
        b = math.exp((math.log(n_max) - math.log(n_min)) / (levels - 1))
        t = 1 << log2_t
        self.res, self.dense, self.sizes, offsets = [], [], [], []
        off = 0
        for l in range(levels):
            r = max(1, int(math.floor(n_min * b ** l + 1e-9)))
            v = (r + 1) ** 3
            self.res.append(r)
            self.dense.append(v <= t)
            self.sizes.append(min(v, t))
            offsets.append(off)
            off += min(v, t)
        self.offsets = offsets
        self.mask = t - 1
        self.feats = feats
        g = torch.Generator().manual_seed(seed)
        self.table = torch.nn.Parameter((torch.rand(off, feats, generator=g) * 2 - 1) * 1e-4)
        corners = torch.tensor([[k & 1, (k >> 1) & 1, (k >> 2) & 1] for k in range(8)], dtype=torch.int64)
        self.register_buffer("corners", corners)

    def forward(self, x):  # x: N x 3 in [0,1]
        n = x.shape[0]
        outs_idx, outs_w = [], []
        for l, r in enumerate(self.res):
            p = x.clamp(0, 1) * r
            c = torch.floor(p).clamp(0, r - 1)
            f = p - c
            ci = c.to(torch.int64)
            v = ci[:, None, :] + self.corners[None, :, :]  # N x 8 x 3
            if self.dense[l]:
                s = r + 1
                idx = v[..., 0] + s * (v[..., 1] + s * v[..., 2])
            else:
                idx = (v[..., 0] ^ (v[..., 1] * 2654435761) ^ (v[..., 2] * 805459861)) & self.mask
            w = torch.where(self.corners[None, :, :].bool(), f[:, None, :], 1 - f[:, None, :]).prod(-1)  # N x 8
            outs_idx.append(idx + self.offsets[l])
            outs_w.append(w)
        idx = torch.stack(outs_idx, 1)  # N x L x 8
        w = torch.stack(outs_w, 1)  # N x L x 8
        e = self.table[idx.reshape(-1)].reshape(n, len(self.res), 8, self.feats)
        return (w[..., None] * e).sum(2).reshape(n, -1)  # N x (L F), level-major


def sh4(d):
    x, y, z = d[:, 0], d[:, 1], d[:, 2]
    xx, yy, zz, xy, yz, xz = x * x, y * y, z * z, x * y, y * z, x * z
    return torch.stack([
        torch.full_like(x, 0.28209479177387814),
        -0.48860251190291987 * y, 0.48860251190291987 * z, -0.48860251190291987 * x,
        1.0925484305920792 * xy, -1.0925484305920792 * yz, 0.94617469575755997 * zz - 0.31539156525251999,
        -1.0925484305920792 * xz, 0.54627421529603959 * (xx - yy),
        0.59004358992664352 * y * (-3.0 * xx + yy), 2.8906114426405538 * xy * z,
        0.45704579946446572 * y * (1.0 - 5.0 * zz), 0.3731763325901154 * z * (5.0 * zz - 3.0),
        0.45704579946446572 * x * (1.0 - 5.0 * zz), 1.4453057213202769 * z * (xx - yy),
        0.59004358992664352 * x * (-xx + 3.0 * yy)], 1)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--rays", type=int, default=4096)
    ap.add_argument("--samples-per-ray", type=float, default=32.0)
    ap.add_argument("--warmup", type=int, default=2)
    ap.add_argument("--steps", type=int, default=6)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--json", default="")
    a = ap.parse_args()
    torch.set_num_threads(a.threads)
    torch.manual_seed(a.seed)
    R, S = a.rays, max(1, int(round(a.samples_per_ray)))
    dt = math.sqrt(3.0) / 512.0

    grid = HashGrid()
    dens = torch.nn.Sequential(torch.nn.Linear(32, 64), torch.nn.ReLU(), torch.nn.Linear(64, 16))
    col = torch.nn.Sequential(torch.nn.Linear(32, 64), torch.nn.ReLU(), torch.nn.Linear(64, 64), torch.nn.ReLU(),
                              torch.nn.Linear(64, 3))
    weights = [m.weight for m in list(dens) + list(col) if isinstance(m, torch.nn.Linear)]
    biases = [m.bias for m in list(dens) + list(col) if isinstance(m, torch.nn.Linear)]
    opt = torch.optim.Adam([{"params": [grid.table], "weight_decay": 0.0},
                            {"params": weights, "weight_decay": 1e-6},
                            {"params": biases, "weight_decay": 0.0}], lr=1e-2, betas=(0.9, 0.99), eps=1e-15)
    n_params = sum(p.numel() for p in [grid.table] + weights + biases)

    def step():
        o = torch.rand(R, 3) * 0.6 + 0.2
        d = torch.nn.functional.normalize(torch.randn(R, 3), dim=1)
        t = (torch.arange(S, dtype=torch.float32)[None, :] + torch.rand(R, 1)) * dt  # R x S
        x = (o[:, None, :] + t[..., None] * d[:, None, :]).reshape(-1, 3)
        dirs = d[:, None, :].expand(R, S, 3).reshape(-1, 3)
        target = torch.rand(R, 3)
        bg = torch.rand(R, 3)
        h = dens(grid(x))
        sigma = TruncExp.apply(h[:, 0]).reshape(R, S)
        rgb = torch.sigmoid(col(torch.cat([sh4(dirs), h], 1))).reshape(R, S, 3)
        tau = sigma * dt
        trans = torch.exp(-(torch.cumsum(tau, 1) - tau))
        w = trans * (1 - torch.exp(-tau))
        pred = (w[..., None] * rgb).sum(1) + (1 - w.sum(1, keepdim=True)) * bg
        loss = torch.mean((pred - target) ** 2)
        loss.backward()
        opt.step()
        opt.zero_grad(set_to_none=False)
        return float(loss)

    times = []
    for i in range(a.warmup + a.steps):
        t0 = time.perf_counter()
        step()
        dt_s = time.perf_counter() - t0
        if i >= a.warmup:
            times.append(dt_s)
    sec = statistics.median(times)
    res = {"peer": "pytorch " + torch.__version__, "threads": a.threads, "rays": R, "samples_per_ray": S,
           "samples_per_step": R * S, "params": n_params, "seconds_per_step": sec,
           "samples_per_second": R * S / sec, "all_seconds": times}
    print("torch_radiance_step: pytorch %s, %d threads, %d rays x %d samples, %d params: %.4f s/step, %.0f samples/s"
          % (torch.__version__, a.threads, R, S, n_params, sec, R * S / sec))
    if a.json:
        with open(a.json, "w") as f:
            json.dump(res, f, indent=2)
    return 0


if __name__ == "__main__":
    sys.exit(main())
