//! How close the GPU path's metrics are to the CPU's: the documented tolerance of every
//! column the shader computes (`tests/gpu.rs` asserts it; the README gives the measured
//! worst cases).

/// The documented GPU-vs-CPU tolerance of every metric column that the GPU computes
/// (name, relative tolerance, absolute tolerance in the column's unit): a value passes
/// when |gpu - cpu| <= max(rel |cpu|, abs). Columns not listed are host-computed from the
/// parameters and must be equal. Measured worst cases are in the README.
pub const TOLERANCES: &[(&str, f64, f64)] = &[
    ("acc_peak", 5e-3, 0.0),
    ("acc_pp", 5e-3, 0.0),
    ("acc_rms", 5e-3, 0.0),
    ("acc_wk_max_pp", 5e-3, 0.0),
    ("acc_wk_a95_pp", 5e-3, 0.0),
    ("dominant_freq_hz", 2e-3, 0.0),
    ("vib_duration_s", 0.0, 0.05),
    ("stress_max_mpa", 0.0, 0.1),
    ("stress_min_mpa", 0.0, 0.1),
    // Measured on sweeps/paper.toml (10 s at the auto dt, 2 m/s next to the 1.23 Hz
    // mode): 0.044 MPa on the maximum, 0.089 MPa (1.1e-3) on the dynamic P-P, 1.03e-4 on
    // the safety factor; 0.1 MPa on a stress of >= 350 MPa is 2.9e-4 of it.
    ("stress_dyn_pp_mpa", 5e-3, 0.1),
    ("safety_factor_min", 3e-4, 0.0),
    ("fatigue_damage", 1e-2, 0.0),
    ("fatigue_life_events", 1e-2, 0.0),
    ("fatigue_damage_rate", 1e-2, 0.0),
    ("fatigue_life_hours", 1e-2, 0.0),
];
