#!/usr/bin/python3
"""The PyTorch reference's throughput on the same model and inputs as ins_bench.

Usage: torch_bench.py MODEL.safetensors INPUTS.f32 N THREADS SECONDS

INPUTS.f32 (written by ins_bench): little-endian float32 bones [2,J,3,4], deformed points
[N,3] (all N for the query pass; two frames of N/2 for a training step), canonical points
[N,3], labels [N]. Prints one CSV line: query_pts_s,valid_rate,repose_pts_s,train_pts_s
The passes follow SPEC 1 as tests/reference/ins_reference.py builds them (float32, batched
over all points and candidates as PyTorch code would be written).
"""
import json
import os
import sys
import time

import numpy as np
import torch

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "tests", "reference"))
import ins_reference as R  # noqa: E402

BLEND = 5.0


def pin_inverse(ref, name, y, z):
    """H^-1: the coupling layers undone in reverse order."""
    sp, emb = ref.softplus(1.0), ref.sine(ref.cfg["embed_omega"])
    depth = ref.cfg["map_layers"] + 1
    x = y
    for l in reversed(range(ref.cfg["pin_layers"])):
        axis = (l // 2) % 3
        a, b = (axis + 1) % 3, (axis + 2) % 3
        cols = [x[:, 0], x[:, 1], x[:, 2]]
        if l % 2 == 0:
            e = ref.mlp(f"{name}.{l}.embed", 1, x[:, axis:axis + 1], emb, emb)
            g = ref.mlp(f"{name}.{l}.map_r", depth, e, sp, None, z)[:, 0]
            t = ref.mlp(f"{name}.{l}.map_t", depth, e, sp, None, z)
            c, s = torch.cos(g), torch.sin(g)
            xa, xb = x[:, a] - t[:, 0], x[:, b] - t[:, 1]
            cols[a], cols[b] = c * xa + s * xb, -s * xa + c * xb
        else:
            e = ref.mlp(f"{name}.{l}.embed", 1, torch.stack([x[:, a], x[:, b]], 1), emb, emb)
            cols[axis] = x[:, axis] - ref.mlp(f"{name}.{l}.map_t", depth, e, sp, None, z)[:, 0]
        x = torch.stack(cols, dim=1)
    return x


def candidates(ref, bones, xp, init, tol=1e-5, iters=50):
    """Roots of LBS(q) = x' from each init bone: q [n*K,3], valid [n*K], Broyden steps."""
    K, n = len(init), xp.shape[0]
    binv_R = bones[init, :, :3].transpose(1, 2)
    q0 = torch.einsum("kij,nkj->nki", binv_R, xp[:, None, :] - bones[init, :, 3][None])
    target = xp.repeat_interleave(K, 0)
    q, valid, _ = R.broyden(ref, bones, target, q0.reshape(-1, 3).clone(), tol, iters)
    return q, valid, target


def query(ref, bones, xd):
    with torch.no_grad():
        z = ref.pose_code(bones)
        xp = ref.pin("pin_d", xd, z)
        q, valid, _ = candidates(ref, bones, xp, list(range(ref.J)))
        s = torch.full((q.shape[0],), R.NO_ROOT_LOGIT)
        s[valid] = ref.occupancy(ref.pin("pin_c", q[valid], z), z)
        return s.reshape(xd.shape[0], -1).max(1).values, valid


def repose(ref, bones, xc):
    with torch.no_grad():
        z = ref.pose_code(bones)
        q = pin_inverse(ref, "pin_c", xc, z)
        xp, _ = ref.lbs(q, bones)
        return pin_inverse(ref, "pin_d", xp, z)


def train_step(ref, opt, bones2, xd, labels, init):
    opt.zero_grad()
    n = xd.shape[0] // 2
    loss = 0
    for f in range(2):
        bones, x, y = bones2[f], xd[f * n:(f + 1) * n], labels[f * n:(f + 1) * n]
        z = ref.pose_code(bones)
        xp = ref.pin("pin_d", x, z)
        qs, valid, target = candidates(ref, bones, xp.detach(), init)
        K = len(init)
        # implicit function theorem at the roots: dq/dx' = J^-1, dq/dsigma = -J^-1 dLBS/dsigma
        qv = qs[valid]
        Jinv = torch.linalg.inv(R.lbs_jacobian(ref, qv, bones))
        xp_rep = xp.repeat_interleave(K, 0)[valid]
        lbs_q, _ = ref.lbs(qv, bones)
        q = qv - (Jinv @ (lbs_q - xp_rep).unsqueeze(2)).squeeze(2)
        s = ref.occupancy(ref.pin("pin_c", q, z), z)
        full = torch.full((n * K,), -1e9)
        full = full.masked_scatter(valid, s)
        full = full.reshape(n, K)
        a = torch.softmax(BLEND * full, dim=1)
        logit = (a * torch.where(full > -1e8, full, torch.zeros_like(full))).sum(1)
        has = valid.reshape(n, K).any(1)
        logit = torch.where(has, logit, torch.full_like(logit, R.NO_ROOT_LOGIT))
        loss = loss + torch.nn.functional.binary_cross_entropy_with_logits(logit, y, reduction="sum")
    (loss / (2 * n)).backward()
    torch.nn.utils.clip_grad_norm_([p for g in opt.param_groups for p in g["params"]], ref.cfg["clip_norm"])
    opt.step()


def rate(fn, n, seconds):
    reps, t0 = 0, time.perf_counter()
    while True:
        fn()
        reps += 1
        if time.perf_counter() - t0 >= seconds:
            return reps * n / (time.perf_counter() - t0)


def main(argv):
    if len(argv) != 6:
        sys.exit(__doc__)
    model, inputs, n, threads, seconds = argv[1], argv[2], int(argv[3]), int(argv[4]), float(argv[5])
    torch.set_num_threads(threads)
    arrays, meta = R.read_safetensors(model)
    cfg = json.loads(meta["config"])
    ref = R.Reference(cfg, arrays, torch.float32)
    J = cfg["n_bones"]
    raw = np.fromfile(inputs, dtype="<f4")
    sizes = [2 * J * 12, n * 3, n * 3, n]
    parts = np.split(raw, np.cumsum(sizes)[:-1])
    bones2 = torch.tensor(parts[0].reshape(2, J, 3, 4))
    xd = torch.tensor(parts[1].reshape(n, 3))
    xc = torch.tensor(parts[2].reshape(n, 3))
    labels = torch.tensor(parts[3])

    _, valid = query(ref, bones2[0], xd)
    q_pps = rate(lambda: query(ref, bones2[0], xd), n, seconds)
    r_pps = rate(lambda: repose(ref, bones2[0], xc), n, seconds)
    K = cfg["train_init_bones"]
    init = [k * J // K for k in range(K)]
    groups = [{"params": [p for name, p in ref.p.items() if name.startswith("pin_")], "lr": cfg["lr_pin"]},
              {"params": [p for name, p in ref.p.items() if not name.startswith("pin_")], "lr": cfg["lr_rest"]}]
    opt = torch.optim.Adam([g for g in groups if g["params"]])
    t_pps = rate(lambda: train_step(ref, opt, bones2, xd, labels, init), n, seconds)
    print(f"{q_pps:.0f},{float(valid.float().mean()):.3f},{r_pps:.0f},{t_pps:.0f}")


if __name__ == "__main__":
    main(sys.argv)
