//! Second-order sections: the [`Sos`] cascade a design returns, and scipy's `zpk2sos` that
//! pairs zeros and poles into it (step 5 of the design).

use num_complex::Complex64;
use num_traits::{Float, Zero};

use crate::butterworth::numpy_complex::div;

/// Most second-order sections a designed filter has: a band-pass or band-stop of order 8.
pub const MAX_SECTIONS: usize = 8;

/// Most poles (or zeros) a design handles: two per section, 2·[`MAX_ORDER`](crate::MAX_ORDER)
/// for band filters.
const MAX_ROOTS: usize = 2 * MAX_SECTIONS;

/// A cascade of second-order sections in scipy's layout: each row is `[b0, b1, b2, a0, a1, a2]`
/// with `a0 = 1`, for `H(z) = Π (b0 + b1 z⁻¹ + b2 z⁻²)/(a0 + a1 z⁻¹ + a2 z⁻²)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sos {
    rows: [[f64; 6]; MAX_SECTIONS],
    len: usize,
}

impl Sos {
    /// The sections, first to last (the order in which a sample passes them).
    pub fn sections(&self) -> &[[f64; 6]] {
        &self.rows[..self.len]
    }
}

/// Up to [`MAX_ROOTS`] + 1 complex roots in a fixed array (the +1 is zpk2sos's padding root).
#[derive(Clone, Copy)]
pub(super) struct RootList {
    values: [Complex64; MAX_ROOTS + 1],
    len: usize,
}

impl RootList {
    pub(super) fn new() -> Self {
        Self {
            values: [Complex64::zero(); MAX_ROOTS + 1],
            len: 0,
        }
    }

    pub(super) fn push(&mut self, value: Complex64) {
        self.values[self.len] = value;
        self.len += 1;
    }

    pub(super) fn push_repeated(&mut self, value: Complex64, count: usize) {
        for _ in 0..count {
            self.push(value);
        }
    }

    pub(super) fn map(&mut self, f: impl Fn(Complex64) -> Complex64) {
        for v in &mut self.values[..self.len] {
            *v = f(*v);
        }
    }

    pub(super) fn as_slice(&self) -> &[Complex64] {
        &self.values[..self.len]
    }

    pub(super) fn len(&self) -> usize {
        self.len
    }
}

/// A root after scipy's `_cplxreal`: a real root, or one of a conjugate pair (imag > 0) that
/// stands for both.
#[derive(Clone, Copy, Debug)]
struct Root {
    value: Complex64,
    is_real: bool,
}

/// Roots in the order scipy's `_cplxreal` returns them (pairs first, then reals), with the
/// deletions `zpk2sos` makes while it pairs.
struct PairingSet {
    roots: [Root; MAX_ROOTS + 1],
    len: usize,
}

impl PairingSet {
    /// scipy's `_cplxreal`: sort by (real part, |imag|); a root with |imag| ≤ 100·eps·|z| is real;
    /// the remaining roots come as conjugate pairs, kept once, averaged with their partner.
    fn from_roots(list: &RootList) -> Self {
        let tol = 100.0 * f64::EPSILON;
        let mut sorted = *list;
        let values = &mut sorted.values[..sorted.len];
        stable_sort_by(values, |a, b| {
            a.re < b.re || (a.re == b.re && Float::abs(a.im) < Float::abs(b.im))
        });
        let mut upper = RootList::new();
        let mut lower = RootList::new();
        let mut reals = RootList::new();
        for &z in values.iter() {
            if Float::abs(z.im) <= tol * z.norm() {
                reals.push(Complex64::new(z.re, 0.0));
            } else if z.im > 0.0 {
                upper.push(z);
            } else {
                lower.push(z);
            }
        }
        // Runs of (nearly) equal real part are re-sorted by |imag|, as `_cplxreal` does.
        let mut start = 0;
        while start < upper.len {
            let mut stop = start + 1;
            while stop < upper.len
                && upper.values[stop].re - upper.values[stop - 1].re
                    <= tol * upper.values[stop - 1].norm()
            {
                stop += 1;
            }
            let by_imag = |a: &Complex64, b: &Complex64| Float::abs(a.im) < Float::abs(b.im);
            stable_sort_by(&mut upper.values[start..stop], by_imag);
            stable_sort_by(&mut lower.values[start..stop], by_imag);
            start = stop;
        }
        let mut set = Self {
            roots: [Root {
                value: Complex64::zero(),
                is_real: true,
            }; MAX_ROOTS + 1],
            len: 0,
        };
        // Butterworth roots always come in exact conjugate pairs, so `upper` and `lower` match.
        for (zp, zn) in upper.as_slice().iter().zip(lower.as_slice()) {
            set.push(Root {
                value: div(zp + zn.conj(), Complex64::new(2.0, 0.0)),
                is_real: false,
            });
        }
        for &r in reals.as_slice() {
            set.push(Root {
                value: r,
                is_real: true,
            });
        }
        set
    }

    fn push(&mut self, root: Root) {
        self.roots[self.len] = root;
        self.len += 1;
    }

    fn as_slice(&self) -> &[Root] {
        &self.roots[..self.len]
    }

    fn real_count(&self) -> usize {
        self.as_slice().iter().filter(|r| r.is_real).count()
    }

    /// Removes and returns the root at `index`, keeping the order of the rest (`np.delete`).
    fn take(&mut self, index: usize) -> Root {
        let root = self.roots[index];
        self.roots.copy_within(index + 1..self.len, index);
        self.len -= 1;
        root
    }

    /// Index of the first root (optionally only real ones) minimising `key` (`np.argmin`).
    fn argmin_by(&self, only_real: bool, key: impl Fn(&Root) -> f64) -> Option<usize> {
        let mut best: Option<(usize, f64)> = None;
        for (i, r) in self.as_slice().iter().enumerate() {
            if only_real && !r.is_real {
                continue;
            }
            let k = key(r);
            if best.is_none_or(|(_, b)| k < b) {
                best = Some((i, k));
            }
        }
        best.map(|(i, _)| i)
    }

    /// `idx_worst` of digital zpk2sos: the root nearest the unit circle.
    fn worst(&self, only_real: bool) -> Option<usize> {
        self.argmin_by(only_real, |r| Float::abs(1.0 - r.value.norm()))
    }

    /// `_nearest_real_complex_idx`: the nearest root to `to` of the kind asked for.
    fn nearest(&self, to: Complex64, kind: Kind) -> Option<usize> {
        let mut best: Option<(usize, f64)> = None;
        for (i, r) in self.as_slice().iter().enumerate() {
            let wanted = match kind {
                Kind::Any => true,
                Kind::Real => r.is_real,
                Kind::Complex => !r.is_real,
            };
            let d = (r.value - to).norm();
            if wanted && best.is_none_or(|(_, b)| d < b) {
                best = Some((i, d));
            }
        }
        best.map(|(i, _)| i)
    }
}

#[derive(Clone, Copy)]
enum Kind {
    Any,
    Real,
    Complex,
}

/// Insertion sort: stable like numpy's `lexsort`, allocation-free, and short lists only.
fn stable_sort_by(values: &mut [Complex64], less: impl Fn(&Complex64, &Complex64) -> bool) {
    for i in 1..values.len() {
        let mut j = i;
        while j > 0 && less(&values[j], &values[j - 1]) {
            values.swap(j, j - 1);
            j -= 1;
        }
    }
}

/// scipy's digital `zpk2sos(z, p, k)` with pairing `'nearest'` (equal numbers of poles and
/// zeros, which the bilinear transform guarantees).
pub(super) fn zpk_to_sos(mut zeros: RootList, mut poles: RootList, gain: f64) -> Sos {
    let n_sections = poles.len.div_ceil(2);
    if poles.len % 2 == 1 {
        poles.push(Complex64::zero());
        zeros.push(Complex64::zero());
    }
    let mut z = PairingSet::from_roots(&zeros);
    let mut p = PairingSet::from_roots(&poles);
    let mut sos = Sos {
        rows: [[0.0; 6]; MAX_SECTIONS],
        len: n_sections,
    };
    let origin = Root {
        value: Complex64::zero(),
        is_real: true,
    };
    // Fill from the last section backwards, so the poles nearest the unit circle come last.
    for si in (0..n_sections).rev() {
        let Some(i1) = p.worst(false) else { break };
        let p1 = p.take(i1);
        let row = if p1.is_real && p.real_count() == 0 {
            // The last real pole: pair it with the origin pole and the nearest real zero.
            let z1 = take_nearest(&mut z, p1.value, Kind::Real);
            section(Pair::Reals(z1, origin), Pair::Reals(p1, origin))
        } else if p.len + 1 == z.len && !p1.is_real && p.real_count() == 1 && z.real_count() == 1 {
            // One real pole and one real zero left: this complex pole must take a complex zero.
            let z1 = take_nearest(&mut z, p1.value, Kind::Complex);
            section(Pair::Conjugates(z1), Pair::Conjugates(p1))
        } else {
            let poles_pair = if p1.is_real {
                match p.worst(true) {
                    Some(i2) => Pair::Reals(p1, p.take(i2)),
                    None => Pair::Single(p1),
                }
            } else {
                Pair::Conjugates(p1)
            };
            let zeros_pair = match z.nearest(p1.value, Kind::Any) {
                None => Pair::Empty,
                Some(iz) => {
                    let z1 = z.take(iz);
                    if !z1.is_real {
                        Pair::Conjugates(z1)
                    } else {
                        match z.nearest(p1.value, Kind::Real) {
                            Some(iz2) => Pair::Reals(z1, z.take(iz2)),
                            None => Pair::Single(z1),
                        }
                    }
                }
            };
            section(zeros_pair, poles_pair)
        };
        sos.rows[si] = row;
    }
    for b in &mut sos.rows[0][..3] {
        *b *= gain;
    }
    sos
}

fn take_nearest(set: &mut PairingSet, to: Complex64, kind: Kind) -> Root {
    match set.nearest(to, kind) {
        Some(i) => set.take(i),
        // Cannot happen for a Butterworth design (each case is reached only when such a
        // root exists); a root at the origin leaves the section's response unchanged.
        None => Root {
            value: Complex64::zero(),
            is_real: true,
        },
    }
}

/// The roots of one numerator or denominator polynomial of a section.
enum Pair {
    Empty,
    Single(Root),
    Reals(Root, Root),
    Conjugates(Root),
}

impl Pair {
    /// Polynomial coefficients right-aligned in three slots, as `_single_zpksos` places them.
    fn coefficients(&self) -> [f64; 3] {
        match *self {
            Pair::Empty => [0.0, 0.0, 1.0],
            Pair::Single(r) => [0.0, 1.0, -r.value.re],
            Pair::Reals(r1, r2) => {
                let (a, b) = (r1.value.re, r2.value.re);
                [1.0, -(a + b), a * b]
            }
            Pair::Conjugates(r) => {
                let v = r.value;
                [1.0, -(v + v.conj()).re, (v * v.conj()).re]
            }
        }
    }
}

fn section(zeros: Pair, poles: Pair) -> [f64; 6] {
    let b = zeros.coefficients();
    let a = poles.coefficients();
    [b[0], b[1], b[2], a[0], a[1], a[2]]
}
