//! A fully connected layer y = W x + b with I inputs and O outputs, W stored row-major
//! (row o holds the weights into output o), and its backward pass.

use super::init;
use super::Rng;

/// A dense layer's parameters (or, with the same shape, their gradients).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Dense<const I: usize, const O: usize> {
    /// `w[o][i]`: weight from input i to output o.
    pub w: [[f64; I]; O],
    pub b: [f64; O],
}

impl<const I: usize, const O: usize> Default for Dense<I, O> {
    fn default() -> Self {
        Self::zeros()
    }
}

impl<const I: usize, const O: usize> Dense<I, O> {
    /// Number of parameters (weights and biases).
    pub const NUM_PARAMS: usize = I * O + O;

    /// All weights and biases zero (also the zero gradient).
    pub fn zeros() -> Self {
        Self {
            w: [[0.0; I]; O],
            b: [0.0; O],
        }
    }

    /// Xavier/Glorot-uniform weights (for tanh and linear outputs), zero biases.
    pub fn xavier(rng: &mut Rng) -> Self {
        let mut d = Self::zeros();
        init::xavier_uniform(rng, I, O, d.w.as_flattened_mut());
        d
    }

    /// He-normal weights (for ReLU-like units), zero biases.
    pub fn he(rng: &mut Rng) -> Self {
        let mut d = Self::zeros();
        init::he_normal(rng, I, d.w.as_flattened_mut());
        d
    }

    /// y = W x + b for one sample ([`Self::forward_lanes`] with one lane).
    #[inline(always)]
    pub fn forward(&self, x: &[f64; I]) -> [f64; O] {
        self.forward_lanes(&x.map(|v| [v])).map(|[v]| v)
    }

    /// y = W x + b for L samples side by side (`x[i][l]`: input i of sample l), each output's
    /// sum Σ_i W[o][i] x[i] taken in the order of i and then added to b[o]. The L sums run in
    /// parallel: for L of 4 or more they are vector operations, where one sample's sum is a
    /// chain of additions each waiting for the last.
    #[inline(always)]
    pub fn forward_lanes<const L: usize>(&self, x: &[[f64; L]; I]) -> [[f64; L]; O] {
        let mut y = [[0.0; L]; O];
        for (yo, (row, b)) in y.iter_mut().zip(self.w.iter().zip(&self.b)) {
            let mut s = [0.0; L];
            for (w, xi) in row.iter().zip(x) {
                for (sl, xl) in s.iter_mut().zip(xi) {
                    *sl += w * xl;
                }
            }
            for (yl, sl) in yo.iter_mut().zip(s) {
                *yl = b + sl;
            }
        }
        y
    }

    /// Backward pass for one sample: adds dL/dW = dy xᵀ and dL/db = dy into `grad`.
    #[inline(always)]
    pub fn accumulate_grad(x: &[f64; I], dy: &[f64; O], grad: &mut Self) {
        for ((grow, gb), d) in grad.w.iter_mut().zip(grad.b.iter_mut()).zip(dy) {
            *gb += d;
            for (g, xi) in grow.iter_mut().zip(x) {
                *g += d * xi;
            }
        }
    }

    /// Backward pass to the input: dL/dx = Wᵀ dy.
    #[inline(always)]
    pub fn backward_input(&self, dy: &[f64; O]) -> [f64; I] {
        let mut dx = [0.0; I];
        for (row, d) in self.w.iter().zip(dy) {
            for (dxi, wi) in dx.iter_mut().zip(row) {
                *dxi += d * wi;
            }
        }
        dx
    }

    /// Multiplies every parameter by `s` (e.g. to average accumulated gradients).
    pub fn scale(&mut self, s: f64) {
        for v in self
            .w
            .as_flattened_mut()
            .iter_mut()
            .chain(self.b.iter_mut())
        {
            *v *= s;
        }
    }

    /// Weights then biases, as (parameters, gradients) tensors for [`super::Adam::step`].
    pub fn tensors<'a>(&'a mut self, grad: &'a Self) -> [(&'a mut [f64], &'a [f64]); 2] {
        [
            (self.w.as_flattened_mut(), grad.w.as_flattened()),
            (&mut self.b[..], &grad.b[..]),
        ]
    }

    /// Every parameter, weights row by row then biases.
    pub fn params(&self) -> impl Iterator<Item = f64> + '_ {
        self.w.as_flattened().iter().chain(&self.b).copied()
    }

    /// The parameter with flat index `k` in the order of [`Self::params`].
    pub fn param_mut(&mut self, k: usize) -> Option<&mut f64> {
        if k < I * O {
            Some(&mut self.w[k / I][k % I])
        } else {
            self.b.get_mut(k - I * O)
        }
    }

    /// Whether every parameter is finite.
    pub fn is_finite(&self) -> bool {
        self.params().all(f64::is_finite)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn forward_and_backward_by_hand() {
        let d = Dense::<2, 3> {
            w: [[1.0, 2.0], [0.0, -1.0], [3.0, 0.5]],
            b: [0.5, 0.0, -1.0],
        };
        let x = [2.0, -1.0];
        assert_eq!(d.forward(&x), [0.5, 1.0, 4.5]);
        let dy = [1.0, 2.0, -1.0];
        assert_eq!(d.backward_input(&dy), [1.0 - 3.0, 2.0 - 2.0 - 0.5]);
        let mut g = Dense::zeros();
        Dense::accumulate_grad(&x, &dy, &mut g);
        assert_eq!(g.w, [[2.0, -1.0], [4.0, -2.0], [-2.0, 1.0]]);
        assert_eq!(g.b, dy);
        assert_eq!(Dense::<2, 3>::NUM_PARAMS, 9);
        let mut e = d;
        *e.param_mut(3).unwrap() = 7.0; // w[1][1]
        *e.param_mut(8).unwrap() = 9.0; // b[2]
        assert_eq!((e.w[1][1], e.b[2]), (7.0, 9.0));
        assert!(e.param_mut(9).is_none());
        assert_eq!(d.params().count(), 9);
    }
}
