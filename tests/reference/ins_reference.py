#!/usr/bin/python3
"""Independent PyTorch reference of the INS query pass and its gradients.

Usage: ins_reference.py DIR [PRESET ...]     (presets: default tiny and small)

DIR holds what dump_query wrote: model_<preset>.safetensors (an ins checkpoint) and
batch_<preset>.safetensors (a batch with the C library's query outputs, loss and every
parameter gradient). This script rebuilds the model from the checkpoint's config and
tensors (by name, from its own idea of the layout: a missing, extra or misshapen tensor is
a failure), recomputes the query pass (SPEC 1) and the loss gradient by autograd with the
implicit-function trick at the roots (SPEC 3), once in float32 and once in float64, and
compares everything with the C dump by the relative error ||a-b|| / max(||a||, ||b||):
below 1e-4 against both, for the logits, the valid candidates' roots and canonical points,
the loss and the gradient of every parameter tensor.

A gradient is a sum over points of terms of both signs, and now and then (a single bias
most of all) the sum comes out far smaller than its terms: then float32 rounding of the
terms sets its relative error, and no error in the code does. The natural scale of each
gradient is the root sum of squares of the gradients of groups of 25 points; a gradient
below a quarter of it is reported as a cancelled sum and measured against that quarter.
The table shows the plain relative error too.

Root finding is the reference's own: Broyden's method in float64 from every bone init
B_k^-1 x' (the SPEC's algorithm, which decides which candidates are valid), then Newton
steps with the full autograd Jacobian to machine precision. A candidate whose validity
differs from the C library's, or whose root is another one, is borderline convergence:
its point is left out of the value comparisons and counted (more than 1% fails). The loss
and gradients cannot leave a point out (the C gradient is a sum over all of them), so there
the reference takes the C library's set of valid candidates and finds each root itself.

Exit status: 0 when every comparison passes, 1 otherwise (2 on bad usage).
"""
import json
import math
import os
import struct
import sys
import time

import numpy as np
import torch
import torch.nn.functional as tf

REL_TOL = 1e-4          # relative error allowed, C (float32) against the reference
ROOT_AGREE = 1e-3       # two roots closer than this are the same root
MAX_EXCLUDED = 0.01     # fraction of points that may be left out as borderline
BLEND_WEIGHT = 5.0      # softmax weight of the training-time candidate blend
NO_ROOT_LOGIT = -20.0
SOFTPLUS_THRESHOLD = 20.0
DIVERGED = 1e4          # Broyden gives up on candidates this far out
GROUP = 25              # points per group for the natural scale of a gradient
CANCEL_FACTOR = 4.0     # a gradient under scale/4 is a cancelled sum: measured against that

DTYPES = {"F32": np.float32, "F64": np.float64, "I32": np.int32, "U8": np.uint8}


def read_safetensors(path):
    """(tensors as numpy arrays by name, metadata dict) of a safetensors file."""
    with open(path, "rb") as f:
        buf = f.read()
    if len(buf) < 8:
        raise ValueError(f"{path}: too short for a safetensors file")
    (hlen,) = struct.unpack("<Q", buf[:8])
    header = json.loads(buf[8:8 + hlen].decode("utf-8"))
    meta = header.pop("__metadata__", {})
    data = memoryview(buf)[8 + hlen:]
    out = {}
    for name, t in header.items():
        a, b = t["data_offsets"]
        dt = np.dtype(DTYPES[t["dtype"]]).newbyteorder("<")
        out[name] = np.frombuffer(data[a:b], dtype=dt).reshape(t["shape"]).copy()
    return out, meta


# ---- the model, rebuilt from the config ---------------------------------------------------

def expected_layout(cfg):
    """name -> shape of every parameter tensor the config implies, in the model's order."""
    J, P = cfg["n_bones"], cfg["pose_dim"]
    lay = {}

    def mlp(prefix, n_in, hidden, layers, n_out):
        for i in range(layers):
            li = n_in if i == 0 else hidden
            lo = n_out if i == layers - 1 else hidden
            lay[f"{prefix}.{i}.weight"] = (lo, li)
            lay[f"{prefix}.{i}.bias"] = (lo,)

    if cfg["pin_layers"] > 0 or cfg["occ_pose_cond"]:
        mlp("bone_encoder.bone", 9, cfg["bone_hidden"], cfg["bone_layers"], cfg["bone_feat"])
        mlp("bone_encoder.out", J * cfg["bone_feat"], 0, 1, P)
    for pin in ("pin_c", "pin_d"):
        for l in range(cfg["pin_layers"]):
            two_d = l % 2 == 0
            E = cfg["embed_dim"]
            mlp(f"{pin}.{l}.embed", 1 if two_d else 2, E, 1, E)
            if two_d:
                mlp(f"{pin}.{l}.map_r", E + P, cfg["map_hidden"], cfg["map_layers"] + 1, 1)
            mlp(f"{pin}.{l}.map_t", E + P, cfg["map_hidden"], cfg["map_layers"] + 1,
                2 if two_d else 1)
    if cfg["lbs_hidden"] > 0:
        mlp("lbs", 3, cfg["lbs_hidden"], cfg["lbs_layers"] + 1, J)
    mlp("occupancy", 3 + (P if cfg["occ_pose_cond"] else 0), cfg["occ_hidden"],
        cfg["occ_layers"] + 1, 1)
    return lay


class Reference:
    """The INS networks as plain functions of named parameter tensors."""

    def __init__(self, cfg, arrays, dtype):
        if cfg["lbs_hidden"] == 0:
            raise ValueError("the rigid (no-lbsnet) variant is not covered by this reference")
        self.cfg = cfg
        self.dtype = dtype
        self.J = cfg["n_bones"]
        self.p = {name: torch.tensor(arrays[name], dtype=dtype, requires_grad=True)
                  for name in expected_layout(cfg)}

    # -- building blocks
    def linear(self, prefix, x):
        return x @ self.p[prefix + ".weight"].t() + self.p[prefix + ".bias"]

    def mlp(self, prefix, layers, x, act, last_act, cond=None):
        """layers linear maps; act after each but the last, last_act after the last; cond (a
        vector, the pose code) is appended to every row of the first layer's input."""
        if cond is not None:
            x = torch.cat([x, cond.expand(x.shape[0], cond.shape[0])], dim=1)
        for i in range(layers):
            x = self.linear(f"{prefix}.{i}", x)
            a = last_act if i == layers - 1 else act
            if a is not None:
                x = a(x)
        return x

    @staticmethod
    def softplus(beta):
        return lambda x: tf.softplus(x, beta=beta, threshold=SOFTPLUS_THRESHOLD)

    @staticmethod
    def sine(omega):
        return lambda x: torch.sin(omega * x)

    # -- bone encoder: per-bone MLP on (rotation columns 0 and 1, translation), then linear
    def pose_code(self, bones):
        if not (self.cfg["pin_layers"] > 0 or self.cfg["occ_pose_cond"]):
            return None
        feat = torch.cat([bones[:, :, 0], bones[:, :, 1], bones[:, :, 3]], dim=1)  # [J, 9]
        sp = self.softplus(1.0)
        h = self.mlp("bone_encoder.bone", self.cfg["bone_layers"], feat, sp, sp)
        return self.mlp("bone_encoder.out", 1, h.reshape(1, -1), None, None)[0]

    # -- PIN: coupling layers, 2D (rotate + shift two axes) on even, 1D (shift) on odd layers
    def pin(self, name, x, z):
        sp, emb = self.softplus(1.0), self.sine(self.cfg["embed_omega"])
        depth = self.cfg["map_layers"] + 1
        for l in range(self.cfg["pin_layers"]):
            axis = (l // 2) % 3
            a, b = (axis + 1) % 3, (axis + 2) % 3
            cols = [x[:, 0], x[:, 1], x[:, 2]]
            if l % 2 == 0:
                e = self.mlp(f"{name}.{l}.embed", 1, x[:, axis:axis + 1], emb, emb)
                gamma = self.mlp(f"{name}.{l}.map_r", depth, e, sp, None, z)[:, 0]
                t = self.mlp(f"{name}.{l}.map_t", depth, e, sp, None, z)
                c, s = torch.cos(gamma), torch.sin(gamma)
                cols[a] = c * x[:, a] - s * x[:, b] + t[:, 0]
                cols[b] = s * x[:, a] + c * x[:, b] + t[:, 1]
            else:
                e = self.mlp(f"{name}.{l}.embed", 1, torch.stack([x[:, a], x[:, b]], 1), emb, emb)
                t = self.mlp(f"{name}.{l}.map_t", depth, e, sp, None, z)
                cols[axis] = x[:, axis] + t[:, 0]
            x = torch.stack(cols, dim=1)
        return x

    # -- LBS: w = softmax(scale * MLP(q)), LBS(q) = sum_b w_b (R_b q + t_b)
    def lbs(self, q, bones):
        logits = self.mlp("lbs", self.cfg["lbs_layers"] + 1, q, self.softplus(100.0), None)
        w = torch.softmax(self.cfg["lbs_softmax_scale"] * logits, dim=1)
        v = torch.einsum("bij,nj->nbi", bones[:, :, :3], q) + bones[:, :, 3]
        return (w.unsqueeze(2) * v).sum(dim=1), w

    def occupancy(self, xc, z):
        c = self.cfg
        act = self.sine(c["occ_omega"]) if c["occ_siren"] else self.softplus(100.0)
        return self.mlp("occupancy", c["occ_layers"] + 1, xc, act, None,
                        z if c["occ_pose_cond"] else None)[:, 0]


# ---- root finding (float64, no autograd graph kept) ---------------------------------------

def lbs_jacobian(ref, q, bones):
    """Full d LBS / d q [m, 3, 3] at q (rows of the batch are independent)."""
    with torch.enable_grad():
        qq = q.detach().clone().requires_grad_(True)
        y, _ = ref.lbs(qq, bones)
        rows = [torch.autograd.grad(y[:, i].sum(), qq, retain_graph=i < 2)[0] for i in range(3)]
    return torch.stack(rows, dim=1).detach()


@torch.no_grad()
def broyden(ref, bones, target, q, tol, max_iter):
    """Good Broyden from q, initial inverse Jacobian the blended rotation's inverse.
    Returns (q, valid, residual norm)."""
    g, w = ref.lbs(q, bones)
    g = g - target
    A = torch.einsum("nb,bij->nij", w, bones[:, :, :3])
    det = torch.linalg.det(A)
    alive = (det.abs() > 1e-12) & torch.isfinite(g).all(1)
    Jinv = torch.zeros_like(A)
    Jinv[alive] = torch.linalg.inv(A[alive])
    for _ in range(max_iter):
        act = torch.nonzero(alive & (g.norm(dim=1) >= tol)).flatten()
        if act.numel() == 0:
            break
        Ji, gi, qi = Jinv[act], g[act], q[act]
        qa = qi - (Ji @ gi.unsqueeze(2)).squeeze(2)
        ga, _ = ref.lbs(qa, bones)
        ga = ga - target[act]
        dq, dg = qa - qi, ga - gi
        Jdg = (Ji @ dg.unsqueeze(2)).squeeze(2)
        vT = (dq.unsqueeze(1) @ Ji).squeeze(1)
        den = (dq * Jdg).sum(1)
        den = den + torch.where(den >= 0, 1e-12, -1e-12)
        Jinv[act] = Ji + (dq - Jdg).unsqueeze(2) * vT.unsqueeze(1) / den[:, None, None]
        q[act], g[act] = qa, ga
        ok = torch.isfinite(qa).all(1) & torch.isfinite(ga).all(1) & (qa.norm(dim=1) <= DIVERGED)
        alive[act] = alive[act] & ok
    return q, alive & (g.norm(dim=1) < tol), g.norm(dim=1)


@torch.no_grad()
def newton_polish(ref, bones, target, q, steps=12):
    """Newton steps with the full Jacobian: roots to machine precision. (q, residual)."""
    for _ in range(steps):
        g, _ = ref.lbs(q, bones)
        g = g - target
        if g.numel() == 0 or g.norm(dim=1).max() < 1e-14:
            break
        J = lbs_jacobian(ref, q, bones)
        q = q - torch.linalg.solve(J, g.unsqueeze(2)).squeeze(2)
    g, _ = ref.lbs(q, bones)
    return q, (g - target).norm(dim=1)


# ---- the query pass and the loss ----------------------------------------------------------

def rel_err(a, b, floor=0.0):
    """||a-b|| / max(||a||, ||b||, floor)"""
    a = np.asarray(a, dtype=np.float64).ravel()
    b = np.asarray(b, dtype=np.float64).ravel()
    den = max(np.linalg.norm(a), np.linalg.norm(b), floor)
    if den == 0:
        return 0.0
    return float(np.linalg.norm(a - b) / den)


def run_reference(cfg, model_arrays, batch, dtype, ref64, c_valid, seeds):
    """The query pass (MAX) and the loss with its gradients, in dtype.

    Candidates: C's valid set (c_valid [F, N, K]); each root found by the reference, by
    Newton from seeds [F, N, K, 3] (the reference's own Broyden root where it agrees with C).
    Returns dict with logits_max, cand_q, cand_xc, cand_logit, loss, grads."""
    ref = Reference(cfg, model_arrays, dtype)
    F, N, K = c_valid.shape
    bones_all = torch.tensor(batch["bones"], dtype=dtype)
    pts_all = torch.tensor(batch["points"], dtype=dtype)
    labels = torch.tensor(batch["labels"], dtype=dtype)
    logits_blend, logits_max, cq, cxc, cs = [], [], [], [], []
    worst_residual = 0.0
    for f in range(F):
        bones = bones_all[f]
        z = ref.pose_code(bones)
        xp = ref.pin("pin_d", pts_all[f], z) if cfg["pin_layers"] > 0 else pts_all[f]
        valid = torch.tensor(c_valid[f].reshape(-1).astype(bool))
        idx = torch.nonzero(valid).flatten()
        owner = idx // K
        # the root of each valid candidate, in float64, for this run's x'
        target = xp.detach().double()[owner]
        b64 = bones.double()
        q64, res = newton_polish(ref64, b64, target,
                                 torch.tensor(seeds[f].reshape(-1, 3), dtype=torch.float64)[idx])
        if res.numel():
            worst_residual = max(worst_residual, float(res.max()))
        # implicit function trick: the value is q*, dq/dx' = J^-1, dq/dsigma = -J^-1 dLBS/dsigma
        # (J in this run's precision, as the C library has it in its own)
        q0 = q64.to(dtype)
        Jinv = torch.linalg.inv(lbs_jacobian(ref, q0, bones))
        lq, _ = ref.lbs(q0, bones)
        q = q0 - (Jinv @ (lq - xp[owner]).unsqueeze(2)).squeeze(2)
        xc = ref.pin("pin_c", q, z) if cfg["pin_layers"] > 0 else q
        s_valid = ref.occupancy(xc, z)
        s = torch.zeros(N * K, dtype=dtype).index_put((idx,), s_valid).reshape(N, K)
        vm = valid.reshape(N, K)
        has = vm.any(1)
        # evaluation: max over the valid candidates
        smax = torch.where(vm, s, torch.full_like(s, -math.inf)).max(1).values
        logits_max.append(torch.where(has, smax, torch.full_like(smax, NO_ROOT_LOGIT)).detach())
        # training: softmax(5 s) blend of the valid candidates' logits
        mx = torch.where(has, smax, torch.zeros_like(smax)).detach()
        d = torch.where(vm, s - mx[:, None], torch.full_like(s, -math.inf))
        a = torch.exp(BLEND_WEIGHT * d)
        a = a / a.sum(1, keepdim=True).clamp_min(1e-30)
        blend = (a * torch.where(vm, s, torch.zeros_like(s))).sum(1)
        logits_blend.append(torch.where(has, blend, torch.full_like(blend, NO_ROOT_LOGIT)))
        qf = torch.zeros(N * K, 3, dtype=torch.float64)
        qf[idx] = q64
        xf = torch.zeros(N * K, 3, dtype=dtype)
        xf[idx] = xc.detach()
        sf = torch.full((N * K,), NO_ROOT_LOGIT, dtype=dtype)
        sf[idx] = s_valid.detach()
        cq.append(qf.reshape(N, K, 3).numpy())
        cxc.append(xf.reshape(N, K, 3).numpy())
        cs.append(sf.reshape(N, K).numpy())
    logit = torch.stack(logits_blend)
    loss = tf.binary_cross_entropy_with_logits(logit, labels, reduction="mean")
    loss.backward()
    grads = {name: (t.grad if t.grad is not None else torch.zeros_like(t)).detach().numpy()
             for name, t in ref.p.items()}
    return {"logits_max": torch.stack(logits_max).numpy(), "cand_q": np.stack(cq),
            "cand_xc": np.stack(cxc), "cand_logit": np.stack(cs), "loss": float(loss),
            "grads": grads, "worst_residual": worst_residual}


def check_preset(directory, preset):
    t0 = time.time()
    model_path = os.path.join(directory, f"model_{preset}.safetensors")
    batch_path = os.path.join(directory, f"batch_{preset}.safetensors")
    model_arrays, model_meta = read_safetensors(model_path)
    batch, batch_meta = read_safetensors(batch_path)
    cfg = json.loads(model_meta["config"])
    tol = float(batch_meta.get("tol", "1e-5"))
    max_iter = int(batch_meta.get("max_iter", "50"))
    failures = []

    # the checkpoint holds exactly the tensors the config implies
    layout = expected_layout(cfg)
    stored = {n: a.shape for n, a in model_arrays.items()
              if not n.startswith(("adam_m.", "adam_v.", "skeleton."))}
    for n, shape in layout.items():
        if n not in stored:
            failures.append(f"checkpoint lacks tensor {n}")
        elif tuple(stored[n]) != tuple(shape):
            failures.append(f"tensor {n} has shape {stored[n]}, expected {shape}")
        if "grad." + n not in batch:
            failures.append(f"batch lacks gradient grad.{n}")
    for n in stored:
        if n not in layout:
            failures.append(f"checkpoint has unexpected tensor {n}")
    if failures:
        return failures, t0

    c_valid = batch["cand_valid"].astype(bool)
    F, N, K = c_valid.shape
    c_q = batch["cand_q"].astype(np.float64)
    # the loss pass found the same candidates as the query pass (whose set the reference uses)
    if batch_meta.get("loss_valid") != batch_meta.get("query_valid"):
        failures.append(f"the C loss pass found {batch_meta.get('loss_valid')} valid candidates, "
                        f"the query pass {batch_meta.get('query_valid')}")

    # the reference's own roots: float64 Broyden from every bone init, then Newton
    ref64 = Reference(cfg, model_arrays, torch.float64)
    r_valid = np.zeros_like(c_valid)
    r_q = np.zeros((F, N, K, 3))
    with torch.no_grad():
        for f in range(F):
            bones = torch.tensor(batch["bones"][f], dtype=torch.float64)
            z = ref64.pose_code(bones)
            x = torch.tensor(batch["points"][f], dtype=torch.float64)
            xp = ref64.pin("pin_d", x, z) if cfg["pin_layers"] > 0 else x
            R, t = bones[:, :, :3], bones[:, :, 3]
            # B_k^-1 x' = R_k^T (x' - t_k), for every point and init bone k
            q0 = torch.einsum("kji,nkj->nki", R, xp[:, None, :] - t[None]).reshape(-1, 3)
            target = xp.repeat_interleave(K, dim=0)
            q, valid, _ = broyden(ref64, bones, target, q0.clone(), tol, max_iter)
            idx = torch.nonzero(valid).flatten()
            qp, res = newton_polish(ref64, bones, target[idx], q[idx])
            ok = torch.zeros_like(valid)
            ok[idx] = res < 1e-9
            q[idx] = qp
            r_valid[f] = ok.reshape(N, K).numpy()
            r_q[f] = q.reshape(N, K, 3).numpy()
    validity_differs = r_valid != c_valid
    both = r_valid & c_valid
    other_root = both & (np.linalg.norm(r_q - c_q, axis=3) > ROOT_AGREE)
    bad_cand = validity_differs | other_root
    excluded = bad_cand.any(axis=2)  # [F, N]
    n_excl = int(excluded.sum())
    seeds = np.where((both & ~other_root)[..., None], r_q, c_q)
    distinct = 0
    for f in range(F):
        for i in range(N):
            qs = r_q[f, i][r_valid[f, i]]
            if len(qs):
                distinct += len(np.unique(np.round(qs, 6), axis=0))

    runs = {}
    for label, dt in (("float32", torch.float32), ("float64", torch.float64)):
        runs[label] = run_reference(cfg, model_arrays, batch, dt, ref64, c_valid, seeds)

    # The natural scale of each gradient: the loss split into groups of points, the root sum
    # of squares of the groups' gradients. A sum of terms of both signs can come out far
    # smaller than its terms (a single bias most of all), and then float32 rounding of the
    # terms, not any error, sets its relative error; against this scale it does not.
    scale = {n: 0.0 for n in layout}
    total = {n: 0.0 for n in layout}
    for f in range(F):
        for start in range(0, N, GROUP):
            sl = slice(start, min(start + GROUP, N))
            sub = {"bones": batch["bones"][f:f + 1], "points": batch["points"][f:f + 1, sl],
                   "labels": batch["labels"][f:f + 1, sl]}
            out = run_reference(cfg, model_arrays, sub, torch.float64, ref64,
                                c_valid[f:f + 1, sl], seeds[f:f + 1, sl])
            w = (sl.stop - sl.start) / (F * N)
            for n in layout:
                scale[n] += float(np.sum((w * out["grads"][n]) ** 2))
                total[n] = total[n] + w * out["grads"][n]
    for n in layout:
        scale[n] = math.sqrt(scale[n])
        if rel_err(total[n], runs["float64"]["grads"][n]) > 1e-9:
            failures.append(f"reference: the groups' gradients of {n} do not add up")

    keep = ~excluded
    kc = c_valid & keep[..., None]
    rows = [("logits (MAX)", batch["logits"][keep], lambda r: r["logits_max"][keep], 0.0),
            ("cand_logit", batch["cand_logit"][kc], lambda r: r["cand_logit"][kc], 0.0),
            ("cand_q", c_q[kc], lambda r: r["cand_q"][kc], 0.0),
            ("cand_xc", batch["cand_xc"][kc], lambda r: r["cand_xc"][kc], 0.0),
            ("loss (BLEND)", batch["loss"], lambda r: np.array([r["loss"]]), 0.0)]
    for n in layout:
        rows.append(("grad." + n, batch["grad." + n], lambda r, n=n: r["grads"][n], scale[n]))

    print(f"== preset {preset}: {sum(int(np.prod(s)) for s in layout.values())} parameters "
          f"in {len(layout)} tensors; {F} frames x {N} points x {K} inits")
    print(f"   candidates valid: C {int(c_valid.sum())}, reference {int(r_valid.sum())}; "
          f"validity differs for {int(validity_differs.sum())}, another root for "
          f"{int(other_root.sum())}; {distinct} distinct roots; points without a root: C "
          f"{int((~c_valid.any(2)).sum())}")
    print(f"   points excluded as borderline: {n_excl} of {F * N}; worst root residual "
          f"{max(r['worst_residual'] for r in runs.values()):.2e}")
    print(f"   {'quantity':<34}{'size':>7}{'|C|':>11}{'scale':>11}{'C vs f32':>11}"
          f"{'C vs f64':>11}{'f32 vs f64':>11}{'plain f64':>11}")
    worst = {"float32": 0.0, "float64": 0.0}
    worst_plain = 0.0
    n_cancel = 0
    for name, cval, get, sc in rows:
        c = np.ravel(cval).astype(np.float64)
        r32, r64 = np.ravel(get(runs["float32"])), np.ravel(get(runs["float64"]))
        floor = sc / CANCEL_FACTOR  # 0 for values: plain relative error
        e32, e64, e3264 = rel_err(c, r32, floor), rel_err(c, r64, floor), rel_err(r32, r64, floor)
        cancelled = floor > max(np.linalg.norm(c), np.linalg.norm(r64))
        n_cancel += cancelled
        flag = "  (cancelled)" if cancelled else ""
        for lbl, e in (("float32", e32), ("float64", e64)):
            worst[lbl] = max(worst[lbl], e)
            if not (e < REL_TOL):
                flag += "  FAIL"
                failures.append(f"{name}: relative error {e:.2e} against the {lbl} reference")
        worst_plain = max(worst_plain, rel_err(c, r64))
        sc_text = f"{sc:>11.3e}" if sc > 0 else f"{'':>11}"
        print(f"   {name:<34}{c.size:>7}{np.linalg.norm(c):>11.3e}{sc_text}"
              f"{e32:>11.2e}{e64:>11.2e}{e3264:>11.2e}{rel_err(c, r64):>11.2e}{flag}")
    print(f"   worst relative error: {worst['float32']:.2e} (float32 reference), "
          f"{worst['float64']:.2e} (float64 reference), tolerance {REL_TOL:g}; {n_cancel} "
          f"gradients were cancelled sums, measured against scale/{CANCEL_FACTOR:g}; worst "
          f"plain ||a-b||/max(||a||,||b||) against float64: {worst_plain:.2e}")
    worst_residual = max(r["worst_residual"] for r in runs.values())
    if not worst_residual < 1e-9:
        failures.append(f"a candidate the C library calls valid is no root: Newton from it "
                        f"leaves a residual {worst_residual:.2e}")
    if n_excl > MAX_EXCLUDED * F * N:
        failures.append(f"{n_excl} of {F * N} points excluded as borderline (more than "
                        f"{MAX_EXCLUDED:.0%})")
    if int(keep.sum()) == 0 or int(kc.sum()) == 0:
        failures.append("nothing left to compare")
    return failures, t0


def main(argv):
    if len(argv) < 2:
        print(__doc__.strip().splitlines()[2], file=sys.stderr)
        return 2
    directory, presets = argv[1], argv[2:] or ["tiny", "small"]
    all_failures = []
    for preset in presets:
        try:
            failures, t0 = check_preset(directory, preset)
        except (OSError, KeyError, ValueError) as e:
            print(f"ins_reference: {preset}: cannot read the dump: {e}", file=sys.stderr)
            return 1
        print(f"   {preset}: {'FAIL' if failures else 'ok'} ({time.time() - t0:.1f} s)")
        all_failures += [f"{preset}: {m}" for m in failures]
    for m in all_failures:
        print("FAIL", m)
    print("ins_reference: " + ("FAILED" if all_failures else "all comparisons passed"))
    return 1 if all_failures else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
