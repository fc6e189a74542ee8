//! Owns the per-batch GPU work: the content-addressed block arena (each distinct
//! dynamics and model block uploaded once), the layout of a batch's read-write words
//! (per kernel), slicing a batch to the device limits, the reusable buffers of each
//! in-flight batch, and one batch's asynchronous round trip: `write_buffer` -> `init` ->
//! step dispatches of bounded length -> copy to a `MAP_READ` staging buffer -> `map_async`;
//! [`Engine::collect`] later waits for exactly that submission (`Device::poll` with its
//! index, no executor), so the host works on other batches meanwhile.

use std::collections::HashMap;
use std::sync::mpsc;

use rayon::prelude::*;

use super::context::{Faults, Kernel, Kernels};
use super::pack::{self, HostVariant, Params, VarRec};
use super::regions::{cold_words, hot_words, FATIGUE_STACK, TOPK};
use super::shader::{WG_GROUP, WG_INIT, WG_LANES};
use crate::error::Error;
use crate::excitation::{Jumps, INPUTS};
use crate::simulate::Prepared;

const WORD: u64 = 4;
/// Most bytes the block arena holds (it keeps a host copy to compare contents).
pub const ARENA_MAX_BYTES: u64 = 512 << 20;
/// The shader's "no variant" marker in the work list.
const NONE: u32 = u32::MAX;

/// Mesa llvmpipe / lavapipe stops every loop of an invocation once their iterations
/// add up to 65535 (`LP_MAX_TGSI_LOOP_ITERATIONS`, a guard against endless shaders): the
/// step loop then ends early without an error. Dispatches on such a device are kept
/// below this many loop iterations per invocation.
pub const LAVAPIPE_LOOP_BUDGET: u64 = 60_000;

/// Input jumps any span of steps can hold beyond the long-run rate (the two edges of a
/// partly covered rail pulse and the braking cut; `Jumps::rate`).
pub const JUMPS_ANY_SPAN: u64 = 3;

/// Upper bounds on the loop iterations one invocation of `kernel` runs per step (every
/// loop counted, all inputs active, inside the window, a P-P value inserted, every
/// segment reversing), per input jump taken, and once per dispatch.
pub fn loop_iterations(kernel: Kernel, slots: usize, outputs: usize) -> (u64, u64, u64) {
    let (s, o) = (slots as u64, outputs as u64);
    let st = o.saturating_sub(2);
    let inputs = INPUTS as u64;
    let topk = TOPK as u64 + 1;
    // A reversal push loops once plus once per cycle it closes; over a dispatch the
    // closings are at most the pushes plus what the stack held.
    let stack = st * FATIGUE_STACK as u64;
    match kernel {
        Kernel::Lanes => {
            let blocks = o.div_ceil(8);
            (
                1 + s + blocks * (1 + s + 8) + topk + 2 * st,
                1 + s * (1 + inputs),
                stack,
            )
        }
        Kernel::Group => {
            let wg = WG_GROUP as u64;
            let own = o.div_ceil(wg);
            (
                1 + s.div_ceil(wg) + own * (1 + s) + topk + 2 * own,
                1 + s.div_ceil(wg) * (1 + inputs),
                stack + 2 * (s.div_ceil(wg) + st.div_ceil(wg)),
            )
        }
    }
}

fn poll_for(
    device: &wgpu::Device,
    faults: &Faults,
    index: Option<wgpu::SubmissionIndex>,
) -> Result<(), Error> {
    device
        .poll(wgpu::PollType::Wait {
            submission_index: index,
            timeout: None,
        })
        .map_err(|e| Error::Gpu(format!("waiting for the GPU failed: {e}")))?;
    faults.check()
}

/// A binding of the first `size` bytes of `b`.
fn prefix(b: &wgpu::Buffer, size: u64) -> wgpu::BindingResource<'_> {
    wgpu::BindingResource::Buffer(wgpu::BufferBinding {
        buffer: b,
        offset: 0,
        size: wgpu::BufferSize::new(size.max(4)),
    })
}

/// A batch member and the arena offsets of its dynamics and model blocks.
type Placed = (usize, (u32, u32));

/// Distinct dynamics and model blocks, each uploaded once and found again by content.
pub struct Arena {
    buffer: wgpu::Buffer,
    capacity: usize,
    used: usize,
    /// Words before this are on the device.
    uploaded: usize,
    index: HashMap<u64, Vec<(usize, usize)>>,
    /// A host copy, to compare contents on a hash match (the hash only narrows the search).
    host: Vec<u32>,
    pub blocks: usize,
}

impl Arena {
    fn new(device: &wgpu::Device, capacity_words: usize) -> Arena {
        Arena {
            buffer: device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("rk4 blocks"),
                size: (capacity_words as u64 * WORD).max(16),
                usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            }),
            capacity: capacity_words,
            used: 0,
            uploaded: 0,
            index: HashMap::new(),
            host: Vec::new(),
            blocks: 0,
        }
    }

    /// The word offset of `block`, appended if it is new; `None` when it does not fit.
    fn place(&mut self, block: &[f32], hash: u64) -> Option<u32> {
        let bits: &[u32] = bytemuck::cast_slice(block);
        if let Some(c) = self.index.get(&hash) {
            for &(off, len) in c {
                if len == bits.len() && self.host[off..off + len] == *bits {
                    return Some(off as u32);
                }
            }
        }
        // Blocks start on 16 bytes.
        let off = self.used.div_ceil(4) * 4;
        if off + bits.len() > self.capacity || off + bits.len() >= u32::MAX as usize {
            return None;
        }
        self.host.resize(off, 0);
        self.host.extend_from_slice(bits);
        self.used = off + bits.len();
        self.index.entry(hash).or_default().push((off, bits.len()));
        self.blocks += 1;
        Some(off as u32)
    }

    fn upload(&mut self, queue: &wgpu::Queue) {
        if self.used > self.uploaded {
            let from = self.uploaded;
            queue.write_buffer(
                &self.buffer,
                from as u64 * WORD,
                bytemuck::cast_slice(&self.host[from..self.used]),
            );
            self.uploaded = self.used;
        }
    }
}

/// The device buffers of one slice, kept for the next batch that fits.
struct SliceBufs {
    params: wgpu::Buffer,
    vrec: wgpu::Buffer,
    inp: wgpu::Buffer,
    work: wgpu::Buffer,
    rw: wgpu::Buffer,
    staging: wgpu::Buffer,
    /// Capacities in bytes: vrec, inp, work, rw.
    cap: [u64; 4],
}

impl SliceBufs {
    fn new(device: &wgpu::Device, need: [u64; 4]) -> SliceBufs {
        // Some room to grow, so slightly larger batches reuse them.
        let cap = need.map(|b| (b + b / 4).max(256).div_ceil(256) * 256);
        let storage = |label: &str, size: u64, extra: wgpu::BufferUsages| {
            device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                size,
                usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST | extra,
                mapped_at_creation: false,
            })
        };
        SliceBufs {
            params: device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("rk4 params"),
                size: std::mem::size_of::<Params>() as u64,
                usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            }),
            vrec: storage("rk4 vrec", cap[0], wgpu::BufferUsages::empty()),
            inp: storage("rk4 inp", cap[1], wgpu::BufferUsages::empty()),
            work: storage("rk4 work", cap[2], wgpu::BufferUsages::empty()),
            rw: storage("rk4 rw", cap[3], wgpu::BufferUsages::COPY_SRC),
            staging: device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("rk4 staging"),
                size: cap[3],
                usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            }),
            cap,
        }
    }

    fn fits(&self, need: [u64; 4]) -> bool {
        need.iter().zip(&self.cap).all(|(n, c)| n <= c)
    }
}

/// One slice of a batch laid out for the device.
pub struct SliceLayout {
    /// Batch indices of the slice's variants; variant i of the slice is `members[i]`.
    pub members: Vec<usize>,
    pub recs: Vec<VarRec>,
    pub inp: Vec<f32>,
    pub work: Vec<u32>,
    pub tiles: u32,
    pub groups: u32,
    pub rw_words: usize,
    /// Longest run (steps integrated), largest slot and output counts, largest jump rate.
    pub max_steps: u64,
    pub max_slots: usize,
    pub max_outputs: usize,
    pub jump_rate: f64,
}

/// Lays out the read-write words and the work list of one slice for `kernel`: every
/// variant's cold + fatigue words and record one after another, then the hot words,
/// interleaved per workgroup for the lanes kernel (variants sorted by model, dynamics
/// block and length, so a workgroup's lanes share their model's words).
pub fn layout_slice(
    members: Vec<usize>,
    hosts: &[HostVariant],
    blocks: &[(u32, u32)],
    kernel: Kernel,
    prepared: &[&Prepared],
) -> SliceLayout {
    let n = members.len();
    let mut recs = Vec::with_capacity(n);
    let mut inp = Vec::new();
    let mut cur = 0usize;
    for &m in &members {
        let hv = &hosts[m];
        let mut r = hv.rec;
        r.inp = inp.len() as u32;
        inp.extend_from_slice(&hv.inp);
        r.dynb = blocks[m].0;
        r.modb = blocks[m].1;
        r.cold = cur as u32;
        cur += cold_words(hv.stresses);
        r.rec = cur as u32;
        cur += r.rec_cap as usize;
        recs.push(r);
    }
    let hot_of = |i: usize| hot_words(hosts[members[i]].slots, hosts[members[i]].stresses);
    let mut work = Vec::new();
    let (mut tiles, mut groups) = (0u32, 0u32);
    match kernel {
        Kernel::Lanes => {
            let mut order: Vec<usize> = (0..n).collect();
            order.sort_by_key(|&i| (recs[i].modb, recs[i].dynb, recs[i].steps - recs[i].first));
            for tile in order.chunks(WG_LANES as usize) {
                let words = tile.iter().map(|&i| hot_of(i)).max().unwrap_or(0);
                for (lane, &i) in tile.iter().enumerate() {
                    recs[i].hot = (cur + lane) as u32;
                    recs[i].hs = WG_LANES;
                    work.push(i as u32);
                }
                work.resize(work.len() + WG_LANES as usize - tile.len(), NONE);
                cur += words * WG_LANES as usize;
                tiles += 1;
            }
        }
        Kernel::Group => {
            for (i, r) in recs.iter_mut().enumerate() {
                r.hot = cur as u32;
                r.hs = 1;
                cur += hot_of(i);
                work.push(i as u32);
            }
            groups = n as u32;
        }
    }
    let jump_rate = members
        .iter()
        .map(|&m| Jumps::rate(&prepared[m].reduced.excitation, prepared[m].grid.dt))
        .fold(0.0, f64::max);
    SliceLayout {
        max_steps: members
            .iter()
            .map(|&m| prepared[m].grid.integrated())
            .max()
            .unwrap_or(0),
        max_slots: members.iter().map(|&m| hosts[m].slots).max().unwrap_or(0),
        max_outputs: members
            .iter()
            .map(|&m| hosts[m].stresses + 2)
            .max()
            .unwrap_or(0),
        members,
        recs,
        inp,
        work,
        tiles,
        groups,
        rw_words: cur,
        jump_rate,
    }
}

/// Bytes one variant needs on the device in each slice buffer (vrec, inp, work, rw) and
/// in the arena at most (its two blocks, when no other variant shares them).
pub fn variant_bytes(h: &HostVariant) -> ([u64; 4], u64) {
    let rw = cold_words(h.stresses) + h.rec.rec_cap as usize + hot_words(h.slots, h.stresses);
    (
        [
            std::mem::size_of::<VarRec>() as u64,
            h.inp.len() as u64 * WORD,
            WORD,
            rw as u64 * WORD,
        ],
        (h.dynamics.len() + h.model.len() + 8) as u64 * WORD,
    )
}

/// How batches are stepped.
#[derive(Debug, Clone, Copy)]
pub struct Stepping {
    /// Most steps per dispatch (bounds each dispatch's run time: no watchdog resets).
    pub steps_per_dispatch: u32,
    /// Most loop iterations one invocation may run per dispatch, if the driver caps it.
    pub loop_budget: Option<u64>,
}

impl Stepping {
    /// Steps per dispatch for a slice on `kernel`.
    pub fn chunk(&self, kernel: Kernel, l: &SliceLayout) -> u32 {
        let mut chunk = self.steps_per_dispatch.max(1);
        if let Some(budget) = self.loop_budget {
            let (per_step, per_jump, fixed) = loop_iterations(kernel, l.max_slots, l.max_outputs);
            let fixed = fixed + JUMPS_ANY_SPAN * per_jump;
            let per = per_step as f64 + l.jump_rate * per_jump as f64;
            let fit = (budget.saturating_sub(fixed) as f64 / per.max(1.0)) as u64;
            chunk = chunk.min(u32::try_from(fit).unwrap_or(u32::MAX).max(1));
        }
        chunk
    }
}

/// One submitted slice, waiting for its results.
struct SliceRun {
    layout: SliceLayout,
    chunk: u32,
    words: usize,
    index: wgpu::SubmissionIndex,
    mapped: mpsc::Receiver<Result<(), wgpu::BufferAsyncError>>,
    buf: usize,
}

/// A submitted batch.
pub struct InFlight {
    slot: usize,
    slices: Vec<SliceRun>,
    pub kernel: Kernel,
    pub variants: usize,
    pub variant_steps: u64,
}

impl InFlight {
    /// Steps per dispatch (the fewest over its slices): with a probe, the steps it ran.
    pub fn chunk(&self) -> u32 {
        self.slices.iter().map(|s| s.chunk).min().unwrap_or(0)
    }
}

/// The device objects of a context and the state that outlives a batch.
pub struct Engine {
    pub device: wgpu::Device,
    pub queue: wgpu::Queue,
    pub kernels: Kernels,
    pub faults: std::sync::Arc<Faults>,
    /// Largest storage binding (device limit or test override), bytes.
    pub max_binding: u64,
    pub max_groups: u32,
    arena: Option<Arena>,
    /// Buffers of each in-flight slot, and whether the slot is in flight.
    slots: Vec<(Vec<SliceBufs>, bool)>,
    pub stepping: Stepping,
    /// Blocks uploaded so far (each distinct block counts once per arena).
    pub blocks_uploaded: usize,
}

impl Engine {
    pub fn new(
        device: wgpu::Device,
        queue: wgpu::Queue,
        kernels: Kernels,
        faults: std::sync::Arc<Faults>,
        stepping: Stepping,
    ) -> Engine {
        let limits = device.limits();
        Engine {
            max_binding: limits
                .max_storage_buffer_binding_size
                .min(limits.max_buffer_size),
            max_groups: limits.max_compute_workgroups_per_dimension,
            device,
            queue,
            kernels,
            faults,
            arena: None,
            slots: Vec::new(),
            stepping,
            blocks_uploaded: 0,
        }
    }

    /// Variants per slice: every binding within the limit (the arena holding the
    /// slice's blocks even if none is shared) and the workgroup count within the limit.
    fn slice_len(&self, hosts: &[HostVariant], kernel: Kernel) -> Result<usize, Error> {
        let mut per = [0u64; 4];
        let mut arena = 0u64;
        for h in hosts {
            let (b, a) = variant_bytes(h);
            for (p, b) in per.iter_mut().zip(b) {
                *p = (*p).max(b);
            }
            arena = arena.max(a);
        }
        let names = [
            "variant records",
            "variant inputs",
            "work list",
            "read-write words",
        ];
        let mut n = u64::MAX;
        let arena_limit = self.max_binding.min(ARENA_MAX_BYTES);
        for (name, bytes) in names.iter().zip(per).chain([(&"blocks", arena)]) {
            let limit = if *name == "blocks" {
                arena_limit
            } else {
                self.max_binding
            };
            let fit = limit / bytes.max(1);
            if fit == 0 {
                return Err(Error::Gpu(format!(
                    "one variant's {name} ({bytes} bytes) exceed the device's storage binding \
                     limit of {limit} bytes (max_storage_buffer_binding_size / max_buffer_size)"
                )));
            }
            n = n.min(fit);
        }
        let groups = self.max_groups as u64;
        n = n.min(match kernel {
            Kernel::Lanes => groups * WG_LANES as u64,
            Kernel::Group => groups,
        });
        // The init dispatch: one invocation per variant.
        n = n.min(groups * WG_INIT as u64);
        Ok(usize::try_from(n).unwrap_or(usize::MAX).max(1))
    }

    /// Places the blocks of `members` in the arena (a fresh, larger one when they do not
    /// fit; in-flight batches keep the old one alive).
    fn place(&mut self, hosts: &[HostVariant], members: &[usize]) -> Result<Vec<Placed>, Error> {
        for attempt in 0..2 {
            if self.arena.is_none() {
                let need: usize = members
                    .iter()
                    .map(|&m| hosts[m].dynamics.len() + hosts[m].model.len() + 8)
                    .sum();
                // Room for later batches' models too, within the binding limit and
                // ARENA_MAX_BYTES (the arena keeps a host copy).
                let limit = (self.max_binding.min(ARENA_MAX_BYTES) / WORD) as usize;
                let cap = limit.min(need.max(1 << 20) * 2).max(need.min(limit));
                self.arena = Some(Arena::new(&self.device, cap));
            }
            let arena = self
                .arena
                .as_mut()
                .ok_or_else(|| Error::Gpu("no arena".into()))?;
            let before = arena.blocks;
            let mut out = Vec::with_capacity(members.len());
            let mut full = false;
            for &m in members {
                let h = &hosts[m];
                match (
                    arena.place(&h.dynamics, h.dynamics_hash),
                    arena.place(&h.model, h.model_hash),
                ) {
                    (Some(d), Some(mo)) => out.push((m, (d, mo))),
                    _ => {
                        full = true;
                        break;
                    }
                }
            }
            if !full {
                self.blocks_uploaded += arena.blocks - before;
                arena.upload(&self.queue);
                return Ok(out);
            }
            if attempt == 0 {
                // Start afresh (blocks already placed in the old arena are placed again).
                self.arena = None;
            }
        }
        Err(Error::Gpu(
            "the distinct model blocks of one slice exceed the storage binding limit".into(),
        ))
    }

    /// The host part of a batch: checks and per-variant host data (in parallel).
    pub fn host(prepared: &[&Prepared]) -> Result<Vec<HostVariant>, Error> {
        let layouts: Vec<_> = prepared
            .iter()
            .enumerate()
            .map(|(i, p)| pack::check(i, p))
            .collect::<Result<_, _>>()?;
        Ok(prepared
            .par_iter()
            .zip(layouts.par_iter())
            .map(|(p, &l)| pack::host_variant(p, l))
            .collect())
    }

    /// Uploads and submits a batch (all its slices); returns at once. With `probe`, runs
    /// one dispatch of at most that many steps and reads nothing back (for timing).
    pub fn submit(
        &mut self,
        prepared: &[&Prepared],
        hosts: &[HostVariant],
        kernel: Kernel,
        depth: usize,
        probe: Option<u32>,
    ) -> Result<InFlight, Error> {
        self.faults.check()?;
        let slot = self.free_slot(depth)?;
        let mut slices = Vec::new();
        let mut variant_steps = 0;
        if !prepared.is_empty() {
            let per = self.slice_len(hosts, kernel)?;
            let all: Vec<usize> = (0..prepared.len()).collect();
            for (si, chunk) in all.chunks(per).enumerate() {
                let placed = self.place(hosts, chunk)?;
                let mut blocks = vec![(0u32, 0u32); prepared.len()];
                for (m, b) in &placed {
                    blocks[*m] = *b;
                }
                let layout = layout_slice(chunk.to_vec(), hosts, &blocks, kernel, prepared);
                variant_steps += layout
                    .members
                    .iter()
                    .map(|&m| prepared[m].grid.integrated())
                    .sum::<u64>();
                slices.push(self.submit_slice(slot, si, layout, kernel, probe)?);
            }
        }
        self.slots[slot].1 = true;
        Ok(InFlight {
            slot,
            slices,
            kernel,
            variants: prepared.len(),
            variant_steps,
        })
    }

    /// Waits for a probe batch (nothing is read back) and frees its slot.
    pub fn wait(&mut self, job: InFlight) -> Result<(), Error> {
        let slot = job.slot;
        let r = job.slices.last().map_or(Ok(()), |s| {
            poll_for(&self.device, &self.faults, Some(s.index.clone()))
        });
        if let Some(s) = self.slots.get_mut(slot) {
            s.1 = false;
        }
        r
    }

    fn free_slot(&mut self, depth: usize) -> Result<usize, Error> {
        let depth = depth.max(1);
        if self.slots.len() < depth {
            self.slots.resize_with(depth, || (Vec::new(), false));
        }
        self.slots
            .iter()
            .position(|s| !s.1)
            .ok_or_else(|| Error::Gpu(format!("more than {depth} batches in flight")))
    }

    fn submit_slice(
        &mut self,
        slot: usize,
        si: usize,
        l: SliceLayout,
        kernel: Kernel,
        probe: Option<u32>,
    ) -> Result<SliceRun, Error> {
        let mut chunk = self.stepping.chunk(kernel, &l);
        if let Some(p) = probe {
            chunk = chunk.min(p.max(1));
        }
        let need = [
            (l.recs.len() * std::mem::size_of::<VarRec>()) as u64,
            l.inp.len() as u64 * WORD,
            l.work.len() as u64 * WORD,
            l.rw_words as u64 * WORD,
        ];
        let bufs = &mut self.slots[slot].0;
        if bufs.len() <= si {
            bufs.push(SliceBufs::new(&self.device, need));
        } else if !bufs[si].fits(need) {
            bufs[si] = SliceBufs::new(&self.device, need);
        }
        let b = &self.slots[slot].0[si];
        let params = Params {
            count: l.recs.len() as u32,
            tiles: l.tiles,
            groups: l.groups,
            chunk,
        };
        let q = &self.queue;
        q.write_buffer(&b.params, 0, bytemuck::bytes_of(&params));
        q.write_buffer(&b.vrec, 0, bytemuck::cast_slice(&l.recs));
        q.write_buffer(&b.inp, 0, bytemuck::cast_slice(&l.inp));
        q.write_buffer(&b.work, 0, bytemuck::cast_slice(&l.work));
        let arena = self
            .arena
            .as_ref()
            .ok_or_else(|| Error::Gpu("no arena".into()))?;
        let bind = self.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("rk4 bind group"),
            layout: &self.kernels.layout,
            entries: &[
                wgpu::BindGroupEntry {
                    binding: 0,
                    resource: b.params.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 1,
                    resource: prefix(&b.vrec, need[0]),
                },
                wgpu::BindGroupEntry {
                    binding: 2,
                    resource: prefix(&b.inp, need[1]),
                },
                wgpu::BindGroupEntry {
                    binding: 3,
                    resource: prefix(&arena.buffer, (arena.used as u64 * WORD).max(16)),
                },
                wgpu::BindGroupEntry {
                    binding: 4,
                    resource: prefix(&b.work, need[2]),
                },
                wgpu::BindGroupEntry {
                    binding: 5,
                    resource: prefix(&b.rw, need[3]),
                },
            ],
        });
        let dispatches = match probe {
            Some(_) => 1,
            None => l.max_steps.div_ceil(chunk as u64).max(1),
        };
        let mut enc = self
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("rk4 batch"),
            });
        {
            let mut pass = enc.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some("rk4"),
                timestamp_writes: None,
            });
            pass.set_bind_group(0, &bind, &[]);
            pass.set_pipeline(&self.kernels.init);
            pass.dispatch_workgroups((l.recs.len() as u32).div_ceil(WG_INIT), 1, 1);
            pass.set_pipeline(self.kernels.pipeline(kernel));
            let groups = match kernel {
                Kernel::Lanes => l.tiles,
                Kernel::Group => l.groups,
            };
            for _ in 0..dispatches {
                pass.dispatch_workgroups(groups.max(1), 1, 1);
            }
        }
        if probe.is_none() {
            enc.copy_buffer_to_buffer(&b.rw, 0, &b.staging, 0, need[3]);
        }
        let index = self.queue.submit([enc.finish()]);
        let (tx, rx) = mpsc::channel();
        if probe.is_none() {
            b.staging
                .slice(..need[3])
                .map_async(wgpu::MapMode::Read, move |r| {
                    let _ = tx.send(r);
                });
        }
        self.faults.check()?;
        Ok(SliceRun {
            chunk,
            words: l.rw_words,
            layout: l,
            index,
            mapped: rx,
            buf: si,
        })
    }

    /// Waits for a batch and converts its words; one result per variant, in order.
    pub fn collect(
        &mut self,
        job: InFlight,
        prepared: &[&Prepared],
    ) -> Result<Vec<Result<crate::metrics::Metrics, pack::Rerun>>, Error> {
        let slot = job.slot;
        let out = self.collect_slices(job, prepared);
        if let Some(s) = self.slots.get_mut(slot) {
            s.1 = false;
        }
        out
    }

    fn collect_slices(
        &mut self,
        job: InFlight,
        prepared: &[&Prepared],
    ) -> Result<Vec<Result<crate::metrics::Metrics, pack::Rerun>>, Error> {
        if job.variants != prepared.len() {
            return Err(Error::Gpu(format!(
                "collect: {} variants given for a batch of {}",
                prepared.len(),
                job.variants
            )));
        }
        let mut out: Vec<Option<Result<crate::metrics::Metrics, pack::Rerun>>> =
            vec![None; prepared.len()];
        for run in job.slices {
            poll_for(&self.device, &self.faults, Some(run.index.clone()))?;
            match run.mapped.try_recv() {
                Ok(Ok(())) => {}
                Ok(Err(e)) => return Err(Error::Gpu(format!("mapping the results failed: {e}"))),
                Err(_) => {
                    // The callback runs in a poll; one more without waiting delivers it.
                    poll_for(&self.device, &self.faults, None)?;
                    match run.mapped.try_recv() {
                        Ok(Ok(())) => {}
                        _ => return Err(Error::Gpu("mapping the results never completed".into())),
                    }
                }
            }
            let b = &self.slots[job.slot].0[run.buf];
            let bytes = run.words as u64 * WORD;
            let words: Vec<u32> = {
                let view = b
                    .staging
                    .slice(..bytes.max(4))
                    .get_mapped_range()
                    .map_err(|e| Error::Gpu(format!("reading the results failed: {e}")))?;
                bytemuck::pod_collect_to_vec::<u8, u32>(&view)
            };
            b.staging.unmap();
            let l = &run.layout;
            let results: Vec<_> = l
                .recs
                .par_iter()
                .zip(l.members.par_iter())
                .map_init(crate::metrics::signal::Spectrum::new, |spec, (r, &m)| {
                    let p = prepared[m];
                    let cold_end = r.cold as usize + cold_words(4 * p.reduced.segments);
                    let rec_end = r.rec as usize + r.rec_cap as usize;
                    let w = pack::Words {
                        cold: &words[r.cold as usize..cold_end],
                        record: &words[r.rec as usize..rec_end],
                        hot: &words[r.hot as usize..],
                        hot_stride: r.hs as usize,
                    };
                    (m, pack::metrics(p, &w, spec))
                })
                .collect();
            for (m, r) in results {
                out[m] = Some(r);
            }
        }
        out.into_iter()
            .enumerate()
            .map(|(i, r)| r.ok_or_else(|| Error::Gpu(format!("no result for variant {i}"))))
            .collect()
    }
}
