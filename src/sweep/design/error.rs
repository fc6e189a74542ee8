//! Why a set of axes and a method do not make a design, said with the axis and the value.

/// Why a set of axes and a method do not make a design.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum DesignError {
    #[error("{method}: {what} takes about {needed} of memory, over the {budget} a design may take (half the machine's memory, or ELEVIB_MEMORY_BUDGET); {advice}")]
    OverMemory {
        method: &'static str,
        what: String,
        needed: String,
        budget: String,
        advice: String,
    },
    #[error("the design has no axes; add at least one axis to sweep")]
    NoAxes,
    #[error("axis #{index} has an empty key; every axis needs a non-empty, unique key")]
    EmptyKey { index: usize },
    #[error(
        "axis `{key}` is defined twice (axes #{first} and #{second}); axis keys must be unique"
    )]
    DuplicateKey {
        key: String,
        first: usize,
        second: usize,
    },
    #[error("axis `{key}`: the value list is empty; give at least one value")]
    EmptyList { key: String },
    #[error(
        "axis `{key}`: {field} is {value}; values must be finite numbers (not NaN or infinite)"
    )]
    NonFinite {
        key: String,
        field: String,
        value: f64,
    },
    #[error(
        "axis `{key}`: value {value} is listed twice (entries #{first} and #{second}); list values must be distinct"
    )]
    DuplicateListValue {
        key: String,
        value: f64,
        first: usize,
        second: usize,
    },
    #[error("axis `{key}`: range is inverted (min {min} > max {max}); use min <= max")]
    InvertedRange { key: String, min: f64, max: f64 },
    #[error("axis `{key}`: max - min ({max} - {min}) overflows f64; use a narrower range")]
    SpanOverflow { key: String, min: f64, max: f64 },
    #[error(
        "axis `{key}`: log spacing needs min > 0, got min = {min}; use a positive min or linear spacing"
    )]
    LogNonPositive { key: String, min: f64 },
    #[error(
        "axis `{key}`: steps = 0; a grid range needs steps >= 2 (or steps = 1 with min == max)"
    )]
    ZeroSteps { key: String },
    #[error(
        "axis `{key}`: steps = 1 but min ({min}) != max ({max}); use steps >= 2 to span the range, or min == max for a single value"
    )]
    SingleStepSpan { key: String, min: f64, max: f64 },
    #[error(
        "axis `{key}`: min == max == {value} with steps = {steps} repeats one value; use steps = 1 or widen the range"
    )]
    DegenerateRange {
        key: String,
        value: f64,
        steps: usize,
    },
    #[error("{method}: count = 0; count must be at least 1")]
    ZeroCount { method: &'static str },
    #[error(
        "morris: trajectories = {trajectories} is too many for {axes} axes; at most {max} trajectories are supported"
    )]
    MorrisTooManyTrajectories {
        trajectories: u64,
        axes: usize,
        max: u64,
    },
    #[error(
        "{method}: count = {count} is too large for {axes} axes; at most {max} points are supported"
    )]
    CountTooLarge {
        method: &'static str,
        count: u64,
        axes: usize,
        max: u64,
    },
    #[error(
        "grid: the point count overflows u64 at axis `{key}` ({so_far} points so far x {len} values); use fewer steps or axes"
    )]
    GridTooLarge { key: String, so_far: u64, len: u64 },
    #[error(
        "sobol: axis `{key}` would be dimension {dimension}, but at most {max} axes are supported; use lhs or fewer axes"
    )]
    TooManySobolAxes {
        key: String,
        dimension: usize,
        max: usize,
    },
    #[error("lhs: cannot allocate the permutation table ({cells} entries); use a smaller count")]
    Allocation { cells: u64 },
    #[error(
        "{method}: {found} factor(s); a sensitivity design needs at least 2 axes (factors) to compare"
    )]
    TooFewFactors { method: &'static str, found: usize },
    #[error(
        "saltelli: {found} factors need Sobol points of dimension {dimension}, but the direction table has {max_dims}; use at most {max} factors (or morris to screen more)"
    )]
    TooManySaltelliFactors {
        found: usize,
        dimension: usize,
        max_dims: usize,
        max: usize,
    },
    #[error("morris: levels = {levels}; a Morris grid needs levels >= 2 (4 is usual)")]
    MorrisLevels { levels: usize },
    #[error(
        "morris: trajectories = {trajectories}; at least 2 are needed for the spread sigma and a confidence interval (10 to 50 is usual)"
    )]
    MorrisTrajectories { trajectories: usize },
    #[error(
        "morris: optimise = {candidates} candidates is fewer than trajectories = {trajectories}; draw at least as many candidates as trajectories kept (Campolongo 2007 used 500 to 1000)"
    )]
    MorrisCandidates {
        candidates: usize,
        trajectories: usize,
    },
    #[error(
        "morris: optimise = {candidates} with {factors} factors needs {work} distance evaluations; at most {max} are allowed: use fewer candidates"
    )]
    MorrisOptimiseTooLarge {
        candidates: usize,
        factors: usize,
        work: u64,
        max: u64,
    },
    #[error(
        "axis `{key}`: dist = \"{dist}\" applies to sampled designs (lhs, sobol, saltelli, morris); a grid takes `values` or `min`/`max`/`steps`"
    )]
    DistOnGrid { key: String, dist: &'static str },
    #[error("axis `{key}`: {dist} {field} = {value}; {valid}")]
    DistParam {
        key: String,
        dist: &'static str,
        field: &'static str,
        value: f64,
        valid: &'static str,
    },
    #[error(
        "axis `{key}`: a Morris design needs bounded factors (its levels include both ends), but this {dist} is unbounded; give `min` and `max` to truncate it"
    )]
    MorrisUnbounded { key: String, dist: &'static str },
    #[error(
        "axis `{key}`: a fractional factorial puts every factor at its two ends, but this {dist} is unbounded; give `min` and `max` to truncate it"
    )]
    FfUnbounded { key: String, dist: &'static str },
    #[error(
        "axis `{key}`: `group` applies to method = \"saltelli\" (grouped Sobol indices) or \"morris\" (grouped screening), not {method}; remove it or change the method"
    )]
    GroupsNotSupported { key: String, method: &'static str },
    /// A sampler parameter (eFAST, finite differences, fractional factorial, groups).
    #[error(transparent)]
    Sampler(#[from] super::sampler_error::SamplerError),
}
