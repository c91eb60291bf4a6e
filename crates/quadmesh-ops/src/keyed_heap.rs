//! An indexed min-heap: at most one `u128` key per element slot, whose key
//! can be changed or removed in place.
//!
//! [`crate::simplify`] keeps one candidate per edge and per face. With a plain
//! binary heap every changed cost leaves a stale entry behind, which later has
//! to be popped (a sift-down each) or pruned; here a changed cost moves the
//! element's one entry, so the heap never holds more than one entry per
//! element. Keys must be distinct across slots (the simplifier's keys end in
//! the element's kind and index), so the order of pops is fully determined by
//! the keys, whatever the heap's shape.
//!
//! Layout: a 4-ary heap (shallower than a binary one; its four children share
//! a cache line or two) of keys, beside the slot of each key and the position
//! of each slot.

/// Position of a slot that is not in the heap.
const ABSENT: u32 = u32::MAX;
/// Children per node.
const ARITY: usize = 4;

/// An indexed 4-ary min-heap of `u128` keys over slots `0..slots`.
#[derive(Clone, Debug, Default)]
pub(crate) struct KeyedHeap {
    keys: Vec<u128>,
    /// `slot_at[p]`: the slot whose key is `keys[p]`.
    slot_at: Vec<u32>,
    /// `pos[s]`: where slot `s`'s key is in `keys`, [`ABSENT`] if nowhere.
    pos: Vec<u32>,
}

impl KeyedHeap {
    /// An empty heap over `slots` slots.
    pub(crate) fn new(slots: usize) -> Self {
        assert!(slots < ABSENT as usize, "too many heap slots: {slots}");
        Self {
            keys: Vec::new(),
            slot_at: Vec::new(),
            pos: vec![ABSENT; slots],
        }
    }

    /// Number of keys in the heap.
    #[cfg(test)]
    pub(crate) fn len(&self) -> usize {
        self.keys.len()
    }

    /// Slot `s`'s key, if it has one.
    pub(crate) fn key(&self, s: usize) -> Option<u128> {
        let p = self.pos[s];
        (p != ABSENT).then(|| self.keys[p as usize])
    }

    /// Removes every key.
    pub(crate) fn clear(&mut self) {
        for &s in &self.slot_at {
            self.pos[s as usize] = ABSENT;
        }
        self.keys.clear();
        self.slot_at.clear();
    }

    /// Gives slot `s` the key `key` (inserting it, or moving its entry).
    pub(crate) fn set(&mut self, s: usize, key: u128) {
        let p = self.pos[s];
        if p == ABSENT {
            let p = self.keys.len();
            self.keys.push(key);
            self.slot_at.push(s as u32);
            self.pos[s] = p as u32;
            self.sift_up(p);
            return;
        }
        let p = p as usize;
        let old = self.keys[p];
        self.keys[p] = key;
        if key < old {
            self.sift_up(p);
        } else if key > old {
            self.sift_down(p);
        }
    }

    /// Fills an empty heap with `(slot, key)` pairs (each slot at most once)
    /// in one `O(n)` pass, instead of `n` insertions.
    pub(crate) fn fill(&mut self, entries: impl IntoIterator<Item = (usize, u128)>) {
        assert!(self.keys.is_empty(), "KeyedHeap::fill on a non-empty heap");
        for (s, key) in entries {
            assert!(self.pos[s] == ABSENT, "KeyedHeap::fill: slot {s} twice");
            self.pos[s] = self.keys.len() as u32;
            self.keys.push(key);
            self.slot_at.push(s as u32);
        }
        // every node with a child, deepest first
        let parents = self.keys.len().saturating_sub(1).div_ceil(ARITY);
        for p in (0..parents).rev() {
            self.sift_down(p);
        }
    }

    /// Takes slot `s`'s key out of the heap (nothing if it has none).
    pub(crate) fn remove(&mut self, s: usize) {
        let p = self.pos[s];
        if p == ABSENT {
            return;
        }
        self.take(p as usize);
    }

    /// Takes the smallest key out of the heap: `(slot, key)`.
    pub(crate) fn pop(&mut self) -> Option<(usize, u128)> {
        if self.keys.is_empty() {
            return None;
        }
        let (s, key) = (self.slot_at[0] as usize, self.keys[0]);
        self.take(0);
        Some((s, key))
    }

    /// Removes the entry at position `p`, moving the last entry into its place.
    fn take(&mut self, p: usize) {
        let s = self.slot_at[p] as usize;
        self.pos[s] = ABSENT;
        let last = self.keys.len() - 1;
        let old = self.keys[p];
        self.keys.swap_remove(p);
        self.slot_at.swap_remove(p);
        if p == last {
            return;
        }
        self.pos[self.slot_at[p] as usize] = p as u32;
        if self.keys[p] < old {
            self.sift_up(p);
        } else {
            self.sift_down(p);
        }
    }

    fn place(&mut self, p: usize, key: u128, s: u32) {
        self.keys[p] = key;
        self.slot_at[p] = s;
        self.pos[s as usize] = p as u32;
    }

    fn sift_up(&mut self, mut p: usize) {
        let (key, s) = (self.keys[p], self.slot_at[p]);
        while p > 0 {
            let parent = (p - 1) / ARITY;
            if self.keys[parent] <= key {
                break;
            }
            self.place(p, self.keys[parent], self.slot_at[parent]);
            p = parent;
        }
        self.place(p, key, s);
    }

    fn sift_down(&mut self, mut p: usize) {
        let n = self.keys.len();
        let (key, s) = (self.keys[p], self.slot_at[p]);
        loop {
            let first = ARITY * p + 1;
            if first >= n {
                break;
            }
            let end = (first + ARITY).min(n);
            let mut child = first;
            for c in first + 1..end {
                if self.keys[c] < self.keys[child] {
                    child = c;
                }
            }
            if self.keys[child] >= key {
                break;
            }
            self.place(p, self.keys[child], self.slot_at[child]);
            p = child;
        }
        self.place(p, key, s);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// The heap agrees with a sorted map of the same slot keys after every
    /// operation of a random sequence.
    fn check(ops: &[(u8, usize, u128)], slots: usize) {
        let mut h = KeyedHeap::new(slots);
        let mut model: Vec<Option<u128>> = vec![None; slots];
        for &(op, s, k) in ops {
            // distinct keys per slot, as the simplifier's: the slot in the low bits
            let key = (k << 16) | s as u128;
            match op % 4 {
                0 | 1 => {
                    h.set(s, key);
                    model[s] = Some(key);
                }
                2 => {
                    h.remove(s);
                    model[s] = None;
                }
                _ => {
                    let want = model
                        .iter()
                        .enumerate()
                        .filter_map(|(i, k)| k.map(|k| (k, i)))
                        .min();
                    let got = h.pop();
                    assert_eq!(got, want.map(|(k, i)| (i, k)));
                    if let Some((_, i)) = want {
                        model[i] = None;
                    }
                }
            }
            assert_eq!(h.len(), model.iter().flatten().count());
            for (i, k) in model.iter().enumerate() {
                assert_eq!(h.key(i), *k);
            }
        }
        let mut rest: Vec<(usize, u128)> = std::iter::from_fn(|| h.pop()).collect();
        let mut want: Vec<(usize, u128)> = model
            .iter()
            .enumerate()
            .filter_map(|(i, k)| k.map(|k| (i, k)))
            .collect();
        want.sort_by_key(|&(_, k)| k);
        assert!(rest.windows(2).all(|w| w[0].1 < w[1].1));
        rest.sort_by_key(|&(_, k)| k);
        assert_eq!(rest, want);
    }

    proptest! {
        #[test]
        fn keyed_heap_matches_a_sorted_model(
            ops in proptest::collection::vec((0u8..4, 0usize..40, 0u128..50), 0..400)
        ) {
            check(&ops, 40);
        }
    }

    proptest! {
        #[test]
        fn fill_then_pop_is_sorted(keys in proptest::collection::vec(0u128..1000, 0..200)) {
            let mut h = KeyedHeap::new(keys.len());
            h.fill(keys.iter().enumerate().map(|(s, &k)| (s, (k << 16) | s as u128)));
            let got: Vec<usize> = std::iter::from_fn(|| h.pop()).map(|(s, _)| s).collect();
            let mut want: Vec<usize> = (0..keys.len()).collect();
            want.sort_by_key(|&s| (keys[s], s));
            prop_assert_eq!(got, want);
        }
    }

    #[test]
    fn clear_empties_and_reuses() {
        let mut h = KeyedHeap::new(3);
        h.set(0, 5);
        h.set(2, 1);
        h.clear();
        assert_eq!(h.len(), 0);
        assert_eq!(h.key(2), None);
        h.set(1, 7);
        assert_eq!(h.pop(), Some((1, 7)));
        assert_eq!(h.pop(), None);
    }
}
