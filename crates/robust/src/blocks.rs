//! Block structures of the uncertainty Delta = diag(Delta_1, ..., Delta_nb).

use std::ops::Range;

use crate::RobustError;

/// One block of the uncertainty. As in MATLAB's `mussv`, a block of size `rows x cols` maps
/// `cols` outputs of M to `rows` inputs of M: M is `(sum of cols) x (sum of rows)`, and the
/// loop is `w = Delta z`, `z = M w`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Block {
    /// A real scalar `delta` (1 x 1): a parameter.
    Real,
    /// A complex scalar (1 x 1).
    Complex,
    /// A full complex block `rows x cols` (unmodelled dynamics, or the performance block).
    Full { rows: usize, cols: usize },
}

impl Block {
    /// (rows, cols) of the block.
    pub fn shape(&self) -> (usize, usize) {
        match *self {
            Block::Real | Block::Complex => (1, 1),
            Block::Full { rows, cols } => (rows, cols),
        }
    }

    /// Whether the block is a real parameter.
    pub fn is_real(&self) -> bool {
        matches!(self, Block::Real)
    }
}

/// A block-diagonal uncertainty structure, with the index ranges of each block in M.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct BlockStructure {
    blocks: Vec<Block>,
    /// Rows of M (the z side) of each block.
    z: Vec<Range<usize>>,
    /// Columns of M (the w side) of each block.
    w: Vec<Range<usize>>,
}

impl BlockStructure {
    /// A structure from its blocks, in the order of M's rows and columns.
    pub fn new(blocks: Vec<Block>) -> Result<Self, RobustError> {
        if blocks.is_empty() {
            return Err(RobustError::Structure {
                what: "no blocks".into(),
            });
        }
        let (mut z, mut w) = (Vec::new(), Vec::new());
        let (mut r, mut c) = (0, 0);
        for (i, b) in blocks.iter().enumerate() {
            let (rows, cols) = b.shape();
            if rows == 0 || cols == 0 {
                return Err(RobustError::Structure {
                    what: format!("block {} is {rows}x{cols}", i + 1),
                });
            }
            z.push(r..r + cols);
            w.push(c..c + rows);
            r += cols;
            c += rows;
        }
        Ok(Self { blocks, z, w })
    }

    /// `n` real scalar parameters.
    pub fn real(n: usize) -> Result<Self, RobustError> {
        Self::new(vec![Block::Real; n])
    }

    /// This structure followed by one more block (e.g. the performance block).
    pub fn with(&self, block: Block) -> Result<Self, RobustError> {
        let mut b = self.blocks.clone();
        b.push(block);
        Self::new(b)
    }

    /// The blocks.
    pub fn blocks(&self) -> &[Block] {
        &self.blocks
    }
    /// Number of blocks.
    pub fn len(&self) -> usize {
        self.blocks.len()
    }
    /// Never true (a structure has at least one block).
    pub fn is_empty(&self) -> bool {
        self.blocks.is_empty()
    }
    /// Rows of M (the number of z signals the blocks read).
    pub fn nz(&self) -> usize {
        self.z.last().map_or(0, |r| r.end)
    }
    /// Columns of M (the number of w signals the blocks drive).
    pub fn nw(&self) -> usize {
        self.w.last().map_or(0, |r| r.end)
    }
    /// Rows of M of block `i`.
    pub fn z_range(&self, i: usize) -> Range<usize> {
        self.z[i].clone()
    }
    /// Columns of M of block `i`.
    pub fn w_range(&self, i: usize) -> Range<usize> {
        self.w[i].clone()
    }
    /// Whether every block is a real parameter.
    pub fn all_real(&self) -> bool {
        self.blocks.iter().all(Block::is_real)
    }
    /// Indices of the real blocks.
    pub(crate) fn real_blocks(&self) -> Vec<usize> {
        (0..self.len())
            .filter(|&i| self.blocks[i].is_real())
            .collect()
    }
}
