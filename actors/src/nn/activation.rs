//! Activations and numerically stable reductions.

/// tanh and its derivative expressed through its output: d tanh(a)/da = 1 − tanh(a)².
pub fn tanh_grad_from_output(h: f64) -> f64 {
    1.0 - h * h
}

/// The logistic function 1 / (1 + e^(−x)), stable for large |x|.
pub fn sigmoid(x: f64) -> f64 {
    if x >= 0.0 {
        1.0 / (1.0 + (-x).exp())
    } else {
        let e = x.exp();
        e / (1.0 + e)
    }
}

/// ln(1 + e^x), stable for large |x|.
pub fn softplus(x: f64) -> f64 {
    if x > 0.0 {
        x + (-x).exp().ln_1p()
    } else {
        x.exp().ln_1p()
    }
}

/// ln Σ e^(x_i), shifted by the maximum so that no term overflows; −∞ for an empty slice.
pub fn log_sum_exp(x: &[f64]) -> f64 {
    let m = x.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    if !m.is_finite() {
        return m;
    }
    m + x.iter().map(|v| (v - m).exp()).sum::<f64>().ln()
}

/// The index of the largest element (the first one on ties); 0 for an empty slice.
pub fn argmax(x: &[f64]) -> usize {
    let mut best = 0;
    for (i, v) in x.iter().enumerate() {
        if *v > x[best] {
            best = i;
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stable_reductions() {
        assert!((log_sum_exp(&[1000.0, 1000.0]) - (1000.0 + 2f64.ln())).abs() < 1e-9);
        assert!((log_sum_exp(&[0.0, 1.0_f64.ln()]) - 2f64.ln()).abs() < 1e-12);
        assert_eq!(log_sum_exp(&[]), f64::NEG_INFINITY);
        assert_eq!(sigmoid(-1000.0), 0.0);
        assert_eq!(sigmoid(1000.0), 1.0);
        assert!((sigmoid(0.3) + sigmoid(-0.3) - 1.0).abs() < 1e-15);
        assert!((softplus(0.0) - 2f64.ln()).abs() < 1e-15);
        assert!((softplus(800.0) - 800.0).abs() < 1e-12);
        assert!((softplus(-3.0) - (1.0 + (-3f64).exp()).ln()).abs() < 1e-15);
        assert_eq!(argmax(&[0.1, 3.0, -1.0, 3.0]), 1);
        let h = 0.3f64.tanh();
        let fd = ((0.3 + 1e-6f64).tanh() - (0.3 - 1e-6f64).tanh()) / 2e-6;
        assert!((tanh_grad_from_output(h) - fd).abs() < 1e-9);
    }
}
