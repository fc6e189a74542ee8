#!/usr/bin/env python3
"""The GPU kernels on paper (docs/gpu-model.md): for `lanes` and `group` (shaders/rk4.wgsl)
at a slot / output count, with the model shared by many variants or distinct per variant,
what one variant-step moves from each memory level, its floating-point work, its memory
instructions, the occupancy its registers and workgroup memory allow, and the
variant-steps/s each limit gives on a device; the prediction is the smallest limit.

    python3 scripts/gpu_model.py                      # the kernels as shaders/rk4.wgsl has them
    python3 scripts/gpu_model.py --kernels proposed   # with the changes the doc proposes
    python3 scripts/gpu_model.py --measured target/gpu-check/gpu-check.json
        # the bench runs of a gpu-check, each beside its prediction

Counts are per variant, per step inside the analysis window, eccentric scenario (one live
input: the bench's), taken from the shader's loops; registers are estimates (live values
counted by hand: no vendor compiler was at hand), so occupancy is a range.
"""
import argparse
import json
import math
import sys

WORD = 4  # bytes of an f32 / u32

# Devices: public figures (SMs, boost clock, DRAM bandwidth, L2) and assumed ones (marked).
DEVICES = {
    "H100": dict(
        name="NVIDIA H100 SXM (3.35 TB/s, 67 f32 TFLOP/s, 50 MB L2)",
        sms=132, ghz=1.98, dram=3.35e12, l2=50e6,
        l2_bw=5.5e12,  # assumed: ~1.6x DRAM, as microbenchmarks report
        l1=256 * 1024, smem_max=228 * 1024, regs=65536, warps=64, blocks=32,
    ),
    "RTX4090": dict(
        name="NVIDIA GeForce RTX 4090 (1.01 TB/s, 82.6 f32 TFLOP/s, 72 MB L2)",
        sms=128, ghz=2.52, dram=1.008e12, l2=72e6,
        l2_bw=3.5e12,  # assumed
        l1=128 * 1024, smem_max=100 * 1024, regs=65536, warps=48, blocks=24,
    ),
}

# Per SM and clock: FP32 lanes (one FMA each), threads' memory instructions the load/store
# path retires (one coalesced warp instruction), warp instructions issued (4 schedulers).
FP32_LANES = 128
LSU_THREAD_OPS = 32
ISSUE_THREAD_OPS = 128
# An uncoalesced warp load (32 lanes, 32 lines) costs this many load/store slots.
UNCOALESCED = 32

# Default model at car position 50 m: (slots, outputs) per n, as the default truncation
# leaves them (elevib bench --segments N prints them).
DEFAULT_MODELS = {5: (25, 22), 20: (105, 82), 40: (181, 162)}


def lanes(s, o, shared, new, inputs=1):
    """Per-variant-step counts of rk4_lanes (one variant per invocation, 64 per workgroup)."""
    ns = o - 2
    blocks = math.ceil(o / 8)
    feed_inputs = inputs if new else 4
    # Coalesced per-variant words (rw, interleaved across lanes): the update reads and writes
    # z, every output block reads z again; each stress reads and writes 4 words.
    rw = 2 * s + 2 * s + 2 * s * blocks + 8 * ns
    # Model words (blk): P, the live input's three complex weights, per block the
    # feedthrough and 16 cz words per slot.
    model = 2 * s + 6 * inputs * s + blocks * (8 * feed_inputs + 16 * s)
    # Per-variant constants read from vrec inside the step loop (different per lane, so
    # uncoalesced): the Wk coefficients, flags and window bounds, fw per stress.
    vrec = 0 if new else 28 + ns
    fp = s * (4 + 6 * inputs) + 2 * s * 8 * blocks + feed_inputs * 8 * blocks + 40 + 6 * ns
    mem = rw + model + vrec
    other = model + rw + 60  # an address computation per access, the step's bookkeeping
    lsu = rw + (model if shared else model) + UNCOALESCED * vrec
    # Registers (estimate): excitation 20, cabin metrics 28, view 12, indices 12, inputs
    # 16, two 4-wide accumulators, temporaries; the hoisted constants (new) add ~30.
    regs = 128 if not new else 160
    return dict(
        dram=0 if shared else model * WORD,
        l2=0 if shared else model * WORD,
        l1=(rw + model + vrec) * WORD,
        fp=fp, mem=mem, lsu=lsu, instr=fp + mem + other,
        regs=regs, smem=0, threads=64, per_warp=32,
        hot_bytes=(2 * s + 4 * ns) * WORD * 64,
    )


def group_block_steps(s):
    """Steps whose states the group kernel keeps at once: the 4 MAX_SLOTS words of its
    workgroup state buffer hold that many states of 2 s words, at most 8."""
    return max(1, min(8, (4 * 512) // (2 * s)))


def group(s, o, shared, new, inputs=1):
    """Per-variant-step counts of rk4_group (one variant per 32-invocation workgroup)."""
    ns = o - 2
    t = group_block_steps(s) if new else 1
    feed_inputs = inputs if new else 4
    passes = math.ceil(o / 32)
    # Model words read from global memory per step: P and the weights of every slot, the
    # feedthrough, cz once per t steps (the product of t steps reuses each cz word).
    model = 2 * s + 6 * inputs * s + feed_inputs * o + 2 * s * o / t
    smem = 2 * s * 2 + 2 * s * o + 8 * ns  # z written, z read by every output, stresses
    fp = s * (4 + 6 * inputs) + 2 * s * o + feed_inputs * o + 40 + 6 * ns
    # Thread-level: every invocation runs the step's inputs (~60), its slots, its outputs;
    # invocation 0 runs the cabin metrics (~150) while the others wait.
    per_warp_instr = 32 * (60 + 150 + passes * (s * 6 + 30) + math.ceil(s / 32) * 40)
    mem = model + smem
    regs = 64 if not new else 80
    # The state buffer (4 MAX_SLOTS words), the stress state (4 MAX_OUTPUTS words) and,
    # blocked, the inputs and cabin jumps of the block's steps.
    wg_smem = (4 * 512 + 4 * 192 + (8 * 8 if new else 0)) * WORD
    # The model block a workgroup reads each step stays in L1 when the resident
    # workgroups' blocks fit.
    return dict(
        dram=0 if shared else model * WORD,
        l2=0 if shared else model * WORD,
        l1=(model + smem) * WORD,
        fp=fp, mem=mem, lsu=mem, instr=per_warp_instr,
        regs=regs, smem=wg_smem, threads=32, per_warp=1,
        model_bytes=(2 * s * o + 8 * s + feed_inputs * o) * WORD,
    )


def occupancy(k, dev):
    """Resident warps per SM allowed by registers, workgroup memory, block and warp limits."""
    warps_per_wg = math.ceil(k["threads"] / 32)
    by_regs = dev["regs"] // (k["regs"] * 32 * warps_per_wg) * warps_per_wg
    by_smem = (dev["smem_max"] // k["smem"] * warps_per_wg) if k["smem"] else dev["warps"]
    by_blocks = dev["blocks"] * warps_per_wg
    return max(1, min(dev["warps"], by_regs, by_smem, by_blocks))


def predict(kernel, s, o, shared, dev, new):
    k = (lanes if kernel == "lanes" else group)(s, o, shared, new)
    clk = dev["sms"] * dev["ghz"] * 1e9
    warps = occupancy(k, dev)
    limits = {}
    # Distinct models: a group's model block stays in L1 when the resident workgroups'
    # blocks fit, else it streams from L2 or DRAM every step (lanes: always, 64 models
    # per workgroup).
    dram, l2 = k["dram"], k["l2"]
    if kernel == "group" and not shared and warps * k["model_bytes"] <= dev["l1"] * 0.75:
        dram = l2 = 0
    if kernel == "group" and not shared and dev["sms"] * warps * k["model_bytes"] <= dev["l2"] * 0.75:
        dram = 0
    if dram:
        limits["DRAM"] = dev["dram"] / dram
    if l2:
        limits["L2"] = dev["l2_bw"] / l2
    limits["FMA"] = clk * FP32_LANES / k["fp"]
    limits["LSU"] = clk * LSU_THREAD_OPS / k["lsu"]
    if kernel == "lanes":
        limits["issue"] = clk * ISSUE_THREAD_OPS / k["instr"]
    else:
        limits["issue"] = clk * 4 / (k["instr"] / 32)
    bound = min(limits, key=limits.get)
    return k, warps, limits, bound


def fmt(x):
    return f"{x:.2g}"


def table(dev_key, new):
    dev = DEVICES[dev_key]
    print(f"\n{dev['name']}, {'proposed' if new else 'shader'} kernels")
    print("| kernel | n (slots, outputs) | models | DRAM B | L2 B | L1/smem B | FMAs | mem instr | regs | warps/SM | limits (variant-steps/s) | predicted |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|")
    for n, (s, o) in DEFAULT_MODELS.items():
        for kernel in ("lanes", "group"):
            for shared in (True, False):
                k, warps, limits, bound = predict(kernel, s, o, shared, dev, new)
                lim = ", ".join(f"{name} {fmt(v)}" for name, v in sorted(limits.items(), key=lambda kv: kv[1]))
                print(
                    f"| {kernel} | {n} ({s}, {o}) | {'shared' if shared else 'distinct'} | {fmt(k['dram'])} | {fmt(k['l2'])} | "
                    f"{fmt(k['l1'])} | {fmt(k['fp'])} | {fmt(k['mem'])} | ~{k['regs']} | {warps} | {lim} | **{fmt(limits[bound])}** ({bound}) |"
                )


def measured(path, new):
    with open(path) as f:
        check = json.load(f)
    adapter = check.get("adapter", "")
    dev_key = "H100" if "H100" in adapter else None
    print(f"adapter: {adapter or 'unknown'}")
    for run in check.get("runs", []):
        bench = run.get("bench")
        if not bench or not bench.get("gpu"):
            print(f"  {run.get('kernel')} {run.get('variants')} variants: {run.get('skipped') or run.get('error')}")
            continue
        g = bench["gpu"]
        s, o = DEFAULT_MODELS[5]
        # The bench batch: 20 models shared by its variants (2000 distinct at most).
        line = f"  {run['kernel']} {run['variants']} variants: measured {g['variant_steps_per_s']:.3g} variant-steps/s"
        for key in ([dev_key] if dev_key else DEVICES):
            _, _, limits, bound = predict(run["kernel"], s, o, True, DEVICES[key], new)
            line += f"; predicted {limits[bound]:.2g} on {key} ({bound}-bound)"
        print(line)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--measured", help="a gpu-check.json to put beside the predictions")
    ap.add_argument("--kernels", choices=["shader", "proposed"], default="shader")
    a = ap.parse_args()
    new = a.kernels == "proposed"
    if a.measured:
        measured(a.measured, new)
        return
    for dev in DEVICES:
        table(dev, new)


if __name__ == "__main__":
    sys.exit(main())
