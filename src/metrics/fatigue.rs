//! Rope fatigue: rainflow counting (ASTM E1049-85) of the total (static + dynamic) stress
//! of every rope segment, streamed during the run, and Palmgren-Miner damage on a Basquin
//! S-N curve with an optional endurance limit and Goodman mean-stress correction.
//! [`Counter`] is the streaming counter owned by the metrics accumulator: one bounded stack
//! of unclosed reversals per segment, one comparison per segment per step, stack work only
//! at reversals. [`rainflow`] is an offline counter of a stored history, written from the
//! standard's text, for tests and inspection.
//!
//! Written here rather than taken from a crate: the counter has to stream inside the
//! integrator's observer with buffers reused across variants, keep the damage on the fly
//! and be mirrored in WGSL; the rainflow crates found count a whole stored history.

use serde::Serialize;

use super::envelope::widen;
use crate::integrate::observer::Rows;
use crate::model::dofs::RopeSection;
use crate::params::{Fatigue, MeanCorrection, Params, Residue};

/// One counted cycle (or half cycle) of a stress history.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Cycle {
    /// Stress range (max - min), in the history's unit.
    pub range: f64,
    /// Mean stress (max + min) / 2.
    pub mean: f64,
    /// 1.0 for a full cycle, 0.5 for a half cycle.
    pub count: f64,
}

impl Cycle {
    fn between(a: f64, b: f64, count: f64) -> Cycle {
        Cycle {
            range: (a - b).abs(),
            mean: 0.5 * (a + b),
            count,
        }
    }
}

/// Basquin S-N curve N(S) = N_ref (S_ref / S)^m on an equivalent range S.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SnCurve {
    /// m.
    pub exponent: f64,
    /// S_ref, Pa.
    pub reference_range: f64,
    /// N_ref, cycles to failure at S_ref.
    pub reference_cycles: f64,
    /// Equivalent ranges at or below it do no damage (a cut-off), Pa.
    pub endurance_limit: Option<f64>,
    pub mean_correction: MeanCorrection,
}

impl SnCurve {
    pub fn from_params(f: &Fatigue) -> SnCurve {
        SnCurve {
            exponent: f.sn_exponent,
            reference_range: f.reference_range,
            reference_cycles: f.reference_cycles,
            endurance_limit: f.endurance_limit,
            mean_correction: f.mean_correction,
        }
    }

    /// The mean-corrected range. Goodman: range / (1 - mean / strength); a compressive
    /// mean earns no credit; `None` when the mean reaches the breaking strength (the
    /// correction is undefined: the rope would fail statically).
    pub fn equivalent_range(&self, range: f64, mean: f64, strength: f64) -> Option<f64> {
        match self.mean_correction {
            MeanCorrection::None => Some(range),
            MeanCorrection::Goodman => {
                let r = mean.max(0.0) / strength;
                (r < 1.0).then(|| range / (1.0 - r))
            }
        }
    }

    /// Cycles to failure at an equivalent range (infinite at or below the endurance limit).
    pub fn cycles_to_failure(&self, equivalent_range: f64) -> f64 {
        if equivalent_range <= self.endurance_limit.unwrap_or(0.0) {
            return f64::INFINITY;
        }
        self.reference_cycles * (self.reference_range / equivalent_range).powf(self.exponent)
    }

    /// Miner damage count / N of one counted cycle; `None` where the correction is undefined.
    pub fn damage(&self, c: &Cycle, strength: f64) -> Option<f64> {
        let s = self.equivalent_range(c.range, c.mean, strength)?;
        if s <= self.endurance_limit.unwrap_or(0.0) {
            return Some(0.0);
        }
        // count (S / S_ref)^m / N_ref: the same as count / N(S), without an overflow to inf
        // and back for tiny ranges.
        Some(c.count * (s / self.reference_range).powf(self.exponent) / self.reference_cycles)
    }
}

/// What the streaming counter needs to know about a variant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FatigueSpec {
    pub curve: SnCurve,
    pub residue: Residue,
    /// Breaking strength of each section's rope (loop order), Pa: the Goodman limit.
    pub strength: [f64; 4],
    /// A steady periodic run (eccentricity alone): damage per second and life in hours
    /// are reported.
    pub steady: bool,
}

impl FatigueSpec {
    pub fn new(p: &Params, steady: bool) -> FatigueSpec {
        FatigueSpec {
            curve: SnCurve::from_params(&p.fatigue),
            residue: p.fatigue.residue,
            strength: RopeSection::ALL.map(|s| {
                if s.is_hoist() {
                    p.hoist_rope.breaking_strength
                } else {
                    p.comp_rope.breaking_strength
                }
            }),
            steady,
        }
    }
}

/// Damage figures of one rope section (its worst segment).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SectionFatigue {
    pub section: RopeSection,
    /// Miner damage of the section's worst segment over the window; `None` when undefined.
    pub damage: Option<f64>,
    /// 1 / damage; `None` for zero or undefined damage.
    pub life_events: Option<f64>,
    /// Index of that segment, counted from the section's end a in loop order.
    pub worst_segment: usize,
    /// Cycles counted in that segment (half cycles count 0.5).
    pub cycles: f64,
    /// Largest counted stress range in that segment, MPa.
    pub max_range_mpa: f64,
}

/// The fatigue metrics of one run (flattened into [`super::Metrics`]' JSON).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FatigueSummary {
    /// Miner damage of the worst segment over the analysis window (one event); `None` when
    /// a cycle's mean stress reaches the breaking strength under Goodman, or on overflow.
    pub fatigue_damage: Option<f64>,
    /// 1 / fatigue_damage: events of this kind the rope survives; `None` for zero damage
    /// (every cycle at or below the endurance limit: no finite life) or undefined damage.
    pub fatigue_life_events: Option<f64>,
    /// Steady runs only: damage per second of running, 1/s.
    pub fatigue_damage_rate: Option<f64>,
    /// Steady runs only: running hours to failure, 1 / (3600 rate), h.
    pub fatigue_life_hours: Option<f64>,
    /// Deepest reversal stack any segment needed (to size a fixed-size stack).
    pub fatigue_stack_depth: usize,
    pub fatigue_sections: Vec<SectionFatigue>,
}

/// A counted cycle with where it was counted (for `simulate --cycles`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct CountedCycle {
    pub section: RopeSection,
    /// Segment index within the section, from its end a in loop order.
    pub segment: usize,
    /// Range and mean in Pa.
    pub cycle: Cycle,
    pub damage: Option<f64>,
}

/// Counting state of one segment (its latest sample and direction live in
/// [`Counter`]'s flat arrays, which the per-step loop runs over).
#[derive(Debug, Clone, Default)]
struct Channel {
    /// Unclosed reversals, oldest first. With the ASTM half-cycle rule only the converging
    /// part of the residue stays; with `repeat` the whole four-point residue stays.
    stack: Vec<f64>,
    damage: f64,
    cycles: f64,
    max_range: f64,
    /// Some cycle's damage was undefined.
    undefined: bool,
}

/// Where a counted cycle goes besides the damage sum.
struct Sink<'a> {
    curve: &'a SnCurve,
    strength: f64,
    record: Option<(&'a mut Vec<CountedCycle>, RopeSection, usize)>,
}

impl Channel {
    fn count(&mut self, c: Cycle, sink: &mut Sink<'_>) {
        let d = sink.curve.damage(&c, sink.strength);
        match d {
            Some(d) => self.damage += d,
            None => self.undefined = true,
        }
        self.cycles += c.count;
        self.max_range = self.max_range.max(c.range);
        if let Some((out, section, segment)) = &mut sink.record {
            out.push(CountedCycle {
                section: *section,
                segment: *segment,
                cycle: c,
                damage: d,
            });
        }
    }

    /// Pushes a reversal and closes what it closes (ASTM E1049-85 5.4.4 steps 2-5; with
    /// `repeat` the four-point rule: the oldest range stays in the residue).
    fn push(&mut self, v: f64, residue: Residue, sink: &mut Sink<'_>) -> usize {
        self.stack.push(v);
        let depth = self.stack.len();
        loop {
            let n = self.stack.len();
            if n < 3 {
                break;
            }
            let s = &self.stack;
            let x = (s[n - 1] - s[n - 2]).abs();
            let y = (s[n - 2] - s[n - 3]).abs();
            if x < y {
                break;
            }
            if n == 3 {
                // Range Y holds the starting point S.
                match residue {
                    Residue::Half => {
                        let c = Cycle::between(s[0], s[1], 0.5);
                        self.count(c, sink);
                        self.stack.remove(0);
                        continue;
                    }
                    Residue::Repeat => break,
                }
            }
            if residue == Residue::Repeat && (s[n - 3] - s[n - 4]).abs() < y {
                break;
            }
            let c = Cycle::between(s[n - 3], s[n - 2], 1.0);
            self.count(c, sink);
            self.stack[n - 3] = self.stack[n - 1];
            self.stack.truncate(n - 2);
        }
        depth
    }
}

/// The peaks and valleys of a history: its first and last points and every point where
/// the direction changes (plateaus collapse to one point).
pub fn peaks_and_valleys(history: &[f64]) -> Vec<f64> {
    let mut out = Vec::new();
    let Some(&first) = history.first() else {
        return out;
    };
    out.push(first);
    let mut dir = 0.0_f64;
    let mut last = first;
    for &s in &history[1..] {
        let d = s - last;
        if d == 0.0 {
            continue;
        }
        let nd = d.signum();
        if dir != 0.0 && nd != dir {
            out.push(last);
        }
        dir = nd;
        last = s;
    }
    // After the last reversal the history moved strictly, so the end differs from it.
    if out.last() != Some(&last) {
        out.push(last);
    }
    out
}

/// Offline rainflow count of a whole stored history, written from the standard's text:
/// `Half` is ASTM E1049-85 5.4.4 (rainflow counting; ranges left at the end count as half
/// cycles), `Repeat` is 5.4.5 (simplified rainflow for repeating histories: the history
/// is rearranged to start and end at its point of greatest magnitude and every range
/// counts as a full cycle).
pub fn rainflow(history: &[f64], residue: Residue) -> Vec<Cycle> {
    let r = peaks_and_valleys(history);
    let mut out = Vec::new();
    if r.len() < 2 {
        return out;
    }
    match residue {
        Residue::Half => {
            // Indices of the points not yet discarded, and the starting point S.
            let mut kept: Vec<usize> = Vec::new();
            let mut start = 0;
            for i in 0..r.len() {
                kept.push(i);
                while kept.len() >= 3 {
                    let n = kept.len();
                    let (a, b, c) = (r[kept[n - 3]], r[kept[n - 2]], r[kept[n - 1]]);
                    let (x, y) = ((c - b).abs(), (b - a).abs());
                    if x < y {
                        break;
                    }
                    if kept[n - 3] == start {
                        out.push(Cycle::between(a, b, 0.5));
                        start = kept[n - 2];
                        kept.remove(n - 3);
                    } else {
                        out.push(Cycle::between(a, b, 1.0));
                        kept.drain(n - 3..n - 1);
                    }
                }
            }
            for w in kept.windows(2) {
                out.push(Cycle::between(r[w[0]], r[w[1]], 0.5));
            }
        }
        Residue::Repeat => {
            let top = (0..r.len())
                .max_by(|&i, &j| r[i].abs().total_cmp(&r[j].abs()))
                .unwrap_or(0);
            let mut joined: Vec<f64> = r[top..].to_vec();
            joined.extend_from_slice(&r[..=top]);
            let mut kept: Vec<f64> = Vec::new();
            for v in peaks_and_valleys(&joined) {
                kept.push(v);
                while kept.len() >= 3 {
                    let n = kept.len();
                    let (x, y) = (
                        (kept[n - 1] - kept[n - 2]).abs(),
                        (kept[n - 2] - kept[n - 3]).abs(),
                    );
                    if x < y {
                        break;
                    }
                    out.push(Cycle::between(kept[n - 3], kept[n - 2], 1.0));
                    kept.drain(n - 3..n - 1);
                }
            }
        }
    }
    out
}

/// The counting state of one segment as another streaming counter (the GPU's, which
/// mirrors [`Counter`]) left it, for [`Counter::restore`]: stresses are total (static +
/// dynamic), Pa.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ChannelState {
    /// Unclosed reversals, oldest first (the starting point included).
    pub stack: Vec<f64>,
    /// Miner damage, cycles and largest range counted so far.
    pub damage: f64,
    pub cycles: f64,
    pub max_range: f64,
    /// Some counted cycle's damage was undefined (Goodman mean >= strength).
    pub undefined: bool,
    /// The latest sample and the sign of the latest non-zero change (-1, 0, +1).
    pub last: f64,
    pub dir: f64,
}

/// The part of a [`Counter`] one sample of a group of segments touches.
struct Lanes<'a> {
    channels: &'a mut [Channel],
    spec: Option<&'a FatigueSpec>,
    segments: usize,
    recorded: &'a mut Vec<CountedCycle>,
    recording: bool,
    depth: &'a mut usize,
}

impl Lanes<'_> {
    /// Takes one sample `y` (dynamic, plus the static `offset`) of the L segments from
    /// `first`, whose latest totals and directions are `last` and `dir`.
    #[inline(always)]
    fn sample<const L: usize>(
        &mut self,
        first: usize,
        last: &mut [f64; L],
        dir: &mut [f64; L],
        offset: &[f64; L],
        y: &[f64; L],
    ) {
        let (s, d) = change(last, offset, y);
        if reverses(&d, dir) {
            self.reversals(first, *last, *dir, d);
        }
        turn(last, dir, &s, &d);
    }

    /// The reversals of one sample of the L segments from `first` (`d` its change from
    /// the latest totals `last`, `dir` the latest directions), in segment order. Out of
    /// line and with its arrays by value: a call inside the sample loop would make the
    /// loop keep its running values in memory.
    #[cold]
    #[inline(never)]
    fn reversals<const L: usize>(
        &mut self,
        first: usize,
        last: [f64; L],
        dir: [f64; L],
        d: [f64; L],
    ) {
        for k in 0..L {
            if d[k] * dir[k] < 0.0 {
                // The previous sample was a peak or valley.
                Counter::reversal(
                    &mut self.channels[first + k],
                    last[k],
                    self.spec,
                    self.segments,
                    first + k,
                    self.recorded,
                    self.recording,
                    self.depth,
                );
            }
        }
    }
}

/// A sample's totals (`y` plus the static `offset`) and their changes from `last`.
#[inline(always)]
fn change<const L: usize>(
    last: &[f64; L],
    offset: &[f64; L],
    y: &[f64; L],
) -> ([f64; L], [f64; L]) {
    let s: [f64; L] = std::array::from_fn(|k| y[k] + offset[k]);
    let d: [f64; L] = std::array::from_fn(|k| s[k] - last[k]);
    (s, d)
}

/// The samples of four segments (at `at` of each row of `samples`, static `offset`) up
/// to the first that reverses one of them: the extremes widened (`EXTREMES`), the
/// latest totals and directions moved (`MOVING`: every direction is already non-zero,
/// so none changes without a reversal). Returns that sample's totals and changes, its
/// reversals not yet taken; `None` at the end of the rows.
#[inline(always)]
fn scan<'r, const EXTREMES: bool, const MOVING: bool>(
    samples: &mut impl Iterator<Item = &'r [f64]>,
    at: usize,
    offset: &[f64; 4],
    (last, dir): (&mut [f64; 4], &mut [f64; 4]),
    (hi, lo): (&mut [f64; 4], &mut [f64; 4]),
) -> Option<([f64; 4], [f64; 4])> {
    let (mut l, mut dr, mut h, mut w) = (*last, *dir, *hi, *lo);
    let mut found = None;
    for y in samples {
        let Some(v) = y[at..].first_chunk::<4>() else {
            break;
        };
        if EXTREMES {
            for k in 0..4 {
                widen(&mut h[k], &mut w[k], v[k]);
            }
        }
        let (s, d) = change(&l, offset, v);
        if reverses(&d, &dr) {
            found = Some((s, d));
            break;
        }
        if MOVING {
            l = s;
        } else {
            turn(&mut l, &mut dr, &s, &d);
        }
    }
    (*last, *dir, *hi, *lo) = (l, dr, h, w);
    found
}

/// Whether a change `d` reverses any of the directions `dir`.
#[inline(always)]
fn reverses<const L: usize>(d: &[f64; L], dir: &[f64; L]) -> bool {
    (0..L).fold(false, |any, k| any | (d[k] * dir[k] < 0.0))
}

/// Moves the latest totals to `s` and the directions to the sign of each change `d`.
#[inline(always)]
fn turn<const L: usize>(last: &mut [f64; L], dir: &mut [f64; L], s: &[f64; L], d: &[f64; L]) {
    for k in 0..L {
        // sign(d), or the old direction where d is 0 (or NaN); a select, no branch.
        let moved = (d[k] > 0.0) | (d[k] < 0.0);
        dir[k] = if moved { 1f64.copysign(d[k]) } else { dir[k] };
        last[k] = s[k];
    }
}

/// The streaming rainflow counter of every segment of a run (reused across variants).
#[derive(Debug, Default)]
pub struct Counter {
    spec: Option<FatigueSpec>,
    segments: usize,
    /// Static stress added to each segment's dynamic stress, Pa.
    offset: Vec<f64>,
    /// Latest total stress of each segment.
    last: Vec<f64>,
    /// Sign of each segment's latest non-zero change: -1, 0 (none yet) or +1.
    dir: Vec<f64>,
    channels: Vec<Channel>,
    started: bool,
    depth: usize,
    recording: bool,
    recorded: Vec<CountedCycle>,
    scratch: Vec<f64>,
}

impl Counter {
    pub fn new() -> Counter {
        Counter::default()
    }

    /// Prepares for a variant with `segments` per section; static offsets are zero until
    /// [`Counter::set_static`].
    pub fn reset(&mut self, segments: usize, spec: FatigueSpec) {
        let n = 4 * segments;
        self.spec = Some(spec);
        self.segments = segments;
        self.offset.clear();
        self.offset.resize(n, 0.0);
        self.last.clear();
        self.last.resize(n, 0.0);
        self.dir.clear();
        self.dir.resize(n, 0.0);
        self.channels.resize_with(n, Channel::default);
        for c in &mut self.channels {
            c.stack.clear();
            c.damage = 0.0;
            c.cycles = 0.0;
            c.max_range = 0.0;
            c.undefined = false;
        }
        self.started = false;
        self.depth = 0;
        self.recording = false;
        self.recorded.clear();
    }

    /// Puts the counter in the state another counter reached on the same samples (one
    /// [`ChannelState`] per segment, loop order, after `reset` with the same spec):
    /// `started` when a sample was taken, `depth` the deepest stack seen. [`Counter::finish`]
    /// then closes the residue and folds the damage exactly as after streaming here.
    pub fn restore(&mut self, started: bool, depth: usize, channels: &[ChannelState]) {
        for (k, st) in channels.iter().enumerate().take(self.channels.len()) {
            let c = &mut self.channels[k];
            c.stack.clear();
            c.stack.extend_from_slice(&st.stack);
            c.damage = st.damage;
            c.cycles = st.cycles;
            c.max_range = st.max_range;
            c.undefined = st.undefined;
            self.last[k] = st.last;
            self.dir[k] = st.dir;
        }
        self.started = started;
        self.depth = depth;
    }

    /// Sets the static stress of every segment, Pa (the upper end's: see docs/model.md);
    /// may change during a run (the travel scenario's bands).
    pub fn set_static(&mut self, static_stress: &[f64]) {
        let n = self.offset.len().min(static_stress.len());
        self.offset[..n].copy_from_slice(&static_stress[..n]);
    }

    /// Keeps every counted cycle of this run (for `simulate --cycles`).
    pub fn record(&mut self) {
        self.recording = true;
    }

    /// The cycles kept since [`Counter::record`].
    pub fn take_recorded(&mut self) -> Vec<CountedCycle> {
        std::mem::take(&mut self.recorded)
    }

    fn sink<'a>(
        spec: &'a FatigueSpec,
        segments: usize,
        k: usize,
        recorded: &'a mut Vec<CountedCycle>,
        recording: bool,
    ) -> Sink<'a> {
        let si = (k / segments.max(1)).min(3);
        Sink {
            curve: &spec.curve,
            strength: spec.strength[si],
            record: recording.then(|| (recorded, RopeSection::ALL[si], k % segments.max(1))),
        }
    }

    /// Takes one sample of every segment's dynamic stress, Pa (inside the window).
    #[inline(always)]
    pub fn observe(&mut self, dynamic: &[f64]) {
        if self.spec.is_none() {
            return;
        }
        let n = self.last.len().min(dynamic.len());
        if !self.started {
            self.started = true;
            let chans = self.channels.iter_mut().zip(&mut self.last);
            for ((c, last), (&y, &off)) in chans.zip(dynamic.iter().zip(&self.offset)) {
                *last = y + off;
                // The first sample is the starting point S.
                c.stack.push(*last);
            }
            self.depth = self.depth.max(1);
            return;
        }
        // Four segments at a time (4n segments: no remainder in practice): a branch-free
        // test and update per group of four; the reversal work (rare) runs only for a
        // group where a segment reverses, in segment order as sample by sample.
        let (mut lanes, last, dir, offset) = self.lanes();
        let (last, dir, offset) = (&mut last[..n], &mut dir[..n], &offset[..n]);
        let dynamic = &dynamic[..n];
        let groups = last.len() / 4 * 4;
        let (l4, lr) = last.split_at_mut(groups);
        let (d4, dr) = dir.split_at_mut(groups);
        let (l4, d4) = (l4.as_chunks_mut::<4>().0, d4.as_chunks_mut::<4>().0);
        let (o4, y4) = (offset.as_chunks::<4>().0, dynamic.as_chunks::<4>().0);
        for (g, ((l, d), (o, y))) in l4.iter_mut().zip(d4).zip(o4.iter().zip(y4)).enumerate() {
            lanes.sample(4 * g, l, d, o, y);
        }
        for (k, (l, d)) in lr.iter_mut().zip(dr).enumerate() {
            let k = groups + k;
            let (l, d) = (std::array::from_mut(l), std::array::from_mut(d));
            lanes.sample(k, l, d, &[offset[k]], &[dynamic[k]]);
        }
    }

    /// The counter split for a sample loop: the cycle side ([`Lanes`]) and the
    /// segments' latest totals, directions and static offsets.
    #[inline(always)]
    fn lanes(&mut self) -> (Lanes<'_>, &mut [f64], &mut [f64], &[f64]) {
        let lanes = Lanes {
            channels: &mut self.channels,
            spec: self.spec.as_ref(),
            segments: self.segments,
            recorded: &mut self.recorded,
            recording: self.recording,
            depth: &mut self.depth,
        };
        (lanes, &mut self.last, &mut self.dir, &self.offset)
    }

    /// [`Counter::observe`] of the dynamic stresses at `offset` of every row of `rows`
    /// from row `from` on, the same result: four segments at a time across the rows, their
    /// latest totals and directions in registers. (Cycles being recorded keep the sample
    /// by sample order, in which the record lists them.)
    #[inline(always)]
    pub fn observe_rows(&mut self, rows: Rows<'_>, from: usize, offset: usize) {
        if self.spec.is_none() {
            return;
        }
        if !self.fast_rows(rows, offset) {
            for y in rows.iter().skip(from) {
                self.observe(&y[offset.min(y.len())..]);
            }
            return;
        }
        self.rows_fast::<false>(rows, from, offset, &mut [], &mut []);
    }

    /// [`Counter::observe_rows`] that also widens `max` and `min`, the running extremes of
    /// the same dynamic stresses (one per segment; a NaN sample leaves them as they are),
    /// in the same pass over the samples: one load of each sample and one loop instead of
    /// two. Returns false, and changes nothing, where that pass does not apply (no spec,
    /// cycles being recorded, extremes of another length, segments not in fours or not
    /// all in the rows): the caller then widens the extremes itself.
    #[inline(always)]
    pub fn observe_rows_with_extremes(
        &mut self,
        rows: Rows<'_>,
        from: usize,
        offset: usize,
        max: &mut [f64],
        min: &mut [f64],
    ) -> bool {
        let n = self.last.len();
        if self.spec.is_none() || max.len() != n || min.len() != n || !self.fast_rows(rows, offset)
        {
            return false;
        }
        self.rows_fast::<true>(rows, from, offset, max, min);
        true
    }

    /// Whether the rows can take the pass by groups of four segments.
    fn fast_rows(&self, rows: Rows<'_>, offset: usize) -> bool {
        let n = self.last.len();
        !self.recording && n.is_multiple_of(4) && offset + n <= rows.outputs()
    }

    /// The pass of [`Counter::observe_rows`] (`fast_rows` holds), with the extremes
    /// (`EXTREMES`, one per segment) widened alongside.
    #[inline(always)]
    fn rows_fast<const EXTREMES: bool>(
        &mut self,
        rows: Rows<'_>,
        from: usize,
        offset: usize,
        max: &mut [f64],
        min: &mut [f64],
    ) {
        let n = self.last.len();
        let mut from = from;
        if !self.started {
            // The first sample starts every channel.
            let Some(y) = rows.iter().nth(from) else {
                return;
            };
            self.observe(&y[offset..]);
            if EXTREMES {
                for ((hi, lo), &v) in max
                    .iter_mut()
                    .zip(min.iter_mut())
                    .zip(&y[offset..offset + n])
                {
                    widen(hi, lo, v);
                }
            }
            from += 1;
        }
        let (mut lanes, last, dir, statics) = self.lanes();
        let (l4, d4) = (last.as_chunks_mut::<4>().0, dir.as_chunks_mut::<4>().0);
        let o4 = statics.as_chunks::<4>().0;
        let (max4, min4) = (max.as_chunks_mut::<4>().0, min.as_chunks_mut::<4>().0);
        for (g, ((l, d), o)) in l4.iter_mut().zip(d4).zip(o4).enumerate() {
            let (mut last, mut dir) = (*l, *d);
            let (mut hi, mut lo) = if EXTREMES {
                (max4[g], min4[g])
            } else {
                ([0.0; 4], [0.0; 4])
            };
            let at = offset + 4 * g;
            let mut samples = rows.from(from).iter();
            // The samples up to the next reversal in a loop without calls (its running
            // values stay in registers), then that reversal's work.
            loop {
                // Once every segment has moved, a sample that reverses none of them keeps
                // every direction (its change is zero, NaN or of the same sign): that
                // loop only moves the totals.
                let moving = dir.iter().all(|&v| v != 0.0);
                let reversal = if moving {
                    scan::<EXTREMES, true>(
                        &mut samples,
                        at,
                        o,
                        (&mut last, &mut dir),
                        (&mut hi, &mut lo),
                    )
                } else {
                    scan::<EXTREMES, false>(
                        &mut samples,
                        at,
                        o,
                        (&mut last, &mut dir),
                        (&mut hi, &mut lo),
                    )
                };
                let Some((s, d)) = reversal else { break };
                lanes.reversals(4 * g, last, dir, d);
                turn(&mut last, &mut dir, &s, &d);
            }
            (*l, *d) = (last, dir);
            if EXTREMES {
                (max4[g], min4[g]) = (hi, lo);
            }
        }
    }

    #[cold]
    #[inline(never)]
    #[allow(clippy::too_many_arguments)]
    fn reversal(
        c: &mut Channel,
        v: f64,
        spec: Option<&FatigueSpec>,
        segments: usize,
        k: usize,
        recorded: &mut Vec<CountedCycle>,
        recording: bool,
        depth: &mut usize,
    ) {
        let Some(spec) = spec else { return };
        let mut sink = Counter::sink(spec, segments, k, recorded, recording);
        *depth = (*depth).max(c.push(v, spec.residue, &mut sink));
    }

    /// Closes the history (the last sample is a reversal) and the residue, and folds the
    /// damage. `window_s` is the time the samples span, s.
    pub fn finish(&mut self, window_s: f64) -> FatigueSummary {
        let segments = self.segments;
        let mut scratch = std::mem::take(&mut self.scratch);
        if let (Some(spec), true) = (&self.spec, self.started) {
            for (k, c) in self.channels.iter_mut().enumerate() {
                let mut sink = Counter::sink(spec, segments, k, &mut self.recorded, self.recording);
                let v = self.last[k];
                if c.stack.last() != Some(&v) {
                    self.depth = self.depth.max(c.push(v, spec.residue, &mut sink));
                }
                match spec.residue {
                    Residue::Half => {
                        for i in 1..c.stack.len() {
                            let cy = Cycle::between(c.stack[i - 1], c.stack[i], 0.5);
                            c.count(cy, &mut sink);
                        }
                    }
                    Residue::Repeat => close_repeating(c, &mut scratch, &mut sink),
                }
            }
        }
        self.scratch = scratch;
        self.summary(window_s)
    }

    fn summary(&self, window_s: f64) -> FatigueSummary {
        let n = self.segments.max(1);
        let finite = |d: f64| d.is_finite().then_some(d);
        let life = |d: Option<f64>| d.filter(|&d| d > 0.0).map(|d| 1.0 / d).and_then(finite);
        let mut sections = Vec::with_capacity(4);
        for (si, section) in RopeSection::ALL.into_iter().enumerate() {
            let chans = self.channels.get(si * n..(si + 1) * n).unwrap_or(&[]);
            let (mut worst, mut undefined) = (0, false);
            for (i, c) in chans.iter().enumerate() {
                undefined |= c.undefined;
                if c.damage > chans[worst].damage {
                    worst = i;
                }
            }
            let c = chans.get(worst);
            let damage = match c {
                _ if undefined => None,
                Some(c) => finite(c.damage),
                None => Some(0.0),
            };
            sections.push(SectionFatigue {
                section,
                damage,
                life_events: life(damage),
                worst_segment: worst,
                cycles: c.map_or(0.0, |c| c.cycles),
                max_range_mpa: c.map_or(0.0, |c| c.max_range * 1e-6),
            });
        }
        let damage = sections
            .iter()
            .try_fold(0.0_f64, |m, s| s.damage.map(|d| m.max(d)));
        let steady = self.spec.is_some_and(|s| s.steady) && window_s > 0.0;
        let rate = damage
            .filter(|_| steady)
            .map(|d| d / window_s)
            .and_then(finite);
        FatigueSummary {
            fatigue_damage: damage,
            fatigue_life_events: life(damage),
            fatigue_damage_rate: rate,
            fatigue_life_hours: life(rate).map(|s| s / 3600.0),
            fatigue_stack_depth: self.depth,
            fatigue_sections: sections,
        }
    }
}

/// Closes a residue as if the history repeated: the residue followed by itself, counted by
/// the four-point rule, closes exactly the cycles the repetition closes (what is left is
/// the residue again).
fn close_repeating(c: &mut Channel, scratch: &mut Vec<f64>, sink: &mut Sink<'_>) {
    if c.stack.len() < 2 {
        return;
    }
    let mut twice = c.stack.clone();
    twice.extend_from_slice(&c.stack);
    scratch.clear();
    for v in peaks_and_valleys(&twice) {
        scratch.push(v);
        while scratch.len() >= 4 {
            let n = scratch.len();
            let s = &scratch;
            let (x, y, z) = (
                (s[n - 1] - s[n - 2]).abs(),
                (s[n - 2] - s[n - 3]).abs(),
                (s[n - 3] - s[n - 4]).abs(),
            );
            if x < y || z < y {
                break;
            }
            let cy = Cycle::between(s[n - 3], s[n - 2], 1.0);
            c.count(cy, sink);
            scratch[n - 3] = scratch[n - 1];
            scratch.truncate(n - 2);
        }
    }
}

#[cfg(test)]
#[path = "fatigue_tests.rs"]
mod tests;
