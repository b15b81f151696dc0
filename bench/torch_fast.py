"""The INS passes in PyTorch written for speed: the same functions as
tests/reference/ins_reference.py (which the tests use and which stays as it is), on the same
named parameter tensors, rearranged the way a careful PyTorch user would:

- every network runs once on all (point, candidate) rows, with torch.addmm per layer;
- the pose code's columns of a first layer are folded into its bias once per pose
  (W [x | z] + b = W_x x + (W_z z + b)), the weight normalisation and the sine's omega and
  the LBS softmax scale folded into the weights, once per call;
- a coupling layer's two maps (rotation and shift) share one first product, [W_r; W_t] e,
  then run side by side as one batched product per layer (fused="bmm", the default), or
  as block-diagonal products (fused=True: twice the later layers' flops, fewer calls), or
  as two networks (fused=False);
- LBS blends the bone transforms with one product, w [m, J] @ [J, 12] (its rotation part is
  the Broyden's initial Jacobian too);
- Broyden on the active candidates only (compacted each iteration), or ("masked") on all of
  them with a mask;
- libins's merging of equal roots (merge=1e-3, the default; 0: off): a point's candidates
  whose roots agree go through H_c and the occupancy network once, the blend weighting the
  root by its count (the same function);
- the query 128 points (3072 candidates with 24 bones) at a time, which keeps a layer's
  activations in cache (the repose pass, with one row per point, is faster whole);
- the training step's Jacobian at the roots by forward-mode tangents through the LBS network
  (three tangent rows per candidate in the same products), not three backward passes.
"""
import math

import torch
import torch.nn.functional as tf

import ins_reference as R

LBS_BETA = 100.0  # the LBS network's Softplus (SPEC 1)
MERGE_DIST = 1e-3  # libins's default merge distance (model units, largest coordinate)


def snarf_blend(s, vm, log_mult=None):
    """SNARF's training blend of candidate logits s [n, K] (valid where vm): p_k = sigmoid(s_k),
    a = softmax(5 p + log_mult) over the valid ones, p = sum a_k p_k clamped, back to a logit;
    points without a valid candidate get the no-root logit."""
    pk = torch.sigmoid(s.double())
    w = R.BLEND_WEIGHT * pk if log_mult is None else R.BLEND_WEIGHT * pk + log_mult
    a = torch.softmax(torch.where(vm, w, torch.full_like(pk, -math.inf)), 1)
    a = torch.where(vm, a, torch.zeros_like(a))
    p = (a * torch.where(vm, pk, torch.zeros_like(pk))).sum(1).clamp(R.BLEND_EPS, 1 - R.BLEND_EPS)
    blend = torch.log(p / (1 - p))
    return torch.where(vm.any(1), blend, torch.full_like(blend, R.NO_ROOT_LOGIT))


def inv3(A):
    """(inverse, determinant) of a batch of 3x3 matrices [m, 3, 3] by cofactors: one pass of
    elementwise work where torch.linalg.inv runs an LU per matrix."""
    a, b, c = A[:, 0, 0], A[:, 0, 1], A[:, 0, 2]
    d, e, f = A[:, 1, 0], A[:, 1, 1], A[:, 1, 2]
    g, h, i = A[:, 2, 0], A[:, 2, 1], A[:, 2, 2]
    co = torch.stack([e * i - f * h, c * h - b * i, b * f - c * e,
                      f * g - d * i, a * i - c * g, c * d - a * f,
                      d * h - e * g, b * g - a * h, a * e - b * d], 1).reshape(-1, 3, 3)
    det = a * co[:, 0, 0] + b * co[:, 1, 0] + c * co[:, 2, 0]
    return co / det[:, None, None], det


class Weights:
    """The layers' effective (transposed) weights and biases, computed once from ref.p (with
    autograd, so that a training step's backward reaches the parameters)."""

    def __init__(self, ref):
        self.ref = ref
        self.t = {}
        for prefix, sp in ref.specs.items():
            for i in range(sp["layers"]):
                name = f"{prefix}.{i}"
                self.t[name] = (ref.weight(name).t(), ref.p[name + ".bias"])

    def layer(self, name):
        return self.t[name]


class Fast:
    def __init__(self, ref, fused="bmm", masked=False, chunk=128, merge=MERGE_DIST):
        self.ref, self.cfg, self.J = ref, ref.cfg, ref.J
        self.merge = merge  # equal roots within this are one (<= 0: every candidate its own)
        self.fused, self.masked = fused, masked
        self.chunk = chunk  # query: points per chunk (0: all at once)
        self.emb_omega = float(self.cfg["embed_omega"])
        self.occ_omega = float(self.cfg["occ_omega"])

    # -- per call: weights, folded --------------------------------------------------------
    def prepare(self, bones, W=None):
        """Everything that depends on the parameters and the pose only: model frame, pose code,
        the networks' folded layers. bones: world [J, 3, 4]; W: Weights (None: computed)."""
        ref, cfg = self.ref, self.cfg
        W = W or Weights(ref)
        to_model, to_world, mb = ref.frame(bones)
        z = ref.pose_code(bones)
        P = {"to_model": to_model, "to_world": to_world, "mb": mb, "z": z}
        # bones as one [J, 12] matrix: rows R (row-major 3x3) then t
        P["bones12"] = torch.cat([mb[:, :, :3].reshape(self.J, 9), mb[:, :, 3]], 1)
        P["R"], P["t"] = mb[:, :, :3], mb[:, :, 3]
        P["pin_c"] = self.pin_layers(W, "pin_c", z)
        P["pin_d"] = self.pin_layers(W, "pin_d", z)
        # LBS: Softplus(beta) as plain Softplus on beta-scaled layers, softplus_b(y) =
        # softplus(b y) / b, the 1/b folded into the next layer's weight (PyTorch's beta path
        # is over twice as slow as beta = 1); the softmax scale folded into the last layer
        sp = ref.specs["lbs"]
        beta, scale = LBS_BETA, float(cfg["lbs_softmax_scale"])
        lbs = []
        for i in range(sp["layers"]):
            wt, b = W.layer(f"lbs.{i}")
            last = i == sp["layers"] - 1
            wscale = (beta if i == 0 else 1.0) if not last else scale / beta
            if last and i == 0:
                wscale = scale
            bscale = scale if last else beta
            lbs.append((wt * wscale, b * bscale))
        P["lbs"] = lbs
        P["occ"] = self.occ_layers(W, z)
        return P

    def fold_cond(self, wt, b, n_x, z, scale=1.0):
        """A first layer [x | z] -> W_x, W_z z + b (wt is the transposed weight)."""
        return wt[:n_x], torch.addmv(b, wt[n_x:].t(), z * scale)

    def pin_layers(self, W, name, z):
        cfg = self.cfg
        out = []
        om = self.emb_omega
        depth = cfg["map_layers"] + 1
        E = cfg["embed_dim"]
        for l in range(cfg["pin_layers"]):
            ewt, eb = W.layer(f"{name}.{l}.embed.0")
            L = {"embed": (ewt * om, eb * om), "two_d": l % 2 == 0}
            maps = ["map_r", "map_t"] if l % 2 == 0 else ["map_t"]
            per = []
            for mname in maps:
                layers = []
                for i in range(depth):
                    wt, b = W.layer(f"{name}.{l}.{mname}.{i}")
                    if i == 0:
                        wt, b = self.fold_cond(wt, b, E, z)
                    layers.append((wt, b))
                per.append(layers)
            if self.fused == "bmm" and len(per) == 2:
                # one first product for both maps, then the two maps side by side as one
                # batched product per layer (the rotation's last layer padded to 2 outputs)
                (wr, br), (wt_, bt) = per[0][0], per[1][0]
                L["first"] = (torch.cat([wr, wt_], 1), torch.cat([br, bt]))
                rest = []
                for i in range(1, depth):
                    (wr, br), (wt_, bt) = per[0][i], per[1][i]
                    if wr.shape[1] < wt_.shape[1]:
                        pad = wt_.shape[1] - wr.shape[1]
                        wr = torch.cat([wr, wr.new_zeros(wr.shape[0], pad)], 1)
                        br = torch.cat([br, br.new_zeros(pad)])
                    rest.append((torch.stack([wr, wt_]), torch.stack([br, bt])[:, None, :]))
                L["rest"] = rest
                L["maps"] = None
            elif self.fused and len(per) == 2:
                # one first product for both maps; the others block-diagonal
                fused = []
                for i in range(depth):
                    (wr, br), (wt_, bt) = per[0][i], per[1][i]
                    if i == 0:
                        fused.append((torch.cat([wr, wt_], 1), torch.cat([br, bt])))
                    else:
                        wr_in, wt_in = wr.shape[0], wt_.shape[0]
                        blk = torch.cat([
                            torch.cat([wr, wr.new_zeros(wr_in, wt_.shape[1])], 1),
                            torch.cat([wt_.new_zeros(wt_in, wr.shape[1]), wt_], 1)], 0)
                        fused.append((blk, torch.cat([br, bt])))
                L["maps"] = fused
            else:
                L["maps"] = None
                L["per"] = per
            out.append(L)
        return out

    def occ_layers(self, W, z):
        cfg, ref = self.cfg, self.ref
        sp = ref.specs["occupancy"]
        om = self.occ_omega if cfg["occ_siren"] else 1.0
        layers = []
        for i in range(sp["layers"]):
            wt, b = W.layer(f"occupancy.{i}")
            if sp["cond"] and i == sp["cond_layer"]:
                scale = 1 / math.sqrt(2) if sp["skip"] > 0 and i == sp["skip"] else 1.0
                wt, b = self.fold_cond(wt, b, wt.shape[0] - sp["cond"], z, scale)
            if cfg["occ_siren"] and i < sp["layers"] - 1:
                wt, b = wt * om, b * om
            layers.append((wt, b))
        return layers

    # -- networks --------------------------------------------------------------------------
    @staticmethod
    def softplus(x, beta):
        return tf.softplus(x, beta=beta, threshold=R.SOFTPLUS_THRESHOLD)

    def softplus_chain(self, layers, h):
        """h through (wt, b) layers, Softplus with beta 1 after every one but the last (the
        maps' beta is 1; the LBS network's is folded into its weights)."""
        for i, (wt, b) in enumerate(layers):
            h = torch.addmm(b, h, wt)
            if i < len(layers) - 1:
                h = self.softplus(h, 1.0)
        return h

    def maps(self, L, e):
        """(gamma or None, t [m, 1 or 2]) of a coupling layer at its embedding e."""
        if L.get("first") is not None:
            wt, b = L["first"]
            h = self.softplus(torch.addmm(b, e, wt), 1.0)
            h = h.view(h.shape[0], 2, -1).transpose(0, 1)  # [2, m, hidden]
            for i, (wt, b) in enumerate(L["rest"]):
                h = torch.baddbmm(b, h, wt)
                if i < len(L["rest"]) - 1:
                    h = self.softplus(h, 1.0)
            return h[0, :, 0], h[1]
        if L["maps"] is not None:
            h = self.softplus_chain(L["maps"], e)
            return h[:, 0], h[:, 1:]
        res = [self.softplus_chain(layers, e) for layers in L["per"]]
        if len(res) == 2:
            return res[0][:, 0], res[1]
        return None, res[0]

    def coupling(self, L, l, x):
        axis = (l // 2) % 3
        a, b = (axis + 1) % 3, (axis + 2) % 3
        wt, bias = L["embed"]
        if L["two_d"]:
            e = torch.sin(torch.addmm(bias, x[:, axis:axis + 1], wt))
        else:
            e = torch.sin(torch.addmm(bias, x[:, [a, b]], wt))
        gamma, t = self.maps(L, e)
        return axis, a, b, gamma, t

    def pin(self, layers, x):
        for l, L in enumerate(layers):
            axis, a, b, gamma, t = self.coupling(L, l, x)
            cols = [x[:, 0], x[:, 1], x[:, 2]]
            if gamma is not None:
                c, s = torch.cos(gamma), torch.sin(gamma)
                cols[a] = c * x[:, a] - s * x[:, b] + t[:, 0]
                cols[b] = s * x[:, a] + c * x[:, b] + t[:, 1]
            else:
                cols[axis] = x[:, axis] + t[:, 0]
            x = torch.stack(cols, dim=1)
        return x

    def pin_inverse(self, layers, y):
        for l in reversed(range(len(layers))):
            axis, a, b, gamma, t = self.coupling(layers[l], l, y)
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

    def lbs_weights(self, P, q):
        return torch.softmax(self.softplus_chain(P["lbs"], q), dim=1)

    def lbs(self, P, q):
        """(LBS(q) [m, 3], blended rotation A [m, 3, 3], weights [m, J])."""
        w = self.lbs_weights(P, q)
        blend = w @ P["bones12"]
        A = blend[:, :9].reshape(-1, 3, 3)
        y = (A @ q.unsqueeze(2)).squeeze(2) + blend[:, 9:]
        return y, A, w

    def lbs_jacobian(self, P, q):
        """d LBS / d q [m, 3, 3] by forward-mode tangents through the LBS network."""
        m = q.shape[0]
        h = q
        T = torch.eye(3, dtype=q.dtype).expand(m, 3, 3).transpose(0, 1).reshape(3 * m, 3)
        layers = P["lbs"]
        for i, (wt, b) in enumerate(layers):
            pre = torch.addmm(b, h, wt)
            T = T @ wt
            if i < len(layers) - 1:
                h = self.softplus(pre, 1.0)
                # Softplus' derivative: sigmoid (1 past the threshold, where it is 1)
                T = T * torch.sigmoid(pre).repeat(3, 1)
            else:
                h = pre
        w = torch.softmax(h, dim=1)
        dl = T.reshape(3, m, -1)                       # d logits / d q_j
        dw = w * (dl - (w * dl).sum(2, keepdim=True))  # [3, m, J]
        blend = w @ P["bones12"]
        A = blend[:, :9].reshape(-1, 3, 3)
        v = torch.einsum("bik,mk->mbi", P["R"], q) + P["t"]  # [m, J, 3]
        return A + torch.einsum("mbi,jmb->mij", v, dw)

    def occupancy(self, P, xc):
        cfg, sp = self.cfg, self.ref.specs["occupancy"]
        layers = P["occ"]
        x0, h = xc, xc
        for i, (wt, b) in enumerate(layers):
            if sp["skip"] > 0 and i == sp["skip"]:
                h = torch.cat([h, x0], dim=1) / math.sqrt(2)
            h = torch.addmm(b, h, wt)
            if i < len(layers) - 1:
                h = torch.sin(h) if cfg["occ_siren"] else self.softplus(h, 100.0)
        return h[:, 0]

    # -- root finding -------------------------------------------------------------------
    def broyden(self, P, target, q, tol=1e-5, max_iter=50):
        """Good Broyden from q, initial inverse Jacobian the blended rotation's inverse (the
        reference's algorithm). (q, valid, iterations summed)."""
        g, A, _ = self.lbs(P, q)
        g = g - target
        Jinv, det = inv3(A)
        alive = (det.abs() > 1e-12) & torch.isfinite(g).all(1)
        Jinv = torch.where(alive[:, None, None], Jinv, torch.zeros_like(Jinv))
        iters = 0
        if self.masked:
            for _ in range(max_iter):
                act = alive & (g.norm(dim=1) >= tol)
                n_act = int(act.sum())
                if n_act == 0:
                    break
                iters += n_act
                qa = q - (Jinv @ g.unsqueeze(2)).squeeze(2)
                ga, _, _ = self.lbs(P, qa)
                ga = ga - target
                dq, dg = qa - q, ga - g
                Jdg = (Jinv @ dg.unsqueeze(2)).squeeze(2)
                vT = (dq.unsqueeze(1) @ Jinv).squeeze(1)
                den = (dq * Jdg).sum(1)
                den = den + torch.where(den >= 0, 1e-12, -1e-12)
                Jn = Jinv + (dq - Jdg).unsqueeze(2) * vT.unsqueeze(1) / den[:, None, None]
                a3 = act[:, None]
                Jinv = torch.where(act[:, None, None], Jn, Jinv)
                q, g = torch.where(a3, qa, q), torch.where(a3, ga, g)
                ok = torch.isfinite(qa).all(1) & torch.isfinite(ga).all(1) & (qa.norm(dim=1) <= R.DIVERGED)
                alive = alive & (ok | ~act)
            return q, alive & (g.norm(dim=1) < tol), iters
        for _ in range(max_iter):
            act = torch.nonzero(alive & (g.norm(dim=1) >= tol)).flatten()
            if act.numel() == 0:
                break
            iters += act.numel()
            Ji, gi, qi = Jinv[act], g[act], q[act]
            qa = qi - (Ji @ gi.unsqueeze(2)).squeeze(2)
            ga, _, _ = self.lbs(P, qa)
            ga = ga - target[act]
            dq, dg = qa - qi, ga - gi
            Jdg = (Ji @ dg.unsqueeze(2)).squeeze(2)
            vT = (dq.unsqueeze(1) @ Ji).squeeze(1)
            den = (dq * Jdg).sum(1)
            den = den + torch.where(den >= 0, 1e-12, -1e-12)
            Jinv[act] = Ji + (dq - Jdg).unsqueeze(2) * vT.unsqueeze(1) / den[:, None, None]
            q[act], g[act] = qa, ga
            ok = torch.isfinite(qa).all(1) & torch.isfinite(ga).all(1) & (qa.norm(dim=1) <= R.DIVERGED)
            alive[act] = alive[act] & ok
        return q, alive & (g.norm(dim=1) < tol), iters

    def distinct(self, q, valid, K):
        """libins's merging of equal roots: candidate k of a point joins the first earlier
        distinct root within merge distance (largest coordinate difference), else is a new
        one. (is_distinct [n*K], multiplicity [n*K]: how many candidates each stands for)."""
        n = q.shape[0] // K
        vk = valid.reshape(n, K)
        if self.merge <= 0:
            return valid, valid.to(q.dtype)
        qk = q.reshape(n, K, 3)
        close = (qk[:, :, None, :] - qk[:, None, :, :]).abs().amax(3) < self.merge  # [n, K, K]
        isrep = torch.zeros(n, K, dtype=torch.bool)
        owner = torch.zeros(n, K, dtype=torch.long)
        for k in range(K):
            earlier = close[:, k, :k] & isrep[:, :k]
            has = earlier.any(1) if k else torch.zeros(n, dtype=torch.bool)
            first = earlier.to(torch.uint8).argmax(1) if k else torch.zeros(n, dtype=torch.long)
            isrep[:, k] = vk[:, k] & ~has
            owner[:, k] = torch.where(has, first, torch.full_like(first, k))
        mult = torch.zeros(n, K, dtype=q.dtype).scatter_add_(1, owner, vk.to(q.dtype))
        return isrep.reshape(-1), mult.reshape(-1)

    def candidates(self, P, xp, init):
        """Roots of LBS(q) = x' from each init bone: (q [n*K, 3], valid [n*K], iterations)."""
        K = len(init)
        Rk, tk = P["R"][init], P["t"][init]
        # B_k^-1 x' = R_k^T (x' - t_k)
        q0 = torch.einsum("kji,nkj->nki", Rk, xp[:, None, :] - tk[None]).reshape(-1, 3)
        target = xp.repeat_interleave(K, dim=0)
        return self.broyden(P, target, q0)

    # -- the passes ----------------------------------------------------------------------
    def query(self, bones, xd):
        """MAX over the valid candidates from every bone: (logits [n], valid [n, J], iters)."""
        with torch.inference_mode():
            P = self.prepare(bones)
            parts = [self.query_points(P, x) for x in self.chunks(xd)]
            return (torch.cat([p[0] for p in parts]), torch.cat([p[1] for p in parts]),
                    sum(p[2] for p in parts))

    def chunks(self, x):
        return [x] if not self.chunk else torch.split(x, self.chunk)

    def query_points(self, P, xd):
        xm = self.ref.apply(P["to_model"], xd)
        xp = self.pin(P["pin_d"], xm) if self.cfg["pin_layers"] > 0 else xm
        q, valid, iters = self.candidates(P, xp, list(range(self.J)))
        rep, _ = self.distinct(q, valid, self.J)  # MAX: a merged candidate adds nothing
        qv = q[rep]
        xc = self.pin(P["pin_c"], qv) if self.cfg["pin_layers"] > 0 else qv
        s = torch.full((q.shape[0],), -math.inf)
        s[rep] = self.occupancy(P, xc)
        s = s.reshape(xd.shape[0], -1).max(1).values
        has = valid.reshape(xd.shape[0], -1).any(1)
        return torch.where(has, s, torch.full_like(s, R.NO_ROOT_LOGIT)), valid, iters

    def repose(self, bones, xc):
        with torch.inference_mode():
            P = self.prepare(bones)
            return self.repose_points(P, xc)

    def repose_points(self, P, xc):
        q = self.ref.to_model_canonical(xc)
        if self.cfg["pin_layers"] > 0:
            q = self.pin_inverse(P["pin_c"], q)
        xp, _, _ = self.lbs(P, q)
        xm = self.pin_inverse(P["pin_d"], xp) if self.cfg["pin_layers"] > 0 else xp
        return self.ref.apply(P["to_world"], xm)

    def loss(self, bones_f, points_f, labels_f, init):
        """Mean BCE of SNARF's blend over F frames (the C library's ins_loss_backward), with
        the capped implicit gradient at the roots; autograd graph kept for backward."""
        F, n = points_f.shape[0], points_f.shape[1]
        K = len(init)
        logits = []
        W = Weights(self.ref)
        for f in range(F):
            P = self.prepare(bones_f[f], W)
            xm = self.ref.apply(P["to_model"], points_f[f])
            xp = self.pin(P["pin_d"], xm) if self.cfg["pin_layers"] > 0 else xm
            with torch.no_grad():
                Pd = {k: (v.detach() if torch.is_tensor(v) else v) for k, v in P.items()}
                Pd["lbs"] = [(wt.detach(), b.detach()) for wt, b in P["lbs"]]
                q, valid, _ = self.candidates(Pd, xp.detach(), init)
                rep, mult = self.distinct(q, valid, K)
                idx = torch.nonzero(rep).flatten()
                q0 = q[idx]
                Jinv = inv3(self.lbs_jacobian(Pd, q0))[0]
            owner = idx // K
            lq, _, _ = self.lbs(P, q0)
            qq = q0 - R.CappedImplicit.apply(lq - xp[owner], Jinv)
            xc = self.pin(P["pin_c"], qq) if self.cfg["pin_layers"] > 0 else qq
            s_valid = self.occupancy(P, xc)
            s = torch.zeros(n * K, dtype=s_valid.dtype).index_put((idx,), s_valid).reshape(n, K)
            # a distinct root weighted by its multiplicity
            logits.append(snarf_blend(s, rep.reshape(n, K), torch.log(mult.reshape(n, K).double().clamp(min=1))))
        logit = torch.stack(logits)
        return tf.binary_cross_entropy_with_logits(logit, labels_f.double(), reduction="mean")
