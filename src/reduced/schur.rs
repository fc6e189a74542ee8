//! Real Schur form F = Q T Q^T of a dense real matrix: Householder reduction to Hessenberg
//! form with Q accumulated (LAPACK's `dgehd2` + `dorghr`), then the Francis double-shift QR
//! iteration with Ahues-Kressner deflation and exceptional shifts (`dlahqr`), each converged
//! 2 x 2 block put in standard form (`dlanv2`).
//!
//! Why by hand: nalgebra's `Schur` has no exceptional shifts (it stalls on 6 of 150 models
//! of a grid over n, car position and rope damping; this one converges on all of them) and
//! spends most of its time in generic reflection code, so it is also the slower of the two
//! (by about 1.6x at n = 5 and n = 40). faer has a fast solver but costs minutes of build
//! time (see [`super::complex_modes`]).
//!
//! What makes it faster: the Hessenberg reduction applies each reflector in one pass over
//! the trailing columns (the right and left updates of a column fused, and the next
//! reflector's product accumulated in the same pass); the QR iteration keeps T row-major,
//! so its longest updates (three rows out to column m) are contiguous, vectorised loops;
//! and each bulge step's updates that the next step does not read are done after the next
//! reflector is formed, overlapping its square root and divisions. None of this changes
//! the order of the operations on any one entry.
//!
//! The output contract is what the eigenvector back substitution needs: T is quasi-upper
//! triangular with exact zeros below its diagonal blocks, and each 2 x 2 block has a nonzero
//! subdiagonal only for a complex-conjugate pair (equal diagonal entries, b c < 0).

use nalgebra::DMatrix;

/// Unit roundoff times the base (LAPACK's `dlamch('P')`).
const ULP: f64 = f64::EPSILON;
/// Smallest normal number (`dlamch('S')`).
const SAFMIN: f64 = f64::MIN_POSITIVE;
/// Iterations between exceptional shifts (LAPACK's `KEXSH`).
const EXCEPTIONAL_EVERY: usize = 10;

/// A column-major square matrix as a flat slice (entry (i, j) at `i + j m`); its adjacent
/// columns are taken with [`lines2`] / [`lines3`].
struct Square<'a> {
    a: &'a mut [f64],
    m: usize,
}

/// A row-major square matrix as a flat slice (entry (i, j) at `i m + j`): the QR iteration's
/// storage of T, whose longest updates (from the left, on three rows out to column m) are
/// then contiguous. Deflation runs bottom-up, so those rows are on average three times
/// longer than the columns updated from the right.
struct Rows<'a> {
    a: &'a mut [f64],
    m: usize,
}

impl Rows<'_> {
    #[inline(always)]
    fn at(&self, i: usize, j: usize) -> f64 {
        self.a[i * self.m + j]
    }

    #[inline(always)]
    fn set(&mut self, i: usize, j: usize, v: f64) {
        self.a[i * self.m + j] = v;
    }

    /// Columns `c0..c1` of the rows i, i + 1 (and i + 2), mutably.
    #[inline(always)]
    fn rows2(&mut self, i: usize, c0: usize, c1: usize) -> [&mut [f64]; 2] {
        lines2(self.a, self.m, i, c0, c1)
    }

    #[inline(always)]
    fn rows3(&mut self, i: usize, c0: usize, c1: usize) -> [&mut [f64]; 3] {
        lines3(self.a, self.m, i, c0, c1)
    }

    /// Entries `j..j + N` of row `r`, mutably.
    #[inline(always)]
    fn run<const N: usize>(&mut self, r: usize, j: usize) -> &mut [f64] {
        let b = r * self.m + j;
        &mut self.a[b..b + N]
    }
}

/// Elements `e0..e1` of the two adjacent length-m lines (columns or rows) from line `l`.
/// By `split_at_mut`, not `chunks_exact_mut` (whose division by m showed in the profile:
/// this runs three times per bulge step).
#[inline(always)]
fn lines2(a: &mut [f64], m: usize, l: usize, e0: usize, e1: usize) -> [&mut [f64]; 2] {
    let (x, y) = a[l * m..(l + 2) * m].split_at_mut(m);
    [&mut x[e0..e1], &mut y[e0..e1]]
}

/// As [`lines2`], for three lines.
#[inline(always)]
fn lines3(a: &mut [f64], m: usize, l: usize, e0: usize, e1: usize) -> [&mut [f64]; 3] {
    let (x, rest) = a[l * m..(l + 3) * m].split_at_mut(m);
    let (y, z) = rest.split_at_mut(m);
    [&mut x[e0..e1], &mut y[e0..e1], &mut z[e0..e1]]
}

/// -sign(alpha) ||[alpha; x]||, or `None` when x = 0. The plain sum of squares when it is
/// safely inside the exponent range; otherwise scaled by the largest magnitude (the
/// guarantee of `dnrm2` and `dlapy2`, without their `hypot`, which cost 15 % of a 50 x 50
/// Schur form). This sits on the bulge chase's critical path, so the common case has one
/// square root and no division.
#[inline(always)]
fn signed_norm(alpha: f64, x: &[f64]) -> Option<f64> {
    let xsq = x.iter().fold(0.0, |a, &v| a + v * v);
    let sq = alpha * alpha + xsq;
    if xsq > 1e-280 && sq < 1e280 {
        return Some(-sq.sqrt().copysign(alpha));
    }
    let xmax = x.iter().fold(0.0_f64, |a, &v| a.max(v.abs()));
    if xmax == 0.0 {
        return None;
    }
    let amax = xmax.max(alpha.abs());
    let s = 1.0 / amax;
    let sq = x
        .iter()
        .fold((alpha * s) * (alpha * s), |a, &v| a + (v * s) * (v * s));
    Some(-(amax * sq.sqrt()).copysign(alpha))
}

/// x . y with eight partial sums: a plain fold is one long dependent chain of adds, which
/// made the Hessenberg reduction latency-bound (2x nalgebra's time at 330 x 330).
#[inline(always)]
fn dot(x: &[f64], y: &[f64]) -> f64 {
    let mut acc = [0.0; 8];
    let (xc, yc) = (x.chunks_exact(8), y.chunks_exact(8));
    let tail: f64 = xc
        .remainder()
        .iter()
        .zip(yc.remainder())
        .map(|(a, b)| a * b)
        .sum();
    for (a, b) in xc.zip(yc) {
        for l in 0..8 {
            acc[l] += a[l] * b[l];
        }
    }
    ((acc[0] + acc[4]) + (acc[1] + acc[5])) + ((acc[2] + acc[6]) + (acc[3] + acc[7])) + tail
}

/// Householder reflector (`dlarfg`): for (alpha, x) returns (beta, tau) and scales `x` to
/// the reflector's tail v (v_0 = 1), so that (I - tau v v^T) [alpha; x] = [beta; 0].
#[inline(always)]
fn householder(alpha: f64, x: &mut [f64]) -> (f64, f64) {
    let Some(mut beta) = signed_norm(alpha, x) else {
        return (alpha, 0.0);
    };
    let mut alpha = alpha;
    // Rescales a tiny column so that 1 / (alpha - beta) cannot overflow (as `dlarfg`).
    let rsafmn = ULP / SAFMIN;
    let mut knt = 0;
    if beta.abs() < SAFMIN / ULP {
        loop {
            knt += 1;
            x.iter_mut().for_each(|v| *v *= rsafmn);
            beta *= rsafmn;
            alpha *= rsafmn;
            if beta.abs() >= SAFMIN / ULP || knt >= 20 {
                break;
            }
        }
        beta = signed_norm(alpha, x).unwrap_or(alpha);
    }
    let tau = (beta - alpha) / beta;
    let s = 1.0 / (alpha - beta);
    x.iter_mut().for_each(|v| *v *= s);
    for _ in 0..knt {
        beta *= SAFMIN / ULP;
    }
    (beta, tau)
}

/// Reduces `a` to upper Hessenberg form in place and returns the orthogonal Q with
/// a_in = Q H Q^T (unblocked Householder, as `dgehd2` then `dorghr`).
#[inline(always)]
fn hessenberg(h: &mut Square) -> Vec<f64> {
    let m = h.m;
    let nref = m.saturating_sub(2);
    let mut taus = vec![0.0; nref];
    // w = A v for the reflector about to be applied; `next` collects it for the one after.
    let mut w = vec![0.0; m];
    let mut next = vec![0.0; m];
    if nref > 0 {
        taus[0] = reflector(h, 0);
        let (left, right) = h.a.split_at_mut(m);
        accumulate(&mut w, right, &left[2..m]);
    }
    // Pipelined: the pass that applies reflector k to column j (right: column -= tau v_j w;
    // left: rows k+1.. of the same column, which reads only that column) finishes column
    // k+1 first, builds reflector k+1 from it, and then adds each later column, once
    // updated, into w for reflector k+1. One pass over the trailing matrix per reflector
    // instead of two (it is larger than L2 at n = 40).
    for k in 0..nref {
        let tau = taus[k];
        let (done, rest) = h.a.split_at_mut((k + 1) * m);
        let v = &done[k * m + k + 2..];
        let mut cols = rest.chunks_exact_mut(m);
        let Some(first) = cols.next() else { break };
        apply_column(first, &w, v, tau, 1.0, k);
        let more = k + 1 < nref;
        if !more {
            for (c, &vj) in cols.zip(v) {
                apply_column(c, &w, v, tau, vj, k);
            }
            break;
        }
        // Reflector k+1 from column k+1 (rows k+2..), now final.
        let (head, tail) = first[k + 2..].split_at_mut(1);
        let (beta, tau1) = householder(head[0], tail);
        head[0] = beta;
        taus[k + 1] = tau1;
        let v1: &[f64] = tail;
        next.iter_mut().for_each(|x| *x = 0.0);
        for (jj, (c, &vj)) in cols.zip(v).enumerate() {
            apply_column(c, &w, v, tau, vj, k);
            let uj = if jj == 0 { 1.0 } else { v1[jj - 1] };
            next.iter_mut()
                .zip(c.iter())
                .for_each(|(x, &a)| *x += uj * a);
        }
        std::mem::swap(&mut w, &mut next);
    }
    // Q = H_0 H_1 ... H_{m-3}, accumulated backwards so each reflector meets only the
    // trailing block it acts on.
    let mut q = vec![0.0; m * m];
    for i in 0..m {
        q[i * m + i] = 1.0;
    }
    for k in (0..m.saturating_sub(2)).rev() {
        let tau = taus[k];
        if tau == 0.0 {
            continue;
        }
        let v = &h.a[k * m + k + 2..(k + 1) * m];
        for c in q[(k + 1) * m..].chunks_exact_mut(m) {
            let (head, tail) = c[k + 1..].split_at_mut(1);
            let s = head[0] + dot(tail, v);
            let g = tau * s;
            head[0] -= g;
            tail.iter_mut().zip(v).for_each(|(a, &b)| *a -= g * b);
        }
    }
    // The reflectors' storage below the subdiagonal becomes the exact zeros of H.
    for k in 0..m.saturating_sub(2) {
        h.a[k * m + k + 2..(k + 1) * m]
            .iter_mut()
            .for_each(|x| *x = 0.0);
    }
    q
}

/// Builds reflector k from column k (rows k+1..m) in place: h(k+1, k) = beta, the tail
/// v below it; returns tau.
fn reflector(h: &mut Square, k: usize) -> f64 {
    let m = h.m;
    let (head, tail) = h.a[k * m + k + 1..(k + 1) * m].split_at_mut(1);
    let (beta, tau) = householder(head[0], tail);
    head[0] = beta;
    tau
}

/// w = A[:, j..] [1; v] over the columns `cols` (contiguous, column-major).
#[inline(always)]
fn accumulate(w: &mut [f64], cols: &[f64], v: &[f64]) {
    let m = w.len();
    let mut it = cols.chunks_exact(m);
    if let Some(c0) = it.next() {
        w.copy_from_slice(c0);
    }
    for (c, &vj) in it.zip(v) {
        w.iter_mut().zip(c).for_each(|(x, &a)| *x += vj * a);
    }
}

/// Reflector k (I - tau [1; v] [1; v]^T on rows k+1..) applied to column c from the right
/// (c -= tau v_j w, v_j this column's entry of [1; v]) and then from the left.
#[inline(always)]
fn apply_column(c: &mut [f64], w: &[f64], v: &[f64], tau: f64, vj: f64, k: usize) {
    if tau == 0.0 {
        return;
    }
    let f = tau * vj;
    c.iter_mut().zip(w).for_each(|(a, &wi)| *a -= f * wi);
    let (head, tail) = c[k + 1..].split_at_mut(1);
    let g = tau * (head[0] + dot(tail, v));
    head[0] -= g;
    tail.iter_mut().zip(v).for_each(|(a, &b)| *a -= g * b);
}

/// Standard form of the 2 x 2 block [[a, b], [c, d]] (`dlanv2`): returns the new block and
/// the rotation (cs, sn) with [[a', b'], [c', d']] = [[cs, sn], [-sn, cs]] [[a, b], [c, d]]
/// [[cs, -sn], [sn, cs]]. Real eigenvalues give c' = 0; a complex pair gives a' = d' and
/// b' c' < 0.
fn standardise(a: f64, b: f64, c: f64, d: f64) -> ([f64; 4], f64, f64) {
    const MULTPL: f64 = 4.0;
    // base^(trunc(log_base(safmin / eps) / 2)), as `dlanv2`.
    let safmn2 = 2f64.powi(-484);
    let safmx2 = 1.0 / safmn2;
    let (mut a, mut b, mut c, mut d) = (a, b, c, d);
    let (mut cs, mut sn);
    if c == 0.0 {
        cs = 1.0;
        sn = 0.0;
    } else if b == 0.0 {
        // Swap rows and columns.
        cs = 0.0;
        sn = 1.0;
        std::mem::swap(&mut a, &mut d);
        b = -c;
        c = 0.0;
    } else if a - d == 0.0 && b.signum() != c.signum() {
        cs = 1.0;
        sn = 0.0;
    } else {
        let temp = a - d;
        let mut p = 0.5 * temp;
        let bcmax = b.abs().max(c.abs());
        let bcmis = b.abs().min(c.abs()) * b.signum() * c.signum();
        let scale = p.abs().max(bcmax);
        let mut z = (p / scale) * p + (bcmax / scale) * bcmis;
        if z >= MULTPL * ULP {
            // Real eigenvalues.
            z = p + (scale.sqrt() * z.sqrt()).copysign(p);
            a = d + z;
            d -= (bcmax / z) * bcmis;
            let tau = c.hypot(z);
            cs = z / tau;
            sn = c / tau;
            b -= c;
            c = 0.0;
        } else {
            // Complex, or (almost) equal real eigenvalues: make the diagonal equal.
            let mut sigma = b + c;
            let mut temp = temp;
            for _ in 0..20 {
                let scale = temp.abs().max(sigma.abs());
                if scale >= safmx2 {
                    sigma *= safmn2;
                    temp *= safmn2;
                } else if scale <= safmn2 {
                    sigma *= safmx2;
                    temp *= safmx2;
                } else {
                    break;
                }
            }
            p = 0.5 * temp;
            let tau = sigma.hypot(temp);
            cs = (0.5 * (1.0 + sigma.abs() / tau)).sqrt();
            sn = -(p / (tau * cs)) * sigma.signum();
            let (aa, bb) = (a * cs + b * sn, -a * sn + b * cs);
            let (cc, dd) = (c * cs + d * sn, -c * sn + d * cs);
            a = aa * cs + cc * sn;
            b = bb * cs + dd * sn;
            c = -aa * sn + cc * cs;
            d = -bb * sn + dd * cs;
            let mid = 0.5 * (a + d);
            a = mid;
            d = mid;
            if c != 0.0 {
                if b != 0.0 {
                    if b.signum() == c.signum() {
                        // Real eigenvalues: reduce to upper triangular form.
                        let sab = b.abs().sqrt();
                        let sac = c.abs().sqrt();
                        let p = (sab * sac).copysign(c);
                        let tau = 1.0 / (b + c).abs().sqrt();
                        a = mid + p;
                        d = mid - p;
                        b -= c;
                        c = 0.0;
                        let cs1 = sab * tau;
                        let sn1 = sac * tau;
                        let t = cs * cs1 - sn * sn1;
                        sn = cs * sn1 + sn * cs1;
                        cs = t;
                    }
                } else {
                    b = -c;
                    c = 0.0;
                    let t = cs;
                    cs = -sn;
                    sn = t;
                }
            }
        }
    }
    ([a, b, c, d], cs, sn)
}

/// x <- cs x + sn y, y <- cs y - sn x (`drot`).
#[inline(always)]
fn rotate(x: &mut f64, y: &mut f64, cs: f64, sn: f64) {
    let (a, b) = (*x, *y);
    *x = cs * a + sn * b;
    *y = cs * b - sn * a;
}

/// Applies the reflector I - t1 [1; v2; v3] [1; v2; v3]^T across three parallel lines
/// (rows from the left, or columns from the right): one contiguous, vectorised loop.
#[inline(always)]
fn reflect3([x0, x1, x2]: [&mut [f64]; 3], v2: f64, v3: f64, [t1, t2, t3]: [f64; 3]) {
    for ((a, b), c) in x0.iter_mut().zip(x1.iter_mut()).zip(x2.iter_mut()) {
        let sum = *a + v2 * *b + v3 * *c;
        *a -= sum * t1;
        *b -= sum * t2;
        *c -= sum * t3;
    }
}

#[inline(always)]
fn reflect2([x0, x1]: [&mut [f64]; 2], v2: f64, [t1, t2]: [f64; 2]) {
    for (a, b) in x0.iter_mut().zip(x1.iter_mut()) {
        let sum = *a + v2 * *b;
        *a -= sum * t1;
        *b -= sum * t2;
    }
}

/// One bulge-chase reflector I - t1 u u^T, u = [1, v2, v3] (or [1, v2] at the end of a
/// sweep), on rows / columns k.., with t = t1 u.
struct Reflector {
    k: usize,
    three: bool,
    v2: f64,
    v3: f64,
    t: [f64; 3],
}

impl Reflector {
    /// From the right on rows r0..r1 of h (columns k..k+3 or k+2).
    #[inline(always)]
    fn right(&self, h: &mut Rows, r0: usize, r1: usize) {
        let (k, v2, v3, t) = (self.k, self.v2, self.v3, self.t);
        for r in r0..r1 {
            if self.three {
                let x = h.run::<3>(r, k);
                let sum = x[0] + v2 * x[1] + v3 * x[2];
                x[0] -= sum * t[0];
                x[1] -= sum * t[1];
                x[2] -= sum * t[2];
            } else {
                let x = h.run::<2>(r, k);
                let sum = x[0] + v2 * x[1];
                x[0] -= sum * t[0];
                x[1] -= sum * t[1];
            }
        }
    }

    /// The rest of its application: from the right on rows 0..=k of h, which no later
    /// reflector of the sweep reads before updating them itself (and in the same order as
    /// `dlahqr`), and on z.
    #[inline(always)]
    fn bulk(&self, h: &mut Rows, z: &mut Square) {
        self.right(h, 0, self.k + 1);
        let m = z.m;
        if self.three {
            reflect3(lines3(z.a, m, self.k, 0, m), self.v2, self.v3, self.t);
        } else {
            reflect2(
                lines2(z.a, m, self.k, 0, m),
                self.v2,
                [self.t[0], self.t[1]],
            );
        }
    }
}

/// Is the subdiagonal entry h(k, k-1) negligible (Ahues-Kressner, as `dlahqr`)?
fn negligible(h: &Rows, k: usize, lo: usize, hi: usize, smlnum: f64) -> bool {
    let hkk1 = h.at(k, k - 1).abs();
    if hkk1 <= smlnum {
        return true;
    }
    let mut tst = h.at(k - 1, k - 1).abs() + h.at(k, k).abs();
    if tst == 0.0 {
        if k >= lo + 2 {
            tst += h.at(k - 1, k - 2).abs();
        }
        if k < hi {
            tst += h.at(k + 1, k).abs();
        }
    }
    if hkk1 > ULP * tst {
        return false;
    }
    let hk1k = h.at(k - 1, k).abs();
    let ab = hkk1.max(hk1k);
    let ba = hkk1.min(hk1k);
    let diff = (h.at(k - 1, k - 1) - h.at(k, k)).abs();
    let aa = h.at(k, k).abs().max(diff);
    let bb = h.at(k, k).abs().min(diff);
    let s = aa + ab;
    ba * (ab / s) <= smlnum.max(ULP * (bb * (aa / s)))
}

/// The Francis double-shift QR iteration on the Hessenberg `h`, accumulating into `z`
/// (`dlahqr` with wantt and wantz over the whole matrix). `false` if an eigenvalue took
/// more than LAPACK's 30 max(10, m) iterations.
///
/// One function, as `dlahqr` is: the deflation search, the shifts, the bulge's start and
/// its chase share the active window (`lo..=i`) and the exceptional-shift counter, and
/// following LAPACK's routine step by step is how this one is checked. It is the Schur
/// form's hot loop, inlined into both builds of [`real_schur`] (portable and AVX2).
#[inline(always)]
fn francis(h: &mut Rows, z: &mut Square) -> bool {
    let m = h.m;
    if m == 0 {
        return true;
    }
    let smlnum = SAFMIN * (m as f64 / ULP);
    let itmax = 30 * m.max(10);
    let mut kdefl = 0;
    // Active block rows lo..=i; everything below i has converged.
    let mut i = m - 1;
    loop {
        let mut lo = 0;
        let mut converged = false;
        for _ in 0..=itmax {
            // A single small subdiagonal entry splits the active block.
            let mut k = i;
            while k > lo && !negligible(h, k, 0, m - 1, smlnum) {
                k -= 1;
            }
            lo = k;
            if lo > 0 {
                h.set(lo, lo - 1, 0.0);
            }
            if lo + 1 >= i {
                converged = true;
                break;
            }
            kdefl += 1;
            let (h11, h12, h21, h22) = if kdefl % (2 * EXCEPTIONAL_EVERY) == 0 {
                let s = h.at(i, i - 1).abs() + h.at(i - 1, i - 2).abs();
                let h11 = 0.75 * s + h.at(i, i);
                (h11, -0.4375 * s, s, h11)
            } else if kdefl % EXCEPTIONAL_EVERY == 0 {
                let s = h.at(lo + 1, lo).abs() + h.at(lo + 2, lo + 1).abs();
                let h11 = 0.75 * s + h.at(lo, lo);
                (h11, -0.4375 * s, s, h11)
            } else {
                (
                    h.at(i - 1, i - 1),
                    h.at(i - 1, i),
                    h.at(i, i - 1),
                    h.at(i, i),
                )
            };
            // The two shifts (a conjugate pair, or one real shift used twice).
            let s = h11.abs() + h12.abs() + h21.abs() + h22.abs();
            let (rt1r, rt1i, rt2r, rt2i) = if s == 0.0 {
                (0.0, 0.0, 0.0, 0.0)
            } else {
                let (h11, h12, h21, h22) = (h11 / s, h12 / s, h21 / s, h22 / s);
                let tr = 0.5 * (h11 + h22);
                let det = (h11 - tr) * (h22 - tr) - h12 * h21;
                let rtdisc = det.abs().sqrt();
                if det >= 0.0 {
                    (tr * s, rtdisc * s, tr * s, -rtdisc * s)
                } else {
                    let (a, b) = (tr + rtdisc, tr - rtdisc);
                    let r = (if (a - h22).abs() <= (b - h22).abs() {
                        a
                    } else {
                        b
                    }) * s;
                    (r, 0.0, r, 0.0)
                }
            };
            // Two consecutive small subdiagonal entries: start the bulge at row mm.
            let mut mm = i - 2;
            let mut v;
            loop {
                let h21s = h.at(mm + 1, mm);
                let s = (h.at(mm, mm) - rt2r).abs() + rt2i.abs() + h21s.abs();
                let h21s = h21s / s;
                v = [
                    h21s * h.at(mm, mm + 1) + (h.at(mm, mm) - rt1r) * ((h.at(mm, mm) - rt2r) / s)
                        - rt1i * (rt2i / s),
                    h21s * (h.at(mm, mm) + h.at(mm + 1, mm + 1) - rt1r - rt2r),
                    h21s * h.at(mm + 2, mm + 1),
                ];
                let s = v[0].abs() + v[1].abs() + v[2].abs();
                v = [v[0] / s, v[1] / s, v[2] / s];
                if mm == lo {
                    break;
                }
                let h00 = h.at(mm, mm - 1).abs() * (v[1].abs() + v[2].abs());
                let h01 = ULP
                    * v[0].abs()
                    * (h.at(mm - 1, mm - 1).abs()
                        + h.at(mm, mm).abs()
                        + h.at(mm + 1, mm + 1).abs());
                if h00 <= h01 {
                    break;
                }
                mm -= 1;
            }
            // The double-shift step: create the bulge at mm and chase it down to i.
            let mut pending: Option<Reflector> = None;
            for k in mm..i {
                let nr = 3.min(i - k + 1);
                if k > mm {
                    v[0] = h.at(k, k - 1);
                    v[1] = h.at(k + 1, k - 1);
                    v[2] = if nr == 3 { h.at(k + 2, k - 1) } else { 0.0 };
                }
                let (beta, t1) = householder(v[0], &mut v[1..nr]);
                v[0] = beta;
                if k > mm {
                    h.set(k, k - 1, beta);
                    h.set(k + 1, k - 1, 0.0);
                    if k + 1 < i {
                        h.set(k + 2, k - 1, 0.0);
                    }
                } else if mm > lo {
                    // Not h(k, k-1) = -h(k, k-1): safe when v2, v3 underflow (`dlahqr`).
                    let x = h.at(k, k - 1);
                    h.set(k, k - 1, x * (1.0 - t1));
                }
                let g = Reflector {
                    k,
                    three: nr == 3,
                    v2: v[1],
                    v3: if nr == 3 { v[2] } else { 0.0 },
                    t: [t1, t1 * v[1], if nr == 3 { t1 * v[2] } else { 0.0 }],
                };
                // The previous step's updates that nothing before the next reflector
                // reads, done here so that they overlap this step's square root and
                // divisions (the chase is otherwise one dependent chain).
                if let Some(p) = pending.take() {
                    p.bulk(h, z);
                }
                // From the left: rows k..k+nr of columns k..m (contiguous rows).
                if g.three {
                    reflect3(h.rows3(k, k, m), g.v2, g.v3, g.t);
                } else {
                    reflect2(h.rows2(k, k, m), g.v2, [g.t[0], g.t[1]]);
                }
                // From the right, the rows the next reflector reads: k+1..=min(k+3, i).
                g.right(h, k + 1, (k + 3).min(i) + 1);
                pending = Some(g);
            }
            if let Some(p) = pending.take() {
                p.bulk(h, z);
            }
        }
        if !converged {
            return false;
        }
        if lo + 1 == i {
            // A 2 x 2 block split off: its standard form, and the rotation applied to the
            // rest of h (rows i-1, i to the right; columns i-1, i above) and to z.
            let ([a, b, c, d], cs, sn) = standardise(
                h.at(i - 1, i - 1),
                h.at(i - 1, i),
                h.at(i, i - 1),
                h.at(i, i),
            );
            h.set(i - 1, i - 1, a);
            h.set(i - 1, i, b);
            h.set(i, i - 1, c);
            h.set(i, i, d);
            {
                let [x, y] = h.rows2(i - 1, i + 1, m);
                x.iter_mut()
                    .zip(y.iter_mut())
                    .for_each(|(x, y)| rotate(x, y, cs, sn));
            }
            for r in 0..i - 1 {
                let x = h.run::<2>(r, i - 1);
                let (a, b) = x.split_at_mut(1);
                rotate(&mut a[0], &mut b[0], cs, sn);
            }
            let [c0, c1] = lines2(z.a, m, i - 1, 0, m);
            c0.iter_mut()
                .zip(c1.iter_mut())
                .for_each(|(x, y)| rotate(x, y, cs, sn));
        }
        kdefl = 0;
        if lo == 0 {
            return true;
        }
        i = lo - 1;
        if i == 0 {
            return true;
        }
    }
}

/// Real Schur form of `a`: (Q, T) with a = Q T Q^T, or `None` if the QR iteration did not
/// converge. On x86-64 CPUs with AVX2 the same code runs compiled for 4-wide vectors (the
/// vector loops are element-wise and FMA is not enabled, so the result is bit-identical to
/// the baseline build's; a test checks it). FMA stays off: its longer latency would sit on
/// the chase's critical path.
pub fn real_schur(a: &DMatrix<f64>) -> Option<(DMatrix<f64>, DMatrix<f64>)> {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") {
        // SAFETY: the CPU supports AVX2, checked just above.
        return unsafe { real_schur_avx2(a) };
    }
    real_schur_portable(a)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn real_schur_avx2(a: &DMatrix<f64>) -> Option<(DMatrix<f64>, DMatrix<f64>)> {
    real_schur_portable(a)
}

#[inline(always)]
fn real_schur_portable(a: &DMatrix<f64>) -> Option<(DMatrix<f64>, DMatrix<f64>)> {
    let m = a.nrows();
    assert_eq!(m, a.ncols(), "real_schur needs a square matrix");
    let mut t = a.as_slice().to_vec();
    let mut q = hessenberg(&mut Square { a: &mut t, m });
    // Row-major for the QR iteration: the transpose of the column-major buffer.
    let mut rows = vec![0.0; m * m];
    for (j, col) in t.chunks_exact(m).enumerate() {
        for (i, &x) in col.iter().enumerate() {
            rows[i * m + j] = x;
        }
    }
    if !francis(&mut Rows { a: &mut rows, m }, &mut Square { a: &mut q, m }) {
        return None;
    }
    Some((
        DMatrix::from_vec(m, m, q),
        DMatrix::from_row_slice(m, m, &rows),
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A deterministic dense test matrix with entries in [-1, 1].
    fn matrix(m: usize, seed: u64) -> DMatrix<f64> {
        let mut s = seed;
        DMatrix::from_fn(m, m, |_, _| {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((s >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
        })
    }

    fn check(a: &DMatrix<f64>) {
        let m = a.nrows();
        let (q, t) = real_schur(a).expect("converges");
        let scale = a.norm();
        // Orthogonality and the factorisation, to round-off.
        let qtq = q.transpose() * &q - DMatrix::identity(m, m);
        assert!(
            qtq.norm() < 1e-13 * m as f64,
            "Q^T Q - I = {:e}",
            qtq.norm()
        );
        let r = &q * &t * q.transpose() - a;
        assert!(
            r.norm() < 1e-13 * m as f64 * scale,
            "QTQ^T - A = {:e}",
            r.norm()
        );
        // Quasi-triangular with standard 2 x 2 blocks.
        let mut i = 0;
        while i < m {
            for r in i + 2..m {
                assert_eq!(t[(r, i)], 0.0, "T({r}, {i})");
            }
            if i + 1 < m && t[(i + 1, i)] != 0.0 {
                assert_eq!(t[(i, i)], t[(i + 1, i + 1)], "block at {i}: equal diagonal");
                assert!(
                    t[(i, i + 1)] * t[(i + 1, i)] < 0.0,
                    "block at {i}: complex pair"
                );
                if i + 2 < m {
                    assert_eq!(t[(i + 2, i + 1)], 0.0);
                }
                i += 2;
            } else {
                i += 1;
            }
        }
    }

    #[test]
    fn the_avx2_build_is_bit_identical_to_the_baseline_build() {
        let a = matrix(60, 9);
        let (q0, t0) = real_schur_portable(&a).expect("converges");
        let (q1, t1) = real_schur(&a).expect("converges");
        assert_eq!(q0.as_slice(), q1.as_slice());
        assert_eq!(t0.as_slice(), t1.as_slice());
    }

    #[test]
    fn random_matrices_factorise_with_standard_blocks() {
        for (m, seed) in [(1, 1), (2, 2), (3, 3), (5, 4), (17, 5), (50, 6), (120, 7)] {
            check(&matrix(m, seed));
        }
    }

    #[test]
    fn skew_symmetric_and_triangular_and_repeated_cases_converge() {
        // Undamped modal form: zero diagonal, purely imaginary eigenvalues.
        let w = [1.0, 2.0, 2.0, 3.5, 10.0];
        let n = w.len();
        let mut f = DMatrix::zeros(2 * n, 2 * n);
        for i in 0..n {
            f[(i, n + i)] = w[i];
            f[(n + i, i)] = -w[i];
        }
        check(&f);
        // Already upper triangular, and the identity (all eigenvalues repeated).
        let mut u = matrix(9, 8);
        for j in 0..9 {
            for i in j + 1..9 {
                u[(i, j)] = 0.0;
            }
        }
        check(&u);
        check(&DMatrix::identity(7, 7));
        // A Jordan-like block (defective): must still converge to a Schur form.
        let mut jb = DMatrix::identity(6, 6) * 2.0;
        for i in 0..5 {
            jb[(i, i + 1)] = 1.0;
        }
        check(&jb);
    }

    /// The eigenvalues of a quasi-triangular `t` as (re, |im|), one per pair.
    fn block_eigenvalues(t: &DMatrix<f64>) -> (Vec<f64>, Vec<(f64, f64)>) {
        let d = t.nrows();
        let (mut re, mut pairs) = (Vec::new(), Vec::new());
        let mut i = 0;
        while i < d {
            if i + 1 < d && t[(i + 1, i)] != 0.0 {
                let im = (-(t[(i, i + 1)] * t[(i + 1, i)])).sqrt();
                pairs.push((t[(i, i)], im));
                i += 2;
            } else {
                re.push(t[(i, i)]);
                i += 1;
            }
        }
        (re, pairs)
    }

    #[test]
    fn a_rotated_undamped_system_gives_its_exact_frequencies() {
        // [[0, W], [-W, 0]] (the undamped modal form) under a dense orthogonal similarity:
        // still skew-symmetric, so the diagonal the deflation test compares against is
        // round-off, and the eigenvalues are exactly +- i w (one repeated).
        let w = [0.3, 1.0, 2.0, 2.0, 3.5, 10.0];
        let n = w.len();
        let mut f = DMatrix::zeros(2 * n, 2 * n);
        for i in 0..n {
            f[(i, n + i)] = w[i];
            f[(n + i, i)] = -w[i];
        }
        let q = matrix(2 * n, 11).qr().q();
        let s = q.transpose() * f * &q;
        check(&s);
        let (_, t) = real_schur(&s).expect("converges");
        let (re, pairs) = block_eigenvalues(&t);
        assert!(
            re.is_empty(),
            "real eigenvalues {re:?} of a skew-symmetric matrix"
        );
        let mut im: Vec<f64> = pairs.iter().map(|p| p.1).collect();
        im.sort_by(f64::total_cmp);
        for ((got, want), (re, _)) in im.iter().zip(w).zip(&pairs) {
            assert!((got - want).abs() < 1e-12 * 10.0, "{got} vs {want}");
            assert!(re.abs() < 1e-12 * 10.0, "real part {re}");
        }
    }

    #[test]
    fn eigenvalues_match_a_companion_matrix_with_known_roots() {
        // Roots 1, 2, -3 and the pair -0.5 +- 4i: the companion matrix of their polynomial.
        let roots = [1.0, 2.0, -3.0];
        let mut poly = vec![1.0]; // highest power first
        let mul = |p: &Vec<f64>, q: &[f64]| {
            let mut r = vec![0.0; p.len() + q.len() - 1];
            for (i, a) in p.iter().enumerate() {
                for (j, b) in q.iter().enumerate() {
                    r[i + j] += a * b;
                }
            }
            r
        };
        for &r in &roots {
            poly = mul(&poly, &[1.0, -r]);
        }
        poly = mul(&poly, &[1.0, 1.0, 0.25 + 16.0]);
        let d = poly.len() - 1;
        let mut c = DMatrix::zeros(d, d);
        for j in 0..d {
            c[(0, j)] = -poly[j + 1];
        }
        for i in 1..d {
            c[(i, i - 1)] = 1.0;
        }
        let (_, t) = real_schur(&c).expect("converges");
        let (mut re, pairs) = block_eigenvalues(&t);
        re.sort_by(f64::total_cmp);
        assert_eq!(re.len(), 3);
        for (got, want) in re.iter().zip([-3.0, 1.0, 2.0]) {
            assert!((got - want).abs() < 1e-12, "{got} vs {want}");
        }
        assert_eq!(pairs.len(), 1);
        assert!((pairs[0].0 + 0.5).abs() < 1e-12 && (pairs[0].1 - 4.0).abs() < 1e-12);
    }
}
