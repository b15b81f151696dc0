#!/usr/bin/python3
"""Independent PyTorch reference of the INS query pass and its gradients.

Usage: ins_reference.py DIR [NAME ...]     (default: tiny small snarf-tiny)

DIR holds what dump_query wrote: model_<name>.safetensors (an ins checkpoint) and
batch_<name>.safetensors (a batch with the C library's query and repose outputs, loss and
every parameter gradient). This script rebuilds the model from the checkpoint's config and
tensors (by name, from its own idea of the layout: a missing, extra or misshapen tensor is
a failure), recomputes the query pass (SPEC 1), the repose pass and the loss gradient by
autograd with the implicit-function trick at the roots (SPEC 3), once in float32 and once in
float64, and compares everything with the C dump by the relative error
||a-b|| / max(||a||, ||b||): below 1e-4 against both, for the logits, the valid candidates'
roots and canonical points, the reposed points, the loss and the gradient of every
parameter tensor.

What the reference rebuilds, each from its definition (not from the C code's factoring):
- MLPs with optional weight normalisation (W = g v / |v| per output row, PyTorch's
  weight_norm with dim 0), a skip layer (input [previous output, MLP input] / sqrt 2, the
  layer before it giving hidden - d_in outputs) and the pose code entering at any layer
  as its last inputs (also scaled by 1/sqrt 2 at the skip layer);
- the pose feature: per bone R_parent^T R_bone, its first two columns minus the
  identity's (the root's zero), through the per-bone MLP (or, with no per-bone layers,
  straight into the linear map to the pose code);
- model coordinates: canonical x_m = k (x - c) (skeleton.normalization = c, k), deformed
  points through S B_0^-1, bones S B_0^-1 B_b S^-1; candidates' roots and canonical points
  compared in the user's canonical coordinates (and the roots in the model's too), reposed
  points in the world (and in the root's model frame);
- SNARF's training blend: p_k = sigmoid(s_k), a = softmax(5 p) over the valid candidates,
  p = sum a_k p_k clamped to [eps, 1 - eps] (eps = 2^-23), logit = log(p / (1 - p));
- the implicit gradient u = J^-T g capped at |u| <= 10 |g|.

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
BLEND_WEIGHT = 5.0      # softmax weight of the training-time candidate blend (SNARF's)
BLEND_EPS = 1.1920929e-7  # the blend's probability is clamped to [eps, 1 - eps]
IMPLICIT_CAP = 10.0     # |u| <= 10 |g| for the implicit gradient u = J^-T g
BONE_FEATURES = 6       # per bone: two columns of its rotation relative to its parent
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

def mlp_specs(cfg):
    """prefix -> dict(n_in, hidden, layers, n_out, cond, cond_layer, skip, wn) of every MLP the
    config implies, in the model's order. n_in: the per-row inputs; cond: the width of the
    per-call vector (the pose code) entering layer cond_layer; skip > 0: that layer takes
    the MLP input again; wn: weight normalisation."""
    J, P = cfg["n_bones"], cfg["pose_dim"]
    specs = {}

    def mlp(prefix, n_in, hidden, layers, n_out, cond=0, cond_layer=0, skip=0, wn=False):
        specs[prefix] = dict(n_in=n_in, hidden=hidden, layers=layers, n_out=n_out, cond=cond,
                             cond_layer=cond_layer, skip=skip, wn=bool(wn))

    if cfg["pin_layers"] > 0 or cfg["occ_pose_cond"]:
        feat = BONE_FEATURES
        if cfg["bone_layers"] > 0:
            mlp("bone_encoder.bone", BONE_FEATURES, cfg["bone_hidden"], cfg["bone_layers"],
                cfg["bone_feat"])
            feat = cfg["bone_feat"]
        mlp("bone_encoder.out", J * feat, 0, 1, P)
    for pin in ("pin_c", "pin_d"):
        for l in range(cfg["pin_layers"]):
            two_d = l % 2 == 0
            E = cfg["embed_dim"]
            mlp(f"{pin}.{l}.embed", 1 if two_d else 2, E, 1, E)
            if two_d:
                mlp(f"{pin}.{l}.map_r", E, cfg["map_hidden"], cfg["map_layers"] + 1, 1, cond=P)
            mlp(f"{pin}.{l}.map_t", E, cfg["map_hidden"], cfg["map_layers"] + 1,
                2 if two_d else 1, cond=P)
    if cfg["lbs_hidden"] > 0:
        mlp("lbs", 3, cfg["lbs_hidden"], cfg["lbs_layers"] + 1, J, wn=cfg["lbs_weight_norm"])
    mlp("occupancy", 3, cfg["occ_hidden"], cfg["occ_layers"] + 1, 1,
        cond=P if cfg["occ_pose_cond"] else 0, cond_layer=cfg["occ_cond_layer"],
        skip=cfg["occ_skip_layer"], wn=cfg["occ_weight_norm"])
    return specs


def layer_shapes(sp):
    """(out, in) of every linear layer of an MLP spec, the per-call vector's columns included."""
    shapes = []
    for i in range(sp["layers"]):
        li = sp["n_in"] if i == 0 else sp["hidden"]
        lo = sp["n_out"] if i == sp["layers"] - 1 else sp["hidden"]
        if sp["skip"] > 0 and i + 1 == sp["skip"]:
            lo = sp["hidden"] - sp["n_in"]  # the skip layer's input stays hidden wide
        if sp["cond"] and i == sp["cond_layer"]:
            li += sp["cond"]
        shapes.append((lo, li))
    return shapes


def expected_layout(cfg):
    """name -> shape of every parameter tensor the config implies, in the model's order."""
    lay = {}
    for prefix, sp in mlp_specs(cfg).items():
        for i, (lo, li) in enumerate(layer_shapes(sp)):
            if sp["wn"]:
                lay[f"{prefix}.{i}.weight_v"] = (lo, li)
                lay[f"{prefix}.{i}.bias"] = (lo,)
                lay[f"{prefix}.{i}.weight_g"] = (lo,)
            else:
                lay[f"{prefix}.{i}.weight"] = (lo, li)
                lay[f"{prefix}.{i}.bias"] = (lo,)
    return lay


class Reference:
    """The INS networks as plain functions of named parameter tensors."""

    def __init__(self, cfg, arrays, dtype):
        if cfg["lbs_hidden"] == 0:
            raise ValueError("the rigid (no-lbsnet) variant is not covered by this reference")
        self.cfg = cfg
        self.dtype = dtype
        self.J = cfg["n_bones"]
        self.specs = mlp_specs(cfg)
        self.p = {name: torch.tensor(arrays[name], dtype=dtype, requires_grad=True)
                  for name in expected_layout(cfg)}
        self.parents = [int(v) for v in arrays["skeleton.parents"]]
        norm = torch.tensor(arrays["skeleton.normalization"].astype(np.float64), dtype=dtype)
        self.centre, self.scale = norm[:3], norm[3]

    # -- building blocks
    def weight(self, prefix):
        """The layer's effective weight: with weight normalisation g v / |v| per output row."""
        if prefix + ".weight" in self.p:
            return self.p[prefix + ".weight"]
        v, g = self.p[prefix + ".weight_v"], self.p[prefix + ".weight_g"]
        return g[:, None] * v / v.norm(dim=1, keepdim=True)

    def linear(self, prefix, x):
        return x @ self.weight(prefix).t() + self.p[prefix + ".bias"]

    def mlp(self, prefix, x, act, last_act, cond=None):
        """The MLP named prefix on the rows x: act after each layer but the last, last_act
        after the last; at the skip layer the input is [previous output, x] / sqrt 2; cond
        (a vector, the pose code) is appended to every row of layer cond_layer's input, and
        scaled by 1/sqrt 2 too when that is the skip layer."""
        sp = self.specs[prefix]
        x0, h = x, x
        for i in range(sp["layers"]):
            scale = 1.0
            if sp["skip"] > 0 and i == sp["skip"]:
                scale = 1 / math.sqrt(2)
                h = torch.cat([h, x0], dim=1) * scale
            if sp["cond"] and i == sp["cond_layer"]:
                h = torch.cat([h, (cond * scale).expand(h.shape[0], cond.shape[0])], dim=1)
            h = self.linear(f"{prefix}.{i}", h)
            a = last_act if i == sp["layers"] - 1 else act
            if a is not None:
                h = a(h)
        return h

    @staticmethod
    def softplus(beta):
        return lambda x: tf.softplus(x, beta=beta, threshold=SOFTPLUS_THRESHOLD)

    @staticmethod
    def sine(omega):
        return lambda x: torch.sin(omega * x)

    # -- model coordinates: S(x) = k (x - c); the deformed space in the root bone's frame
    @staticmethod
    def affine4(b):
        """[..., 3, 4] -> [..., 4, 4]"""
        last = torch.zeros(b.shape[:-2] + (1, 4), dtype=b.dtype)
        last[..., 0, 3] = 1
        return torch.cat([b, last], dim=-2)

    def frame(self, bones):
        """(to_model [3,4] = S B_0^-1, to_world [3,4] = B_0 S^-1, model bones [J,3,4] =
        S B_0^-1 B_b S^-1) for world bones [J,3,4]."""
        k, c = self.scale, self.centre
        S = torch.eye(4, dtype=bones.dtype) * k
        S[3, 3] = 1
        S[:3, 3] = -k * c
        B = self.affine4(bones)
        to_model = S @ torch.linalg.inv(B[0])
        to_world = B[0] @ torch.linalg.inv(S)
        model_bones = to_model @ B @ torch.linalg.inv(S)
        return to_model[:3], to_world[:3], model_bones[:, :3]

    @staticmethod
    def apply(A, x):
        return x @ A[:, :3].t() + A[:, 3]

    def to_model_canonical(self, x):
        return self.scale * (x - self.centre)

    def to_user_canonical(self, x):
        return x / self.scale + self.centre

    # -- bone encoder: the pose feature per bone, a per-bone MLP (shared weights), concatenated,
    #    then linear to the pose code; with no per-bone layers the feature goes straight in
    def pose_feature(self, bones):
        rows = []
        eye = torch.eye(3, dtype=bones.dtype)
        for b, p in enumerate(self.parents):
            if p < 0:
                rows.append(torch.zeros(BONE_FEATURES, dtype=bones.dtype))
                continue
            rel = bones[p, :, :3].t() @ bones[b, :, :3]
            rows.append(torch.cat([rel[:, 0] - eye[:, 0], rel[:, 1] - eye[:, 1]]))
        return torch.stack(rows)  # [J, 6]

    def pose_code(self, bones):
        if not (self.cfg["pin_layers"] > 0 or self.cfg["occ_pose_cond"]):
            return None
        h = self.pose_feature(bones)
        if self.cfg["bone_layers"] > 0:
            sp = self.softplus(1.0)
            h = self.mlp("bone_encoder.bone", h, sp, sp)
        return self.mlp("bone_encoder.out", h.reshape(1, -1), None, None)[0]

    # -- PIN: coupling layers, 2D (rotate + shift two axes) on even, 1D (shift) on odd layers
    def coupling(self, name, l, x, z):
        """(axis, a, b, gamma or None, t) of layer l at the points x (its conditioning
        coordinates are the same before and after the layer)."""
        sp, emb = self.softplus(1.0), self.sine(self.cfg["embed_omega"])
        axis = (l // 2) % 3
        a, b = (axis + 1) % 3, (axis + 2) % 3
        if l % 2 == 0:
            e = self.mlp(f"{name}.{l}.embed", x[:, axis:axis + 1], emb, emb)
            gamma = self.mlp(f"{name}.{l}.map_r", e, sp, None, z)[:, 0]
        else:
            e = self.mlp(f"{name}.{l}.embed", torch.stack([x[:, a], x[:, b]], 1), emb, emb)
            gamma = None
        t = self.mlp(f"{name}.{l}.map_t", e, sp, None, z)
        return axis, a, b, gamma, t

    def pin(self, name, x, z):
        for l in range(self.cfg["pin_layers"]):
            axis, a, b, gamma, t = self.coupling(name, l, x, z)
            cols = [x[:, 0], x[:, 1], x[:, 2]]
            if gamma is not None:
                c, s = torch.cos(gamma), torch.sin(gamma)
                cols[a] = c * x[:, a] - s * x[:, b] + t[:, 0]
                cols[b] = s * x[:, a] + c * x[:, b] + t[:, 1]
            else:
                cols[axis] = x[:, axis] + t[:, 0]
            x = torch.stack(cols, dim=1)
        return x

    def pin_inverse(self, name, y, z):
        for l in reversed(range(self.cfg["pin_layers"])):
            axis, a, b, gamma, t = self.coupling(name, l, y, z)
            cols = [y[:, 0], y[:, 1], y[:, 2]]
            if gamma is not None:
                c, s = torch.cos(gamma), torch.sin(gamma)
                ya, yb = y[:, a] - t[:, 0], y[:, b] - t[:, 1]
                cols[a] = c * ya + s * yb
                cols[b] = -s * ya + c * yb
            else:
                cols[axis] = y[:, axis] - t[:, 0]
            y = torch.stack(cols, dim=1)
        return y

    # -- LBS: w = softmax(scale * MLP(q)), LBS(q) = sum_b w_b (R_b q + t_b)
    def lbs(self, q, bones):
        logits = self.mlp("lbs", q, self.softplus(100.0), None)
        w = torch.softmax(self.cfg["lbs_softmax_scale"] * logits, dim=1)
        v = torch.einsum("bij,nj->nbi", bones[:, :, :3], q) + bones[:, :, 3]
        return (w.unsqueeze(2) * v).sum(dim=1), w

    def occupancy(self, xc, z):
        c = self.cfg
        act = self.sine(c["occ_omega"]) if c["occ_siren"] else self.softplus(100.0)
        return self.mlp("occupancy", xc, act, None, z if c["occ_pose_cond"] else None)[:, 0]

    def repose(self, xc, bones):
        """Canonical points (user coordinates) -> world points: S, H_c^-1, LBS, H_d^-1, B_0 S^-1.
        Also returns the points in the deformed model frame (before to_world)."""
        _, to_world, mb = self.frame(bones)
        z = self.pose_code(bones)
        q = self.to_model_canonical(xc)
        if self.cfg["pin_layers"] > 0:
            q = self.pin_inverse("pin_c", q, z)
        xp, _ = self.lbs(q, mb)
        xm = self.pin_inverse("pin_d", xp, z) if self.cfg["pin_layers"] > 0 else xp
        return self.apply(to_world, xm), xm


class CappedImplicit(torch.autograd.Function):
    """forward: M r (M = J^-1, no gradient); backward: u = M^T g, scaled down to
    |u| <= IMPLICIT_CAP |g| per row: the capped implicit gradient."""

    @staticmethod
    def forward(ctx, r, M):
        ctx.save_for_backward(M)
        return (M @ r.unsqueeze(2)).squeeze(2)

    @staticmethod
    def backward(ctx, g):
        (M,) = ctx.saved_tensors
        u = (M.transpose(1, 2) @ g.unsqueeze(2)).squeeze(2)
        nu, ng = u.norm(dim=1), g.norm(dim=1)
        over = nu > IMPLICIT_CAP * ng
        k = torch.where(over, IMPLICIT_CAP * ng / torch.where(over, nu, torch.ones_like(nu)),
                        torch.ones_like(nu))
        CappedImplicit.capped += int(over.sum())
        return u * k[:, None], None


CappedImplicit.capped = 0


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
    """The query pass (MAX), the repose pass and the loss with its gradients, in dtype.

    Candidates: C's valid set (c_valid [F, N, K]); each root found by the reference, by
    Newton from seeds [F, N, K, 3] in model coordinates (the reference's own Broyden root
    where it agrees with C). Returns dict with logits_max, cand_q (user and model
    coordinates), cand_xc, cand_logit, repose (world and model frame), loss, grads."""
    ref = Reference(cfg, model_arrays, dtype)
    F, N, K = c_valid.shape
    bones_all = torch.tensor(batch["bones"], dtype=dtype)
    pts_all = torch.tensor(batch["points"], dtype=dtype)
    labels = torch.tensor(batch["labels"], dtype=torch.float64)
    logits_blend, logits_max, cq, cqm, cxc, cs, rep_w, rep_m = [], [], [], [], [], [], [], []
    worst_residual = 0.0
    clamped = 0
    CappedImplicit.capped = 0
    for f in range(F):
        bones = bones_all[f]
        to_model, _, mb = ref.frame(bones)
        z = ref.pose_code(bones)
        xm = ref.apply(to_model, pts_all[f])
        xp = ref.pin("pin_d", xm, z) if cfg["pin_layers"] > 0 else xm
        valid = torch.tensor(c_valid[f].reshape(-1).astype(bool))
        idx = torch.nonzero(valid).flatten()
        owner = idx // K
        # the root of each valid candidate, in float64, for this run's x'
        target = xp.detach().double()[owner]
        _, _, mb64 = ref64.frame(bones.double())
        q64, res = newton_polish(ref64, mb64, target,
                                 torch.tensor(seeds[f].reshape(-1, 3), dtype=torch.float64)[idx])
        if res.numel():
            worst_residual = max(worst_residual, float(res.max()))
        # implicit function trick: the value is q*, dq/dx' = J^-1, dq/dsigma = -J^-1 dLBS/dsigma
        # (J in this run's precision, as the C library has it in its own), the gradient u =
        # J^-T g through it capped at IMPLICIT_CAP |g|
        q0 = q64.to(dtype)
        Jinv = torch.linalg.inv(lbs_jacobian(ref, q0, mb))
        lq, _ = ref.lbs(q0, mb)
        q = q0 - CappedImplicit.apply(lq - xp[owner], Jinv)
        xc = ref.pin("pin_c", q, z) if cfg["pin_layers"] > 0 else q
        s_valid = ref.occupancy(xc, z)
        s = torch.zeros(N * K, dtype=dtype).index_put((idx,), s_valid).reshape(N, K)
        vm = valid.reshape(N, K)
        has = vm.any(1)
        # evaluation: max over the valid candidates
        smax = torch.where(vm, s, torch.full_like(s, -math.inf)).max(1).values
        logits_max.append(torch.where(has, smax, torch.full_like(smax, NO_ROOT_LOGIT)).detach())
        # training: SNARF's blend, in float64 as the C library has it: p_k = sigmoid(s_k),
        # a = softmax(5 p) over the valid candidates, p = sum a_k p_k clamped, back to a logit
        pk = torch.sigmoid(s.double())
        a = torch.softmax(torch.where(vm, BLEND_WEIGHT * pk, torch.full_like(pk, -math.inf)), 1)
        a = torch.where(vm, a, torch.zeros_like(a))  # rows without a candidate: NaN -> 0
        p = (a * torch.where(vm, pk, torch.zeros_like(pk))).sum(1)
        clamped += int((has & ((p < BLEND_EPS) | (p > 1 - BLEND_EPS))).sum())
        p = p.clamp(BLEND_EPS, 1 - BLEND_EPS)
        blend = torch.log(p / (1 - p))
        logits_blend.append(torch.where(has, blend, torch.full_like(blend, NO_ROOT_LOGIT)))
        qf = torch.zeros(N * K, 3, dtype=torch.float64)
        qf[idx] = q64
        xf = torch.zeros(N * K, 3, dtype=dtype)
        xf[idx] = ref.to_user_canonical(xc.detach())
        sf = torch.full((N * K,), NO_ROOT_LOGIT, dtype=dtype)
        sf[idx] = s_valid.detach()
        cqm.append(qf.reshape(N, K, 3).numpy())
        cq.append(ref64.to_user_canonical(qf).reshape(N, K, 3).detach().numpy())
        cxc.append(xf.reshape(N, K, 3).numpy())
        cs.append(sf.reshape(N, K).numpy())
        if "repose_xc" in batch:
            with torch.no_grad():
                w, m = ref.repose(torch.tensor(batch["repose_xc"][f], dtype=dtype), bones)
            rep_w.append(w.numpy())
            rep_m.append(m.numpy())
    logit = torch.stack(logits_blend)
    loss = tf.binary_cross_entropy_with_logits(logit, labels, reduction="mean")
    loss.backward()
    grads = {name: (t.grad if t.grad is not None else torch.zeros_like(t)).detach().numpy()
             for name, t in ref.p.items()}
    out = {"logits_max": torch.stack(logits_max).numpy(),
           "logits_blend": logit.detach().numpy(), "cand_q": np.stack(cq),
           "cand_q_model": np.stack(cqm), "cand_xc": np.stack(cxc), "cand_logit": np.stack(cs),
           "loss": float(loss), "grads": grads, "worst_residual": worst_residual,
           "clamped": clamped, "capped": CappedImplicit.capped}
    if rep_w:
        out["repose"], out["repose_model"] = np.stack(rep_w), np.stack(rep_m)
    return out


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
    c_q = batch["cand_q"].astype(np.float64)  # the user's canonical coordinates
    norm = model_arrays["skeleton.normalization"].astype(np.float64)
    c_qm = norm[3] * (c_q - norm[:3])  # the model's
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
            world = torch.tensor(batch["bones"][f], dtype=torch.float64)
            to_model, _, bones = ref64.frame(world)
            z = ref64.pose_code(world)
            x = ref64.apply(to_model, torch.tensor(batch["points"][f], dtype=torch.float64))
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
    other_root = both & (np.linalg.norm(r_q - c_qm, axis=3) > ROOT_AGREE)
    bad_cand = validity_differs | other_root
    excluded = bad_cand.any(axis=2)  # [F, N]
    n_excl = int(excluded.sum())
    seeds = np.where((both & ~other_root)[..., None], r_q, c_qm)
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
    # C's reposed points taken into the root's model frame by the reference's own S B_0^-1
    repose_model_c = np.stack([
        ref64.apply(ref64.frame(torch.tensor(batch["bones"][f], dtype=torch.float64))[0],
                    torch.tensor(batch["repose_xd"][f], dtype=torch.float64)).detach().numpy()
        for f in range(F)])
    rows = [("logits (MAX)", batch["logits"][keep], lambda r: r["logits_max"][keep], 0.0),
            ("logits (BLEND)", batch["logits_blend"][keep], lambda r: r["logits_blend"][keep],
             0.0),
            ("cand_logit", batch["cand_logit"][kc], lambda r: r["cand_logit"][kc], 0.0),
            ("cand_q", c_q[kc], lambda r: r["cand_q"][kc], 0.0),
            ("cand_q (model coordinates)", c_qm[kc], lambda r: r["cand_q_model"][kc], 0.0),
            ("cand_xc", batch["cand_xc"][kc], lambda r: r["cand_xc"][kc], 0.0),
            ("repose (world)", batch["repose_xd"], lambda r: r["repose"], 0.0),
            ("repose (root's model frame)", repose_model_c, lambda r: r["repose_model"], 0.0),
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
    print(f"   normalisation: centre {norm[:3].tolist()}, scale {norm[3]:g}; root bone moved "
          f"by up to {max(np.linalg.norm(batch['bones'][f][0][:, 3]) for f in range(F)):.2f} "
          f"(translation); blend probabilities clamped: {runs['float64']['clamped']}; implicit "
          f"gradients capped: C {batch_meta.get('loss_capped')}, reference "
          f"{runs['float64']['capped']}")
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
    if str(runs["float64"]["capped"]) != batch_meta.get("loss_capped"):
        failures.append(f"the C library capped {batch_meta.get('loss_capped')} implicit "
                        f"gradients, the reference {runs['float64']['capped']}")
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
    directory, presets = argv[1], argv[2:] or ["tiny", "small", "snarf-tiny"]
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
