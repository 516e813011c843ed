//! The log-likelihood of one visual sample (paper Sec. 2.3.4, first equation; Alg. 1
//! line 26): L_i = −½ (e_vᵀ Sigma_v⁻¹ e_v + ln det Sigma_v + n ln 2π), with Sigma_v isotropic
//! (the MDN's kernels are, Sec. 3), so e_vᵀ Sigma_v⁻¹ e_v = |e_v|²/sigma² and
//! ln det Sigma_v = n ln sigma².

/// L_i for an error `e_v` (any dimension n) and isotropic variance `variance` (> 0).
pub fn log_likelihood(e_v: &[f64], variance: f64) -> f64 {
    let n = e_v.len() as f64;
    let sq: f64 = e_v.iter().map(|e| e * e).sum();
    -0.5 * (sq / variance + n * variance.ln() + n * std::f64::consts::TAU.ln())
}

/// ln p(cont), with p clamped to [floor, 1] so that a certain "not contingent" gives a large
/// finite penalty instead of −∞.
pub fn ln_p_cont(p: f64, floor: f64) -> f64 {
    p.clamp(floor, 1.0).ln()
}
