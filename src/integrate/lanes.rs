//! The step loop's view of one variant ([`Lanes`]): slots in lane order (complex pairs
//! as two rows, real slots as one), the shifted state's step coefficients, the output
//! weights by block, the chunk buffer's geometry ([`CHUNK`], [`Line`]); the lane scalar
//! ([`Scalar`]) and the lane formats ([`Lane`]: f64 four or eight to a vector, f32 eight
//! or sixteen); and a variant's views ([`Views`]: every other format regrouped and
//! rounded once from the f64 four-lane one).

use crate::excitation::{Excitation, INPUTS};
use crate::reduced::complex_modes::C64;
use crate::reduced::layout::{Layout, Weight, OUT_STRESS};

/// Steps whose outputs are computed together: the state recursion fills a chunk, then
/// one small matrix product gives all its outputs (each row of the output matrix is then
/// loaded once per [`STEP_BLOCK`] steps instead of once per step).
pub(super) const CHUNK: usize = 48;

/// Outputs of one register block of the stresses (four per segment, so no padding).
pub(super) const QUAD: usize = 4;

/// The scalar of the state recursion and the output product: f64, or f32 for screening.
/// The coefficients are computed in f64 and rounded once per variant
/// ([`Views::prepare`]); the inputs, the feedthrough and the outputs the observer reads
/// stay f64.
pub(super) trait Scalar:
    Copy
    + Default
    + std::fmt::Debug
    + std::ops::Add<Output = Self>
    + std::ops::Mul<Output = Self>
    + bytemuck::Pod
    + 'static
{
    fn from_f64(x: f64) -> Self;
    fn to_f64(self) -> f64;
    /// a * b + c with one rounding.
    fn fused(self, b: Self, c: Self) -> Self;
}

impl Scalar for f64 {
    #[inline(always)]
    fn from_f64(x: f64) -> f64 {
        x
    }
    #[inline(always)]
    fn to_f64(self) -> f64 {
        self
    }
    #[inline(always)]
    fn fused(self, b: f64, c: f64) -> f64 {
        self.mul_add(b, c)
    }
}

impl Scalar for f32 {
    #[inline(always)]
    fn from_f64(x: f64) -> f32 {
        x as f32
    }
    #[inline(always)]
    fn to_f64(self) -> f64 {
        self as f64
    }
    #[inline(always)]
    fn fused(self, b: f32, c: f32) -> f32 {
        self.mul_add(b, c)
    }
}

/// A lane format of the step loop: its scalar ([`Scalar`]) and how many rows one vector
/// holds. [`F64x4`] and [`F32x8`] fill an AVX2 vector (the portable and the AVX2
/// kernels), [`F64x8`] and [`F32x16`] an AVX-512 one (the AVX-512 kernel).
pub(super) trait Lane: Copy + Default + std::fmt::Debug + 'static {
    type S: Scalar;
    /// Rows per lane group: one vector.
    const LANES: usize;
    /// Whether the product computes the stresses as outer products (see
    /// [`Lanes::wt`]): the sixteen-lane format, whose horizontal sums cost about as much
    /// as its multiply-adds. (In F64x8 the outer products measured within a few per cent
    /// of the sums, faster at n = 5 and 40, slower at 20: not worth new round-off.)
    const OUTER: bool;
    /// A lane group's state at one step.
    type Group: Copy
        + Default
        + std::fmt::Debug
        + bytemuck::Pod
        + std::ops::Index<usize, Output = Self::S>
        + std::ops::IndexMut<usize>;
    /// The group with each pair of lanes (0, 1), (2, 3).. swapped.
    #[inline(always)]
    fn swap_pairs(g: &Self::Group) -> Self::Group {
        let mut out = *g;
        for l in (0..Self::LANES).step_by(2) {
            out[l] = g[l + 1];
            out[l + 1] = g[l];
        }
        out
    }
    /// The lanes' sum, in the order the vector reductions of the product add them: the
    /// halves of a vector wider than AVX2's first, then pairs, then the pairs' sums.
    #[inline(always)]
    fn sum(a: &Self::Group) -> Self::S {
        // Lanes of an AVX2 vector: four f64 or eight f32.
        let width = 32 / std::mem::size_of::<Self::S>();
        let lane = |l: usize| {
            if Self::LANES > width {
                a[l] + a[l + width]
            } else {
                a[l]
            }
        };
        let pair = |l: usize| lane(l) + lane(l + 1);
        if width == 4 {
            pair(0) + pair(2)
        } else {
            (pair(0) + pair(2)) + (pair(4) + pair(6))
        }
    }
    /// This format's view of the variant.
    fn view(v: &Views) -> &Lanes<Self>;
    fn view_mut(v: &mut Views) -> &mut Lanes<Self>;
}

/// Defines a lane format: its marker type, scalar, width and view.
macro_rules! lane_format {
    ($(#[$doc:meta])* $name:ident, $s:ty, $n:literal, $outer:literal, $field:ident) => {
        $(#[$doc])*
        #[derive(Debug, Default, Clone, Copy)]
        pub(super) struct $name;

        impl Lane for $name {
            type S = $s;
            const LANES: usize = $n;
            const OUTER: bool = $outer;
            type Group = [$s; $n];
            fn view(v: &Views) -> &Lanes<Self> {
                &v.$field
            }
            fn view_mut(v: &mut Views) -> &mut Lanes<Self> {
                &mut v.$field
            }
        }
    };
}

lane_format!(
    /// f64, four to an AVX2 vector: the portable and the AVX2 kernels, and the view
    /// every run converts its modal state through.
    F64x4, f64, 4, false, wide
);
lane_format!(
    /// f32, eight to an AVX2 vector.
    F32x8, f32, 8, false, f32x8
);
lane_format!(
    /// f64, eight to an AVX-512 vector.
    F64x8, f64, 8, false, f64x8
);
lane_format!(
    /// f32, sixteen to an AVX-512 vector.
    F32x16, f32, 16, true, f32x16
);

/// Which scalar the step loop runs in: f64, or f32 for screening (twice the lanes to a
/// vector; held to the GPU path's tolerances).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum Precision {
    #[default]
    F64,
    F32,
}

impl Precision {
    pub const NAMES: &'static str = "f64 or f32";

    pub fn parse(s: &str) -> Option<Precision> {
        match s {
            "f64" => Some(Precision::F64),
            "f32" => Some(Precision::F32),
            _ => None,
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            Precision::F64 => "f64",
            Precision::F32 => "f32",
        }
    }
}

/// A variant's lane views: the f64 four-lane one ([`Lanes::pack`]; its shift A1 also
/// converts the state of every other format), and the one of the run's format regrouped
/// from it where that is another.
#[derive(Debug, Default, Clone)]
pub(super) struct Views {
    pub(super) wide: Lanes<F64x4>,
    pub(super) f32x8: Lanes<F32x8>,
    pub(super) f64x8: Lanes<F64x8>,
    pub(super) f32x16: Lanes<F32x16>,
}

impl Views {
    /// Packs the variant `d` for a run in `T`.
    pub(super) fn prepare<T: Lane>(&mut self, d: &[f64], l: Layout) {
        self.wide.pack(d, l);
        if std::any::TypeId::of::<T>() != std::any::TypeId::of::<F64x4>() {
            let wide = std::mem::take(&mut self.wide);
            T::view_mut(self).regroup_from(&wide);
            self.wide = wide;
        }
    }
}

/// One cache line of the chunk buffer ([`Scratch::x`]): two AVX2 lane groups or one
/// AVX-512 group. A `Vec<Group>` is aligned to 16 bytes only, so every other 4-wide load
/// or store of a group straddled two lines (an extra load or store each, in the
/// product's and the recursion's inner loops).
#[derive(Debug, Default, Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
#[repr(C, align(64))]
pub(super) struct Line([f64; 8]);

/// The weights of one output block on one lane group ([`Lanes::w`]), cache-line aligned
/// for the same reason as [`Line`].
#[derive(Debug, Default, Clone, Copy)]
#[repr(C, align(64))]
pub(super) struct Weights<G>([G; QUAD]);

impl<G> std::ops::Deref for Weights<G> {
    type Target = [G; QUAD];
    fn deref(&self) -> &[G; QUAD] {
        &self.0
    }
}

impl<G> std::ops::DerefMut for Weights<G> {
    fn deref_mut(&mut self) -> &mut [G; QUAD] {
        &mut self.0
    }
}

/// The step loop's view of one variant in the lane scalar `T`, rebuilt per variant in the
/// worker's scratch.
///
/// The state is held in rows of real numbers, [`Lane::LANES`] rows to a group: first the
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
pub(super) struct Lanes<T: Lane> {
    /// Slot of each entry: the complex slots (entry e on rows 2 e, 2 e + 1), then the
    /// real ones (entry e on row e + complex).
    pub(super) order: Vec<usize>,
    pub(super) complex: usize,
    /// Groups holding a complex pair (the last may also hold real slots).
    pub(super) pair_groups: usize,
    pub(super) groups: usize,
    /// What one step of each group needs (see [`StepCoef`]).
    pub(super) coef: Vec<StepCoef<T::Group>>,
    /// Per group and input, A1 of each row (the real part's on a real-part row, the
    /// imaginary part's on an imaginary-part row): the shift between the modal state and
    /// the rows (the f64 view's only: the f32 state converts through it).
    pub(super) a1: Vec<[T::Group; INPUTS]>,
    /// The feedthrough of the shifted state, D + Re(cz A1): per active input (in input
    /// order) a row of `ystride` outputs, zero on the pad outputs. f64 in both views:
    /// it is added to the f64 outputs.
    pub(super) d: Vec<f64>,
    /// Stress quads (the output blocks after the accelerations' one).
    pub(super) stress_quads: usize,
    /// Row stride of the chunk's outputs (`Scratch::y`): the packed cz stride, or more
    /// where the stress quads run past it.
    pub(super) ystride: usize,
    /// Active inputs, in input order.
    pub(super) inputs: Vec<usize>,
    /// Output weights by block and group: `w[b * groups + g][k]` is the weight on each
    /// row of group g of output k of block b (see [`block_of`]; zero on pad rows
    /// and pad outputs); y = sum over rows of w x, w = cz_re on a real-part or real
    /// slot's row and -cz_im on an imaginary-part row.
    pub(super) w: Vec<Weights<T::Group>>,
    /// The stress weights by row, for the outer-product formats ([`Lane::OUTER`]; empty
    /// in the others): `wt[r * wt_vectors + v][l]` is the weight on row r of stress
    /// output `OUT_STRESS + v * LANES + l`, for the stresses that fill whole vectors, so
    /// one step's stresses are sums over rows of a broadcast state times these vectors,
    /// with no horizontal sums.
    pub(super) wt: Vec<Aligned<T::Group>>,
    /// Vectors of [`Lanes::wt`] per row.
    pub(super) wt_vectors: usize,
}

/// One vector of [`Lanes::wt`], cache-line aligned for the reason given at [`Line`].
#[derive(Debug, Default, Clone, Copy)]
#[repr(C, align(64))]
pub(super) struct Aligned<G>(pub(super) G);

/// What one step of a lane group needs, row by row: `p` = [pa, pb], and per active input
/// (the first `inputs.len()` entries of `a`, in input order) the weights of the shifted
/// recursion (see [`Lanes`]), A0 + P A1 and Ah, of each row (the real part's on a
/// real-part row, the imaginary part's on an imaginary-part row); zero on pad rows. A
/// fixed size, so the step loop reads them at constant offsets instead of copying them
/// out per pass; cache-line aligned for the reason given at [`Line`].
#[derive(Debug, Default, Clone, Copy)]
#[repr(C, align(64))]
pub(super) struct StepCoef<G> {
    pub(super) p: [G; 2],
    pub(super) a: [[G; 2]; INPUTS],
}

/// Which part of a slot's state a row holds.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) enum Row {
    Re,
    Im,
    Real,
}

impl<T: Lane> Lanes<T> {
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
        ((r / T::LANES) * (CHUNK + 1) + t, r % T::LANES)
    }
}

impl Lanes<F64x4> {
    /// Builds the lane view of the packed variant `d`.
    pub(super) fn pack(&mut self, d: &[f64], l: Layout) {
        let (s, stride) = (l.slots, l.cz_stride());
        let complex = |j: &usize| d[l.lam_im() + j] != 0.0 || d[l.p_im() + j] != 0.0;
        self.order.clear();
        self.order.extend((0..s).filter(complex));
        let c = self.order.len();
        self.order.extend((0..s).filter(|j| !complex(j)));
        self.complex = c;
        self.pair_groups = (2 * c).div_ceil(F64x4::LANES);
        self.groups = (s + c).div_ceil(F64x4::LANES);
        let active = Excitation::from_header(d).active();
        self.inputs.clear();
        self.inputs.extend((0..INPUTS).filter(|&i| active[i]));
        let groups = self.groups;
        let o = l.outputs;
        self.stress_quads = o.saturating_sub(OUT_STRESS).div_ceil(QUAD);
        let blocks = 1 + self.stress_quads;
        self.ystride = stride.max(block_start(blocks).next_multiple_of(QUAD));
        let ys = self.ystride;
        let mut coef = std::mem::take(&mut self.coef);
        let mut a1 = std::mem::take(&mut self.a1);
        let mut w = std::mem::take(&mut self.w);
        coef.clear();
        coef.resize(groups, StepCoef::default());
        a1.clear();
        a1.resize(groups, [[0.0; 4]; INPUTS]);
        w.clear();
        w.resize(blocks * groups, Weights::default());
        for (r, j, part) in self.rows() {
            let (g, lane) = (r / F64x4::LANES, r % F64x4::LANES);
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
                let (b, kk) = block_of(k);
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
                let (b, kk) = block_of(k);
                *dk = d[l.d() + i * o + k];
                for (g, a) in a1.iter().enumerate() {
                    let wg = &w[b * groups + g][kk];
                    *dk += (0..F64x4::LANES).map(|r| wg[r] * a[i][r]).sum::<f64>();
                }
            }
        }
        self.coef = coef;
        self.a1 = a1;
        self.w = w;
        self.d = dd;
    }

    /// Copies a modal state (original slot order), at a time with inputs `u`, into step t
    /// of the chunk buffer `x` of a run in `T`, shifted (see [`Lanes`]) and rounded.
    pub(super) fn put<T: Lane>(
        &self,
        x: &mut [T::Group],
        t: usize,
        zre: &[f64],
        zim: &[f64],
        u: &[f64; INPUTS],
    ) {
        for (r, j, part) in self.rows() {
            let (at, lane) = Lanes::<T>::at(r, t);
            let z = if part == Row::Im { zim[j] } else { zre[j] };
            x[at][lane] = T::S::from_f64(z - self.shift(r, u));
        }
    }

    /// The inverse of [`Lanes::put`] (a real slot's imaginary part is zero).
    pub(super) fn get<T: Lane>(
        &self,
        x: &[T::Group],
        t: usize,
        zre: &mut [f64],
        zim: &mut [f64],
        u: &[f64; INPUTS],
    ) {
        for (r, j, part) in self.rows() {
            let (at, lane) = Lanes::<T>::at(r, t);
            let z = x[at][lane].to_f64() + self.shift(r, u);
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
        let (g, lane) = (r / F64x4::LANES, r % F64x4::LANES);
        self.inputs
            .iter()
            .map(|&i| self.a1[g][i][lane] * u[i])
            .sum()
    }
}

impl<T: Lane> Lanes<T> {
    /// The view of `wide` in format `T`: the same rows, `T::LANES` to a group, every
    /// coefficient rounded once to `T::S` (the feedthrough stays f64).
    pub(super) fn regroup_from(&mut self, wide: &Lanes<F64x4>) {
        self.order.clone_from(&wide.order);
        self.inputs.clone_from(&wide.inputs);
        self.d.clone_from(&wide.d);
        self.complex = wide.complex;
        self.stress_quads = wide.stress_quads;
        self.ystride = wide.ystride;
        let c = wide.complex;
        self.pair_groups = (2 * c).div_ceil(T::LANES);
        self.groups = (wide.order.len() + c).div_ceil(T::LANES);
        let (groups, blocks) = (self.groups, 1 + self.stress_quads);
        self.a1.clear();
        self.coef.clear();
        self.coef.resize(groups, StepCoef::default());
        self.w.clear();
        self.w.resize(blocks * groups, Weights::default());
        let (wg, ng) = (wide.groups, groups);
        let round = T::S::from_f64;
        for (r, _, _) in wide.rows() {
            let (g, lane) = (r / T::LANES, r % T::LANES);
            let (gw, lw) = (r / F64x4::LANES, r % F64x4::LANES);
            let (to, from) = (&mut self.coef[g], &wide.coef[gw]);
            for (p, q) in to.p.iter_mut().zip(&from.p) {
                p[lane] = round(q[lw]);
            }
            for (a, b) in to.a.iter_mut().zip(&from.a) {
                for (p, q) in a.iter_mut().zip(b) {
                    p[lane] = round(q[lw]);
                }
            }
            for b in 0..blocks {
                let (to, from) = (&mut self.w[b * ng + g], &wide.w[b * wg + gw]);
                for (p, q) in to.iter_mut().zip(from.iter()) {
                    p[lane] = round(q[lw]);
                }
            }
        }
        self.transpose_stress_weights();
    }

    /// Fills [`Lanes::wt`] from [`Lanes::w`] (the same rounded values) for the
    /// outer-product formats; empties it for the others.
    fn transpose_stress_weights(&mut self) {
        self.wt.clear();
        self.wt_vectors = 0;
        if !T::OUTER {
            return;
        }
        // Whole vectors only: the stresses left over run as the other formats' quads.
        let groups = self.groups;
        let nv = QUAD * self.stress_quads / T::LANES;
        let stresses = nv * T::LANES;
        let rows = self.order.len() + self.complex;
        self.wt_vectors = nv;
        self.wt.resize(rows * nv, Aligned::default());
        for r in 0..rows {
            let (g, lane) = (r / T::LANES, r % T::LANES);
            for s in 0..stresses {
                let (b, kk) = block_of(OUT_STRESS + s);
                self.wt[r * nv + s / T::LANES].0[s % T::LANES] = self.w[b * groups + g][kk][lane];
            }
        }
    }
}

/// The output block of output `k` and its place in it: block 0 holds the
/// accelerations (outputs before `OUT_STRESS`), block 1 + q the stresses
/// `OUT_STRESS + 4 q..`.
pub(super) fn block_of(k: usize) -> (usize, usize) {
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

/// Moves every group's state at step `from` of the chunk buffer to step `to`.
pub(super) fn carry<G: Copy>(x: &mut [G], from: usize, to: usize) {
    for g in x.chunks_exact_mut(CHUNK + 1) {
        g[to] = g[from];
    }
}
