//! Complex division and square root rounded as numpy rounds them, so that the design meets
//! scipy's roots bit for bit and breaks exact ties between them the same way.

use num_complex::Complex64;
use num_traits::Float;

/// Complex division as numpy does it (Smith's algorithm), so that exact ties between poles break
/// the same way as in scipy.
pub(super) fn div(n: Complex64, d: Complex64) -> Complex64 {
    if Float::abs(d.re) >= Float::abs(d.im) {
        let ratio = d.im / d.re;
        let scale = 1.0 / (d.re + d.im * ratio);
        Complex64::new((n.re + n.im * ratio) * scale, (n.im - n.re * ratio) * scale)
    } else {
        let ratio = d.re / d.im;
        let scale = 1.0 / (d.im + d.re * ratio);
        Complex64::new((n.re * ratio + n.im) * scale, (n.im * ratio - n.re) * scale)
    }
}

/// Principal complex square root in the C library's form (numpy calls `csqrt`), which avoids
/// cancellation by using 2·Re·Im = Im z.
pub(super) fn sqrt(z: Complex64) -> Complex64 {
    if z.im == 0.0 {
        return if z.re < 0.0 {
            Complex64::new(0.0, Float::sqrt(-z.re).copysign(z.im))
        } else {
            Complex64::new(Float::sqrt(z.re), z.im)
        };
    }
    if z.re == 0.0 {
        let r = Float::sqrt(0.5 * Float::abs(z.im));
        return Complex64::new(r, r.copysign(z.im));
    }
    let d = Float::hypot(z.re, z.im);
    if z.re > 0.0 {
        let r = Float::sqrt(0.5 * (d + z.re));
        Complex64::new(r, 0.5 * (z.im / r))
    } else {
        let s = Float::sqrt(0.5 * (d - z.re));
        Complex64::new(Float::abs(0.5 * (z.im / s)), s.copysign(z.im))
    }
}
