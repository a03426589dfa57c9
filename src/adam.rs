//! Adam (Kingma & Ba 2015) with decoupled weight decay (AdamW, Loshchilov &
//! Hutter 2019) on a flat slice of parameters: used to train the value
//! ensemble (f32 weight matrices) and to fit the models' continuous
//! parameters to responses (f64).

use nalgebra::RealField;

/// Adam's state for one slice of parameters.
#[derive(Clone, Debug)]
pub struct Adam<T> {
    /// Step size.
    pub learning_rate: T,
    /// Decay of the first-moment estimate (0.9).
    pub beta1: T,
    /// Decay of the second-moment estimate (0.999).
    pub beta2: T,
    /// Added to the root of the second moment (1e-8).
    pub epsilon: T,
    m: Vec<T>,
    v: Vec<T>,
    t: i32,
}

impl<T: RealField + Copy> Adam<T> {
    /// Adam for `n` parameters with the usual moment decays (0.9, 0.999) and ε = 1e-8.
    pub fn new(n: usize, learning_rate: T) -> Adam<T> {
        Adam {
            learning_rate,
            beta1: nalgebra::convert(0.9),
            beta2: nalgebra::convert(0.999),
            epsilon: nalgebra::convert(1e-8),
            m: vec![T::zero(); n],
            v: vec![T::zero(); n],
            t: 0,
        }
    }

    /// Steps taken.
    pub fn steps(&self) -> i32 {
        self.t
    }

    /// One step down `grad`, with decoupled weight decay `decay` (per unit of
    /// learning rate; 0 for plain Adam).
    pub fn step(&mut self, params: &mut [T], grad: &[T], decay: T) {
        assert_eq!(params.len(), self.m.len(), "Adam: parameter count changed");
        assert_eq!(grad.len(), self.m.len(), "Adam: gradient of another length");
        self.t += 1;
        let one = T::one();
        let c1 = one - self.beta1.powi(self.t);
        let c2 = one - self.beta2.powi(self.t);
        for ((w, g), (m, v)) in params
            .iter_mut()
            .zip(grad)
            .zip(self.m.iter_mut().zip(self.v.iter_mut()))
        {
            *m = self.beta1 * *m + (one - self.beta1) * *g;
            *v = self.beta2 * *v + (one - self.beta2) * *g * *g;
            *w -= self.learning_rate * ((*m / c1) / ((*v / c2).sqrt() + self.epsilon) + decay * *w);
        }
    }
}
