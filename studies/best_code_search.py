"""Can any 16-point code in R^7 beat Hamming(7,4) at BLER 1e-2 over AWGN? A known-channel search.

Codes as the repo's: 16 codewords in R^7 with ``||x||^2 = 7`` each (power 1 per channel use),
the paper's SNR (``sigma^2 = 10^(-snr/10)``), uniform messages, exact maximum-likelihood decoding
(for equal-energy codewords over AWGN: the largest correlation ``<y, x_m>``). Four stages:

1. ``--starts`` random codes (i.i.d. Gaussian codewords scaled onto the sphere), and 4 more
   from BPSK Hamming(7,4) perturbed by N(0, 0.05^2), minimise the log of the union bound
   ``(1/16) sum_{i != j} Q(d_ij / 2 sigma)`` at ``--snr`` by Adam on the sphere (codeword
   ``x = sqrt(7) v / ||v||``), all starts as one batch.
2. The ``--refine`` random-start codes of lowest union bound are refined on a differentiable
   ML-decoding BLER estimate, ``E[1 - softmax(<y, x_j> / (t sigma^2))_m]`` over fresh noise
   each step (``t = 0.25``; at ``t = 1`` this is the posterior's error, as ``t -> 0`` it tends
   to the ML decoder's 0/1 error).
3. Screening: the ML BLER at ``--snr`` of Hamming, the codes of stage 1 and the refined ones,
   on the same ``--screen-blocks`` blocks (common random numbers).
4. Hamming, the random start of lowest union bound and the two refined codes of lowest screened
   BLER: ML BLER on ``--blocks`` fresh blocks at each SNR of 4.4..5.0 dB (step 0.1; common
   random numbers across the codes), the SNR at BLER 1e-2 by linear interpolation of log BLER
   between the two bracketing SNRs with its 95% interval from a parametric bootstrap of those
   two points (2,000 draws of binomial error counts), and each code against Hamming at the SNR
   nearest 4.73 dB on ``--paired-blocks`` fresh blocks: the paired 95% interval of the BLER
   difference from the discordant blocks (one code wrong, the other right), and the same in dB
   of SNR through the slope of Hamming's log BLER there.

The geometry of the best union-bound code is described (cosines, antipodal pairs orthogonal to
the rest, the dimension of the rest). Every code's distance profile
(:func:`effcomm.codes.distance_profile`) is printed beside Hamming's, and SP59's SNR at BLER
1e-2 (:func:`effcomm.baselines.bounds.sp59_bler`) beside.
The result of the run below is in studies/README.md ("The best 16-point code in R^7").

    OMP_NUM_THREADS=1 nice -n 10 .venv/bin/python studies/best_code_search.py   # ~3 CPU-minutes
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np
import torch
from scipy import optimize
from torch import Tensor

from effcomm.baselines.bounds import sp59_bler
from effcomm.channels.base import noise_var_from_snr_db
from effcomm.codes import Hamming74, distance_histogram, distance_profile, union_bound_bler
from effcomm.stats import binomial_estimate

K, N = 16, 7
TARGET = 1e-2
SNR_GRID = tuple(round(4.4 + 0.1 * i, 1) for i in range(7))
Z95 = 1.959963984540054


def on_sphere(v: Tensor) -> Tensor:
    """``[..., K, N]`` -> each codeword scaled to ``||x||^2 = N``."""
    return math.sqrt(N) * v / v.norm(dim=-1, keepdim=True)


def log_union_bound(x: Tensor, sigma: float) -> Tensor:
    """``[S, K, N]`` codebooks -> ``[S]`` log union bounds at noise std ``sigma``."""
    d2 = (x[:, :, None, :] - x[:, None, :, :]).square().sum(-1)  # [S, K, K]
    off = ~torch.eye(K, dtype=torch.bool)
    d = d2[:, off].clamp_min(1e-12).sqrt()  # [S, K (K - 1)]
    # log Q(z) = log(erfc(z / sqrt 2) / 2), stable for large z through erfcx
    z = d / (2 * sigma) / math.sqrt(2)
    log_q = torch.log(torch.special.erfcx(z) / 2) - z.square()
    return torch.logsumexp(log_q, dim=-1) - math.log(K)


def search_union_bound(starts: int, snr_db: float, steps: int, gen: torch.Generator) -> Tensor:
    """Stage 1: ``[starts + 4, K, N]`` codes optimised on the union bound."""
    sigma = math.sqrt(noise_var_from_snr_db(snr_db))
    v = torch.randn(starts, K, N, generator=gen, dtype=torch.float64)
    ham = Hamming74().symbols.to(torch.float64)
    v = torch.cat([v, ham + 0.05 * torch.randn(4, K, N, generator=gen, dtype=torch.float64)])
    v.requires_grad_(True)
    opt = torch.optim.Adam([v], lr=0.02)
    sched = torch.optim.lr_scheduler.CosineAnnealingLR(opt, steps, eta_min=1e-4)
    for _ in range(steps):
        opt.zero_grad()
        log_union_bound(on_sphere(v), sigma).sum().backward()
        opt.step()
        sched.step()
        with torch.no_grad():  # keep v on the sphere so that Adam's steps stay comparable
            v.copy_(on_sphere(v))
    return on_sphere(v.detach())


def refine_ml(x0: Tensor, snr_db: float, steps: int, gen: torch.Generator) -> Tensor:
    """Stage 2: ``[S, K, N]`` codes refined on a smoothed ML-decoding BLER estimate."""
    var = noise_var_from_snr_db(snr_db)
    sigma, temp, per_msg = math.sqrt(var), 0.25, 256
    v = x0.clone().requires_grad_(True)
    opt = torch.optim.Adam([v], lr=3e-3)
    msg = torch.arange(K).repeat_interleave(per_msg)  # [B]
    for _ in range(steps):
        x = on_sphere(v)  # [S, K, N]
        noise = sigma * torch.randn(x.shape[0], msg.numel(), N, generator=gen, dtype=x.dtype)
        y = x[:, msg, :] + noise  # [S, B, N]
        scores = torch.einsum("sbn,skn->sbk", y, x) / (temp * var)  # [S, B, K]
        p_right = scores.softmax(-1).gather(-1, msg.expand(x.shape[0], -1)[..., None])
        loss = (1 - p_right).mean(dim=(1, 2))  # [S]
        opt.zero_grad()
        loss.sum().backward()
        opt.step()
        with torch.no_grad():
            v.copy_(on_sphere(v))
    return on_sphere(v.detach())


def ml_errors(codes: Tensor, snr_db: float, blocks: int, seed: int, batch: int = 500_000):
    """ML block errors ``[C]`` (int64) and the per-block error masks' discordance with code 0.

    The same messages and noise for every code (common random numbers), float32, in batches.
    Returns ``(errors [C], only_first [C], only_other [C])``: blocks where code 0 errs and code
    c does not, and the reverse.
    """
    gen = torch.Generator().manual_seed(seed)
    sigma = math.sqrt(noise_var_from_snr_db(snr_db))
    c32 = codes.to(torch.float32)  # [C, K, N]
    n_codes = c32.shape[0]
    errors = torch.zeros(n_codes, dtype=torch.int64)
    only_first = torch.zeros(n_codes, dtype=torch.int64)
    only_other = torch.zeros(n_codes, dtype=torch.int64)
    done = 0
    while done < blocks:
        b = min(batch, blocks - done)
        m = torch.randint(K, (b,), generator=gen)
        noise = sigma * torch.randn(b, N, generator=gen)
        wrong = []
        for c in range(n_codes):
            y = c32[c][m] + noise  # [b, N]
            wrong.append((y @ c32[c].T).argmax(-1) != m)  # [b]
        w = torch.stack(wrong)  # [C, b]
        errors += w.sum(1)
        only_first += (w[0] & ~w).sum(1)
        only_other += (~w[0] & w).sum(1)
        done += b
    return errors, only_first, only_other


def crossing(snrs, errors, blocks: int, rng: np.random.Generator) -> tuple[float, float, float]:
    """SNR at BLER 1e-2 (log-linear between the bracketing points) and its bootstrap 95% CI."""
    p = np.asarray(errors, dtype=np.float64) / blocks
    below = np.flatnonzero(p <= TARGET)
    if below.size == 0 or below[0] == 0:
        return math.nan, math.nan, math.nan
    i = below[0]

    def cross(p0, p1):
        s0, s1 = snrs[i - 1], snrs[i]
        return s0 + (math.log(TARGET) - np.log(p0)) / (np.log(p1) - np.log(p0)) * (s1 - s0)

    boot = cross(rng.binomial(blocks, p[i - 1], 2000) / blocks, rng.binomial(blocks, p[i], 2000)
                 / blocks)  # fmt: skip
    lo, hi = np.percentile(boot, [2.5, 97.5])
    return float(cross(p[i - 1], p[i])), float(lo), float(hi)


def sp59_crossing() -> float:
    return optimize.brentq(lambda s: math.log(sp59_bler(s)) - math.log(TARGET), 3.0, 6.0, xtol=1e-6)


def profile_row(name: str, code: Tensor, snr_db: float) -> str:
    p = distance_profile(code)
    hist = distance_histogram(p.distances)
    top = ", ".join(f"{k:.2f}:{v}" for k, v in list(hist.items())[:3])
    nd = p.nearest_distance
    return (
        f"{name:<10} d_min {p.min_distance:.3f}  mean {p.mean_distance:.3f}  pairs at d_min "
        f"(2%) {p.min_pairs:>3}  neighbours/codeword {p.nearest_neighbours:.2f} (max "
        f"{p.max_nearest_neighbours})  nearest per codeword {float(nd.min()):.2f}.."
        f"{float(nd.max()):.2f}  UB({snr_db:g} dB) {union_bound_bler(code, snr_db):.4g}  "
        f"lowest bins {top}"
    )


def same_distances(a: Tensor, b: Tensor, tol: float = 1e-3) -> bool:
    """Whether two codes have the same multiset of pairwise distances (within ``tol``): equal
    distance profiles, e.g. a rotation or reflection of the same code."""
    da, db = distance_profile(a).distances, distance_profile(b).distances
    return bool((da - db).abs().max() <= tol)


def structure(code: Tensor) -> list[str]:
    """A description of a ``[K, N]`` code's geometry: its cosines, the antipodal pairs that are
    orthogonal to every other codeword, and the dimension and cosines of the rest."""
    cos = (code @ code.T / N).numpy()  # [K, K]
    iu = np.triu_indices(K, 1)
    values, counts = np.unique(np.round(cos[iu], 3) + 0.0, return_counts=True)
    pairs = zip(values, counts, strict=True)
    lines = ["cosines between codewords (pairs, rounded to 0.001): "
             + ", ".join(f"{v:+.3f}: {c}" for v, c in pairs)]  # fmt: skip
    antipodal = {i for i in range(K) if (cos[i] < -0.999).any()}
    others = [[j for j in range(K) if j != i and cos[i, j] > -0.999] for i in range(K)]
    split = [i for i in antipodal if all(abs(cos[i, j]) < 1e-3 for j in others[i])]
    rest = [i for i in range(K) if i not in split]
    sv = np.linalg.svd(code[rest].numpy(), compute_uv=False)
    rank = int((sv > 1e-6 * sv[0]).sum())
    rows = {tuple(sorted(np.round(cos[i, [j for j in rest if j != i]], 3) + 0.0)) for i in rest}
    per = "; the same cosines from every one of them: " + ", ".join(
        f"{v:+.3f} x{c}" for v, c in zip(*np.unique(next(iter(rows)), return_counts=True),
                                         strict=True)) if len(rows) == 1 else ""  # fmt: skip
    lines.append(f"{len(split)} codewords in antipodal pairs orthogonal to all other codewords; "
                 f"the other {len(rest)} span {rank} dimensions{per}")  # fmt: skip
    return lines


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--starts", type=int, default=1000, help="random starts (stage 1)")
    ap.add_argument("--steps", type=int, default=1000, help="Adam steps of stage 1")
    ap.add_argument("--snr", type=float, default=4.7, help="SNR (dB) of the objectives")
    ap.add_argument("--refine", type=int, default=16, help="codes refined in stage 2")
    ap.add_argument("--refine-steps", type=int, default=400, help="Adam steps of stage 2")
    ap.add_argument("--screen-blocks", type=int, default=1_000_000, help="blocks, stage 3")
    ap.add_argument("--blocks", type=int, default=10_000_000, help="blocks per SNR, stage 4")
    ap.add_argument("--paired-blocks", type=int, default=40_000_000,
                    help="blocks of the paired comparison with Hamming")  # fmt: skip
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    if not (args.starts >= 2 and 2 <= args.refine <= args.starts):
        raise SystemExit("need --starts >= 2 and 2 <= --refine <= --starts")
    torch.set_num_threads(1)
    gen = torch.Generator().manual_seed(args.seed)
    ham = Hamming74().symbols.to(torch.float64)  # [K, N]
    t0 = time.process_time()

    codes = search_union_bound(args.starts, args.snr, args.steps, gen)
    sigma = math.sqrt(noise_var_from_snr_db(args.snr))
    ub = log_union_bound(codes, sigma).exp()
    ub_ham = float(log_union_bound(ham[None], sigma).exp())
    rand_ub, ham_ub = ub[: args.starts], ub[args.starts :]
    order = rand_ub.argsort()
    best_ub = codes[order[0]]
    at_best = int((rand_ub <= float(rand_ub[order[0]]) * (1 + 1e-6)).sum())
    cpu = time.process_time() - t0
    print(f"stage 1: {args.starts} random starts and 4 Hamming starts, {args.steps} Adam steps "
          f"on the union bound at {args.snr:g} dB ({cpu:.0f} CPU s)")  # fmt: skip
    q = torch.quantile(rand_ub, torch.tensor([0.0, 0.1, 0.5, 0.9], dtype=ub.dtype)).tolist()
    print(f"  union bound: Hamming {ub_ham:.6f}; random starts best {q[0]:.6f}, 10% {q[1]:.6f}, "
          f"median {q[2]:.6f}, 90% {q[3]:.6f}; {int((rand_ub < ub_ham * (1 - 1e-6)).sum())} "
          f"below Hamming's; {at_best} within 1e-6 of the best, "
          f"{sum(same_distances(c, best_ub) for c in codes[order[:at_best]][:50])} of the "
          f"first min({at_best}, 50) with its distance profile; "
          f"{sum(same_distances(c, ham) for c in codes[: args.starts])} random starts end "
          "with Hamming's profile")  # fmt: skip
    back = sum(same_distances(c, ham) for c in codes[args.starts :])
    print(f"  the 4 Hamming starts: union bound {', '.join(f'{v:.6f}' for v in ham_ub.tolist())}"
          f"; {back} of 4 back at Hamming's distance profile")  # fmt: skip

    top = codes[order[: args.refine]]
    refined = refine_ml(top, args.snr, args.refine_steps, gen)
    print(f"stage 2: the {args.refine} best refined on the smoothed ML BLER "
          f"({time.process_time() - t0:.0f} CPU s)")  # fmt: skip

    pool = torch.cat([ham[None], top, refined])  # [1 + 2R, K, N]
    err, _, _ = ml_errors(pool, args.snr, args.screen_blocks, args.seed + 1)
    bler = err.double() / args.screen_blocks
    h = Z95 * torch.sqrt(bler * (1 - bler) / args.screen_blocks)
    cpu = time.process_time() - t0
    print(f"stage 3: ML BLER at {args.snr:g} dB on {args.screen_blocks:,} common blocks "
          f"({cpu:.0f} CPU s): Hamming {bler[0]:.5f} ± {h[0]:.5f}")  # fmt: skip
    r = args.refine
    before, after = bler[1 : 1 + r], bler[1 + r :]
    print(f"  union-bound codes: best {before.min():.5f}, median {before.median():.5f}; "
          f"refined: best {after.min():.5f}, median {after.median():.5f}")  # fmt: skip
    two = (after.argsort() + 1 + r)[:2]
    finalists = torch.cat([ham[None], best_ub[None], pool[two]])
    names = ["Hamming", "UB-best", "refined-1", "refined-2"]
    table = {s: ml_errors(finalists, s, args.blocks, args.seed + 2 + i)
             for i, s in enumerate(SNR_GRID)}  # fmt: skip
    print(f"stage 4: UB-best = the random start of lowest union bound; refined-1, -2 = the two "
          f"refined codes of lowest screened BLER. ML BLER on {args.blocks:,} fresh common "
          f"blocks per SNR ({time.process_time() - t0:.0f} CPU s in all)")  # fmt: skip
    print(f"{'SNR dB':<10}" + "".join(f"{n:>22}" for n in names))
    for s, (e, _, _) in table.items():
        cells = [binomial_estimate(int(v), args.blocks) for v in e]
        print(f"{s:<10g}" + "".join(f"{c.value:>13.5f} ± {c.ci95:.5f}" for c in cells))
    rng = np.random.default_rng(args.seed)
    print(f"SNR at BLER {TARGET:g} (95% bootstrap interval); SP59 {sp59_crossing():.3f} dB")
    for j, name in enumerate(names):
        x, lo, hi = crossing(SNR_GRID, [table[s][0][j] for s in SNR_GRID], args.blocks, rng)
        print(f"  {name:<10} {x:.3f} dB [{lo:.3f}, {hi:.3f}]")
    # Paired comparison with Hamming at the SNR nearest its crossing, on --paired-blocks fresh
    # blocks; the BLER ratio is turned into dB with the slope of Hamming's curve there.
    near = min(SNR_GRID, key=lambda s: abs(s - 4.73))
    e, only_ham, only_code = ml_errors(finalists, near, args.paired_blocks, args.seed + 100)
    n = args.paired_blocks
    p_ham = float(e[0]) / n
    hp = {s: float(table[s][0][0]) / args.blocks for s in SNR_GRID}
    slope = (math.log(hp[round(near + 0.1, 1)]) - math.log(hp[round(near - 0.1, 1)])) / 0.2
    print(f"paired against Hamming at {near:g} dB on {n:,} fresh common blocks (Hamming "
          f"{p_ham:.5f}; its log-BLER slope there {slope:.3f} per dB):")  # fmt: skip
    for j in range(1, len(names)):
        n01, n10 = int(only_ham[j]), int(only_code[j])
        diff = (n10 - n01) / n  # BLER(code) - BLER(Hamming)
        half = Z95 * math.sqrt(n10 + n01 - (n10 - n01) ** 2 / n) / n
        db, db_half = math.log1p(diff / p_ham) / -slope, half / p_ham / -slope
        print(f"  {names[j]:<10} BLER {diff:+.6f} ± {half:.6f} ({100 * diff / p_ham:+.2f}% ± "
              f"{100 * half / p_ham:.2f}%; {n10:,} blocks only the code errs, {n01:,} only "
              f"Hamming): needs {db:+.4f} ± {db_half:.4f} dB more SNR than Hamming")  # fmt: skip
    print("distance profiles (Euclidean, ||x||^2 = 7):")
    for name, code in zip(names, finalists, strict=True):
        print("  " + profile_row(name, code, args.snr))
    torch.set_printoptions(precision=4, sci_mode=False)
    print(f"UB-best (rows: codewords):\n{finalists[1]}")
    print("UB-best structure: " + "\n  ".join(structure(finalists[1])))
    print(f"CPU time {time.process_time() - t0:.0f} s")


if __name__ == "__main__":
    main()
