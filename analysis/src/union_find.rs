//! Disjoint-set forest with union by rank and full path compression.
//!
//! `BlockUnionFind` works on a contiguous index range of the global forest (a mutable slice
//! of its arrays), so threads can union edges inside their own blocks without locks; edges that
//! leave a block are collected and unioned afterwards in the global forest.

/// Global forest over indices `0..n`.
pub struct UnionFind {
    parent: Vec<u32>,
    rank: Vec<u8>,
}

impl UnionFind {
    /// `n` singletons.
    pub fn new(n: usize) -> UnionFind {
        assert!(
            n <= u32::MAX as usize,
            "union-find holds at most 2^32 - 1 elements"
        );
        UnionFind {
            parent: (0..n as u32).collect(),
            rank: vec![0; n],
        }
    }

    pub fn len(&self) -> usize {
        self.parent.len()
    }

    pub fn is_empty(&self) -> bool {
        self.parent.is_empty()
    }

    /// Root of `x`, compressing the path.
    pub fn find(&mut self, x: u32) -> u32 {
        find(&mut self.parent, 0, x)
    }

    /// Joins the sets of `a` and `b`; whether they were separate.
    pub fn union(&mut self, a: u32, b: u32) -> bool {
        union(&mut self.parent, &mut self.rank, 0, a, b)
    }

    /// Splits the forest into blocks of `block_len` consecutive indices.
    pub(crate) fn blocks_mut(&mut self, block_len: usize) -> Vec<BlockUnionFind<'_>> {
        self.parent
            .chunks_mut(block_len)
            .zip(self.rank.chunks_mut(block_len))
            .enumerate()
            .map(|(b, (parent, rank))| BlockUnionFind {
                offset: (b * block_len) as u32,
                parent,
                rank,
            })
            .collect()
    }

    /// Component number (0..count, in order of first appearance of each root) for every
    /// element, and the count. Consumes the forest so its memory is reused.
    pub fn into_components(mut self) -> (Vec<u32>, usize) {
        let n = self.parent.len();
        for x in 0..n as u32 {
            self.find(x);
        }
        // parent[x] is now the root of x; number the roots in order of first appearance.
        let mut id = vec![u32::MAX; n];
        let mut count = 0u32;
        for x in 0..n {
            let r = self.parent[x] as usize;
            if id[r] == u32::MAX {
                id[r] = count;
                count += 1;
            }
            self.parent[x] = id[r];
        }
        (self.parent, count as usize)
    }
}

/// A contiguous block `offset..offset + len` of a [`UnionFind`]. Every element of the block
/// is its own root or points inside the block, so block-local unions stay block-local.
pub(crate) struct BlockUnionFind<'a> {
    offset: u32,
    parent: &'a mut [u32],
    rank: &'a mut [u8],
}

impl BlockUnionFind<'_> {
    pub(crate) fn range(&self) -> std::ops::Range<u32> {
        self.offset..self.offset + self.parent.len() as u32
    }

    /// Root of an element of this block, compressing the path.
    #[inline]
    pub(crate) fn find(&mut self, x: u32) -> u32 {
        find(self.parent, self.offset, x)
    }

    /// Joins two elements that both lie in this block.
    #[inline]
    pub(crate) fn union(&mut self, a: u32, b: u32) -> bool {
        union(self.parent, self.rank, self.offset, a, b)
    }
}

#[inline]
fn find(parent: &mut [u32], offset: u32, x: u32) -> u32 {
    let mut root = x;
    loop {
        let p = parent[(root - offset) as usize];
        if p == root {
            break;
        }
        root = p;
    }
    let mut y = x;
    while y != root {
        let slot = &mut parent[(y - offset) as usize];
        y = std::mem::replace(slot, root);
    }
    root
}

#[inline]
fn union(parent: &mut [u32], rank: &mut [u8], offset: u32, a: u32, b: u32) -> bool {
    // Most links in a droplet join particles already in one set, usually pointing at the same
    // root after compression: answer those without walking.
    if parent[(a - offset) as usize] == parent[(b - offset) as usize] {
        return false;
    }
    let ra = find(parent, offset, a);
    let rb = find(parent, offset, b);
    if ra == rb {
        return false;
    }
    let (ia, ib) = ((ra - offset) as usize, (rb - offset) as usize);
    match rank[ia].cmp(&rank[ib]) {
        std::cmp::Ordering::Less => parent[ia] = rb,
        std::cmp::Ordering::Greater => parent[ib] = ra,
        std::cmp::Ordering::Equal => {
            parent[ib] = ra;
            rank[ia] += 1;
        }
    }
    true
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unions_form_expected_components() {
        let mut uf = UnionFind::new(6);
        assert!(uf.union(0, 1));
        assert!(uf.union(2, 3));
        assert!(uf.union(1, 3));
        assert!(!uf.union(0, 2));
        let (c, n) = uf.into_components();
        assert_eq!(n, 3);
        assert_eq!(c, vec![0, 0, 0, 0, 1, 2]);
    }

    #[test]
    fn blocks_union_locally_then_globally() {
        let mut uf = UnionFind::new(10);
        {
            let mut blocks = uf.blocks_mut(4);
            assert_eq!(blocks.len(), 3);
            assert_eq!(blocks[1].range(), 4..8);
            blocks[0].union(0, 3);
            blocks[1].union(5, 7);
            blocks[2].union(8, 9);
        }
        uf.union(3, 5);
        let (c, n) = uf.into_components();
        assert_eq!(n, 6);
        assert_eq!(c[0], c[7]);
        assert_eq!(c[8], c[9]);
        assert_ne!(c[0], c[8]);
    }
}
