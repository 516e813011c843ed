//! Held-out quality of a binary classifier.

/// Fraction of `(probability, label)` pairs with (p > 0.5) == label; NaN for none.
pub fn accuracy(scored: &[(f64, bool)]) -> f64 {
    let right = scored.iter().filter(|(p, y)| (*p > 0.5) == *y).count();
    right as f64 / scored.len() as f64
}

/// Area under the ROC curve: the probability that a random positive scores above a random
/// negative (ties count one half; Mann–Whitney U / (P N)). NaN without both classes.
pub fn auc(scored: &[(f64, bool)]) -> f64 {
    let mut s: Vec<(f64, bool)> = scored.to_vec();
    s.sort_by(|a, b| a.0.total_cmp(&b.0));
    let (mut rank_sum, mut i) = (0.0, 0);
    while i < s.len() {
        let mut j = i;
        while j < s.len() && s[j].0 == s[i].0 {
            j += 1;
        }
        let mean_rank = (i + j + 1) as f64 / 2.0; // ranks i+1 ..= j
        rank_sum += mean_rank * s[i..j].iter().filter(|x| x.1).count() as f64;
        i = j;
    }
    let p = s.iter().filter(|x| x.1).count() as f64;
    let n = s.len() as f64 - p;
    (rank_sum - p * (p + 1.0) / 2.0) / (p * n)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn known_values() {
        let perfect = [(0.9, true), (0.8, true), (0.3, false), (0.1, false)];
        assert_eq!(accuracy(&perfect), 1.0);
        assert_eq!(auc(&perfect), 1.0);
        let inverted = [(0.1, true), (0.9, false)];
        assert_eq!(auc(&inverted), 0.0);
        assert_eq!(accuracy(&inverted), 0.0);
        let ties = [(0.5, true), (0.5, false)];
        assert_eq!(auc(&ties), 0.5);
        // One positive below one of two negatives: 1 of 2 pairs ordered right.
        assert_eq!(auc(&[(0.6, true), (0.7, false), (0.2, false)]), 0.5);
        assert!(auc(&[(0.6, true)]).is_nan());
    }
}
