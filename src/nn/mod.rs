//! Network building blocks shared by the learners (`rl`'s actor and critics, `wm`'s models).

pub mod host;

use burn::module::{Module, Param, ParamId};
use burn::nn::{Linear, LinearConfig};
use burn::tensor::activation::silu;
use burn::tensor::{Device, Tensor, TensorData};

use host::HostMlp;

/// `t` with `req` gradients where that means anything (autodiff devices only).
pub(crate) fn with_grad<const D: usize>(t: Tensor<D>, req: bool) -> Tensor<D> {
    if req && t.device().is_autodiff() { t.set_require_grad(true) } else { t }
}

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

    pub fn forward(&self, x: Tensor<2>) -> Tensor<2> {
        self.forward_normed(x, false)
    }

    /// The forward pass; with `layer_norm` every hidden pre-activation is normalized per row,
    /// (z − mean) / √(var + ε) with no affine parameters, before its swish (`host::HostMlp`'s
    /// `layer_norm`).
    pub fn forward_normed(&self, mut x: Tensor<2>, layer_norm: bool) -> Tensor<2> {
        let last = self.layers.len() - 1;
        for (i, l) in self.layers.iter().enumerate() {
            x = l.forward(x);
            if i < last {
                if layer_norm {
                    let (var, mean) = x.clone().var_mean_bias(1);
                    x = (x - mean) / var.add_scalar(host::LAYER_NORM_EPS).sqrt();
                }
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

    /// Layer widths, input first.
    pub fn sizes(&self) -> Vec<usize> {
        let mut s = vec![self.layers[0].weight.dims()[0]];
        s.extend(self.layers.iter().map(|l| l.weight.dims()[1]));
        s
    }

    /// The parameters copied to the host (the fused CPU path's copy).
    pub fn to_host(&self) -> HostMlp {
        let v = |t: TensorData| t.convert::<f32>().try_to_vec::<f32>().expect("f32 parameters");
        let tensors = self
            .layers
            .iter()
            .flat_map(|l| {
                [v(l.weight.val().into_data()), v(l.bias.as_ref().expect("biased layers").val().into_data())]
            })
            .collect();
        HostMlp::from_tensors(self.sizes(), tensors)
    }

    /// This network with its parameters replaced by `host`'s (same ids, same autodiff state).
    pub fn with_host(self, host: &HostMlp) -> Self {
        assert_eq!(self.sizes(), host.sizes, "Mlp::with_host: layer widths differ");
        let set2 = |p: Param<Tensor<2>>, v: &[f32]| {
            p.map(|t| {
                let (dims, req) = (t.dims(), t.is_require_grad());
                with_grad(Tensor::<2>::from_data(TensorData::new(v.to_vec(), dims), &t.device()), req)
            })
        };
        let set1 = |p: Param<Tensor<1>>, v: &[f32]| {
            p.map(|t| {
                let req = t.is_require_grad();
                Tensor::<1>::from_data(TensorData::new(v.to_vec(), [v.len()]), &t.device())
                    .set_require_grad(req)
            })
        };
        let layers = self
            .layers
            .into_iter()
            .enumerate()
            .map(|(i, l)| Linear {
                weight: set2(l.weight, &host.w[i]),
                bias: l.bias.map(|b| set1(b, &host.b[i])),
            })
            .collect();
        Self { layers }
    }

    /// This network with its last layer's weight and bias multiplied by `factor`.
    pub fn scale_output_layer(mut self, factor: f64) -> Self {
        let last = self.layers.pop().expect("at least one layer");
        self.layers.push(Linear {
            weight: last.weight.map(|w| w.mul_scalar(factor)),
            bias: last.bias.map(|b| b.map(|t| t.mul_scalar(factor))),
        });
        self
    }

    /// This network with the last layer's bias entries `range` set to `value`.
    pub fn set_output_bias(mut self, range: std::ops::Range<usize>, value: f64) -> Self {
        let last = self.layers.pop().expect("at least one layer");
        let bias = last.bias.map(|b| {
            b.map(|t| {
                let mut v = t.clone().into_data().convert::<f32>().try_to_vec::<f32>().expect("f32 bias");
                v[range.clone()].iter_mut().for_each(|x| *x = value as f32);
                let n = v.len();
                Tensor::<1>::from_data(TensorData::new(v, [n]), &t.device())
                    .set_require_grad(t.is_require_grad())
            })
        });
        self.layers.push(Linear { weight: last.weight, bias });
        self
    }

    /// Parameter ids in visit order (weight, bias per layer): the keys of optimizer records.
    pub fn param_ids(&self) -> Vec<ParamId> {
        self.layers.iter().flat_map(|l| [l.weight.id, l.bias.as_ref().expect("biased layers").id]).collect()
    }
}
