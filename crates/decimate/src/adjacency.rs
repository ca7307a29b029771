//! Which live triangles touch each position: one flat array of triangle indices, a slice per
//! position.
//!
//! A collapse writes the merged list of the kept vertex at the end of the array instead of
//! moving everything behind it, and drops the retired triangles from their apexes' lists in
//! place; the array is compacted when it has doubled. Both engines use these lists the same
//! way, so the validity checks see one representation.

/// Marks a removed triangle.
pub(crate) const DEAD: u32 = u32::MAX;

/// Per-position triangle lists (see the module doc).
pub(crate) struct FaceLists {
    start: Vec<u32>,
    count: Vec<u32>,
    refs: Vec<u32>,
    /// Compact when `refs` grows past this.
    sweep: usize,
}

impl FaceLists {
    /// The lists of `n` positions over the live triangles of `tris` (dead ones are `[DEAD; 3]`),
    /// each in increasing triangle order.
    pub(crate) fn build(n: usize, tris: &[[u32; 3]]) -> FaceLists {
        let mut count = vec![0u32; n];
        for t in tris.iter().filter(|t| t[0] != DEAD) {
            for &v in t {
                count[v as usize] += 1;
            }
        }
        let mut start = vec![0u32; n];
        let mut acc = 0;
        for v in 0..n {
            start[v] = acc;
            acc += count[v];
        }
        let mut refs = vec![0u32; acc as usize];
        let mut fill = start.clone();
        for (f, t) in tris.iter().enumerate().filter(|(_, t)| t[0] != DEAD) {
            for &v in t {
                refs[fill[v as usize] as usize] = f as u32;
                fill[v as usize] += 1;
            }
        }
        FaceLists {
            sweep: 2 * refs.len() + 1024,
            start,
            count,
            refs,
        }
    }

    /// The live triangles at `v`.
    pub(crate) fn faces(&self, v: u32) -> &[u32] {
        let s = self.start[v as usize] as usize;
        &self.refs[s..s + self.count[v as usize] as usize]
    }

    /// How many live triangles touch `v`.
    pub(crate) fn len(&self, v: u32) -> usize {
        self.count[v as usize] as usize
    }

    /// Drops triangle `f` from `v`'s list (the last entry takes its place).
    pub(crate) fn remove(&mut self, v: u32, f: u32) {
        let (s, n) = (
            self.start[v as usize] as usize,
            self.count[v as usize] as usize,
        );
        let list = &mut self.refs[s..s + n];
        if let Some(i) = list.iter().position(|&g| g == f) {
            list.swap(i, n - 1);
            self.count[v as usize] -= 1;
        }
    }

    /// Makes `faces` the list of `v` (written at the end of the array).
    pub(crate) fn replace(&mut self, v: u32, faces: impl Iterator<Item = u32>) {
        if self.refs.len() > self.sweep {
            self.compact();
        }
        let start = self.refs.len() as u32;
        self.refs.extend(faces);
        self.start[v as usize] = start;
        self.count[v as usize] = self.refs.len() as u32 - start;
    }

    /// Adds a position (the next index) whose list is `faces`.
    pub(crate) fn push_vertex(&mut self, faces: impl Iterator<Item = u32>) {
        self.start.push(0);
        self.count.push(0);
        self.replace(self.start.len() as u32 - 1, faces);
    }

    /// Empties `v`'s list.
    pub(crate) fn clear(&mut self, v: u32) {
        self.count[v as usize] = 0;
    }

    fn compact(&mut self) {
        let mut refs = Vec::with_capacity(self.refs.len() / 2 + 1024);
        for v in 0..self.start.len() {
            let s = self.start[v] as usize;
            let n = self.count[v] as usize;
            self.start[v] = refs.len() as u32;
            refs.extend_from_slice(&self.refs[s..s + n]);
        }
        self.sweep = 2 * refs.len() + 1024;
        self.refs = refs;
    }
}

/// The slot of `v` in triangle `t` (0 when absent).
pub(crate) fn slot(t: &[u32; 3], v: u32) -> usize {
    (t[1] == v) as usize + 2 * (t[2] == v) as usize
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lists_follow_removals_and_replacements_through_compaction() {
        let tris = vec![[0, 1, 2], [DEAD; 3], [2, 1, 3], [0, 2, 3]];
        let mut lists = FaceLists::build(4, &tris);
        assert_eq!(lists.faces(2), &[0, 2, 3]);
        assert_eq!(lists.faces(1), &[0, 2]);
        lists.remove(2, 0);
        assert_eq!(lists.faces(2), &[3, 2]);
        for round in 0..5000u32 {
            lists.replace(0, [round, round + 1].into_iter());
        }
        assert_eq!(lists.faces(0), &[4999, 5000]);
        assert_eq!(lists.faces(2), &[3, 2]);
        lists.clear(3);
        assert_eq!(lists.len(3), 0);
    }
}
