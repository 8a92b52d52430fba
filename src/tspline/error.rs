//! Errors of the T-spline topology kernels.

/// Why a placement or a topology could not be built.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum TSplineError {
    /// Lmax above the supported maximum.
    #[error("lmax {lmax} exceeds the supported maximum {max}")]
    LmaxTooLarge {
        /// Requested finest level.
        lmax: u32,
        /// Largest supported level.
        max: u32,
    },
    /// Pillow thickness outside `1..=max` units.
    #[error("pillow thickness {c_units} units is outside 1..={max}")]
    PillowThickness {
        /// Requested thickness in units of 2^-lmax.
        c_units: i64,
        /// Largest accepted value.
        max: i64,
    },
    /// A leaf deeper than lmax or with an index outside its level's grid.
    #[error("leaf {leaf} (level {level}, index {index:?}) lies outside the level-{lmax} octree")]
    LeafOutOfRange {
        /// Position in the input slice.
        leaf: usize,
        /// Its level.
        level: u32,
        /// Its cell index at that level.
        index: [u32; 3],
        /// The placement's finest level.
        lmax: u32,
    },
    /// The leaves overlap.
    #[error("leaves {a} and {b} overlap")]
    Overlap {
        /// First leaf index.
        a: usize,
        /// Second leaf index.
        b: usize,
    },
    /// The leaves do not cover the cube.
    #[error("leaves cover {covered} of {expected} unit cells of the cube")]
    NotATiling {
        /// Covered volume in units³.
        covered: u128,
        /// Cube volume in units³.
        expected: u128,
    },
    /// Two touching leaves differ by more than one level (the strong 2:1 balance is violated).
    #[error("leaves {a} (level {level_a}) and {b} (level {level_b}) touch but differ by more than one level")]
    NotBalanced {
        /// First leaf index.
        a: usize,
        /// Its level.
        level_a: u32,
        /// Second leaf index.
        b: usize,
        /// Its level.
        level_b: u32,
    },
    /// A union-find class of fine cells of an element is not a box (the knot rectangles have a
    /// re-entrant corner).
    #[error("element {element}: a bezier cell class has {cells} fine cells but its bounding box has {bbox_cells}")]
    NonBoxBezierCell {
        /// Element index.
        element: usize,
        /// Fine cells in the class.
        cells: usize,
        /// Fine cells of its bounding box.
        bbox_cells: usize,
    },
}
