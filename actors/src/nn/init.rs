//! Seeded weight initialisation.

use super::Rng;

/// Xavier/Glorot uniform: U(−a, a) with a = √(6 / (fan_in + fan_out)).
pub fn xavier_uniform(rng: &mut Rng, fan_in: usize, fan_out: usize, out: &mut [f64]) {
    let a = (6.0 / (fan_in + fan_out).max(1) as f64).sqrt();
    for v in out {
        *v = rng.range([-a, a]);
    }
}

/// He normal: N(0, 2 / fan_in).
pub fn he_normal(rng: &mut Rng, fan_in: usize, out: &mut [f64]) {
    let s = (2.0 / fan_in.max(1) as f64).sqrt();
    for v in out {
        *v = s * rng.gaussian();
    }
}

/// A seeded Fisher–Yates shuffle.
pub fn shuffle<T>(rng: &mut Rng, items: &mut [T]) {
    for i in (1..items.len()).rev() {
        let j = rng.below(i + 1);
        items.swap(i, j);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ranges_and_spreads() {
        let mut r = Rng::new(3);
        let mut w = vec![0.0; 10_000];
        xavier_uniform(&mut r, 7, 20, &mut w);
        let a = (6.0f64 / 27.0).sqrt();
        assert!(w.iter().all(|v| v.abs() <= a));
        let var = w.iter().map(|v| v * v).sum::<f64>() / w.len() as f64;
        assert!((var - a * a / 3.0).abs() < 0.01, "{var}");
        he_normal(&mut r, 8, &mut w);
        let var = w.iter().map(|v| v * v).sum::<f64>() / w.len() as f64;
        assert!((var - 0.25).abs() < 0.02, "{var}");
        let mut p: Vec<usize> = (0..50).collect();
        shuffle(&mut r, &mut p);
        assert_ne!(p, (0..50).collect::<Vec<_>>());
        p.sort_unstable();
        assert_eq!(p, (0..50).collect::<Vec<_>>());
    }
}
