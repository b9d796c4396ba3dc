//! The particle fields' kinds and the visitors that walk them.
//!
//! Every per-particle field is declared once, in the `particle_fields!`
//! list of [`super`], with its layout (one value per particle, or one per
//! fluid) and how a halo copy holds it ([`Halo`]). Sorting, halo and ghost
//! copies, subsets and checkpoints walk that list through the visitors
//! below, so a new field is one line (the SPHinXsys idea of registering
//! each particle variable once).

use crate::checkpoint::{CheckpointError, Decoder, Encoder};

/// How a halo copy (periodic image, mirror image, MPI ghost) holds a field.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Halo {
    /// A position: mirrored along the halo's axes, then shifted.
    Position,
    /// A vector whose components along the mirrored axes change sign.
    Mirrored,
    /// Copied as it is.
    Copied,
    /// Owned particles only: halo entries do not have it.
    Owned,
}

/// What the list says of a field.
#[derive(Clone, Copy, Debug)]
pub struct Field {
    pub name: &'static str,
    /// `nphase` values per particle (index `i * nphase + k`) instead of one.
    pub per_fluid: bool,
    pub halo: Halo,
    /// The checkpoint format version that added the field (older files
    /// lack it: it is read as its default).
    pub since: u32,
}

impl Field {
    /// Values per particle.
    #[inline]
    pub fn per(&self, nphase: usize) -> usize {
        if self.per_fluid { nphase } else { 1 }
    }
}

/// A value a particle field holds: f64, u8, u32 or a D-vector.
pub trait Value<const D: usize>: Copy + Send + Sync + 'static {
    /// The value seen through a mirror along the axes in `mask`.
    fn mirrored(self, mask: u8) -> Self;
    /// The value plus `shift` (positions only; other values are kept).
    fn shifted(self, shift: &[f64; D]) -> Self;
    fn put(&self, e: &mut Encoder);
    fn get(d: &mut Decoder) -> Result<Self, CheckpointError>;
    fn put_all(v: &[Self], e: &mut Encoder);
    fn get_all(d: &mut Decoder) -> Result<Vec<Self>, CheckpointError>;
}

macro_rules! scalar_value {
    ($t:ty, $one:ident, $all:ident) => {
        impl<const D: usize> Value<D> for $t {
            #[inline]
            fn mirrored(self, _: u8) -> Self {
                self
            }
            #[inline]
            fn shifted(self, _: &[f64; D]) -> Self {
                self
            }
            fn put(&self, e: &mut Encoder) {
                e.$one(*self);
            }
            fn get(d: &mut Decoder) -> Result<Self, CheckpointError> {
                d.$one()
            }
            fn put_all(v: &[Self], e: &mut Encoder) {
                e.$all(v);
            }
            fn get_all(d: &mut Decoder) -> Result<Vec<Self>, CheckpointError> {
                d.$all()
            }
        }
    };
}
scalar_value!(f64, f64, f64s);
scalar_value!(u8, u8, bytes);
scalar_value!(u32, u32, u32s);

impl<const D: usize> Value<D> for [f64; D] {
    #[inline]
    fn mirrored(self, mask: u8) -> Self {
        std::array::from_fn(|k| {
            if mask >> k & 1 == 1 {
                -self[k]
            } else {
                self[k]
            }
        })
    }
    #[inline]
    fn shifted(self, shift: &[f64; D]) -> Self {
        std::array::from_fn(|k| self[k] + shift[k])
    }
    fn put(&self, e: &mut Encoder) {
        for x in self {
            e.f64(*x);
        }
    }
    fn get(d: &mut Decoder) -> Result<Self, CheckpointError> {
        let mut a = [0.0; D];
        for x in a.iter_mut() {
            *x = d.f64()?;
        }
        Ok(a)
    }
    fn put_all(v: &[Self], e: &mut Encoder) {
        e.vecs(v);
    }
    fn get_all(d: &mut Decoder) -> Result<Vec<Self>, CheckpointError> {
        d.vecs()
    }
}

/// Reads every field.
pub trait Visit<const D: usize> {
    fn field<T: Value<D>>(&mut self, f: &Field, v: &[T]);
}

/// Changes every field.
pub trait VisitMut<const D: usize> {
    fn field<T: Value<D>>(&mut self, f: &Field, v: &mut Vec<T>);
}

/// Changes every field of one set from the same field of another.
pub trait VisitPair<const D: usize> {
    fn field<T: Value<D>>(&mut self, f: &Field, v: &mut Vec<T>, other: &[T]);
}

/// Makes every field of a new set from the same field of an old one.
pub trait Make<const D: usize> {
    fn field<T: Value<D>>(&mut self, f: &Field, old: &[T]) -> Vec<T>;
}
