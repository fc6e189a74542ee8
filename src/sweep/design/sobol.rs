//! The Owen-scrambled Sobol sequence (Joe & Kuo direction numbers).

use super::random::{mix64, GOLDEN};

// ---------------------------------------------------------------------------
// Sobol sequence.
//
// The table below is from Joe & Kuo, new-joe-kuo-6.21201 (dimensions 2..=32),
// https://web.maths.unsw.edu.au/~fkuo/sobol/, under this licence:
//
// Copyright (c) 2008, Frances Y. Kuo and Stephen Joe
// All rights reserved.
//
// Redistribution and use in source and binary forms, with or without
// modification, are permitted provided that the following conditions are
// met:
//
//   * Redistributions of source code must retain the above copyright
//     notice, this list of conditions and the following disclaimer.
//
//   * Redistributions in binary form must reproduce the above copyright
//     notice, this list of conditions and the following disclaimer in the
//     documentation and/or other materials provided with the
//     distribution.
//
//   * Neither the names of the copyright holders nor the names of the
//     University of New South Wales and the University of Waikato
//     and its contributors may be used to endorse or promote products
//     derived from this software without specific prior written
//     permission.
//
// THIS SOFTWARE IS PROVIDED BY THE COPYRIGHT HOLDERS ``AS IS'' AND ANY
// EXPRESS OR IMPLIED WARRANTIES, INCLUDING, BUT NOT LIMITED TO, THE
// IMPLIED WARRANTIES OF MERCHANTABILITY AND FITNESS FOR A PARTICULAR
// PURPOSE ARE DISCLAIMED. IN NO EVENT SHALL THE COPYRIGHT HOLDERS BE
// LIABLE FOR ANY DIRECT, INDIRECT, INCIDENTAL, SPECIAL, EXEMPLARY, OR
// CONSEQUENTIAL DAMAGES (INCLUDING, BUT NOT LIMITED TO, PROCUREMENT OF
// SUBSTITUTE GOODS OR SERVICES; LOSS OF USE, DATA, OR PROFITS; OR
// BUSINESS INTERRUPTION) HOWEVER CAUSED AND ON ANY THEORY OF LIABILITY,
// WHETHER IN CONTRACT, STRICT LIABILITY, OR TORT (INCLUDING NEGLIGENCE
// OR OTHERWISE) ARISING IN ANY WAY OUT OF THE USE OF THIS SOFTWARE, EVEN
// IF ADVISED OF THE POSSIBILITY OF SUCH DAMAGE.

/// `(s, a, m_1..m_s)` per dimension: degree, polynomial coefficients, initial
/// direction integers.
pub(super) const JOE_KUO: [(u32, u32, &[u32]); 31] = [
    (1, 0, &[1]),                        // d = 2
    (2, 1, &[1, 3]),                     // d = 3
    (3, 1, &[1, 3, 1]),                  // d = 4
    (3, 2, &[1, 1, 1]),                  // d = 5
    (4, 1, &[1, 1, 3, 3]),               // d = 6
    (4, 4, &[1, 3, 5, 13]),              // d = 7
    (5, 2, &[1, 1, 5, 5, 17]),           // d = 8
    (5, 4, &[1, 1, 5, 5, 5]),            // d = 9
    (5, 7, &[1, 1, 7, 11, 19]),          // d = 10
    (5, 11, &[1, 1, 5, 1, 1]),           // d = 11
    (5, 13, &[1, 1, 1, 3, 11]),          // d = 12
    (5, 14, &[1, 3, 5, 5, 31]),          // d = 13
    (6, 1, &[1, 3, 3, 9, 7, 49]),        // d = 14
    (6, 13, &[1, 1, 1, 15, 21, 21]),     // d = 15
    (6, 16, &[1, 3, 1, 13, 27, 49]),     // d = 16
    (6, 19, &[1, 1, 1, 15, 7, 5]),       // d = 17
    (6, 22, &[1, 3, 1, 15, 13, 25]),     // d = 18
    (6, 25, &[1, 1, 5, 5, 19, 61]),      // d = 19
    (7, 1, &[1, 3, 7, 11, 23, 15, 103]), // d = 20
    (7, 4, &[1, 3, 7, 13, 13, 15, 69]),  // d = 21
    (7, 7, &[1, 1, 3, 13, 7, 35, 63]),   // d = 22
    (7, 8, &[1, 3, 5, 9, 1, 25, 53]),    // d = 23
    (7, 14, &[1, 3, 1, 13, 9, 35, 107]), // d = 24
    (7, 19, &[1, 3, 1, 5, 27, 61, 31]),  // d = 25
    (7, 21, &[1, 1, 5, 11, 19, 41, 61]), // d = 26
    (7, 28, &[1, 3, 5, 3, 3, 13, 69]),   // d = 27
    (7, 31, &[1, 1, 7, 13, 1, 19, 1]),   // d = 28
    (7, 32, &[1, 3, 7, 5, 13, 19, 59]),  // d = 29
    (7, 37, &[1, 1, 3, 9, 25, 29, 41]),  // d = 30
    (7, 41, &[1, 3, 5, 13, 23, 1, 55]),  // d = 31
    (7, 42, &[1, 3, 7, 3, 13, 59, 17]),  // d = 32
];

/// 32-bit direction numbers `v_1..v_32` (MSB-aligned) of 0-based dimension
/// `dim`; `None` past the table.
pub(super) fn direction_numbers(dim: usize) -> Option<[u32; 32]> {
    let mut v = [0u32; 32];
    if dim == 0 {
        // The first dimension is van der Corput: all m_k = 1.
        for (k, vk) in v.iter_mut().enumerate() {
            *vk = 1 << (31 - k);
        }
        return Some(v);
    }
    let &(s, a, m) = JOE_KUO.get(dim - 1)?;
    let s = s as usize;
    for (k, (vk, &mk)) in v.iter_mut().zip(m).enumerate() {
        *vk = mk << (31 - k);
    }
    // Joe & Kuo's recurrence from the primitive polynomial of degree s.
    for k in s..32 {
        let mut x = v[k - s] ^ (v[k - s] >> s);
        for j in 1..s {
            if (a >> (s - 1 - j)) & 1 == 1 {
                x ^= v[k - j];
            }
        }
        v[k] = x;
    }
    Some(v)
}

/// Unscrambled Sobol point `index` in one dimension, as a 32-bit fraction.
/// Gray-code order (Antonov & Saleev), so it matches Joe & Kuo and SciPy.
pub(super) fn sobol_u32(dirs: &[u32; 32], index: u32) -> u32 {
    let gray = index ^ (index >> 1);
    dirs.iter()
        .enumerate()
        .filter(|&(k, _)| (gray >> k) & 1 == 1)
        .fold(0, |x, (_, &v)| x ^ v)
}

/// Nested uniform (Owen) scramble of a 32-bit Sobol fraction, widened to 64
/// bits: digit `j` is flipped by a hash of `key`, `j` and the `j` digits above
/// it, which is exactly Owen's random tree of digit permutations in base 2 and
/// so keeps every (t, m, s)-net property of the unscrambled points.
pub(super) fn owen_scramble(x: u32, key: u64) -> u64 {
    let flip = |depth: u64, prefix: u64| mix64(key ^ mix64(((depth << 32) | prefix) ^ GOLDEN));
    let mut flips = 0u64;
    for depth in 0..32u32 {
        let prefix = x.checked_shr(32 - depth).unwrap_or(0);
        flips |= (flip(u64::from(depth), u64::from(prefix)) >> 63) << (63 - depth);
    }
    // Below digit 32 each point is alone in its interval (< 2^32 points), so
    // the deeper nested flips reduce to random bits hashed from all 32 digits.
    let fill = flip(32, u64::from(x)) >> 32;
    ((u64::from(x) << 32) ^ flips) | fill
}

/// The direction numbers and scramble keys of a `dims`-dimensional Owen-scrambled Sobol
/// sequence with `seed` (the tables of a `sobol` design over `dims` axes); `None` past
/// the direction table.
pub(super) fn scrambled_tables(dims: usize, seed: u64) -> Option<(Vec<[u32; 32]>, Vec<u64>)> {
    let dirs = (0..dims)
        .map(direction_numbers)
        .collect::<Option<Vec<_>>>()?;
    let keys = (0..dims as u64)
        .map(|d| super::random::hash(&[super::random::DOMAIN_SOBOL, seed, d]))
        .collect();
    Some((dirs, keys))
}

/// Point `index` of the scrambled sequence of `dirs` / `keys` in unit coordinates.
pub(super) fn scrambled_point(dirs: &[[u32; 32]], keys: &[u64], index: u32, out: &mut [f64]) {
    for ((slot, dir), &key) in out.iter_mut().zip(dirs).zip(keys) {
        *slot = super::random::unit_f64(owen_scramble(sobol_u32(dir, index), key));
    }
}
