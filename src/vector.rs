//! Small fixed-size vector helpers on `[f64; D]` (D = 2 or 3), all inline.

#[inline(always)]
pub fn sub<const D: usize>(a: &[f64; D], b: &[f64; D]) -> [f64; D] {
    std::array::from_fn(|k| a[k] - b[k])
}

#[inline(always)]
pub fn add<const D: usize>(a: &[f64; D], b: &[f64; D]) -> [f64; D] {
    std::array::from_fn(|k| a[k] + b[k])
}

#[inline(always)]
pub fn dot<const D: usize>(a: &[f64; D], b: &[f64; D]) -> f64 {
    let mut s = 0.0;
    for k in 0..D {
        s += a[k] * b[k];
    }
    s
}

#[inline(always)]
pub fn norm2<const D: usize>(a: &[f64; D]) -> f64 {
    dot(a, a)
}

#[inline(always)]
pub fn scale<const D: usize>(a: &[f64; D], s: f64) -> [f64; D] {
    std::array::from_fn(|k| a[k] * s)
}

/// a += s * b
#[inline(always)]
pub fn axpy<const D: usize>(a: &mut [f64; D], s: f64, b: &[f64; D]) {
    for k in 0..D {
        a[k] += s * b[k];
    }
}

/// Pads a D-vector to three components (for output).
#[inline]
pub fn to3<const D: usize>(a: &[f64; D]) -> [f64; 3] {
    let mut out = [0.0; 3];
    out[..D].copy_from_slice(a);
    out
}
