#!/usr/bin/env python3
"""The numpy peer of elevib's CPU kernel: the same modal models, an exact modal recursion
vectorised across variants, as anyone with the models and numpy would write it.

Input: the `elevib bench` batch written by `cargo run --release --example export_packed --
DIR` (each distinct model's complex modes lambda_j, input weights b_j, output rows cz and
feedthrough d, in the packed layout of src/reduced/layout.rs; each variant's step and
eccentric input). Per model, from lambda and dt, the exact discrete propagator of
z' = lambda z + b u with u linear over a step (first-order hold):

    z+ = e^{x} z + dt b ((phi1 - phi2) u0 + phi2 u1),  x = lambda dt,
    phi1 = (e^x - 1) / x,  phi2 = (e^x - 1 - x) / x^2,

and the outputs y = Re(sum_j cz_j z_j) + d u (the cabin acceleration and every segment
stress; elevib's metrics do not read the frame). All variants advance together: the
states are one (models, variants per model, slots) complex array, the outputs one batched
matrix product per step, the eccentric input a phasor turned per step. The metrics are the
running extremes of every output (stress max / min, acceleration peak); the Wk filter,
P-P half-cycles, rainflow and spectrum that elevib's figure includes are not computed here
(they do not vectorise across variants in numpy), so this peer does less per step than
elevib's "integrate only" figure.

The run starts in the exact periodic steady state of the continuous system at the window
opening, as elevib's steady start does (elevib's is that of its RK4 recursion), integrates
the window's steps, and checks its stress peak and acceleration peak against elevib's
(they differ by the two recursions' discretisation, about 1e-5 relative at dt = 1 ms).

Usage:
    cargo run --release --example export_packed -- /tmp/peer
    taskset -c 1 python3 scripts/numpy_peer.py /tmp/peer [--repeats 3]
    # alternated with elevib, medians and ratios of one run:
    taskset -c 1 python3 scripts/numpy_peer.py /tmp/peer --elevib target/release/elevib \
        --rounds 5 [--precision f64,f32,f64/avx2,f32/avx2]
One thread: the BLAS thread count is pinned to 1 before numpy is imported (override with
OPENBLAS_NUM_THREADS etc. if you want the library's default).
"""
import argparse
import json
import os
import statistics
import subprocess
import sys
import time

for var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS", "BLIS_NUM_THREADS"):
    os.environ.setdefault(var, "1")

import numpy as np  # noqa: E402


def phis(x):
    """phi1, phi2 of complex x, by series where cancellation would cost digits."""
    small = np.abs(x) < 1e-2
    xs = np.where(small, 1.0, x)
    em1 = np.expm1(xs)
    p1 = np.where(small, 1 + x / 2 + x * x / 6 + x**3 / 24, em1 / xs)
    p2 = np.where(small, 0.5 + x / 6 + x * x / 24 + x**3 / 120, (em1 - xs) / (xs * xs))
    return p1, p2


class Batch:
    """Every variant of the export, grouped by (model, dt) with equal group sizes padded."""

    def __init__(self, folder):
        with open(os.path.join(folder, "index.json")) as f:
            index = json.load(f)
        data = np.fromfile(os.path.join(folder, "models.f64"), dtype="<f8")
        self.variants = index["variants"]
        self.reference = index["elevib_metrics"]
        models = index["models"]
        groups = {}
        for i, v in enumerate(self.variants):
            groups.setdefault((v["model"], v["dt"]), []).append(i)
        self.groups = list(groups.values())
        self.width = max(len(g) for g in self.groups)
        slots = max(m["slots"] for m in models)
        outputs = models[0]["outputs"]
        # Outputs kept: the cabin acceleration and the stresses (not the frame).
        self.keep = np.array([0] + list(range(2, outputs)))
        ng, nv, no = len(self.groups), self.width, len(self.keep)
        self.P = np.zeros((ng, 1, slots), complex)
        self.Q0 = np.zeros((ng, 1, slots), complex)
        self.Q1 = np.zeros((ng, 1, slots), complex)
        # y = Re(z . cz) = [Re z, Im z] . [Re cz; -Im cz]: the state viewed as float64
        # pairs times this stacked matrix.
        self.C = np.zeros((ng, 2 * slots, no))
        self.D = np.zeros((ng, 1, no))
        self.static = np.zeros((ng, 1, no))
        self.Z = np.zeros((ng, nv, slots), complex)
        self.W = np.zeros((ng, nv), complex)  # eccentric amplitude (k2 e + i c2 e Omega)
        self.phasor = np.zeros((ng, nv), complex)  # e^{i theta} at the current step
        self.rot = np.ones((ng, nv), complex)  # e^{i Omega dt}
        self.steps = None
        self.dt = None
        for g, members in enumerate(self.groups):
            m = models[self.variants[members[0]]["model"]]
            dt = self.variants[members[0]]["dt"]
            o, s, stride = m["offset"], m["slots"], m["cz_stride"]
            blk = lambda at, n: data[o + at : o + at + n]  # noqa: E731
            lam = blk(m["lam_re"], s) + 1j * blk(m["lam_im"], s)
            # The packed A1 weight is dt/6 b at the model's own step.
            b = (blk(m["a_end_re"], s) + 1j * blk(m["a_end_im"], s)) * 6.0 / m["dt"]
            x = lam * dt
            p1, p2 = phis(x)
            self.P[g, 0, :s] = np.exp(x)
            self.Q0[g, 0, :s] = b * dt * (p1 - p2)
            self.Q1[g, 0, :s] = b * dt * p2
            czr = blk(m["cz_re"], s * stride).reshape(s, stride)[:, self.keep]
            czi = blk(m["cz_im"], s * stride).reshape(s, stride)[:, self.keep]
            self.C[g, 0 : 2 * s : 2, :] = czr
            self.C[g, 1 : 2 * s : 2, :] = -czi
            self.D[g, 0, :] = blk(m["d"], outputs)[self.keep]
            self.static[g, 0, 1:] = blk(m["static_top"], outputs - 2)
            for k, i in enumerate(members):
                v = self.variants[i]
                steps = v["steps"] - v["first_step"]
                if self.steps not in (None, steps) or self.dt not in (None, dt):
                    sys.exit("numpy_peer: the batch must share one step and step count")
                self.steps, self.dt = steps, dt
                t0 = v["first_step"] * dt
                theta = v["omega"] * (t0 - v["phase_t0"]) + v["phase"]
                self.W[g, k] = v["ecc_k"] + 1j * v["ecc_c"]
                self.phasor[g, k] = np.exp(1j * theta)
                self.rot[g, k] = np.exp(1j * v["omega"] * dt)
                # Steady state of z' = lambda z + b Re(W e^{i Omega t}) at t0.
                w = self.W[g, k] * self.phasor[g, k]
                om = 1j * v["omega"]
                self.Z[g, k, :s] = 0.5 * b * (w / (om - lam) + np.conj(w) / (-om - lam))
        self.live = np.zeros((ng, nv), bool)
        for g, members in enumerate(self.groups):
            self.live[g, : len(members)] = True

    def run(self):
        """Integrates every variant over the window; returns (seconds, variant-steps, ymax, ymin)."""
        Z, P, Q0, Q1, C, D = self.Z.copy(), self.P, self.Q0, self.Q1, self.C, self.D
        ph, W, rot = self.phasor.copy(), self.W, self.rot
        u0 = (W * ph).real
        ymax = np.full(Z.shape[:2] + (C.shape[2],), -np.inf)
        ymin = np.full_like(ymax, np.inf)
        Zf = Z.view(np.float64)
        t = time.perf_counter()
        for _ in range(self.steps):
            ph *= rot
            u1 = (W * ph).real
            Z *= P
            Z += Q0 * u0[..., None]
            Z += Q1 * u1[..., None]
            y = np.matmul(Zf, C)
            y += D * u1[..., None]
            np.maximum(ymax, y, out=ymax)
            np.minimum(ymin, y, out=ymin)
            u0 = u1
        seconds = time.perf_counter() - t
        return seconds, int(self.live.sum()) * self.steps, ymax, ymin

    def check(self, ymax, ymin):
        """Largest relative deviation of the stress peak and the acceleration peak from elevib's."""
        worst = [0.0, 0.0]
        for g, members in enumerate(self.groups):
            for k, i in enumerate(members):
                ref = self.reference[i]
                smax = (self.static[g, 0, 1:] + ymax[g, k, 1:]).max() * 1e-6
                apk = max(ymax[g, k, 0], -ymin[g, k, 0])
                worst[0] = max(worst[0], abs(smax - ref["stress_max_mpa"]) / ref["stress_max_mpa"])
                worst[1] = max(worst[1], abs(apk - ref["acc_peak"]) / ref["acc_peak"])
        return worst


def elevib_rate(binary, run, variants):
    """One `elevib bench --threads 1` run of `run` ("f64" or "f64/avx2": the precision and
    optionally the CPU kernel): its integrate-only variant-steps/s, and the rate it would
    have with its integrate phase at the floor (the useful multiply-adds at the core's
    peak, `floor` in the bench report) and its metrics as they are."""
    precision, _, kernel = run.partition("/")
    cmd = [binary, "bench", "--threads", "1", "--variants", str(variants), "--repeats", "3", "--json"]
    if precision != "f64":
        cmd += ["--precision", precision]
    if kernel:
        cmd += ["--cpu-kernel", kernel]
    out = subprocess.run(cmd, check=True, capture_output=True, text=True).stdout
    cpu = json.loads(out)["cpu"]
    only = cpu["integrate_only"]
    vsteps = only["variant_steps_per_s"] * only["median_s"]
    ceiling = vsteps / (cpu["floor"]["floor_s"] + cpu["phases"]["metrics_s"])
    return only["variant_steps_per_s"], ceiling


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("folder", help="the folder export_packed wrote")
    ap.add_argument("--repeats", type=int, default=3, help="timed runs per round (median)")
    ap.add_argument("--elevib", help="elevib binary to alternate with (bench --threads 1)")
    ap.add_argument("--rounds", type=int, default=3, help="alternated rounds with --elevib")
    ap.add_argument(
        "--precision",
        default="f64",
        help="elevib runs, comma-separated: a precision, optionally /KERNEL (f64,f32,f64/avx2)",
    )
    a = ap.parse_args()
    batch = Batch(a.folder)
    n_var = len(batch.variants)
    print(
        f"numpy_peer: numpy {np.__version__}, {n_var} variants in {len(batch.groups)} groups, "
        f"{batch.Z.shape[2]} slots, {batch.C.shape[2]} outputs, {batch.steps} steps of {batch.dt:g} s"
    )
    precisions = a.precision.split(",")
    rounds = a.rounds if a.elevib else 1
    peer, ours, ceilings = [], {p: [] for p in precisions}, {p: [] for p in precisions}
    for r in range(rounds):
        if a.elevib:
            for p in precisions:
                rate, ceiling = elevib_rate(a.elevib, p, n_var)
                ours[p].append(rate)
                ceilings[p].append(ceiling)
        times = []
        for _ in range(a.repeats):
            sec, vsteps, ymax, ymin = batch.run()
            times.append(sec)
        rate = vsteps / statistics.median(times)
        peer.append(rate)
        line = f"round {r + 1}: numpy {rate:.3e} variant-steps/s"
        for p in precisions if a.elevib else []:
            line += f", elevib {p} {ours[p][-1]:.3e} ({ours[p][-1] / rate:.2f}x)"
        print(line)
    dev = batch.check(ymax, ymin)
    print(f"check against elevib: stress peak {dev[0]:.1e}, acceleration peak {dev[1]:.1e} relative")
    med = statistics.median(peer)
    print(f"numpy peer: median {med:.3e} variant-steps/s over {rounds} round(s)")
    for p in precisions if a.elevib else []:
        m = statistics.median(ours[p])
        ratios = [o / q for o, q in zip(ours[p], peer)]
        print(
            f"elevib {p} integrate only: median {m:.3e} variant-steps/s; ratio of the medians "
            f"{m / med:.2f}x, median of the rounds' ratios {statistics.median(ratios):.2f}x"
        )
        c = statistics.median(ceilings[p])
        print(
            f"elevib {p} with its integrate phase at the FMA floor and its metrics as measured: "
            f"{c:.3e} variant-steps/s, {c / med:.2f}x (the most a faster step loop alone can give)"
        )


if __name__ == "__main__":
    main()
