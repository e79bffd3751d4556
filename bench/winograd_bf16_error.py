#!/usr/bin/env python3
# The accuracy cost of Winograd with bf16 operands, against the bf16 direct convolution: F(4x4, 3x3)
# (fp32's algorithm, winograd_conv.hpp) and F(2x2, 3x3) (the bf16 one, the same file), with
# the transformed operands V and U rounded to bf16 and exact accumulation, as a vdpbf16ps GEMM does
# it; the direct convolution with its weights rounded to bf16 (its inputs, like every operator's,
# are bf16 activations already). One 4x4 output tile (four 2x2 tiles for F(2x2)), post-ReLU inputs,
# Kaiming weights; the largest error over the largest output, median of 20 draws per channel count.
#   /usr/bin/python3 bench/winograd_bf16_error.py    (numpy only; prints one line per Cin)
import numpy as np

BT4 = np.array([[4, 0, -5, 0, 1, 0], [0, -4, -4, 1, 1, 0], [0, 4, -4, -1, 1, 0], [0, -2, -1, 2, 1, 0],
                [0, 2, -1, -2, 1, 0], [0, 4, 0, -5, 0, 1]], dtype=np.float64)
G4 = np.array([[1 / 4, 0, 0], [-1 / 6, -1 / 6, -1 / 6], [-1 / 6, 1 / 6, -1 / 6], [1 / 24, 1 / 12, 1 / 6],
               [1 / 24, -1 / 12, 1 / 6], [0, 0, 1]])
AT4 = np.array([[1, 1, 1, 1, 1, 0], [0, 1, -1, 2, -2, 0], [0, 1, 1, 4, 4, 0], [0, 1, -1, 8, -8, 1]], dtype=np.float64)
BT2 = np.array([[1, 0, -1, 0], [0, 1, 1, 0], [0, -1, 1, 0], [0, 1, 0, -1]], dtype=np.float64)
G2 = np.array([[1, 0, 0], [.5, .5, .5], [.5, -.5, .5], [0, 0, 1]])
AT2 = np.array([[1, 1, 1, 0], [0, 1, -1, -1]], dtype=np.float64)


def bf16(x):
    x = np.asarray(x, dtype=np.float32)
    u = x.view(np.uint32).astype(np.uint64)
    r = ((u + 0x7fff + ((u >> 16) & 1)) >> 16) << 16
    return r.astype(np.uint32).view(np.float32).astype(np.float64)


def winograd(d, g, bt, gm, at):
    """Y = A^T [sum_c bf16(G g G^T) * bf16(B^T d B)] A for one tile."""
    u = bf16(np.einsum('ij,cjk,lk->cil', gm, g, gm))
    v = bf16(np.einsum('ij,cjk,lk->cil', bt, d, bt))
    return at @ (u * v).sum(0) @ at.T


rng = np.random.default_rng(0)
for cin in (64, 256, 512):
    direct, f2, f4 = [], [], []
    for _ in range(20):
        d = bf16(np.maximum(rng.standard_normal((cin, 6, 6)), 0))   # bf16 post-ReLU activations
        g = rng.standard_normal((cin, 3, 3)) * np.sqrt(2 / (9 * cin))
        ref = np.array([[(d[:, y:y + 3, x:x + 3] * g).sum() for x in range(4)] for y in range(4)])
        mag = np.abs(ref).max()
        gb = bf16(g)
        direct.append(np.abs(np.array([[(d[:, y:y + 3, x:x + 3] * gb).sum() for x in range(4)]
                                       for y in range(4)]) - ref).max() / mag)
        f4.append(np.abs(winograd(d, g, BT4, G4, AT4) - ref).max() / mag)
        y2 = np.zeros((4, 4))
        for ty in range(2):
            for tx in range(2):
                y2[2 * ty:2 * ty + 2, 2 * tx:2 * tx + 2] = winograd(d[:, 2 * ty:2 * ty + 4, 2 * tx:2 * tx + 4], g,
                                                                    BT2, G2, AT2)
        f2.append(np.abs(y2 - ref).max() / mag)
    print(f"Cin {cin}: bf16 direct rel err {np.median(direct):.2e}, bf16 winograd F(2x2) {np.median(f2):.2e}, "
          f"F(4x4) {np.median(f4):.2e}")
