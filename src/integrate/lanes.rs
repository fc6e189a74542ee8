//! The step loop's view of one variant ([`Lanes`]): slots in lane order (complex pairs
//! as two rows, real slots as one), the shifted state's step coefficients, the output
//! weights by block, the chunk buffer's geometry ([`CHUNK`], [`Line`]).

use crate::excitation::{Excitation, INPUTS};
use crate::reduced::complex_modes::C64;
use crate::reduced::layout::{Layout, Weight, OUT_STRESS};

/// Steps whose outputs are computed together: the state recursion fills a chunk, then
/// one small matrix product gives all its outputs (each row of the output matrix is then
/// loaded once per [`STEP_BLOCK`] steps instead of once per step).
pub(super) const CHUNK: usize = 48;

/// Outputs of one register block of the stresses (four per segment, so no padding).
pub(super) const QUAD: usize = 4;

/// Slots per lane group: one 4-wide vector of the state recursion.
pub(super) const LANES: usize = 4;
/// A lane group's state at one step.
pub(super) type Group = [f64; LANES];

/// Two lane groups on one cache line: the chunk buffer's storage ([`Scratch::x`]). A
/// `Vec<Group>` is aligned to 16 bytes only, so every other 4-wide load or store of a
/// group straddled two lines (an extra load or store each, in the product's and the
/// recursion's inner loops).
#[derive(Debug, Default, Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
#[repr(C, align(64))]
pub(super) struct Line([Group; 2]);

/// The weights of one output block on one lane group ([`Lanes::w`]), cache-line aligned
/// for the same reason as [`Line`].
#[derive(Debug, Default, Clone, Copy)]
#[repr(C, align(64))]
pub(super) struct Weights([Group; QUAD]);

impl std::ops::Deref for Weights {
    type Target = [Group; QUAD];
    fn deref(&self) -> &[Group; QUAD] {
        &self.0
    }
}

impl std::ops::DerefMut for Weights {
    fn deref_mut(&mut self) -> &mut [Group; QUAD] {
        &mut self.0
    }
}

/// The step loop's view of one variant, rebuilt per variant in the worker's scratch.
///
/// The state is held in rows of real numbers, [`LANES`] rows to a group: first the
/// complex slots, each as two adjacent rows (real part on an even row, imaginary part on
/// the odd one after it), then the real slots (a real eigenvalue's state stays real: its
/// P, lambda and input weights have zero imaginary parts), one row each; the last group
/// is padded with zero rows. Rows are dense, so the output product (the dominant cost)
/// does no work on padding but the last group's.
///
/// The rows hold the shifted state x = z - A1 u (z the modal state, u the inputs at the
/// same time, A1 the RK4 weight of the step's end input): from z+ = P z + A0 u0 + Ah uh +
/// A1 u1 it follows that x+ = P x + (A0 + P A1) u0 + Ah uh, one forcing term fewer per
/// step, and the outputs Re(cz z) + D u = Re(cz x) + (D + Re(cz A1)) u take the A1 term
/// into their feedthrough ([`Lanes::d`]). `put` and `get` convert at the run's
/// boundaries (start, input jumps, end). One step of a row is
/// x' = pb x_pair + (pa x + forcing), x_pair the other row of its pair (a lane swap):
/// pa = Re P and pb = -Im P on a real-part row, +Im P on an imaginary-part row, zero on
/// a real slot's row (the groups of real slots only, after the complex ones, skip the
/// swap). The forcing is computed first, off the step-to-step chain, which is then two
/// fused multiply-adds. The chunk buffer (`Scratch::x`) holds each group's state at the
/// steps of one chunk, contiguous in time: `x[g * (CHUNK + 1) + t]`, t = 0 the state
/// before the chunk's first step. The recursion writes whole groups (4-wide stores) and the output
/// product reads them as whole vectors, [`STEP_BLOCK`] steps of a group from one place:
/// the state is never copied between the two.
#[derive(Debug, Default, Clone)]
pub(super) struct Lanes {
    /// Slot of each entry: the complex slots (entry e on rows 2 e, 2 e + 1), then the
    /// real ones (entry e on row e + complex).
    pub(super) order: Vec<usize>,
    pub(super) complex: usize,
    /// Groups holding a complex pair (the last may also hold real slots).
    pub(super) pair_groups: usize,
    pub(super) groups: usize,
    /// What one step of each group needs (see [`StepCoef`]).
    pub(super) coef: Vec<StepCoef>,
    /// Per group and input, A1 of each row (the real part's on a real-part row, the
    /// imaginary part's on an imaginary-part row): the shift between the modal state and
    /// the rows.
    pub(super) a1: Vec<[Group; INPUTS]>,
    /// The feedthrough of the shifted state, D + Re(cz A1): per active input (in input
    /// order) a row of `ystride` outputs, zero on the pad outputs.
    pub(super) d: Vec<f64>,
    /// Stress quads (the output blocks after the accelerations' one).
    pub(super) stress_quads: usize,
    /// Row stride of the chunk's outputs (`Scratch::y`): the packed cz stride, or more
    /// where the stress quads run past it.
    pub(super) ystride: usize,
    /// Active inputs, in input order.
    pub(super) inputs: Vec<usize>,
    /// Output weights by block and group: `w[b * groups + g][k]` is the weight on each
    /// row of group g of output k of block b (see [`Lanes::block_of`]; zero on pad rows
    /// and pad outputs); y = sum over rows of w x, w = cz_re on a real-part or real
    /// slot's row and -cz_im on an imaginary-part row.
    pub(super) w: Vec<Weights>,
}

/// What one step of a lane group needs, row by row: `p` = [pa, pb], and per active input
/// (the first `inputs.len()` entries of `a`, in input order) the weights of the shifted
/// recursion (see [`Lanes`]), A0 + P A1 and Ah, of each row (the real part's on a
/// real-part row, the imaginary part's on an imaginary-part row); zero on pad rows. A
/// fixed size, so the step loop reads them at constant offsets instead of copying them
/// out per pass; cache-line aligned for the reason given at [`Line`].
#[derive(Debug, Default, Clone, Copy)]
#[repr(C, align(64))]
pub(super) struct StepCoef {
    pub(super) p: [Group; 2],
    pub(super) a: [[Group; 2]; INPUTS],
}

/// Which part of a slot's state a row holds.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) enum Row {
    Re,
    Im,
    Real,
}

impl Lanes {
    pub(super) fn groups(&self) -> usize {
        self.groups
    }

    /// The rows of the state: (row, slot, part), in row order.
    pub(super) fn rows(&self) -> impl Iterator<Item = (usize, usize, Row)> + '_ {
        let c = self.complex;
        self.order.iter().enumerate().flat_map(move |(e, &j)| {
            let parts = if e < c {
                [Some((2 * e, j, Row::Re)), Some((2 * e + 1, j, Row::Im))]
            } else {
                [Some((e + c, j, Row::Real)), None]
            };
            parts.into_iter().flatten()
        })
    }

    /// Where row r of step t lies in the chunk buffer: (group entry, lane).
    pub(super) fn at(r: usize, t: usize) -> (usize, usize) {
        ((r / LANES) * (CHUNK + 1) + t, r % LANES)
    }

    /// The output block of output `k` and its place in it: block 0 holds the
    /// accelerations (outputs before `OUT_STRESS`), block 1 + q the stresses
    /// `OUT_STRESS + 4 q..`.
    fn block_of(k: usize) -> (usize, usize) {
        match k.checked_sub(OUT_STRESS) {
            None => (0, k),
            Some(s) => (1 + s / QUAD, s % QUAD),
        }
    }

    /// The first output of block b.
    pub(super) fn block_start(b: usize) -> usize {
        match b {
            0 => 0,
            _ => OUT_STRESS + (b - 1) * QUAD,
        }
    }

    /// Builds the lane view of the packed variant `d`.
    pub(super) fn pack(&mut self, d: &[f64], l: Layout) {
        let (s, stride) = (l.slots, l.cz_stride());
        let complex = |j: &usize| d[l.lam_im() + j] != 0.0 || d[l.p_im() + j] != 0.0;
        self.order.clear();
        self.order.extend((0..s).filter(complex));
        let c = self.order.len();
        self.order.extend((0..s).filter(|j| !complex(j)));
        self.complex = c;
        self.pair_groups = (2 * c).div_ceil(LANES);
        self.groups = (s + c).div_ceil(LANES);
        let active = Excitation::from_header(d).active();
        self.inputs.clear();
        self.inputs.extend((0..INPUTS).filter(|&i| active[i]));
        let groups = self.groups;
        let o = l.outputs;
        self.stress_quads = o.saturating_sub(OUT_STRESS).div_ceil(QUAD);
        let blocks = 1 + self.stress_quads;
        self.ystride = stride.max(Lanes::block_start(blocks).next_multiple_of(QUAD));
        let ys = self.ystride;
        let mut coef = std::mem::take(&mut self.coef);
        let mut a1 = std::mem::take(&mut self.a1);
        let mut w = std::mem::take(&mut self.w);
        coef.clear();
        coef.resize(groups, StepCoef::default());
        a1.clear();
        a1.resize(groups, [[0.0; LANES]; INPUTS]);
        w.clear();
        w.resize(blocks * groups, Weights::default());
        for (r, j, part) in self.rows() {
            let (g, lane) = (r / LANES, r % LANES);
            let cg = &mut coef[g];
            cg.p[0][lane] = d[l.p_re() + j];
            cg.p[1][lane] = match part {
                Row::Re => -d[l.p_im() + j],
                Row::Im => d[l.p_im() + j],
                Row::Real => 0.0,
            };
            let weight = |wt: Weight, i: usize| {
                let at = |im: bool| d[l.a(wt, i, im) + j];
                C64::new(at(false), at(true))
            };
            let p = C64::new(d[l.p_re() + j], d[l.p_im() + j]);
            let part_of = |c: C64| if part == Row::Im { c.im } else { c.re };
            for (m, &i) in self.inputs.iter().enumerate() {
                let end = weight(Weight::End, i);
                cg.a[m][0][lane] = part_of(weight(Weight::Start, i) + p * end);
                cg.a[m][1][lane] = part_of(weight(Weight::Half, i));
            }
            for (i, a) in a1[g].iter_mut().enumerate() {
                a[lane] = part_of(weight(Weight::End, i));
            }
            for k in 0..o {
                let (b, kk) = Lanes::block_of(k);
                let at = j * stride + k;
                w[b * groups + g][kk][lane] = match part {
                    Row::Im => -d[l.cz_im() + at],
                    _ => d[l.cz_re() + at],
                };
            }
        }
        // D + Re(cz A1) = D + sum over rows of w A1, output by output, for the active
        // inputs (zero on the pad outputs up to the stride).
        let mut dd = std::mem::take(&mut self.d);
        dd.clear();
        dd.resize(self.inputs.len() * ys, 0.0);
        for (di, &i) in dd.chunks_exact_mut(ys).zip(&self.inputs) {
            for (k, dk) in di[..o].iter_mut().enumerate() {
                let (b, kk) = Lanes::block_of(k);
                *dk = d[l.d() + i * o + k];
                for (g, a) in a1.iter().enumerate() {
                    let wg = &w[b * groups + g][kk];
                    *dk += (0..LANES).map(|r| wg[r] * a[i][r]).sum::<f64>();
                }
            }
        }
        self.coef = coef;
        self.a1 = a1;
        self.w = w;
        self.d = dd;
    }

    /// Copies a modal state (original slot order), at a time with inputs `u`, into step t
    /// of the chunk buffer `x`, shifted (see [`Lanes`]).
    pub(super) fn put(
        &self,
        x: &mut [Group],
        t: usize,
        zre: &[f64],
        zim: &[f64],
        u: &[f64; INPUTS],
    ) {
        for (r, j, part) in self.rows() {
            let (at, lane) = Lanes::at(r, t);
            let z = if part == Row::Im { zim[j] } else { zre[j] };
            x[at][lane] = z - self.shift(r, u);
        }
    }

    /// The inverse of [`Lanes::put`] (a real slot's imaginary part is zero).
    pub(super) fn get(
        &self,
        x: &[Group],
        t: usize,
        zre: &mut [f64],
        zim: &mut [f64],
        u: &[f64; INPUTS],
    ) {
        for (r, j, part) in self.rows() {
            let (at, lane) = Lanes::at(r, t);
            let z = x[at][lane] + self.shift(r, u);
            match part {
                Row::Im => zim[j] = z,
                Row::Re => zre[j] = z,
                Row::Real => {
                    zre[j] = z;
                    zim[j] = 0.0;
                }
            }
        }
    }

    /// A1 u on row r.
    pub(super) fn shift(&self, r: usize, u: &[f64; INPUTS]) -> f64 {
        let (g, lane) = (r / LANES, r % LANES);
        self.inputs
            .iter()
            .map(|&i| self.a1[g][i][lane] * u[i])
            .sum()
    }
}

/// Moves every group's state at step `from` of the chunk buffer to step `to`.
pub(super) fn carry(x: &mut [Group], from: usize, to: usize) {
    for g in x.chunks_exact_mut(CHUNK + 1) {
        g[to] = g[from];
    }
}
