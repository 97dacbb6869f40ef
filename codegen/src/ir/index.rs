//! Typed indices and the vectors they index (the `IndexVec` of rustc, cranelift's
//! `PrimaryMap`): an element's id cannot index the bonds, nor a DAG node's id a scene's laws.
//!
//! [`newtype_index!`](crate::newtype_index) declares an index type; [`IndexVec<I, T>`] is a
//! `Vec<T>` indexed by `I` only. Both convert explicitly (`ElemId::new(i)`, `e.index()`).

use std::fmt;
use std::marker::PhantomData;
use std::ops::{Index, IndexMut};

/// A typed index: a `u32` position in an [`IndexVec`].
pub trait Idx: Copy + Eq + Ord + std::hash::Hash + fmt::Debug {
    fn new(i: usize) -> Self;
    fn index(self) -> usize;
}

/// Declares `pub struct $name(u32)`, an [`Idx`] with inherent `new` and `index`; it prints as
/// its number.
#[macro_export]
macro_rules! newtype_index {
    ($(#[$attr:meta])* $name:ident) => {
        $(#[$attr])*
        #[derive(Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Debug)]
        pub struct $name(u32);

        impl $name {
            /// The index at position `i` (at most `u32::MAX`).
            #[inline]
            pub fn new(i: usize) -> Self {
                Self(u32::try_from(i).expect("index fits in u32"))
            }

            /// The position this index stands for.
            #[inline]
            pub fn index(self) -> usize {
                self.0 as usize
            }
        }

        impl $crate::ir::index::Idx for $name {
            #[inline]
            fn new(i: usize) -> Self {
                $name::new(i)
            }
            #[inline]
            fn index(self) -> usize {
                $name::index(self)
            }
        }

        impl ::std::fmt::Display for $name {
            fn fmt(&self, f: &mut ::std::fmt::Formatter<'_>) -> ::std::fmt::Result {
                ::std::fmt::Display::fmt(&self.0, f)
            }
        }
    };
}

/// A vector indexed by `I` only.
///
/// ```
/// use bgdsl_codegen::sema::model::{BondId, ElemId, IndexVec};
/// let mut names: IndexVec<ElemId, &str> = IndexVec::new();
/// let e = names.push("spring");
/// assert_eq!(names[e], "spring");
/// assert_eq!(names.get(ElemId::new(0)), Some(&"spring"));
/// # let _ = BondId::new(0);
/// ```
///
/// A bond's id does not index the elements, nor does a bare `usize`:
///
/// ```compile_fail,E0277
/// use bgdsl_codegen::sema::model::{BondId, ElemId, IndexVec};
/// let mut names: IndexVec<ElemId, &str> = IndexVec::new();
/// names.push("spring");
/// let _ = names[BondId::new(0)];
/// ```
///
/// ```compile_fail,E0277
/// use bgdsl_codegen::sema::model::{ElemId, IndexVec};
/// let mut names: IndexVec<ElemId, &str> = IndexVec::new();
/// names.push("spring");
/// let _ = names[0usize];
/// ```
#[derive(Clone, PartialEq)]
pub struct IndexVec<I, T> {
    raw: Vec<T>,
    _index: PhantomData<fn(&I)>,
}

impl<I: Idx, T> IndexVec<I, T> {
    pub fn new() -> Self {
        Self::from_vec(Vec::new())
    }

    pub fn with_capacity(n: usize) -> Self {
        Self::from_vec(Vec::with_capacity(n))
    }

    /// The vector whose entry `I::new(k)` is `raw[k]`.
    pub fn from_vec(raw: Vec<T>) -> Self {
        Self {
            raw,
            _index: PhantomData,
        }
    }

    /// `n` copies of `value`.
    pub fn from_elem(value: T, n: usize) -> Self
    where
        T: Clone,
    {
        Self::from_vec(vec![value; n])
    }

    /// Appends `value` and returns its index.
    pub fn push(&mut self, value: T) -> I {
        let i = I::new(self.raw.len());
        self.raw.push(value);
        i
    }

    pub fn len(&self) -> usize {
        self.raw.len()
    }

    pub fn is_empty(&self) -> bool {
        self.raw.is_empty()
    }

    pub fn get(&self, i: I) -> Option<&T> {
        self.raw.get(i.index())
    }

    pub fn iter(&self) -> std::slice::Iter<'_, T> {
        self.raw.iter()
    }

    pub fn iter_mut(&mut self) -> std::slice::IterMut<'_, T> {
        self.raw.iter_mut()
    }

    /// `(index, entry)` pairs in order.
    pub fn iter_enumerated(&self) -> impl DoubleEndedIterator<Item = (I, &T)> + ExactSizeIterator {
        self.raw.iter().enumerate().map(|(k, v)| (I::new(k), v))
    }

    /// Every index, in order.
    pub fn indices(&self) -> impl DoubleEndedIterator<Item = I> + ExactSizeIterator + use<I, T> {
        (0..self.raw.len()).map(I::new)
    }

    /// The index of the first entry that satisfies `pred`.
    pub fn position(&self, pred: impl FnMut(&T) -> bool) -> Option<I> {
        self.raw.iter().position(pred).map(I::new)
    }

    /// The entries in order, as a slice indexed by position.
    pub fn as_slice(&self) -> &[T] {
        &self.raw
    }
}

impl<I: Idx, T> Default for IndexVec<I, T> {
    fn default() -> Self {
        Self::new()
    }
}

impl<I: Idx, T: fmt::Debug> fmt::Debug for IndexVec<I, T> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        self.raw.fmt(f)
    }
}

impl<I: Idx, T> Index<I> for IndexVec<I, T> {
    type Output = T;
    #[inline]
    fn index(&self, i: I) -> &T {
        &self.raw[i.index()]
    }
}

impl<I: Idx, T> IndexMut<I> for IndexVec<I, T> {
    #[inline]
    fn index_mut(&mut self, i: I) -> &mut T {
        &mut self.raw[i.index()]
    }
}

impl<I: Idx, T> FromIterator<T> for IndexVec<I, T> {
    fn from_iter<It: IntoIterator<Item = T>>(iter: It) -> Self {
        Self::from_vec(iter.into_iter().collect())
    }
}

impl<'a, I: Idx, T> IntoIterator for &'a IndexVec<I, T> {
    type Item = &'a T;
    type IntoIter = std::slice::Iter<'a, T>;
    fn into_iter(self) -> Self::IntoIter {
        self.raw.iter()
    }
}

impl<'a, I: Idx, T> IntoIterator for &'a mut IndexVec<I, T> {
    type Item = &'a mut T;
    type IntoIter = std::slice::IterMut<'a, T>;
    fn into_iter(self) -> Self::IntoIter {
        self.raw.iter_mut()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    crate::newtype_index!(A);
    crate::newtype_index!(B);

    #[test]
    fn push_returns_the_index_that_reads_the_entry_back() {
        let mut v: IndexVec<A, &str> = IndexVec::new();
        let x = v.push("x");
        let y = v.push("y");
        assert_eq!((x.index(), y.index()), (0, 1));
        assert_eq!((v[x], v[y]), ("x", "y"));
        v[y] = "z";
        let pairs: Vec<(A, &str)> = v.iter_enumerated().map(|(i, &s)| (i, s)).collect();
        assert_eq!(pairs, vec![(A::new(0), "x"), (A::new(1), "z")]);
        assert_eq!(v.position(|&s| s == "z"), Some(y));
        assert_eq!(v.get(A::new(2)), None);
        assert_eq!(format!("{y} {y:?}"), "1 A(1)");
        // An index of another type does not compile: `v[B::new(0)]`.
        let w: IndexVec<B, u8> = IndexVec::from_elem(7, 3);
        assert_eq!(w.indices().map(B::index).collect::<Vec<_>>(), vec![0, 1, 2]);
    }
}
