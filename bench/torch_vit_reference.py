#!/usr/bin/env python3
"""Same-machine reference for bench_clip: a ViT-B/16 image tower (open_clip's layout: conv
patch embedding, class token, ln_pre, 12 pre-norm blocks with 12-head attention and an exact-erf
GELU MLP, ln_post, projection to 512) in plain PyTorch with random weights, batch 8, float32.
open_clip itself is not installable here; this is the same arithmetic through the same
PyTorch kernels (nn.MultiheadAttention, nn.Linear, nn.LayerNorm).

Usage: python3 bench/torch_vit_reference.py [--threads 2] [--batch 8] [--seconds 20]
Needs Debian's python3-torch (+ libopenblas0-pthread for an optimised BLAS).
"""
import argparse, time
import torch
import torch.nn as nn


class Block(nn.Module):
    def __init__(self, d=768, heads=12, mlp=3072):
        super().__init__()
        self.ln_1 = nn.LayerNorm(d)
        self.attn = nn.MultiheadAttention(d, heads, batch_first=True)
        self.ln_2 = nn.LayerNorm(d)
        self.mlp = nn.Sequential(nn.Linear(d, mlp), nn.GELU(), nn.Linear(mlp, d))

    def forward(self, x):
        y = self.ln_1(x)
        x = x + self.attn(y, y, y, need_weights=False)[0]
        return x + self.mlp(self.ln_2(x))


class ViT(nn.Module):
    def __init__(self, d=768, layers=12, patch=16, size=224, out=512):
        super().__init__()
        self.conv1 = nn.Conv2d(3, d, patch, patch, bias=False)
        self.class_embedding = nn.Parameter(torch.randn(d) * 0.02)
        self.positional_embedding = nn.Parameter(torch.randn((size // patch) ** 2 + 1, d) * 0.01)
        self.ln_pre = nn.LayerNorm(d)
        self.blocks = nn.ModuleList([Block(d) for _ in range(layers)])
        self.ln_post = nn.LayerNorm(d)
        self.proj = nn.Parameter(torch.randn(d, out) * d ** -0.5)

    def forward(self, img):
        x = self.conv1(img).flatten(2).transpose(1, 2)
        x = torch.cat([self.class_embedding.expand(x.shape[0], 1, -1), x], 1) + self.positional_embedding
        x = self.ln_pre(x)
        for b in self.blocks:
            x = b(x)
        return self.ln_post(x[:, 0]) @ self.proj


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--batch", type=int, default=8)
    ap.add_argument("--seconds", type=float, default=20)
    a = ap.parse_args()
    torch.manual_seed(0)
    torch.set_num_threads(a.threads)
    m = ViT().eval()
    x = torch.randn(a.batch, 3, 224, 224)
    with torch.inference_mode():
        m(x)  # warm-up
        n, t0 = 0, time.perf_counter()
        while time.perf_counter() - t0 < a.seconds:
            m(x)
            n += a.batch
        dt = time.perf_counter() - t0
    blas = [l.strip() for l in torch.__config__.show().splitlines() if "BLAS" in l]
    print(f"torch {torch.__version__}, {a.threads} threads, batch {a.batch}: {n / dt:.2f} images/s "
          f"({n} images in {dt:.1f} s); {'; '.join(blas) or 'BLAS: ?'}")


if __name__ == "__main__":
    main()
