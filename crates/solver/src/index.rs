//! Typed indices into the loop system's tables: a joint, a vector, an angle variable, a length
//! variable, a driver. Each is a `usize` in a newtype, so that a vector's index cannot be passed
//! where an angle variable's is meant; any `Vec` or slice can be indexed by one (the per-vector,
//! per-joint and per-variable arrays of a state or a plan alike).

use std::ops::{Index, IndexMut};

macro_rules! index_type {
    ($(#[$doc:meta])* $name:ident) => {
        $(#[$doc])*
        #[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
        pub struct $name(pub usize);

        impl $name {
            /// The bare position in its table.
            #[inline]
            pub fn index(self) -> usize {
                self.0
            }
        }

        /// The bare position `n` places on: the state's per-variable tables keep a sentinel
        /// first, so variable `v` lives at `v + 1`.
        impl std::ops::Add<usize> for $name {
            type Output = usize;
            #[inline]
            fn add(self, n: usize) -> usize {
                self.0 + n
            }
        }

        /// Compared with a bare position (a table walked with `enumerate`).
        impl PartialEq<usize> for $name {
            #[inline]
            fn eq(&self, k: &usize) -> bool {
                self.0 == *k
            }
        }

        impl std::fmt::Display for $name {
            fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                self.0.fmt(f)
            }
        }

        impl<T> Index<$name> for [T] {
            type Output = T;
            #[inline]
            fn index(&self, i: $name) -> &T {
                &self[i.0]
            }
        }

        impl<T> IndexMut<$name> for [T] {
            #[inline]
            fn index_mut(&mut self, i: $name) -> &mut T {
                &mut self[i.0]
            }
        }

        impl<T> Index<$name> for Vec<T> {
            type Output = T;
            #[inline]
            fn index(&self, i: $name) -> &T {
                &self[i.0]
            }
        }

        impl<T> IndexMut<$name> for Vec<T> {
            #[inline]
            fn index_mut(&mut self, i: $name) -> &mut T {
                &mut self[i.0]
            }
        }
    };
}

index_type!(
    /// A joint, by its place in [`crate::LoopSystem::joints`].
    JointId
);
index_type!(
    /// A vector, by its place in [`crate::LoopSystem::vectors`].
    VectorId
);
index_type!(
    /// An angle variable, by its place in [`crate::LoopSystem::angles`].
    AngleVar
);
index_type!(
    /// A length variable, by its place in [`crate::LoopSystem::lengths`].
    LengthVar
);
index_type!(
    /// A driver, by its place in [`crate::LoopSystem::drivers`].
    DriverId
);

#[cfg(test)]
mod tests {
    use super::*;

    /// An index reads its own table, compares with a bare position, and steps past a sentinel.
    #[test]
    fn an_index_reads_compares_and_steps() {
        let mut table: Vec<i32> = Vec::from([10, 20, 30]);
        assert_eq!(table[VectorId(1)], 20);
        table[JointId(2)] += 1;
        assert_eq!(table[..][JointId(2)], 31);
        assert!(AngleVar(2) == 2 && AngleVar(2) != 3);
        assert_eq!(LengthVar(4) + 1, 5);
        assert_eq!(DriverId(7).index(), 7);
        assert_eq!(VectorId(3).to_string(), "3");
    }
}
