//! A small, fast, fixed hasher for maps that are only looked up, never
//! iterated (a multiply–rotate hash in the style of rustc's FxHash). It
//! has no random keys, so even a map's internal layout is identical from
//! run to run; it is not DoS-resistant, which a simulator does not need.

use std::hash::{BuildHasherDefault, Hasher};

const K: u64 = 0x517c_c1b7_2722_0a95;

/// The hasher.
#[derive(Clone, Copy, Default)]
pub struct FastHasher {
    h: u64,
}

impl FastHasher {
    #[inline]
    fn add(&mut self, x: u64) {
        self.h = (self.h.rotate_left(5) ^ x).wrapping_mul(K);
    }
}

impl Hasher for FastHasher {
    #[inline]
    fn write(&mut self, bytes: &[u8]) {
        for chunk in bytes.chunks(8) {
            let mut b = [0u8; 8];
            b[..chunk.len()].copy_from_slice(chunk);
            self.add(u64::from_le_bytes(b));
        }
    }
    #[inline]
    fn write_u64(&mut self, x: u64) {
        self.add(x);
    }
    #[inline]
    fn write_i64(&mut self, x: i64) {
        self.add(x as u64);
    }
    #[inline]
    fn write_u32(&mut self, x: u32) {
        self.add(x as u64);
    }
    #[inline]
    fn write_u8(&mut self, x: u8) {
        self.add(x as u64);
    }
    #[inline]
    fn write_usize(&mut self, x: usize) {
        self.add(x as u64);
    }
    #[inline]
    fn finish(&self) -> u64 {
        self.h
    }
}

/// `BuildHasher` of [`FastHasher`] for `HashMap<K, V, FastBuild>`.
pub type FastBuild = BuildHasherDefault<FastHasher>;

#[cfg(test)]
mod tests {
    use super::*;
    use std::hash::BuildHasher;

    #[test]
    fn equal_keys_hash_equal_and_neighbours_differ() {
        let b = FastBuild::default();
        let h = |k: (i64, i64, i64)| b.hash_one(k);
        assert_eq!(h((1, 2, 3)), h((1, 2, 3)));
        let mut seen = std::collections::BTreeSet::new();
        for x in -20..20 {
            for y in -20..20 {
                assert!(seen.insert(h((x, y, 0))), "collision at ({x}, {y})");
            }
        }
    }
}
