#!/usr/bin/python3
"""The PyTorch reference's throughput on the same model and inputs as ins_bench.

Usage: torch_bench.py MODEL.safetensors INPUTS.f32 N THREADS SECONDS [--check C.f32]
                      [--variant NAME] [--variants ROUNDS] [--repeats R] [--processes P]

INPUTS.f32 (written by ins_bench): little-endian float32 bones [2,J,3,4], deformed points
[N,3] (all N for the query pass; two frames of N/2 for a training step), canonical points
[N,3], labels [N]. C.f32 (written by ins_bench, optional): the C library's query logits [N],
reposed points [N,3], the first training step's loss and gradient norm (before Adam).

Prints one CSV line: query_pts_s,valid_rate,repose_pts_s,train_pts_s,mean_iters,
max_abs_logit_diff,max_abs_repose_diff,loss_rel_diff,grad_norm_rel_diff,points_validity_differs
(the last five nan without --check). Rates come from the fastest call (ins_bench's rule).
--processes P (P > 1) runs the passes data-parallel, as a PyTorch user puts more cores to work
when one process's threads do not scale: P processes of THREADS threads each, every pass's
points split into P equal parts (each frame's for the training step), the training step's
gradients summed across the processes (torch.distributed, gloo, through a file on this
machine) before the clipping and Adam, as DistributedDataParallel does. A call's time is from
a barrier before it to a barrier after it; the checks read the gathered outputs.
--variants ROUNDS first times every variant below, their calls interleaved for ROUNDS rounds
per pass, and prints one line per variant ("# variant: query Q repose R train T pts/s") to
stderr.

Variants (the passes are the same functions, SPEC 1 and 3, as tests/reference/ins_reference.py
builds them; bench/torch_fast.py says what the fast ones rearrange):
  reference      ins_reference.py's own functions, batched over points and candidates
  fast-nomerge   torch_fast, every candidate evaluated (no merging of equal roots)
  fast-unfused   torch_fast, the coupling layers' two maps as two networks
  fast-blockdiag torch_fast, the two maps' later layers as block-diagonal products
  fast-masked    torch_fast, Broyden on all candidates with a mask
  fast-chunkC    torch_fast, the query C points at a time (0: all at once)
  fast           torch_fast (the default: the two maps side by side through baddbmm, Broyden
                 on the active candidates, the query 128 points at a time, equal roots
                 merged as libins merges them)
"""
import ctypes
import json
import math
import os
import sys
import tempfile
import time

import numpy as np
import torch
import torch.distributed as dist
import torch.multiprocessing as mp
import torch.nn.functional as tf

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "..", "tests", "reference"))
sys.path.insert(0, HERE)
import ins_reference as R  # noqa: E402
import torch_fast  # noqa: E402


class Reference:
    """The passes from ins_reference.py's functions as they are (float32)."""

    def __init__(self, ref):
        self.ref, self.J = ref, ref.J

    def candidates(self, mb, xp, init):
        K = len(init)
        Rk, tk = mb[init, :, :3], mb[init, :, 3]
        q0 = torch.einsum("kji,nkj->nki", Rk, xp[:, None, :] - tk[None]).reshape(-1, 3)
        target = xp.repeat_interleave(K, dim=0)
        return R.broyden(self.ref, mb, target, q0.clone(), 1e-5, 50)

    def query(self, bones, xd):
        ref = self.ref
        with torch.no_grad():
            to_model, _, mb = ref.frame(bones)
            z = ref.pose_code(bones)
            xp = ref.pin("pin_d", ref.apply(to_model, xd), z)
            q, valid, _ = self.candidates(mb, xp, list(range(self.J)))
            s = torch.full((q.shape[0],), -math.inf)
            s[valid] = ref.occupancy(ref.pin("pin_c", q[valid], z), z)
            s = s.reshape(xd.shape[0], -1).max(1).values
            has = valid.reshape(xd.shape[0], -1).any(1)
            return torch.where(has, s, torch.full_like(s, R.NO_ROOT_LOGIT)), valid, float("nan")

    def repose(self, bones, xc):
        with torch.no_grad():
            return self.ref.repose(xc, bones)[0]

    def loss(self, bones_f, points_f, labels_f, init):
        ref = self.ref
        F, n = points_f.shape[0], points_f.shape[1]
        K = len(init)
        logits = []
        for f in range(F):
            to_model, _, mb = ref.frame(bones_f[f])
            z = ref.pose_code(bones_f[f])
            xp = ref.pin("pin_d", ref.apply(to_model, points_f[f]), z)
            with torch.no_grad():
                q, valid, _ = self.candidates(mb, xp.detach(), init)
            idx = torch.nonzero(valid).flatten()
            owner = idx // K
            q0 = q[idx]
            Jinv = torch.linalg.inv(R.lbs_jacobian(ref, q0, mb))
            lq, _ = ref.lbs(q0, mb)
            qq = q0 - R.CappedImplicit.apply(lq - xp[owner], Jinv)
            s_valid = ref.occupancy(ref.pin("pin_c", qq, z), z)
            s = torch.zeros(n * K, dtype=s_valid.dtype).index_put((idx,), s_valid).reshape(n, K)
            logits.append(torch_fast.snarf_blend(s, valid.reshape(n, K)))
        logit = torch.stack(logits)
        return tf.binary_cross_entropy_with_logits(logit, labels_f.double(), reduction="mean")


VARIANTS = ("reference", "fast-nomerge", "fast-unfused", "fast-blockdiag", "fast-masked", "fast-chunk0",
            "fast")


def make(variant, ref):
    if variant == "reference":
        return Reference(ref)
    if variant == "fast":
        return torch_fast.Fast(ref)
    if variant == "fast-blockdiag":
        return torch_fast.Fast(ref, fused=True)
    if variant == "fast-nomerge":
        return torch_fast.Fast(ref, merge=0)
    if variant == "fast-unfused":
        return torch_fast.Fast(ref, fused=False)
    if variant == "fast-masked":
        return torch_fast.Fast(ref, masked=True)
    if variant.startswith("fast-chunk"):
        return torch_fast.Fast(ref, chunk=int(variant[len("fast-chunk"):]))
    sys.exit(f"torch_bench.py: unknown variant '{variant}'")


class Trainer:
    """A training step as ins_bench's: zero the gradients, the loss of two frames and its
    backward, the whole gradient's L2 norm clipped, Adam with the two learning-rate groups."""

    def __init__(self, impl, ref, cfg, world=1):
        self.impl, self.ref, self.cfg, self.world = impl, ref, cfg, world
        pin = [p for name, p in ref.p.items() if name.startswith("pin_")]
        rest = [p for name, p in ref.p.items() if not name.startswith("pin_")]
        self.params = pin + rest
        groups = [{"params": pin, "lr": cfg["lr_pin"]}, {"params": rest, "lr": cfg["lr_rest"]}]
        self.opt = torch.optim.Adam([g for g in groups if g["params"]], foreach=True)

    def step(self, bones2, pts2, labels2, init):
        for p in self.params:
            p.grad = None
        loss = self.impl.loss(bones2, pts2, labels2, init)
        loss.backward()
        if self.world > 1:  # each process had 1/world of the points: the mean of the means
            loss = average(loss.detach().reshape(1), self.world)
            for p in self.params:
                if p.grad is None:
                    p.grad = torch.zeros_like(p)
            flat = average(torch.cat([p.grad.reshape(-1) for p in self.params]), self.world)
            for p, g in zip(self.params, torch.split(flat, [p.numel() for p in self.params])):
                p.grad.copy_(g.reshape(p.shape))
        norm = torch.nn.utils.clip_grad_norm_(self.params, self.cfg["clip_norm"])
        self.opt.step()
        return float(loss), float(norm)


REPEATS = 1


def set_threads(threads):
    """torch.set_num_threads sizes PyTorch's OpenMP pool, but Debian's PyTorch multiplies
    through OpenBLAS's pthreads build (BLAS_INFO=generic), whose own pool is one thread a
    core whatever that says: size both, so that a row's thread count is the threads it
    runs (and P processes do not put P x cores threads on the cores)."""
    torch.set_num_threads(threads)
    os.environ["OPENBLAS_NUM_THREADS"] = str(threads)  # for the processes started from here
    try:
        ctypes.CDLL("libopenblas.so.0").openblas_set_num_threads(threads)
    except (OSError, AttributeError):
        pass  # another BLAS: PyTorch's own setting is all there is


def average(x, world):
    """x summed over the processes, over their number (every process gets the same)."""
    dist.all_reduce(x)
    return x / world


def rate(fn, n, seconds):
    """Points per second of fn (n points a call) from its fastest call, calls repeated for
    >= seconds, REPEATS times (as ins_bench times the C passes): (per wall-clock second, per
    CPU-second of this process)."""
    parallel = dist.is_initialized()
    fn()  # warm-up: allocator, OpenMP pool
    best, best_cpu = math.inf, math.inf
    for _ in range(REPEATS):
        t0 = time.perf_counter()
        while True:
            if parallel:
                dist.barrier()
            c0, p0 = time.perf_counter(), time.process_time()
            fn()
            if parallel:
                dist.barrier()
            t, p = time.perf_counter(), time.process_time()
            best, best_cpu = min(best, t - c0), min(best_cpu, max(p - p0, 1e-9))
            done = torch.tensor([int(t - t0 >= seconds)])
            if parallel:  # the first process's clock decides, so that all stop together
                dist.broadcast(done, 0)
            if done.item():
                break
    return n / best, n / best_cpu


def compare(variants, arrays, cfg, bones2, xd, xc, labels, rounds):
    """Every variant's fastest call of each pass, the variants' calls interleaved round by
    round so that the machine's load changes hit them alike. Lines '# ...' on stderr."""
    n, J = xd.shape[0], cfg["n_bones"]
    K = cfg["train_init_bones"]
    init = [k * J // K for k in range(K)]
    pts2, lab2 = xd[: 2 * (n // 2)].reshape(2, n // 2, 3), labels[: 2 * (n // 2)].reshape(2, n // 2)
    impls = {}
    for v in variants:
        ref = R.Reference(cfg, arrays, torch.float32)
        impl = make(v, ref)
        impls[v] = (impl, Trainer(impl, ref, cfg))
    passes = {"query": (lambda i, t: i.query(bones2[0], xd), n),
              "repose": (lambda i, t: i.repose(bones2[0], xc), n),
              "train": (lambda i, t: t.step(bones2, pts2, lab2, init), 2 * (n // 2))}
    best = {(v, p): math.inf for v in variants for p in passes}
    for p, (fn, pts) in passes.items():
        for v in variants:
            fn(*impls[v])  # warm-up
        for _ in range(rounds):
            for v in variants:
                t0 = time.perf_counter()
                fn(*impls[v])
                best[v, p] = min(best[v, p], time.perf_counter() - t0)
    for v in variants:
        cells = " ".join(f"{p} {passes[p][1] / best[v, p]:.0f}" for p in passes)
        print(f"# {v}: {cells} pts/s (fastest of {rounds} interleaved calls)", file=sys.stderr)


def load(model, inputs, n):
    arrays, meta = R.read_safetensors(model)
    cfg = json.loads(meta["config"])
    J = cfg["n_bones"]
    raw = np.fromfile(inputs, dtype="<f4")
    sizes = [2 * J * 12, n * 3, n * 3, n]
    if raw.size != sum(sizes):
        sys.exit(f"torch_bench.py: {inputs} holds {raw.size} floats, expected {sum(sizes)}")
    parts = np.split(raw, np.cumsum(sizes)[:-1])
    bones2 = torch.tensor(parts[0].reshape(2, J, 3, 4))
    xd = torch.tensor(parts[1].reshape(n, 3))
    xc = torch.tensor(parts[2].reshape(n, 3))
    labels = torch.tensor(parts[3])
    return arrays, cfg, bones2, xd, xc, labels


def gather(x, world):
    """The processes' parts of x, in process order."""
    parts = [torch.empty_like(x) for _ in range(world)]
    dist.all_gather(parts, x.contiguous())
    return torch.cat(parts)


def run(variant, arrays, cfg, bones2, xd, xc, labels, seconds, check=None, rank=0, world=1):
    """(query, valid rate, repose, train points/s, mean iterations, the checks' 5 numbers);
    with world > 1 this process's part of every pass, the rates those of all the parts."""
    n, J = xd.shape[0], cfg["n_bones"]

    def part(x, axis=0):
        m = x.shape[axis] // world
        return x.narrow(axis, rank * m, m)

    ref = R.Reference(cfg, arrays, torch.float32)  # fresh parameters: training changes them
    impl = make(variant, ref)
    xd_p, xc_p = part(xd), part(xc)
    logit, valid, iters = impl.query(bones2[0], xd_p)
    rep = impl.repose(bones2[0], xc_p)
    if world > 1:
        logit, rep = gather(logit, world), gather(rep, world)
        valid = gather(valid.to(torch.uint8), world).bool()
        if isinstance(iters, int):
            total = torch.tensor([iters], dtype=torch.float64)
            dist.all_reduce(total)
            iters = int(total.item())
    mean_iters = iters / valid.numel() if isinstance(iters, int) else float("nan")
    K = cfg["train_init_bones"]
    init = [k * J // K for k in range(K)]
    pts2, lab2 = xd[: 2 * (n // 2)].reshape(2, n // 2, 3), labels[: 2 * (n // 2)].reshape(2, n // 2)
    pts2, lab2 = part(pts2, 1), part(lab2, 1)
    trainer = Trainer(impl, ref, cfg, world)
    loss, gnorm = trainer.step(bones2, pts2, lab2, init)
    checks = [float("nan")] * 5
    if check is not None:
        c_logit, c_rep, c_loss, c_gnorm = check
        checks = [float((logit - c_logit).abs().max()), float((rep - c_rep).abs().max()),
                  abs(loss - c_loss) / abs(c_loss), abs(gnorm - c_gnorm) / abs(c_gnorm),
                  int(((logit == R.NO_ROOT_LOGIT) != (c_logit == R.NO_ROOT_LOGIT)).sum())]
    q_pps = rate(lambda: impl.query(bones2[0], xd_p), n, seconds)
    r_pps = rate(lambda: impl.repose(bones2[0], xc_p), n, seconds)
    t_pps = rate(lambda: trainer.step(bones2, pts2, lab2, init), 2 * (n // 2), seconds)
    return q_pps, float(valid.float().mean()), r_pps, t_pps, mean_iters, checks


def worker(rank, world, threads, rendezvous, job, results):
    """One of --processes P: its part of run(), the first process's result into results."""
    set_threads(threads)
    dist.init_process_group("gloo", init_method="file://" + rendezvous, rank=rank,
                            world_size=world)
    global REPEATS
    REPEATS = job["repeats"]
    result = run(*job["args"], rank=rank, world=world)
    if rank == 0:
        results.put(result)
    dist.barrier()
    dist.destroy_process_group()


def run_processes(world, threads, args):
    """run() on world processes of threads threads each."""
    with tempfile.TemporaryDirectory() as tmp:
        ctx = mp.get_context("spawn")
        results = ctx.SimpleQueue()
        job = {"args": args, "repeats": REPEATS}
        mp.spawn(worker, args=(world, threads, os.path.join(tmp, "rendezvous"), job, results),
                 nprocs=world)
        return results.get()


def main(argv):
    global REPEATS
    args, variant, variants, check_path, processes = [], "fast", 0, None, 1
    i = 1
    while i < len(argv):
        if argv[i] in ("-h", "--help"):
            print(__doc__.strip())
            return
        if argv[i] == "--variant" and i + 1 < len(argv):
            variant, i = argv[i + 1], i + 2
        elif argv[i] == "--check" and i + 1 < len(argv):
            check_path, i = argv[i + 1], i + 2
        elif argv[i] == "--repeats" and i + 1 < len(argv):
            REPEATS, i = int(argv[i + 1]), i + 2
        elif argv[i] == "--processes" and i + 1 < len(argv):
            processes, i = int(argv[i + 1]), i + 2
        elif argv[i] == "--variants" and i + 1 < len(argv):
            variants, i = int(argv[i + 1]), i + 2
        else:
            args.append(argv[i])
            i += 1
    if len(args) != 5:
        sys.exit(__doc__)
    model, inputs, n, threads, seconds = args[0], args[1], int(args[2]), int(args[3]), float(args[4])
    set_threads(threads)
    arrays, cfg, bones2, xd, xc, labels = load(model, inputs, n)
    check = None
    if check_path:
        raw = np.fromfile(check_path, dtype="<f4")
        if raw.size != 4 * n + 2:
            sys.exit(f"torch_bench.py: {check_path} holds {raw.size} floats, expected {4 * n + 2}")
        check = (torch.tensor(raw[:n]), torch.tensor(raw[n:4 * n].reshape(n, 3)),
                 float(raw[4 * n]), float(raw[4 * n + 1]))
    if processes < 1 or n % (2 * processes):
        sys.exit(f"torch_bench.py: --processes {processes}: a count that divides N/2 ({n // 2})")
    if variants:
        compare(VARIANTS, arrays, cfg, bones2, xd, xc, labels, variants)
    job = (variant, arrays, cfg, bones2, xd, xc, labels, seconds, check)
    if processes > 1:
        result = run_processes(processes, threads, job)
    else:
        result = run(*job)
    q, valid, rp, t, it, checks = result
    print(",".join([f"{q[0]:.1f}", f"{valid:.4f}", f"{rp[0]:.1f}", f"{t[0]:.1f}", f"{it:.3f}"]
                   + [f"{c:.3g}" for c in checks]))


if __name__ == "__main__":
    main(sys.argv)
