//! Errors of the T-spline topology kernels.

/// Why a placement or a topology could not be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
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
    /// re-entrant corner). No longer produced: [`super::TSplineTopology::build`] splits such a
    /// class into boxes.
    #[error("element {element}: a bezier cell class has {cells} fine cells but its bounding box has {bbox_cells}")]
    NonBoxBezierCell {
        /// Element index.
        element: usize,
        /// Fine cells in the class.
        cells: usize,
        /// Fine cells of its bounding box.
        bbox_cells: usize,
    },
    /// `control` or `weights` do not have one entry per topology node.
    #[error("{nodes} nodes but {control} control points and {weights} weights")]
    ControlCount {
        /// Number of topology nodes.
        nodes: usize,
        /// Number of control points given.
        control: usize,
        /// Number of weights given.
        weights: usize,
    },
    /// A 1-D extraction row failed (a knot plane inside a Bézier box: an internal invariant).
    #[error("element {element}: extraction row failed: {source}")]
    Row {
        /// T-mesh element index.
        element: usize,
        /// The 1-D failure.
        source: crate::math::bspline::BsplineError,
    },
    /// The rational Bézier form of a Bézier element could not be built (bad weight or
    /// non-finite control point).
    #[error("bezier element {bezier} (T-mesh element {element}): {source}")]
    Bezier {
        /// Bézier element index.
        bezier: usize,
        /// T-mesh element index.
        element: usize,
        /// The failure.
        source: crate::bezier::BezierError,
    },
    /// The boundary faces of the solid could not be sampled for the fidelity measure (a
    /// cancelled element not finite on its face).
    #[error("boundary fidelity: {source}")]
    Fidelity {
        /// The failure.
        source: crate::bezier::BezierError,
    },
    /// After the conforming split of the reconciled zone two zone Bézier elements still share
    /// a face piece that is not a whole face of both (an internal invariant).
    #[error("zone bezier elements {a} and {b} meet on a partial face")]
    NonConformingZone {
        /// First Bézier element.
        a: usize,
        /// Second Bézier element.
        b: usize,
    },
    /// After the nested reconciliation (`spline.zone_split = nested`) two Bézier elements
    /// still disagree on a shared face piece (an internal invariant: a hanging configuration
    /// the constraints do not cover).
    #[error("zone bezier elements {a} and {b} disagree by {jump:e} (operator units) on a shared face piece after the nested reconciliation; use spline.zone_split = conforming")]
    ZoneGap {
        /// First Bézier element (work-box index).
        a: usize,
        /// Second Bézier element.
        b: usize,
        /// Largest coefficient difference on the piece.
        jump: f64,
    },
    /// The hanging-face constraints of the nested reconciliation did not settle (a chain of
    /// masters longer than the round limit, or a cycle).
    #[error("the {constraints} hanging-face constraints of the nested reconciliation still change after {rounds} rounds; use spline.zone_split = conforming")]
    ZoneConstraints {
        /// Constrained slots.
        constraints: usize,
        /// Rounds run.
        rounds: usize,
    },
    /// The Bézier elements reach the budget (`spline.max_bezier_elements`) before their
    /// operators are built: the Step-A boxes plus the split of the irregular zone so far.
    #[error(
        "the Bézier extraction needs at least {at_least} Bézier elements ({step_a} Step-A boxes; the irregular zone's {zone_elements} of {elements} T-mesh elements split into {zone_boxes} so far), more than spline.max_bezier_elements = {max} (about 60 operator rows of 64 coefficients each): raise spline.max_bezier_elements, or coarsen the T-mesh (--eps, --max-level)"
    )]
    TooManyBezier {
        /// Bézier elements so far (a lower bound of what the extraction needs).
        at_least: usize,
        /// Step-A boxes of all T-mesh elements.
        step_a: usize,
        /// T-mesh elements in the irregular zone.
        zone_elements: usize,
        /// T-mesh elements.
        elements: usize,
        /// Bézier boxes of the zone after the split so far.
        zone_boxes: usize,
        /// The budget.
        max: usize,
    },
    /// `certify_jacobians` found Bézier elements with det J < 0 (proven inverted by the
    /// certificate, or negative at a Gauss point) and the config does not allow an inverted
    /// result (`optimize.allow_inverted`): the solid is not analysis-suitable, so nothing is
    /// written.
    #[error(
        "{proven_inverted} of {elements} Bézier elements are proven inverted and {negative} have a negative Gauss-point scaled Jacobian (worst {worst:.3e} in a Bézier element of T-mesh element {parent}, centred at ({x:.4e}, {y:.4e}, {z:.4e})): the control-point optimisation (spline.untangle_*, spline.optimize_*) did not unfold them. Another T-mesh (--eps, --corners) gives another control net; --set optimize.allow_inverted=true writes the inverted spline for inspection",
        x = at[0], y = at[1], z = at[2]
    )]
    BezierInverted {
        /// Elements the certificate proves inverted (det J < 0 at a point).
        proven_inverted: usize,
        /// Elements with a negative scaled Jacobian at a Gauss point.
        negative: usize,
        /// All Bézier elements.
        elements: usize,
        /// The worst Gauss-point scaled Jacobian.
        worst: f64,
        /// Parent T-mesh element (its order) of the worst Bézier element.
        parent: u32,
        /// The worst element's centre (its geometry at parameter (½, ½, ½)), input coordinates.
        at: [f64; 3],
    },
}
