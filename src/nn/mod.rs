//! Network building blocks shared by the learners (`rl`'s actor and critics, `wm`'s models).

use burn::module::Module;
use burn::nn::{Linear, LinearConfig};
use burn::tensor::activation::silu;
use burn::tensor::{Device, Tensor};

/// An MLP with swish (SiLU) hidden activations and a linear output.
#[derive(Module, Debug)]
pub struct Mlp {
    layers: Vec<Linear>,
}

impl Mlp {
    /// Layer widths `sizes[0] → sizes[1] → … → sizes[last]`.
    pub fn new(sizes: &[usize], device: &Device) -> Self {
        Self { layers: sizes.windows(2).map(|w| LinearConfig::new(w[0], w[1]).init(device)).collect() }
    }

    pub fn forward(&self, mut x: Tensor<2>) -> Tensor<2> {
        let last = self.layers.len() - 1;
        for (i, l) in self.layers.iter().enumerate() {
            x = l.forward(x);
            if i < last {
                x = silu(x);
            }
        }
        x
    }

    /// The weight matrices, input layer first (no biases): what per-layer L2 penalizes.
    pub fn weights(&self) -> Vec<Tensor<2>> {
        self.layers.iter().map(|l| l.weight.val()).collect()
    }

    /// The layers, input first (swish after each but the last).
    pub fn layers(&self) -> &[Linear] {
        &self.layers
    }

    pub fn depth(&self) -> usize {
        self.layers.len()
    }
}
